//! The simulation: state, parameters, the velocity-Verlet stepper and its stages.

use crate::DemError;
use crate::bond::{Bond, BondBreak, BondParams, BreakMode, force_bond};
use crate::clump::Clump;
use crate::contact::lanes::{F2, PairGeom2, V2};
use crate::contact::{ContactModel, History, LawConsts, PairForce, PairGeom};
use crate::neighbor::{self, BuildScratch, Chunk, Domain, NeighborList, WallPair};
use crate::particles::{NO_BODY, Particles};
use crate::wall::Wall;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

type V3 = Vector3<f64>;

/// Position and radius of one sphere (x, y, z, R), aligned so that one record is one
/// half cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
struct Xr([f64; 4]);

/// Engine parameters. Every field documents its unit and default.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Params {
    /// gravitational acceleration (m/s²); default (0, 0, −9.81)
    pub gravity: V3,
    /// time step (s); default `None` = `dt_safety × critical dt`. A value above the stable
    /// limit is refused with [`DemError::UnstableTimeStep`].
    pub dt: Option<f64>,
    /// fraction of the critical time step used when `dt` is `None` (-); default 0.15
    pub dt_safety: f64,
    /// Verlet skin (m); default `None` = 0.1 × largest diameter
    pub skin: Option<f64>,
    /// worker threads (-); default 1. Results are bitwise deterministic for a fixed value.
    pub threads: usize,
    /// mass-proportional viscous damping c (1/s): `F_d = −c m v`, `T_d = −c I ω`; default 0
    pub viscous_damping: f64,
    /// PFC local damping α (-): `F_d,k = −α |F_k| sign(v_k)`; default 0 (0.7 is PFC's
    /// quasi-static value)
    pub local_damping: f64,
    /// blow-up guard: a particle faster than this stops the step with an error (m/s);
    /// default 1e3
    pub max_speed: f64,
    /// blow-up guard: a velocity change larger than this within one step stops the step
    /// with an error (m/s); default 1e2
    pub max_velocity_jump: f64,
    /// integrate the orientation quaternion of every sphere (`Particles::orient`); default
    /// false (no contact law here needs sphere orientations; clumps always carry theirs)
    pub track_orientation: bool,
    /// reorder particles along the cell list at every rebuild (-); default true
    pub reorder: bool,
    /// periodic box; default `None` (no periodic axis)
    pub domain: Option<Domain>,
    /// sleeping particles (opt-in); default `None` (every particle is always integrated)
    #[serde(default)]
    pub sleep: Option<SleepParams>,
    /// margin of the near-pair list as a fraction of the skin (-); default 0.06, 0 = off.
    /// Within a `run`/`advance` call the overlap test visits only the listed pairs closer
    /// than `R_i + R_j + near_fraction × skin` (rebuilt when the running displacement bound
    /// exceeds half that margin); the result is bitwise the same as testing every pair.
    #[serde(default = "default_near_fraction")]
    pub near_fraction: f64,
    /// with `threads > 1`, run the step loop of a `run`/`advance` call on a worker of the
    /// engine's pool (stages fork within the pool) instead of handing every stage over from
    /// the calling thread; default true (since session 5: faster in every quiet-machine
    /// run, BENCHMARKS.md). Same results either way.
    #[serde(default = "yes")]
    pub pool_loop: bool,
    /// in the fast kick (no clumps, bonds, sleeping or damping) write the starting values of
    /// the next force evaluation (gravity and external loads) while the forces are read,
    /// instead of in a separate pass at the start of the force stage; default true (one
    /// pass over the force and torque arrays fewer per step). Same results either way.
    #[serde(default = "yes")]
    pub init_in_kick: bool,
    /// with [`Params::pool_loop`] and `threads > 1`, keep one worker polling for the other
    /// stages' work for the whole `run`/`advance` call (it burns its core between stages
    /// instead of going to sleep, so no stage waits for a sleeping worker to be woken;
    /// the serial parts of a step run on the other worker; it yields the core to other
    /// processes whenever it finds no work, and it stops when the call returns); default
    /// true — the active wait policy of OpenMP runtimes and MPI progress engines (two
    /// threads: median 1.85× one thread in the session-5 quiet window against 1.66×
    /// sleeping; on a host loaded by other jobs 0.89× the sleeping wait, so set false
    /// there). Same results either way.
    #[serde(default = "yes")]
    pub spin_wait: bool,
    /// with `threads > 1`, split the spheres into `threads × chunks_per_thread` chunks of
    /// balanced work (-); default 1. More chunks than threads let the pool balance the work
    /// dynamically (a worker delayed by the host or another process leaves its remaining
    /// chunks to the other) at the price of more cross-chunk (spill) contributions. Results
    /// depend on the number of chunks (summation order), not on which thread runs a chunk:
    /// bitwise reproducible for fixed `threads` and `chunks_per_thread`.
    #[serde(default = "one")]
    pub chunks_per_thread: usize,
    /// closed-contact pass in two loops per group of 16 contact pairs (geometry, then law
    /// and scatter) instead of one; default false. The fused loop body (≈ 490
    /// instructions per two contacts) is longer than the core's reorder window, so one
    /// pair's chain of square roots and divisions overlaps little with the next one's; the
    /// split runs ≈ 10 % more instructions in ≈ 8 % fewer cycles per pair on an otherwise
    /// idle core (llvm-mca, Zen 3 model) but was 8–13 % slower in CPU time on the shared
    /// machine (BENCHMARKS.md, session 4). Same results either way.
    #[serde(default)]
    pub split_kernel: bool,
}

fn default_near_fraction() -> f64 {
    0.06
}

fn yes() -> bool {
    true
}

fn one() -> usize {
    1
}

/// Sleeping particles ([`Params::sleep`]). A free sphere that has been *quiet* — speed
/// `|v|` and rim speed `|ω| R` below `speed` and net acceleration `|F|/m` (all contacts,
/// gravity, loads) below `accel` — for `steps` consecutive steps falls asleep: its velocity
/// is set to zero, it is not integrated, and its contacts with other sleeping spheres and
/// with walls at rest are frozen (not evaluated; their force is kept as it was, so the
/// force balance of every sphere is unchanged). A sleeping sphere wakes when its net
/// acceleration — the frozen contacts plus everything still evaluated (contacts with awake
/// spheres, moving walls, gravity, external loads) — exceeds `accel`, or by
/// [`Simulation::wake`] / [`Simulation::wake_all`] (and [`Simulation::invalidate`]).
/// Clump members and kinematically driven spheres never sleep.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct SleepParams {
    /// quiet speed limit for `|v|` and `|ω| R` (m/s); default 1e-5
    pub speed: f64,
    /// consecutive quiet steps before falling asleep (-); default 200
    pub steps: u32,
    /// acceleration limit `|F|/m` to fall asleep and to stay asleep (m/s²); default 0.1
    pub accel: f64,
}

impl Default for SleepParams {
    fn default() -> Self {
        Self {
            speed: 1e-5,
            steps: 200,
            accel: 0.1,
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            gravity: V3::new(0.0, 0.0, -9.81),
            dt: None,
            dt_safety: 0.15,
            skin: None,
            threads: 1,
            viscous_damping: 0.0,
            local_damping: 0.0,
            max_speed: 1e3,
            max_velocity_jump: 1e2,
            track_orientation: false,
            reorder: true,
            domain: None,
            sleep: None,
            near_fraction: default_near_fraction(),
            pool_loop: true,
            init_in_kick: true,
            spin_wait: true,
            chunks_per_thread: 1,
            split_kernel: false,
        }
    }
}

/// Everything that evolves in time; clone it to save, assign it back to restore
/// ([`Simulation::save_state`], [`Simulation::restore_state`]); serialisable with serde.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound(
    serialize = "H: Serialize",
    deserialize = "H: serde::de::DeserializeOwned"
))]
pub struct State<H> {
    /// simulation time (s)
    pub time: f64,
    /// number of steps taken
    pub steps: u64,
    /// spheres (SoA)
    pub particles: Particles,
    /// rigid clumps
    pub clumps: Vec<Clump>,
    /// planar walls
    pub walls: Vec<Wall>,
    /// intact bonds
    pub bonds: Vec<Bond>,
    /// bond types referenced by `Bond::kind`
    pub bond_types: Vec<BondParams>,
    /// broken bonds, in order of breakage
    pub broken_bonds: Vec<BondBreak>,
    /// neighbour list with contact history
    pub neighbors: NeighborList<H>,
    /// true when `particles.force` holds the forces of the current configuration
    pub forces_valid: bool,
    /// force of the frozen contacts of sleeping spheres on each wall (N), included in
    /// `Wall::force`
    #[serde(default)]
    pub wall_frozen: Vec<V3>,
}

/// Stage timers and counters of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Counters {
    /// binning, reordering, list build, history transfer
    pub neighbor_search: Duration,
    /// displacement check that decides a rebuild (the overlap test itself is fused into
    /// the force kernel)
    pub contact_detection: Duration,
    /// contact, wall and bond forces, reduction
    pub forces: Duration,
    /// velocity-Verlet updates of spheres and clumps, blow-up check
    pub integration: Duration,
    /// steps taken
    pub steps: u64,
    /// neighbour-list rebuilds
    pub rebuilds: u64,
    /// closed sphere–sphere contacts at the last force evaluation
    pub contacts: usize,
    /// pairs in the neighbour list
    pub pairs: usize,
    /// spheres awake after the last step (all of them without [`Params::sleep`])
    #[serde(default)]
    pub awake: usize,
    /// spheres that fell asleep / woke up during the run
    #[serde(default)]
    pub slept: u64,
    /// spheres woken during the run
    #[serde(default)]
    pub woken: u64,
    /// near-pair list builds ([`Params::near_fraction`])
    #[serde(default)]
    pub near_builds: u64,
    /// pairs in the near-pair list at its last build
    #[serde(default)]
    pub near_pairs: usize,
    /// with `threads > 1`: time each thread chunk spent in its part of the force stage and
    /// of the kicks (s), to compare with the stage times (the rest of a stage's time is
    /// waiting for the slower chunk, hand-over and the serial parts)
    #[serde(default)]
    pub chunk_forces: Vec<Duration>,
    /// see [`Counters::chunk_forces`]
    #[serde(default)]
    pub chunk_kick: Vec<Duration>,
}

impl std::fmt::Display for Counters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let tot = self.neighbor_search + self.contact_detection + self.forces + self.integration;
        let pct = |d: Duration| 100.0 * d.as_secs_f64() / tot.as_secs_f64().max(1e-300);
        writeln!(f, "stage               time (s)      share")?;
        for (name, d) in [
            ("neighbour search", self.neighbor_search),
            ("contact detection", self.contact_detection),
            ("contact forces", self.forces),
            ("integration", self.integration),
        ] {
            writeln!(f, "{name:<18} {:>10.4} {:>9.1} %", d.as_secs_f64(), pct(d))?;
        }
        write!(
            f,
            "steps {}  rebuilds {}  pairs {}  contacts {}  awake {}  near-list builds {}  near pairs {}",
            self.steps,
            self.rebuilds,
            self.pairs,
            self.contacts,
            self.awake,
            self.near_builds,
            self.near_pairs
        )?;
        if self.chunk_forces.len() > 1 {
            write!(f, "\nbusy per thread chunk (forces / kicks, s):")?;
            for (k, (a, b)) in self.chunk_forces.iter().zip(&self.chunk_kick).enumerate() {
                write!(f, "  {k}: {:.4} / {:.4}", a.as_secs_f64(), b.as_secs_f64())?;
            }
        }
        Ok(())
    }
}

/// Energy balance of the current state (J).
#[derive(Debug, Clone, Copy, Default)]
pub struct Energy {
    /// translational kinetic energy of free spheres and clumps
    pub translational: f64,
    /// rotational kinetic energy
    pub rotational: f64,
    /// gravitational potential energy `−Σ m g·x`
    pub potential: f64,
    /// energy stored in contacts (sphere–sphere and sphere–wall)
    pub elastic: f64,
}
impl Energy {
    /// Sum of all parts.
    pub fn total(&self) -> f64 {
        self.translational + self.rotational + self.potential + self.elastic
    }
}

/// Force of one closed contact, for output.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// permanent id of sphere i
    pub i: u32,
    /// permanent id of sphere j, or `None` for a wall contact
    pub j: Option<u32>,
    /// wall index for a wall contact
    pub wall: Option<u32>,
    /// contact point (m)
    pub point: V3,
    /// unit normal from i to j (into the wall)
    pub normal: V3,
    /// overlap (m)
    pub overlap: f64,
    /// force on i (N)
    pub force: V3,
}

/// Per-chunk scratch of the force stage. Aligned to two cache lines so that the `Vec`
/// headers (lengths) one worker updates never share a line with another worker's.
#[derive(Debug, Default, Clone)]
#[repr(align(128))]
struct ForceBuf {
    wall: Vec<V3>,
    contacts: usize,
    /// closed contacts of the current block (pair index within the chunk)
    list: Vec<u32>,
    /// contributions of this chunk's contacts to spheres of other chunks: (sphere, F, T)
    spill: Vec<Spill>,
    /// the spill entries of the current block
    sbuf: Vec<Spill>,
    /// near-pair list of the chunk (pair indices within the chunk, ascending), see
    /// [`Params::near_fraction`]
    near: Vec<u32>,
    /// near pairs of the current block while the list is built
    nbuf: Vec<u32>,
    /// geometry of a group of contact pairs ([`Params::split_kernel`])
    geo: Vec<Geom2>,
    /// time of the last `process_chunk` of this chunk
    busy: Duration,
}

/// How the overlap pass uses the near-pair list ([`Params::near_fraction`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum NearMode {
    /// every listed pair is tested, no near list
    Off,
    /// every listed pair is tested and the near list is rebuilt with this margin (m)
    Build(f64),
    /// only the near list is tested
    Use,
}

/// The DEM simulation: a contact model, parameters, the state and reusable scratch.
#[derive(Debug)]
pub struct Simulation<M: ContactModel> {
    /// contact law for sphere–sphere and sphere–wall contacts
    pub model: M,
    params: Params,
    /// the evolving state (public for reading; use the methods to modify it)
    pub state: State<M::History>,
    dt: f64,
    dt_crit: f64,
    scratch: BuildScratch<M::History>,
    bufs: Vec<ForceBuf>,
    /// positions and radii packed per sphere (x, y, z, R), refreshed at every force
    /// evaluation: the overlap pass reads one aligned 32-byte record per partner
    xr: Vec<Xr>,
    /// `xr` was written by the drift of the current step (no fill needed)
    xr_fresh: bool,
    /// the drift advanced only `xr` (`particles.pos` is behind, see [`Simulation::sync_pos`])
    pos_stale: bool,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// (any external force, any external torque), refreshed at every `run`/`advance`/`step`
    ext_any: (bool, bool),
    /// upper bound of the largest particle displacement since the last list build (m)
    disp_bound: f64,
    /// upper bound of the largest particle displacement since the near list was built (m)
    near_bound: f64,
    /// the chunks' near lists are valid for the positions of the last force evaluation
    /// (within the current `run`/`advance` call only)
    near_ok: bool,
    /// near-list mode of the next force evaluation (set by the stepper)
    near_req: NearMode,
    /// number of sleeping spheres
    n_asleep: usize,
    /// incoming pairs of every sphere (row, pair index), CSR by `in_start`; for sleeping
    in_pairs: Vec<(u32, u32)>,
    in_start: Vec<u32>,
    in_valid: bool,
    /// the spill lists of the last force evaluation are not yet added to `force`/`torque`:
    /// the next kick adds them, each worker to its own rows (only inside the fast loop)
    spills_pending: bool,
    /// stage timers
    pub counters: Counters,
}

