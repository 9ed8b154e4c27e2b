//! Free-rolling resistance at 5 kN on the rigid road: mean hub F_x/F_z over 0.03 s after
//! the pre-roll, for speeds given on the command line (default 10 20 30 m/s).
//! `TIRE_PARAMS='{"damp_radial":0}' cargo run --release -p tire_fem --example rr_probe -- 10 30`
use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut speeds: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    if speeds.is_empty() {
        speeds = vec![10.0, 20.0, 30.0];
    }
    let mut pv = serde_json::to_value(Params::default())?;
    if let Ok(s) = std::env::var("TIRE_PARAMS") {
        let o: serde_json::Value = serde_json::from_str(&s)?;
        for (k, x) in o.as_object().ok_or("object expected")? {
            pv[k] = x.clone();
        }
    }
    let p: Params = serde_json::from_value(pv)?;
    for v in speeds {
        let mut tire = Tire::new(p.clone())?;
        let inp = Inputs {
            hub_z: p.radius - 0.0319,
            speed: v,
            ..Inputs::default()
        };
        tire.initialize(&inp)?;
        let n = 300;
        let (mut fx, mut fz) = (0.0, 0.0);
        for _ in 0..n {
            let o = tire.advance(1e-4, &inp)?;
            fx += o.hub_fx / n as f64;
            fz += o.hub_fz / n as f64;
        }
        println!(
            "v = {v:5.1} m/s: F_z = {fz:7.1} N, F_x = {fx:8.2} N, F_x/F_z = {:+.3} %",
            100.0 * fx / fz
        );
    }
    Ok(())
}
