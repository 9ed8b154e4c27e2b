//! The quarter car (seed 001, eq. 1) and its exact step.
//!
//! With z up, displacements from static equilibrium and the dynamic tire load
//! Fd = kt (q − z1) + ct (q̇ − ż1) (compression positive):
//!
//! ```text
//! m2 z̈2 = −ks (z2 − z1) − cs (ż2 − ż1)
//! m1 z̈1 =  ks (z2 − z1) + cs (ż2 − ż1) + Fd
//! F = M g + Fd                                  (eq. 3, load on the road)
//! ```
//!
//! Seed 001 writes eq. (2) as Fd = ct(ż1 − q̇) + kt(z1 − q), which is the same force
//! with z pointing down; we keep z up (the pavement frame) and the sign that makes
//! eq. (3) the load on the road. With an external tire (`TireMode::External`) the hub
//! force Fz (total, upward on the wheel) replaces the spring: Fd = Fz − M g.
//!
//! The road is piecewise linear in x and the input is held over each piece, so every
//! step is integrated exactly (Van Loan exponential per piece, cached by duration):
//! results do not depend on the communication step size beyond round-off.

use serde::{Deserialize, Serialize};

use crate::expm::{Discretization, Input, InputMatrix, State, SysMatrix};
use crate::params::{Params, ParamsError, check};
use crate::road::{Road, RoadSpec};

/// Where the tire force comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TireMode {
    /// Point-contact spring kt and damper ct on the road profile (standalone use).
    Internal,
    /// Hub force Fz from an external tire (coupling with `fmu_tire`), held over a step.
    External,
    /// Road height and rate given as inputs at each step (held over the step).
    RoadInput,
}

/// Everything the quarter car reports after a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Wheel displacement z1 [m].
    pub z1: f64,
    /// Body displacement z2 [m].
    pub z2: f64,
    /// Wheel velocity ż1 [m/s].
    pub z1_dot: f64,
    /// Body velocity ż2 [m/s].
    pub z2_dot: f64,
    /// Wheel acceleration z̈1 [m/s²].
    pub z1_ddot: f64,
    /// Body acceleration z̈2 [m/s²].
    pub z2_ddot: f64,
    /// Dynamic tire load Fd [N] (eq. 2, compression positive).
    pub fd: f64,
    /// Total tire load on the road F = M g + Fd [N] (eq. 3).
    pub f: f64,
    /// Road height under the wheel q [m].
    pub q: f64,
    /// Road height rate q̇ [m/s].
    pub q_dot: f64,
    /// Travelled distance x [m].
    pub x: f64,
}

/// The quarter car: parameters, road, state and a small cache of discretizations.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuarterCar {
    params: Params,
    mode: TireMode,
    /// Speed v [m/s].
    speed: f64,
    /// Start position x0 [m].
    x0: f64,
    road: Road,
    a: SysMatrix,
    b: InputMatrix,
    /// State [z1, ż1, z2, ż2].
    x: State,
    time: f64,
    /// External input: hub force (External) or road height (RoadInput).
    input0: f64,
    /// External input: road rate (RoadInput).
    input1: f64,
    #[serde(skip)]
    cache: Vec<Discretization>,
}

const CACHE_SIZE: usize = 8;

