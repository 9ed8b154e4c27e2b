//! Simple-cubic lattice under a uniform pressure on a circular area against Boussinesq
//! and against the layered-elastic solution of the same layer on a rigid base.
//!
//! `cargo run --release -p pavement --example boussinesq -- [n] [nz] [a/s]`
//! (defaults 41 41 6: 68921 spheres; the test uses 21 x 21 x 12, a = 3 s; the depth
//! series of README: `-- 21 12 3`, `-- 31 24 3`, `-- 41 36 3`). Also prints the layered
//! solution's surface deflection for a layer of depth H on a rigid base against the
//! half-space (Boussinesq) as H grows: the part of the lattice's error against Boussinesq
//! that is the finite depth.

use pavement::verify::lattice_circular_load;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(41.0) as usize;
    let nz = args.get(1).copied().unwrap_or(41.0) as usize;
    let a_s = args.get(2).copied().unwrap_or(6.0);
    let t0 = std::time::Instant::now();
    let r = lattice_circular_load(n, nz, 0.002, a_s, 0.7e6).expect("run");
    println!(
        "{} spheres, s = {} m, a = {} m ({a_s} s), H = {} m, E = {:.3e} Pa, p = {:.4e} Pa, {:.2} ms simulated (last change {:.1e}), {:.1} s",
        r.particles,
        r.spacing,
        r.radius,
        r.thickness,
        r.modulus,
        r.pressure,
        r.settled.0 * 1e3,
        r.settled.1,
        t0.elapsed().as_secs_f64()
    );
    let (w, lay, bou) = r.deflection;
    println!(
        "top-centre deflection (depth s/2): lattice {:.5e} m, layered (rigid base) {:.5e} m ({:+.2} %), Boussinesq {:.5e} m ({:+.2} %)",
        w,
        lay.uz,
        100.0 * (w / lay.uz - 1.0),
        bou.uz,
        100.0 * (w / bou.uz - 1.0)
    );
    println!("H/a   layered (rigid base at H) / Boussinesq - 1, top-centre deflection");
    for h_a in [4.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0] {
        let sys = pavement::layered::LayeredSystem {
            layers: vec![pavement::layered::Layer {
                e: r.modulus,
                nu: 0.0,
                h: h_a * r.radius,
            }],
            base: pavement::layered::Base::Rigid,
        };
        let z = 0.5 * r.spacing;
        let l = sys.axis(r.pressure, r.radius, z, 400.0).uz;
        let b = pavement::layered::boussinesq_axis(r.pressure, r.radius, r.modulus, 0.0, z).uz;
        println!("{h_a:5.0}  {:+7.2} %", 100.0 * (l / b - 1.0));
    }
    println!(
        "depth/a   lattice szz/p   layered   Boussinesq   err vs layered [% of p]   err vs Boussinesq [% of p]"
    );
    for (z, s, l, b) in &r.stress {
        println!(
            "{:7.3}   {:12.4}   {:8.4}   {:10.4}   {:+8.2}   {:+8.2}",
            z / r.radius,
            s / r.pressure,
            l / r.pressure,
            b / r.pressure,
            100.0 * (s - l) / r.pressure,
            100.0 * (s - b) / r.pressure
        );
    }
}
