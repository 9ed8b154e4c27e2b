//! Two-mass oscillator split into two units (in-process models): global error order of
//! explicit coupling with extrapolation 0/1/2, and iterative coupling with rollback.

use std::f64::consts::PI;

use master::coupling::{
    Algorithm, Connection, IterMethod, Master, Settings, Signal, System, VecObserver,
};
use master::unit::{OscillatorMass, Unit};

fn sig(name: &str, unit: usize, r: u32) -> Signal {
    Signal {
        name: name.into(),
        unit,
        refs: vec![r],
        len: 1,
        unit_name: String::new(),
        integer: false,
    }
}

/// m1 = m2 = 1, k1 = k3 = 4π², k12 = 16π², u1(0) = 1.
fn system() -> System {
    let k1 = 4.0 * PI * PI;
    let k12 = 16.0 * PI * PI;
    let a = OscillatorMass::new("mass1", 1.0, k1, 0.0, 1.0, 0.0);
    let b = OscillatorMass::new("mass2", 1.0, k1, k12, 0.0, 0.0);
    System {
        units: vec![Box::new(a) as Box<dyn Unit>, Box::new(b)],
        signals: vec![
            sig("mass1.x", 0, 8),
            sig("mass2.Fc", 1, 10),
            sig("mass2.x", 1, 8),
        ],
        connections: vec![
            Connection {
                signal: 1,
                unit: 0,
                refs: vec![6],
                factor: 1.0,
                offset: 0.0,
            },
            Connection {
                signal: 0,
                unit: 1,
                refs: vec![7],
                factor: 1.0,
                offset: 0.0,
            },
        ],
    }
}

fn exact(t: f64) -> (f64, f64) {
    let (a, b) = ((2.0 * PI * t).cos(), (6.0 * PI * t).cos());
    (0.5 * (a + b), 0.5 * (a - b))
}

fn max_error(set: Settings) -> (f64, master::coupling::Stats) {
    let mut m = Master::new(system(), set).unwrap();
    let mut obs = VecObserver::default();
    let stats = m.run(&mut obs).unwrap();
    let mut e: f64 = 0.0;
    for (t, v) in obs.t.iter().zip(&obs.v) {
        let (u1, u2) = exact(*t);
        e = e.max((v[0][0] - u1).abs()).max((v[2][0] - u2).abs());
    }
    assert!((obs.t.last().unwrap() - 1.0).abs() < 1e-12);
    (e, stats)
}

fn settings(h: f64, p: usize, alg: Algorithm) -> Settings {
    Settings {
        stop: 1.0,
        step: h,
        extrapolation: p,
        algorithm: alg,
        ..Default::default()
    }
}

fn measured_order(p: usize, alg: Algorithm) -> f64 {
    let hs = [1.0 / 400.0, 1.0 / 800.0, 1.0 / 1600.0];
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| max_error(settings(h, p, alg)).0)
        .collect();
    let o = (errs[1] / errs[2]).log2();
    eprintln!("{alg:?} order {p}: errors {errs:?} -> measured order {o:.3}");
    o
}

#[test]
fn jacobi_error_orders_match_extrapolation_order_plus_one() {
    for p in 0..=2 {
        let o = measured_order(p, Algorithm::Jacobi);
        assert!(
            (o - (p as f64 + 1.0)).abs() <= 0.2,
            "extrapolation {p}: measured order {o}"
        );
    }
}

#[test]
fn gauss_seidel_error_orders() {
    for p in 0..=2 {
        let o = measured_order(p, Algorithm::GaussSeidel);
        assert!(
            (o - (p as f64 + 1.0)).abs() <= 0.2,
            "extrapolation {p}: measured order {o}"
        );
    }
}