impl QuarterCar {
    /// A quarter car at rest in static equilibrium at x0, time 0.
    pub fn new(
        params: Params,
        mode: TireMode,
        speed: f64,
        x0: f64,
        road: RoadSpec,
    ) -> Result<Self, ParamsError> {
        params.validate()?;
        check(
            "speed",
            speed,
            "m/s",
            (0.0..=100.0).contains(&speed),
            "must be 0 … 100",
        )?;
        check("x0", x0, "m", true, "must be finite")?;
        let Params {
            m1,
            m2,
            ks,
            cs,
            kt,
            ct,
            ..
        } = params;
        let (kt_eff, ct_eff) = match mode {
            TireMode::Internal | TireMode::RoadInput => (kt, ct),
            TireMode::External => (0.0, 0.0),
        };
        #[rustfmt::skip]
        let a = SysMatrix::new(
            0.0, 1.0, 0.0, 0.0,
            -(ks + kt_eff) / m1, -(cs + ct_eff) / m1, ks / m1, cs / m1,
            0.0, 0.0, 0.0, 1.0,
            ks / m2, cs / m2, -ks / m2, -cs / m2,
        );
        let mut b = InputMatrix::zeros();
        match mode {
            // u = [q, q̇]
            TireMode::Internal | TireMode::RoadInput => {
                b[(1, 0)] = kt / m1;
                b[(1, 1)] = ct / m1;
            }
            // u = [Fz − M g, unused]
            TireMode::External => b[(1, 0)] = 1.0 / m1,
        }
        let mut road = Road::new(road)?;
        // Start in static equilibrium on the road under the wheel: z1 = z2 = q(x0).
        let q0 = match mode {
            TireMode::Internal => road.eval(x0).0,
            _ => 0.0,
        };
        Ok(QuarterCar {
            params,
            mode,
            speed,
            x0,
            road,
            a,
            b,
            x: State::new(q0, 0.0, q0, 0.0),
            time: 0.0,
            input0: match mode {
                TireMode::External => params.static_load(),
                _ => 0.0,
            },
            input1: 0.0,
            cache: Vec::with_capacity(CACHE_SIZE),
        })
    }

    /// Parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Tire mode.
    pub fn mode(&self) -> TireMode {
        self.mode
    }

    /// Time [s] the state is at.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// State [z1, ż1, z2, ż2].
    pub fn state(&self) -> [f64; 4] {
        [self.x[0], self.x[1], self.x[2], self.x[3]]
    }

    /// Sets the state (initial conditions).
    pub fn set_state(&mut self, s: [f64; 4]) {
        self.x = State::new(s[0], s[1], s[2], s[3]);
    }

    /// Sets the time (start time of the run).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// Sets the hub force Fz [N] (total, upward on the wheel) for `TireMode::External`.
    pub fn set_hub_force(&mut self, fz: f64) {
        self.input0 = fz;
    }

    /// Sets the road height [m] and rate [m/s] for `TireMode::RoadInput`.
    pub fn set_road_input(&mut self, q: f64, q_dot: f64) {
        self.input0 = q;
        self.input1 = q_dot;
    }

    /// Position at time t.
    fn position(&self, t: f64) -> f64 {
        self.x0 + self.speed * t
    }

    /// Advances the state over one piece of duration `tau` with input u0 + u1 s.
    ///
    /// The exact discretization is taken for τq, τ rounded to a grid of 2⁻⁴⁰ s, so the
    /// cache hits for pieces that differ only by time round-off; the remainder
    /// δ = τ − τq (|δ| ≤ 0.5 ps) is integrated by a second-order Taylor step whose
    /// error, (‖A‖ δ)³, is far below round-off. The result depends only on the piece,
    /// never on what the cache holds, so a rollback replays bit-identically.
    fn advance_piece(&mut self, tau: f64, u0: &Input, u1: &Input) {
        const QUANTUM: f64 = 1.0 / (1u64 << 40) as f64;
        let tau_q = (tau / QUANTUM).round() * QUANTUM;
        let mut x = self.x;
        if tau_q > 0.0 {
            x = self.discretization(tau_q).apply(&x, u0, u1);
        }
        let delta = tau - tau_q;
        if delta != 0.0 {
            let u = u0 + u1 * tau_q;
            let xdot = self.a * x + self.b * u;
            let xddot = self.a * xdot + self.b * u1;
            x += xdot * delta + xddot * (0.5 * delta * delta);
        }
        self.x = x;
    }

    /// Exact discretization for a piece of duration `tau` (cached by exact duration).
    fn discretization(&mut self, tau: f64) -> Discretization {
        if let Some(d) = self.cache.iter().find(|d| d.tau == tau) {
            return *d;
        }
        let d = Discretization::new(&self.a, &self.b, tau);
        if self.cache.len() == CACHE_SIZE {
            self.cache.remove(0);
        }
        self.cache.push(d);
        d
    }

