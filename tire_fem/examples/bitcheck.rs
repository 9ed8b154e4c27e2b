//! Bit-level fingerprint (FNV hash of hub forces, ω, peak pressure and the whole
//! contact field at every step) of four runs: free rolling and k = −1, −0.05 at 30 m/s
//! on the rigid road, free rolling at 10 m/s on a displaced surface field, all with a
//! small hub oscillation. Two builds that print the same hashes compute bit-identical
//! results (used to verify exact refactorings of the sub-step).
//! `cargo run --release -p tire_fem --example bitcheck -- [steps]` (`TIRE_PARAMS` JSON
//! overrides the parameters)
use tire_fem::{DriveMode, Inputs, Params, Tire};
fn h(acc: &mut u64, v: f64) {
    *acc = (*acc ^ v.to_bits()).wrapping_mul(0x100000001b3);
}
fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    for (name, mode, k, field, speed) in [
        ("free30", DriveMode::Torque, 0.0, false, 30.0),
        ("locked30", DriveMode::Slip, -1.0, false, 30.0),
        ("slip-0.05", DriveMode::Slip, -0.05, false, 30.0),
        ("free10field", DriveMode::Torque, 0.0, true, 10.0),
    ] {
        // parameter overrides as JSON in TIRE_PARAMS (e.g. older defaults, to compare
        // with an older build)
        let mut pv = serde_json::to_value(Params::default()).unwrap();
        if let Ok(s) = std::env::var("TIRE_PARAMS") {
            let o: serde_json::Value = serde_json::from_str(&s).unwrap();
            for (k, x) in o.as_object().unwrap() {
                pv[k] = x.clone();
            }
        }
        let p: Params = serde_json::from_value(pv).unwrap();
        let r0 = p.radius;
        let n = p.grid_nx * p.grid_ny;
        let uz: Vec<f64> = (0..n).map(|i| 4e-4 * ((i as f64 * 0.37).sin())).collect();
        let mut tire = Tire::new(p).unwrap();
        let mut inp = Inputs {
            hub_z: r0 - 0.0319,
            speed,
            drive_mode: mode,
            slip: k,
            ..Inputs::default()
        };
        if field {
            inp.surface_uz = Some(&uz);
        }
        tire.initialize(&inp).unwrap();
        let mut acc = 0xcbf29ce484222325u64;
        let (mut fz, mut fx) = (0.0, 0.0);
        for s in 0..steps {
            inp.hub_z = r0 - 0.0319 + 2e-4 * (s as f64 * 0.05).sin();
            inp.hub_vz = 2e-4 * 0.05 / 1e-4 * (s as f64 * 0.05).cos();
            let o = tire.advance(1e-4, &inp).unwrap();
            fz = o.hub_fz;
            fx = o.hub_fx;
            for v in [o.hub_fz, o.hub_fx, o.hub_my, o.omega, o.peak_pressure] {
                h(&mut acc, v);
            }
            for v in o.field.fz.iter().chain(&o.field.fx).chain(&o.field.fy) {
                h(&mut acc, *v);
            }
        }
        let c = tire.counters();
        println!(
            "{name:12} fz {fz:.15e} fx {fx:.15e} hash {acc:016x} evals/iter {:.1}",
            c.tread_evaluations as f64 / c.iterations as f64
        );
    }
}