#[test]
fn iteration_converges_and_methods_agree() {
    let h = 1.0 / 200.0;
    let mut results = Vec::new();
    for (method, alg) in [
        (IterMethod::FixedPoint, Algorithm::Jacobi),
        (IterMethod::IqnIls, Algorithm::Jacobi),
        (IterMethod::Aitken, Algorithm::GaussSeidel),
        (IterMethod::IqnIls, Algorithm::GaussSeidel),
    ] {
        let mut set = settings(h, 2, alg);
        set.iteration = method;
        set.iter_abs = 1e-12;
        set.iter_rel = 1e-12;
        set.max_iterations = 200;
        let mut m = Master::new(system(), set).unwrap();
        let mut obs = VecObserver::default();
        let stats = m.run(&mut obs).unwrap();
        eprintln!(
            "{method:?}/{alg:?}: {} sweeps over {} steps, unconverged {}",
            stats.iterations, stats.steps, stats.unconverged_steps
        );
        assert_eq!(stats.unconverged_steps, 0, "{method:?} did not converge");
        results.push((stats.iterations, obs));
    }
    // all reach the same fixed point (the coupled discrete solution) to the tolerance
    for (_, o) in &results[1..] {
        for (a, b) in o.v.iter().zip(&results[0].1.v) {
            assert!((a[0][0] - b[0][0]).abs() < 1e-9 && (a[2][0] - b[2][0]).abs() < 1e-9);
        }
    }
    // quasi-Newton needs fewer sweeps than plain relaxation
    assert!(
        results[1].0 < results[0].0,
        "IQN-ILS {} vs fixed point {}",
        results[1].0,
        results[0].0
    );
    // the implicit (iterated) scheme is more accurate than the explicit one at this step
    let (e_explicit, _) = max_error(settings(h, 2, Algorithm::Jacobi));
    let mut e_impl: f64 = 0.0;
    for (t, v) in results[0].1.t.iter().zip(&results[0].1.v) {
        e_impl = e_impl.max((v[0][0] - exact(*t).0).abs());
    }
    eprintln!("max error explicit {e_explicit:.3e}, iterated {e_impl:.3e}");
    assert!(
        e_impl < e_explicit,
        "iterated {e_impl} vs explicit {e_explicit}"
    );
    // the iterated scheme converges to the monolithic solution at order 3 as h -> 0
    let iterated = |h: f64| {
        let mut set = settings(h, 2, Algorithm::Jacobi);
        set.iteration = IterMethod::IqnIls;
        set.iter_abs = 1e-13;
        set.iter_rel = 1e-13;
        max_error(set).0
    };
    let (e1, e2) = (iterated(1.0 / 200.0), iterated(1.0 / 400.0));
    let order = (e1 / e2).log2();
    eprintln!(
        "iterated IQN-ILS, interpolation order 2: errors {e1:.3e}, {e2:.3e}, order {order:.2}"
    );
    assert!((order - 3.0).abs() < 0.2, "order {order}");
}

#[test]
fn a_diverging_iteration_is_rolled_back_and_retried_smaller() {
    // Unrelaxed fixed-point iteration of the stiff split oscillator: at h = 0.25 s the
    // iteration map amplifies (k12 h² / 2m ≈ 4.9 > 1), so 50 sweeps would grow the iterate
    // by ~1e34 and hand it on as an unconverged step. The step must instead be abandoned
    // and halved: the run completes with every recorded value of the order of the initial
    // displacement (1 m), however coarse the accuracy at such steps.
    let mut set = settings(0.25, 0, Algorithm::Jacobi);
    set.iteration = IterMethod::FixedPoint;
    set.relaxation = 1.0;
    set.max_iterations = 50;
    set.iter_abs = 1e-10;
    set.iter_rel = 1e-10;
    let mut m = Master::new(system(), set).unwrap();
    let mut obs = VecObserver::default();
    let stats = m.run(&mut obs).unwrap();
    assert!(
        stats.diverged_iterations > 0 && stats.discarded >= stats.diverged_iterations,
        "diverged {}, discarded {}",
        stats.diverged_iterations,
        stats.discarded
    );
    assert!((stats.t_end - 1.0).abs() < 1e-12);
    let largest = obs
        .v
        .iter()
        .flat_map(|v| [v[0][0], v[2][0]])
        .fold(0.0f64, |a, x| {
            if x.is_finite() {
                a.max(x.abs())
            } else {
                f64::INFINITY
            }
        });
    assert!(largest < 1e3, "largest displacement {largest} m");
}