impl<M: ContactModel> Simulation<M> {
    /// Create a simulation of `particles` with contact law `model`.
    pub fn new(model: M, params: Params, particles: Particles) -> Result<Self, DemError> {
        for i in 0..particles.len() {
            if particles.radius[i].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                || !particles.pos[i].iter().all(|v| v.is_finite())
            {
                return Err(DemError::InvalidParticle {
                    particle: particles.gid[i],
                    what: format!(
                        "radius {} m, position {:?}",
                        particles.radius[i], particles.pos[i]
                    ),
                });
            }
        }
        check_damping(params.local_damping, params.viscous_damping)?;
        if params.chunks_per_thread == 0 {
            return Err(DemError::InvalidParameter {
                name: "chunks_per_thread",
                value: 0.0,
                expected: ">= 1",
            });
        }
        if params.threads == 0 {
            return Err(DemError::InvalidParameter {
                name: "threads",
                value: 0.0,
                expected: ">= 1",
            });
        }
        let pool = if params.threads > 1 {
            Some(std::sync::Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(params.threads)
                    .build()
                    .map_err(|_| DemError::InvalidParameter {
                        name: "threads",
                        value: params.threads as f64,
                        expected: "a thread count the OS can start",
                    })?,
            ))
        } else {
            None
        };
        let mut s = Self {
            model,
            params,
            state: State {
                time: 0.0,
                steps: 0,
                particles,
                clumps: Vec::new(),
                walls: Vec::new(),
                bonds: Vec::new(),
                bond_types: Vec::new(),
                broken_bonds: Vec::new(),
                neighbors: NeighborList::default(),
                forces_valid: false,
                wall_frozen: Vec::new(),
            },
            dt: 0.0,
            dt_crit: f64::INFINITY,
            scratch: BuildScratch::default(),
            bufs: Vec::new(),
            xr: Vec::new(),
            xr_fresh: false,
            pos_stale: false,
            pool,
            ext_any: (true, true),
            disp_bound: f64::INFINITY,
            near_bound: f64::INFINITY,
            near_ok: false,
            near_req: NearMode::Off,
            n_asleep: 0,
            in_pairs: Vec::new(),
            in_start: Vec::new(),
            in_valid: false,
            spills_pending: false,
            counters: Counters::default(),
        };
        let sleep = s.params.sleep;
        s.set_sleep(sleep)?;
        s.update_dt()?;
        Ok(s)
    }

    /// Number of thread chunks: `threads × chunks_per_thread`, 1 on one thread.
    fn nchunks(&self) -> usize {
        if self.params.threads > 1 {
            self.params.threads * self.params.chunks_per_thread
        } else {
            1
        }
    }

    /// Parameters in use.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Time step in use (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Critical time step of the current particle set (s) (see
    /// [`ContactModel::critical_dt`]; bonds included).
    pub fn critical_dt(&self) -> f64 {
        self.dt_crit
    }

    /// Set a new time step (s); refused above the stable limit.
    pub fn set_dt(&mut self, dt: Option<f64>) -> Result<(), DemError> {
        self.params.dt = dt;
        self.update_dt()
    }

    /// Change the damping of a running simulation: PFC local damping α (-, `0 ≤ α ≤ 1`)
    /// and mass-proportional viscous damping c (1/s, `≥ 0`) for free spheres and clumps
    /// (see [`Params::local_damping`], [`Params::viscous_damping`]). Takes effect at the
    /// next `run`/`advance`/`step` (e.g. settle with damping, then load undamped with
    /// `set_damping(0.0, 0.0)`); the state is unchanged. Refused (and nothing changed)
    /// for values outside those ranges.
    pub fn set_damping(&mut self, local: f64, viscous: f64) -> Result<(), DemError> {
        check_damping(local, viscous)?;
        self.params.local_damping = local;
        self.params.viscous_damping = viscous;
        Ok(())
    }

    /// Mass of the solid sphere of radius `R_i` that stands in for sphere `i` (permanent id
    /// `gid`) in [`ContactModel::critical_dt`]: its own mass for a free sphere; for a clump
    /// member the smallest *point mass* the clump opposes to a contact force on that
    /// member. A force `u` at a point `p` (relative to the clump's centre of mass, principal
    /// frame) meets the mobility `uᵀ K(p) u`, `K(p) = 1/M + [p]ₓᵀ J⁻¹ [p]ₓ`. Normal forces
    /// act through the member's centre `r`: `m_n = 1/λ_max(K(r))` (exact). Tangential
    /// forces act at the contact point `p = r + a n`, `a` the law's lever arm
    /// ([`ContactModel::lever_arm`]: `R_i`, or the true radius of a law that inflates its
    /// spheres by a bonding reach): the largest mobility in the tangent
    /// plane over 400 directions `n` (Fibonacci sphere; sampling ≤ 1 % low), which a solid
    /// sphere of mass m meets as `3.5/m` (the factor of the laws' tangential limit), gives
    /// `m_t = 3.5 / λ_t`. The stand-in is `min(m_n, m_t)`: a one-sphere clump gives its
    /// mass exactly, two touching equal spheres `7/6 m_sphere` (against the clump mass
    /// `2 m_sphere`, which would overestimate the stable dt by 31 % for a linear law).
    /// (Before 2026-12-20 the arm was always `R_i`: a one-ball clump of a law with a reach
    /// of 0.1 R got 0.87 of its mass, a 7 % smaller step than the same free sphere.)
    pub fn critical_mass(&self, gid: u32) -> f64 {
        let p = &self.state.particles;
        let i = p.idx(gid);
        let b = p.body[i];
        let Some(c) = self.state.clumps.get(b as usize).filter(|_| b != NO_BODY) else {
            return p.mass[i];
        };
        let Some(m) = c.members.iter().position(|&g| g == gid) else {
            return p.mass[i];
        };
        clump_point_mass(c, m, self.model.lever_arm(p.radius[i]))
    }

    /// Recompute the critical time step and the step in use.
    pub fn update_dt(&mut self) -> Result<(), DemError> {
        let p = &self.state.particles;
        let mut crit = f64::INFINITY;
        let mut who = 0u32;
        // a particle marked as a member of a clump that does not exist (a state edited by
        // hand, e.g. members pushed without their clump) is refused, not indexed past
        if let Some(i) = (0..p.len())
            .find(|&i| p.body[i] != NO_BODY && p.body[i] as usize >= self.state.clumps.len())
        {
            return Err(DemError::InvalidParticle {
                particle: p.gid[i],
                what: format!(
                    "member of clump {} but there are {} clumps",
                    p.body[i],
                    self.state.clumps.len()
                ),
            });
        }
        // stand-in masses of clump members ([`Simulation::critical_mass`])
        let mut cm = vec![
            0.0;
            if self.state.clumps.is_empty() {
                0
            } else {
                p.len()
            }
        ];
        for c in &self.state.clumps {
            for &g in &c.members {
                cm[p.idx(g)] = self.critical_mass(g);
            }
        }
        let dt_mass = |i: usize| {
            if p.body[i] != NO_BODY {
                cm[i]
            } else {
                p.mass[i]
            }
        };
        for i in 0..p.len() {
            let free = p.inv_mass[i] > 0.0 || p.body[i] != NO_BODY;
            if !free {
                continue;
            }
            let c = self.model.critical_dt(p.radius[i], dt_mass(i));
            if c < crit {
                crit = c;
                who = p.gid[i];
            }
        }
        for b in &self.state.bonds {
            let bp = &self.state.bond_types[b.kind as usize];
            let (i, j) = (p.idx(b.i), p.idx(b.j));
            let (a, _, _) = bp.section(p.radius[i], p.radius[j]);
            let k = (bp.kn * a).max(3.5 * bp.ks * a);
            for &q in &[i, j] {
                if p.inv_mass[q] > 0.0 || p.body[q] != NO_BODY {
                    let c = (dt_mass(q) / k).sqrt();
                    if c < crit {
                        crit = c;
                        who = p.gid[q];
                    }
                }
            }
        }
        self.dt_crit = crit;
        let limit = crit * self.model.dt_limit_factor();
        self.dt = match self.params.dt {
            Some(dt) => {
                if dt.is_nan() || dt <= 0.0 || !dt.is_finite() {
                    return Err(DemError::InvalidParameter {
                        name: "dt",
                        value: dt,
                        expected: "a positive finite time step (s)",
                    });
                }
                if dt > limit {
                    return Err(DemError::UnstableTimeStep {
                        dt,
                        limit,
                        critical: crit,
                        particle: who,
                    });
                }
                dt
            }
            None => {
                if !crit.is_finite() {
                    return Err(DemError::InvalidParameter {
                        name: "dt",
                        value: f64::INFINITY,
                        expected: "an explicit dt when no particle is free",
                    });
                }
                self.params.dt_safety * crit
            }
        };
        Ok(())
    }

    /// Add a wall; returns its index.
    pub fn add_wall(&mut self, w: Wall) -> usize {
        self.state.walls.push(w);
        self.invalidate();
        self.state.walls.len() - 1
    }

    /// Add a bond type; returns its index for [`Simulation::add_bond`].
    pub fn add_bond_type(&mut self, p: BondParams) -> u32 {
        self.state.bond_types.push(p);
        (self.state.bond_types.len() - 1) as u32
    }

    /// Bond spheres with permanent ids `i` and `j` with bond type `kind`.
    pub fn add_bond(&mut self, i: u32, j: u32, kind: u32) -> Result<(), DemError> {
        if kind as usize >= self.state.bond_types.len() {
            return Err(DemError::InvalidParameter {
                name: "bond kind",
                value: kind as f64,
                expected: "an index from add_bond_type",
            });
        }
        self.state.bonds.push(Bond::new(i, j, kind));
        self.update_dt()
    }

    /// Bond every pair of spheres closer than `R_i + R_j + gap` with bond type `kind`
    /// (returns the number of bonds made).
    pub fn bond_touching(&mut self, gap: f64, kind: u32) -> Result<usize, DemError> {
        self.ensure_list()?;
        let p = &self.state.particles;
        let nl = &self.state.neighbors;
        let mut made = Vec::new();
        for i in 0..p.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                let j = nl.partner[k] as usize;
                let mut d = p.pos[j] - p.pos[i];
                if let Some(dm) = &self.params.domain {
                    dm.min_image(&mut d);
                }
                if d.norm() < p.radius[i] + p.radius[j] + gap {
                    made.push(Bond::new(p.gid[i], p.gid[j], kind));
                }
            }
        }
        made.sort_by_key(|b| (b.i, b.j));
        let n = made.len();
        self.state.bonds.extend(made);
        self.update_dt()?;
        Ok(n)
    }

    /// Add a rigid clump made of spheres at world centres `centers` with radii `radii` and
    /// density `rho` (kg/m³); mass properties from [`crate::clump::mass_properties`] with
    /// `resolution`. Returns the clump index; member ids follow the existing particles.
    /// Updates the time step, which visits every clump member: to add many clumps use
    /// [`Simulation::add_clumps`] (one update for all; the same state bit for bit).
    pub fn add_clump(
        &mut self,
        centers: &[V3],
        radii: &[f64],
        rho: f64,
        resolution: usize,
    ) -> Result<usize, DemError> {
        self.add_clumps([(centers, radii)], rho, resolution)
            .map(|r| r.start)
    }

    /// Add many rigid clumps, each given by its spheres' world centres and radii (as
    /// [`Simulation::add_clump`], in order), with one time-step update at the end: linear in
    /// the number of members (calling `add_clump` for each is quadratic, every call
    /// updates the step over all members so far) and bitwise the same state, step and
    /// results. Returns the range of the new clump indices. A clump without spheres, or
    /// with a different number of radii than centres, is refused (naming its position in
    /// the list) before anything is added.
    pub fn add_clumps<'a, I>(
        &mut self,
        clumps: I,
        rho: f64,
        resolution: usize,
    ) -> Result<std::ops::Range<usize>, DemError>
    where
        I: IntoIterator<Item = (&'a [V3], &'a [f64])>,
    {
        let clumps: Vec<(&[V3], &[f64])> = clumps.into_iter().collect();
        if let Some(k) = clumps
            .iter()
            .position(|(c, r)| c.is_empty() || c.len() != r.len())
        {
            let (c, r) = clumps[k];
            return Err(DemError::InvalidParameter {
                name: "clump (its index in the list)",
                value: k as f64,
                expected: if c.is_empty() {
                    "a clump of at least one sphere (none given)"
                } else if r.len() < c.len() {
                    "a clump with one radius per centre (fewer radii given)"
                } else {
                    "a clump with one radius per centre (more radii given)"
                },
            });
        }
        let first = self.state.clumps.len();
        for (centers, radii) in clumps {
            let mut c = crate::clump::clump_from_spheres(centers, radii, rho, resolution);
            let ci = self.state.clumps.len() as u32;
            for (x, r) in centers.iter().zip(radii) {
                let id = self.state.particles.add_sphere_mass(*x, *r, c.mass);
                let i = self.state.particles.idx(id);
                self.state.particles.inv_mass[i] = 0.0;
                self.state.particles.inv_inertia[i] = 0.0;
                self.state.particles.body[i] = ci;
                c.members.push(id);
            }
            self.state.clumps.push(c);
        }
        self.invalidate();
        self.update_dt()?;
        Ok(first..self.state.clumps.len())
    }

    /// Mark the neighbour list and forces stale (after editing particles or walls).
    pub fn invalidate(&mut self) {
        self.wake_all();
        self.state.forces_valid = false;
        self.state.neighbors.valid = false;
        self.disp_bound = f64::INFINITY;
    }

    /// Copy of the state for rollback / checkpointing.
    pub fn save_state(&self) -> State<M::History> {
        self.state.clone()
    }

    /// Restore a state saved by [`Simulation::save_state`] (reuses allocations).
    pub fn restore_state(&mut self, s: &State<M::History>) {
        self.state.clone_from(s);
        self.xr_fresh = false;
        self.disp_bound = f64::INFINITY;
        self.in_valid = false;
        self.state.particles.ensure_sleep_arrays();
        self.n_asleep = self
            .state
            .particles
            .asleep
            .iter()
            .filter(|&&a| a != 0)
            .count();
        let nc = self.nchunks();
        if self.state.neighbors.chunks.len() != nc {
            neighbor::make_chunks(&mut self.state.neighbors, nc);
        }
    }

    /// Serialise the state to JSON.
    pub fn state_to_json(&self) -> Result<String, DemError> {
        Ok(serde_json::to_string(&self.state)?)
    }

    /// Restore the state from JSON written by [`Simulation::state_to_json`].
    pub fn state_from_json(&mut self, s: &str) -> Result<(), DemError> {
        let st: State<M::History> = serde_json::from_str(s)?;
        self.restore_state(&st);
        Ok(())
    }

    fn skin(&self) -> f64 {
        self.params.skin.unwrap_or_else(|| {
            0.2 * self
                .state
                .particles
                .radius
                .iter()
                .cloned()
                .fold(0.0, f64::max)
        })
    }

    fn ensure_list(&mut self) -> Result<(), DemError> {
        if !self.state.neighbors.valid {
            self.rebuild_neighbors()?;
        }
        Ok(())
    }

    /// Stage: rebuild the neighbour list now (normally automatic).
    pub fn rebuild_neighbors(&mut self) -> Result<(), DemError> {
        self.sync_pos();
        let t0 = Instant::now();
        let skin = self.skin();
        let nc = self.nchunks();
        neighbor::rebuild_with_pool(
            &mut self.state.particles,
            &self.state.walls,
            &mut self.state.neighbors,
            &mut self.scratch,
            skin,
            self.params.domain.as_ref(),
            self.params.reorder,
            nc,
            self.pool.as_deref(),
        )?;
        self.disp_bound = 0.0;
        self.near_ok = false;
        self.in_valid = false;
        self.xr_fresh = false;
        self.counters.rebuilds += 1;
        self.counters.pairs = self.state.neighbors.partner.len();
        self.counters.neighbor_search += t0.elapsed();
        Ok(())
    }

    /// Rebuild test with the particle displacement already known (squared, m²).
    fn needs_rebuild_given(&self, d2: f64) -> bool {
        let nl = &self.state.neighbors;
        if !nl.valid
            || !d2.is_finite()
            || nl.wall_ref.len() != self.state.walls.len()
            || nl.x_ref.len() != self.state.particles.len()
        {
            return true;
        }
        let mut wmax = 0.0f64;
        for (w, r) in self.state.walls.iter().zip(&nl.wall_ref) {
            wmax = wmax.max((w.point - r).norm());
        }
        d2.sqrt() + wmax > 0.5 * nl.skin
    }

    /// Largest displacement of a wall since the last build (m).
    fn wall_displacement(&self) -> f64 {
        let nl = &self.state.neighbors;
        let mut wmax = 0.0f64;
        for (w, r) in self.state.walls.iter().zip(&nl.wall_ref) {
            wmax = wmax.max((w.point - r).norm());
        }
        wmax
    }

    /// Largest squared particle displacement since the last build (m²); infinite when the
    /// list does not match the particles.
    fn max_displacement2(&self) -> f64 {
        let nl = &self.state.neighbors;
        let pos = &self.state.particles.pos;
        if !nl.valid || nl.x_ref.len() != pos.len() {
            return f64::INFINITY;
        }
        let f = |(x, r): (&V3, &V3)| (x - r).norm_squared();
        let mx = |a: f64, b: f64| if b > a || b.is_nan() { b } else { a };
        match &self.pool {
            Some(pool) => pool.install(|| {
                pos.par_iter()
                    .zip(nl.x_ref.par_iter())
                    .with_min_len(8192)
                    .map(f)
                    .reduce(|| 0.0, mx)
            }),
            None => pos.iter().zip(nl.x_ref.iter()).map(f).fold(0.0, mx),
        }
    }

    fn needs_rebuild(&self) -> bool {
        let nl = &self.state.neighbors;
        if !nl.valid
            || nl.wall_ref.len() != self.state.walls.len()
            || nl.x_ref.len() != self.state.particles.len()
        {
            return true;
        }
        let half = 0.5 * nl.skin;
        let mut wmax = 0.0f64;
        for (w, r) in self.state.walls.iter().zip(&nl.wall_ref) {
            wmax = wmax.max((w.point - r).norm());
        }
        let lim = half - wmax;
        if lim <= 0.0 {
            return true;
        }
        let lim2 = lim * lim;
        let pos = &self.state.particles.pos;
        let f = |(x, r): (&V3, &V3)| (x - r).norm_squared() > lim2;
        match &self.pool {
            Some(pool) => pool.install(|| {
                pos.par_iter()
                    .zip(nl.x_ref.par_iter())
                    .with_min_len(4096)
                    .any(f)
            }),
            None => pos.iter().zip(nl.x_ref.iter()).any(f),
        }
    }

    /// Advance by `interval` (s), sub-stepping with `n = ceil(interval/dt)` equal steps of
    /// `interval/n ≤ dt`, so the state lands exactly on the requested time.
    pub fn advance(&mut self, interval: f64) -> Result<(), DemError> {
        if interval.is_nan() || interval < 0.0 || !interval.is_finite() {
            return Err(DemError::InvalidParameter {
                name: "interval",
                value: interval,
                expected: ">= 0 s",
            });
        }
        if interval == 0.0 {
            return Ok(());
        }
        let n = (interval / self.dt * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = interval / n as f64;
        let t_end = self.state.time + interval;
        self.steps(n, h)?;
        self.state.time = t_end;
        Ok(())
    }

    /// One step of the time step in use.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.steps(1, self.dt)
    }

    /// Run `n` steps of the time step in use.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        self.steps(n, self.dt)
    }

    /// `n` velocity-Verlet steps of size `dt`. Inside the call the closing half kick of a
    /// step and the opening half kick of the next are fused into one full kick (one pass
    /// over the particles instead of two; the forces see the same mid-step velocities as
    /// in the unfused scheme, LIGGGHTS' `nve/sphere` included). Velocities are synchronised
    /// again when the call returns, so the state is always read at whole steps.
    ///
    /// On error (blow-up, periodic box too small) the state is left as it was at the
    /// failing step: restore a saved state (rollback) to continue.
    fn steps(&mut self, n: u64, dt: f64) -> Result<(), DemError> {
        // `xr_fresh` is only ever true between a drift and the force evaluation of the same
        // step; whatever way this call ends (also by an error between the two), it is false
        // afterwards, so a later direct `compute_forces` or a restored state refills `xr`
        self.xr_fresh = false;
        let r = match self.pool.clone() {
            // the whole loop on a worker of the pool: the parallel stages then fork inside
            // the pool instead of being handed over from (and back to) the calling thread
            Some(pool) if self.params.pool_loop && self.params.spin_wait => pool.install(|| {
                // one worker runs the loop, another polls for the stages' halves until the
                // loop is done (rayon steals the oldest job first: the poller)
                let done = std::sync::atomic::AtomicBool::new(false);
                let (r, ()) = rayon::join(
                    || {
                        // set on return and on unwinding (a panic must not leave the
                        // poller spinning, join waits for it)
                        let _done = SetOnDrop(&done);
                        self.steps_inner(n, dt)
                    },
                    || {
                        while !done.load(std::sync::atomic::Ordering::Acquire) {
                            if rayon::yield_now() != Some(rayon::Yield::Executed) {
                                // nothing to steal: let other processes have the core (an
                                // immediate return when nothing else is runnable)
                                std::thread::yield_now();
                            }
                        }
                    },
                );
                r
            }),
            Some(pool) if self.params.pool_loop => pool.install(|| self.steps_inner(n, dt)),
            _ => self.steps_inner(n, dt),
        };
        self.flush_spills();
        self.sync_pos();
        self.xr_fresh = false;
        r
    }

    /// Add spill lists left for the next kick (cannot be pending when the step loop
    /// returns: every deferring force evaluation is followed by a kick; kept as a guard).
    fn flush_spills(&mut self) {
        if !std::mem::replace(&mut self.spills_pending, false) {
            return;
        }
        let p = &mut self.state.particles;
        for b in &self.bufs {
            for &(j, f, t) in &b.spill {
                p.force[j as usize] += f;
                p.torque[j as usize] += t;
            }
        }
    }

    /// Copy the positions advanced in `xr` by a position-only-in-`xr` drift back to
    /// `particles.pos` (no-op when they are current).
    fn sync_pos(&mut self) {
        if !self.pos_stale {
            return;
        }
        self.pos_stale = false;
        let pos = &mut self.state.particles.pos;
        if self.xr.len() != pos.len() {
            return; // cannot happen: the drift wrote `xr` for every sphere
        }
        let f = |(x, r): (&mut V3, &Xr)| *x = V3::new(r.0[0], r.0[1], r.0[2]);
        match &self.pool {
            Some(pool) => pool.install(|| {
                pos.par_iter_mut()
                    .zip(self.xr.par_iter())
                    .with_min_len(8192)
                    .for_each(f)
            }),
            None => pos.iter_mut().zip(self.xr.iter()).for_each(f),
        }
    }

    fn steps_inner(&mut self, n: u64, dt: f64) -> Result<(), DemError> {
        if n == 0 {
            return Ok(());
        }
        let p = &self.state.particles;
        self.ext_any = (
            p.ext_force.iter().any(|f| *f != V3::zeros()),
            p.ext_torque.iter().any(|t| *t != V3::zeros()),
        );
        if !self.state.forces_valid {
            self.ensure_list()?;
            self.compute_forces_in(dt, true);
        }
        // Without clumps, bonds and sleeping (the only code reading positions between a
        // drift and the next one), the drift advances the packed records alone and
        // `particles.pos` is brought up to date when needed (rebuild, blow-up check) and
        // when the call returns: half the position traffic of the kick.
        let lazy = self.state.clumps.is_empty()
            && self.state.bonds.is_empty()
            && self.params.sleep.is_none()
            && self.n_asleep == 0
            && self.params.viscous_damping == 0.0
            && self.params.local_damping == 0.0;
        if lazy && !self.xr_fresh {
            self.fill_xr();
        }
        // the near lists are trusted only for positions this call has tracked
        self.near_ok = false;
        for s in 0..n {
            let h = if s == 0 { 0.5 * dt } else { dt };
            let t0 = Instant::now();
            // with `pre`, the kick also wrote the force evaluation's starting values
            // (gravity, loads) into `force`/`torque` (except for spheres it flagged), so
            // the forces of the state are incomplete until `compute_forces_in` below
            let mut pre = lazy && self.params.init_in_kick;
            let (bad, v2max) = self.kick_with(h, true, dt, lazy, pre);
            if pre {
                self.state.forces_valid = false;
            }
            // the drift wrote the packed positions; clumps move their spheres afterwards
            // and sleepers are skipped by the drift, so then they are refilled
            self.xr_fresh = self.state.clumps.is_empty() && self.n_asleep == 0;
            self.pos_stale = lazy;
            if self.params.track_orientation {
                let p = &mut self.state.particles;
                for (q, w) in p.orient.iter_mut().zip(&p.omega) {
                    *q = nalgebra::UnitQuaternion::from_scaled_axis(w * dt) * *q;
                }
            }
            self.clumps_kick(h, Some(dt));
            for w in self.state.walls.iter_mut() {
                w.point += w.velocity * dt;
            }
            let t1 = Instant::now();
            self.counters.integration += t1 - t0;
            if bad {
                self.sync_pos();
                self.check_blowup(dt)?;
                // not a blow-up after all: the spheres the kick flagged kept their force,
                // so the force stage initialises every sphere itself
                pre = false;
            }
            let rb = if self.state.clumps.is_empty() {
                // cheap upper bound of the largest displacement since the last build
                // (Σ max|v| dt); the exact test over all particles runs only when the bound
                // cannot exclude a rebuild, so the decision is the exact one
                let dmax = v2max.sqrt() * dt * (1.0 + 1e-12);
                self.disp_bound += dmax;
                self.near_bound += dmax;
                let half = 0.5 * self.state.neighbors.skin;
                let wmax = self.wall_displacement();
                if self.state.neighbors.valid && self.disp_bound + wmax <= half {
                    false
                } else {
                    self.sync_pos();
                    let d2 = self.max_displacement2();
                    let rb = self.needs_rebuild_given(d2);
                    self.disp_bound = if d2.is_finite() {
                        d2.sqrt()
                    } else {
                        f64::INFINITY
                    };
                    rb
                }
            } else {
                self.needs_rebuild()
            };
            self.counters.contact_detection += t1.elapsed();
            if rb {
                self.sync_pos();
                self.rebuild_neighbors()?;
            }
            self.near_req = self.near_mode();
            // in the fast loop the next kick adds the cross-chunk contributions, each worker
            // to its own rows (same order per sphere: fixed chunk order)
            // (with the pool loop, where the kick's halves run where the force chunks ran)
            let defer = lazy && s + 1 < n && self.params.threads > 1 && self.params.pool_loop;
            self.compute_forces_with(dt, true, pre, defer);
            if self.params.sleep.is_some() {
                self.sleep_update();
            }
            self.state.time += dt;
            self.state.steps += 1;
            self.counters.steps += 1;
        }
        self.counters.awake = self.state.particles.len() - self.n_asleep;
        let t2 = Instant::now();
        let (bad, _) = self.kick(0.5 * dt, false, dt);
        self.clumps_kick(0.5 * dt, None);
        let r = if bad || !self.state.clumps.is_empty() {
            self.check_blowup(dt)
        } else {
            Ok(())
        };
        self.counters.integration += t2.elapsed();
        r
    }

    /// Near-list mode of the coming force evaluation of a step ([`Params::near_fraction`]):
    /// used while no sphere can have moved by half the margin since the list was built
    /// (running bound), rebuilt otherwise; off with clumps (their spheres move outside the
    /// kick's bound), sleepers or periodic axes (the general overlap pass).
    fn near_mode(&mut self) -> NearMode {
        let margin = self.params.near_fraction * self.state.neighbors.skin;
        let periodic = self
            .params
            .domain
            .as_ref()
            .is_some_and(|d| d.any_periodic());
        if margin.is_nan()
            || margin <= 0.0
            || !self.state.clumps.is_empty()
            || self.n_asleep > 0
            || periodic
        {
            self.near_ok = false;
            return NearMode::Off;
        }
        // a pair left out was at least `margin` apart; each sphere moved by at most
        // `near_bound` since (10 % reserve for round-off)
        if self.near_ok && 2.0 * self.near_bound <= 0.9 * margin {
            NearMode::Use
        } else {
            self.near_bound = 0.0;
            NearMode::Build(margin)
        }
    }

    /// Half kick of free spheres (and drift if `drift`), with damping. Returns whether a
    /// particle is non-finite or faster than `max_speed` (checked after the kick), and the
    /// largest squared displacement since the last neighbour-list build (after the drift).
    fn kick(&mut self, h: f64, drift: bool, dt: f64) -> (bool, f64) {
        self.kick_with(h, drift, dt, false, false)
    }

    /// [`Simulation::kick`]; with `lazy` the drift advances the positions in `xr` only
    /// (which must be current), not `particles.pos`. With `pre` (only with `lazy` and
    /// `drift`) the kick leaves in `force`/`torque` the starting values of the next force
    /// evaluation (gravity and external loads, as `process_chunk` would write them) — except
    /// for the spheres whose velocity flags it raised or whose velocity jump over a whole
    /// step reaches half the guard's limit, which keep their force for
    /// [`Simulation::check_blowup`].
    fn kick_with(&mut self, h: f64, drift: bool, dt: f64, lazy: bool, pre: bool) -> (bool, f64) {
        let pre = pre && lazy && drift;
        let (ext_f, ext_t) = self.ext_any;
        let parts = self.nchunks();
        let p = &mut self.state.particles;
        let n = p.pos.len();
        let kp = KickParams {
            h,
            dt,
            drift,
            cv: self.params.viscous_damping,
            al: self.params.local_damping,
            vmax2: self.params.max_speed * self.params.max_speed,
            jump2: (self.params.max_velocity_jump / (2.0 * h / dt).max(1.0)).powi(2),
            lazy,
            init: pre.then_some(self.params.gravity),
            keep2: 0.25 * (self.params.max_velocity_jump * h / dt).powi(2),
            spills: if std::mem::replace(&mut self.spills_pending, false) {
                &self.bufs[..]
            } else {
                &[]
            },
        };
        self.xr.resize(n, Xr::default());
        let sl = KickSlices {
            v: &mut p.vel[..n],
            w: &mut p.omega[..n],
            x: &mut p.pos[..n],
            xr: &mut self.xr[..n],
            r: &p.radius[..n],
            f: &mut p.force[..n],
            t: &mut p.torque[..n],
            im: &p.inv_mass[..n],
            ii: &p.inv_inertia[..n],
            m: &p.mass[..n],
            ef: (pre && ext_f).then_some(&p.ext_force[..n]),
            et: (pre && ext_t).then_some(&p.ext_torque[..n]),
            asleep: (self.n_asleep > 0 && p.asleep.len() == n).then_some(&p.asleep[..n]),
        };
        let (bad, d2) = match &self.pool {
            Some(pool) => {
                // split where the force chunks split: with the loop on a pool worker
                // ([`Params::pool_loop`]) each worker then kicks the spheres whose forces it
                // has just written (still in its cache)
                let nl = &self.state.neighbors;
                let cuts: Vec<usize> =
                    if nl.chunks.len() == parts && nl.chunks.last().is_some_and(|c| c.row1 == n) {
                        nl.chunks.iter().map(|c| c.row0).collect()
                    } else {
                        (0..parts).map(|k| n * k / parts).collect()
                    };
                let ct = &mut self.counters.chunk_kick;
                ct.resize(parts, Duration::ZERO);
                pool.install(|| kick_par(&kp, sl, &cuts, 0, &mut ct[..]))
            }
            None => kick_slices(&kp, sl, 0),
        };
        (bad, d2)
    }

    /// Half kick of clumps; with `drift = Some(dt)` also drift and rotate, then update the
    /// member spheres.
    fn clumps_kick(&mut self, h: f64, drift: Option<f64>) {
        if self.state.clumps.is_empty() {
            return;
        }
        let cv = self.params.viscous_damping;
        let al = self.params.local_damping;
        let p = &mut self.state.particles;
        for c in self.state.clumps.iter_mut() {
            if !c.fixed {
                let mut f = c.force;
                let mut t = c.torque;
                if cv > 0.0 {
                    f -= c.vel * (cv * c.mass);
                    t -= c.ang_mom * cv;
                }
                if al > 0.0 {
                    // PFC local damping per degree of freedom: translation per world axis
                    // (on the unbalanced force, as for spheres) ...
                    for k in 0..3 {
                        f[k] -= al * c.force[k].abs() * sign0(c.vel[k]);
                    }
                    // ... rotation per principal axis: the body-frame components of the
                    // unbalanced torque against those of the angular velocity (Euler's
                    // equations are per principal axis; the result does not depend on
                    // the world orientation of the clump)
                    let tb = c.q.inverse_transform_vector(&c.torque);
                    let wb =
                        c.q.inverse_transform_vector(&c.ang_mom)
                            .component_div(&c.inertia);
                    let mut db = V3::zeros();
                    for k in 0..3 {
                        db[k] = al * tb[k].abs() * sign0(wb[k]);
                    }
                    t -= c.q.transform_vector(&db);
                }
                c.vel += f * (h / c.mass);
                c.ang_mom += t * h;
            }
            if let Some(dt) = drift {
                c.pos += c.vel * dt;
                c.rotate_free(dt);
            }
            let w = c.omega();
            for (m, &g) in c.members.iter().enumerate() {
                let i = p.idx(g);
                let r = c.q.transform_vector(&c.offsets[m]);
                p.pos[i] = c.pos + r;
                p.vel[i] = c.vel + w.cross(&r);
                p.omega[i] = w;
            }
        }
    }

    fn check_blowup(&self, dt: f64) -> Result<(), DemError> {
        let p = &self.state.particles;
        let vmax2 = self.params.max_speed * self.params.max_speed;
        let bad = |(v, w): (&V3, &V3)| {
            v.norm_squared().is_nan()
                || v.norm_squared() > vmax2
                || !w.iter().all(|a| a.is_finite())
        };
        let any = match &self.pool {
            Some(pool) => pool.install(|| {
                p.vel
                    .par_iter()
                    .zip(p.omega.par_iter())
                    .with_min_len(4096)
                    .any(bad)
            }),
            None => p.vel.iter().zip(p.omega.iter()).any(bad),
        };
        let jump = p
            .force
            .iter()
            .zip(&p.inv_mass)
            .any(|(f, im)| (f * (im * dt)).norm() > self.params.max_velocity_jump);
        if !any && !jump {
            return Ok(());
        }
        // serial scan to name the particle with the smallest id
        let mut worst: Option<(u32, &'static str, f64)> = None;
        for i in 0..p.len() {
            let (what, val) = if !p.vel[i].iter().all(|a| a.is_finite()) {
                ("velocity", p.vel[i].norm())
            } else if !p.omega[i].iter().all(|a| a.is_finite()) {
                ("angular velocity", p.omega[i].norm())
            } else if !p.pos[i].iter().all(|a| a.is_finite()) {
                ("position", p.pos[i].norm())
            } else if (p.force[i] * (p.inv_mass[i] * dt)).norm() > self.params.max_velocity_jump {
                ("velocity jump", (p.force[i] * (p.inv_mass[i] * dt)).norm())
            } else if p.vel[i].norm_squared() > vmax2 {
                ("speed", p.vel[i].norm())
            } else {
                continue;
            };
            if worst.is_none_or(|w| p.gid[i] < w.0) {
                worst = Some((p.gid[i], what, val));
            }
        }
        let (particle, what, value) = worst.unwrap_or((0, "velocity", f64::NAN));
        Err(DemError::BlowUp {
            time: self.state.time,
            step: self.state.steps,
            particle,
            what,
            value,
        })
    }

    /// Stage: evaluate all forces and torques of the current configuration into
    /// `state.particles.force/torque`, clump totals and wall reactions. `dt` is the step the
    /// incremental laws (tangential spring, Burgers, bonds) advance by.
    pub fn compute_forces(&mut self, dt: f64) {
        self.sync_pos();
        self.compute_forces_in(dt, false);
    }

    /// Fill `xr` from the positions and radii (parallel on the pool).
    fn fill_xr(&mut self) {
        let p = &self.state.particles;
        let n = p.len();
        self.xr.resize(n, Xr::default());
        let fill = |(o, (x, r)): (&mut Xr, (&V3, &f64))| *o = Xr([x.x, x.y, x.z, *r]);
        match &self.pool {
            Some(pool) => pool.install(|| {
                self.xr
                    .par_iter_mut()
                    .zip(p.pos.par_iter().zip(p.radius.par_iter()))
                    .with_min_len(8192)
                    .for_each(fill)
            }),
            None => self
                .xr
                .iter_mut()
                .zip(p.pos.iter().zip(p.radius.iter()))
                .for_each(fill),
        }
        self.xr_fresh = true;
    }

    /// [`Simulation::compute_forces`]; `in_steps`: called by the stepper, which keeps `xr`
    /// current across the force evaluation (positions may then be only in `xr`).
    fn compute_forces_in(&mut self, dt: f64, in_steps: bool) {
        self.compute_forces_with(dt, in_steps, false, false);
    }

    /// [`Simulation::compute_forces_in`]; `pre`: the kick has already written the starting
    /// values (gravity, loads) of every sphere ([`Params::init_in_kick`]); `defer`: leave the
    /// spill lists to the next kick (`spills_pending`).
    fn compute_forces_with(&mut self, dt: f64, in_steps: bool, pre: bool, defer: bool) {
        self.flush_spills();
        let t0 = Instant::now();
        let threads = self.nchunks();
        let n = self.state.particles.len();
        let nw = self.state.walls.len();
        let mut near = std::mem::replace(&mut self.near_req, NearMode::Off);
        if self.state.neighbors.chunks.len() != threads {
            neighbor::make_chunks(&mut self.state.neighbors, threads);
            if near == NearMode::Use {
                near = NearMode::Build(self.params.near_fraction * self.state.neighbors.skin);
            }
        }
        self.bufs.resize_with(threads, ForceBuf::default);
        for b in self.bufs.iter_mut() {
            b.wall.resize(nw, V3::zeros());
        }
        // each chunk writes the forces of its own rows directly into the particle arrays
        // (disjoint slices); contributions to spheres of other chunks go to its spill list
        let mut force = std::mem::take(&mut self.state.particles.force);
        let mut torque = std::mem::take(&mut self.state.particles.torque);
        force.resize(n, V3::zeros());
        torque.resize(n, V3::zeros());
        self.state.neighbors.ensure_row_of();
        if !self.xr_fresh || self.xr.len() != n {
            self.fill_xr();
        }
        {
            let st = &mut self.state;
            let nl = &mut st.neighbors;
            let ctx = Ctx {
                model: &self.model,
                dt,
                p: &st.particles,
                xr: &self.xr,
                row_start: &nl.row_start,
                partner: &nl.partner,
                row_of: &nl.row_of,
                walls: &st.walls,
                domain: self.params.domain.as_ref().filter(|d| d.any_periodic()),
                gravity: self.params.gravity,
                ext_force: self.ext_any.0,
                ext_torque: self.ext_any.1,
                asleep: (self.n_asleep > 0).then_some(&st.particles.asleep[..]),
                near,
                split: self.params.split_kernel,
                pre,
            };
            let chunks = &nl.chunks;
            if nl.touch.len() != nl.hist.len() {
                nl.touch.clear();
                nl.touch.resize(nl.hist.len(), 1);
            }
            let (hist, whist, bufs) = (&mut nl.hist, &mut nl.walls, &mut self.bufs);
            let touch = &mut nl.touch;
            match &self.pool {
                Some(pool) => pool.install(|| {
                    run_chunks(
                        &ctx,
                        chunks,
                        hist,
                        whist,
                        bufs,
                        &mut force,
                        &mut torque,
                        touch,
                    )
                }),
                None => run_chunks(
                    &ctx,
                    chunks,
                    hist,
                    whist,
                    bufs,
                    &mut force,
                    &mut torque,
                    touch,
                ),
            }
        }
        // cross-chunk contributions, in fixed chunk order (deterministic)
        if defer {
            self.spills_pending = true;
        } else {
            for b in &self.bufs {
                for &(j, f, t) in &b.spill {
                    force[j as usize] += f;
                    torque[j as usize] += t;
                }
            }
        }
        self.state.particles.force = force;
        self.state.particles.torque = torque;
        self.counters.contacts = self.bufs.iter().map(|b| b.contacts).sum();
        if threads > 1 {
            let cf = &mut self.counters.chunk_forces;
            cf.resize(threads, Duration::ZERO);
            for (t, b) in cf.iter_mut().zip(&self.bufs) {
                *t += b.busy;
            }
        }
        for (w, wall) in self.state.walls.iter_mut().enumerate() {
            wall.force = self
                .bufs
                .iter()
                .map(|b| b.wall[w])
                .fold(V3::zeros(), |a, b| a + b);
            if let Some(f) = self.state.wall_frozen.get(w) {
                wall.force += *f;
            }
        }
        self.near_ok = near != NearMode::Off;
        if let NearMode::Build(_) = near {
            self.counters.near_builds += 1;
            self.counters.near_pairs = self.bufs.iter().map(|b| b.near.len()).sum();
        }
        self.bond_forces(dt);
        self.clump_forces();
        self.state.forces_valid = true;
        if !in_steps {
            self.xr_fresh = false;
        }
        self.counters.forces += t0.elapsed();
    }

    fn bond_forces(&mut self, dt: f64) {
        if self.state.bonds.is_empty() {
            return;
        }
        let st = &mut self.state;
        let p = &mut st.particles;
        let dom = self.params.domain.as_ref().filter(|d| d.any_periodic());
        let mut keep = 0usize;
        for k in 0..st.bonds.len() {
            let mut b = st.bonds[k];
            let bp = st.bond_types[b.kind as usize];
            let (i, j) = (p.idx(b.i), p.idx(b.j));
            let mut d = p.pos[j] - p.pos[i];
            if let Some(dm) = dom {
                dm.min_image(&mut d);
            }
            let dist = d.norm();
            let nrm = d / dist;
            let ov = p.radius[i] + p.radius[j] - dist;
            let li = p.radius[i] - 0.5 * ov;
            let lj = p.radius[j] - 0.5 * ov;
            let vrel = p.vel[j] - p.vel[i] - (p.omega[i] * li + p.omega[j] * lj).cross(&nrm);
            let vn = vrel.dot(&nrm);
            let vt = vrel - nrm * vn;
            let dw = p.omega[j] - p.omega[i];
            let r = force_bond(
                &bp,
                &mut b,
                &nrm,
                p.radius[i],
                p.radius[j],
                vn,
                &vt,
                &dw,
                dt,
            );
            let mode = if r.sigma >= bp.sigma_c {
                Some(BreakMode::Tension)
            } else if r.tau >= bp.tau_c {
                Some(BreakMode::Shear)
            } else {
                None
            };
            if let Some(mode) = mode {
                st.broken_bonds.push(BondBreak {
                    i: b.i,
                    j: b.j,
                    time: st.time,
                    mode,
                    sigma: r.sigma,
                    tau: r.tau,
                    fn_: b.fn_,
                    fs: b.fs.norm(),
                    mt: b.mt.abs(),
                    mb: b.mb.norm(),
                });
                continue;
            }
            let tq = nrm.cross(&r.fs);
            p.force[i] += r.force;
            p.force[j] -= r.force;
            p.torque[i] += tq * li + r.moment;
            p.torque[j] += tq * lj - r.moment;
            st.bonds[keep] = b;
            keep += 1;
        }
        st.bonds.truncate(keep);
    }

    fn clump_forces(&mut self) {
        let g = self.params.gravity;
        let p = &self.state.particles;
        for c in self.state.clumps.iter_mut() {
            let mut f = g * c.mass;
            let mut t = V3::zeros();
            for &m in &c.members {
                let i = p.idx(m);
                f += p.force[i];
                t += (p.pos[i] - c.pos).cross(&p.force[i]) + p.torque[i];
            }
            c.force = f;
            c.torque = t;
        }
    }

    /// Switch sleeping on (or change its parameters) or off (`None` wakes every sphere).
    pub fn set_sleep(&mut self, sleep: Option<SleepParams>) -> Result<(), DemError> {
        if let Some(sp) = &sleep {
            if !(sp.speed.is_finite() && sp.speed > 0.0) {
                return Err(DemError::InvalidParameter {
                    name: "sleep.speed",
                    value: sp.speed,
                    expected: "a positive finite speed (m/s)",
                });
            }
            if !(sp.accel.is_finite() && sp.accel > 0.0) {
                return Err(DemError::InvalidParameter {
                    name: "sleep.accel",
                    value: sp.accel,
                    expected: "a positive finite acceleration (m/s²)",
                });
            }
            if sp.steps == 0 {
                return Err(DemError::InvalidParameter {
                    name: "sleep.steps",
                    value: 0.0,
                    expected: ">= 1",
                });
            }
        } else {
            self.wake_all();
        }
        self.params.sleep = sleep;
        Ok(())
    }

    /// Number of sleeping spheres (see [`Params::sleep`]).
    pub fn asleep_count(&self) -> usize {
        self.n_asleep
    }

    /// Wake sphere `gid` (permanent id) if it sleeps: call it after moving a sphere or
    /// changing its velocity. (External forces wake spheres by themselves: they enter the
    /// wake test of every step.)
    pub fn wake(&mut self, gid: u32) {
        let p = &mut self.state.particles;
        p.ensure_sleep_arrays();
        let Some(&li) = p.local_of.get(gid as usize) else {
            return;
        };
        let i = li as usize;
        if p.asleep.get(i).is_some_and(|&a| a != 0) {
            self.ensure_incoming();
            self.set_asleep(i, false);
        }
    }

    /// Wake every sphere (also done by [`Simulation::invalidate`]).
    pub fn wake_all(&mut self) {
        let p = &mut self.state.particles;
        p.ensure_sleep_arrays();
        if self.n_asleep > 0 {
            for i in 0..p.len() {
                if p.asleep[i] != 0 {
                    p.force[i] += p.frozen_force[i];
                    p.torque[i] += p.frozen_torque[i];
                }
                p.asleep[i] = 0;
                p.quiet[i] = 0;
                p.frozen_force[i] = V3::zeros();
                p.frozen_torque[i] = V3::zeros();
            }
            self.counters.woken += self.n_asleep as u64;
        }
        for f in self.state.wall_frozen.iter_mut() {
            *f = V3::zeros();
        }
        self.n_asleep = 0;
    }

    /// Sleep transitions after a force evaluation (see [`SleepParams`]).
    fn sleep_update(&mut self) {
        let Some(sp) = self.params.sleep else {
            return;
        };
        let p = &mut self.state.particles;
        p.ensure_sleep_arrays();
        let n = p.len();
        let v2 = sp.speed * sp.speed;
        let a2 = sp.accel * sp.accel;
        let mut changes: Vec<(usize, bool)> = Vec::new();
        for i in 0..n {
            let im = p.inv_mass[i];
            if im <= 0.0 || p.body[i] != NO_BODY {
                continue;
            }
            if p.asleep[i] != 0 {
                let f = p.force[i] + p.frozen_force[i];
                if over(f.norm_squared() * im * im, a2) {
                    changes.push((i, false));
                }
            } else {
                let r = p.radius[i];
                // a sphere under an external load is driven: it does not fall asleep
                let quiet = p.ext_force[i] == V3::zeros()
                    && p.ext_torque[i] == V3::zeros()
                    && p.vel[i].norm_squared() < v2
                    && p.omega[i].norm_squared() * r * r < v2
                    && p.force[i].norm_squared() * im * im <= a2;
                if quiet {
                    p.quiet[i] = p.quiet[i].saturating_add(1);
                    if p.quiet[i] >= sp.steps {
                        changes.push((i, true));
                    }
                } else {
                    p.quiet[i] = 0;
                }
            }
        }
        if changes.is_empty() {
            return;
        }
        self.ensure_incoming();
        for (i, sleep) in changes {
            self.set_asleep(i, sleep);
        }
    }

    /// Incoming-pair index of the neighbour list (for the sleep bookkeeping).
    fn ensure_incoming(&mut self) {
        if self.in_valid {
            return;
        }
        let nl = &self.state.neighbors;
        let n = self.state.particles.len();
        self.in_start.clear();
        self.in_start.resize(n + 1, 0);
        for &j in &nl.partner {
            self.in_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            self.in_start[i + 1] += self.in_start[i];
        }
        let mut cur: Vec<u32> = self.in_start[..n].to_vec();
        self.in_pairs.clear();
        self.in_pairs.resize(nl.partner.len(), (0, 0));
        for a in 0..n.min(nl.row_start.len().saturating_sub(1)) {
            for k in nl.row_start[a] as usize..nl.row_start[a + 1] as usize {
                let b = nl.partner[k] as usize;
                self.in_pairs[cur[b] as usize] = (a as u32, k as u32);
                cur[b] += 1;
            }
        }
        self.in_valid = true;
    }

    /// Put sphere `i` (local index) to sleep or wake it, freezing / unfreezing its
    /// contacts with sleeping partners and with walls at rest.
    fn set_asleep(&mut self, i: usize, sleep: bool) {
        let st = &mut self.state;
        let nw = st.walls.len();
        st.wall_frozen.resize(nw, V3::zeros());
        let dom = self.params.domain.as_ref().filter(|d| d.any_periodic());
        let lc = self.model.law_consts_dt(0.0);
        let p = &mut st.particles;
        let nl = &st.neighbors;
        if sleep {
            p.vel[i] = V3::zeros();
            p.omega[i] = V3::zeros();
            p.frozen_force[i] = V3::zeros();
            p.frozen_torque[i] = V3::zeros();
        } else {
            p.force[i] += p.frozen_force[i];
            p.torque[i] += p.frozen_torque[i];
            p.frozen_force[i] = V3::zeros();
            p.frozen_torque[i] = V3::zeros();
        }
        let sgn = if sleep { 1.0 } else { -1.0 };
        // pairs of i with sleeping partners: (row a, partner b, pair k)
        let mut pairs: Vec<(usize, usize, usize)> = Vec::new();
        if nl.valid && i + 1 < nl.row_start.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                pairs.push((i, nl.partner[k] as usize, k));
            }
            if self.in_valid && i + 1 < self.in_start.len() {
                for &(a, k) in
                    &self.in_pairs[self.in_start[i] as usize..self.in_start[i + 1] as usize]
                {
                    pairs.push((a as usize, i, k as usize));
                }
            }
        }
        for (a, b, k) in pairs {
            let o = if a == i { b } else { a };
            if p.asleep[o] == 0 {
                continue;
            }
            let mut h = nl.hist[k];
            if let Some((g, la, lb)) = pair_geom(p, a, b, dom, &mut h) {
                let pf = self.model.force_with(&g, &mut h, 0.0, &lc);
                let fa = pf.ft - g.normal * pf.fn_;
                let tq = g.normal.cross(&pf.ft);
                let mr = if M::ROLLING {
                    self.model
                        .rolling_moment(&g, pf.fn_, &V3::zeros(), &mut h, 0.0)
                } else {
                    V3::zeros()
                };
                // the frozen contact acts on the sleeper that stays (and, when i falls
                // asleep, on i)
                if sleep || o == a {
                    p.frozen_force[a] += fa * sgn;
                    p.frozen_torque[a] += (tq * la + mr) * sgn;
                }
                if sleep || o == b {
                    p.frozen_force[b] -= fa * sgn;
                    p.frozen_torque[b] += (tq * lb - mr) * sgn;
                }
            }
        }
        // wall contacts of i with walls at rest
        let w0 = nl.walls.partition_point(|wp| (wp.p as usize) < i);
        for wp in nl.walls[w0..].iter().take_while(|wp| wp.p as usize == i) {
            let w = &st.walls[wp.w as usize];
            if w.velocity != V3::zeros() {
                continue;
            }
            let mut h = wp.h;
            if let Some((g, li)) = wall_geom(p, i, w, &mut h) {
                let pf = self.model.force_with(&g, &mut h, 0.0, &lc);
                let f = pf.ft - g.normal * pf.fn_;
                if sleep {
                    let mr = if M::ROLLING {
                        self.model
                            .rolling_moment(&g, pf.fn_, &V3::zeros(), &mut h, 0.0)
                    } else {
                        V3::zeros()
                    };
                    p.frozen_force[i] += f;
                    p.frozen_torque[i] += g.normal.cross(&pf.ft) * li + mr;
                }
                st.wall_frozen[wp.w as usize] -= f * sgn;
            }
        }
        if sleep {
            p.asleep[i] = 1;
            p.quiet[i] = 0;
            self.n_asleep += 1;
            self.counters.slept += 1;
        } else {
            p.asleep[i] = 0;
            p.quiet[i] = 0;
            self.n_asleep -= 1;
            self.counters.woken += 1;
        }
    }

    /// Energy of the current state (J). Contact energy from [`ContactModel::elastic_energy`].
    pub fn energy(&self) -> Energy {
        let p = &self.state.particles;
        let g = self.params.gravity;
        let mut e = Energy::default();
        for i in 0..p.len() {
            if p.body[i] != NO_BODY || p.inv_mass[i] == 0.0 {
                continue;
            }
            e.translational += 0.5 * p.mass[i] * p.vel[i].norm_squared();
            if p.inv_inertia[i] > 0.0 {
                e.rotational += 0.5 * p.omega[i].norm_squared() / p.inv_inertia[i];
            }
            e.potential -= p.mass[i] * g.dot(&p.pos[i]);
        }
        for c in &self.state.clumps {
            if c.fixed {
                continue;
            }
            let ke = c.kinetic_energy();
            let kt = 0.5 * c.mass * c.vel.norm_squared();
            e.translational += kt;
            e.rotational += ke - kt;
            e.potential -= c.mass * g.dot(&c.pos);
        }
        for cf in self.visit_contacts() {
            e.elastic += cf.1;
        }
        e
    }

    /// All closed contacts with their current forces (sphere–sphere and sphere–wall).
    pub fn contact_forces(&self) -> Vec<ContactForce> {
        self.visit_contacts().into_iter().map(|c| c.0).collect()
    }

    fn visit_contacts(&self) -> Vec<(ContactForce, f64)> {
        let mut out = Vec::new();
        let st = &self.state;
        let p = &st.particles;
        let nl = &st.neighbors;
        if !nl.valid {
            return out;
        }
        let dom = self.params.domain.as_ref().filter(|d| d.any_periodic());
        for i in 0..p.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                let j = nl.partner[k] as usize;
                let mut h = nl.hist[k];
                if let Some((g, li, _)) = pair_geom(p, i, j, dom, &mut h) {
                    let pf = self.model.force(&g, &mut h, 0.0);
                    let en = self.model.elastic_energy(&g, &h);
                    let f = -g.normal * pf.fn_ + pf.ft;
                    out.push((
                        ContactForce {
                            i: p.gid[i],
                            j: Some(p.gid[j]),
                            wall: None,
                            point: p.pos[i] + g.normal * li,
                            normal: g.normal,
                            overlap: g.overlap,
                            force: f,
                        },
                        en,
                    ));
                }
            }
        }
        for wp in &nl.walls {
            let i = wp.p as usize;
            let mut h = wp.h;
            if let Some((g, li)) = wall_geom(p, i, &st.walls[wp.w as usize], &mut h) {
                let pf = self.model.force(&g, &mut h, 0.0);
                let en = self.model.elastic_energy(&g, &h);
                out.push((
                    ContactForce {
                        i: p.gid[i],
                        j: None,
                        wall: Some(wp.w),
                        point: p.pos[i] + g.normal * li,
                        normal: g.normal,
                        overlap: g.overlap,
                        force: -g.normal * pf.fn_ + pf.ft,
                    },
                    en,
                ));
            }
        }
        out
    }
}

