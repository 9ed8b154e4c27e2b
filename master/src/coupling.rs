//! Co-simulation algorithms over [`Unit`]s: Jacobi and Gauss-Seidel at fixed or adaptive
//! macro steps, input extrapolation of order 0/1/2, and iterative coupling with rollback
//! (fixed point, Aitken, IQN-ILS).
//!
//! Signals are the outputs the scene needs (connected or recorded); only those are read.
//! Each connection is `input = factor * output + offset` (units and LinearTransformation
//! folded together). Within a step every coupling signal is a polynomial
//! `p(s) = c0 + c1 s + c2 s²/2`, `s ∈ [0, h]`, built by Newton interpolation through the
//! last accepted points (explicit) and, when iterating, the current guess at `t + h`.
//! Units that interpolate inputs get `c0` and the derivatives `c1`, `c2`; the others get
//! the constant `p(h/2)` (so order 2 is the highest attainable for them).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::ffi::StepOutcome;
use crate::unit::Unit;

/// Macro-step scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Algorithm {
    /// All units step in parallel from the same extrapolated inputs.
    Jacobi,
    /// Units step in order; later units see earlier units' new outputs.
    GaussSeidel,
}

/// Iteration within a macro step (with rollback through saved FMU states).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum IterMethod {
    /// No iteration (explicit coupling).
    None,
    /// Plain fixed point with constant relaxation.
    FixedPoint,
    /// Fixed point with Aitken's dynamic relaxation.
    Aitken,
    /// Interface quasi-Newton with inverse Jacobian from a least-squares fit (IQN-ILS).
    IqnIls,
}

/// What the adaptive step controller measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ErrorEstimate {
    /// Extrapolated vs computed coupling values at the step end.
    Extrapolation,
    /// Power residual on declared power bonds (ECCO-style).
    Energy,
    /// The larger of both.
    Both,
}

/// Run settings (scene annotation and CLI); see master/README.md for defaults.
#[derive(Debug, Clone, Serialize)]
pub struct Settings {
    /// Start time (s).
    pub start: f64,
    /// Stop time (s).
    pub stop: f64,
    /// Macro step (s); the initial step when adaptive.
    pub step: f64,
    /// Jacobi or Gauss-Seidel.
    pub algorithm: Algorithm,
    /// Input extrapolation order 0, 1 or 2.
    pub extrapolation: usize,
    /// Iteration method.
    pub iteration: IterMethod,
    /// Iteration converged when |r_i| <= iter_abs + iter_rel |y_i| for every element.
    pub iter_abs: f64,
    /// See `iter_abs`.
    pub iter_rel: f64,
    /// Iteration cap per macro step.
    pub max_iterations: usize,
    /// Initial (and, for FixedPoint, constant) relaxation factor.
    pub relaxation: f64,
    /// Adaptive macro step.
    pub adaptive: bool,
    /// Adaptive: accept when max |y - p(h)| / (abs + rel |y|) <= 1.
    pub err_abs: f64,
    /// See `err_abs`.
    pub err_rel: f64,
    /// Smallest macro step (s).
    pub h_min: f64,
    /// Largest macro step (s).
    pub h_max: f64,
    /// Tolerance passed to the FMUs, if any.
    pub fmu_tolerance: Option<f64>,
    /// Retry a Discarded step at half size (needs saved states every step).
    pub retry_discard: bool,
    /// Start extrapolation order 2 with one iterated step (needs rollback).
    pub consistent_start: bool,
    /// Gauss-Seidel order (unit indices); default: from the connection graph.
    pub gs_order: Option<Vec<usize>>,
    /// Record every `record_every`-th accepted step (1 = all).
    pub record_every: usize,
    /// At every accepted point, set the inputs from the new outputs and re-read the
    /// outputs, so direct-feedthrough outputs are consistent with the inputs the next
    /// step starts from (no artificial one-step delay through algebraic units). Off =
    /// the classic Jacobi of libcosim (outputs read right after the step). Always on
    /// with adaptive steps.
    pub refresh_outputs: bool,
    /// Threads for the units' `doStep` in explicit Jacobi steps (1 = serial).
    pub threads: usize,
    /// Power bonds (force signal, velocity signal): the force flows from one unit to the
    /// other, the velocity back. Their power residual `p_F·y_v − y_F·p_v` (extrapolated
    /// times computed, both sides of the bond) is an energy-based error estimate.
    pub power_bonds: Vec<(usize, usize)>,
    /// Power residual accepted when `|δP| <= power_abs + power_rel · |y_F · y_v|` (W).
    pub power_abs: f64,
    /// See `power_abs`.
    pub power_rel: f64,
    /// Error estimate of the adaptive controller.
    pub error_estimate: ErrorEstimate,
    /// Largest magnitude any coupling signal may reach; beyond it the run stops with a
    /// divergence error naming the signal and the time (default: no limit).
    pub divergence_limit: f64,
    /// Signal indices whose extrapolation error controls adaptive steps (None: every
    /// coupling signal). Signals in other units (forces in N beside positions in m) or
    /// noisy fields can be left out this way.
    pub error_signals: Option<Vec<usize>>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            start: 0.0,
            stop: 1.0,
            step: 1e-3,
            algorithm: Algorithm::Jacobi,
            extrapolation: 0,
            iteration: IterMethod::None,
            iter_abs: 1e-10,
            iter_rel: 1e-10,
            max_iterations: 50,
            relaxation: 0.5,
            adaptive: false,
            err_abs: 1e-6,
            err_rel: 1e-6,
            h_min: 1e-9,
            h_max: f64::INFINITY,
            fmu_tolerance: None,
            retry_discard: true,
            consistent_start: true,
            gs_order: None,
            record_every: 1,
            refresh_outputs: true,
            threads: 1,
            power_bonds: Vec::new(),
            power_abs: 1.0,
            power_rel: 1e-3,
            error_estimate: ErrorEstimate::Extrapolation,
            divergence_limit: f64::INFINITY,
            error_signals: None,
        }
    }
}

/// An output the master reads: `refs` on `unit`, `len` values.
#[derive(Debug, Clone)]
pub struct Signal {
    /// Display name `instance.variable`.
    pub name: String,
    /// Unit index.
    pub unit: usize,
    /// References (one FMI 3 array reference, or one per element).
    pub refs: Vec<u32>,
    /// Number of values.
    pub len: usize,
    /// Physical unit string (for result headers).
    pub unit_name: String,
    /// An Integer output read as real values (recorded only, never connected).
    pub integer: bool,
}

