//! The single-solve acceptance (`single_solve_tolerance`, the default) against the fully
//! iterated fixed point (`single_solve_tolerance = 0`) at 30 m/s: same hub forces and
//! contact field to well below the 0.5 % accuracy budget in free rolling (most
//! sub-steps really take one solve) and under a braking torque; a sliding (locked)
//! wheel is always iterated.
use tire_fem::{DriveMode, Inputs, Params, Tire};

struct Run {
    fz: Vec<f64>,
    fx: Vec<f64>,
    field: Vec<Vec<f64>>,
    single: u64,
    substeps: u64,
}

fn run(single: f64, slip: Option<f64>, torque: f64, steps: usize) -> Run {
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
        drive_torque: torque,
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

/// Compares the default with the iterated run; `min_single` = least fraction of
/// sub-steps that must have been accepted after one solve.
fn compare(slip: Option<f64>, torque: f64, force_bound: f64, field_bound: f64, min_single: f64) {
    let steps = 200;
    let full = run(0.0, slip, torque, steps);
    let fast = run(
        Params::default().single_solve_tolerance,
        slip,
        torque,
        steps,
    );
    assert_eq!(full.single, 0);
    println!(
        "{} of {} sub-steps with one solve",
        fast.single, fast.substeps
    );
    assert!(
        fast.single as f64 >= min_single * fast.substeps as f64,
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
    println!("{slip:?} {torque} N·m: dFz {dfz:.2e} dFx {dfx:.2e} field RMS {dfield:.2e} (of F_z)");
    assert!(dfz < force_bound && dfx < force_bound, "{dfz:e} {dfx:e}");
    assert!(dfield < field_bound, "{dfield:e}");
}

#[test]
fn single_solve_free_rolling_matches_the_iterated_fixed_point() {
    // measured 7.7e-5 / 5.5e-4 of F_z and 2.7e-3 field RMS over 0.05 s
    compare(None, 0.0, 2e-3, 5e-3, 0.9);
}

#[test]
fn single_solve_under_braking_torque_matches_the_iterated_fixed_point() {
    // −900 N·m: > 10 % of the points slide, so the sub-steps are iterated (measured
    // 2e-5: the runs differ only by single-solve steps of the pre-roll)
    compare(None, -900.0, 2e-3, 5e-3, 0.0);
}

#[test]
fn locked_wheel_is_iterated_because_it_slides() {
    // every contact point slides: the acceptance is off, the runs are the same
    compare(Some(-1.0), 0.0, 1e-9, 1e-9, 0.0);
}
