//! Rolling run on a rigid flat road: static equilibrium at 5 kN, then free rolling or
//! braking at a given speed. Prints forces, spin, patch and cost per macro step.
//! `cargo run --release -p tire_fem --example rolling -- [speed m/s] [slip|free] [duration s] [macro step s]`
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let speed: f64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(10.0);
    let mode = args.get(2).cloned().unwrap_or_else(|| "free".into());
    let dur: f64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0.1);
    let dt: f64 = args.get(4).map(|s| s.parse()).transpose()?.unwrap_or(1e-4);
    let p = Params::default();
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
    let o = tire.initialize(&inp)?;
    println!(
        "static: Fz {:.1} N, patch {:.1} mm",
        o.hub_fz,
        o.patch_length * 1e3
    );
    let n = (dur / dt).round() as usize;
    let t = std::time::Instant::now();
    for s in 1..=n {
        let o = tire.advance(dt, &inp)?;
        if s % (n / 20).max(1) == 0 {
            println!(
                "t {:.4}  Fz {:8.1}  Fx {:8.1}  grid Fx {:8.1} Fz {:8.1}  omega {:7.3}  k {:+.4}  Mrr {:6.2}  len {:5.1} mm  pts {}",
                s as f64 * dt,
                o.hub_fz,
                o.hub_fx,
                o.contact_force[0],
                o.contact_force[2],
                o.omega,
                o.slip,
                o.rolling_resistance_moment,
                o.patch_length * 1e3,
                o.contact_points
            );
        }
    }
    let el = t.elapsed().as_secs_f64();
    let c = tire.counters();
    println!(
        "{} steps in {:.3} s: {:.1} us/step, realtime factor {:.3}; iterations/substep {:.2}",
        n,
        el,
        el / n as f64 * 1e6,
        dur / el,
        c.iterations as f64 / c.substeps as f64
    );
    println!("{c:?}");
    Ok(())
}
