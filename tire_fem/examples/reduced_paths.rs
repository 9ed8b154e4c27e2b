//! Accuracy and cost of the cheaper settings against the full model (reference:
//! default mesh 100 × 7, tread_sub 4, envelope solve, fixed point iterated to 1e-8 m,
//! i.e. `single_solve_tolerance = 0`; the default single-solve acceptance is one of
//! the variants). Each variant rolls the
//! same 0.05 s at 30 m/s from the static 5 kN equilibrium (free rolling and k = −1);
//! reported: max |ΔF_z| and |ΔF_x| of the hub forces over the run (relative to 5 kN),
//! the relative L2 difference of the F_z field at the end (per grid node, and summed
//! over 4 × 4-node blocks = 20 × 20 mm, the scale a DEM surface particle sees), and
//! the time-RMS of the field difference over every 10th step (per node and per
//! block), and the CPU time per step.
//! `cargo run --release -p tire_fem --example reduced_paths -- [speed] [duration] [variants]`
//! (variants: comma-separated numbers in the table order, e.g. `1,2,3`; default all)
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
    /// F_z field every 10th step (time-RMS comparison).
    fields: Vec<Vec<f64>>,
    cpu_per_step: f64,
}

/// Relative RMS difference over all sampled steps, per node or over b × b blocks.
fn field_rms(g: tire_fem::ContactGrid, a: &[Vec<f64>], r: &[Vec<f64>], b: usize) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (fa, fr) in a.iter().zip(r) {
        let e = field_diff(g, fa, fr, b);
        let (bx, by) = (g.nx.div_ceil(b), g.ny.div_ceil(b));
        let mut sr = vec![0.0; bx * by];
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                sr[(iy / b) * bx + ix / b] += fr[g.index(ix, iy)];
            }
        }
        let d: f64 = sr.iter().map(|y| y * y).sum();
        num += e * e * d;
        den += d;
    }
    (num / den).sqrt()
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
    let mut fields = Vec::new();
    let mut cpu_sum = 0.0;
    for s in 0..n {
        let c0 = cpu();
        let o = tire.advance(1e-4, &inp).expect("step");
        cpu_sum += cpu() - c0;
        fz.push(o.hub_fz);
        fx.push(o.hub_fx);
        if s % 10 == 9 {
            fields.push(o.field.fz.clone());
        }
    }
    let cpu_per_step = cpu_sum / n as f64;
    let c = tire.counters();
    eprintln!(
        "  (single-solve sub-steps {} of {}, solves per sub-step {:.2})",
        c.single_solve,
        c.substeps,
        c.iterations as f64 / c.substeps as f64
    );
    Run {
        fz,
        fx,
        field: tire.outputs().field.fz.clone(),
        fields,
        cpu_per_step,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let speed: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(30.0);
    let dur: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let n = (dur / 1e-4).round() as usize;
    // the reference and every variant but the single-solve ones iterate the fixed
    // point to `tolerance` (single_solve_tolerance = 0)
    let d = Params {
        single_solve_tolerance: 0.0,
        ..Params::default()
    };
    let variants: Vec<(&str, Params, bool)> = vec![
        ("reference (envelope solve)", d.clone(), true),
        ("iterated (circulant solve)", d.clone(), false),
        (
            "tolerance 1e-10",
            Params {
                tolerance: 1e-10,
                ..d.clone()
            },
            false,
        ),
        (
            "fast: max_iterations 1",
            Params {
                max_iterations: 1,
                ..d.clone()
            },
            false,
        ),
        (
            "default: single solve 1e-7",
            Params {
                single_solve_tolerance: 1e-7,
                ..d.clone()
            },
            false,
        ),
        (
            "single solve < 1e-8 m",
            Params {
                single_solve_tolerance: 1e-8,
                ..d.clone()
            },
            false,
        ),
        (
            "single solve < 3e-8 m",
            Params {
                single_solve_tolerance: 3e-8,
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
            "{:<28} {:>10} {:>10} {:>12} {:>12} {:>10} {:>10} {:>10} {:>10}",
            "variant",
            "cpu us/st",
            "RT factor",
            "max|dFz|/Fz",
            "max|dFx|/Fz",
            "field L2",
            "20mm L2",
            "field RMS",
            "20mm RMS"
        );
        let mut reference: Option<Run> = None;
        // optional third argument: comma-separated variant numbers to run (the
        // reference, number 0, always runs)
        let pick: Option<Vec<usize>> = args
            .get(3)
            .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect());
        for (iv, (name, p, env)) in variants.iter().enumerate() {
            if iv > 0 && pick.as_ref().is_some_and(|pk| !pk.contains(&iv)) {
                continue;
            }
            let r = run(p.clone(), *env, speed, slip, n);
            let g = tire_fem::ContactGrid {
                nx: p.grid_nx,
                ny: p.grid_ny,
                dx: p.grid_dx,
                dy: p.grid_dy,
            };
            let (efz, efx, efield, eblock, erms, erms4) = match &reference {
                None => (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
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
                        field_rms(g, &r.fields, &rf.fields, 1),
                        field_rms(g, &r.fields, &rf.fields, 4),
                    )
                }
            };
            println!(
                "{:<28} {:>10.1} {:>10.3} {:>12.2e} {:>12.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e}",
                name,
                r.cpu_per_step * 1e6,
                1e-4 / r.cpu_per_step,
                efz,
                efx,
                efield,
                eblock,
                erms,
                erms4
            );
            if reference.is_none() {
                reference = Some(r);
            }
        }
    }
}