    /// Road input over the piece [t0, t1] on which the road is linear: (u0, u1).
    /// The segment is found at the piece's midpoint, so a start time that rounds to
    /// just before a breakpoint still picks the right slope.
    fn road_input(&mut self, t0: f64, t1: f64) -> (Input, Input) {
        let mid = 0.5 * (t0 + t1);
        let (q_mid, slope) = self.road.eval(self.position(mid));
        let q_dot = slope * self.speed;
        let q0 = q_mid - q_dot * (mid - t0);
        (Input::new(q0, q_dot), Input::new(q_dot, 0.0))
    }

    /// Advances the state exactly from the current time by `h` [s].
    pub fn step(&mut self, h: f64) {
        let t_end = self.time + h;
        match self.mode {
            TireMode::External => {
                let u0 = Input::new(self.input0 - self.params.static_load(), 0.0);
                self.advance_piece(h, &u0, &Input::zeros());
            }
            TireMode::RoadInput => {
                let u0 = Input::new(self.input0, self.input1);
                self.advance_piece(h, &u0, &Input::zeros());
            }
            TireMode::Internal => {
                let mut t = self.time;
                while t < t_end {
                    // Next time the road slope changes.
                    let mut t_break = f64::INFINITY;
                    if self.speed > 0.0 {
                        let mut xb = self.road.next_breakpoint(self.position(t));
                        // A breakpoint that rounds back onto t is skipped.
                        while let Some(b) = xb {
                            let tb = (b - self.x0) / self.speed;
                            if tb > t {
                                t_break = tb;
                                break;
                            }
                            xb = self.road.next_breakpoint(b);
                        }
                    }
                    let t_next = if t_break < t_end - 1e-9 * h {
                        t_break
                    } else {
                        t_end
                    };
                    let (u0, u1) = self.road_input(t, t_next);
                    self.advance_piece(t_next - t, &u0, &u1);
                    t = t_next;
                }
            }
        }
        self.time = t_end;
    }

    /// Outputs at the current time (accelerations from the equations of motion).
    pub fn outputs(&mut self) -> Outputs {
        let x = self.position(self.time);
        // With an external tire the road still is the one the tire rolls on.
        let (q, q_dot) = match self.mode {
            TireMode::Internal | TireMode::External => {
                let (q, slope) = self.road.eval(x);
                (q, slope * self.speed)
            }
            TireMode::RoadInput => (self.input0, self.input1),
        };
        let [z1, v1, z2, v2] = self.state();
        let Params {
            m1,
            m2,
            ks,
            cs,
            kt,
            ct,
            ..
        } = self.params;
        let fd = match self.mode {
            TireMode::External => self.input0 - self.params.static_load(),
            _ => kt * (q - z1) + ct * (q_dot - v1),
        };
        let suspension = ks * (z2 - z1) + cs * (v2 - v1);
        Outputs {
            z1,
            z2,
            z1_dot: v1,
            z2_dot: v2,
            z1_ddot: (suspension + fd) / m1,
            z2_ddot: -suspension / m2,
            fd,
            f: self.params.static_load() + fd,
            q,
            q_dot,
            x,
        }
    }

    /// Static deflections [m] (tire, suspension) under gravity, solved from the
    /// stiffness matrix: K [u1, u2] = −[m1 g, m2 g].
    pub fn static_deflections(&self) -> (f64, f64) {
        let Params {
            m1, m2, ks, kt, g, ..
        } = self.params;
        let k = nalgebra::Matrix2::new(ks + kt, -ks, -ks, ks);
        let u = k
            .lu()
            .solve(&nalgebra::Vector2::new(-m1 * g, -m2 * g))
            .unwrap_or_else(nalgebra::Vector2::zeros);
        (-u[0], -(u[1] - u[0]))
    }

    /// Road height [m] at position x (the built-in road, whatever the tire mode).
    pub fn road_height(&mut self, x: f64) -> f64 {
        self.road.eval(x).0
    }

    /// True if every state component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
    }
}
