//! The quarter car split at the tire: the quartercar kernel in external-force mode (one
//! unit) + a point-contact tire spring (another unit), coupled by the master, against the
//! monolithic exact solution. Prints the error-vs-macro-step table and the measured
//! Jacobi stability limit per extrapolation order.

use master::Result;
use master::coupling::{Algorithm, Connection, Master, Settings, Signal, System, VecObserver};
use master::ffi::StepOutcome;
use master::unit::{TireSpring, Unit};
use quartercar::{Params, QuarterCar, RoadSpec, TireMode};

/// Chassis + wheel, hub force in (ref 1, N, total upward on the wheel); outputs
/// 2 = z1, 3 = ż1, 4 = z2.
struct Chassis {
    qc: QuarterCar,
    saved: Vec<QuarterCar>,
}

impl Unit for Chassis {
    fn name(&self) -> &str {
        "chassis"
    }
    fn enter_initialization(&mut self, _: f64, _: Option<f64>, _: Option<f64>) -> Result<()> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<()> {
        Ok(())
    }
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()> {
        assert_eq!(refs, &[1]);
        self.qc.set_hub_force(vals[0]);
        Ok(())
    }
    fn get_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()> {
        let s = self.qc.state();
        for (r, o) in refs.iter().zip(out.iter_mut()) {
            *o = match r {
                2 => s[0],
                3 => s[1],
                4 => s[2],
                _ => f64::NAN,
            };
        }
        Ok(())
    }
    fn set_input_derivatives(&mut self, _: &[u32], _: i32, _: &[f64]) -> Result<()> {
        Err(master::Error::Usage("no interpolation".into()))
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepOutcome> {
        self.qc.step(h);
        Ok(StepOutcome::Done)
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self, slot: usize) -> Result<()> {
        if self.saved.len() <= slot {
            self.saved.resize(slot + 1, self.qc.clone());
        }
        self.saved[slot] = self.qc.clone();
        Ok(())
    }
    fn restore_state(&mut self, slot: usize) -> Result<()> {
        self.qc = self.saved[slot].clone();
        Ok(())
    }
    fn terminate(&mut self) -> Result<()> {
        Ok(())
    }
}

const Z1_0: f64 = 0.01;

fn system() -> System {
    let p = Params::default();
    let mut qc = QuarterCar::new(p, TireMode::External, 20.0, 0.0, RoadSpec::Flat).unwrap();
    qc.set_state([Z1_0, 0.0, 0.0, 0.0]);
    let sig = |name: &str, unit, r| Signal {
        name: name.into(),
        unit,
        refs: vec![r],
        len: 1,
        unit_name: String::new(),
        integer: false,
    };
    System {
        units: vec![
            Box::new(Chassis {
                qc,
                saved: Vec::new(),
            }),
            Box::new(TireSpring {
                static_load: p.static_load(),
                kt: p.kt,
                ct: p.ct,
                road: 0.0,
                z: [Z1_0, 0.0],
            }),
        ],
        signals: vec![
            sig("z1", 0, 2),
            sig("z1_dot", 0, 3),
            sig("z2", 0, 4),
            sig("Fz", 1, 3),
        ],
        connections: vec![
            Connection {
                signal: 3,
                unit: 0,
                refs: vec![1],
                factor: 1.0,
                offset: 0.0,
            },
            Connection {
                signal: 0,
                unit: 1,
                refs: vec![1],
                factor: 1.0,
                offset: 0.0,
            },
            Connection {
                signal: 1,
                unit: 1,
                refs: vec![2],
                factor: 1.0,
                offset: 0.0,
            },
        ],
    }
}

/// Monolithic exact solution (internal tire) at t = k h.
fn monolithic(h: f64, n: usize) -> Vec<[f64; 4]> {
    let mut qc = QuarterCar::new(
        Params::default(),
        TireMode::Internal,
        20.0,
        0.0,
        RoadSpec::Flat,
    )
    .unwrap();
    qc.set_state([Z1_0, 0.0, 0.0, 0.0]);
    let mut out = vec![qc.state()];
    for _ in 0..n {
        qc.step(h);
        out.push(qc.state());
    }
    out
}

fn run(h: f64, p: usize, stop: f64) -> Option<VecObserver> {
    let set = Settings {
        stop,
        step: h,
        extrapolation: p,
        algorithm: Algorithm::Jacobi,
        retry_discard: false,
        ..Default::default()
    };
    let mut m = Master::new(system(), set).ok()?;
    let mut obs = VecObserver::default();
    m.run(&mut obs).ok()?;
    Some(obs)
}

fn max_error(h: f64, p: usize) -> f64 {
    let stop = 1.0;
    let obs = run(h, p, stop).unwrap();
    let exact = monolithic(h, obs.t.len() - 1);
    let mut e: f64 = 0.0;
    for (v, x) in obs.v.iter().zip(&exact) {
        e = e.max((v[0][0] - x[0]).abs()).max((v[2][0] - x[2]).abs());
    }
    e / Z1_0
}

/// Unstable when the wheel amplitude over the last quarter of a 4 s run exceeds the
/// initial one (a stable run has decayed by orders of magnitude by then).
fn unstable(h: f64, p: usize) -> bool {
    let stop = 4.0;
    match run(h, p, stop) {
        None => true,
        Some(obs) => {
            let n = obs.t.len();
            obs.v[n * 3 / 4..]
                .iter()
                .any(|v| v[0][0].is_nan() || v[0][0].abs() >= Z1_0)
        }
    }
}

fn stability_limit(p: usize) -> f64 {
    // scan in 1 ms, then bisect to 0.05 ms
    let mut lo = 1e-3;
    let mut hi = None;
    for k in 2..=80 {
        let h = k as f64 * 1e-3;
        if unstable(h, p) {
            hi = Some(h);
            break;
        }
        lo = h;
    }
    let mut hi = hi.expect("no instability below 80 ms");
    while hi - lo > 5e-5 {
        let mid = 0.5 * (lo + hi);
        if unstable(mid, p) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn split_quarter_car_error_table_and_jacobi_stability_limits() {
    let hs = [4e-3, 2e-3, 1e-3, 5e-4];
    eprintln!(
        "relative max error of z1, z2 vs the monolithic exact solution (t in [0, 1] s, z1(0) = 1 cm)"
    );
    eprintln!(
        "{:>10} {:>12} {:>12} {:>12}",
        "h [ms]", "order 0", "order 1", "order 2"
    );
    let table: Vec<[f64; 3]> = hs
        .iter()
        .map(|&h| [0, 1, 2].map(|p| max_error(h, p)))
        .collect();
    for (h, row) in hs.iter().zip(&table) {
        eprintln!(
            "{:>10.2} {:>12.3e} {:>12.3e} {:>12.3e}",
            h * 1e3,
            row[0],
            row[1],
            row[2]
        );
    }
    #[allow(clippy::needless_range_loop)]
    for p in 0..3 {
        let o = (table[2][p] / table[3][p]).log2();
        eprintln!("observed order, extrapolation {p}: {o:.2}");
        // held (non-interpolated) inputs: order 1 for p = 0, 2 for p = 1, at least 2 for p = 2
        match p {
            0 => assert!((o - 1.0).abs() < 0.25, "extrapolation 0: order {o}"),
            1 => assert!((o - 2.0).abs() < 0.25, "extrapolation 1: order {o}"),
            _ => assert!(o > 1.8, "extrapolation 2: order {o}"),
        }
    }
    for row in &table {
        assert!(row[2] < row[1] && row[1] < row[0], "{row:?}");
    }
    let theory = [31.0, 25.0, 22.0];
    eprintln!("Jacobi stability limit (ms): measured vs the brief's theoretical figure");
    let mut lim = [0.0; 3];
    for (p, l) in lim.iter_mut().enumerate() {
        *l = stability_limit(p) * 1e3;
        eprintln!(
            "  extrapolation {p}: measured {:.2} ms, theoretical ~{:.0} ms",
            *l, theory[p]
        );
    }
    // stable just below, unstable just above, and the limit shrinks with the order
    for (p, l) in lim.iter().enumerate() {
        assert!(!unstable(0.95 * l * 1e-3, p) && unstable(1.05 * l * 1e-3, p));
    }
    assert!(lim[0] > lim[1] && lim[1] > lim[2], "{lim:?}");
}

/// Monolithic exact solution at the given (increasing) times.
fn monolithic_at(times: &[f64]) -> Vec<[f64; 4]> {
    let mut qc = QuarterCar::new(
        Params::default(),
        TireMode::Internal,
        20.0,
        0.0,
        RoadSpec::Flat,
    )
    .unwrap();
    qc.set_state([Z1_0, 0.0, 0.0, 0.0]);
    let mut t = 0.0;
    times
        .iter()
        .map(|&ti| {
            if ti > t {
                qc.step(ti - t);
                t = ti;
            }
            qc.state()
        })
        .collect()
}

#[test]
fn adaptive_step_on_the_tire_power_bond_ecco_style() {
    let mut last: Option<(f64, u64)> = None;
    for tol in [1e-1, 1e-3] {
        let set = Settings {
            stop: 1.0,
            step: 1e-3,
            extrapolation: 1,
            adaptive: true,
            h_max: 0.02,
            error_estimate: master::coupling::ErrorEstimate::Energy,
            // bond: tire force Fz (signal 3) into the chassis, wheel velocity (signal 1) back
            power_bonds: vec![(3, 1)],
            power_abs: tol,
            power_rel: tol,
            ..Default::default()
        };
        let mut m = Master::new(system(), set).unwrap();
        let mut obs = VecObserver::default();
        let st = m.run(&mut obs).unwrap();
        let exact = monolithic_at(&obs.t);
        let e = obs
            .v
            .iter()
            .zip(&exact)
            .map(|(v, x)| (v[0][0] - x[0]).abs().max((v[2][0] - x[2]).abs()))
            .fold(0.0, f64::max)
            / Z1_0;
        eprintln!(
            "power tol {tol:e}: {} steps, {} rejected, h in [{:.2e}, {:.2e}] s, max |dP| = {:.3e} W, rel. error {e:.3e}",
            st.steps, st.rejected, st.h_min_used, st.h_max_used, st.max_power_residual
        );
        assert!(st.h_max_used > 2.0 * st.h_min_used, "the step must adapt");
        if let Some((e_prev, n_prev)) = last {
            assert!(
                e < e_prev && st.steps > n_prev,
                "tighter power tolerance: error {e} vs {e_prev}"
            );
        }
        last = Some((e, st.steps));
    }
}
