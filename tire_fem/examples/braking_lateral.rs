//! Lateral contact stresses under braking (seed 000 Fig. 4c/d): Σ|F_y| per rib over
//! time after the brake is applied, for free rolling, partial braking and the locked
//! wheel. `cargo run --release -p tire_fem --example braking_lateral -- [speed]`
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn per_rib(tire: &Tire) -> (Vec<f64>, Vec<f64>, usize, usize) {
    let p = tire.params();
    let (ribs, cpr) = (p.ribs, p.tread_cols_per_rib);
    let mut fyabs = vec![0.0; ribs];
    let mut fz = vec![0.0; ribs];
    let (mut n, mut sliding) = (0, 0);
    for c in tire.contact_points() {
        let r = c.column / cpr;
        fyabs[r] += c.force[1].abs();
        fz[r] += c.force[2];
        n += 1;
        sliding += c.sliding as usize;
    }
    (fyabs, fz, n, sliding)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let speed: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(10.0);
    let p = Params::default();
    let r0 = p.radius;
    println!("speed {speed} m/s, 5 kN; brake applied at t = 0 from free rolling (0.03 s)");
    for slip in [None, Some(-0.05), Some(-0.2), Some(-1.0)] {
        let mut tire = Tire::new(p.clone())?;
        let free = Inputs {
            hub_z: r0 - 0.0319,
            speed,
            ..Inputs::default()
        };
        tire.initialize(&free)?;
        for _ in 0..300 {
            tire.advance(1e-4, &free)?;
        }
        let inp = match slip {
            None => free,
            Some(k) => Inputs {
                drive_mode: DriveMode::Slip,
                slip: k,
                ..free
            },
        };
        let mut t = 0.0;
        for t_rep in [0.001, 0.003, 0.01, 0.03, 0.1] {
            while t < t_rep - 1e-9 {
                tire.advance(1e-4, &inp)?;
                t += 1e-4;
            }
            let (fy, _fz, n, sl) = per_rib(&tire);
            let o = tire.outputs();
            println!(
                "k {:>6}  t {:.3} s  Fx/Fz {:+.3}  Σ|Fy| per rib [N] {:?}  sliding {}/{}",
                slip.map_or("free".to_string(), |k| format!("{k}")),
                t,
                o.hub_fx / o.hub_fz,
                fy.iter().map(|v| v.round()).collect::<Vec<_>>(),
                sl,
                n
            );
        }
    }
    Ok(())
}
