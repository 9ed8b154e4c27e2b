//! The tire: state, inputs/outputs that map 1:1 onto the FMU variables, the implicit
//! time stepper with contact, the static equilibrium solver and the field mapping.
//!
//! # Time integration
//! Newmark (γ = ½ + a, β = (γ + ½)²/4; `a = newmark_dissipation`) on the belt DOFs and
//! the rim rotation, written in the rim frame:
//!
//! (K + a₀M + a₁C) u_{n+1} = f(u_{n+1}) + M(a₀uₙ + a₂u̇ₙ + a₃üₙ) + C(a₁uₙ + a₄u̇ₙ + a₅üₙ)
//!
//! with a₀ = 1/(βh²), a₁ = γ/(βh), a₂ = 1/(βh), a₃ = 1/(2β) − 1, a₄ = γ/β − 1,
//! a₅ = h(γ/β − 2)/2. The effective matrix is constant for a given sub-step h and
//! drive mode: it is factorised once (envelope Cholesky) and reused. The nonlinear part
//! f — tread contact with Coulomb stick/slip, Coriolis, centrifugal, Euler and hub-
//! acceleration forces of the rotating frame — is iterated to convergence (fixed point
//! on the displacement update; the contraction rate is ≈ k_tread/(a₀m) ≈ 0.06 at
//! h = 1e-4 s). A sub-step that does not converge is halved (twice) before the step
//! is rejected with a `Discard`-class error and the state rolled back.
//!
//! # Contact
//! Only tread points of belt elements inside the angular window |α| ≤ α_w around the
//! bottom are searched; α_w is sized every sub-step from the deflection and road input
//! (`required_window`, never below the `contact_window` floor) and grown with a log
//! message when contact reaches its edge (`eval_contact_adaptive`). A tread point k is
//! a brush element between the belt (Catmull–Rom × linear interpolation of 8 nodes)
//! and its tip; undeformed tip P₀, tip
//! on the road s (stuck) with deflection d = s − P₀. Force on the tire
//! F = A(c_s d + (c_n − c_s)(n·d) n) (n the tilted crown normal), normal load N = F_z.
//! Stick if |F_h| ≤ μN, else the tip slides (return mapping) until |F_h| = μN.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::circulant::Circulant;
use crate::envelope::Envelope;
use crate::error::{Result, TireError};
use crate::grid::{ContactField, ContactGrid};
use crate::model::Model;
use crate::params::Params;

/// How the wheel spin is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum DriveMode {
    /// ω from the torque balance I ω̇ = T_drive + M_contact (free rolling: T = 0).
    #[default]
    Torque,
    /// ω prescribed from the longitudinal slip k (seed 000 eq. 1):
    /// k ≤ 0: ω = ω₀(1 + k); k > 0: ω = ω₀/(1 − k); ω₀ = v/r_w. k = −1 locks the wheel.
    Slip,
}

/// Inputs of one communication step (values at the end of the interval; the kernel
/// interpolates linearly from the previous values). FMU variable names in brackets.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// Wheel-centre height above the pavement datum z = 0 [m] (`hub_z`, from the
    /// quarter car).
    pub hub_z: f64,
    /// Wheel-centre vertical velocity [m/s] (`hub_vz`).
    pub hub_vz: f64,
    /// Forward speed v of the wheel centre [m/s], 0 ≤ v ≤ 100 (`speed`).
    pub speed: f64,
    /// Drive mode (`drive_mode`: 0 = torque/free rolling, 1 = slip).
    pub drive_mode: DriveMode,
    /// Longitudinal slip k, −1 ≤ k ≤ 0.95, used in `Slip` mode (`slip`).
    pub slip: f64,
    /// Drive (+) / brake (−) torque on the rim about +y [N·m], `Torque` mode (`drive_torque`).
    pub drive_torque: f64,
    /// Road base height q under the wheel from the road profile [m] (`road_height`).
    pub road_height: f64,
    /// Pavement surface displacement u_z on the contact grid, nx·ny values, x fastest
    /// [m] (`surface_uz[i]`); `None` = rigid road.
    pub surface_uz: Option<&'a [f64]>,
}

impl Default for Inputs<'_> {
    fn default() -> Self {
        Self {
            hub_z: 0.311,
            hub_vz: 0.0,
            speed: 0.0,
            drive_mode: DriveMode::Torque,
            slip: 0.0,
            drive_torque: 0.0,
            road_height: 0.0,
            surface_uz: None,
        }
    }
}

/// Outputs after a communication step. FMU variable names in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Contact-force field on the pavement (`Fx[i]`, `Fy[i]`, `Fz[i]`) [N].
    pub field: ContactField,
    /// Longitudinal force of the tire on the hub [N] (`hub_fx`; < 0 when braking).
    pub hub_fx: f64,
    /// Lateral force of the tire on the hub [N] (`hub_fy`).
    pub hub_fy: f64,
    /// Vertical force of the tire on the hub [N] (`hub_fz`; > 0 carries the car).
    pub hub_fz: f64,
    /// Torque of the tire on the rim about +y [N·m] (`hub_my`): moment of the tread
    /// forces about the axle minus the belt's angular-momentum rate (the brake/drive
    /// reaction; −T_drive in steady torque-mode rolling).
    pub hub_my: f64,
    /// Rolling-resistance moment Σ (x_k − x_w) N_k [N·m] (`rolling_resistance_moment`;
    /// > 0 when the pressure centre is ahead of the wheel centre).
    pub rolling_resistance_moment: f64,
    /// Contact patch length [m] (`patch_length`).
    pub patch_length: f64,
    /// Contact patch width [m] (`patch_width`).
    pub patch_width: f64,
    /// Peak contact pressure [Pa] (`peak_pressure`).
    pub peak_pressure: f64,
    /// Mean contact pressure over the loaded rib area [Pa] (`mean_pressure`).
    pub mean_pressure: f64,
    /// Wheel-centre position along the pavement [m] (`x_w`).
    pub x_w: f64,
    /// Wheel angular velocity [rad/s] (`omega`).
    pub omega: f64,
    /// Realised longitudinal slip k (eq. 1) [-] (`slip_out`).
    pub slip: f64,
    /// Total force of the tread on the pavement, Σ over tread points [N].
    pub contact_force: [f64; 3],
    /// Moment of the tread forces on the pavement about the wheel centre [N·m].
    pub contact_moment: [f64; 3],
    /// Number of tread points in contact.
    pub contact_points: usize,
    /// Total mechanical energy (ground frame) when energy tracking is on [J].
    pub energy: f64,
    /// Energy balance residual (E − E₀ − W_in + D)/E₀ when tracking is on [-].
    pub energy_error: f64,
}

/// Brush-tip state of one tread point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Tip {
    /// In contact.
    pub active: bool,
    /// Tip position on the road, x (pavement frame) [m].
    pub x: f64,
    /// Tip position on the road, y [m].
    pub y: f64,
}

/// Complete, serialisable state (rollback / checkpoint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Simulation time [s].
    pub time: f64,
    /// Wheel-centre position x_w [m].
    pub x_w: f64,
    /// Hub height [m].
    pub hub_z: f64,
    /// Hub vertical velocity [m/s].
    pub hub_vz: f64,
    /// Forward speed [m/s].
    pub speed: f64,
    /// Road base height [m].
    pub road_height: f64,
    /// Drive mode of the last step.
    pub drive_mode: DriveMode,
    /// Displacements (3 per belt node, rim frame) + rim angle θ (last).
    pub u: Vec<f64>,
    /// Velocities (+ ω last).
    pub v: Vec<f64>,
    /// Accelerations (+ ω̇ last).
    pub a: Vec<f64>,
    /// Tip states of all tread points.
    pub tips: Vec<Tip>,
    /// Energy ledger: work done on the tire by rim and hub since tracking began [J].
    pub work_in: f64,
    /// Energy dissipated by sliding and dampers since tracking began [J].
    pub dissipated: f64,
    /// Input power at the last committed step [W].
    pub last_power: f64,
    /// Damper power at the last committed step [W].
    pub last_damper_power: f64,
    /// Reference energy E₀ [J] (0 = tracking off).
    pub energy0: f64,
    /// Hub acceleration (x, z) over the last sub-step [m/s²].
    pub hub_accel: [f64; 2],
    /// Drive torque of the last sub-step [N·m].
    pub drive_torque: f64,
    /// `true` once [`Tire::initialize`] has set up the static equilibrium.
    pub initialized: bool,
}

/// Stage counters and timers (seconds) since construction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Communication steps.
    pub macro_steps: u64,
    /// Internal sub-steps.
    pub substeps: u64,
    /// Fixed-point iterations (each = one contact evaluation + one solve).
    pub iterations: u64,
    /// Matrix factorisations.
    pub factorizations: u64,
    /// Sub-steps halved after non-convergence.
    pub halvings: u64,
    /// Sub-steps accepted after one solve (`single_solve_tolerance`).
    #[serde(default)]
    pub single_solve: u64,
    /// Tread points evaluated (window search).
    pub tread_evaluations: u64,
    /// Time in contact search and brush forces [s].
    pub t_contact: f64,
    /// Time in the frame (inertial) forces [s].
    pub t_inertia: f64,
    /// Time in the linear solves [s].
    pub t_solve: f64,
    /// Time in factorisations [s].
    pub t_factor: f64,
    /// Time in output mapping [s].
    pub t_mapping: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct ContactPoint {
    k: u32,
    tip: Tip,
    /// Force of the road on the tire (global) [N].
    f: [f64; 3],
    /// Tip height (road surface) [m].
    z: f64,
    e_new: f64,
    e_diss: f64,
    sliding: bool,
    /// Generalised force of this point on the rim rotation (axle moment) [N·m].
    q_theta: f64,
}

/// A tread point in contact (for diagnostics and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPointInfo {
    /// Tread point index.
    pub index: usize,
    /// Tread column (0 = leftmost, y < 0).
    pub column: usize,
    /// Tip position on the road (pavement frame) [m].
    pub position: [f64; 3],
    /// Force of the road on the tire [N].
    pub force: [f64; 3],
    /// Contact area of the point [m²].
    pub area: f64,
    /// `true` if the tip slides (|F_h| = μN).
    pub sliding: bool,
}

/// A tread point for output ([`Tire::tread_states`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TreadPointState {
    /// Tip position in the road (pavement) frame [m].
    pub position: [f64; 3],
    /// Force of the point on the road [N] (z < 0 presses down; zero when free).
    pub force_on_road: [f64; 3],
    /// Contact area of the point [m²].
    pub area: f64,
    /// In contact.
    pub contact: bool,
    /// Sliding (|F_h| = μN); `false` when sticking or free.
    pub sliding: bool,
    /// Rib index (0 = leftmost, y < 0).
    pub rib: usize,
}

/// A belt node for output ([`Tire::belt_states`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BeltNodeState {
    /// Position in the road frame [m].
    pub position: [f64; 3],
    /// Velocity in the road frame [m/s].
    pub velocity: [f64; 3],
    /// Radial displacement in the belt frame (> 0 outwards) [m].
    pub radial_displacement: f64,
}

#[derive(Debug, Clone)]
struct Factor {
    h: f64,
    prescribed: bool,
    mat: Envelope,
    /// Block-circulant DFT solve of the same matrix (exact; `None` = envelope solve).
    circ: Option<Circulant>,
    /// Woodbury data of the implicit belt-translation damper a₁c_h U Uᵀ
    /// (U_c = m/M on the c-components): Z = K⁻¹U and S = (I/(a₁c_h) + UᵀZ)⁻¹.
    woodbury: Option<Woodbury>,
}

/// Z = K⁻¹U (3 columns) and the 3×3 capacitance inverse S.
type Woodbury = ([Vec<f64>; 3], [[f64; 3]; 3]);

impl Factor {
    /// x = (K_eff + a₁ c_h U Uᵀ)⁻¹ b in place.
    #[inline(always)]
    fn solve(&mut self, model: &Model, b: &mut [f64]) {
        if let Some(c) = self.circ.as_mut() {
            // the circulant blocks include the damper's rank-3 term
            c.solve_in_place(b);
            return;
        }
        self.mat.solve_in_place(b);
        if let Some((z, s)) = &self.woodbury {
            let t = u_transpose(model, b);
            let w: [f64; 3] = std::array::from_fn(|r| (0..3).map(|q| s[r][q] * t[q]).sum());
            for (c, zc) in z.iter().enumerate() {
                for (bi, zi) in b.iter_mut().zip(zc) {
                    *bi -= zi * w[c];
                }
            }
        }
    }
}

/// Uᵀx: mass-weighted mean of the belt components, Σ m x_c / M.
fn u_transpose(model: &Model, x: &[f64]) -> [f64; 3] {
    let mut t = [0.0; 3];
    for (a, &m) in model.mass.iter().enumerate() {
        for c in 0..3 {
            t[c] += m * x[3 * a + c];
        }
    }
    let im = 1.0 / model.belt_mass;
    [t[0] * im, t[1] * im, t[2] * im]
}

fn invert3(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let c = |r: usize, q: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (q1, q2) = ((q + 1) % 3, (q + 2) % 3);
        a[r1][q1] * a[r2][q2] - a[r1][q2] * a[r2][q1]
    };
    std::array::from_fn(|r| std::array::from_fn(|q| c(q, r) / det))
}

#[derive(Debug, Clone, Copy)]
struct Hub {
    x_w: f64,
    z: f64,
    theta: f64,
}

struct Road<'a> {
    q: f64,
    uz: &'a [f64],
    has_field: bool,
    grid: ContactGrid,
    x_w: f64,
}

impl Road<'_> {
    #[inline(always)]
    fn height(&self, x: f64, y: f64) -> f64 {
        if self.has_field {
            self.q + self.grid.interpolate(self.uz, x - self.x_w, y)
        } else {
            self.q
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct SubInputs {
    hub_z: f64,
    hub_vz: f64,
    hub_az: f64,
    speed: f64,
    accel_x: f64,
    q: f64,
    mode: DriveMode,
    slip: f64,
    torque: f64,
}

/// Nodes per block of the node loops that take their sums over the nodes from a
/// per-block buffer of terms (no serial reduction in the loop, so it vectorises).
const NODE_BLOCK: usize = 32;

#[inline(always)]
fn newmark(h: f64, diss: f64) -> [f64; 8] {
    let gamma = 0.5 + diss;
    let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
    [
        1.0 / (beta * h * h),
        gamma / (beta * h),
        1.0 / (beta * h),
        0.5 / beta - 1.0,
        gamma / beta - 1.0,
        0.5 * h * (gamma / beta - 2.0),
        gamma,
        beta,
    ]
}

#[inline(always)]
fn rot(theta: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]]
}

#[inline(always)]
fn rot_t(theta: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]]
}