struct Ctx<'a, M: ContactModel> {
    model: &'a M,
    dt: f64,
    p: &'a Particles,
    /// packed positions and radii ([`Xr`])
    xr: &'a [Xr],
    row_start: &'a [u32],
    partner: &'a [u32],
    /// row of every pair
    row_of: &'a [u32],
    walls: &'a [Wall],
    domain: Option<&'a Domain>,
    gravity: V3,
    ext_force: bool,
    ext_torque: bool,
    /// sleep flags when some sphere is asleep
    asleep: Option<&'a [u8]>,
    /// near-list mode (only with neither periodic axes nor sleepers)
    near: NearMode,
    /// [`Params::split_kernel`]
    split: bool,
    /// `force`/`torque` of the own rows already hold gravity and the loads
    /// ([`Params::init_in_kick`])
    pre: bool,
}

#[allow(clippy::too_many_arguments)]
fn run_chunks<M: ContactModel>(
    ctx: &Ctx<'_, M>,
    chunks: &[Chunk],
    hist: &mut [M::History],
    whist: &mut [WallPair<M::History>],
    bufs: &mut [ForceBuf],
    force: &mut [V3],
    torque: &mut [V3],
    touch: &mut [u8],
) {
    if chunks.len() == 1 {
        let t0 = Instant::now();
        process_chunk(
            ctx,
            &chunks[0],
            hist,
            whist,
            &mut bufs[0],
            force,
            torque,
            touch,
        );
        bufs[0].busy = t0.elapsed();
        return;
    }
    let mid = chunks.len() / 2;
    let split_p = (ctx.row_start[chunks[mid].row0] - ctx.row_start[chunks[0].row0]) as usize;
    let split_w = chunks[mid].w0 - chunks[0].w0;
    let split_r = chunks[mid].row0 - chunks[0].row0;
    let (ha, hb) = hist.split_at_mut(split_p);
    let (ka, kb) = touch.split_at_mut(split_p);
    let (wa, wb) = whist.split_at_mut(split_w);
    let (ba, bb) = bufs.split_at_mut(mid);
    let (ca, cb) = chunks.split_at(mid);
    let (fa, fb) = force.split_at_mut(split_r);
    let (ta, tb) = torque.split_at_mut(split_r);
    rayon::join(
        || run_chunks(ctx, ca, ha, wa, ba, fa, ta, ka),
        || run_chunks(ctx, cb, hb, wb, bb, fb, tb, kb),
    );
}

