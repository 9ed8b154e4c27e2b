//! Longitudinal slip sweep at 5 kN / 10 m/s on a rigid road: Fx(k), Fx/Fz, sliding
//! fraction of the patch. `cargo run --release -p tire_fem --example slip_sweep`
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Params::default();
    let r0 = p.radius;
    println!("r_w = {:.4} m (automatic)", p.effective_rolling_radius());
    println!(
        "{:>8} {:>10} {:>10} {:>8} {:>9}",
        "k", "Fx_N", "Fz_N", "Fx/Fz", "sliding"
    );
    for k in [
        -1.0, -0.3, -0.1, -0.05, -0.02, -0.01, -0.004, 0.0, 0.004, 0.01, 0.02, 0.05, 0.1,
    ] {
        let mut tire = Tire::new(p.clone())?;
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed: 10.0,
            drive_mode: DriveMode::Slip,
            slip: k,
            ..Inputs::default()
        };
        tire.initialize(&inp)?;
        let (mut fx, mut fz) = (0.0, 0.0);
        let n = 500;
        for s in 0..n {
            let o = tire.advance(1e-4, &inp)?;
            if s >= n - 200 {
                fx += -o.contact_force[0] / 200.0;
                fz += -o.contact_force[2] / 200.0;
            }
        }
        let pts: Vec<_> = tire.contact_points().collect();
        let sl = pts.iter().filter(|c| c.sliding).count() as f64 / pts.len() as f64;
        println!(
            "{k:>8.3} {fx:>10.1} {fz:>10.1} {:>8.4} {:>9.2}",
            fx / fz,
            sl
        );
    }
    Ok(())
}