#[test]
fn an_iteration_that_diverges_at_every_step_fails_with_a_message() {
    // Over-relaxed (omega = 2.5: |1 - omega| > 1 whatever the step) the iteration can never
    // contract; the run must stop at h_min with the master's own message.
    let mut set = settings(0.01, 0, Algorithm::Jacobi);
    set.iteration = IterMethod::FixedPoint;
    set.relaxation = 2.5;
    set.iter_abs = 1e-12;
    set.iter_rel = 1e-12;
    set.h_min = 1e-4;
    let mut m = Master::new(system(), set).unwrap();
    let mut obs = VecObserver::default();
    let err = m.run(&mut obs).unwrap_err().to_string();
    assert!(err.contains("coupling iteration diverged"), "{err}");
}

#[test]
fn adaptive_step_control_tracks_tolerance_and_handles_discard() {
    let mut last: Option<(f64, u64)> = None;
    for tol in [1e-4, 1e-6] {
        let mut set = settings(1e-3, 1, Algorithm::Jacobi);
        set.adaptive = true;
        set.err_abs = tol;
        set.err_rel = tol;
        set.h_max = 0.05;
        let (e, st) = max_error(set);
        eprintln!(
            "adaptive tol {tol:e}: max error {e:.3e}, {} steps, {} rejected, h in [{:.2e}, {:.2e}]",
            st.steps, st.rejected, st.h_min_used, st.h_max_used
        );
        assert!(st.h_max_used > st.h_min_used, "the step must vary");
        if let Some((e_prev, n_prev)) = last {
            assert!(
                e < e_prev / 5.0,
                "tighter tolerance must reduce the error: {e} vs {e_prev}"
            );
            assert!(st.steps > n_prev);
        }
        last = Some((e, st.steps));
    }
    // a unit that discards steps larger than 2 ms: the controller backs off and finishes
    let mut sys = system();
    let mut m2 = OscillatorMass::new("mass2", 1.0, 4.0 * PI * PI, 16.0 * PI * PI, 0.0, 0.0);
    m2.discard_h = 2e-3;
    sys.units[1] = Box::new(m2);
    let mut set = settings(1e-2, 1, Algorithm::Jacobi);
    set.adaptive = true;
    set.err_abs = 1e-3;
    set.err_rel = 1e-3;
    let mut m = Master::new(sys, set).unwrap();
    let mut obs = VecObserver::default();
    let st = m.run(&mut obs).unwrap();
    assert!(
        st.discarded > 0 && st.h_max_used <= 2e-3 && (st.t_end - 1.0).abs() < 1e-12,
        "{st:?}"
    );
}

#[test]
fn adaptive_run_pinned_at_the_minimum_step_reaches_the_stop_time() {
    // An unreachable tolerance pins the step at h_min. After 1999 steps of 1e-5 s the clock
    // carries round-off, so the last remainder is h_min (1 + 6e-11): it must be accepted
    // (it cannot be reduced), not rejected forever (the seed 000 adaptive run stalled so).
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut set = settings(1e-3, 1, Algorithm::Jacobi);
        set.stop = 0.02;
        set.adaptive = true;
        set.err_abs = 1e-15;
        set.err_rel = 1e-15;
        set.h_min = 1e-5;
        let mut m = Master::new(system(), set).unwrap();
        let mut obs = VecObserver::default();
        let _ = tx.send(
            m.run(&mut obs)
                .map(|st| (st.t_end, st.h_min_used, st.steps)),
        );
    });
    let (t_end, h_min_used, steps) = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the adaptive run did not reach its stop time within 60 s")
        .unwrap();
    assert!(
        (t_end - 0.02).abs() < 1e-12 && h_min_used >= 1e-5 * (1.0 - 1e-9) && steps >= 2000,
        "t_end {t_end}, h_min_used {h_min_used}, {steps} steps"
    );
}

#[test]
fn parallel_jacobi_equals_serial() {
    let run = |threads: usize| {
        let mut set = settings(1.0 / 400.0, 2, Algorithm::Jacobi);
        set.threads = threads;
        let mut m = Master::new(system(), set).unwrap();
        let mut obs = VecObserver::default();
        m.run(&mut obs).unwrap();
        obs
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.t.len(), b.t.len());
    for (x, y) in a.v.iter().zip(&b.v) {
        assert_eq!(x, y, "threads must not change results");
    }
}