/// The FEM tire kernel.
#[derive(Debug)]
pub struct Tire {
    params: Params,
    model: Model,
    grid: ContactGrid,
    state: State,
    backup: State,
    /// Active tips of the backup (the backup itself carries no tip vector: only the
    /// tips in contact are non-default, so this saves copying all of them every step).
    backup_tips: Vec<Tip>,
    /// Indices of `backup_tips` (the active list at the backup).
    backup_active: Vec<u32>,
    out: Outputs,
    factors: Vec<Factor>,
    rhs0: Vec<f64>,
    rhs: Vec<f64>,
    x: Vec<f64>,
    xnew: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
    tmp: Vec<f64>,
    fc: Vec<f64>,
    points: Vec<ContactPoint>,
    uz: Vec<f64>,
    has_field: bool,
    counters: Counters,
    static_k: Option<Envelope>,
    window: WindowCtl,
    /// Use the envelope Cholesky solve instead of the block-circulant DFT solve.
    envelope_solver: bool,
    /// Largest value of the surface displacement field (0 without a field) [m].
    uz_max: f64,
    /// Road gaps of the last contact evaluation (skipping in the fixed point).
    gaps: GapCache,
    /// Indices of the active tips of `state.tips` (kept with every change of them).
    active: Vec<u32>,
    /// Contact forces of the first fixed-point pass (single-solve acceptance).
    fc_prev: Vec<f64>,

    /// `true` once the first sub-step commit after [`Tire::save_backup`] has moved the
    /// start-of-step u, v, a into `backup` (the commit writes the new values into the
    /// backup's buffers and swaps them, so the backup costs no copy of the vectors);
    /// `false`: `state` still holds them and the backup's vectors are stale.
    backup_has_uva: bool,
    /// Grid node box (ix, iy ranges, inclusive) touched by the last field mapping:
    /// only it is cleared before the next one (all other nodes are zero).
    field_dirty: Option<[usize; 4]>,
}

