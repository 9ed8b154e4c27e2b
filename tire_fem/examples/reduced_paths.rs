//! Accuracy and cost of the cheaper settings against the full model (reference:
//! default mesh 100 × 7, tread_sub 4, fixed point to 1e-8 m). Each variant rolls the
//! same 0.05 s at 30 m/s from the static 5 kN equilibrium (free rolling and k = −1);
//! reported: max |ΔF_z| and |ΔF_x| of the hub forces over the run (relative to 5 kN),
//! the relative L2 difference of the F_z field at the end (per grid node, and summed
//! over 4 × 4-node blocks = 20 × 20 mm, the scale a DEM surface particle sees), and
//! the CPU time per step.
//! `cargo run --release -p tire_fem --example reduced_paths -- [speed] [duration]`
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Relative L2 difference of two fields, per node or summed over b × b node blocks.
fn field_diff(g: tire_fem::ContactGrid, a: &[f64], r: &[f64], b: usize) -> f64 {
    let (bx, by) = (g.nx.div_ceil(b), g.ny.div_ceil(b));
    let (mut sa, mut sr) = (vec![0.0; bx * by], vec![0.0; bx * by]);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let k = (iy / b) * bx + ix / b;
            sa[k] += a[g.index(ix, iy)];
            sr[k] += r[g.index(ix, iy)];
        }
    }
    let num: f64 = sa.iter().zip(&sr).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = sr.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

struct Run {
    fz: Vec<f64>,
    fx: Vec<f64>,
    field: Vec<f64>,
    cpu_per_step: f64,
}

fn run(p: Params, envelope: bool, speed: f64, slip: Option<f64>, n: usize) -> Run {
    let r0 = p.radius;
    let mut tire = Tire::new(p).expect("params");
    tire.use_envelope_solver(envelope);
    let (drive_mode, k) = slip.map_or((DriveMode::Torque, 0.0), |k| (DriveMode::Slip, k));
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed,
        drive_mode,
        slip: k,
        ..Inputs::default()
    };
    tire.initialize(&inp).expect("initialize");
    let (mut fz, mut fx) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let c0 = cpu();
    for _ in 0..n {
        let o = tire.advance(1e-4, &inp).expect("step");
        fz.push(o.hub_fz);
        fx.push(o.hub_fx);
    }
    let cpu_per_step = (cpu() - c0) / n as f64;
    Run {
        fz,
        fx,
        field: tire.outputs().field.fz.clone(),
        cpu_per_step,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let speed: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(30.0);
    let dur: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let n = (dur / 1e-4).round() as usize;
    let d = Params::default();
    let variants: Vec<(&str, Params, bool)> = vec![
        ("reference (envelope solve)", d.clone(), true),
        ("default (circulant solve)", d.clone(), false),
        (
            "fast: max_iterations 1",
            Params {
                max_iterations: 1,
                ..d.clone()
            },
            false,
        ),
        (
            "tread_sub 2",
            Params {
                tread_sub: 2,
                ..d.clone()
            },
            false,
        ),
        (
            "fast + tread_sub 2",
            Params {
                max_iterations: 1,
                tread_sub: 2,
                ..d.clone()
            },
            false,
        ),
        (
            "mesh 50x5",
            Params {
                n_circ: 50,
                n_lat: 5,
                ..d.clone()
            },
            false,
        ),
        (
            "mesh 50x5 fast",
            Params {
                n_circ: 50,
                n_lat: 5,
                max_iterations: 1,
                ..d.clone()
            },
            false,
        ),
    ];
    println!("speed {speed} m/s, {dur} s, macro step 1e-4 s; errors vs the reference run");
    for slip in [None, Some(-1.0)] {
        println!(
            "--- {}",
            slip.map_or("free rolling".into(), |k| format!("slip k = {k}"))
        );
        println!(
            "{:<28} {:>10} {:>10} {:>12} {:>12} {:>10} {:>10}",
            "variant",
            "cpu us/st",
            "RT factor",
            "max|dFz|/Fz",
            "max|dFx|/Fz",
            "field L2",
            "20mm L2"
        );
        let mut reference: Option<Run> = None;
        for (name, p, env) in &variants {
            let r = run(p.clone(), *env, speed, slip, n);
            let g = tire_fem::ContactGrid {
                nx: p.grid_nx,
                ny: p.grid_ny,
                dx: p.grid_dx,
                dy: p.grid_dy,
            };
            let (efz, efx, efield, eblock) = match &reference {
                None => (0.0, 0.0, 0.0, 0.0),
                Some(rf) => {
                    let m = |a: &[f64], b: &[f64]| {
                        a.iter()
                            .zip(b)
                            .map(|(x, y)| (x - y).abs())
                            .fold(0.0, f64::max)
                            / 5000.0
                    };
                    (
                        m(&r.fz, &rf.fz),
                        m(&r.fx, &rf.fx),
                        field_diff(g, &r.field, &rf.field, 1),
                        field_diff(g, &r.field, &rf.field, 4),
                    )
                }
            };
            println!(
                "{:<28} {:>10.1} {:>10.3} {:>12.2e} {:>12.2e} {:>10.2e} {:>10.2e}",
                name,
                r.cpu_per_step * 1e6,
                1e-4 / r.cpu_per_step,
                efz,
                efx,
                efield,
                eblock
            );
            if reference.is_none() {
                reference = Some(r);
            }
        }
    }
}
