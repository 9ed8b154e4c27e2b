//! Layered specimens (seed 002 three layers, seed 001 four layers): generation (cached),
//! composition per layer, and the calibrated modulus of each layer by the virtual confined
//! compression test.
//!
//! `cargo run --release -p pavement --example layers -- [002|001] [length] [thickness] [settled|random]`
//! (defaults: 002, 0.08 m square, 0.045 m = seed 002's 18 cm scaled by 1/4).

use pavement::specimen::{Kind, Packing, Phase, Specimen, SpecimenSpec, layer_of, phase_of};
use pavement::verify::calibrate_layers;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let kind = if args.first().is_some_and(|a| a == "001") {
        Kind::Seed001
    } else {
        Kind::Seed002
    };
    let num = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (l, t) = (num(1, 0.08), num(2, 0.045));
    let spec = SpecimenSpec {
        kind: kind.clone(),
        length: l,
        width: l,
        thickness: t,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed: 1,
        packing: if args.get(3).is_some_and(|m| m == "random") {
            Packing::Random
        } else {
            Packing::Settled
        },
        ..SpecimenSpec::default()
    };
    let dir = std::env::temp_dir().join("tirepave-specimens");
    let t0 = std::time::Instant::now();
    let (sp, how) = Specimen::load_or_generate(&spec, &dir).expect("specimen");
    println!(
        "{kind:?} {l} x {l} x {t} m: {} balls, {how:?} in {:.2} s, checksum {:016x}",
        sp.pos.len(),
        t0.elapsed().as_secs_f64(),
        sp.checksum()
    );
    let layers = kind.layers();
    let clusters = sp
        .cluster
        .iter()
        .filter(|&&c| c != u32::MAX)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    println!("coarse-aggregate clusters: {clusters}");
    for (li, ld) in layers.iter().enumerate() {
        let mut n = [0usize; 3];
        for tg in &sp.tag {
            if layer_of(*tg) as usize == li {
                n[phase_of(*tg) as usize] += 1;
            }
        }
        // lattice sites of the layer: planes whose centre depth lies in the layer
        let top: f64 = layers[..li].iter().map(|d| d.share * t).sum();
        let planes = (0..(t / 0.004).floor() as usize)
            .filter(|&k| {
                let z = (k as f64 + 0.5) * 0.004;
                z >= top && (z < top + ld.share * t || li + 1 == layers.len())
            })
            .count();
        let sites = (l / 0.004).floor().powi(2) * planes as f64;
        println!(
            "layer {li} {}: {:.1} cm, mastic {} coarse {} base {}; coarse share of balls {:.1} %, voids ≈ {:.1} % (target {} %)",
            ld.name,
            ld.share * t * 100.0,
            n[Phase::Mastic as usize],
            n[Phase::Coarse as usize],
            n[Phase::Base as usize],
            100.0 * n[1] as f64 / (n[0] + n[1] + n[2]).max(1) as f64,
            100.0 * (1.0 - (n[0] + n[1] + n[2]) as f64 / sites),
            ld.air_voids
        );
    }
    let t1 = std::time::Instant::now();
    let cal = calibrate_layers(&sp, 0.1e6, 0.35).expect("calibration");
    println!(
        "virtual confined compression (0.1 MPa, frictionless side walls), {:.1} s:",
        t1.elapsed().as_secs_f64()
    );
    for c in &cal {
        println!(
            "  layer {} ({}): planes {}..{}  M = {:.4e} Pa  K0 = {:.3}  nu = {:.3}  E = {:.4e} Pa",
            c.layer,
            layers.get(c.layer).map_or("", |d| d.name),
            c.planes.0,
            c.planes.1,
            c.constrained,
            c.k0,
            c.nu,
            c.e
        );
    }
}
