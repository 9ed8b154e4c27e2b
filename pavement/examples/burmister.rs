//! A layered specimen under a circular load against layered elasticity (Burmister) with
//! each layer's calibrated modulus (virtual test on the same specimen first).
//!
//! `cargo run --release -p pavement --example burmister -- [002|001] [length] [thickness] [a] [p]`
//! (defaults 002, 0.1 m, 0.09 m, a = 0.012 m, p = 0.7 MPa).

use pavement::specimen::{Kind, Specimen, SpecimenSpec};
use pavement::verify::{calibrate_layers, layered_circular_load};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = if args.first().is_some_and(|a| a == "001") {
        Kind::Seed001
    } else {
        Kind::Seed002
    };
    let num = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (l, t, a, p) = (num(1, 0.1), num(2, 0.09), num(3, 0.012), num(4, 0.7e6));
    let spec = SpecimenSpec {
        kind,
        length: l,
        width: l,
        thickness: t,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed: 1,
    };
    let (sp, _) =
        Specimen::load_or_generate(&spec, &std::env::temp_dir().join("tirepave-specimens"))
            .expect("specimen");
    let t0 = std::time::Instant::now();
    let cal = calibrate_layers(&sp, 0.1e6).expect("calibration");
    for c in &cal {
        println!(
            "layer {}: E = {:.4e} Pa, nu = {:.3} (planes {}..{})",
            c.layer, c.e, c.nu, c.planes.0, c.planes.1
        );
    }
    println!("calibration {:.0} s", t0.elapsed().as_secs_f64());
    let r = layered_circular_load(&sp, &cal, a, p).expect("load");
    let st = &r.bonds;
    println!("bonds intact {} of {}", st.1, st.0);
    println!(
        "{} balls, p = {:.4e} Pa, a = {} m, layers {:?}",
        r.particles, r.load.0, r.load.1, r.system.layers
    );
    let (w, wl) = r.deflection;
    println!(
        "deflection near the axis: DEM {w:.4e} m, layered {wl:.4e} m ({:+.1} %)",
        100.0 * (w / wl - 1.0)
    );
    println!("depth [m]  DEM szz/p  layered szz/p  diff [% of p]");
    for (z, s, lz) in &r.stress {
        println!(
            "{z:8.4}  {:9.4}  {:9.4}  {:+7.2}",
            s / r.load.0,
            lz / r.load.0,
            100.0 * (s - lz) / r.load.0
        );
    }
    println!("total {:.0} s", t0.elapsed().as_secs_f64());
}