/// A connection from a signal to inputs of a unit: `input = factor * signal + offset`.
#[derive(Debug, Clone)]
pub struct Connection {
    /// Source signal index.
    pub signal: usize,
    /// Destination unit.
    pub unit: usize,
    /// Destination references.
    pub refs: Vec<u32>,
    /// Scale.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// A coupled system.
pub struct System {
    /// The units.
    pub units: Vec<Box<dyn Unit>>,
    /// Signals read each step.
    pub signals: Vec<Signal>,
    /// Connections.
    pub connections: Vec<Connection>,
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field(
                "units",
                &self
                    .units
                    .iter()
                    .map(|u| u.name().to_string())
                    .collect::<Vec<_>>(),
            )
            .field("signals", &self.signals)
            .field("connections", &self.connections)
            .finish()
    }
}

/// Receives accepted communication points.
pub trait Observer {
    /// Called at t0 and after every recorded step with all signal values.
    fn record(&mut self, t: f64, values: &[Vec<f64>]) -> Result<()>;
    /// Called after every accepted step (progress).
    fn progress(&mut self, _t: f64) {}
}

/// Keeps every recorded point in memory (tests, small runs).
#[derive(Debug, Default, Clone)]
pub struct VecObserver {
    /// Times.
    pub t: Vec<f64>,
    /// Values per time: per signal, per element.
    pub v: Vec<Vec<Vec<f64>>>,
}

impl Observer for VecObserver {
    fn record(&mut self, t: f64, values: &[Vec<f64>]) -> Result<()> {
        self.t.push(t);
        self.v.push(values.to_vec());
        Ok(())
    }
}

/// Run statistics (the JSON summary).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Stats {
    /// Accepted macro steps.
    pub steps: u64,
    /// Rejected by the error estimate.
    pub rejected: u64,
    /// Steps retried after a Discard.
    pub discarded: u64,
    /// Total coupling iterations (sweeps), all steps.
    pub iterations: u64,
    /// Steps whose iteration hit the cap.
    pub unconverged_steps: u64,
    /// Iterated steps abandoned because the iteration diverged (retried at h/2).
    pub diverged_iterations: u64,
    /// Smallest accepted step.
    pub h_min_used: f64,
    /// Largest accepted step.
    pub h_max_used: f64,
    /// Final time reached.
    pub t_end: f64,
    /// Wall time in each unit's calls (s), by unit name.
    pub unit_wall: Vec<(String, f64)>,
    /// Wall time of the whole run (s).
    pub total_wall: f64,
    /// Wall time of the master itself: total minus units (s).
    pub master_wall: f64,
    /// Warnings.
    pub warnings: Vec<String>,
    /// Ended by the interrupt flag.
    pub interrupted: bool,
    /// Largest power residual |δP| over the declared power bonds at accepted steps (W).
    pub max_power_residual: f64,
}

#[derive(Debug, Clone, Default)]
struct History {
    /// (time, values), most recent first, at most 3.
    pts: Vec<(f64, Vec<f64>)>,
}

impl History {
    fn push(&mut self, t: f64, v: &[f64]) {
        if self.pts.len() == 3 {
            let mut old = self.pts.pop().map(|p| p.1).unwrap_or_default();
            old.clear();
            old.extend_from_slice(v);
            self.pts.insert(0, (t, old));
        } else {
            self.pts.insert(0, (t, v.to_vec()));
        }
    }
}

/// Taylor coefficients at s = 0 of the Newton polynomial through (tau_j, f_j).
fn taylor(nodes: &[f64], vals: &[f64]) -> [f64; 3] {
    match nodes.len() {
        1 => [vals[0], 0.0, 0.0],
        2 => {
            let f01 = (vals[1] - vals[0]) / (nodes[1] - nodes[0]);
            [vals[0] - f01 * nodes[0], f01, 0.0]
        }
        _ => {
            let f01 = (vals[1] - vals[0]) / (nodes[1] - nodes[0]);
            let f12 = (vals[2] - vals[1]) / (nodes[2] - nodes[1]);
            let f012 = (f12 - f01) / (nodes[2] - nodes[0]);
            [
                vals[0] - f01 * nodes[0] + f012 * nodes[0] * nodes[1],
                f01 - f012 * (nodes[0] + nodes[1]),
                2.0 * f012,
            ]
        }
    }
}

fn eval(c: &[f64; 3], s: f64) -> f64 {
    c[0] + c[1] * s + 0.5 * c[2] * s * s
}

/// Runs a [`System`].
pub struct Master {
    sys: System,
    set: Settings,
    hist: Vec<History>,
    /// Current values of every signal (last accepted point, or trial values).
    vals: Vec<Vec<f64>>,
    /// Polynomials per signal element for the current step.
    /// Taylor coefficients c0, c1, c2 per signal element (struct of arrays).
    poly: Vec<[Vec<f64>; 3]>,
    /// Highest nonzero coefficient index of each signal's polynomial.
    poly_deg: Vec<usize>,
    /// Per-unit list of connection indices into it.
    inputs_of: Vec<Vec<usize>>,
    /// Signals of each unit.
    signals_of: Vec<Vec<usize>>,
    /// Signals that feed connections.
    coupling: Vec<usize>,
    /// Offset of each coupling signal in the gathered coupling vector (MAX: not coupling).
    coupling_offset: Vec<usize>,
    /// Signals iterated on: all coupling signals (Jacobi) or the loop-closing ones (Gauss-Seidel).
    iter_signals: Vec<usize>,
    gs_order: Vec<usize>,
    unit_time: Vec<Duration>,
    scratch: Vec<f64>,
    stats: Stats,
    stop_flag: Option<Arc<AtomicBool>>,
    state_all: bool,
    steps_done: u64,
}

impl std::fmt::Debug for Master {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Master")
            .field("sys", &self.sys)
            .field("settings", &self.set)
            .finish_non_exhaustive()
    }
}

/// Topological order of units (edge a→b when a output feeds b); cycles are broken at
/// the lowest-index remaining unit, which then sees extrapolated inputs.
pub fn gauss_seidel_order(n_units: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut indeg = vec![0usize; n_units];
    for &(a, b) in edges {
        if a != b {
            indeg[b] += 1;
        }
    }
    let mut done = vec![false; n_units];
    let mut order = Vec::with_capacity(n_units);
    while order.len() < n_units {
        let next = (0..n_units)
            .find(|&u| !done[u] && indeg[u] == 0)
            .or_else(|| (0..n_units).find(|&u| !done[u]));
        let Some(u) = next else { break };
        done[u] = true;
        order.push(u);
        for &(a, b) in edges {
            if a == u && b != u && !done[b] {
                indeg[b] = indeg[b].saturating_sub(1);
            }
        }
    }
    order
}

