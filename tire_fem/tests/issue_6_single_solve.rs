//! The single-solve acceptance (`single_solve_tolerance`, the default) against the fully
//! iterated fixed point (`single_solve_tolerance = 0`): same hub forces and contact field
//! to well below the 0.5 % accuracy budget, free rolling and locked wheel at 30 m/s,
//! and most sub-steps really take one solve.
use tire_fem::{DriveMode, Inputs, Params, Tire};

struct Run {
    fz: Vec<f64>,
    fx: Vec<f64>,
    field: Vec<Vec<f64>>,
    single: u64,
    substeps: u64,
}

fn run(single: f64, slip: Option<f64>, steps: usize) -> Run {
    let p = Params {
        single_solve_tolerance: single,
        ..Params::default()
    };
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed: 30.0,
        drive_mode: if slip.is_some() {
            DriveMode::Slip
        } else {
            DriveMode::Torque
        },
        slip: slip.unwrap_or(0.0),
        ..Inputs::default()
    };
    tire.initialize(&inp).unwrap();
    let c0 = *tire.counters();
    let mut r = Run {
        fz: vec![],
        fx: vec![],
        field: vec![],
        single: 0,
        substeps: 0,
    };
    for s in 0..steps {
        let o = tire.advance(1e-4, &inp).unwrap();
        r.fz.push(o.hub_fz);
        r.fx.push(o.hub_fx);
        if s % 10 == 9 {
            r.field.push(o.field.fz.clone());
        }
    }
    let c = tire.counters();
    r.single = c.single_solve - c0.single_solve;
    r.substeps = c.substeps - c0.substeps;
    r
}

fn compare(slip: Option<f64>, force_bound: f64, field_bound: f64) {
    let steps = 200;
    let full = run(0.0, slip, steps);
    let fast = run(Params::default().single_solve_tolerance, slip, steps);
    assert_eq!(full.single, 0);
    assert!(
        fast.single * 10 > fast.substeps * 9,
        "{} of {} sub-steps with one solve",
        fast.single,
        fast.substeps
    );
    let max_diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let dfz = max_diff(&fast.fz, &full.fz) / 5000.0;
    let dfx = max_diff(&fast.fx, &full.fx) / 5000.0;
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in fast.field.iter().zip(&full.field) {
        num += a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
        den += b.iter().map(|y| y * y).sum::<f64>();
    }
    let dfield = (num / den).sqrt();
    println!("{slip:?}: dFz {dfz:.2e} dFx {dfx:.2e} field RMS {dfield:.2e} (of F_z)");
    assert!(dfz < force_bound && dfx < force_bound, "{dfz:e} {dfx:e}");
    assert!(dfield < field_bound, "{dfield:e}");
    // and the runs are not trivially the same
    assert!(dfz > 0.0 || dfield > 0.0);
}

#[test]
fn single_solve_free_rolling_matches_the_iterated_fixed_point() {
    // measured 1.1e-4 / 4.7e-4 of F_z and 2.6e-3 field RMS over 0.05 s
    compare(None, 2e-3, 5e-3);
}

#[test]
fn single_solve_locked_wheel_matches_the_iterated_fixed_point() {
    // measured 5e-6 / 1.1e-5 and 2.5e-5
    compare(Some(-1.0), 2e-4, 1e-3);
}