/// Geometry of pair (i, j); `None` when not overlapping (history is then reset).
#[inline(always)]
fn pair_geom<H: History>(
    p: &Particles,
    i: usize,
    j: usize,
    dom: Option<&Domain>,
    h: &mut H,
) -> Option<(PairGeom, f64, f64)> {
    let pi = PairSide {
        x: p.pos[i],
        v: p.vel[i],
        w: p.omega[i],
        r: p.radius[i],
        m: p.mass[i],
    };
    contact_sphere_sphere(&pi, p, j, dom, h)
}

/// Quantities of sphere i hoisted out of the row loop.
#[derive(Clone, Copy)]
struct PairSide {
    x: V3,
    v: V3,
    w: V3,
    r: f64,
    m: f64,
}

#[inline(always)]
fn contact_sphere_sphere<H: History>(
    si: &PairSide,
    p: &Particles,
    j: usize,
    dom: Option<&Domain>,
    h: &mut H,
) -> Option<(PairGeom, f64, f64)> {
    let mut d = p.pos[j] - si.x;
    if let Some(dm) = dom {
        dm.min_image(&mut d);
    }
    let rj = p.radius[j];
    let rs = si.r + rj;
    let d2 = d.norm_squared();
    if d2 >= rs * rs {
        if *h != H::default() {
            *h = H::default();
        }
        return None;
    }
    let dist = d2.sqrt();
    let mj = p.mass[j];
    let ms = si.m + mj;
    // one division for 1/dist, R* = R_i R_j/(R_i+R_j) and m* = m_i m_j/(m_i+m_j)
    let q = 1.0 / (dist * rs * ms);
    let inv = q * rs * ms;
    let qd = q * dist;
    let n = d * inv;
    let ov = rs - dist;
    let li = si.r - 0.5 * ov;
    let lj = rj - 0.5 * ov;
    let vrel = p.vel[j] - si.v - (si.w * li + p.omega[j] * lj).cross(&n);
    let vn = vrel.dot(&n);
    let vt = vrel - n * vn;
    h.project(&n);
    Some((
        PairGeom {
            normal: n,
            overlap: ov,
            r_eff: si.r * rj * ms * qd,
            m_eff: si.m * mj * rs * qd,
            length: rs,
            vn,
            vt,
        },
        li,
        lj,
    ))
}