impl Master {
    /// Prepares a run; checks settings against the units' capabilities.
    pub fn new(sys: System, set: Settings) -> Result<Self> {
        if set.extrapolation > 2 {
            return Err(Error::Usage(format!(
                "extrapolation order {} not supported (0, 1 or 2)",
                set.extrapolation
            )));
        }
        if set.step.is_nan() || set.step <= 0.0 || set.stop.is_nan() || set.stop < set.start {
            return Err(Error::Usage(format!(
                "need step > 0 and stop >= start (step {}, start {}, stop {})",
                set.step, set.start, set.stop
            )));
        }
        let n = sys.units.len();
        let mut inputs_of = vec![Vec::new(); n];
        for (i, c) in sys.connections.iter().enumerate() {
            inputs_of[c.unit].push(i);
        }
        let mut signals_of = vec![Vec::new(); n];
        for (i, s) in sys.signals.iter().enumerate() {
            signals_of[s.unit].push(i);
        }
        let mut coupling: Vec<usize> = sys.connections.iter().map(|c| c.signal).collect();
        coupling.sort_unstable();
        coupling.dedup();
        let state_all = sys.units.iter().all(|u| u.can_save_state());
        let interp_all = sys.units.iter().all(|u| u.can_interpolate_inputs());
        if (set.iteration != IterMethod::None || set.adaptive) && !state_all {
            let names: Vec<_> = sys
                .units
                .iter()
                .filter(|u| !u.can_save_state())
                .map(|u| u.name().to_string())
                .collect();
            return Err(Error::Usage(format!(
                "iteration and adaptive steps need rollback, but these units cannot save their state: {}",
                names.join(", ")
            )));
        }
        let edges: Vec<(usize, usize)> = sys
            .connections
            .iter()
            .map(|c| (sys.signals[c.signal].unit, c.unit))
            .collect();
        let gs_order = match &set.gs_order {
            Some(o) => o.clone(),
            None => gauss_seidel_order(n, &edges),
        };
        let pos: Vec<usize> = {
            let mut p = vec![0; n];
            for (i, &u) in gs_order.iter().enumerate() {
                p[u] = i;
            }
            p
        };
        let iter_signals: Vec<usize> = match set.algorithm {
            Algorithm::Jacobi => coupling.clone(),
            Algorithm::GaussSeidel => coupling
                .iter()
                .copied()
                .filter(|&s| {
                    sys.connections
                        .iter()
                        .any(|c| c.signal == s && pos[sys.signals[s].unit] >= pos[c.unit])
                })
                .collect(),
        };
        let mut coupling_offset = vec![usize::MAX; sys.signals.len()];
        let mut off = 0;
        for &s in &coupling {
            coupling_offset[s] = off;
            off += sys.signals[s].len;
        }
        if let Some(es) = &set.error_signals
            && es
                .iter()
                .any(|&s| s >= sys.signals.len() || coupling_offset[s] == usize::MAX)
        {
            return Err(Error::Usage(
                "errorSignals must name connected outputs".into(),
            ));
        }
        for &(f, v) in &set.power_bonds {
            let ok = f < sys.signals.len()
                && v < sys.signals.len()
                && coupling_offset[f] != usize::MAX
                && coupling_offset[v] != usize::MAX
                && sys.signals[f].len == sys.signals[v].len;
            if !ok {
                return Err(Error::Usage(
                    "a power bond needs two connected outputs of equal length (force, velocity)"
                        .into(),
                ));
            }
        }
        let vals = sys.signals.iter().map(|s| vec![0.0; s.len]).collect();
        let poly = sys
            .signals
            .iter()
            .map(|s| [vec![0.0; s.len], vec![0.0; s.len], vec![0.0; s.len]])
            .collect();
        let poly_deg = vec![0; sys.signals.len()];
        let hist = vec![History::default(); sys.signals.len()];
        let mut stats = Stats {
            h_min_used: f64::INFINITY,
            ..Default::default()
        };
        if set.extrapolation > 0 && !interp_all {
            stats.warnings.push(
                "some units cannot interpolate inputs: they get the extrapolated value at mid-step (at most 2nd order)".into(),
            );
        }
        Ok(Self {
            unit_time: vec![Duration::ZERO; n],
            sys,
            set,
            hist,
            vals,
            poly,
            poly_deg,
            inputs_of,
            signals_of,
            coupling,
            coupling_offset,
            iter_signals,
            gs_order,
            scratch: Vec::new(),
            stats,
            stop_flag: None,
            state_all,
            steps_done: 0,
        })
    }

    /// A flag that, when set (e.g. by Ctrl-C), ends the run cleanly after the current step.
    pub fn set_stop_flag(&mut self, f: Arc<AtomicBool>) {
        self.stop_flag = Some(f);
    }

    /// The system (e.g. to inspect units after a run).
    pub fn system(&self) -> &System {
        &self.sys
    }

