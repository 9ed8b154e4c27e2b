//! Dynamic vertical stiffness and damping: the hub oscillates z = z0 + A sin ωt about
//! the 5 kN equilibrium (standing or rolling); Fz(t) is fitted to
//! F0 + K A sin ωt + c A ω cos ωt over whole periods.
//! `cargo run --release -p tire_fem --example hub_shaker -- [freq Hz] [speed m/s]`
//! (parameter overrides as JSON in `TIRE_PARAMS`)
use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let f: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(10.0);
    let v: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(0.0);
    let mut pv = serde_json::to_value(Params::default())?;
    if let Ok(s) = std::env::var("TIRE_PARAMS") {
        let o: serde_json::Value = serde_json::from_str(&s)?;
        for (k, x) in o.as_object().ok_or("object expected")? {
            pv[k] = x.clone();
        }
    }
    let p: Params = serde_json::from_value(pv)?;
    let z0 = p.radius - 0.0319;
    let mut tire = Tire::new(p)?;
    let base = Inputs {
        hub_z: z0,
        speed: v,
        ..Inputs::default()
    };
    tire.initialize(&base)?;
    let dt = 1e-4;
    let a = 1e-3;
    let w = std::f64::consts::TAU * f;
    let per = (1.0 / f / dt).round() as usize;
    let (skip, meas) = (2 * per, 3 * per);
    let (mut s0, mut ss, mut sc) = (0.0, 0.0, 0.0);
    for s in 1..=(skip + meas) {
        let t = s as f64 * dt;
        let inp = Inputs {
            hub_z: z0 - a * (w * t).sin(),
            hub_vz: -a * w * (w * t).cos(),
            ..base
        };
        let fz = tire.advance(dt, &inp)?.hub_fz;
        if s > skip {
            s0 += fz / meas as f64;
            // compression δ = A sin ωt
            ss += 2.0 * fz * (w * t).sin() / meas as f64;
            sc += 2.0 * fz * (w * t).cos() / meas as f64;
        }
    }
    println!(
        "f = {f} Hz, v = {v} m/s: F0 = {s0:.1} N, K_dyn = {:.1} kN/m, c = {:.0} N·s/m",
        ss / a / 1e3,
        sc / (a * w)
    );
    Ok(())
}