/// Geometry of sphere i against a wall; `None` when not overlapping.
#[inline(always)]
fn wall_geom<H: History>(p: &Particles, i: usize, w: &Wall, h: &mut H) -> Option<(PairGeom, f64)> {
    wall_geom_at(p, i, &p.pos[i], w, h)
}

/// [`wall_geom`] with the sphere's position `x` given (the force kernel reads it from the
/// packed records).
#[inline(always)]
fn wall_geom_at<H: History>(
    p: &Particles,
    i: usize,
    x: &V3,
    w: &Wall,
    h: &mut H,
) -> Option<(PairGeom, f64)> {
    let ri = p.radius[i];
    let dist = w.distance(x);
    if dist >= ri {
        if *h != H::default() {
            *h = H::default();
        }
        return None;
    }
    let n = -w.normal;
    let ov = ri - dist;
    let li = ri - ov;
    let vrel = w.velocity - p.vel[i] - (p.omega[i] * li).cross(&n);
    let vn = vrel.dot(&n);
    let vt = vrel - n * vn;
    h.project(&n);
    Some((
        PairGeom {
            normal: n,
            overlap: ov,
            r_eff: ri,
            m_eff: p.mass[i],
            length: 2.0 * ri,
            vn,
            vt,
        },
        li,
    ))
}

