//! Start of a rolling run from the static equilibrium: hub forces over the first
//! steps (the start transient), free rolling or a slip k.
//! `cargo run --release -p tire_fem --example start_probe -- [speed] [free|k] [steps]`
//! (parameter overrides as JSON in `TIRE_PARAMS`, e.g. `{"preroll_time":0}`)
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let speed: f64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(30.0);
    let mode = args.get(2).cloned().unwrap_or_else(|| "free".into());
    let steps: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(300);
    let mut pv = serde_json::to_value(Params::default())?;
    if let Ok(s) = std::env::var("TIRE_PARAMS") {
        let o: serde_json::Value = serde_json::from_str(&s)?;
        for (k, x) in o.as_object().ok_or("object expected")? {
            pv[k] = x.clone();
        }
    }
    let p: Params = serde_json::from_value(pv)?;
    let r0 = p.radius;
    let mut tire = Tire::new(p)?;
    let (drive_mode, slip) = if mode == "free" {
        (DriveMode::Torque, 0.0)
    } else {
        (DriveMode::Slip, mode.parse()?)
    };
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed,
        drive_mode,
        slip,
        ..Inputs::default()
    };
    let c = std::time::Instant::now();
    let o = tire.initialize(&inp)?;
    println!("initialize {:.3} s wall", c.elapsed().as_secs_f64());
    println!(
        "t 0  Fz {:8.1}  Fx {:8.1}  omega {:.3}",
        o.hub_fz, o.hub_fx, o.omega
    );
    let (mut fxmax, mut fzmin, mut fzmax) = (0.0f64, f64::MAX, f64::MIN);
    for s in 1..=steps {
        let o = tire.advance(1e-4, &inp)?;
        fxmax = fxmax.max(o.hub_fx.abs());
        fzmin = fzmin.min(o.hub_fz);
        fzmax = fzmax.max(o.hub_fz);
        if s <= 10 || s % (steps / 20).max(1) == 0 {
            println!(
                "t {:.4}  Fz {:8.1}  Fx {:8.1}  My {:8.1}  omega {:.3}  k {:+.5}",
                s as f64 * 1e-4,
                o.hub_fz,
                o.hub_fx,
                o.hub_my,
                o.omega,
                o.slip
            );
        }
    }
    println!("max |Fx| {fxmax:.1} N, Fz {fzmin:.1} .. {fzmax:.1} N");
    let o = tire.outputs();
    println!("end: Fx {:.1} N, Fz {:.1} N", o.hub_fx, o.hub_fz);
    Ok(())
}