    /// Statistics so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    fn timed<T>(&mut self, u: usize, f: impl FnOnce(&mut dyn Unit) -> Result<T>) -> Result<T> {
        let t0 = Instant::now();
        let r = f(self.sys.units[u].as_mut());
        self.unit_time[u] += t0.elapsed();
        r
    }

    fn read_unit_signals(&mut self, u: usize) -> Result<()> {
        for k in 0..self.signals_of[u].len() {
            let s = self.signals_of[u][k];
            let mut buf = std::mem::take(&mut self.vals[s]);
            let refs = std::mem::take(&mut self.sys.signals[s].refs);
            let integer = self.sys.signals[s].integer;
            let r = self.timed(u, |unit| {
                if integer {
                    unit.get_integer_as_real(&refs, &mut buf)
                } else {
                    unit.get_real(&refs, &mut buf)
                }
            });
            self.sys.signals[s].refs = refs;
            self.vals[s] = buf;
            r?;
        }
        Ok(())
    }

    fn read_all(&mut self) -> Result<()> {
        for u in 0..self.sys.units.len() {
            self.read_unit_signals(u)?;
        }
        Ok(())
    }

    /// Sets inputs of unit `u` from `self.poly` for a step of size `h`; `order` is the
    /// highest derivative order in use this step.
    fn set_inputs(&mut self, u: usize, h: f64, order: usize) -> Result<()> {
        self.set_inputs_at(u, h, order, None)
    }

    /// After a step of a unit that holds inputs constant: set inputs to the polynomial's
    /// value at the step end, so direct-feedthrough outputs read now are consistent.
    fn set_inputs_end(&mut self, u: usize, h: f64, order: usize) -> Result<()> {
        if order == 0 || self.sys.units[u].can_interpolate_inputs() || self.inputs_of[u].is_empty()
        {
            return Ok(());
        }
        self.set_inputs_at(u, h, order, Some(h))
    }

    fn set_inputs_at(&mut self, u: usize, h: f64, order: usize, at: Option<f64>) -> Result<()> {
        let interp = at.is_none() && self.sys.units[u].can_interpolate_inputs();
        for k in 0..self.inputs_of[u].len() {
            let ci = self.inputs_of[u][k];
            let c = &self.sys.connections[ci];
            let (fa, of, sig) = (c.factor, c.offset, c.signal);
            let identity = fa == 1.0 && of == 0.0;
            let deg = self.poly_deg[sig];
            let p = std::mem::take(&mut self.poly[sig]);
            let refs = std::mem::take(&mut self.sys.connections[ci].refs);
            let sv = match at {
                Some(sv) => Some(sv),
                None if interp || order == 0 => None,
                None => Some(0.5 * h),
            };
            let mut scratch = std::mem::take(&mut self.scratch);
            let vals: &[f64] = match sv {
                Some(sv) if deg > 0 => {
                    scratch.clear();
                    let (a, b) = (sv, 0.5 * sv * sv);
                    scratch.extend(
                        p[0].iter()
                            .zip(&p[1])
                            .zip(&p[2])
                            .map(|((c0, c1), c2)| fa * (c0 + a * c1 + b * c2) + of),
                    );
                    &scratch
                }
                _ if identity => &p[0],
                _ => {
                    scratch.clear();
                    scratch.extend(p[0].iter().map(|c0| fa * c0 + of));
                    &scratch
                }
            };
            let mut r = self.timed(u, |unit| unit.set_real(&refs, vals));
            if r.is_ok() && interp && order > 0 {
                for (o, po) in p.iter().enumerate().take(order.min(2) + 1).skip(1) {
                    let d: &[f64] = if identity {
                        po
                    } else {
                        scratch.clear();
                        scratch.extend(po.iter().map(|x| fa * x));
                        &scratch
                    };
                    r = self.timed(u, |unit| unit.set_input_derivatives(&refs, o as i32, d));
                    if r.is_err() {
                        break;
                    }
                }
            }
            self.scratch = scratch;
            self.poly[sig] = p;
            self.sys.connections[ci].refs = refs;
            r?;
        }
        Ok(())
    }

    /// Builds `self.poly[s]` for coupling signal `s`: through history (and `end` at h).
    /// The Taylor coefficients are linear in the node values, so the weights are
    /// computed once per signal and applied element by element.
    fn build_poly(&mut self, s: usize, order: usize, end: Option<(f64, &[f64])>) {
        let hist = &self.hist[s];
        let t_n = hist.pts.first().map(|p| p.0).unwrap_or(0.0);
        let mut nodes = [0.0f64; 3];
        let mut srcs: [&[f64]; 3] = [&[], &[], &[]];
        let mut m = 0;
        if let Some((h, e)) = end {
            nodes[0] = h;
            srcs[0] = e;
            m = 1;
        }
        for (t, v) in &hist.pts {
            if m > order {
                break;
            }
            nodes[m] = t - t_n;
            srcs[m] = v.as_slice();
            m += 1;
        }
        let m = m.min(order + 1);
        if m == 0 {
            return;
        }
        self.poly_deg[s] = m - 1;
        let [c0, c1, c2] = &mut self.poly[s];
        // w[j] = Taylor coefficients of the interpolant of the j-th unit vector
        let mut w = [[0.0f64; 3]; 3];
        for (j, wj) in w.iter_mut().enumerate().take(m) {
            let mut e = [0.0; 3];
            e[j] = 1.0;
            *wj = taylor(&nodes[..m], &e[..m]);
        }
        match m {
            1 => {
                c0.copy_from_slice(srcs[0]);
                c1.fill(0.0);
                c2.fill(0.0);
            }
            2 => {
                let [a, b] = [w[0], w[1]];
                for (((o0, o1), &f0), &f1) in
                    c0.iter_mut().zip(c1.iter_mut()).zip(srcs[0]).zip(srcs[1])
                {
                    *o0 = a[0] * f0 + b[0] * f1;
                    *o1 = a[1] * f0 + b[1] * f1;
                }
                c2.fill(0.0);
            }
            _ => {
                let [a, b, c] = w;
                for ((((o0, o1), o2), &f0), (&f1, &f2)) in c0
                    .iter_mut()
                    .zip(c1.iter_mut())
                    .zip(c2.iter_mut())
                    .zip(srcs[0])
                    .zip(srcs[1].iter().zip(srcs[2]))
                {
                    *o0 = a[0] * f0 + b[0] * f1 + c[0] * f2;
                    *o1 = a[1] * f0 + b[1] * f1 + c[1] * f2;
                    *o2 = a[2] * f0 + b[2] * f1 + c[2] * f2;
                }
            }
        }
    }

    /// `doStep` of every unit on up to `threads` scoped threads (units dealt round-robin;
    /// FMI allows different instances to be called from different threads).
    fn step_all_parallel(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        let n = self.sys.units.len();
        let threads = self.set.threads.min(n).max(1);
        let mut groups: Vec<Vec<(usize, &mut Box<dyn Unit>)>> =
            (0..threads).map(|_| Vec::new()).collect();
        for (i, u) in self.sys.units.iter_mut().enumerate() {
            groups[i % threads].push((i, u));
        }
        let results: Vec<Vec<(usize, Result<StepOutcome>, Duration)>> = std::thread::scope(|sc| {
            let handles: Vec<_> = groups
                .into_iter()
                .map(|g| {
                    sc.spawn(move || {
                        g.into_iter()
                            .map(|(i, u)| {
                                let t0 = Instant::now();
                                let r = u.do_step(t, h);
                                (i, r, t0.elapsed())
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|hd| {
                    hd.join().unwrap_or_else(|_| {
                        vec![(
                            usize::MAX,
                            Err(Error::Simulation {
                                time: t,
                                message: "a unit panicked in doStep".into(),
                            }),
                            Duration::ZERO,
                        )]
                    })
                })
                .collect()
        });
        let mut outcome = StepOutcome::Done;
        let mut first_err = None;
        for (i, r, d) in results.into_iter().flatten() {
            if i < n {
                self.unit_time[i] += d;
            }
            match r {
                Ok(StepOutcome::Done) => {}
                Ok(o) => {
                    if outcome == StepOutcome::Done {
                        outcome = o;
                    }
                }
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
        match first_err {
            Some(e) => Err(e),
            None => Ok(outcome),
        }
    }

    fn step_unit(&mut self, u: usize, t: f64, h: f64) -> Result<StepOutcome> {
        self.timed(u, |unit| unit.do_step(t, h))
    }

    /// One explicit (non-iterated) step; on Done all signal values are at t + h.
    fn explicit_step(&mut self, t: f64, h: f64, order: usize) -> Result<StepOutcome> {
        match self.set.algorithm {
            Algorithm::Jacobi => {
                for k in 0..self.coupling.len() {
                    let s = self.coupling[k];
                    self.build_poly(s, order, None);
                }
                if self.set.threads > 1 && self.sys.units.len() > 1 {
                    for u in 0..self.sys.units.len() {
                        self.set_inputs(u, h, order)?;
                    }
                    match self.step_all_parallel(t, h)? {
                        StepOutcome::Done => {}
                        other => return Ok(other),
                    }
                    for u in 0..self.sys.units.len() {
                        self.set_inputs_end(u, h, order)?;
                    }
                } else {
                    for u in 0..self.sys.units.len() {
                        self.set_inputs(u, h, order)?;
                        match self.step_unit(u, t, h)? {
                            StepOutcome::Done => {}
                            other => return Ok(other),
                        }
                        self.set_inputs_end(u, h, order)?;
                    }
                }
                self.read_all()?;
            }
            Algorithm::GaussSeidel => {
                let n = self.sys.units.len();
                let mut updated = vec![false; n];
                for k in 0..n {
                    let u = self.gs_order[k];
                    for j in 0..self.inputs_of[u].len() {
                        let s = self.sys.connections[self.inputs_of[u][j]].signal;
                        let src = self.sys.signals[s].unit;
                        if updated[src] {
                            let v = std::mem::take(&mut self.vals[s]);
                            self.build_poly(s, order, Some((h, &v)));
                            self.vals[s] = v;
                        } else {
                            self.build_poly(s, order, None);
                        }
                    }
                    self.set_inputs(u, h, order)?;
                    match self.step_unit(u, t, h)? {
                        StepOutcome::Done => {}
                        other => return Ok(other),
                    }
                    self.set_inputs_end(u, h, order)?;
                    self.read_unit_signals(u)?;
                    updated[u] = true;
                }
            }
        }
        Ok(StepOutcome::Done)
    }

    fn save_all(&mut self, slot: usize) -> Result<()> {
        for u in 0..self.sys.units.len() {
            self.timed(u, |unit| unit.save_state(slot))?;
        }
        Ok(())
    }

    fn restore_all(&mut self, slot: usize) -> Result<()> {
        for u in 0..self.sys.units.len() {
            self.timed(u, |unit| unit.restore_state(slot))?;
        }
        Ok(())
    }

    /// Coupling values concatenated.
    fn gather(&self, out: &mut Vec<f64>) {
        out.clear();
        for &s in &self.coupling {
            out.extend_from_slice(&self.vals[s]);
        }
    }

    /// Predicted coupling values at t + h from the explicit polynomial.
    fn predict(&mut self, h: f64, order: usize, out: &mut Vec<f64>) {
        out.clear();
        for k in 0..self.coupling.len() {
            let s = self.coupling[k];
            self.build_poly(s, order, None);
            let [c0, c1, c2] = &self.poly[s];
            out.extend(
                c0.iter()
                    .zip(c1)
                    .zip(c2)
                    .map(|((a, b), c)| eval(&[*a, *b, *c], h)),
            );
        }
    }

    /// Iterated step with rollback: Jacobi sweeps on all coupling signals, or
    /// Gauss-Seidel sweeps iterating only on the loop-closing signals. States are
    /// restored before every sweep but the first. Returns outcome and sweep count.
    fn iterated_step(
        &mut self,
        t: f64,
        h: f64,
        order: usize,
        method: IterMethod,
    ) -> Result<(StepOutcome, usize)> {
        let iter_signals = self.iter_signals.clone();
        let mut offsets = vec![usize::MAX; self.sys.signals.len()];
        let mut g = Vec::new();
        for &s in &iter_signals {
            offsets[s] = g.len();
            self.build_poly(s, order, None);
            let [c0, c1, c2] = &self.poly[s];
            g.extend(
                c0.iter()
                    .zip(c1)
                    .zip(c2)
                    .map(|((a, b), c)| eval(&[*a, *b, *c], h)),
            );
        }
        let n = g.len();
        let mut y = Vec::with_capacity(n);
        let mut r = vec![0.0; n];
        let mut r_prev: Vec<f64> = Vec::new();
        let mut y_prev: Vec<f64> = Vec::new();
        let mut d_r: Vec<Vec<f64>> = Vec::new();
        let mut d_y: Vec<Vec<f64>> = Vec::new();
        let mut omega = self.set.relaxation;
        let mut r0_norm = 0.0;
        let max_it = self.set.max_iterations.max(1);
        let n_units = self.sys.units.len();
        for k in 0..max_it {
            if k > 0 {
                self.restore_all(0)?;
            }
            let mut updated = vec![false; n_units];
            for idx in 0..n_units {
                let u = match self.set.algorithm {
                    Algorithm::Jacobi => idx,
                    Algorithm::GaussSeidel => self.gs_order[idx],
                };
                for j in 0..self.inputs_of[u].len() {
                    let s = self.sys.connections[self.inputs_of[u][j]].signal;
                    let src = self.sys.signals[s].unit;
                    if self.set.algorithm == Algorithm::GaussSeidel && updated[src] {
                        let v = std::mem::take(&mut self.vals[s]);
                        self.build_poly(s, order, Some((h, &v)));
                        self.vals[s] = v;
                    } else {
                        let o = offsets[s];
                        let len = self.sys.signals[s].len;
                        let seg = g[o..o + len].to_vec();
                        self.build_poly(s, order, Some((h, &seg)));
                    }
                }
                self.set_inputs(u, h, order)?;
                match self.step_unit(u, t, h)? {
                    StepOutcome::Done => {}
                    other => return Ok((other, k + 1)),
                }
                self.set_inputs_end(u, h, order)?;
                if self.set.algorithm == Algorithm::GaussSeidel {
                    self.read_unit_signals(u)?;
                }
                updated[u] = true;
            }
            if self.set.algorithm == Algorithm::Jacobi {
                self.read_all()?;
            }
            y.clear();
            for &s in &iter_signals {
                y.extend_from_slice(&self.vals[s]);
            }
            let mut conv = true;
            for i in 0..n {
                r[i] = y[i] - g[i];
                if r[i].abs() > self.set.iter_abs + self.set.iter_rel * y[i].abs() {
                    conv = false;
                }
            }
            if conv {
                return Ok((StepOutcome::Done, k + 1));
            }
            // A diverging iteration (its residual grown far beyond the first, or not
            // finite) is abandoned before its next iterate reaches a unit: the step is
            // rolled back and retried smaller, as after a Discard. Without this an IQN-ILS
            // update under full braking handed the car a hub force of -4.8e9 N.
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            let y_norm = y.iter().map(|x| x * x).sum::<f64>().sqrt();
            if k == 0 {
                r0_norm = norm;
            }
            let limit = (ITERATION_DIVERGENCE_FACTOR * r0_norm).max(y_norm);
            if k > 0 && (norm.is_nan() || norm >= limit) {
                self.stats.diverged_iterations += 1;
                return Ok((StepOutcome::Discard, k + 1));
            }
            if k + 1 == max_it {
                break;
            }
            match method {
                IterMethod::None | IterMethod::FixedPoint => {
                    for i in 0..n {
                        g[i] += omega * r[i];
                    }
                }
                IterMethod::Aitken => {
                    if k > 0 {
                        let mut num = 0.0;
                        let mut den = 0.0;
                        for i in 0..n {
                            let dr = r[i] - r_prev[i];
                            num += r_prev[i] * dr;
                            den += dr * dr;
                        }
                        if den > 0.0 {
                            omega = -omega * num / den;
                        }
                        if !omega.is_finite() || omega.abs() > 10.0 {
                            omega = self.set.relaxation;
                        }
                    }
                    for i in 0..n {
                        g[i] += omega * r[i];
                    }
                }
                IterMethod::IqnIls => {
                    if k == 0 {
                        for i in 0..n {
                            g[i] += omega * r[i];
                        }
                    } else {
                        d_r.insert(0, (0..n).map(|i| r[i] - r_prev[i]).collect());
                        d_y.insert(0, (0..n).map(|i| y[i] - y_prev[i]).collect());
                        let alpha = least_squares(&d_r, &r);
                        for i in 0..n {
                            let mut v = y[i];
                            for (c, a) in alpha.iter().enumerate() {
                                v += a * d_y[c][i];
                            }
                            g[i] = v;
                        }
                    }
                }
            }
            // an update far larger than the first residual is the same divergence, caught
            // before the units see it
            let update = g
                .iter()
                .zip(&y)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            if update.is_nan() || update > limit {
                self.stats.diverged_iterations += 1;
                return Ok((StepOutcome::Discard, k + 1));
            }
            r_prev.clone_from(&r);
            y_prev.clone_from(&y);
        }
        self.stats.unconverged_steps += 1;
        Ok((StepOutcome::Done, max_it))
    }

    fn init(&mut self) -> Result<()> {
        let (t0, stop, tol) = (self.set.start, self.set.stop, self.set.fmu_tolerance);
        for u in 0..self.sys.units.len() {
            self.timed(u, |unit| unit.enter_initialization(t0, Some(stop), tol))?;
        }
        // propagate initial outputs to inputs (repeated for chains of feedthrough)
        for _ in 0..self.sys.units.len().max(1) {
            self.read_all()?;
            for k in 0..self.coupling.len() {
                let s = self.coupling[k];
                self.build_poly_const(s);
            }
            for u in 0..self.sys.units.len() {
                self.set_inputs(u, 0.0, 0)?;
            }
        }
        for u in 0..self.sys.units.len() {
            self.timed(u, |unit| unit.exit_initialization())?;
        }
        self.read_all()?;
        for s in 0..self.sys.signals.len() {
            let v = std::mem::take(&mut self.vals[s]);
            self.hist[s].push(t0, &v);
            self.vals[s] = v;
        }
        Ok(())
    }

    fn build_poly_const(&mut self, s: usize) {
        let [c0, c1, c2] = &mut self.poly[s];
        c0.copy_from_slice(&self.vals[s]);
        c1.fill(0.0);
        c2.fill(0.0);
        self.poly_deg[s] = 0;
    }

    /// One attempt at [t, t+h] including rollback bookkeeping; returns outcome and
    /// the explicit prediction (for the error estimate).
    fn attempt(&mut self, t: f64, h: f64, need_save: bool) -> Result<(StepOutcome, Vec<f64>)> {
        let p = self.set.extrapolation;
        let first = self.steps_done == 0;
        let consistent_start = first && p >= 2 && self.set.consistent_start && self.state_all;
        if need_save || consistent_start {
            self.save_all(0)?;
        }
        let mut pred = Vec::new();
        self.predict(h, p, &mut pred);
        let outcome = if self.set.iteration != IterMethod::None {
            let (o, k) = self.iterated_step(t, h, p, self.set.iteration)?;
            self.stats.iterations += k as u64;
            o
        } else if consistent_start {
            // consistent start: the first step iterated with linear interpolation
            let set_abs = self.set.iter_abs;
            self.set.iter_abs = self.set.iter_abs.min(1e-13);
            let r = self.iterated_step(t, h, 1, IterMethod::IqnIls);
            self.set.iter_abs = set_abs;
            let (o, k) = r?;
            self.stats.iterations += k as u64;
            o
        } else {
            self.explicit_step(t, h, p)?
        };
        Ok((outcome, pred))
    }

    /// Sets every input from the accepted outputs and re-reads the outputs, so that
    /// direct-feedthrough outputs in the history are consistent with the inputs the
    /// next step starts from (used with adaptive steps, whose error estimate needs it).
    fn refresh_outputs(&mut self) -> Result<()> {
        for k in 0..self.coupling.len() {
            let s = self.coupling[k];
            self.build_poly_const(s);
        }
        for u in 0..self.sys.units.len() {
            if !self.inputs_of[u].is_empty() {
                self.set_inputs_at(u, 0.0, 0, Some(0.0))?;
            }
        }
        self.read_all()
    }

    fn accept(&mut self, t_new: f64, h: f64, obs: &mut dyn Observer) -> Result<()> {
        if self.set.adaptive || self.set.refresh_outputs {
            self.refresh_outputs()?;
        }
        for s in 0..self.sys.signals.len() {
            let v = std::mem::take(&mut self.vals[s]);
            let bad = v.iter().any(|x| !x.is_finite());
            self.hist[s].push(t_new, &v);
            self.vals[s] = v;
            if bad {
                return Err(Error::Simulation {
                    time: t_new,
                    message: format!("output {} is not finite", self.sys.signals[s].name),
                });
            }
        }
        for &s in &self.coupling {
            if let Some(x) = self.vals[s]
                .iter()
                .find(|x| x.abs() > self.set.divergence_limit)
            {
                return Err(Error::Simulation {
                    time: t_new,
                    message: format!(
                        "diverged: coupling signal {} = {x:e} exceeds divergenceLimit {:e}",
                        self.sys.signals[s].name, self.set.divergence_limit
                    ),
                });
            }
        }
        self.steps_done += 1;
        self.stats.steps += 1;
        self.stats.h_min_used = self.stats.h_min_used.min(h);
        self.stats.h_max_used = self.stats.h_max_used.max(h);
        if self
            .steps_done
            .is_multiple_of(self.set.record_every.max(1) as u64)
            || t_new >= self.set.stop
        {
            obs.record(t_new, &self.vals)?;
        }
        obs.progress(t_new);
        Ok(())
    }

    /// Normalised power residual over the bonds, and the largest |δP|.
    fn energy_err(&self, pred: &[f64], y: &[f64]) -> (f64, f64) {
        let (mut e, mut dmax): (f64, f64) = (0.0, 0.0);
        for &(f, v) in &self.set.power_bonds {
            let (of, ov) = (self.coupling_offset[f], self.coupling_offset[v]);
            let mut dp = 0.0;
            let mut scale = 0.0;
            for i in 0..self.sys.signals[f].len {
                dp += pred[of + i] * y[ov + i] - y[of + i] * pred[ov + i];
                scale += (y[of + i] * y[ov + i]).abs();
            }
            dmax = dmax.max(dp.abs());
            e = e.max(dp.abs() / (self.set.power_abs + self.set.power_rel * scale));
        }
        (e, dmax)
    }

    /// Extrapolation error: the largest over coupling signals of `|y − p| / (abs + rel·|y|)`
    /// for scalars, and for fields (arrays) the same with RMS norms over the elements, so
    /// that a field's error is measured against the field, not per node (a contact-force
    /// field has nodes entering and leaving contact, whose own relative error is O(1)).
    fn err_norm(&self, pred: &[f64], y: &[f64]) -> f64 {
        let mut e: f64 = 0.0;
        let signals = self.set.error_signals.as_ref().unwrap_or(&self.coupling);
        for &s in signals {
            let o = self.coupling_offset[s];
            let n = self.sys.signals[s].len;
            let (p, v) = (&pred[o..o + n], &y[o..o + n]);
            if n == 1 {
                let (p, v) = (p[0], v[0]);
                e = e.max(
                    (v - p).abs() / (self.set.err_abs + self.set.err_rel * v.abs().max(p.abs())),
                );
            } else {
                let rms = |f: &dyn Fn(usize) -> f64| {
                    ((0..n).map(|i| f(i).powi(2)).sum::<f64>() / n as f64).sqrt()
                };
                let diff = rms(&|i| v[i] - p[i]);
                let size = rms(&|i| v[i]).max(rms(&|i| p[i]));
                e = e.max(diff / (self.set.err_abs + self.set.err_rel * size));
            }
        }
        e
    }

    /// Runs from start to stop; results go to `obs`. Statistics are returned also when
    /// the run fails part-way (in the error case through [`Master::stats`]).
    pub fn run(&mut self, obs: &mut dyn Observer) -> Result<Stats> {
        let wall0 = Instant::now();
        let r = self.run_inner(obs);
        let total = wall0.elapsed().as_secs_f64();
        let units: f64 = self.unit_time.iter().map(|d| d.as_secs_f64()).sum();
        self.stats.total_wall = total;
        self.stats.master_wall = (total - units).max(0.0);
        self.stats.unit_wall = self
            .sys
            .units
            .iter()
            .zip(&self.unit_time)
            .map(|(u, d)| (u.name().to_string(), d.as_secs_f64()))
            .collect();
        for u in &self.sys.units {
            for p in u.logged_problems() {
                self.stats.warnings.push(format!("{}: {p}", u.name()));
            }
        }
        if self.stats.h_min_used == f64::INFINITY {
            self.stats.h_min_used = 0.0;
        }
        r?;
        for u in 0..self.sys.units.len() {
            self.timed(u, |unit| unit.terminate())?;
        }
        Ok(self.stats.clone())
    }

    fn run_inner(&mut self, obs: &mut dyn Observer) -> Result<()> {
        self.init()?;
        let mut t = self.set.start;
        self.stats.t_end = t;
        obs.record(t, &self.vals)?;
        let stop = self.set.stop;
        let p = self.set.extrapolation;
        let adaptive = self.set.adaptive;
        let need_save = adaptive
            || self.set.iteration != IterMethod::None
            || (self.set.retry_discard && self.state_all);
        let mut h = self.set.step.min(self.set.h_max);
        let h_nominal = self.set.step;
        let mut err_prev: f64 = 1.0;
        let mut y = Vec::new();
        // fixed-step grid: next grid point the run must land on
        let mut grid_k: u64 = 1;
        // after a Discard, keep the reduced step for a few steps before growing again
        let mut hold: u32 = 0;
        while t < stop - 1e-12 * stop.abs().max(1.0) {
            if let Some(f) = &self.stop_flag
                && f.load(Ordering::Relaxed)
            {
                self.stats.interrupted = true;
                self.stats.warnings.push(format!("interrupted at t = {t}"));
                break;
            }
            let target = if adaptive {
                stop
            } else {
                (self.set.start + grid_k as f64 * h_nominal).min(stop)
            };
            let mut h_try = h.min(target - t);
            if target - t - h_try < 1e-9 * h_try {
                h_try = target - t;
            } else if adaptive && target - t < 2.0 * h_try {
                // split the remainder instead of leaving a sliver for the last step
                h_try = 0.5 * (target - t);
            }
            let diverged_before = self.stats.diverged_iterations;
            let (outcome, pred) = self.attempt(t, h_try, need_save)?;
            match outcome {
                StepOutcome::Terminate => {
                    self.stats
                        .warnings
                        .push(format!("a unit asked to terminate at t = {t}"));
                    break;
                }
                StepOutcome::Discard => {
                    if !need_save {
                        return Err(Error::Simulation {
                            time: t,
                            message: "a unit discarded the step and rollback is not available"
                                .into(),
                        });
                    }
                    self.restore_all(0)?;
                    self.stats.discarded += 1;
                    hold = 8;
                    h = h_try * 0.5;
                    if h < self.set.h_min {
                        let why = if self.stats.diverged_iterations > diverged_before {
                            "the coupling iteration diverged; step halved"
                        } else {
                            "step discarded"
                        };
                        return Err(Error::Simulation {
                            time: t,
                            message: format!(
                                "{why} down to h = {h:e} < h_min = {:e}",
                                self.set.h_min
                            ),
                        });
                    }
                    continue;
                }
                StepOutcome::Done => {}
            }
            if adaptive {
                self.gather(&mut y);
                let mut err: f64 = 0.0;
                if self.set.error_estimate != ErrorEstimate::Energy {
                    err = self.err_norm(&pred, &y);
                }
                let mut dp = 0.0;
                if self.set.error_estimate != ErrorEstimate::Extrapolation {
                    let (e, d) = self.energy_err(&pred, &y);
                    err = err.max(e);
                    dp = d;
                }
                // At h_min the step is accepted whatever its error. The margin must exceed
                // the snap to the stop time above (up to 1e-9 relative): a last remainder
                // of h_min (1 + 6e-11), left by round-off in the clock, was rejected, cut
                // back to h_min, snapped up again and rejected forever.
                if err > 1.0 && h_try > self.set.h_min * (1.0 + 1e-6) {
                    self.restore_all(0)?;
                    self.stats.rejected += 1;
                    let fac = (0.9 * err.powf(-1.0 / (p as f64 + 1.0))).clamp(0.2, 0.9);
                    h = (h_try * fac).max(self.set.h_min);
                    continue;
                }
                let e = err.max(1e-10);
                let k_i = 0.7 / (p as f64 + 1.0);
                let k_p = 0.4 / (p as f64 + 1.0);
                let fac = (0.9 * e.powf(-k_i) * (err_prev / e).powf(k_p)).clamp(0.2, 5.0);
                err_prev = e;
                self.stats.max_power_residual = self.stats.max_power_residual.max(dp);
                t += h_try;
                self.stats.t_end = t;
                self.accept(t, h_try, obs)?;
                h = (h_try * fac).clamp(self.set.h_min, self.set.h_max);
            } else {
                t += h_try;
                self.stats.t_end = t;
                self.accept(t, h_try, obs)?;
                if (t - target).abs() <= 1e-9 * h_nominal {
                    t = target;
                    grid_k += 1;
                    h = if hold > 0 {
                        hold -= 1;
                        h_try
                    } else {
                        h_nominal
                    };
                } else {
                    // after a Discard: hold the step a few times, then grow back
                    if hold > 0 {
                        hold -= 1;
                        h = h_try;
                    } else {
                        h = (2.0 * h_try).min(h_nominal);
                    }
                }
            }
        }
        Ok(())
    }
}

/// An iterated step is abandoned (rolled back and retried at half the step) once its
/// residual, or the update of its next iterate, exceeds both this multiple of the first
/// residual and the size of the coupling values themselves: a contracting iteration
/// never comes near it.
const ITERATION_DIVERGENCE_FACTOR: f64 = 1e3;

/// min_alpha || sum_c alpha_c cols[c] + r || by modified Gram-Schmidt, dropping columns
/// that are (numerically) dependent on newer ones.
fn least_squares(cols: &[Vec<f64>], r: &[f64]) -> Vec<f64> {
    let n = r.len();
    let mut q: Vec<Vec<f64>> = Vec::new();
    let mut rr: Vec<Vec<f64>> = Vec::new(); // upper-triangular R, by column
    let mut kept: Vec<usize> = Vec::new();
    for (c, col) in cols.iter().enumerate() {
        let mut v = col.clone();
        let norm0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut rc = Vec::with_capacity(q.len() + 1);
        for qj in &q {
            let d: f64 = qj.iter().zip(&v).map(|(a, b)| a * b).sum();
            for i in 0..n {
                v[i] -= d * qj[i];
            }
            rc.push(d);
        }
        let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nv <= 1e-12 * norm0.max(f64::MIN_POSITIVE) || nv == 0.0 {
            continue;
        }
        for x in &mut v {
            *x /= nv;
        }
        rc.push(nv);
        q.push(v);
        rr.push(rc);
        kept.push(c);
    }
    // solve R a = -Q^T r
    let m = q.len();
    let b: Vec<f64> = q
        .iter()
        .map(|qj| -qj.iter().zip(r).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    let mut a = vec![0.0; m];
    for i in (0..m).rev() {
        let mut s = b[i];
        for j in i + 1..m {
            s -= rr[j][i] * a[j];
        }
        a[i] = s / rr[i][i];
    }
    let mut alpha = vec![0.0; cols.len()];
    for (k, &c) in kept.iter().enumerate() {
        alpha[c] = a[k];
    }
    alpha
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_quadratic_exact() {
        // f(s) = 1 + 2 s + 3 s^2 through nodes 0.3, 0, -0.2 (non-uniform)
        let f = |s: f64| 1.0 + 2.0 * s + 3.0 * s * s;
        let nodes = [0.3, 0.0, -0.2];
        let c = taylor(&nodes, &nodes.map(f));
        assert!(
            (c[0] - 1.0).abs() < 1e-12 && (c[1] - 2.0).abs() < 1e-12 && (c[2] - 6.0).abs() < 1e-12,
            "{c:?}"
        );
    }

    #[test]
    fn least_squares_solves() {
        let cols = vec![
            vec![1.0, 0.0, 0.0],
            vec![1.0, 1.0, 0.0],
            vec![2.0, 1.0, 0.0],
        ];
        let r = vec![-3.0, -1.0, 0.0];
        let a = least_squares(&cols, &r);
        let res: Vec<f64> = (0..3)
            .map(|i| r[i] + cols.iter().zip(&a).map(|(c, x)| c[i] * x).sum::<f64>())
            .collect();
        assert!(res.iter().all(|x| x.abs() < 1e-12), "{res:?}");
    }

    #[test]
    fn gs_order_breaks_cycles() {
        assert_eq!(gauss_seidel_order(3, &[(2, 1), (1, 0)]), vec![2, 1, 0]);
        assert_eq!(gauss_seidel_order(2, &[(0, 1), (1, 0)]), vec![0, 1]);
    }
}