/// Sphere–plane kernel: force and torque on sphere i from wall `w`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contact_sphere_plane<M: ContactModel>(
    m: &M,
    p: &Particles,
    i: usize,
    x: &V3,
    w: &Wall,
    h: &mut M::History,
    dt: f64,
    lc: &LawConsts,
) -> Option<(V3, V3)> {
    let (g, li) = wall_geom_at(p, i, x, w, h)?;
    let PairForce { fn_, ft } = m.force_with(&g, h, dt, lc);
    let f = ft - g.normal * fn_;
    let mut t = g.normal.cross(&ft) * li;
    if M::ROLLING {
        t += m.rolling_moment(&g, fn_, &p.omega[i], h, dt);
    }
    Some((f, t))
}

#[allow(clippy::too_many_arguments)]
fn process_chunk<M: ContactModel>(
    ctx: &Ctx<'_, M>,
    c: &Chunk,
    hist: &mut [M::History],
    whist: &mut [WallPair<M::History>],
    buf: &mut ForceBuf,
    fo: &mut [V3],
    to: &mut [V3],
    touch: &mut [u8],
) {
    let p = ctx.p;
    let (r0c, r1c) = (c.row0, c.row1);
    // own rows start from gravity and the external loads
    let g = ctx.gravity;
    let rows = r0c..r1c;
    if ctx.pre {
        // written by the kick
    } else if ctx.ext_force {
        for (((bf, ef), m), b) in fo
            .iter_mut()
            .zip(&p.ext_force[rows.clone()])
            .zip(&p.mass[rows.clone()])
            .zip(&p.body[rows.clone()])
        {
            *bf = if *b == NO_BODY { *ef + g * *m } else { *ef };
        }
    } else {
        for ((bf, m), b) in fo
            .iter_mut()
            .zip(&p.mass[rows.clone()])
            .zip(&p.body[rows.clone()])
        {
            *bf = if *b == NO_BODY { g * *m } else { V3::zeros() };
        }
    }
    if ctx.pre {
        // written by the kick
    } else if ctx.ext_torque {
        to.copy_from_slice(&p.ext_torque[rows]);
    } else {
        to.iter_mut().for_each(|v| *v = V3::zeros());
    }
    buf.spill.clear();
    buf.wall.iter_mut().for_each(|v| *v = V3::zeros());
    let base = ctx.row_start[c.row0] as usize;
    let npairs = ctx.row_start[c.row1] as usize - base;
    // Per block of pairs (the block's particles stay in L1/L2): pass 1 tests the overlaps
    // and compacts the closed contacts branch-free (the outcome is unpredictable); pass 2
    // evaluates the closed contacts two at a time in lane arithmetic.
    const BLOCK: usize = LIST / 2;
    buf.list.resize(LIST, 0);
    buf.sbuf.resize(LIST, (0, V3::zeros(), V3::zeros()));
    buf.nbuf.resize(LIST, 0);
    buf.geo.resize(GROUP, Geom2::default());
    let ForceBuf {
        wall,
        list,
        spill,
        sbuf,
        near,
        nbuf,
        geo,
        ..
    } = buf;
    let mut contacts = 0usize;
    let lc = ctx.model.law_consts_dt(ctx.dt);
    let hist = &mut hist[..npairs];
    let touch = &mut touch[..npairs];
    let rows = &ctx.row_of[base..base + npairs];
    let part = &ctx.partner[base..base + npairs];
    let (Ok(list), Ok(sbuf), Ok(nbuf), Ok(geo)) = (
        <&mut [u32; LIST]>::try_from(&mut list[..]),
        <&mut [Spill; LIST]>::try_from(&mut sbuf[..]),
        <&mut [u32; LIST]>::try_from(&mut nbuf[..]),
        <&mut [Geom2; GROUP]>::try_from(&mut geo[..]),
    ) else {
        return; // cannot happen: all were sized to LIST above
    };
    let lanes = ctx.domain.is_none() && ctx.asleep.is_none();
    if lanes && ctx.near == NearMode::Use {
        // only the near pairs (same closed contacts in the same order as a full pass)
        let mut a = 0usize;
        while a < near.len() {
            let b = (a + BLOCK).min(near.len());
            let m = overlap_near(ctx.xr, rows, part, &near[a..b], touch, hist, list);
            closed_any::<M, false>(
                ctx,
                c,
                base,
                &list[..m],
                hist,
                fo,
                to,
                spill,
                sbuf,
                geo,
                &lc,
            );
            contacts += m;
            a = b;
        }
    } else if let (true, NearMode::Build(margin)) = (lanes, ctx.near) {
        near.clear();
        let mut a = 0usize;
        while a < npairs {
            let b = (a + BLOCK).min(npairs);
            let (m, q) = overlap_build(ctx.xr, rows, part, a, b, touch, hist, list, nbuf, margin);
            near.extend_from_slice(&nbuf[..q.min(LIST)]);
            closed_any::<M, false>(
                ctx,
                c,
                base,
                &list[..m],
                hist,
                fo,
                to,
                spill,
                sbuf,
                geo,
                &lc,
            );
            contacts += m;
            a = b;
        }
    }
    let mut a = if lanes && ctx.near != NearMode::Off {
        npairs // done above
    } else {
        0
    };
    while a < npairs {
        let b = (a + BLOCK).min(npairs);
        let m = match (ctx.domain.is_some(), ctx.asleep.is_some()) {
            (false, false) => overlap_lanes(ctx.xr, rows, part, a, b, touch, hist, list),
            (true, false) => {
                overlap_pass::<M, true, false>(ctx, rows, part, a, b, touch, hist, list)
            }
            (false, true) => {
                overlap_pass::<M, false, true>(ctx, rows, part, a, b, touch, hist, list)
            }
            (true, true) => overlap_pass::<M, true, true>(ctx, rows, part, a, b, touch, hist, list),
        };
        if ctx.domain.is_some() {
            closed_any::<M, true>(
                ctx,
                c,
                base,
                &list[..m],
                hist,
                fo,
                to,
                spill,
                sbuf,
                geo,
                &lc,
            );
        } else {
            closed_any::<M, false>(
                ctx,
                c,
                base,
                &list[..m],
                hist,
                fo,
                to,
                spill,
                sbuf,
                geo,
                &lc,
            );
        }
        contacts += m;
        a = b;
    }
    for wp in whist.iter_mut() {
        let i = wp.p as usize;
        let w = &ctx.walls[wp.w as usize];
        if let Some(sl) = ctx.asleep
            && sl.get(i).is_some_and(|&v| v != 0)
            && w.velocity == V3::zeros()
        {
            continue; // a sleeper on a wall at rest: frozen
        }
        // the position from the packed records (the stepper may have advanced only those)
        let x = ctx
            .xr
            .get(i)
            .map_or(ctx.p.pos[i], |r| V3::new(r.0[0], r.0[1], r.0[2]));
        if let Some((fc, tc)) = contact_sphere_plane(
            ctx.model,
            ctx.p,
            i,
            &x,
            &ctx.walls[wp.w as usize],
            &mut wp.h,
            ctx.dt,
            &lc,
        ) {
            // wall pairs of a chunk belong to its own rows (see `make_chunks`)
            fo[i - r0c] += fc;
            to[i - r0c] += tc;
            wall[wp.w as usize] -= fc;
        }
    }
    buf.contacts = contacts;
}

/// Overlap test of the chunk's pairs `[a, b)` (indices within the chunk; `rows`/`part` give
/// every pair's spheres): closed contacts (pair index within the chunk) go to `list`
/// (compacted branch-free); `touch` (one byte per pair) records which pairs are closed, so
/// that an open pair reads its history only in the step it opens (to reset it). Returns
/// the number of closed contacts. General version (periodic boxes, sleeping spheres).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn overlap_pass<M: ContactModel, const PER: bool, const SLEEP: bool>(
    ctx: &Ctx<'_, M>,
    rows: &[u32],
    part: &[u32],
    a: usize,
    b: usize,
    touch: &mut [u8],
    hist: &mut [M::History],
    list: &mut [u32],
) -> usize {
    let xr = ctx.xr;
    let n = xr.len();
    let nb = b - a;
    let (rows, part, touch) = (&rows[a..b], &part[a..b], &mut touch[a..b]);
    let list = &mut list[..nb];
    let sl = ctx.asleep.unwrap_or(&[]);
    let mut m = 0usize;
    for (k, ((&i, &j), t)) in rows.iter().zip(part).zip(touch.iter_mut()).enumerate() {
        let (i, j) = ((i as usize).min(n - 1), (j as usize).min(n - 1));
        if SLEEP && sl.get(i).is_some_and(|&v| v != 0) && sl.get(j).is_some_and(|&v| v != 0) {
            continue; // two sleepers: the contact is frozen (history and touch kept)
        }
        let (pi, pj) = (&xr[i].0, &xr[j].0);
        let mut d = V3::new(pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]);
        if PER && let Some(dm) = ctx.domain {
            dm.min_image(&mut d);
        }
        let rs = pi[3] + pj[3];
        let closed = d.norm_squared() < rs * rs;
        let kl = a + k;
        let was = *t != 0;
        *t = closed as u8;
        list[m.min(nb - 1)] = kl as u32;
        m += closed as usize;
        if was & !closed {
            // the pair opened since the last evaluation: its history is reset
            reset_history(hist, kl);
        }
    }
    m
}

/// Capacity of a block's closed-contact list (a power of two ≥ the block's pairs + 1, so
/// that the branch-free compaction indexes it with a mask instead of a bounds check).
const LIST: usize = 1024;

/// [`overlap_pass`] without periodic axes and sleeping spheres, two pairs at a time in lane
/// arithmetic (one `subpd`/`mulpd` per coordinate serves both pairs).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn overlap_lanes<H: History>(
    xr: &[Xr],
    rows: &[u32],
    part: &[u32],
    a: usize,
    b: usize,
    touch: &mut [u8],
    hist: &mut [H],
    list: &mut [u32; LIST],
) -> usize {
    let nb = b - a;
    let (rows, part, touch) = (&rows[a..b], &part[a..b], &mut touch[a..b]);
    let (rows, part, touch) = (&rows[..nb], &part[..nb], &mut touch[..nb]);
    let Some(n1) = xr.len().checked_sub(1) else {
        return 0;
    };
    // closed contacts are compacted from the front of `list`, pairs that opened since the
    // last evaluation from its back (their histories are reset after the loop; no call in
    // the loop)
    let mut m = 0usize;
    let mut ob = LIST - 1;
    for k in 0..nb {
        let (pi, pj) = (
            &xr[(rows[k] as usize).min(n1)].0,
            &xr[(part[k] as usize).min(n1)].0,
        );
        let (dx, dy, dz) = (pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]);
        let rs = pi[3] + pj[3];
        let closed = (dx * dx + dy * dy + dz * dz < rs * rs) as u8;
        let was = touch[k];
        touch[k] = closed;
        let kk = (a + k) as u32;
        list[m & (LIST - 1)] = kk;
        m += closed as usize;
        if was > closed {
            // rare (a few pairs per step): a well-predicted branch, no call
            list[ob & (LIST - 1)] = kk;
            ob -= 1;
        }
    }
    for &k in &list[(ob + 1).min(LIST)..] {
        reset_history(hist, k as usize);
    }
    m
}

/// [`overlap_lanes`] that also writes the near list of the block to `nbuf`: the pairs
/// closer than `R_i + R_j + margin` and those closed at the last evaluation (whose opening
/// must be seen). Returns (closed contacts, near pairs).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn overlap_build<H: History>(
    xr: &[Xr],
    rows: &[u32],
    part: &[u32],
    a: usize,
    b: usize,
    touch: &mut [u8],
    hist: &mut [H],
    list: &mut [u32; LIST],
    nbuf: &mut [u32; LIST],
    margin: f64,
) -> (usize, usize) {
    let nb = b - a;
    let (rows, part, touch) = (&rows[a..b], &part[a..b], &mut touch[a..b]);
    let (rows, part, touch) = (&rows[..nb], &part[..nb], &mut touch[..nb]);
    let Some(n1) = xr.len().checked_sub(1) else {
        return (0, 0);
    };
    let mut m = 0usize;
    let mut q = 0usize;
    let mut ob = LIST - 1;
    for k in 0..nb {
        let (pi, pj) = (
            &xr[(rows[k] as usize).min(n1)].0,
            &xr[(part[k] as usize).min(n1)].0,
        );
        let (dx, dy, dz) = (pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]);
        let rs = pi[3] + pj[3];
        let d2 = dx * dx + dy * dy + dz * dz;
        let closed = (d2 < rs * rs) as u8;
        let cut = rs + margin;
        let was = touch[k];
        let nearp = (d2 < cut * cut) as u8 | was;
        touch[k] = closed;
        let kk = (a + k) as u32;
        list[m & (LIST - 1)] = kk;
        m += closed as usize;
        nbuf[q & (LIST - 1)] = kk;
        q += nearp as usize;
        if was > closed {
            list[ob & (LIST - 1)] = kk;
            ob -= 1;
        }
    }
    for &k in &list[(ob + 1).min(LIST)..] {
        reset_history(hist, k as usize);
    }
    (m, q)
}

