//! A layered specimen under a circular load against layered elasticity (Burmister) with
//! each layer's calibrated modulus (virtual confined test on the same specimen first, strain
//! gauged on the layers' interior planes).
//!
//! `cargo run --release -p pavement --example burmister -- [002|001|lattice|block<l>] [length] [thickness] [a] [p] [bond_nu] [seed] [confined|plate|plate0] [single|twin] [settled|random]`
//! (`lattice`: a homogeneous simple-cubic lattice through the same pipeline; defaults 002, 0.1 m, 0.09 m, a = 0.012 m, p = 0.1 MPa, bond_nu = −0.5: k_t = k_n, an isotropic lattice; 0.35
//! is the seeds' conversion, k_t = 0.37 k_n; mode `confined`: layers from the confined test
//! on the specimen itself, `plate`: then a plate-load test on a block of each layer's
//! material, `plate0`: the plate test alone with ν = 0). Full-size seed 002 case of
//! README: `-- 002 0.16 0.18 0.02 1e5 -0.5 1 plate0`.

use pavement::specimen::{Kind, Packing, Specimen, SpecimenSpec};
use pavement::verify::{
    calibrate_by_plate, calibrate_layers, layered_patches_load, nominal_layers,
};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = match args.first().map(String::as_str) {
        Some("001") => Kind::Seed001,
        Some("lattice") => Kind::Lattice,
        Some(k) if k.starts_with("block") => Kind::Seed002,
        _ => Kind::Seed002,
    };
    let num = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (l, t, a, p) = (num(1, 0.1), num(2, 0.09), num(3, 0.012), num(4, 0.1e6));
    let bond_nu = num(5, -0.5);
    // `twin`: seed 003's two patches, centres 0.318/0.109 a apart (0.10 m clear at full
    // size), along x; the specimen is longer by that distance
    let twin = args.get(8).is_some_and(|m| m == "twin");
    let gap = (2.0 * 0.109 + 0.10) / 0.109 * a;
    let centres: Vec<f64> = if twin {
        vec![-0.5 * gap, 0.5 * gap]
    } else {
        vec![0.0]
    };
    let spec = SpecimenSpec {
        kind,
        length: if twin { l + gap } else { l },
        width: l,
        thickness: t,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed: num(6, 1.0) as u64,
        packing: if args.get(9).is_some_and(|m| m == "random") {
            Packing::Random
        } else {
            Packing::Settled
        },
        ..SpecimenSpec::default()
    };
    // `block<l>`: a homogeneous block of seed 002's layer l instead of the layered specimen
    // (no interfaces: separates them from the realisation scatter)
    let block = args
        .first()
        .and_then(|k| k.strip_prefix("block"))
        .and_then(|l| l.parse::<usize>().ok());
    let sp = if let Some(layer) = block {
        Specimen::layer_block(&spec, layer, t).expect("block")
    } else {
        Specimen::load_or_generate(&spec, &std::env::temp_dir().join("tirepave-specimens"))
            .expect("specimen")
            .0
    };
    let t0 = std::time::Instant::now();
    let mode = args.get(7).map_or("confined", String::as_str);
    let cal = if mode == "plate0" {
        // plate test only: nominal ν = 0 (the confined tests give 0.01–0.03)
        nominal_layers(&sp, 5e8, 0.0)
    } else {
        calibrate_layers(&sp, 0.1e6, bond_nu).expect("calibration")
    };
    for c in &cal {
        println!(
            "layer {}: E = {:.4e} Pa, nu = {:.3} (planes {}..{}, gauge {}..{}; M from all its planes {:.4e} Pa)",
            c.layer,
            c.e,
            c.nu,
            c.planes.0,
            c.planes.1,
            c.gauge.0,
            c.gauge.1,
            c.constrained_all_planes
        );
    }
    let plate = mode.starts_with("plate");
    let cal = if plate {
        // per-layer plate-load test on a homogeneous block (side = length, 5a thick)
        let blocks = calibrate_by_plate(&sp, &cal, (l, 5.0 * a), a, p, bond_nu).expect("plate");
        for (m, r) in &blocks {
            println!(
                "layer {} plate test ({} balls): DEM {:.4e} m vs layered {:.4e} m with the confined E: E = {:.4e} Pa",
                m.layer, r.particles, r.deflection.0, r.deflection.1, m.e
            );
        }
        blocks.into_iter().map(|(m, _)| m).collect()
    } else {
        cal
    };
    let t_cal = t0.elapsed().as_secs_f64();
    println!("calibration {t_cal:.0} s");
    let r = layered_patches_load(&sp, &cal, a, p, bond_nu, &centres).expect("load");
    let st = &r.bonds;
    println!("bonds intact {} of {}", st.1, st.0);
    println!(
        "{} balls, p = {:.4e} Pa, a = {} m, {} loaded balls, settled {:.2} ms (last change {:.1e}), layers {:?}",
        r.particles,
        r.load.0,
        r.load.1,
        r.loaded,
        r.settled.0 * 1e3,
        r.settled.1,
        r.system.layers
    );
    let (w, wl) = r.deflection;
    println!(
        "deflection (load-weighted mean of the loaded balls vs disk mean): DEM {w:.4e} m, layered {wl:.4e} m ({:+.1} %)",
        100.0 * (w / wl - 1.0)
    );
    let (w, wl) = r.axis_deflection;
    println!(
        "axis deflection (median of top balls within 1.5 s vs axis): DEM {w:.4e} m, layered {wl:.4e} m ({:+.1} %)",
        100.0 * (w / wl - 1.0)
    );
    println!(
        "depth [m]  DEM szz/p  layered (same columns)  diff [% of p]  layered axis  diff [% of p]"
    );
    for (z, s, lm, lz) in &r.stress {
        println!(
            "{z:8.4}  {:9.4}  {:9.4}  {:+7.2}  {:9.4}  {:+7.2}",
            s / r.load.0,
            lm / r.load.0,
            100.0 * (s - lm) / r.load.0,
            lz / r.load.0,
            100.0 * (s - lz) / r.load.0
        );
    }
    println!("over the loaded circle: depth [m]  DEM szz/p  layered  diff [% of p]");
    for (z, s, l) in &r.disk_stress {
        println!(
            "{z:8.4}  {:9.4}  {:9.4}  {:+7.2}",
            s / r.load.0,
            l / r.load.0,
            100.0 * (s - l) / r.load.0
        );
    }
    println!("depth [m]  DEM uz (columns near the axis)  layered  diff [%]");
    for (z, d, l) in &r.profile {
        println!("{z:8.4}  {d:.4e}  {l:.4e}  {:+6.1}", 100.0 * (d / l - 1.0));
    }
    println!(
        "load case {:.0} s, total {:.0} s",
        t0.elapsed().as_secs_f64() - t_cal,
        t0.elapsed().as_secs_f64()
    );
}