impl Tire {
    /// Builds the mesh and operators for validated parameters. The tire starts
    /// unloaded (hub at R0 above the road, at rest); call [`Tire::initialize`] to set
    /// up the static equilibrium at the first inputs.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        let model = Model::new(&params);
        let grid = ContactGrid {
            nx: params.grid_nx,
            ny: params.grid_ny,
            dx: params.grid_dx,
            dy: params.grid_dy,
        };
        let n = model.ndof;
        let state = State {
            time: 0.0,
            x_w: 0.0,
            hub_z: params.radius,
            hub_vz: 0.0,
            speed: 0.0,
            road_height: 0.0,
            drive_mode: DriveMode::Torque,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            tips: vec![Tip::default(); model.tread.len()],
            work_in: 0.0,
            dissipated: 0.0,
            last_power: 0.0,
            last_damper_power: 0.0,
            energy0: 0.0,
            hub_accel: [0.0; 2],
            drive_torque: 0.0,
            initialized: false,
        };
        let gaps = GapCache::new(&model, params.radius);
        let out = Outputs {
            field: ContactField::new(grid),
            hub_fx: 0.0,
            hub_fy: 0.0,
            hub_fz: 0.0,
            hub_my: 0.0,
            rolling_resistance_moment: 0.0,
            patch_length: 0.0,
            patch_width: 0.0,
            peak_pressure: 0.0,
            mean_pressure: 0.0,
            x_w: 0.0,
            omega: 0.0,
            slip: 0.0,
            contact_force: [0.0; 3],
            contact_moment: [0.0; 3],
            contact_points: 0,
            energy: 0.0,
            energy_error: 0.0,
        };
        let cap = model.tread.len();
        Ok(Self {
            backup: state.clone(),
            backup_tips: Vec::new(),
            backup_active: Vec::new(),
            state,
            out,
            factors: Vec::new(),
            rhs0: vec![0.0; n],
            rhs: vec![0.0; n],
            x: vec![0.0; n],
            xnew: vec![0.0; n],
            vel: vec![0.0; n],
            acc: vec![0.0; n],
            tmp: vec![0.0; n],
            fc: vec![0.0; n],
            points: Vec::with_capacity(cap),
            uz: vec![0.0; grid.len()],
            has_field: false,
            counters: Counters::default(),
            static_k: None,
            window: WindowCtl {
                floor: params.contact_window,
                last: params.contact_window,
                messages: Vec::new(),
            },
            uz_max: 0.0,
            gaps,
            active: Vec::new(),
            fc_prev: vec![0.0; n],

            backup_has_uva: false,
            field_dirty: None,
            envelope_solver: false,
            params,
            model,
            grid,
        })
    }

    /// Parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Mesh and operators.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Contact grid geometry.
    pub fn grid(&self) -> ContactGrid {
        self.grid
    }

    /// Current state (clone it to save; see [`Tire::set_state`]).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Outputs of the last step.
    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// Stage counters and timers.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Factor entries touched by one solve of the effective matrix (0 before the
    /// first step).
    pub fn solve_entries(&self) -> usize {
        // the factor of the largest cached sub-step (the regular one, not a halving)
        self.factors
            .iter()
            .max_by(|a, b| a.h.total_cmp(&b.h))
            .map_or(0, |f| f.mat.nnz_solve())
    }

    /// Tread points in contact after the last step.
    pub fn contact_points(&self) -> impl Iterator<Item = ContactPointInfo> + '_ {
        let ncols = self.model.n_cols;
        self.points.iter().map(move |p| ContactPointInfo {
            index: p.k as usize,
            column: p.k as usize % ncols,
            position: [p.tip.x, p.tip.y, p.z],
            force: p.f,
            area: self.model.tread[p.k as usize].area,
            sliding: p.sliding,
        })
    }

    /// All tread points at the committed state (for output, e.g. [`crate::vtk`]), in
    /// tread-point order k = (station·tread_sub + sub)·n_cols + col, written into `out`
    /// (cleared first). A point in contact sits at its tip on the road; a free point at
    /// its undeformed tip (base interpolated from the belt, axis rotated with the belt
    /// surface, as in the contact search). Costs one pass over all tread points: call it
    /// at output times only.
    pub fn tread_states(&self, out: &mut Vec<TreadPointState>) {
        out.clear();
        let m = &self.model;
        let st = &self.state;
        let u = &st.u;
        let (s, c) = st.u[m.rim_dof].sin_cos();
        let cpr = self.params.tread_cols_per_rib.max(1);
        out.extend(m.tread.iter().enumerate().map(|(k, tp)| {
            let mut ub = [0.0; 3];
            let mut psi = 0.0;
            let et = tp.tangent;
            for q in 0..8 {
                let nd = 3 * tp.nodes[q] as usize;
                for r in 0..3 {
                    ub[r] += tp.weights[q] * u[nd + r];
                }
                psi += tp.dweights[q] * (-et[2] * u[nd] + et[0] * u[nd + 2]);
            }
            let hp = tp.depth * psi;
            let t0 = [
                tp.tip_ref[0] + ub[0] - hp * et[0],
                tp.tip_ref[1] + ub[1],
                tp.tip_ref[2] + ub[2] - hp * et[2],
            ];
            let col = k % m.n_cols;
            TreadPointState {
                position: [
                    st.x_w + c * t0[0] + s * t0[2],
                    t0[1],
                    st.hub_z - s * t0[0] + c * t0[2],
                ],
                force_on_road: [0.0; 3],
                area: tp.area,
                contact: false,
                sliding: false,
                rib: col / cpr,
            }
        }));
        for p in &self.points {
            let o = &mut out[p.k as usize];
            o.position = [p.tip.x, p.tip.y, p.z];
            o.force_on_road = [-p.f[0], -p.f[1], -p.f[2]];
            o.contact = true;
            o.sliding = p.sliding;
        }
    }

    /// Belt nodes at the committed state in the road (pavement) frame, node index
    /// station·n_lat + row, written into `out` (cleared first): position
    /// x_hub + Q(θ)(X + u) and velocity (v, 0, v_z,hub) + Q(θ)(u̇ + ω e_y × (X + u)).
    pub fn belt_states(&self, out: &mut Vec<BeltNodeState>) {
        out.clear();
        let m = &self.model;
        let st = &self.state;
        let theta = st.u[m.rim_dof];
        let omega = st.v[m.rim_dof];
        out.extend(m.xref.iter().enumerate().map(|(a, x)| {
            let u = &st.u[3 * a..3 * a + 3];
            let ud = &st.v[3 * a..3 * a + 3];
            let r = [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
            let p = rot(theta, r);
            let w = rot(theta, [ud[0] + omega * r[2], ud[1], ud[2] - omega * r[0]]);
            let rx = (x[0] * x[0] + x[2] * x[2]).sqrt().max(f64::MIN_POSITIVE);
            BeltNodeState {
                position: [st.x_w + p[0], p[1], st.hub_z + p[2]],
                velocity: [st.speed + w[0], w[1], st.hub_vz + w[2]],
                radial_displacement: (u[0] * x[0] + u[2] * x[2]) / rx,
            }
        }));
    }

    /// Surface displacement field of the last step on the contact grid [m] (`None` on a
    /// rigid road).
    pub fn surface_uz(&self) -> Option<&[f64]> {
        self.has_field.then_some(&self.uz[..])
    }

    /// Σ m a of the belt nodes in the ground frame at the committed state [N],
    /// including the hub acceleration of the last sub-step. This is the inertial
    /// difference between the contact force and the hub force when rolling:
    /// F_hub = −F_grid − Σ m a.
    pub fn belt_inertial_force(&self) -> [f64; 3] {
        let rim = self.model.rim_dof;
        let st = &self.state;
        let theta = st.u[rim];
        let omega = st.v[rim];
        let omega_dot = st.a[rim];
        let mut ma = [0.0; 3];
        for (a, x) in self.model.xref.iter().enumerate() {
            let m = self.model.mass[a];
            let u = &st.u[3 * a..3 * a + 3];
            let ud = &st.v[3 * a..3 * a + 3];
            let ua = &st.a[3 * a..3 * a + 3];
            let r = [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
            ma[0] += m * (ua[0] + 2.0 * omega * ud[2] - omega * omega * r[0] + omega_dot * r[2]);
            ma[1] += m * ua[1];
            ma[2] += m * (ua[2] - 2.0 * omega * ud[0] - omega * omega * r[2] - omega_dot * r[0]);
        }
        let g = rot(theta, ma);
        let mb = self.model.belt_mass;
        [
            g[0] + mb * st.hub_accel[0],
            g[1],
            g[2] + mb * st.hub_accel[1],
        ]
    }

    /// Selects the linear solver of the time stepper: `true` = envelope (skyline)
    /// Cholesky of the assembled matrix (the reference), `false` (default) = the exact
    /// block-circulant DFT solve of [`crate::circulant`] (falls back to the envelope
    /// if the matrix is not block-circulant). Both solve the same equations; results
    /// agree to round-off. Cached factors are dropped.
    pub fn use_envelope_solver(&mut self, yes: bool) {
        self.envelope_solver = yes;
        self.factors.clear();
    }

    /// `true` if the cached time-stepping factor uses the block-circulant solve.
    pub fn uses_circulant_solver(&self) -> bool {
        self.factors.iter().any(|f| f.circ.is_some())
    }

    /// Half-angle of the contact-search window of the last search [rad]: the larger of
    /// the floor (the `contact_window` parameter, grown by 30 % whenever contact
    /// reached the edge of the window) and the angle required by the current
    /// deflection and road input (see `required_window`).
    pub fn contact_window(&self) -> f64 {
        self.window.last
    }

    /// Log messages of the kernel since the last call (contact-window growth); the FMU
    /// forwards them to the host logger.
    pub fn take_messages(&mut self) -> Vec<String> {
        std::mem::take(&mut self.window.messages)
    }

    /// Smallest window half-angle [rad] that contains every tread point that can touch
    /// the road: a tip at spatial angle α reaches down to
    /// hub_z − (R0 + w_max) cos α, with w_max the largest outward radial belt
    /// displacement of `u` (+ 1 mm for the tread-axis tilt and the motion within the
    /// sub-step), and the road reaches up to q + max(u_z). Hence
    /// α_req = acos((hub_z − q − max u_z)/(R0 + w_max + 1 mm)).
    #[inline(always)]
    fn required_window(&self, u: &[f64], hub_z: f64, q: f64) -> f64 {
        // max(w) = max(R_b w)/R_b exactly (division by R_b > 0 is monotone): one
        // division instead of one per node
        let mut wmax = 0.0f64;
        for (x, un) in self.model.xref.iter().zip(u.chunks_exact(3)) {
            let w = x[0] * un[0] + x[2] * un[2];
            wmax = if w > wmax { w } else { wmax };
        }
        let wmax = wmax / self.model.rb;
        let road_top = q + if self.has_field { self.uz_max } else { 0.0 };
        let reach = self.params.radius + wmax + 1e-3;
        let c = (hub_z - road_top) / reach;
        if c >= 1.0 {
            0.0
        } else if c <= -1.0 {
            std::f64::consts::PI
        } else {
            c.acos()
        }
    }

    /// Restores a saved state (rollback) and recomputes the outputs from it.
    pub fn set_state(&mut self, s: State) -> Result<()> {
        let n = self.model.ndof;
        if s.u.len() != n || s.v.len() != n || s.a.len() != n {
            return Err(TireError::StateMismatch {
                what: format!(
                    "vectors of length {}/{}/{} for {} DOFs",
                    s.u.len(),
                    s.v.len(),
                    s.a.len(),
                    n
                ),
            });
        }
        if s.tips.len() != self.model.tread.len() {
            return Err(TireError::StateMismatch {
                what: format!(
                    "{} tips for {} tread points",
                    s.tips.len(),
                    self.model.tread.len()
                ),
            });
        }
        if !s.u.iter().chain(&s.v).chain(&s.a).all(|v| v.is_finite()) {
            return Err(TireError::StateMismatch {
                what: "non-finite values".into(),
            });
        }
        self.state = s;
        // inactive tips carry no information; keep them at the default (the rollback
        // backup stores only the active ones)
        self.rebuild_active();
        self.refresh_contact()?;
        self.compute_outputs()?;
        Ok(())
    }

    /// Starts the energy ledger at the current state (E₀ = current energy).
    pub fn start_energy_tracking(&mut self) {
        self.state.work_in = 0.0;
        self.state.dissipated = 0.0;
        let e = self.energy();
        self.state.energy0 = e.max(f64::MIN_POSITIVE);
        self.state.last_power = self.input_power();
        self.state.last_damper_power = self.damper_power();
    }

    fn check_inputs(&mut self, inp: &Inputs) -> Result<()> {
        for (name, v) in [
            ("hub_z", inp.hub_z),
            ("hub_vz", inp.hub_vz),
            ("speed", inp.speed),
            ("slip", inp.slip),
            ("drive_torque", inp.drive_torque),
            ("road_height", inp.road_height),
        ] {
            if !v.is_finite() {
                return Err(TireError::NonFiniteInput { name, value: v });
            }
        }
        if !(0.0..=100.0).contains(&inp.speed) {
            return Err(TireError::InvalidInput {
                name: "speed",
                value: inp.speed,
                expected: "0 <= speed <= 100 m/s",
            });
        }
        if !(-1.0..=0.95).contains(&inp.slip) {
            return Err(TireError::InvalidInput {
                name: "slip",
                value: inp.slip,
                expected: "-1 <= slip <= 0.95",
            });
        }
        if inp.drive_torque.abs() > 1e5 {
            return Err(TireError::InvalidInput {
                name: "drive_torque",
                value: inp.drive_torque,
                expected: "|drive_torque| <= 1e5 N·m",
            });
        }
        if inp.hub_vz.abs() > 50.0 {
            return Err(TireError::InvalidInput {
                name: "hub_vz",
                value: inp.hub_vz,
                expected: "|hub_vz| <= 50 m/s",
            });
        }
        let rim_z = inp.hub_z - self.params.rim_radius;
        if inp.road_height >= rim_z {
            return Err(TireError::RoadPenetratesRim {
                road_z: inp.road_height,
                rim_z,
                x: 0.0,
                origin: format!(
                    "input road_height = {:.4} m with hub_z = {:.4} m",
                    inp.road_height, inp.hub_z
                ),
            });
        }
        match inp.surface_uz {
            None => {
                self.has_field = false;
                self.uz_max = 0.0;
            }
            Some(f) => {
                if f.len() != self.grid.len() {
                    return Err(TireError::FieldSize {
                        got: f.len(),
                        expected: self.grid.len(),
                    });
                }
                if let Some(bad) = f.iter().find(|v| !v.is_finite()) {
                    return Err(TireError::NonFiniteInput {
                        name: "surface_uz",
                        value: *bad,
                    });
                }
                for (i, &v) in f.iter().enumerate() {
                    if inp.road_height + v >= rim_z {
                        let (ix, iy) = (i % self.grid.nx, i / self.grid.nx);
                        let (x, y) = self.grid.node_offset(ix, iy);
                        // only nodes under the rim matter
                        if x.abs() < self.params.rim_radius {
                            let (lo, hi) = f
                                .iter()
                                .fold((f64::MAX, f64::MIN), |(a, b), &u| (a.min(u), b.max(u)));
                            return Err(TireError::RoadPenetratesRim {
                                road_z: inp.road_height + v,
                                rim_z,
                                x,
                                origin: format!(
                                    "road_height {:.4} m + surface_uz[{i}] = {v:.4} m at grid node \
                                     ({ix}, {iy}), y = {y:.4} m; surface_uz spans {lo:.4} .. \
                                     {hi:.4} m",
                                    inp.road_height
                                ),
                            });
                        }
                    }
                }
                self.uz.copy_from_slice(f);
                self.has_field = f.iter().any(|v| *v != 0.0);
                self.uz_max = f.iter().copied().fold(0.0, f64::max);
            }
        }
        Ok(())
    }

    fn omega_from_slip(&self, speed: f64, k: f64) -> f64 {
        let w0 = speed / self.params.effective_rolling_radius();
        if k <= 0.0 {
            w0 * (1.0 + k)
        } else {
            w0 / (1.0 - k)
        }
    }

    /// Static equilibrium at the inputs (hub held at `hub_z`), reached by lowering the
    /// hub from first touch in increments with a full Newton method (belt + contact
    /// tangent, refactorised per iteration). The spin is set from the inputs (ω = v/r_w
    /// in torque mode, from k in slip mode) and the centrifugal load of that spin is
    /// included. Resets time-stepping history; the field outputs are computed.
    pub fn initialize(&mut self, inp: &Inputs) -> Result<&Outputs> {
        self.check_inputs(inp)?;
        let omega = match inp.drive_mode {
            DriveMode::Torque => inp.speed / self.params.effective_rolling_radius(),
            DriveMode::Slip => self.omega_from_slip(inp.speed, inp.slip),
        };
        let n = self.model.ndof;
        let rim = self.model.rim_dof;
        let s = &mut self.state;
        s.u.iter_mut().for_each(|v| *v = 0.0);
        s.v.iter_mut().for_each(|v| *v = 0.0);
        s.a.iter_mut().for_each(|v| *v = 0.0);
        s.tips.iter_mut().for_each(|t| *t = Tip::default());
        self.active.clear();
        let s = &mut self.state;
        s.v[rim] = omega;
        s.hub_vz = inp.hub_vz;
        s.speed = inp.speed;
        s.road_height = inp.road_height;
        s.drive_mode = inp.drive_mode;
        s.hub_accel = [0.0; 2];
        s.drive_torque = inp.drive_torque;
        s.initialized = false;
        let top = inp.road_height
            + if self.has_field {
                self.uz.iter().cloned().fold(0.0, f64::max)
            } else {
                0.0
            };
        let z_touch = top + self.params.radius + 1e-4;
        let delta = (z_touch - inp.hub_z).max(0.0);
        let n_inc = ((delta / 0.004).ceil() as usize).max(1);
        for inc in 1..=n_inc {
            self.state.hub_z = z_touch - delta * inc as f64 / n_inc as f64;
            // load increments: centrifugal load of the spin only (cheap Newton)
            self.static_solve(omega, false)?;
        }
        debug_assert_eq!(self.state.u.len(), n);
        self.state.hub_z = inp.hub_z;
        // final equilibrium with the full steady-rolling inertia and damping
        self.static_solve(omega, true)?;
        self.set_steady_rolling_rates(omega);
        self.preroll(inp)?;
        self.compute_outputs()?;
        self.state.initialized = true;
        Ok(&self.out)
    }

    /// Belt velocities and accelerations of steady rolling at spin ω for the current
    /// (static) deformation: a deformation pattern fixed in space moves through the
    /// rim frame, w(φ, t) = W(φ + θ(t)), so in the polar components (radial, lateral,
    /// tangential) u̇ = ω ∂u/∂φ and ü = ω² ∂²u/∂φ² (central differences over the
    /// stations). Without this the static shape would be carried around with the rim
    /// at the first step (a shock: the belt-translation damper alone would see
    /// Ω e_y × ū ≈ 1 m/s, ≈ 6 kN of spurious hub F_x at 30 m/s).
    fn set_steady_rolling_rates(&mut self, omega: f64) {
        let rim = self.model.rim_dof;
        let st = &mut self.state;
        steady_rates(&self.model, &st.u, omega, &mut st.v, &mut st.a);
        st.v[rim] = omega;
        st.a[rim] = 0.0;
    }

    /// Rolls the tire for `preroll_time` at the start inputs with the hub held (speed >
    /// 0), so the tread deflection of rolling and the spin of the drive mode are
    /// established, then shifts time, x_w and the tips back to where they were: the
    /// returned state is a rolling state at t = t₀, x_w = x₀.
    fn preroll(&mut self, inp: &Inputs) -> Result<()> {
        let tp = self.params.preroll_time;
        if inp.speed <= 0.0 || tp <= 0.0 {
            return Ok(());
        }
        let h = self.params.max_substep;
        let n = (tp / h).ceil() as usize;
        let (t0, x0, vz) = (self.state.time, self.state.x_w, self.state.hub_vz);
        self.state.hub_vz = 0.0;
        let sub = SubInputs {
            hub_z: inp.hub_z,
            hub_vz: 0.0,
            hub_az: 0.0,
            speed: inp.speed,
            accel_x: 0.0,
            q: inp.road_height,
            mode: inp.drive_mode,
            slip: inp.slip,
            torque: inp.drive_torque,
        };
        for _ in 0..n {
            self.substep_robust(h, sub, 0)?;
        }
        let dx = self.state.x_w - x0;
        for t in self.state.tips.iter_mut().filter(|t| t.active) {
            t.x -= dx;
        }
        self.state.x_w = x0;
        self.state.time = t0;
        self.state.hub_vz = vz;
        self.state.hub_accel = [0.0; 2];
        // contact points at the shifted tips (outputs and the next step start from them)
        self.refresh_contact()
    }

    /// Static equilibrium at the current hub position; tips stick from the committed
    /// state (new contacts at vertical projection), slip by return mapping.
    fn static_solve(&mut self, omega: f64, steady: bool) -> Result<()> {
        let rim = self.model.rim_dof;
        let n = self.model.ndof;
        if self.static_k.is_none() {
            self.static_k = Some(self.model.k.clone());
        }
        let mut kt = self.static_k.take().unwrap_or_else(|| self.model.k.clone());
        let mut ok = false;
        let mut last = f64::INFINITY;
        // The tangent K + Σ (stick tangent of the points in contact) depends only on
        // which tread points are in contact (the stick tangent uses the reference
        // normals), so its factor is reused exactly while that set does not change.
        let mut factored_set: Option<Vec<u32>> = None;
        let mut set: Vec<u32> = Vec::new();
        for _it in 0..80 {
            let required =
                self.required_window(&self.state.u, self.state.hub_z, self.state.road_height);
            // contact forces; the point set decides whether the tangent must be rebuilt
            let mut refactor = true;
            for pass in 0..2 {
                self.fc.iter_mut().for_each(|v| *v = 0.0);
                let hub = Hub {
                    x_w: self.state.x_w,
                    z: self.state.hub_z,
                    theta: self.state.u[rim],
                };
                let road = Road {
                    q: self.state.road_height,
                    uz: &self.uz,
                    has_field: self.has_field,
                    grid: self.grid,
                    x_w: self.state.x_w,
                };
                let tangent = if pass == 1 {
                    kt.copy_from(&self.model.k);
                    Some(&mut kt)
                } else {
                    None
                };
                let t0 = Instant::now();
                let res = eval_contact_adaptive(
                    &self.model,
                    &self.params,
                    &self.state.u,
                    hub,
                    &road,
                    &self.state.tips,
                    &mut self.points,
                    &mut self.fc,
                    tangent,
                    &mut self.window,
                    required,
                    self.state.time,
                    None,
                );
                self.counters.t_contact += t0.elapsed().as_secs_f64();
                if let Err(e) = res {
                    self.static_k = Some(kt);
                    return Err(e);
                }
                if pass == 0 {
                    set.clear();
                    set.extend(self.points.iter().map(|p| p.k));
                    refactor = factored_set.as_ref() != Some(&set);
                    if !refactor {
                        break;
                    }
                }
            }
            // steady-rolling inertia and damping of the spin ω (explicit, lagged by one
            // Newton iteration): the deformation is fixed in space, so the belt moves
            // through it at u̇ = ω ∂u/∂φ, ü = ω² ∂²u/∂φ² — centrifugal, Coriolis, the
            // acceleration along the flattened path and the damper forces of that
            // motion; zero at ω = 0 (a true static equilibrium)
            if omega != 0.0 && !steady {
                // centrifugal load of the spin
                for (a, x) in self.model.xref.iter().enumerate() {
                    let w2 = omega * omega * self.model.mass[a];
                    self.fc[3 * a] += w2 * (x[0] + self.state.u[3 * a]);
                    self.fc[3 * a + 2] += w2 * (x[2] + self.state.u[3 * a + 2]);
                }
            }
            if omega != 0.0 && steady {
                steady_rates(
                    &self.model,
                    &self.state.u,
                    omega,
                    &mut self.vel,
                    &mut self.acc,
                );
                self.vel[rim] = omega;
                self.acc[rim] = 0.0;
                inertia_forces(
                    &self.model,
                    &self.state.u,
                    &self.vel,
                    &self.acc,
                    omega,
                    0.0,
                    [0.0; 3],
                    &mut self.fc,
                );
                self.vel[rim] = 0.0;
                self.model.mass_mul(&self.acc, &mut self.tmp);
                for i in 0..n {
                    self.fc[i] -= self.tmp[i];
                }
                self.model.damping_mul(&self.vel, &mut self.tmp);
                for i in 0..n {
                    self.fc[i] -= self.tmp[i];
                }
                let ch = self.params.belt_translation_damping;
                if ch > 0.0 {
                    let vc = cm_velocity(&self.model, &self.state.u, &self.vel, omega);
                    let s = -ch / self.model.belt_mass;
                    for (a, &m) in self.model.mass.iter().enumerate() {
                        for c in 0..3 {
                            self.fc[3 * a + c] += s * m * vc[c];
                        }
                    }
                }
            }
            // residual r = f − K u
            self.model.k.mul_vec(&self.state.u, &mut self.tmp);
            for i in 0..n {
                self.rhs[i] = self.fc[i] - self.tmp[i];
            }
            self.rhs[rim] = 0.0;
            if refactor {
                kt.set_identity_row(rim);
                let t0 = Instant::now();
                if let Err((row, pivot)) = kt.factorize() {
                    self.static_k = Some(kt);
                    return Err(TireError::Factorization {
                        row,
                        pivot,
                        what: "static tangent",
                    });
                }
                self.counters.factorizations += 1;
                self.counters.t_factor += t0.elapsed().as_secs_f64();
                factored_set = Some(set.clone());
            }
            kt.solve_in_place(&mut self.rhs);
            let mut dmax = 0.0f64;
            for i in 0..n {
                if i != rim {
                    self.state.u[i] += self.rhs[i];
                    dmax = dmax.max(self.rhs[i].abs());
                }
            }
            if !dmax.is_finite() {
                self.static_k = Some(kt);
                return Err(TireError::Diverged {
                    stage: "static equilibrium",
                    time: self.state.time,
                    what: "non-finite displacement".into(),
                });
            }
            // commit tips of this iterate (incremental stick/slip)
            if dmax < 1e-10 || (dmax < 1e-8 && dmax >= 0.9 * last) {
                ok = true;
                break;
            }
            last = dmax;
        }
        self.static_k = Some(kt);
        // final contact evaluation at the converged displacement; commit tips
        self.refresh_contact()?;
        for p in &self.points {
            self.state.tips[p.k as usize] = p.tip;
        }
        self.rebuild_active();
        if !ok {
            return Err(TireError::NoConvergence {
                time: self.state.time,
                iterations: 80,
                residual: last,
                step: 0.0,
            });
        }
        Ok(())
    }

    /// Re-evaluates the contact at the committed state (no tip update).
    fn refresh_contact(&mut self) -> Result<()> {
        let rim = self.model.rim_dof;
        let hub = Hub {
            x_w: self.state.x_w,
            z: self.state.hub_z,
            theta: self.state.u[rim],
        };
        let road = Road {
            q: self.state.road_height,
            uz: &self.uz,
            has_field: self.has_field,
            grid: self.grid,
            x_w: self.state.x_w,
        };
        self.fc.iter_mut().for_each(|v| *v = 0.0);
        let required =
            self.required_window(&self.state.u, self.state.hub_z, self.state.road_height);
        eval_contact_adaptive(
            &self.model,
            &self.params,
            &self.state.u,
            hub,
            &road,
            &self.state.tips,
            &mut self.points,
            &mut self.fc,
            None,
            &mut self.window,
            required,
            self.state.time,
            None,
        )?;
        Ok(())
    }

    /// Advances the tire by one communication step `interval` [s] to the given inputs
    /// (linear interpolation inside the interval, sub-steps h ≤ `max_substep`). On any
    /// error the state is rolled back to the start of the step; errors with
    /// [`TireError::is_discard`] may succeed with a smaller interval.
    pub fn advance(&mut self, interval: f64, inp: &Inputs) -> Result<&Outputs> {
        self.advance_impl(interval, inp)
    }

    /// [`Tire::advance`] compiled for AVX2 (x86-64 only): the same code — the whole
    /// sub-step call tree is `#[inline(always)]` into this function — with 256-bit
    /// packed arithmetic where the loops vectorise. FMA is **not** enabled, so every
    /// packed operation is the lane-wise IEEE operation of the SSE2 build and the
    /// results are bitwise identical (checked by `--example bitcheck` and the
    /// `fmu_tire` test `dispatched_step_is_bitwise_the_baseline_step`).
    ///
    /// # Safety
    ///
    /// The function itself is safe code; calling it from code compiled without AVX2
    /// is `unsafe` and sound only on a CPU that has AVX2 (check with
    /// `is_x86_feature_detected!("avx2")`). This crate forbids `unsafe`, so the
    /// runtime dispatch lives in the callers (`fmu_tire::simd`, the benchmark binary).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub fn advance_avx2(&mut self, interval: f64, inp: &Inputs) -> Result<&Outputs> {
        self.advance_impl(interval, inp)
    }

    #[inline(always)]
    fn advance_impl(&mut self, interval: f64, inp: &Inputs) -> Result<&Outputs> {
        if !(interval.is_finite() && interval > 0.0 && interval <= 10.0) {
            return Err(TireError::InvalidInput {
                name: "interval",
                value: interval,
                expected: "0 < interval <= 10 s",
            });
        }
        self.check_inputs(inp)?;
        if !self.state.initialized {
            // a thin wrapper may skip `initialize`: start from the static equilibrium
            self.initialize(inp)?;
        }
        self.save_backup();
        match self.advance_inner(interval, inp) {
            Ok(()) => {
                self.counters.macro_steps += 1;
                Ok(&self.out)
            }
            Err(e) => {
                self.restore_backup();
                // outputs describe the restored state again (best effort: the previous
                // step's outputs were valid, so this only fails if they were not)
                if self.refresh_contact().is_ok() {
                    let _ = self.compute_outputs();
                }
                Err(e)
            }
        }
    }

    /// Saves the state for rollback: everything but the tip vector and u, v, a, plus
    /// the list of active tips. The start-of-step u, v, a reach the backup at the first
    /// sub-step commit by a swap of buffers (`backup_has_uva`); until then `state`
    /// still holds them.
    #[inline(always)]
    fn save_backup(&mut self) {
        let st = &mut self.state;
        let (tips, u, v, a) = (
            std::mem::take(&mut st.tips),
            std::mem::take(&mut st.u),
            std::mem::take(&mut st.v),
            std::mem::take(&mut st.a),
        );
        let bk = &mut self.backup;
        let (bu, bv, ba) = (
            std::mem::take(&mut bk.u),
            std::mem::take(&mut bk.v),
            std::mem::take(&mut bk.a),
        );
        // the vectors are empty here, so this copies only the scalars
        self.backup = self.state.clone();
        (self.backup.u, self.backup.v, self.backup.a) = (bu, bv, ba);
        let st = &mut self.state;
        (st.tips, st.u, st.v, st.a) = (tips, u, v, a);
        self.backup_has_uva = false;
        // indices and tips in two lists: copying (index, tip) pairs went through the
        // stack with a store-forwarding stall per tip
        self.backup_active.clone_from(&self.active);
        self.backup_tips.clear();
        let tips = &self.state.tips;
        self.backup_tips
            .extend(self.active.iter().map(|&k| tips[k as usize]));
    }

    /// Restores the state saved by [`Tire::save_backup`].
    fn restore_backup(&mut self) {
        let mut tips = std::mem::take(&mut self.state.tips);
        let st = &mut self.state;
        let (mut u, mut v, mut a) = (
            std::mem::take(&mut st.u),
            std::mem::take(&mut st.v),
            std::mem::take(&mut st.a),
        );
        if self.backup_has_uva {
            // a sub-step was committed: the start-of-step vectors are in the backup
            let bk = &mut self.backup;
            std::mem::swap(&mut u, &mut bk.u);
            std::mem::swap(&mut v, &mut bk.v);
            std::mem::swap(&mut a, &mut bk.a);
            self.backup_has_uva = false;
        }
        let bk = &mut self.backup;
        let (bu, bv, ba) = (
            std::mem::take(&mut bk.u),
            std::mem::take(&mut bk.v),
            std::mem::take(&mut bk.a),
        );
        self.state = self.backup.clone();
        (self.backup.u, self.backup.v, self.backup.a) = (bu, bv, ba);
        let st = &mut self.state;
        (st.u, st.v, st.a) = (u, v, a);
        for &k in &self.active {
            tips[k as usize] = Tip::default();
        }
        for (&k, &t) in self.backup_active.iter().zip(&self.backup_tips) {
            tips[k as usize] = t;
        }
        self.active.clone_from(&self.backup_active);
        self.state.tips = tips;
    }

    /// Rebuilds the list of active tips from `state.tips` (after any change of the tips
    /// outside the sub-step commit) and resets the inactive ones to the default.
    fn rebuild_active(&mut self) {
        self.active.clear();
        for (k, t) in self.state.tips.iter_mut().enumerate() {
            if t.active {
                self.active.push(k as u32);
            } else {
                *t = Tip::default();
            }
        }
    }

    #[inline(always)]
    fn advance_inner(&mut self, interval: f64, inp: &Inputs) -> Result<()> {
        let nsub = ((interval / self.params.max_substep) * (1.0 - 1e-12))
            .ceil()
            .max(1.0) as usize;
        let h = interval / nsub as f64;
        let s0 = (
            self.state.hub_z,
            self.state.hub_vz,
            self.state.speed,
            self.state.road_height,
        );
        let hub_az = (inp.hub_vz - s0.1) / interval;
        let accel_x = (inp.speed - s0.2) / interval;
        for s in 0..nsub {
            let tau = (s + 1) as f64 / nsub as f64;
            let sub = SubInputs {
                hub_z: s0.0 + tau * (inp.hub_z - s0.0),
                hub_vz: s0.1 + tau * (inp.hub_vz - s0.1),
                hub_az,
                speed: s0.2 + tau * (inp.speed - s0.2),
                accel_x,
                q: s0.3 + tau * (inp.road_height - s0.3),
                mode: inp.drive_mode,
                slip: inp.slip,
                torque: inp.drive_torque,
            };
            self.substep_robust(h, sub, 0)?;
        }
        self.compute_outputs()
    }

    /// The sub-step, halved twice on a `Discard`. The first attempt is inlined (into
    /// [`Tire::advance_avx2`] too); the halving path is out of line (cold, and the
    /// recursion must not be inlined).
    #[inline(always)]
    fn substep_robust(&mut self, h: f64, end: SubInputs, depth: usize) -> Result<()> {
        match self.substep(h, end) {
            Ok(()) => Ok(()),
            Err(e) if e.is_discard() && depth < 2 => self.substep_halved(h, end, depth),
            Err(e) => Err(e),
        }
    }

    /// `substep_robust` out of line (the recursion of the halving).
    #[inline(never)]
    fn substep_robust_outlined(&mut self, h: f64, end: SubInputs, depth: usize) -> Result<()> {
        self.substep_robust(h, end, depth)
    }

    #[cold]
    #[inline(never)]
    fn substep_halved(&mut self, h: f64, end: SubInputs, depth: usize) -> Result<()> {
        {
            {
                self.counters.halvings += 1;
                // linear interpolation to the midpoint
                let st = &self.state;
                let mid = SubInputs {
                    hub_z: 0.5 * (st.hub_z + end.hub_z),
                    hub_vz: 0.5 * (st.hub_vz + end.hub_vz),
                    speed: 0.5 * (st.speed + end.speed),
                    q: 0.5 * (st.road_height + end.q),
                    ..end
                };
                self.substep_robust_outlined(0.5 * h, mid, depth + 1)?;
                self.substep_robust_outlined(0.5 * h, end, depth + 1)
            }
        }
    }

    fn factor_index(&mut self, h: f64, prescribed: bool) -> Result<usize> {
        if let Some(i) = self
            .factors
            .iter()
            .position(|f| f.prescribed == prescribed && (f.h - h).abs() <= 1e-12 * h)
        {
            return Ok(i);
        }
        let t0 = Instant::now();
        let c = newmark(h, self.params.newmark_dissipation);
        let mut mat = self.model.k.clone();
        mat.add_scaled(c[0], &self.model.m);
        mat.add_scaled(c[1], &self.model.c);
        if prescribed {
            mat.set_identity_row(self.model.rim_dof);
        }
        let circ = if self.envelope_solver {
            None
        } else {
            let ch = self.params.belt_translation_damping;
            Circulant::new(
                &self.model,
                &mat,
                prescribed,
                (ch > 0.0).then_some(c[1] * ch),
            )
        };
        mat.factorize()
            .map_err(|(row, pivot)| TireError::Factorization {
                row,
                pivot,
                what: "effective Newmark matrix",
            })?;
        self.counters.factorizations += 1;
        self.counters.t_factor += t0.elapsed().as_secs_f64();
        if self.factors.len() >= 6 {
            self.factors.remove(0);
        }
        let ch = self.params.belt_translation_damping;
        let woodbury = if ch > 0.0 {
            let n = self.model.ndof;
            let im = 1.0 / self.model.belt_mass;
            let z: [Vec<f64>; 3] = std::array::from_fn(|c| {
                let mut v = vec![0.0; n];
                for (a, &m) in self.model.mass.iter().enumerate() {
                    v[3 * a + c] = m * im;
                }
                mat.solve_in_place(&mut v);
                v
            });
            let mut s = [[0.0; 3]; 3];
            for (r, zr) in z.iter().enumerate() {
                let t = u_transpose(&self.model, zr);
                for q in 0..3 {
                    s[q][r] = t[q];
                }
                s[r][r] += 1.0 / (c[1] * ch);
            }
            Some((z, invert3(s)))
        } else {
            None
        };
        self.factors.push(Factor {
            h,
            prescribed,
            mat,
            circ,
            woodbury,
        });
        Ok(self.factors.len() - 1)
    }

    /// One implicit sub-step of length h to the sub-step end inputs.
    #[inline(always)]
    fn substep(&mut self, h: f64, end: SubInputs) -> Result<()> {
        let prescribed = end.mode == DriveMode::Slip;
        let fi = self.factor_index(h, prescribed)?;
        let c = newmark(h, self.params.newmark_dissipation);
        let (a0, a1, a2, a3, a4, a5, gamma) = (c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
        let rim = self.model.rim_dof;
        let st = &self.state;
        // prescribed spin
        let omega_n = st.v[rim];
        let omega_p = self.omega_from_slip(end.speed, end.slip);
        let theta_p = st.u[rim] + 0.5 * h * (omega_n + omega_p);
        let alpha_p = (omega_p - omega_n) / h;
        // rhs0 = M(a0 u + a2 v + a3 a) + C(a1 u + a4 v + a5 a) (+ the implicit
        // belt-translation damper c_h U Uᵀ(a₁u + a₄v + a₅a)), in one pass over the nodes
        // (lumped M with the rim coupling m_rim, per-node C blocks); then the predictor
        let model = &self.model;
        let ch = self.params.belt_translation_damping;
        let t1r = if prescribed {
            0.0
        } else {
            a0 * st.u[rim] + a2 * st.v[rim] + a3 * st.a[rim]
        };
        // the rim-row sum per component (three independent chains instead of one)
        let mut yrc = [0.0; 3];
        let mut ut2 = [0.0; 3];
        // with the predictor x = u + h v + h²/2 a and Uᵀx (frame term of the damper)
        let hh = 0.5 * h * h;
        let mut ux = [0.0; 3];
        // blocks of NODE_BLOCK nodes: the per-node terms of the three sums go to a small
        // buffer (L1-resident) and are summed in node order after each block — the
        // same additions as in one loop, but the node loop carries no reduction
        let mut tb = [[0.0f64; 9]; NODE_BLOCK];
        let nb3 = 3 * NODE_BLOCK;
        for ((((((r0b, xb), ub), vb), ab), (mrb, mb)), bb) in self.rhs0[..rim]
            .chunks_mut(nb3)
            .zip(self.x[..rim].chunks_mut(nb3))
            .zip(st.u[..rim].chunks(nb3))
            .zip(st.v[..rim].chunks(nb3))
            .zip(st.a[..rim].chunks(nb3))
            .zip(
                model.m_rim[..rim]
                    .chunks(nb3)
                    .zip(model.mass.chunks(NODE_BLOCK)),
            )
            .zip(model.cblock.chunks(NODE_BLOCK))
        {
            for (((((((r0, x), u), v), a), (mr, &m)), b), tm) in r0b
                .chunks_exact_mut(3)
                .zip(xb.chunks_exact_mut(3))
                .zip(ub.chunks_exact(3))
                .zip(vb.chunks_exact(3))
                .zip(ab.chunks_exact(3))
                .zip(mrb.chunks_exact(3).zip(mb))
                .zip(bb)
                .zip(tb.iter_mut())
            {
                // (explicit arrays, not `array::from_fn`: inside the large inlined step
                // the inliner leaves `from_fn` as a call per node)
                let t1 = [
                    a0 * u[0] + a2 * v[0] + a3 * a[0],
                    a0 * u[1] + a2 * v[1] + a3 * a[1],
                    a0 * u[2] + a2 * v[2] + a3 * a[2],
                ];
                let t2 = [
                    a1 * u[0] + a4 * v[0] + a5 * a[0],
                    a1 * u[1] + a4 * v[1] + a5 * a[1],
                    a1 * u[2] + a4 * v[2] + a5 * a[2],
                ];
                for c in 0..3 {
                    x[c] = u[c] + h * v[c] + hh * a[c];
                    tm[c] = mr[c] * t1[c];
                    tm[3 + c] = m * t2[c];
                    tm[6 + c] = m * x[c];
                }
                r0[0] = (m * t1[0] + mr[0] * t1r) + (b[0] * t2[0] + b[1] * t2[2]);
                r0[1] = (m * t1[1] + mr[1] * t1r) + b[3] * t2[1];
                r0[2] = (m * t1[2] + mr[2] * t1r) + (b[1] * t2[0] + b[2] * t2[2]);
            }
            for tm in &tb[..mb.len()] {
                for c in 0..3 {
                    yrc[c] += tm[c];
                    ut2[c] += tm[3 + c];
                    ux[c] += tm[6 + c];
                }
            }
        }
        self.rhs0[rim] = model.m_thth * t1r + ((yrc[0] + yrc[2]) + yrc[1]);
        let im = 1.0 / model.belt_mass;
        let ut2 = [ut2[0] * im, ut2[1] * im, ut2[2] * im];
        let alpha_term = if prescribed { alpha_p } else { 0.0 };
        // the damper term needs the complete Uᵀ(a₁u + a₄v + a₅a): a second, lighter pass
        if ch > 0.0 || prescribed {
            for (r0, (mr, &m)) in self.rhs0[..rim]
                .chunks_exact_mut(3)
                .zip(model.m_rim[..rim].chunks_exact(3).zip(&model.mass))
            {
                for c in 0..3 {
                    if ch > 0.0 {
                        r0[c] += ch * m * im * ut2[c];
                    }
                    if prescribed {
                        r0[c] -= mr[c] * alpha_term;
                    }
                }
            }
        }
        if prescribed {
            self.rhs0[rim] -= model.m_rim[rim] * alpha_p;
            self.x[rim] = theta_p;
        } else {
            self.x[rim] = st.u[rim] + h * st.v[rim] + hh * st.a[rim];
        }
        let x_w_end = st.x_w + 0.5 * h * (st.speed + end.speed);
        let time = st.time;
        let tol = self.params.tolerance;
        let mut converged = false;
        let mut dlast = f64::INFINITY;
        let mut iters = 0;
        // window sized from the deflection at the start of the sub-step and the road input
        let required = self.required_window(&self.state.u, end.hub_z, end.q);
        let mut stagnant = 0usize;
        // tread points whose road gap is provably negative at this iterate are skipped
        // (rigid road only; bound from the change of the iterate, see `GapCache`)
        let mut skip_margin: Option<f64> = None;
        let mut umax = 0.0f64;
        let single_tol = self.params.single_solve_tolerance;
        for it in 0..self.params.max_iterations {
            iters = it + 1;
            let st = &self.state;
            let (hg1, hg) = (h * (1.0 - gamma), h * gamma);
            // rim rate of the iterate first (the frame forces need ω, ω̇)
            let acc_r = a0 * (self.x[rim] - st.u[rim]) - a2 * st.v[rim] - a3 * st.a[rim];
            let vel_r = st.v[rim] + hg1 * st.a[rim] + hg * acc_r;
            let (omega, omega_dot) = if prescribed {
                (omega_p, alpha_p)
            } else {
                (vel_r, acc_r)
            };
            let theta = self.x[rim];
            // contact forces
            self.fc.iter_mut().for_each(|v| *v = 0.0);
            let hub = Hub {
                x_w: x_w_end,
                z: end.hub_z,
                theta,
            };
            let road = Road {
                q: end.q,
                uz: &self.uz,
                has_field: self.has_field,
                grid: self.grid,
                x_w: x_w_end,
            };
            self.gaps.cur = self.gaps.cur.wrapping_add(1);
            self.gaps.margin = if self.has_field || !self.gaps.enabled {
                None
            } else {
                skip_margin
            };
            let t0 = Instant::now();
            let nevals = eval_contact_adaptive(
                &self.model,
                &self.params,
                &self.x,
                hub,
                &road,
                &self.state.tips,
                &mut self.points,
                &mut self.fc,
                None,
                &mut self.window,
                required,
                time,
                Some(&mut self.gaps),
            )?;
            let t1 = Instant::now();
            self.counters.t_contact += (t1 - t0).as_secs_f64();
            self.counters.tread_evaluations += nevals as u64;
            // single-solve acceptance: the contact forces at the first solution x₁
            // against those at the predictor x₀ that produced it
            if single_tol > 0.0 {
                if it == 1 {
                    let est = single_solve_estimate(
                        &self.model,
                        &self.fc,
                        &self.fc_prev,
                        a0,
                        if prescribed {
                            None
                        } else {
                            Some(self.params.rim_inertia)
                        },
                    );
                    // not under substantial sliding: the return-mapped friction makes
                    // the contact forces non-smooth in x there (the fixed point can
                    // cycle), and a locked wheel on the lightly damped belt drifts
                    // measurably from the iterated solution with one solve per step
                    let sliding = self.points.iter().filter(|p| p.sliding).count();
                    if est < single_tol && 10 * sliding <= self.points.len() {
                        self.counters.single_solve += 1;
                        converged = true;
                        break;
                    }
                } else if it == 0 {
                    self.fc_prev.copy_from_slice(&self.fc);
                }
            }
            // frame forces of the iterate (kinematics, rotating-frame forces and the
            // frame term of the translation damper) and rhs = rhs0 + f, one pass
            let st = &self.state;
            let model = &self.model;
            let a_hub = rot_t(theta, [end.accel_x, 0.0, end.hub_az]);
            let vc = [omega * (ux[2] * im), 0.0, -omega * (ux[0] * im)];
            let sd = -ch / model.belt_mass;
            let t_fict = frame_forces_rhs(
                model,
                FrameArgs {
                    x: &self.x,
                    u: &st.u,
                    v: &st.v,
                    a: &st.a,
                    coef: [a0, a2, a3, hg1, hg],
                    omega,
                    omega_dot,
                    ah: a_hub,
                    damper: (ch > 0.0).then_some((sd, vc)),
                },
                &self.fc,
                &self.rhs0,
                &mut self.rhs,
                &mut self.tmp,
            );
            self.counters.t_inertia += t1.elapsed().as_secs_f64();
            if prescribed {
                self.rhs[rim] = theta_p;
            } else {
                self.rhs[rim] = (self.rhs0[rim] + self.fc[rim]) + (t_fict + end.torque);
            }
            let t2 = Instant::now();
            self.factors[fi].solve(&self.model, &mut self.rhs);
            self.counters.t_solve += t2.elapsed().as_secs_f64();
            self.counters.iterations += 1;
            // update size (belt DOFs, and the rim angle times R_b), Uᵀx of the new
            // iterate, and the largest belt displacement (for the gap bound)
            // (branch-free maxima vectorise; NaN/inf are caught by the sum instead)
            let mut dbelt = 0.0f64;
            let mut xbig = 0.0f64;
            let mut dsum = 0.0f64;
            // four independent lanes (the maxima do not depend on the order, and dsum
            // only detects a non-finite value), so the loop is not bound by one
            // floating-point dependency chain
            let (mut sl, mut dl, mut xl) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
            let (xn4, xo4) = (
                self.rhs[..rim].chunks_exact(4),
                self.x[..rim].chunks_exact(4),
            );
            let (xn_tail, xo_tail) = (xn4.remainder(), xo4.remainder());
            for (xn, xo) in xn4.zip(xo4) {
                for l in 0..4 {
                    let d = (xn[l] - xo[l]).abs();
                    sl[l] += d;
                    dl[l] = if d > dl[l] { d } else { dl[l] };
                    let xa = xn[l].abs();
                    xl[l] = if xa > xl[l] { xa } else { xl[l] };
                }
            }
            for (&xn, &xo) in xn_tail.iter().zip(xo_tail) {
                let d = (xn - xo).abs();
                sl[0] += d;
                dl[0] = if d > dl[0] { d } else { dl[0] };
                let xa = xn.abs();
                xl[0] = if xa > xl[0] { xa } else { xl[0] };
            }
            for l in 0..4 {
                dsum += sl[l];
                dbelt = if dl[l] > dbelt { dl[l] } else { dbelt };
                xbig = if xl[l] > xbig { xl[l] } else { xbig };
            }
            ux = [0.0; 3];
            for (xn, &m) in self.rhs[..rim].chunks_exact(3).zip(&self.model.mass) {
                for c in 0..3 {
                    ux[c] += m * xn[c];
                }
            }
            if !dsum.is_finite() {
                dbelt = f64::NAN;
            }
            umax = xbig;
            let dtheta = (self.rhs[rim] - self.x[rim]).abs();
            let dmax = if dbelt.is_nan() {
                f64::NAN
            } else {
                dbelt.max(dtheta * self.model.rb)
            };
            skip_margin = Some(self.gaps.margin_for(dbelt, dtheta, xbig));
            std::mem::swap(&mut self.x, &mut self.rhs);
            if !dmax.is_finite() {
                return Err(TireError::Diverged {
                    stage: "implicit sub-step",
                    time,
                    what: "non-finite displacement update".into(),
                });
            }
            // converged, or the contraction ρ = d_k/d_{k−1} predicts the remaining
            // error ρ d_k/(1 − ρ) below tolerance
            let rho = dmax / dlast;
            if dmax < tol
                || (it >= 1 && rho < 0.5 && rho * dmax / (1.0 - rho) < tol)
                || self.params.max_iterations == 1
            {
                converged = true;
                break;
            }
            // stagnation: the fixed point cycles (seen under full sliding, where the
            // return-mapped friction makes the iteration non-contractive at ~1e-7 m);
            // stop early and let the caller halve the sub-step instead of spending the
            // remaining iterations
            if it >= 2 && rho > 0.9 {
                stagnant += 1;
                if stagnant >= 4 {
                    dlast = dmax;
                    break;
                }
            }
            dlast = dmax;
        }
        if !converged {
            return Err(TireError::NoConvergence {
                time,
                iterations: iters,
                residual: dlast,
                step: h,
            });
        }
        // bound check: belt displacement must stay below the tread-to-rim distance
        // (largest belt displacement of the final iterate, from the update loop)
        if umax > self.params.radius - self.params.rim_radius {
            return Err(TireError::Diverged {
                stage: "implicit sub-step",
                time,
                what: format!("belt displacement {umax:.3} m exceeds the sidewall height"),
            });
        }
        // commit
        let st = &mut self.state;
        let (hg1, hg) = (h * (1.0 - gamma), h * gamma);
        if self.backup_has_uva {
            for (((u, v), a), &x) in
                st.u.iter_mut()
                    .zip(st.v.iter_mut())
                    .zip(st.a.iter_mut())
                    .zip(&self.x)
            {
                let acc = a0 * (x - *u) - a2 * *v - a3 * *a;
                *v += hg1 * *a + hg * acc;
                *u = x;
                *a = acc;
            }
        } else {
            // first commit since the backup: write the new values into the backup's
            // buffers and swap, so the backup holds the start-of-step vectors
            let bk = &mut self.backup;
            let n = st.u.len();
            bk.u.resize(n, 0.0);
            bk.v.resize(n, 0.0);
            bk.a.resize(n, 0.0);
            for ((((un, vn), an), (&u, &v)), (&a, &x)) in
                bk.u.iter_mut()
                    .zip(bk.v.iter_mut())
                    .zip(bk.a.iter_mut())
                    .zip(st.u.iter().zip(&st.v))
                    .zip(st.a.iter().zip(&self.x))
            {
                let acc = a0 * (x - u) - a2 * v - a3 * a;
                *vn = v + (hg1 * a + hg * acc);
                *un = x;
                *an = acc;
            }
            std::mem::swap(&mut st.u, &mut bk.u);
            std::mem::swap(&mut st.v, &mut bk.v);
            std::mem::swap(&mut st.a, &mut bk.a);
            self.backup_has_uva = true;
        }
        let st = &mut self.state;
        if prescribed {
            st.u[rim] = theta_p;
            st.v[rim] = omega_p;
            st.a[rim] = alpha_p;
        }
        // clear tips of the previous window, then write the new ones
        // (inactive tips are always the default, which the rollback backup relies on)
        for &k in &self.active {
            st.tips[k as usize] = Tip::default();
        }
        self.active.clear();
        let mut diss = 0.0;
        for p in &self.points {
            st.tips[p.k as usize] = p.tip;
            self.active.push(p.k);
            diss += p.e_diss;
        }
        st.time += h;
        st.x_w = x_w_end;
        st.hub_z = end.hub_z;
        st.hub_vz = end.hub_vz;
        st.speed = end.speed;
        st.road_height = end.q;
        st.drive_mode = end.mode;
        st.hub_accel = [end.accel_x, end.hub_az];
        st.drive_torque = end.torque;
        self.counters.substeps += 1;
        if self.state.energy0 > 0.0 {
            let p_in = self.input_power_with(end.torque, end.accel_x, end.hub_az);
            let p_d = self.damper_power();
            let st = &mut self.state;
            st.work_in += 0.5 * h * (st.last_power + p_in);
            st.dissipated += diss + 0.5 * h * (st.last_damper_power + p_d);
            st.last_power = p_in;
            st.last_damper_power = p_d;
        }
        Ok(())
    }

    /// Total mechanical energy in the ground frame [J]: kinetic (belt + rim) + belt
    /// strain/foundation/pressure potential ½uᵀKu + tread strain.
    pub fn energy(&mut self) -> f64 {
        let rim = self.model.rim_dof;
        let st = &self.state;
        let theta = st.u[rim];
        let omega = st.v[rim];
        let vh = rot_t(theta, [st.speed, 0.0, st.hub_vz]);
        let mut ke = 0.5 * self.params.rim_inertia * omega * omega;
        for (a, x) in self.model.xref.iter().enumerate() {
            let u = &st.u[3 * a..3 * a + 3];
            let ud = &st.v[3 * a..3 * a + 3];
            let r = [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
            // e_y × r = (r_z, 0, −r_x)
            let vg = [
                vh[0] + ud[0] + omega * r[2],
                vh[1] + ud[1],
                vh[2] + ud[2] - omega * r[0],
            ];
            ke += 0.5 * self.model.mass[a] * (vg[0] * vg[0] + vg[1] * vg[1] + vg[2] * vg[2]);
        }
        self.xnew.copy_from_slice(&self.state.u);
        self.xnew[rim] = 0.0;
        self.model.k.mul_vec(&self.xnew, &mut self.tmp);
        let pe: f64 = 0.5
            * self
                .xnew
                .iter()
                .zip(&self.tmp)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let te: f64 = self.points.iter().map(|p| p.e_new).sum();
        ke + pe + te
    }

    fn damper_power(&mut self) -> f64 {
        let st = &self.state;
        self.model.damping_mul(&st.v, &mut self.tmp);
        let p: f64 = st.v.iter().zip(&self.tmp).map(|(a, b)| a * b).sum();
        let vc = cm_velocity(&self.model, &st.u, &st.v, st.v[self.model.rim_dof]);
        p + self.params.belt_translation_damping * (vc[0] * vc[0] + vc[1] * vc[1] + vc[2] * vc[2])
    }

    fn input_power(&mut self) -> f64 {
        let st = &self.state;
        let (torque, ax, az) = (st.drive_torque, st.hub_accel[0], st.hub_accel[1]);
        self.input_power_with(torque, ax, az)
    }

    /// Power delivered to the tire by the hub (kinematic translation) and the rim
    /// (drive torque, or the torque needed to impose ω in slip mode).
    fn input_power_with(&mut self, torque: f64, accel_x: f64, hub_az: f64) -> f64 {
        let rim = self.model.rim_dof;
        let st = &self.state;
        let theta = st.u[rim];
        let omega = st.v[rim];
        let omega_dot = st.a[rim];
        let ah = rot_t(theta, [accel_x, 0.0, hub_az]);
        // Σ m a (rim frame) and dL/dt
        let mut ma = [0.0; 3];
        let mut dl = self.params.rim_inertia * omega_dot;
        for (a, x) in self.model.xref.iter().enumerate() {
            let m = self.model.mass[a];
            let u = &st.u[3 * a..3 * a + 3];
            let ud = &st.v[3 * a..3 * a + 3];
            let ua = &st.a[3 * a..3 * a + 3];
            let r = [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
            let acc = [
                ua[0] + 2.0 * omega * ud[2] - omega * omega * r[0] + omega_dot * r[2] + ah[0],
                ua[1] + ah[1],
                ua[2] - 2.0 * omega * ud[0] - omega * omega * r[2] - omega_dot * r[0] + ah[2],
            ];
            for c in 0..3 {
                ma[c] += m * acc[c];
            }
            // (r × m acc)_y = r_z a_x − r_x a_z
            dl += m * (r[2] * acc[0] - r[0] * acc[2]);
        }
        // contact force on tire (global) and its moment about the axle
        let mut fcon = [0.0; 3];
        let mut mcon = 0.0;
        let hubx = st.x_w;
        let hubz = st.hub_z;
        for p in &self.points {
            fcon[0] += p.f[0];
            fcon[1] += p.f[1];
            fcon[2] += p.f[2];
            mcon += (p.z - hubz) * p.f[0] - (p.tip.x - hubx) * p.f[2];
        }
        let mag = rot(theta, ma);
        // force the hub applies on the tire = Σ m a − F_contact
        let f_hub = [mag[0] - fcon[0], mag[1] - fcon[1], mag[2] - fcon[2]];
        let p_hub = f_hub[0] * st.speed + f_hub[2] * st.hub_vz;
        let t_rim = match st.drive_mode {
            DriveMode::Torque => torque,
            DriveMode::Slip => dl - mcon,
        };
        p_hub + t_rim * omega
    }

    #[inline(always)]
    fn compute_outputs(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let rim = self.model.rim_dof;
        let st = &self.state;
        let theta = st.u[rim];
        let omega = st.v[rim];
        let out = &mut self.out;
        // only the node box of the previous mapping can be non-zero
        if let Some(b) = self.field_dirty.take() {
            out.field.clear_box(b);
        }
        let mut dirty = [usize::MAX, 0, usize::MAX, 0];
        let (hx, hy) = self.grid.half_extent();
        let mut fsum = [0.0; 3];
        let mut msum = [0.0; 3];
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut nsum = 0.0;
        let mut asum = 0.0;
        let mut peak = 0.0f64;
        let mut mrr = 0.0;
        let centre = [st.x_w, 0.0, st.hub_z];
        for p in &self.points {
            let fp = [-p.f[0], -p.f[1], -p.f[2]];
            let xr = p.tip.x - st.x_w;
            let cell = out.field.spread_cell(xr, p.tip.y, p.z - st.road_height, fp);
            if let Some((ix, iy)) = cell {
                dirty = [
                    dirty[0].min(ix),
                    dirty[1].max(ix + 1),
                    dirty[2].min(iy),
                    dirty[3].max(iy + 1),
                ];
            } else {
                self.field_dirty = (dirty[0] <= dirty[1]).then_some(dirty);
                return Err(TireError::GridTooSmall {
                    x: xr,
                    y: p.tip.y,
                    half_x: hx,
                    half_y: hy,
                });
            }
            let r = [p.tip.x - centre[0], p.tip.y - centre[1], p.z - centre[2]];
            for c in 0..3 {
                fsum[c] += fp[c];
            }
            msum[0] += r[1] * fp[2] - r[2] * fp[1];
            msum[1] += r[2] * fp[0] - r[0] * fp[2];
            msum[2] += r[0] * fp[1] - r[1] * fp[0];
            let tp = &self.model.tread_hot[p.k as usize];
            let nk = p.f[2];
            if nk > 0.0 {
                xmin = xmin.min(p.tip.x);
                xmax = xmax.max(p.tip.x);
                ymin = ymin.min(p.tip.y);
                ymax = ymax.max(p.tip.y);
                nsum += nk;
                asum += tp.area;
                peak = peak.max(nk / tp.area);
                mrr += xr * nk;
            }
        }
        self.field_dirty = (dirty[0] <= dirty[1]).then_some(dirty);
        let n_pts = self.points.len();
        if n_pts > 0 && nsum > 0.0 {
            let ds_sub = self.params.radius * self.model.dphi / self.model.n_sub as f64;
            let w_col = (self.params.tread_width
                - (self.params.ribs as f64 - 1.0) * self.params.groove_width)
                / (self.params.ribs * self.params.tread_cols_per_rib) as f64;
            out.patch_length = xmax - xmin + ds_sub;
            out.patch_width = ymax - ymin + w_col;
            out.mean_pressure = nsum / asum;
        } else {
            out.patch_length = 0.0;
            out.patch_width = 0.0;
            out.mean_pressure = 0.0;
        }
        out.peak_pressure = peak;
        out.rolling_resistance_moment = mrr;
        out.contact_force = fsum;
        out.contact_moment = msum;
        out.contact_points = n_pts;
        // hub force through the foundations (sidewall + air) onto the rim, the belt
        // centre-of-mass velocity (translation damper) and the rate of the belt's
        // angular momentum about the axle, d/dt Σ m (r × v)_y = Σ m (r × a)_y with the
        // ground-frame node accelerations relative to the hub, in one pass over the nodes
        let omega_dot = st.a[rim];
        let ah = rot_t(theta, [st.hub_accel[0], 0.0, st.hub_accel[1]]);
        let mut fr = [0.0; 3];
        let mut vm = [0.0; 3];
        let mut dl = 0.0;
        let md = &self.model;
        // in blocks of NODE_BLOCK nodes, the per-node terms summed in node order after
        // each block (see the Newmark rhs pass)
        let mut tb = [[0.0f64; 9]; NODE_BLOCK];
        let nb3 = 3 * NODE_BLOCK;
        let blocks = md
            .xref
            .chunks(NODE_BLOCK)
            .zip(st.u.chunks(nb3).zip(st.v.chunks(nb3)))
            .zip(st.a.chunks(nb3))
            .zip(
                md.kblock
                    .chunks(NODE_BLOCK)
                    .zip(md.cblock.chunks(NODE_BLOCK)),
            )
            .zip(md.mass.chunks(NODE_BLOCK));
        for ((((xb, (ub, vb)), ab), (kbb, cbb)), mb) in blocks {
            let nodes = xb
                .iter()
                .zip(ub.chunks_exact(3).zip(vb.chunks_exact(3)))
                .zip(ab.chunks_exact(3))
                .zip(kbb.iter().zip(cbb))
                .zip(mb)
                .zip(tb.iter_mut());
            for (((((x, (u, ud)), ua), (kb, cb)), &m), tm) in nodes {
                let f = [
                    kb[0][0] * u[0]
                        + kb[0][1] * u[1]
                        + kb[0][2] * u[2]
                        + cb[0] * ud[0]
                        + cb[1] * ud[2],
                    kb[1][0] * u[0] + kb[1][1] * u[1] + kb[1][2] * u[2] + cb[3] * ud[1],
                    kb[2][0] * u[0]
                        + kb[2][1] * u[1]
                        + kb[2][2] * u[2]
                        + cb[1] * ud[0]
                        + cb[2] * ud[2],
                ];
                tm[0] = f[0];
                tm[1] = f[1];
                tm[2] = f[2];
                tm[3] = m * (ud[0] + omega * u[2]);
                tm[4] = m * ud[1];
                tm[5] = m * (ud[2] - omega * u[0]);
                let r = [x[0] + u[0], x[1] + u[1], x[2] + u[2]];
                let acc = [
                    ua[0] + 2.0 * omega * ud[2] - omega * omega * r[0] + omega_dot * r[2] + ah[0],
                    ua[2] - 2.0 * omega * ud[0] - omega * omega * r[2] - omega_dot * r[0] + ah[2],
                ];
                tm[6] = m * (r[2] * acc[0] - r[0] * acc[1]);
            }
            for tm in &tb[..mb.len()] {
                for c in 0..3 {
                    fr[c] += tm[c];
                    vm[c] += tm[3 + c];
                }
                dl += tm[6];
            }
        }
        // belt-translation damper acts between belt centre of mass and rim
        let ch = self.params.belt_translation_damping;
        if ch > 0.0 {
            let im = 1.0 / self.model.belt_mass;
            let vc = [vm[0] * im, vm[1] * im, vm[2] * im];
            for c in 0..3 {
                fr[c] += ch * vc[c];
            }
        }
        let fg = rot(theta, fr);
        out.hub_fx = fg[0];
        out.hub_fy = fg[1];
        out.hub_fz = fg[2];
        // torque of the tire on the rim from the belt's angular-momentum balance:
        // T = Σ Q_θ(contact) − dL_belt/dt (exact for the discrete model)
        let q_contact: f64 = self.points.iter().map(|p| p.q_theta).sum();
        let out = &mut self.out;
        out.hub_my = q_contact - dl;
        out.x_w = st.x_w;
        out.omega = omega;
        let rw = self.params.effective_rolling_radius();
        out.slip = if st.speed > 0.0 {
            let vr = omega * rw;
            if vr <= st.speed {
                (vr - st.speed) / st.speed
            } else {
                (vr - st.speed) / vr
            }
        } else {
            0.0
        };
        let all_finite = out.hub_fx.is_finite()
            && out.hub_fz.is_finite()
            && out.hub_my.is_finite()
            && fsum.iter().all(|v| v.is_finite());
        if !all_finite {
            return Err(TireError::Diverged {
                stage: "outputs",
                time: st.time,
                what: "non-finite forces".into(),
            });
        }
        if self.state.energy0 > 0.0 {
            let e = self.energy();
            let st = &self.state;
            self.out.energy = e;
            self.out.energy_error = (e - st.energy0 - st.work_in + st.dissipated) / st.energy0;
        }
        self.counters.t_mapping += t0.elapsed().as_secs_f64();
        Ok(())
    }
}

/// Velocity of the belt centre of mass relative to the hub, rim-frame components:
/// v̄ = Σ m (u̇ + Ω e_y × u)/M (Σ m X = 0 for the uniform ring). Zero in steady
/// rolling (the deformed shape is fixed in space), non-zero when the hub moves
/// relative to the belt.
fn cm_velocity(model: &Model, x: &[f64], vel: &[f64], omega: f64) -> [f64; 3] {
    let mut v = [0.0; 3];
    for (a, &m) in model.mass.iter().enumerate() {
        let i = 3 * a;
        v[0] += m * (vel[i] + omega * x[i + 2]);
        v[1] += m * vel[i + 1];
        v[2] += m * (vel[i + 2] - omega * x[i]);
    }
    let im = 1.0 / model.belt_mass;
    [v[0] * im, v[1] * im, v[2] * im]
}

/// Steady-rolling rates of a deformation `u` at spin ω (see
/// `Tire::set_steady_rolling_rates`): polar components (radial, lateral, tangential)
/// u̇ = ω ∂u/∂φ, ü = ω² ∂²u/∂φ² by central differences over the stations. The rim
/// entries are left untouched.
fn steady_rates(model: &Model, u: &[f64], omega: f64, vel: &mut [f64], acc: &mut [f64]) {
    let nc = model.nc as isize;
    let nw = model.nw;
    let dphi = model.dphi;
    let polar = |i: isize, j: usize| -> [f64; 3] {
        let iw = i.rem_euclid(nc) as usize;
        let a = iw * nw + j;
        let phi = iw as f64 * dphi;
        let (er, et) = (crate::model::e_r(phi), crate::model::e_t(phi));
        let v = &u[3 * a..3 * a + 3];
        [
            v[0] * er[0] + v[2] * er[2],
            v[1],
            v[0] * et[0] + v[2] * et[2],
        ]
    };
    for i in 0..nc {
        let phi = i as f64 * dphi;
        let (er, et) = (crate::model::e_r(phi), crate::model::e_t(phi));
        for j in 0..nw {
            let (m, c, p) = (polar(i - 1, j), polar(i, j), polar(i + 1, j));
            let d1: [f64; 3] = std::array::from_fn(|q| omega * (p[q] - m[q]) / (2.0 * dphi));
            let d2: [f64; 3] =
                std::array::from_fn(|q| omega * omega * (p[q] - 2.0 * c[q] + m[q]) / (dphi * dphi));
            let a = i as usize * nw + j;
            for (out, d) in [(&mut *vel, d1), (&mut *acc, d2)] {
                out[3 * a] = d[0] * er[0] + d[2] * et[0];
                out[3 * a + 1] = d[1];
                out[3 * a + 2] = d[0] * er[2] + d[2] * et[2];
            }
        }
    }
}

/// Frame forces of the rotating rim frame on the belt (added to `f`); returns the
/// nonlinear part of the rim-row generalised force. Per node (mass m, r = X + u):
/// f = −m[2Ω e_y × u̇ + Ω² e_y × (e_y × r) + Ω̇ e_y × u + Qᵀa_hub]; the linear Euler
/// term m Ω̇ e_y × X is in the mass matrix.
#[allow(clippy::too_many_arguments)]
fn inertia_forces(
    model: &Model,
    x: &[f64],
    vel: &[f64],
    acc: &[f64],
    omega: f64,
    omega_dot: f64,
    ah: [f64; 3],
    f: &mut [f64],
) -> f64 {
    let w2 = omega * omega;
    let mut trim = 0.0;
    for (a, xr) in model.xref.iter().enumerate() {
        let m = model.mass[a];
        let i = 3 * a;
        let u = [x[i], x[i + 1], x[i + 2]];
        let ud = [vel[i], vel[i + 1], vel[i + 2]];
        let ua = [acc[i], acc[i + 1], acc[i + 2]];
        let r = [xr[0] + u[0], xr[1] + u[1], xr[2] + u[2]];
        f[i] -= m * (2.0 * omega * ud[2] - w2 * r[0] + omega_dot * u[2] + ah[0]);
        f[i + 1] -= m * ah[1];
        f[i + 2] -= m * (-2.0 * omega * ud[0] - w2 * r[2] - omega_dot * u[0] + ah[2]);
        // rim row: −m[(e_y×u)·ü + Ω̇(2X⊥·u⊥ + |u⊥|²) + 2Ω r⊥·u̇⊥ + (e_y×r)·a_h]
        let eyu = u[2] * ua[0] - u[0] * ua[2];
        let xu = 2.0 * (xr[0] * u[0] + xr[2] * u[2]) + u[0] * u[0] + u[2] * u[2];
        let ru = r[0] * ud[0] + r[2] * ud[2];
        let rah = r[2] * ah[0] - r[0] * ah[2];
        trim -= m * (eyu + omega_dot * xu + 2.0 * omega * ru + rah);
    }
    trim
}

/// Inputs of [`frame_forces_rhs`].
struct FrameArgs<'a> {
    /// Iterate (end-of-step displacements).
    x: &'a [f64],
    /// Committed displacements, velocities, accelerations.
    u: &'a [f64],
    v: &'a [f64],
    a: &'a [f64],
    /// Newmark coefficients (a₀, a₂, a₃, h(1 − γ), hγ).
    coef: [f64; 5],
    omega: f64,
    omega_dot: f64,
    /// Hub acceleration in the rim frame.
    ah: [f64; 3],
    /// Translation damper frame term: (−c_h/M, Ω e_y × ū).
    damper: Option<(f64, [f64; 3])>,
}

/// One pass over the belt nodes: kinematics of the iterate (Newmark ü, u̇ from x), the
/// rotating-frame forces of [`inertia_forces`] and the frame term of the belt-translation
/// damper (sidewall/air hysteresis of the rigid-ring mode: F = −c_h v̄ on the belt
/// centre of mass, distributed by mass, reacting on the rim; only the frame part
/// Ω e_y × ū of v̄ = Uᵀu̇ + Ω e_y × ū is applied here, the u̇ part is implicit in the
/// effective matrix), and rhs = rhs0 + (f + frame forces) for the belt DOFs, `f` being
/// the contact forces (left unchanged). Returns the nonlinear rim-row term.
#[inline(always)]
fn frame_forces_rhs(
    model: &Model,
    g: FrameArgs,
    f: &[f64],
    rhs0: &[f64],
    rhs: &mut [f64],
    scratch: &mut [f64],
) -> f64 {
    let rim = model.rim_dof;
    let [a0, a2, a3, hg1, hg] = g.coef;
    let (omega, omega_dot, ah) = (g.omega, g.omega_dot, g.ah);
    let w2 = omega * omega;
    // the rim-row terms per node go to `scratch` and are summed in node order after
    // the loop (the same sum): without the serial reduction the node loop has no
    // loop-carried dependency
    let tt = &mut scratch[..model.mass.len()];
    for ((((((((fc, r), r0), xs), (us, vs)), as_), xr), &m), t) in f[..rim]
        .chunks_exact(3)
        .zip(rhs[..rim].chunks_exact_mut(3))
        .zip(rhs0[..rim].chunks_exact(3))
        .zip(g.x[..rim].chunks_exact(3))
        .zip(g.u[..rim].chunks_exact(3).zip(g.v[..rim].chunks_exact(3)))
        .zip(g.a[..rim].chunks_exact(3))
        .zip(&model.xref)
        .zip(&model.mass)
        .zip(tt.iter_mut())
    {
        let acc = |c: usize| a0 * (xs[c] - us[c]) - a2 * vs[c] - a3 * as_[c];
        let ua = [acc(0), acc(1), acc(2)];
        let ud = [
            vs[0] + hg1 * as_[0] + hg * ua[0],
            vs[1] + hg1 * as_[1] + hg * ua[1],
            vs[2] + hg1 * as_[2] + hg * ua[2],
        ];
        let u = [xs[0], xs[1], xs[2]];
        let rr = [xr[0] + u[0], xr[1] + u[1], xr[2] + u[2]];
        let mut f = [fc[0], fc[1], fc[2]];
        f[0] -= m * (2.0 * omega * ud[2] - w2 * rr[0] + omega_dot * u[2] + ah[0]);
        f[1] -= m * ah[1];
        f[2] -= m * (-2.0 * omega * ud[0] - w2 * rr[2] - omega_dot * u[0] + ah[2]);
        let eyu = u[2] * ua[0] - u[0] * ua[2];
        let xu = 2.0 * (xr[0] * u[0] + xr[2] * u[2]) + u[0] * u[0] + u[2] * u[2];
        let ru = rr[0] * ud[0] + rr[2] * ud[2];
        let rah = rr[2] * ah[0] - rr[0] * ah[2];
        *t = m * (eyu + omega_dot * xu + 2.0 * omega * ru + rah);
        if let Some((s, vc)) = g.damper {
            f[0] += s * m * vc[0];
            f[1] += s * m * vc[1];
            f[2] += s * m * vc[2];
        }
        for c in 0..3 {
            r[c] = r0[c] + f[c];
        }
    }
    let mut trim = 0.0;
    for &t in tt.iter() {
        trim -= t;
    }
    trim
}

/// Local displacement response of a change of the contact forces `f − f0`:
/// max over the belt DOFs of |Δf_i|/(a₀ m_i) and, in torque mode, |ΔQ_θ| R_b/(a₀ I_rim)
/// for the rim row — the mass-dominated part of A⁻¹Δf (a₀ m is ≈ 700× the tread
/// stiffness of a node at h = 1e-4 s), i.e. an estimate of the next fixed-point update.
#[inline(always)]
fn single_solve_estimate(
    model: &Model,
    f: &[f64],
    f0: &[f64],
    a0: f64,
    rim_inertia: Option<f64>,
) -> f64 {
    let rim = model.rim_dof;
    // the largest of the per-node values in four lanes (four nodes at a time, packed;
    // a maximum does not depend on the order, NaN is ignored as by `f64::max`)
    let node = |fa: &[f64], fb: &[f64], m: f64| {
        (fa[0] - fb[0])
            .abs()
            .max((fa[1] - fb[1]).abs())
            .max((fa[2] - fb[2]).abs())
            / m
    };
    let mut el = [0.0f64; 4];
    let (fa4, fb4, m4) = (
        f[..rim].chunks_exact(12),
        f0[..rim].chunks_exact(12),
        model.mass.chunks_exact(4),
    );
    let (fa_t, fb_t, m_t) = (fa4.remainder(), fb4.remainder(), m4.remainder());
    for ((fa, fb), m) in fa4.zip(fb4).zip(m4) {
        for l in 0..4 {
            el[l] = el[l].max(node(&fa[3 * l..3 * l + 3], &fb[3 * l..3 * l + 3], m[l]));
        }
    }
    for ((fa, fb), &m) in fa_t.chunks_exact(3).zip(fb_t.chunks_exact(3)).zip(m_t) {
        el[0] = el[0].max(node(fa, fb, m));
    }
    let e = el[0].max(el[1]).max(el[2].max(el[3]));
    let mut est = e / a0;
    if let Some(i) = rim_inertia {
        est = est.max((f[rim] - f0[rim]).abs() * model.rb / (a0 * i));
    }
    if est.is_finite() { est } else { f64::INFINITY }
}

/// Road gaps of the last contact evaluation, to skip tread points that provably stay
/// off the road at the next fixed-point iterate of the same sub-step (rigid road).
///
/// A point is skipped when it was not in contact at the start of the sub-step, was
/// evaluated (or skipped) at the previous iterate with gap bound g ≤ −margin, where
/// margin bounds the change of its tip height between the two iterates. The original
/// search drops such a point (`g ≤ 0` and not active), so the result is identical. The
/// bound: the undeformed tip t₀ = t_ref + Σwᵤ u_q − h ψ e_t with ψ = Σ w′_q e_r·u_q
/// changes by |Δt₀| ≤ L·Δu (L = √2 (max Σ|w| + √2 h max Σ|w′|), Δu the largest change of
/// a belt DOF) and the rotation by Δθ moves it by ≤ |t₀| Δθ; the margin is twice the
/// sum (plus 1e-12 m).
#[derive(Debug, Clone)]
struct GapCache {
    /// Upper bound of the road gap z_road − z_tip per tread point at stamp `stamp[k]`.
    gap: Vec<f64>,
    stamp: Vec<u32>,
    /// Stamp of the running evaluation (incremented before each).
    cur: u32,
    /// Skip points with stamp `cur − 1` and gap < −margin (`None`: evaluate all).
    margin: Option<f64>,
    /// L of the bound above.
    lip: f64,
    /// R0 (bound of |t_ref|).
    r0: f64,
    /// Skipping on (off only in the test that compares both).
    enabled: bool,
}

impl GapCache {
    fn new(model: &Model, r0: f64) -> Self {
        let (mut w, mut dw, mut depth) = (0.0f64, 0.0f64, 0.0f64);
        for tp in &model.tread {
            w = w.max(tp.weights.iter().map(|v| v.abs()).sum());
            dw = dw.max(tp.dweights.iter().map(|v| v.abs()).sum());
            depth = depth.max(tp.depth);
        }
        let n = model.tread.len();
        Self {
            gap: vec![0.0; n],
            stamp: vec![0; n],
            cur: 0,
            margin: None,
            lip: std::f64::consts::SQRT_2 * (w + std::f64::consts::SQRT_2 * depth * dw),
            r0,
            enabled: true,
        }
    }

    /// Margin for the next iterate after a change of at most `du` in any belt DOF and
    /// `dtheta` in the rim angle, with belt displacements of at most `ubig`.
    #[inline(always)]
    fn margin_for(&self, du: f64, dtheta: f64, ubig: f64) -> f64 {
        let t0 = self.r0 + 3f64.sqrt() * self.lip * ubig;
        let b = 2.0 * (dtheta * (t0 + self.lip * du) + self.lip * du) + 1e-12;
        if b.is_finite() { b } else { f64::INFINITY }
    }
}

/// Adaptive contact-search window: the floor (the `contact_window` parameter, grown
/// whenever contact reaches the edge of the window) and the log messages that report
/// each growth.
#[derive(Debug, Clone)]
struct WindowCtl {
    floor: f64,
    /// Half-angle used by the last search [rad].
    last: f64,
    messages: Vec<String>,
}

/// [`eval_contact`] over the window max(floor, `required`); when a tread point in
/// contact lies in an edge element of the window, the window is grown by 30 % (up to
/// the whole circumference), the growth is logged, and the search repeated. The edge
/// elements are evaluated first, so a repeated search starts from clean outputs.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn eval_contact_adaptive(
    model: &Model,
    p: &Params,
    u: &[f64],
    hub: Hub,
    road: &Road,
    tips: &[Tip],
    points: &mut Vec<ContactPoint>,
    f: &mut [f64],
    mut tangent: Option<&mut Envelope>,
    ctl: &mut WindowCtl,
    required: f64,
    time: f64,
    mut gaps: Option<&mut GapCache>,
) -> Result<usize> {
    let pi = std::f64::consts::PI;
    let mut w = ctl.floor.max(required).min(pi);
    loop {
        match eval_contact(
            model,
            p,
            u,
            hub,
            road,
            tips,
            points,
            f,
            tangent.as_deref_mut(),
            w,
            gaps.as_deref_mut(),
        ) {
            Err(TireError::ContactWindowTooSmall { .. }) if w < pi => {
                let new = (1.3 * w).min(pi);
                ctl.messages.push(format!(
                    "tire_fem: contact reached the edge of the contact-search window \
                     (half-angle {w:.3} rad) at t = {time:.6} s; window grown to {new:.3} rad"
                ));
                ctl.floor = new;
                w = new;
            }
            r => {
                ctl.last = w;
                return r;
            }
        }
    }
}

/// Contact search over the angular window and brush forces. Adds generalised forces
/// to `f` (belt DOFs and the rim row), fills `points` with the trial tip states, and
/// optionally adds the stick tangent to `tangent`. Returns the number of tread points
/// evaluated.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn eval_contact(
    model: &Model,
    p: &Params,
    u: &[f64],
    hub: Hub,
    road: &Road,
    tips: &[Tip],
    points: &mut Vec<ContactPoint>,
    f: &mut [f64],
    mut tangent: Option<&mut Envelope>,
    window: f64,
    mut gaps: Option<&mut GapCache>,
) -> Result<usize> {
    points.clear();
    let nc = model.nc as isize;
    let dphi = model.dphi;
    let theta = hub.theta;
    let w = window;
    let i_lo = ((-w - theta) / dphi).ceil() as isize;
    // never more than the whole circumference (the two edge elements included)
    let i_hi = (((w - theta) / dphi).floor() as isize).min(i_lo + nc - 2);
    let (s, c) = theta.sin_cos();
    let kn = p.tread_normal_stiffness;
    let ks = p.tread_shear_stiffness;
    let rim_z = hub.z - p.rim_radius;
    let nsub = model.n_sub;
    let ncols = model.n_cols;
    let rim = model.rim_dof;
    let mut evaluated = 0usize;
    // the two edge elements first: contact there is reported before any force has been
    // added, so the caller can grow the window and evaluate again
    let order = [i_lo - 1, i_hi].into_iter().chain(i_lo..i_hi);
    // Factorised interpolation: a tread point's base is Σ_q c_q [(1 − τ) u(i_q, j₀) +
    // τ u(i_q, j₀ + 1)] over the 4 Catmull–Rom stations i_q of its element, with c_q
    // shared by all columns of a sample and τ, j₀ by all samples of a column. So per
    // (element, sample) the station rows are interpolated once along the circumference
    // (4 contiguous axpys over the 3 N_w DOFs of a station: `ur` for u, `vr` for
    // ∂u/∂s), and each column only blends two rows. The forces go back the same way:
    // accumulated per row (`fa`: force, `fb`: the ψ-term) and spread onto the 4
    // stations once per sample.
    let nw = model.nw;
    let sn = 3 * nw;
    const MAXR: usize = 3 * 41;
    debug_assert!(sn <= MAXR);
    let mut ur = [0.0f64; MAXR];
    let mut vr = [0.0f64; MAXR];
    let mut fa = [0.0f64; MAXR];
    let mut fb = [0.0f64; MAXR / 3];
    for e in order {
        let st = e.rem_euclid(nc) as usize;
        let edge = e == i_lo - 1 || e == i_hi;
        let wrap = |i: isize| i.rem_euclid(nc) as usize;
        let stations: [usize; 4] = [wrap(e - 1), wrap(e), wrap(e + 1), wrap(e + 2)];
        for sub in 0..nsub {
            let (cr, dcr) = model.sub_weights[sub];
            let mut prepared = false;
            let mut touched = false;
            let mut et = [0.0; 3];
            for col in 0..ncols {
                let k = (st * nsub + sub) * ncols + col;
                let tp = &model.tread_hot[k];
                if let Some(gc) = gaps.as_deref_mut()
                    && let Some(mg) = gc.margin
                    && !tips[k].active
                    && gc.stamp[k] == gc.cur.wrapping_sub(1)
                    && gc.gap[k] < -mg
                {
                    // provably off the road at this iterate (see `GapCache`)
                    gc.gap[k] += mg;
                    gc.stamp[k] = gc.cur;
                    continue;
                }
                evaluated += 1;
                if !prepared {
                    let row = |q: usize| &u[stations[q] * sn..(stations[q] + 1) * sn];
                    let (s0, s1, s2, s3) = (row(0), row(1), row(2), row(3));
                    for r in 0..sn {
                        ur[r] = cr[0] * s0[r] + cr[1] * s1[r] + cr[2] * s2[r] + cr[3] * s3[r];
                        vr[r] = dcr[0] * s0[r] + dcr[1] * s1[r] + dcr[2] * s2[r] + dcr[3] * s3[r];
                    }
                    prepared = true;
                }
                let (j0, tau) = model.col_rows[col];
                let (o0, o1, t1) = (3 * j0, 3 * j0 + 3, 1.0 - tau);
                // base displacement
                let ub = [
                    t1 * ur[o0] + tau * ur[o1],
                    t1 * ur[o0 + 1] + tau * ur[o1 + 1],
                    t1 * ur[o0 + 2] + tau * ur[o1 + 2],
                ];
                // the tread axis follows the belt-surface rotation ψ = n·∂u/∂s:
                // tip offset h n → h (n − ψ t)
                et = tp.tangent;
                // e_r(φ) = (−sin φ, 0, −cos φ) = (−t_z, 0, t_x)
                let psi = -et[2] * (t1 * vr[o0] + tau * vr[o1])
                    + et[0] * (t1 * vr[o0 + 2] + tau * vr[o1 + 2]);
                let hp = tp.depth * psi;
                let t0 = [
                    tp.tip_ref[0] + ub[0] - hp * et[0],
                    tp.tip_ref[1] + ub[1],
                    tp.tip_ref[2] + ub[2] - hp * et[2],
                ];
                let p0 = [
                    hub.x_w + c * t0[0] + s * t0[2],
                    t0[1],
                    hub.z - s * t0[0] + c * t0[2],
                ];
                let nrm = [
                    c * tp.normal[0] + s * tp.normal[2],
                    tp.normal[1],
                    -s * tp.normal[0] + c * tp.normal[2],
                ];
                let old = tips[k];
                let (tx, ty) = if old.active {
                    (old.x, old.y)
                } else {
                    (p0[0], p0[1])
                };
                let zr = road.height(tx, ty);
                if zr > rim_z {
                    return Err(TireError::RoadPenetratesRim {
                        road_z: zr,
                        rim_z,
                        x: tx - hub.x_w,
                        origin: format!("at tread point {k}, y = {ty:.4} m"),
                    });
                }
                let g = zr - p0[2];
                if let Some(gc) = gaps.as_deref_mut() {
                    gc.gap[k] = g;
                    gc.stamp[k] = gc.cur;
                }
                if !old.active && g <= 0.0 {
                    continue;
                }
                let area = tp.area;
                let mut d = [tx - p0[0], ty - p0[1], g];
                let force = |d: &[f64; 3]| -> [f64; 3] {
                    let nd = nrm[0] * d[0] + nrm[1] * d[1] + nrm[2] * d[2];
                    [
                        area * (ks * d[0] + (kn - ks) * nd * nrm[0]),
                        area * (ks * d[1] + (kn - ks) * nd * nrm[1]),
                        area * (ks * d[2] + (kn - ks) * nd * nrm[2]),
                    ]
                };
                let mut fk = force(&d);
                if fk[2] <= 0.0 {
                    continue; // released
                }
                if edge {
                    return Err(TireError::ContactWindowTooSmall { window: w });
                }
                let e_trial = 0.5 * (fk[0] * d[0] + fk[1] * d[1] + fk[2] * d[2]);
                let mut tip = Tip {
                    active: true,
                    x: tx,
                    y: ty,
                };
                // stick unless |F_h| > μN (compared squared: no square root for the
                // sticking points; fmax ≥ 0 here)
                let fh2 = fk[0] * fk[0] + fk[1] * fk[1];
                let fmax = p.mu * fk[2];
                let slides = fh2 > fmax * fmax;
                if slides {
                    let fh = fh2.sqrt();
                    // return mapping: slide the tip horizontally until |F_h| = μ N
                    let eh = [fk[0] / fh, fk[1] / fh];
                    let khh = [
                        [
                            area * (ks + (kn - ks) * nrm[0] * nrm[0]),
                            area * (kn - ks) * nrm[0] * nrm[1],
                        ],
                        [
                            area * (kn - ks) * nrm[1] * nrm[0],
                            area * (ks + (kn - ks) * nrm[1] * nrm[1]),
                        ],
                    ];
                    let det = khh[0][0] * khh[1][1] - khh[0][1] * khh[1][0];
                    let d0 = d;
                    let f0 = fk;
                    // The force is linear in the slide δ: F_h = F_h0 + K_hh δ and
                    // N = N0 + g·δ with g = A (c_n − c_s) n_z (n_x, n_y) (a tilted tread
                    // axis couples the slide into the normal force), so the return
                    // condition F_h = μ N e_h is the 2×2 system
                    // (K_hh − μ e_h gᵀ) δ = μ N0 e_h − F_h0, solved exactly.
                    let gk = area * (kn - ks) * nrm[2];
                    let g = [gk * nrm[0], gk * nrm[1]];
                    let a = [
                        [
                            khh[0][0] - p.mu * eh[0] * g[0],
                            khh[0][1] - p.mu * eh[0] * g[1],
                        ],
                        [
                            khh[1][0] - p.mu * eh[1] * g[0],
                            khh[1][1] - p.mu * eh[1] * g[1],
                        ],
                    ];
                    let target = [p.mu * f0[2] * eh[0] - f0[0], p.mu * f0[2] * eh[1] - f0[1]];
                    let det_a = a[0][0] * a[1][1] - a[0][1] * a[1][0];
                    let mut delta = [
                        (a[1][1] * target[0] - a[0][1] * target[1]) / det_a,
                        (-a[1][0] * target[0] + a[0][0] * target[1]) / det_a,
                    ];
                    let n_new = f0[2] + g[0] * delta[0] + g[1] * delta[1];
                    if !(det_a.abs() > 1e-12 * det.abs() && n_new >= 0.0 && delta[0].is_finite()) {
                        // degenerate (the slide would release the point): the fixed
                        // point on the clamped normal force
                        delta = [0.0, 0.0];
                        for _ in 0..4 {
                            let ntr =
                                force(&[d0[0] + delta[0], d0[1] + delta[1], d0[2]])[2].max(0.0);
                            let target = [p.mu * ntr * eh[0] - f0[0], p.mu * ntr * eh[1] - f0[1]];
                            delta = [
                                (khh[1][1] * target[0] - khh[0][1] * target[1]) / det,
                                (-khh[1][0] * target[0] + khh[0][0] * target[1]) / det,
                            ];
                        }
                    }
                    d = [d0[0] + delta[0], d0[1] + delta[1], d0[2]];
                    tip.x = tx + delta[0];
                    tip.y = ty + delta[1];
                    if road.has_field {
                        d[2] = road.height(tip.x, tip.y) - p0[2];
                    }
                    fk = force(&d);
                }
                let e_new = 0.5 * (fk[0] * d[0] + fk[1] * d[1] + fk[2] * d[2]);
                let zt = if road.has_field {
                    road.height(tip.x, tip.y)
                } else {
                    zr
                };
                // generalised forces: node a gets W_a Qᵀ F; rim row (e_y × t₀)·QᵀF
                let fr = [c * fk[0] - s * fk[2], fk[1], s * fk[0] + c * fk[2]];
                points.push(ContactPoint {
                    k: k as u32,
                    tip,
                    f: fk,
                    z: zt,
                    e_new,
                    e_diss: (e_trial - e_new).max(0.0),
                    sliding: slides,
                    q_theta: t0[2] * fr[0] - t0[0] * fr[2],
                });
                // virtual work of the rotation term: −h (F·t) δψ
                let ft = -tp.depth * (fr[0] * et[0] + fr[2] * et[2]);
                if !touched {
                    fa[..sn].iter_mut().for_each(|v| *v = 0.0);
                    fb[..nw].iter_mut().for_each(|v| *v = 0.0);
                    touched = true;
                }
                for c in 0..3 {
                    fa[o0 + c] += t1 * fr[c];
                    fa[o1 + c] += tau * fr[c];
                }
                fb[j0] += t1 * ft;
                fb[j0 + 1] += tau * ft;
                // rim row: ∂P₀/∂θ = Q (e_y × t₀) with t₀ the undeformed tip (rim frame),
                // so Q_θ = (e_y × t₀)·QᵀF — the lever reaches the tread surface
                f[rim] += t0[2] * fr[0] - t0[0] * fr[2];
                if let Some(kt) = tangent.as_deref_mut() {
                    // stick tangent A(c_s I + (c_n − c_s) n nᵀ) in the rim frame
                    let nr = tp.normal;
                    let tp = &model.tread[k];
                    let mut kk = [[0.0; 3]; 3];
                    for r in 0..3 {
                        for q in 0..3 {
                            let id = if r == q { 1.0 } else { 0.0 };
                            kk[r][q] = area * (ks * id + (kn - ks) * nr[r] * nr[q]);
                        }
                    }
                    for qa in 0..8 {
                        let a = tp.nodes[qa] as usize;
                        let wa = tp.weights[qa];
                        for qb in 0..8 {
                            let b = tp.nodes[qb] as usize;
                            if b > a {
                                continue;
                            }
                            let wb = tp.weights[qb];
                            let ww = wa * wb;
                            for r in 0..3 {
                                for q in 0..3 {
                                    let (i, j) = (3 * a + r, 3 * b + q);
                                    if a == b && j > i {
                                        continue;
                                    }
                                    kt.add(i, j, ww * kk[r][q]);
                                }
                            }
                        }
                    }
                }
            }
            if touched {
                // node (i_q, j) gets c_q fa_j + (∂c_q/∂s) fb_j (−t_z, 0, t_x)
                for (&i, (&cq, &dq)) in stations.iter().zip(cr.iter().zip(&dcr)) {
                    let fs = &mut f[i * sn..(i + 1) * sn];
                    for ((fn_, a), &b) in fs.chunks_exact_mut(3).zip(fa.chunks_exact(3)).zip(&fb) {
                        let db = dq * b;
                        fn_[0] += cq * a[0] - db * et[2];
                        fn_[1] += cq * a[1];
                        fn_[2] += cq * a[2] + db * et[0];
                    }
                }
            }
        }
    }
    Ok(evaluated)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed 000 eq. 1: ω from k and the realised k from ω are inverse to each other,
    /// k = −1 locks the wheel, k = 0 rolls at ω₀ = v/r_w.
    #[test]
    fn slip_definition_round_trips() {
        let mut tire = Tire::new(Params::default()).unwrap();
        let v = 20.0;
        let rw = tire.params.effective_rolling_radius();
        assert_eq!(tire.omega_from_slip(v, -1.0), 0.0);
        assert!((tire.omega_from_slip(v, 0.0) - v / rw).abs() < 1e-12);
        for k in [-1.0, -0.5, -0.03, 0.0, 0.02, 0.3, 0.9] {
            let w = tire.omega_from_slip(v, k);
            tire.state.v[tire.model.rim_dof] = w;
            tire.state.speed = v;
            tire.compute_outputs().unwrap();
            assert!(
                (tire.out.slip - k).abs() < 1e-12,
                "k {k}: {}",
                tire.out.slip
            );
        }
    }

    /// A window smaller than the patch is grown (and the growth logged) until no
    /// contact lies in its edge elements; the result equals the search over the whole
    /// circumference.
    #[test]
    fn contact_window_grows_to_cover_the_patch_and_logs_it() {
        let p = Params::default();
        let r0 = p.radius;
        let mut tire = Tire::new(p).unwrap();
        tire.initialize(&Inputs {
            hub_z: r0 - 0.0319,
            ..Inputs::default()
        })
        .unwrap();
        let _ = tire.take_messages();
        let reference: Vec<(u32, [f64; 3])> = {
            tire.window.floor = std::f64::consts::PI;
            tire.refresh_contact().unwrap();
            tire.points.iter().map(|q| (q.k, q.f)).collect()
        };
        assert!(reference.len() > 100);
        // too small a floor and no geometric sizing: the edge check must grow it
        tire.window.floor = 0.1;
        let hub = Hub {
            x_w: tire.state.x_w,
            z: tire.state.hub_z,
            theta: tire.state.u[tire.model.rim_dof],
        };
        let road = Road {
            q: 0.0,
            uz: &tire.uz,
            has_field: false,
            grid: tire.grid,
            x_w: tire.state.x_w,
        };
        tire.fc.iter_mut().for_each(|v| *v = 0.0);
        eval_contact_adaptive(
            &tire.model,
            &tire.params,
            &tire.state.u,
            hub,
            &road,
            &tire.state.tips,
            &mut tire.points,
            &mut tire.fc,
            None,
            &mut tire.window,
            0.0,
            0.0,
            None,
        )
        .unwrap();
        let msgs = std::mem::take(&mut tire.window.messages);
        assert!(
            !msgs.is_empty() && msgs[0].contains("window grown"),
            "{msgs:?}"
        );
        assert!(tire.window.floor > 0.25, "grown to {}", tire.window.floor);
        let mut got: Vec<(u32, [f64; 3])> = tire.points.iter().map(|q| (q.k, q.f)).collect();
        let mut want = reference;
        got.sort_by_key(|x| x.0);
        want.sort_by_key(|x| x.0);
        assert_eq!(got.len(), want.len());
        for (a, b) in got.iter().zip(&want) {
            assert_eq!(a.0, b.0);
            for c in 0..3 {
                assert!((a.1[c] - b.1[c]).abs() < 1e-9, "{a:?} vs {b:?}");
            }
        }
        // and the geometric size alone covers the 5 kN patch without any growth
        let req = tire.required_window(&tire.state.u, tire.state.hub_z, 0.0);
        let max_angle = tire
            .points
            .iter()
            .map(|q| {
                let a = tire.model.tread[q.k as usize].phi + tire.state.u[tire.model.rim_dof];
                ((a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI)
                    .abs()
            })
            .fold(0.0, f64::max);
        assert!(
            req > max_angle,
            "required {req} vs patch half-angle {max_angle}"
        );
    }

    /// Both solvers — the envelope Cholesky with the Woodbury update and the
    /// block-circulant DFT solve with the rank-3 term in its order-0/1 blocks — invert
    /// K_eff + a₁c_h U Uᵀ: check the residual with an independent matrix-vector
    /// product (torque mode: rim row coupled).
    #[test]
    fn both_solvers_invert_the_damper_updated_matrix() {
        for envelope in [true, false] {
            let p = Params::default();
            let mut tire = Tire::new(p.clone()).unwrap();
            tire.use_envelope_solver(envelope);
            let h = 1e-4;
            let fi = tire.factor_index(h, false).unwrap();
            let c = newmark(h, p.newmark_dissipation);
            assert_eq!(tire.factors[fi].circ.is_some(), !envelope);
            let n = tire.model.ndof;
            let b: Vec<f64> = (0..n).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
            let mut x = b.clone();
            tire.factors[fi].solve(&tire.model, &mut x);
            let model = &tire.model;
            // A x = (K + a0 M + a1 C) x + a1 c_h U (Uᵀ x)
            let mut ax = vec![0.0; n];
            let mut t = vec![0.0; n];
            model.k.mul_vec(&x, &mut ax);
            model.mass_mul(&x, &mut t);
            for i in 0..n {
                ax[i] += c[0] * t[i];
            }
            model.damping_mul(&x, &mut t);
            for i in 0..n {
                ax[i] += c[1] * t[i];
            }
            let ux = u_transpose(model, &x);
            let s = c[1] * p.belt_translation_damping / model.belt_mass;
            for (a, &m) in model.mass.iter().enumerate() {
                for comp in 0..3 {
                    ax[3 * a + comp] += s * m * ux[comp];
                }
            }
            let err = ax
                .iter()
                .zip(&b)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-7 * 50.0, "envelope {envelope}: residual {err}");
        }
    }

    /// Skipping tread points that provably stay off the road in the later fixed-point
    /// iterations (`GapCache`) changes nothing: same outputs and state bit for bit, and
    /// fewer tread evaluations.
    #[test]
    fn gap_skipping_is_exact() {
        let run = |skip: bool| {
            let p = Params::default();
            let r0 = p.radius;
            let mut tire = Tire::new(p).unwrap();
            tire.gaps.enabled = skip;
            let inp = Inputs {
                hub_z: r0 - 0.0319,
                speed: 30.0,
                drive_mode: DriveMode::Slip,
                slip: -0.05,
                ..Inputs::default()
            };
            tire.initialize(&inp).unwrap();
            let e0 = tire.counters().tread_evaluations;
            let mut fz = Vec::new();
            for _ in 0..40 {
                let o = tire.advance(1e-4, &inp).unwrap();
                fz.push((o.hub_fz, o.hub_fx, o.field.fz.clone()));
            }
            (
                fz,
                tire.state().clone(),
                tire.counters().tread_evaluations - e0,
            )
        };
        let (a, sa, na) = run(true);
        let (b, sb, nb) = run(false);
        assert!(a == b, "outputs differ");
        assert!(sa == sb, "states differ");
        assert!(na < nb * 9 / 10, "{na} vs {nb} evaluations");
    }
}