/// [`overlap_lanes`] over the pairs of the near list `near` (pair indices within the chunk,
/// ascending) instead of a range of pairs.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn overlap_near<H: History>(
    xr: &[Xr],
    rows: &[u32],
    part: &[u32],
    near: &[u32],
    touch: &mut [u8],
    hist: &mut [H],
    list: &mut [u32; LIST],
) -> usize {
    let np = rows.len().min(part.len()).min(touch.len());
    let (rows, part, touch) = (&rows[..np], &part[..np], &mut touch[..np]);
    let (Some(n1), Some(np1)) = (xr.len().checked_sub(1), np.checked_sub(1)) else {
        return 0;
    };
    let mut m = 0usize;
    let mut ob = LIST - 1;
    for &kk in near {
        let k = (kk as usize).min(np1);
        let (pi, pj) = (
            &xr[(rows[k] as usize).min(n1)].0,
            &xr[(part[k] as usize).min(n1)].0,
        );
        let (dx, dy, dz) = (pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]);
        let rs = pi[3] + pj[3];
        let closed = (dx * dx + dy * dy + dz * dz < rs * rs) as u8;
        let was = touch[k];
        touch[k] = closed;
        list[m & (LIST - 1)] = kk;
        m += closed as usize;
        if was > closed {
            list[ob & (LIST - 1)] = kk;
            ob -= 1;
        }
    }
    for &k in &list[(ob + 1).min(LIST)..] {
        reset_history(hist, k as usize);
    }
    m
}

#[cold]
#[inline(never)]
fn reset_history<H: History>(hist: &mut [H], k: usize) {
    if let Some(h) = hist.get_mut(k) {
        *h = H::default();
    }
}

/// A contribution of a chunk's contact to a sphere of another chunk: (sphere, F, T).
type Spill = (u32, V3, V3);

/// Closed contacts of one block, two at a time in lane arithmetic ([`crate::contact::lanes`]):
/// geometry, contact law ([`ContactModel::force2`]) and scatter to the chunk's own rows
/// (other spheres go to the spill list, collected in `sbuf` without a call in the loop).
/// An odd last contact is paired with itself and the copy discarded.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn closed_any<M: ContactModel, const PER: bool>(
    ctx: &Ctx<'_, M>,
    c: &Chunk,
    base: usize,
    list: &[u32],
    hist: &mut [M::History],
    fo: &mut [V3],
    to: &mut [V3],
    spill: &mut Vec<Spill>,
    sbuf: &mut [Spill; LIST],
    geo: &mut [Geom2; GROUP],
    lc: &LawConsts,
) {
    if ctx.split {
        closed_pass::<M, PER, true>(ctx, c, base, list, hist, fo, to, spill, sbuf, geo, lc)
    } else {
        closed_pass::<M, PER, false>(ctx, c, base, list, hist, fo, to, spill, sbuf, geo, lc)
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn closed_pass<M: ContactModel, const PER: bool, const SPLIT: bool>(
    ctx: &Ctx<'_, M>,
    c: &Chunk,
    base: usize,
    list: &[u32],
    hist: &mut [M::History],
    fo: &mut [V3],
    to: &mut [V3],
    spill: &mut Vec<Spill>,
    sbuf: &mut [Spill; LIST],
    geo: &mut [Geom2; GROUP],
    lc: &LawConsts,
) {
    let nr = c.row1 - c.row0;
    let np = hist.len();
    // the law and its constants as locals: the compiler then keeps them in registers
    // instead of reloading them through `ctx` after every store of the loop
    let model = ctx.model.clone();
    let lc = *lc;
    let mut k = Kern {
        model: &model,
        ctx,
        r0c: c.row0,
        part: &ctx.partner[base..base + np],
        rows: &ctx.row_of[base..base + np],
        hist,
        fo: &mut fo[..nr],
        to: &mut to[..nr],
        sbuf,
        s: 0,
        lc: &lc,
    };
    // loop fission in groups: the geometry of GROUP contact pairs (independent chains of
    // loads, square roots and divisions), then their laws and scatter; a fused loop body is
    // longer than the reorder window, so one pair's dependency chain could not overlap the
    // next one's
    let pairs = list.chunks_exact(2);
    let rem = pairs.remainder();
    let full = if SPLIT {
        pairs.len() / GROUP * GROUP
    } else {
        0
    };
    let mut it = pairs;
    for _ in 0..full / GROUP {
        let mut ok = 0u32;
        for (gslot, kp) in geo.iter_mut().zip(it.by_ref().take(GROUP)) {
            if let Some(g) = k.geom::<PER>(kp[0] as usize, kp[1] as usize) {
                *gslot = g;
                ok += 1;
            }
        }
        if ok as usize != GROUP {
            continue; // cannot happen
        }
        for g in geo.iter() {
            k.law::<true>(g);
        }
    }
    for kp in it {
        k.pair::<PER, true>(kp[0] as usize, kp[1] as usize);
    }
    if let [k0] = rem {
        k.pair::<PER, false>(*k0 as usize, *k0 as usize);
    }
    let s = k.s.min(LIST);
    spill.extend_from_slice(&k.sbuf[..s]);
}

/// Geometry of two contacts (see [`Kern::geom`]).
#[derive(Debug, Clone, Copy, Default)]
struct Geom2 {
    g: PairGeom2,
    li: F2,
    lj: F2,
    /// spheres (i0, j0, i1, j1)
    ij: [u32; 4],
    /// pair indices within the chunk
    k: [u32; 2],
}

/// Contact pairs whose geometry [`closed_pass`] computes before their laws.
const GROUP: usize = 16;

/// State of [`closed_pass`] over one block.
struct Kern<'a, 'c, M: ContactModel> {
    ctx: &'a Ctx<'c, M>,
    r0c: usize,
    part: &'a [u32],
    rows: &'a [u32],
    hist: &'a mut [M::History],
    fo: &'a mut [V3],
    to: &'a mut [V3],
    sbuf: &'a mut [Spill; LIST],
    s: usize,
    lc: &'a LawConsts,
    model: &'a M,
}

impl<M: ContactModel> Kern<'_, '_, M> {
    /// Contacts `k0` and `k1` (pair indices within the chunk); with `TWO = false` only
    /// lane 0 is kept.
    #[inline(always)]
    fn pair<const PER: bool, const TWO: bool>(&mut self, k0: usize, k1: usize) {
        if let Some(g) = self.geom::<PER>(k0, k1) {
            self.law::<TWO>(&g);
        }
    }

    /// Geometry of contacts `k0` and `k1` (pair indices within the chunk).
    #[inline(always)]
    fn geom<const PER: bool>(&self, k0: usize, k1: usize) -> Option<Geom2> {
        let ctx = self.ctx;
        let p = ctx.p;
        let xr = ctx.xr;
        let n = xr.len();
        let (vel, om, mass) = (&p.vel[..n], &p.omega[..n], &p.mass[..n]);
        let np = self.hist.len();
        if k0 >= np || k1 >= np {
            return None; // cannot happen
        }
        let (i0, i1) = (self.rows[k0] as usize, self.rows[k1] as usize);
        let (j0, j1) = (self.part[k0] as usize, self.part[k1] as usize);
        if i0 >= n || j0 >= n || i1 >= n || j1 >= n {
            return None; // cannot happen; lets the compiler drop the bounds checks
        }
        let (a0, b0, a1, b1) = (&xr[i0].0, &xr[j0].0, &xr[i1].0, &xr[j1].0);
        let mut d0 = V3::new(b0[0] - a0[0], b0[1] - a0[1], b0[2] - a0[2]);
        let mut d1 = V3::new(b1[0] - a1[0], b1[1] - a1[1], b1[2] - a1[2]);
        if PER && let Some(dm) = ctx.domain {
            dm.min_image(&mut d0);
            dm.min_image(&mut d1);
        }
        let d = V2::from_pair(&d0, &d1);
        let ri = F2::new(a0[3], a1[3]);
        let rj = F2::new(b0[3], b1[3]);
        let mi = F2::new(mass[i0], mass[i1]);
        let mj = F2::new(mass[j0], mass[j1]);
        let rs = ri + rj;
        let dist = d.norm_squared().sqrt();
        let ms = mi + mj;
        // one division for 1/dist, R* and m*
        let q = F2::splat(1.0) / (dist * rs * ms);
        let qd = q * dist;
        let nrm = d.scale(q * rs * ms);
        let ov = rs - dist;
        let li = ri - ov * 0.5;
        let lj = rj - ov * 0.5;
        let wi = V2::from_pair(&om[i0], &om[i1]);
        let wj = V2::from_pair(&om[j0], &om[j1]);
        let vi = V2::from_pair(&vel[i0], &vel[i1]);
        let vj = V2::from_pair(&vel[j0], &vel[j1]);
        let vrel = vj - vi - (wi.scale(li) + wj.scale(lj)).cross(&nrm);
        let vn = vrel.dot(&nrm);
        let vt = vrel - nrm.scale(vn);
        Some(Geom2 {
            g: PairGeom2 {
                normal: nrm,
                overlap: ov,
                r_eff: ri * rj * ms * qd,
                m_eff: mi * mj * rs * qd,
                length: rs,
                vn,
                vt,
            },
            li,
            lj,
            ij: [i0 as u32, j0 as u32, i1 as u32, j1 as u32],
            k: [k0 as u32, k1 as u32],
        })
    }

    /// Law and scatter of two contacts of known geometry; with `TWO = false` only lane 0 is
    /// kept.
    #[inline(always)]
    fn law<const TWO: bool>(&mut self, ge: &Geom2) {
        let ctx = self.ctx;
        let om = &ctx.p.omega;
        let g = &ge.g;
        let (li, lj) = (ge.li, ge.lj);
        let (k0, k1) = (ge.k[0] as usize, ge.k[1] as usize);
        let (i0, j0, i1, j1) = (
            ge.ij[0] as usize,
            ge.ij[1] as usize,
            ge.ij[2] as usize,
            ge.ij[3] as usize,
        );
        let np = self.hist.len();
        if k0 >= np || k1 >= np {
            return; // cannot happen
        }
        let nrm = g.normal;
        let dt = ctx.dt;
        let mut hh = [self.hist[k0], self.hist[k1]];
        let pf = self.model.force2(g, &mut hh, dt, self.lc);
        let fc = pf.ft - nrm.scale(pf.fn_);
        let tq = nrm.cross(&pf.ft);
        let mut ti = tq.scale(li);
        let mut tj = tq.scale(lj);
        if M::ROLLING {
            let ij = [(i0, j0), (i1, j1)];
            let mut mr = [V3::zeros(); 2];
            for (l, (hl, &(i, j))) in hh.iter_mut().zip(&ij).enumerate() {
                let (Some(wi), Some(wj)) = (om.get(i), om.get(j)) else {
                    continue; // cannot happen
                };
                let wr = wi - wj;
                mr[l] = ctx
                    .model
                    .rolling_moment(&g.lane(l), pf.fn_.lane(l), &wr, hl, dt);
            }
            let m2 = V2::from_pair(&mr[0], &mr[1]);
            ti += m2;
            tj -= m2;
        }
        self.hist[k0] = hh[0];
        self.scatter(0, i0, j0, &fc, &ti, &tj);
        if TWO {
            self.hist[k1] = hh[1];
            self.scatter(1, i1, j1, &fc, &ti, &tj);
        }
    }

    /// Adds lane `l` of a contact's force and torques to spheres i and j.
    #[inline(always)]
    fn scatter(&mut self, l: usize, i: usize, j: usize, fc: &V2, ti: &V2, tj: &V2) {
        let nr = self.fo.len().min(self.to.len());
        let f = fc.lane(l);
        let il = i.wrapping_sub(self.r0c);
        if il < nr {
            self.fo[il] += f;
            self.to[il] += ti.lane(l);
        }
        let jl = j.wrapping_sub(self.r0c);
        if jl < nr {
            self.fo[jl] -= f;
            self.to[jl] += tj.lane(l);
        } else {
            self.sbuf[self.s & (LIST - 1)] = (j as u32, -f, tj.lane(l));
            self.s += 1;
        }
    }
}

/// [`Simulation::critical_mass`] of member `m` (radius `r`) of clump `c`.
fn clump_point_mass(c: &Clump, m: usize, rad: f64) -> f64 {
    use nalgebra::{Matrix3, SymmetricEigen};
    let ji = Matrix3::from_diagonal(&V3::new(
        1.0 / c.inertia.x,
        1.0 / c.inertia.y,
        1.0 / c.inertia.z,
    ));
    let mob = |q: &V3| {
        let qx = q.cross_matrix();
        Matrix3::identity() / c.mass + qx.transpose() * ji * qx
    };
    let lmax = |k: Matrix3<f64>| SymmetricEigen::new(k).eigenvalues.max();
    let r = c.offsets[m];
    let m_n = 1.0 / lmax(mob(&r));
    const N: usize = 400;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let jd = V3::new(1.0 / c.inertia.x, 1.0 / c.inertia.y, 1.0 / c.inertia.z);
    let mut lt = 0.0f64;
    for s in 0..N {
        let z = 1.0 - (2 * s + 1) as f64 / N as f64;
        let rho = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * s as f64;
        let n = V3::new(rho * phi.cos(), rho * phi.sin(), z);
        // Largest eigenvalue of the tangent-plane block of the mobility at the contact
        // point q: in an orthonormal tangent basis (t1, t2) the 2 × 2 block is
        // K_ab = t_a·t_b / M + (q × t_a)ᵀ J⁻¹ (q × t_b), whose larger eigenvalue is
        // (k11 + k22)/2 + hypot((k11 − k22)/2, k12) (a 3 × 3 eigen-solve per direction cost
        // 0.2 ms per member: 17 s for the 86 181-ball seed-002 specimen).
        let q = r + n * rad;
        let e = if n.x.abs() < 0.6 { V3::x() } else { V3::y() };
        let t1 = n.cross(&e).normalize();
        let t2 = n.cross(&t1);
        let (u1, u2) = (q.cross(&t1), q.cross(&t2));
        let k11 = 1.0 / c.mass + u1.component_mul(&jd).dot(&u1);
        let k22 = 1.0 / c.mass + u2.component_mul(&jd).dot(&u2);
        let k12 = u1.component_mul(&jd).dot(&u2);
        let l = 0.5 * (k11 + k22) + (0.5 * (k11 - k22)).hypot(k12);
        lt = lt.max(l);
    }
    m_n.min(3.5 / lt)
}

/// Sets the flag when dropped ([`Params::spin_wait`]).
struct SetOnDrop<'a>(&'a std::sync::atomic::AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, std::sync::atomic::Ordering::Release);
    }
}

/// Damping parameters: local `0 ≤ α ≤ 1`, viscous `c ≥ 0` (1/s), both finite.
fn check_damping(local: f64, viscous: f64) -> Result<(), DemError> {
    if !(0.0..=1.0).contains(&local) {
        return Err(DemError::InvalidParameter {
            name: "local_damping",
            value: local,
            expected: "a PFC local damping coefficient 0 <= alpha <= 1",
        });
    }
    if !(viscous.is_finite() && viscous >= 0.0) {
        return Err(DemError::InvalidParameter {
            name: "viscous_damping",
            value: viscous,
            expected: "a finite viscous damping coefficient >= 0 (1/s)",
        });
    }
    Ok(())
}

/// `sign(x)`, 0 for x = 0 (PFC local damping).
#[inline(always)]
fn sign0(x: f64) -> f64 {
    x.signum() * (x != 0.0) as i32 as f64
}

/// `x > lim` or NaN (without a branch).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn over(x: f64, lim: f64) -> bool {
    !(x <= lim) // one comparison: true for NaN too
}

/// Constants of one kick pass.
struct KickParams<'a> {
    h: f64,
    dt: f64,
    drift: bool,
    cv: f64,
    al: f64,
    vmax2: f64,
    jump2: f64,
    /// drift `xr` only (positions read from it, `x` untouched); only with the fast path (no
    /// damping, no sleepers), which the stepper guarantees
    lazy: bool,
    /// `Some(gravity)`: leave the next force evaluation's starting values in `f`/`t`
    /// (fast lazy path only; [`Params::init_in_kick`])
    init: Option<V3>,
    /// squared velocity change within the kick above which a sphere keeps its force for
    /// the blow-up check (half the guard's limit over a whole step)
    keep2: f64,
    /// force scratch whose spill lists are still to be added (each range adds the entries
    /// of its own spheres, chunk by chunk in order); empty when none are pending
    spills: &'a [ForceBuf],
}

/// Equal-length slices of the particle arrays one kick pass works on.
struct KickSlices<'a> {
    v: &'a mut [V3],
    w: &'a mut [V3],
    x: &'a mut [V3],
    /// packed positions and radii, written with the drift
    xr: &'a mut [Xr],
    r: &'a [f64],
    f: &'a mut [V3],
    t: &'a mut [V3],
    im: &'a [f64],
    ii: &'a [f64],
    /// masses and external loads, read only with [`KickParams::init`]
    m: &'a [f64],
    ef: Option<&'a [V3]>,
    et: Option<&'a [V3]>,
    asleep: Option<&'a [u8]>,
}

impl<'a> KickSlices<'a> {
    fn split(self, at: usize) -> (KickSlices<'a>, KickSlices<'a>) {
        let (v0, v1) = self.v.split_at_mut(at);
        let (w0, w1) = self.w.split_at_mut(at);
        let (x0, x1) = self.x.split_at_mut(at);
        let (p0, p1) = self.xr.split_at_mut(at);
        let (r0, r1) = self.r.split_at(at);
        let (f0, f1) = self.f.split_at_mut(at);
        let (t0, t1) = self.t.split_at_mut(at);
        let (m0, m1) = self.im.split_at(at);
        let (i0, i1) = self.ii.split_at(at);
        let (ma0, ma1) = self.m.split_at(at);
        fn opt<T>(a: Option<&[T]>, at: usize) -> (Option<&[T]>, Option<&[T]>) {
            match a {
                Some(a) => {
                    let (x, y) = a.split_at(at);
                    (Some(x), Some(y))
                }
                None => (None, None),
            }
        }
        let (s0, s1) = opt(self.asleep, at);
        let (e0, e1) = opt(self.ef, at);
        let (q0, q1) = opt(self.et, at);
        (
            KickSlices {
                v: v0,
                w: w0,
                x: x0,
                xr: p0,
                r: r0,
                f: f0,
                t: t0,
                im: m0,
                ii: i0,
                m: ma0,
                ef: e0,
                et: q0,
                asleep: s0,
            },
            KickSlices {
                v: v1,
                w: w1,
                x: x1,
                xr: p1,
                r: r1,
                f: f1,
                t: t1,
                im: m1,
                ii: i1,
                m: ma1,
                ef: e1,
                et: q1,
                asleep: s1,
            },
        )
    }
}

/// Kick in contiguous pieces starting at `cuts` (relative to `base`, the first sphere of
/// `sl`) on the current rayon pool (OR / max: order-free).
/// `times` (one per cut) accumulates the time of each piece (on its first cut).
fn kick_par(
    kp: &KickParams,
    sl: KickSlices<'_>,
    cuts: &[usize],
    base: usize,
    times: &mut [Duration],
) -> (bool, f64) {
    let n = sl.v.len();
    if cuts.len() <= 1 || n < 4096 || times.len() != cuts.len() {
        let t0 = Instant::now();
        let r = kick_slices(kp, sl, base);
        if let Some(t) = times.first_mut() {
            *t += t0.elapsed();
        }
        return r;
    }
    let h = cuts.len() / 2;
    let at = cuts[h].saturating_sub(base).min(n);
    let (a, b) = sl.split(at);
    let (ta, tb) = times.split_at_mut(h);
    let (ra, rb) = rayon::join(
        || kick_par(kp, a, &cuts[..h], base, ta),
        || kick_par(kp, b, &cuts[h..], base + at, tb),
    );
    (ra.0 | rb.0, ra.1.max(rb.1))
}

/// The slices of [`kick_init`] (all of the same length).
struct InitSlices<'a> {
    v: &'a mut [V3],
    w: &'a mut [V3],
    xr: &'a mut [Xr],
    f: &'a mut [V3],
    t: &'a mut [V3],
    im: &'a [f64],
    ii: &'a [f64],
    m: &'a [f64],
}

/// The fast lazy kick and drift ([`kick_slices`]) that also leaves in `f`/`t` the starting
/// values of the next force evaluation, bitwise those `process_chunk` writes: `ext + g m`
/// (`EF`) or `g m`, and `ext_t` (`ET`) or 0 — except for spheres whose flags it raises or
/// whose velocity change reaches `keep2`, which keep their force for the blow-up check.
fn kick_init<const EF: bool, const ET: bool>(
    kp: &KickParams,
    g: V3,
    sl: InitSlices<'_>,
    ef: &[V3],
    et: &[V3],
) -> (bool, f64) {
    let n = sl.v.len();
    let InitSlices {
        v,
        w,
        xr,
        f,
        t,
        im,
        ii,
        m,
    } = sl;
    let (w, xr, f, t, im, ii, m) = (
        &mut w[..n],
        &mut xr[..n],
        &mut f[..n],
        &mut t[..n],
        &im[..n],
        &ii[..n],
        &m[..n],
    );
    let (ef, et) = (&ef[..if EF { n } else { 0 }], &et[..if ET { n } else { 0 }]);
    let (h, dt) = (kp.h, kp.dt);
    let (vmax2, jump2, keep2) = (kp.vmax2, kp.jump2, kp.keep2);
    let mut bad = false;
    let mut v2max = 0.0f64;
    for k in 0..n {
        let (mi, mr) = (im[k], ii[k]);
        let mut dv2 = 0.0;
        if mi > 0.0 {
            let dv = f[k] * (mi * h);
            v[k] += dv;
            dv2 = dv.norm_squared();
        }
        if mr > 0.0 {
            w[k] += t[k] * (mr * h);
        }
        let o = xr[k].0;
        let xn = V3::new(o[0], o[1], o[2]) + v[k] * dt;
        xr[k] = Xr([xn.x, xn.y, xn.z, o[3]]);
        let v2 = v[k].norm_squared();
        let w2 = w[k].norm_squared();
        let vf = over(v2, vmax2) | over(w2, f64::MAX);
        bad |= over(dv2, jump2) | vf;
        if v2 > v2max {
            v2max = v2;
        }
        // keep2 <= jump2: a sphere flagged for its velocity change is kept too
        if !(vf | over(dv2, keep2)) {
            let gm = g * m[k];
            f[k] = if EF { ef[k] + gm } else { gm };
            t[k] = if ET { et[k] } else { V3::zeros() };
        }
    }
    (bad, v2max)
}

/// The kick (and drift) of one contiguous range: plain indexed loops over slices of equal
/// length (no bounds checks), the blow-up flags combined without branches.
fn kick_slices(kp: &KickParams, sl: KickSlices<'_>, base: usize) -> (bool, f64) {
    let n = sl.v.len();
    // pending cross-chunk contributions to this range, in fixed chunk order (bitwise the
    // serial merge: a sphere's entries are added in the same order)
    for b in kp.spills {
        for &(j, fj, tj) in &b.spill {
            if let Some(k) = (j as usize).checked_sub(base).filter(|&k| k < n) {
                sl.f[k] += fj;
                sl.t[k] += tj;
            }
        }
    }
    let KickSlices {
        v,
        w,
        x,
        xr,
        r,
        f,
        t,
        im,
        ii,
        m,
        ef,
        et,
        asleep,
    } = sl;
    let (w, x, xr, r, f, t, im, ii) = (
        &mut w[..n],
        &mut x[..n],
        &mut xr[..n],
        &r[..n],
        &mut f[..n],
        &mut t[..n],
        &im[..n],
        &ii[..n],
    );
    let (h, dt) = (kp.h, kp.dt);
    let (vmax2, jump2) = (kp.vmax2, kp.jump2);
    let drift = kp.drift;
    let mut bad = false;
    let mut v2max = 0.0f64;
    if let (Some(g), true) = (kp.init, kp.cv == 0.0 && kp.al == 0.0 && asleep.is_none()) {
        // the fast lazy kick that also leaves the next force evaluation's starting values
        let _ = (x, r);
        let sl = InitSlices {
            v,
            w,
            xr,
            f,
            t,
            im,
            ii,
            m: &m[..n],
        };
        return match (ef, et) {
            (None, None) => kick_init::<false, false>(kp, g, sl, &[], &[]),
            (Some(e), None) => kick_init::<true, false>(kp, g, sl, &e[..n], &[]),
            (None, Some(q)) => kick_init::<false, true>(kp, g, sl, &[], &q[..n]),
            (Some(e), Some(q)) => kick_init::<true, true>(kp, g, sl, &e[..n], &q[..n]),
        };
    } else if kp.cv == 0.0 && kp.al == 0.0 && asleep.is_none() && kp.lazy && drift {
        for k in 0..n {
            let (mi, mr) = (im[k], ii[k]);
            let mut dv2 = 0.0;
            if mi > 0.0 {
                let dv = f[k] * (mi * h);
                v[k] += dv;
                dv2 = dv.norm_squared();
            }
            if mr > 0.0 {
                w[k] += t[k] * (mr * h);
            }
            let o = xr[k].0;
            let xn = V3::new(o[0], o[1], o[2]) + v[k] * dt;
            xr[k] = Xr([xn.x, xn.y, xn.z, o[3]]);
            let v2 = v[k].norm_squared();
            let w2 = w[k].norm_squared();
            bad |= over(dv2, jump2) | over(v2, vmax2) | over(w2, f64::MAX);
            if v2 > v2max {
                v2max = v2;
            }
        }
        let _ = (x, r);
    } else if kp.cv == 0.0 && kp.al == 0.0 && asleep.is_none() {
        for k in 0..n {
            let (mi, mr) = (im[k], ii[k]);
            let mut dv2 = 0.0;
            if mi > 0.0 {
                let dv = f[k] * (mi * h);
                v[k] += dv;
                dv2 = dv.norm_squared();
            }
            if mr > 0.0 {
                w[k] += t[k] * (mr * h);
            }
            if drift {
                x[k] += v[k] * dt;
                xr[k] = Xr([x[k].x, x[k].y, x[k].z, r[k]]);
            }
            let v2 = v[k].norm_squared();
            let w2 = w[k].norm_squared();
            bad |= over(dv2, jump2) | over(v2, vmax2) | over(w2, f64::MAX);
            if v2 > v2max {
                v2max = v2;
            }
        }
    } else {
        let (cv, al) = (kp.cv, kp.al);
        let asl = asleep.unwrap_or(&[]);
        for k in 0..n {
            if asl.get(k).is_some_and(|&a| a != 0) {
                continue; // asleep: not integrated (v = ω = 0)
            }
            let (mi, mr) = (im[k], ii[k]);
            let mut dv2 = 0.0;
            if mi > 0.0 {
                let mut fe = f[k];
                if cv > 0.0 {
                    fe -= v[k] * (cv / mi);
                }
                if al > 0.0 {
                    for c in 0..3 {
                        let s = v[k][c].signum() * (v[k][c] != 0.0) as i32 as f64;
                        fe[c] -= al * f[k][c].abs() * s;
                    }
                }
                let dv = fe * (mi * h);
                v[k] += dv;
                dv2 = dv.norm_squared();
            }
            if mr > 0.0 {
                let mut te = t[k];
                if cv > 0.0 {
                    te -= w[k] * (cv / mr);
                }
                if al > 0.0 {
                    for c in 0..3 {
                        let s = w[k][c].signum() * (w[k][c] != 0.0) as i32 as f64;
                        te[c] -= al * t[k][c].abs() * s;
                    }
                }
                w[k] += te * (mr * h);
            }
            if drift {
                x[k] += v[k] * dt;
                xr[k] = Xr([x[k].x, x[k].y, x[k].z, r[k]]);
            }
            let v2 = v[k].norm_squared();
            let w2 = w[k].norm_squared();
            bad |= over(dv2, jump2) | over(v2, vmax2) | over(w2, f64::MAX);
            if v2 > v2max {
                v2max = v2;
            }
        }
    }
    (bad, v2max)
}

#[cfg(test)]
mod clump_mass_tests {
    use super::*;
    use nalgebra::{Matrix3, SymmetricEigen};

    /// The tangential stand-in mass by a 3 × 3 eigen-solve of the projected mobility per
    /// direction (the rule before the closed-form 2 × 2 block).
    fn reference(c: &Clump, m: usize, rad: f64) -> f64 {
        let ji = Matrix3::from_diagonal(&V3::new(
            1.0 / c.inertia.x,
            1.0 / c.inertia.y,
            1.0 / c.inertia.z,
        ));
        let mob = |q: &V3| {
            let qx = q.cross_matrix();
            Matrix3::identity() / c.mass + qx.transpose() * ji * qx
        };
        let lmax = |k: Matrix3<f64>| SymmetricEigen::new(k).eigenvalues.max();
        let r = c.offsets[m];
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut lt = 0.0f64;
        for s in 0..400 {
            let z = 1.0 - (2 * s + 1) as f64 / 400.0;
            let rho = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * s as f64;
            let n = V3::new(rho * phi.cos(), rho * phi.sin(), z);
            let pr = Matrix3::identity() - n * n.transpose();
            lt = lt.max(lmax(pr * mob(&(r + n * rad)) * pr));
        }
        (1.0 / lmax(mob(&r))).min(3.5 / lt)
    }

    #[test]
    fn closed_form_tangent_block_equals_the_eigen_solve() {
        let shapes: [&[V3]; 4] = [
            &[V3::zeros()],
            &[V3::zeros(), V3::new(2e-3, 0.0, 0.0)],
            &[
                V3::zeros(),
                V3::new(2e-3, 0.0, 0.0),
                V3::new(0.0, 2e-3, 0.0),
            ],
            &[
                V3::new(0.3e-3, -0.2e-3, 0.1e-3),
                V3::new(2.1e-3, 0.4e-3, 0.0),
                V3::new(0.2e-3, 2.2e-3, 0.7e-3),
                V3::new(-0.4e-3, 0.9e-3, 2.3e-3),
            ],
        ];
        let mut worst = 0.0f64;
        for centres in shapes {
            let radii = vec![1e-3; centres.len()];
            let c = crate::clump::clump_from_spheres(centres, &radii, 2700.0, 40);
            for m in 0..centres.len() {
                for arm in [1e-3, 1.1e-3, 0.9e-3] {
                    let (a, b) = (clump_point_mass(&c, m, arm), reference(&c, m, arm));
                    worst = worst.max((a / b - 1.0).abs());
                }
            }
        }
        println!("closed form against the eigen-solve: largest relative difference {worst:e}");
        assert!(worst < 1e-12, "relative difference {worst:e}");
    }
}
