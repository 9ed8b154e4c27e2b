//! The pavement under a tire: a DEM specimen with Burgers contacts in a walled mould,
//! loaded by the contact-force field of the tire-frame grid, reporting the surface
//! displacement at the grid nodes and the force on the bottom boundary.
//!
//! Frames (DESIGN.md): x rolling, y lateral, z up, surface at z = 0. The grid node
//! (ix, iy) lies at x = x_w + (ix − (nx−1)/2) dx, y = y_c + (iy − (ny−1)/2) dy, index
//! iy·nx + ix; forces are those of the tire ON the pavement.

use dem_engine::contact::{BurgersElement, ContactModel};
use dem_engine::{DemError, Params, Particles, Simulation, Vector3, Wall};

use crate::cohesive::{BondStrength, CohesiveBurgers};

use crate::mapping::{SurfaceMap, surface_particles};
use crate::specimen::{AggregateModel, Specimen};

/// The contact grid shared with the tire.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Spacing along x [m].
    pub dx: f64,
    /// Spacing along y [m].
    pub dy: f64,
    /// Lateral position of the grid centre on the specimen [m].
    pub y_centre: f64,
}

impl Grid {
    /// Node positions for a wheel at x_w (surface z = 0).
    pub fn nodes(&self, x_w: f64, out: &mut Vec<Vector3<f64>>) {
        out.clear();
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                out.push(Vector3::new(
                    x_w + (ix as f64 - (self.nx as f64 - 1.0) / 2.0) * self.dx,
                    self.y_centre + (iy as f64 - (self.ny as f64 - 1.0) / 2.0) * self.dy,
                    0.0,
                ));
            }
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True for an empty grid.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Material and numerics of the pavement model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PavementParams {
    /// Burgers continuum constants (seed 000 Table 1 by default), converted per contact
    /// with K = E·L, C = η·L, L = R_A + R_B (dem_engine).
    pub burgers: BurgersElement,
    /// Poisson ratio for the shear constants (G = E/(2(1+ν))). Default 0.35.
    pub nu: f64,
    /// Fraction of the critical time step. Default 0.15.
    pub dt_safety: f64,
    /// Worker threads of the DEM engine. Default 1.
    pub threads: usize,
    /// Include gravity. Default true.
    pub gravity: bool,
    /// PFC local damping α. Default 0.7 (PFC's quasi-static value). Without it the
    /// cohesionless Burgers packing gains energy under a moving 0.7 MPa patch (top
    /// particles reached 45 m/s in a 30 m/s pass); with it the pass leaves a
    /// permanent surface settlement of 0.08 mm.
    pub local_damping: f64,
    /// Coulomb friction of unbonded contacts (new contacts, broken bonds, walls).
    /// Default 0.5.
    pub friction: f64,
    /// Mastic bonds: Burgers contacts that hold tension between the pairs closer than a
    /// gap when the model is built (see [`crate::cohesive`]). `None`: cohesionless.
    pub cohesion: Option<Cohesion>,
    /// Sleeping particles (dem_engine `Params::sleep`): particles at rest and unloaded
    /// are not integrated until a load or a neighbour wakes them. `None`: all awake.
    /// Frozen contacts keep their force, so the Burgers creep of sleeping pairs pauses.
    pub sleep: Option<dem_engine::SleepParams>,
    /// Skip the DEM steps while the specimen is unloaded and static: before the first
    /// load reaches it, one step proves that nothing moves (every speed and every
    /// `ω·r` ≤ [`STATIC_SPEED`]); from then on, as long as no load is applied, time
    /// advances without stepping (a state at rest in equilibrium stays there). The
    /// first interval with a load, or a specimen that moves on its own (gravity on an
    /// unsettled specimen), steps normally from then on. Default false (the FMU's default
    /// is true).
    pub idle_skip: bool,
    /// Layered kinds: modulus of the bonds inside one coarse aggregate and between two
    /// touching aggregates, as a multiple of the layer's mastic modulus (capped at the
    /// aggregate's 55 GPa). Default [`AGGREGATE_RATIO`] = 10; seed 002 Table 3 has 110 (balls
    /// of coarse aggregates k_n = 4.4e8 N/m against the mastic's 4.0e6 N/m). The explicit
    /// step shrinks like 1/√ratio.
    pub aggregate_ratio: f64,
}

/// Default of [`PavementParams::aggregate_ratio`].
pub const AGGREGATE_RATIO: f64 = 10.0;

/// Largest speed [m/s] (and `ω·r`) of a state that [`PavementParams::idle_skip`] treats
/// as at rest: a lattice bonded in place has round-off forces of order 1e-11 N, which move
/// a ball by less than 1e-18 m per step.
pub const STATIC_SPEED: f64 = 1e-12;

/// Whether the unloaded specimen has been proven static (see [`PavementParams::idle_skip`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Idle {
    /// Not tested yet.
    Unproven,
    /// At rest, never loaded: unloaded intervals are skipped.
    Static,
    /// Loaded once, or moving on its own: every interval is stepped.
    Active,
}

/// Bonding of the specimen's pairs at creation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cohesion {
    /// Pairs whose surfaces are closer than this gap [m] are bonded; it is also the reach
    /// by which the engine's spheres are inflated (a bonded pair separates by at least
    /// the gap before it is lost geometrically).
    pub gap: f64,
    /// Bond strength (`None`: unbreakable).
    pub strength: Option<BondStrength>,
    /// Particles with fewer bonds than this (counted within the gap, bottom excluded)
    /// are left out of the model as loose chips, repeatedly until none is left. Default 3.
    pub min_bonds: u32,
    /// Bond the particles within the gap of the bottom boundary to it (a tack coat on the
    /// layer below): the layer cannot lift off its support.
    pub bond_bottom: bool,
}

impl Cohesion {
    /// The default for the seed specimens: gap 0.1 r_min, seed 001's strengths of the
    /// AC-13 upper layer (5 MPa normal, 6 MPa shear), loose chips (< 3 bonds) left out,
    /// the layer bonded to its support.
    pub fn for_r_min(r_min: f64) -> Self {
        Cohesion {
            gap: 0.1 * r_min,
            strength: Some(BondStrength::SEED_001_UPPER),
            min_bonds: 3,
            bond_bottom: true,
        }
    }
}

impl Default for PavementParams {
    fn default() -> Self {
        PavementParams {
            burgers: BurgersElement::SEED_000,
            nu: 0.35,
            dt_safety: 0.15,
            threads: 1,
            gravity: true,
            local_damping: 0.7,
            friction: 0.5,
            cohesion: None,
            sleep: None,
            idle_skip: false,
            aggregate_ratio: AGGREGATE_RATIO,
        }
    }
}

/// The contact law of the pavement.
pub type Law = CohesiveBurgers;
/// The DEM state (rollback snapshots).
pub type DemState = dem_engine::State<<Law as ContactModel>::History>;

/// The loaded pavement.
#[derive(Debug)]
pub struct Pavement {
    sim: Simulation<Law>,
    grid: Grid,
    /// Permanent ids of the surface particles.
    surface: Vec<u32>,
    /// Initial centre of every particle, by permanent id.
    initial: Vec<Vector3<f64>>,
    bottom_wall: usize,
    /// Surface particle whose displacement is reported (nearest to the specimen centre).
    tracked: u32,
    map: SurfaceMap,
    nodes: Vec<Vector3<f64>>,
    node_forces: Vec<Vector3<f64>>,
    centres: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    torque: Vec<Vector3<f64>>,
    x_w: f64,
    /// Specimen length and width [m].
    footprint: [f64; 2],
    /// Largest true particle radius [m].
    r_max: f64,
    /// Radius inflation of the engine's spheres (cohesion reach) [m].
    reach: f64,
    /// Specimen particles left out as loose chips (fewer than `min_bonds` bonds).
    pruned: usize,
    /// Indices into `surface` of the particles the map was last built on (those still in
    /// the bed, see [`Pavement::attached_surface`]).
    mapped: Vec<u32>,
    idle: Idle,
    /// DEM steps skipped by [`PavementParams::idle_skip`] (at the stable dt).
    skipped_steps: u64,
    /// See [`Pavement::version`].
    version: u64,
    /// Aggregate (cluster) of every particle by permanent id, `u32::MAX` for none.
    cluster: Vec<u32>,
    /// See [`Pavement::step_limits`].
    step_limits: (f64, f64, usize),
    /// See [`Pavement::clump_critical_dt`].
    clump_crit: Vec<f64>,
    /// See [`Pavement::settle_report`].
    settle_report: Option<crate::settled::SettleReport>,
    /// See [`Pavement::take_notes`].
    notes: Vec<Note>,
}

/// A message for the host's log about how the model was built (a cache file loaded,
/// rejected or not written).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note {
    /// A warning (else information).
    pub warning: bool,
    /// The message.
    pub text: String,
}

impl Pavement {
    /// Builds the model on a specimen in its mould (bottom and four side walls).
    pub fn new(specimen: &Specimen, params: PavementParams, grid: Grid) -> Result<Self, DemError> {
        let reach = params.cohesion.map_or(0.0, |c| c.gap);
        if !(reach.is_finite() && reach >= 0.0 && reach < specimen.spec.r_min) {
            return Err(DemError::InvalidParameter {
                name: "bond gap",
                value: reach,
                expected: "0 <= gap < r_min (m)",
            });
        }
        let ratio = params.aggregate_ratio;
        if !(ratio.is_finite() && (1.0..=1000.0).contains(&ratio)) {
            return Err(DemError::InvalidParameter {
                name: "aggregate_ratio",
                value: ratio,
                expected: "1 <= aggregate/mastic modulus ratio <= 1000",
            });
        }
        // Rigid aggregates: every coarse aggregate becomes one dem_engine clump of its balls.
        let rigid = specimen.spec.aggregate_model == AggregateModel::RigidClump
            && specimen.cluster.iter().any(|&c| c != u32::MAX);
        let cluster_of = |k: usize| specimen.cluster.get(k).copied().unwrap_or(u32::MAX);
        // Loose chips: with mastic bonds, particles held by fewer than `min_bonds` bonds
        // (a few on the trimmed top) are a mechanism without rolling resistance and are
        // left out of the model (counted in `pruned`). A rigid aggregate counts as one body:
        // its bonds to other bodies.
        let keep = match params.cohesion {
            Some(c) if c.min_bonds > 0 => {
                let groups = if rigid { &specimen.cluster[..] } else { &[] };
                well_bonded_groups(&specimen.pos, &specimen.radius, c.gap, c.min_bonds, groups)
            }
            _ => vec![true; specimen.pos.len()],
        };
        let pruned = keep.iter().filter(|&&k| !k).count();
        // Permanent ids: the specimen's order; with rigid clumps the free balls first, then
        // the balls of each aggregate (the engine numbers clump members after the spheres).
        let mut order: Vec<usize> = (0..keep.len()).filter(|&k| keep[k]).collect();
        if rigid {
            order.sort_by_key(|&k| (cluster_of(k) != u32::MAX, cluster_of(k)));
        }
        let n_free = if rigid {
            order.iter().filter(|&&k| cluster_of(k) == u32::MAX).count()
        } else {
            order.len()
        };
        let pos: Vec<Vector3<f64>> = order.iter().map(|&k| specimen.pos[k]).collect();
        let radius: Vec<f64> = order.iter().map(|&k| specimen.radius[k]).collect();
        let tags: Vec<u32> = order.iter().map(|&k| specimen.tag[k]).collect();
        let clusters: Vec<u32> = order.iter().map(|&k| cluster_of(k)).collect();
        let ball_mass =
            |r: f64| specimen.spec.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let mut p = Particles::default();
        for ((c, r), tag) in pos.iter().zip(&radius).zip(&tags).take(n_free) {
            // Mass and inertia of the true sphere; the engine's radius carries the reach.
            let m = ball_mass(*r);
            let gid = p.add_sphere_mass(*c, *r + reach, m);
            let i = p.idx(gid);
            p.tag[i] = *tag;
            p.inv_inertia[i] = 1.0 / (0.4 * m * r * r);
        }
        let clumps = if rigid {
            clump_members(
                &mut p,
                &pos[n_free..],
                &radius[n_free..],
                &tags[n_free..],
                &clusters[n_free..],
                reach,
                specimen.spec.density,
            )
        } else {
            Vec::new()
        };
        let engine = Params {
            gravity: if params.gravity {
                Vector3::new(0.0, 0.0, -9.81)
            } else {
                Vector3::zeros()
            },
            dt_safety: params.dt_safety,
            threads: params.threads,
            local_damping: params.local_damping,
            sleep: params.sleep,
            ..Params::default()
        };
        let mut law = CohesiveBurgers::new(
            params.burgers,
            params.nu,
            reach,
            params.friction,
            params.cohesion.and_then(|c| c.strength),
        );
        // Layered specimens: the seeds' bond materials per layer (mastic, aggregate).
        let layered = crate::specimen::layer_materials(
            &specimen.spec.kind,
            params.nu,
            params.aggregate_ratio,
        );
        if let Some((mastic, _)) = layered.first() {
            law.normal = mastic.normal;
            law.shear = mastic.shear;
            law.strength = mastic.strength;
        }
        if rigid {
            // a free sphere meets only mastic materials (bonds to mastic, to aggregates,
            // unbonded contacts); the clumps' step is bounded below from their mass
            law.critical_km = Some(
                layered
                    .iter()
                    .map(|(m, _)| m.normal.km)
                    .fold(law.normal.km, f64::max),
            );
        }
        for (mastic, aggregate) in &layered {
            law.extra.push(*mastic);
            law.extra.push(*aggregate);
        }
        let layered_count = layered.len();
        let layer_e: Vec<f64> = layered.iter().map(|(m, _)| m.normal.km).collect();
        // Material index (CohesiveState::mat) of a bond between two particles (by gid).
        let bond_mat = |a: usize, b: usize| -> u8 {
            if layered_count == 0 {
                return 0;
            }
            let (la, lb) = (
                crate::specimen::layer_of(tags[a]) as usize,
                crate::specimen::layer_of(tags[b]) as usize,
            );
            if clusters[a] != u32::MAX && clusters[a] == clusters[b] {
                return (2 + 2 * la) as u8;
            }
            // the softer layer's material at an interface
            let l = if layer_e[la] <= layer_e[lb] { la } else { lb };
            if clusters[a] != u32::MAX && clusters[b] != u32::MAX {
                // two aggregates touching: stone on stone, the aggregate stiffness (seed
                // 002 Table 3: the balls of coarse aggregates are 110x stiffer than the
                // mastic's, so the aggregate skeleton carries the load)
                return (2 + 2 * l) as u8;
            }
            (1 + 2 * l) as u8
        };
        let law_copy = law.clone();
        let mut step_limits = (f64::NAN, f64::INFINITY, 0);
        let mut clump_crit = Vec::new();
        let mut sim = Simulation::new(law, engine, p)?;
        if rigid {
            let st = &mut sim.state;
            for (b, c) in clumps.iter().enumerate() {
                for &g in &c.members {
                    let i = st.particles.idx(g);
                    st.particles.body[i] = b as u32;
                }
            }
            st.clumps = clumps;
            sim.invalidate();
            sim.update_dt()?;
        }
        let s = &specimen.spec;
        // The support touches the lowest sphere: a lattice whose thickness is not a whole
        // number of spacings would otherwise hang above it (a settled layer rests on it).
        let lowest = pos
            .iter()
            .zip(&radius)
            .map(|(c, r)| c.z - r)
            .fold(f64::INFINITY, f64::min);
        let bottom_z = if lowest.is_finite() {
            lowest.max(-s.thickness)
        } else {
            -s.thickness
        };
        let bottom_wall = sim.add_wall(Wall::new(Vector3::new(0.0, 0.0, bottom_z), Vector3::z()));
        sim.add_wall(Wall::new(Vector3::zeros(), Vector3::x()));
        sim.add_wall(Wall::new(Vector3::new(s.length, 0.0, 0.0), -Vector3::x()));
        sim.add_wall(Wall::new(Vector3::zeros(), Vector3::y()));
        sim.add_wall(Wall::new(Vector3::new(0.0, s.width, 0.0), -Vector3::y()));
        if params.cohesion.is_some() {
            // Flag the pairs within the gap as bonded, once, in the engine's pair history
            // (kept by the engine while the inflated spheres overlap).
            sim.rebuild_neighbors()?;
            let st = &mut sim.state;
            let (p, nl) = (&st.particles, &mut st.neighbors);
            for i in 0..p.len() {
                for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                    let j = nl.partner[k] as usize;
                    let gap =
                        (p.pos[j] - p.pos[i]).norm() - (p.radius[i] + p.radius[j]) + 2.0 * reach;
                    if gap < reach {
                        nl.hist[k].bonded = true;
                        nl.hist[k].mat = bond_mat(p.gid[i] as usize, p.gid[j] as usize);
                    }
                }
            }
            if params.cohesion.is_some_and(|c| c.bond_bottom) {
                for wp in nl.walls.iter_mut().filter(|w| w.w as usize == bottom_wall) {
                    let i = wp.p as usize;
                    let gap = p.pos[i].z - bottom_z - (p.radius[i] - reach);
                    if gap < reach {
                        wp.h.bonded = true;
                        let g = p.gid[i] as usize;
                        wp.h.mat = bond_mat(g, g).min(if layered_count == 0 {
                            0
                        } else {
                            (1 + 2 * crate::specimen::layer_of(tags[g])) as u8
                        });
                    }
                }
            }
        }
        if rigid {
            // the engine bounded every sphere by the mastic; the members bonded stone on
            // stone by their stiffer material, with the clump's point mass
            let (crit, who, per_clump) = stone_critical_dt(&sim, &law_copy, reach);
            clump_crit = per_clump;
            let dt = params.dt_safety * crit.min(sim.critical_dt());
            let members = if who == u32::MAX {
                0
            } else {
                let b = sim.state.particles.body[sim.state.particles.idx(who)];
                sim.state.clumps[b as usize].members.len()
            };
            step_limits = (sim.critical_dt(), crit, members);
            sim.set_dt(Some(dt))?;
        }
        let surface = surface_particles(&pos, &radius, 2.0 * s.r_max, s.r_max);
        let centre = Vector3::new(0.5 * s.length, 0.5 * s.width, 0.0);
        let tracked = surface
            .iter()
            .copied()
            .min_by(|&a, &b| {
                let da = (pos[a as usize] - centre).norm_squared();
                let db = (pos[b as usize] - centre).norm_squared();
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        Ok(Pavement {
            sim,
            grid,
            surface,
            initial: pos,
            pruned,
            bottom_wall,
            tracked,
            map: SurfaceMap::default(),
            nodes: Vec::new(),
            node_forces: Vec::new(),
            centres: Vec::new(),
            force: Vec::new(),
            torque: Vec::new(),
            x_w: f64::NAN,
            footprint: [s.length, s.width],
            r_max: radius.iter().copied().fold(0.0, f64::max),
            reach,
            mapped: Vec::new(),
            idle: if params.idle_skip {
                Idle::Unproven
            } else {
                Idle::Active
            },
            skipped_steps: 0,
            version: 0,
            cluster: clusters,
            step_limits,
            clump_crit,
            settle_report: None,
            notes: Vec::new(),
        })
    }

    /// Settles the unloaded specimen under its own weight before it is loaded: runs
    /// `duration` [s] with PFC local damping `alpha` (dem_engine's run-time damping setter;
    /// the viscous damping is kept), then restores the model's damping, stops every sphere
    /// and clump (the remaining speeds of the damped approach), takes the settled centres as
    /// the initial ones (displacements are measured from the settled state) and resets the
    /// clock to 0. Any load set before is removed. Returns the largest speed reached at the
    /// end of the damped run [m/s] and the bottom force then [N].
    pub fn settle(&mut self, duration: f64, alpha: f64) -> Result<(f64, Vector3<f64>), DemError> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(DemError::InvalidParameter {
                name: "settle duration",
                value: duration,
                expected: "a finite time >= 0 (s)",
            });
        }
        let (a0, c0) = (
            self.sim.params().local_damping,
            self.sim.params().viscous_damping,
        );
        self.sim.set_damping(alpha, c0)?;
        let p = &mut self.sim.state.particles;
        p.ext_force.iter_mut().for_each(|f| *f = Vector3::zeros());
        p.ext_torque.iter_mut().for_each(|f| *f = Vector3::zeros());
        self.version += 1;
        let run = self.sim.advance(duration);
        self.sim.set_damping(a0, c0)?;
        run?;
        let st = &mut self.sim.state;
        let p = &mut st.particles;
        let vmax = p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let bottom = st.walls[self.bottom_wall].force;
        p.vel.iter_mut().for_each(|v| *v = Vector3::zeros());
        p.omega.iter_mut().for_each(|v| *v = Vector3::zeros());
        for c in st.clumps.iter_mut() {
            c.vel = Vector3::zeros();
            c.ang_mom = Vector3::zeros();
        }
        st.time = 0.0;
        // Put the settled state back through the engine's restore, as a state read from the
        // settled-state cache is (`settle_cached`): the next step starts from the same
        // engine bookkeeping (a fresh neighbour-list build) either way, so a run from a
        // cached settled state is bitwise the run from a fresh one.
        let settled = self.sim.save_state();
        self.adopt_settled(&settled);
        Ok((vmax, bottom))
    }

    /// Puts a settled state into the engine and takes its centres as the initial ones.
    fn adopt_settled(&mut self, state: &DemState) {
        self.sim.restore_state(state);
        let p = &self.sim.state.particles;
        for (k, g) in p.gid.iter().enumerate() {
            self.initial[*g as usize] = p.pos[k];
        }
        self.map = SurfaceMap::default();
        self.mapped.clear();
        self.x_w = f64::NAN;
    }

    /// The key of the settled-state cache for settling the current state `duration` [s]
    /// with local damping `alpha` (see [`crate::settled`] for what it covers).
    pub fn settle_key(&self, duration: f64, alpha: f64) -> u64 {
        use crate::settled::{HASH_SEED, SETTLED_FORMAT, hash_bytes};
        let mut h = hash_bytes(HASH_SEED, b"tirepave settled DEM state");
        h = hash_bytes(h, &SETTLED_FORMAT.to_le_bytes());
        for x in [duration, alpha, self.sim.dt()] {
            h = hash_bytes(h, &x.to_bits().to_le_bytes());
        }
        // the engine's parameters as the settling runs them: its damping is `alpha`
        // (the model's own local damping, restored after it, plays no part)
        let mut run = self.sim.params().clone();
        run.local_damping = alpha;
        h = hash_bytes(h, format!("{run:?}").as_bytes());
        h = hash_bytes(h, format!("{:?}", self.sim.model).as_bytes());
        // the state as the settling starts from it: without loads
        let mut start = self.sim.state.clone();
        let p = &mut start.particles;
        p.ext_force.iter_mut().for_each(|f| *f = Vector3::zeros());
        p.ext_torque.iter_mut().for_each(|f| *f = Vector3::zeros());
        match postcard::to_stdvec(&start) {
            Ok(bytes) => hash_bytes(h, &bytes),
            // not expected (the FMU state serialises the same type); an unkeyable state
            // gets a key that no file matches twice
            Err(_) => hash_bytes(h, &std::process::id().to_le_bytes()) ^ h.rotate_left(7),
        }
    }

    /// [`Pavement::settle`] through an on-disk cache of the settled state in `dir` (see
    /// [`crate::settled`]): a valid file for this key is loaded instead of settling (the
    /// result is bitwise the freshly settled one); a missing, corrupt, truncated or
    /// mismatched file is settled again and (re)written. A folder or file that cannot be
    /// written is not an error: the settled state is valid and is used, the report's
    /// `write_error` names the path (the next run settles again). Errors: bad `duration`
    /// or `alpha` (named), a failed settling run.
    pub fn settle_cached(
        &mut self,
        duration: f64,
        alpha: f64,
        dir: &std::path::Path,
    ) -> Result<crate::settled::SettleReport, DemError> {
        use crate::settled::{self, SettleReport, SettleSource};
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(DemError::InvalidParameter {
                name: "settle duration",
                value: duration,
                expected: "a finite time >= 0 (s)",
            });
        }
        if !(0.0..=1.0).contains(&alpha) {
            return Err(DemError::InvalidParameter {
                name: "settle local damping",
                value: alpha,
                expected: "0 <= alpha <= 1",
            });
        }
        let key = self.settle_key(duration, alpha);
        let path = settled::cache_path(dir, key);
        let rejected = match std::fs::read(&path) {
            Ok(bytes) => match settled::decode(&bytes, key).and_then(|f| self.fits(f)) {
                Ok(f) => {
                    let p = &mut self.sim.state.particles;
                    p.ext_force.iter_mut().for_each(|f| *f = Vector3::zeros());
                    p.ext_torque.iter_mut().for_each(|f| *f = Vector3::zeros());
                    self.version += 1;
                    self.adopt_settled(&f.state);
                    let report = SettleReport {
                        vmax: f.vmax,
                        bottom: Vector3::from(f.bottom),
                        source: SettleSource::Loaded,
                        path,
                        bytes: bytes.len(),
                        write_error: None,
                    };
                    self.note(report.is_warning(), report.message());
                    self.settle_report = Some(report.clone());
                    return Ok(report);
                }
                Err(why) => Some(why),
            },
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                None
            }
            Err(e) => Some(format!("unreadable: {e}")),
        };
        let (vmax, bottom) = self.settle(duration, alpha)?;
        let (bytes, write_error) = match settled::encode(key, vmax, bottom, &self.sim.state)
            .and_then(|b| settled::write(&path, &b).map(|_| b.len()))
        {
            Ok(n) => (n, None),
            Err(e) => (0, Some(e)),
        };
        let report = SettleReport {
            vmax,
            bottom,
            source: rejected.map_or(SettleSource::Settled, SettleSource::Rebuilt),
            path,
            bytes,
            write_error,
        };
        self.note(report.is_warning(), report.message());
        self.settle_report = Some(report.clone());
        Ok(report)
    }

    /// A decoded settled state fits this model: same particles (ids, radii), clumps and
    /// walls (the key already says so; this guards against a hash collision).
    fn fits(&self, f: crate::settled::Payload) -> Result<crate::settled::Payload, String> {
        let (a, b) = (&self.sim.state, &f.state);
        let (pa, pb) = (&a.particles, &b.particles);
        let n = pa.len();
        let same = pb.gid.len() == n
            && [
                pb.pos.len(),
                pb.vel.len(),
                pb.radius.len(),
                pb.local_of.len(),
            ]
            .iter()
            .all(|&l| l == n)
            && a.clumps.len() == b.clumps.len()
            && a.walls.len() == b.walls.len()
            && pa.gid.iter().enumerate().all(|(i, &g)| {
                let local = pb.local_of.get(g as usize).map(|&l| l as usize);
                local.is_some_and(|l| {
                    pb.gid.get(l) == Some(&g)
                        && pb.radius.get(l).map(|r| r.to_bits()) == Some(pa.radius[i].to_bits())
                })
            });
        if same {
            Ok(f)
        } else {
            Err(format!(
                "its state ({} particles, {} clumps, {} walls) does not fit this model ({}, {}, {})",
                b.particles.len(),
                b.clumps.len(),
                b.walls.len(),
                a.particles.len(),
                a.clumps.len(),
                a.walls.len()
            ))
        }
    }

    /// What the last [`Pavement::settle_cached`] did (`None` before one).
    pub fn settle_report(&self) -> Option<&crate::settled::SettleReport> {
        self.settle_report.as_ref()
    }

    /// Adds a message for the host's log (e.g. how the specimen was obtained).
    pub fn note(&mut self, warning: bool, text: String) {
        self.notes.push(Note { warning, text });
    }

    /// The messages noted since the last call ([`Pavement::settle_cached`] notes its
    /// report's message), oldest first.
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Rigid clumps: per clump (engine order) the critical step [s] of its members bonded
    /// stone on stone (infinite for a clump without such a bond); see
    /// [`Pavement::step_limits`].
    pub fn clump_critical_dt(&self) -> &[f64] {
        &self.clump_crit
    }

    /// Rigid clumps: the critical steps [s] (of the spheres against the mastic, the
    /// clump's point mass at members that rest stone on stone against the aggregate
    /// material) and the size (balls) of the clump that sets the second; the step is
    /// `dt_safety` × the smaller. NaN, ∞, 0 without clumps.
    pub fn step_limits(&self) -> (f64, f64, usize) {
        self.step_limits
    }

    /// The DEM simulation (diagnostics, counters, contact forces).
    pub fn simulation(&self) -> &Simulation<Law> {
        &self.sim
    }

    /// The grid.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Time step of the DEM engine [s].
    pub fn dt(&self) -> f64 {
        self.sim.dt()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.initial.len()
    }

    /// True for an empty specimen.
    pub fn is_empty(&self) -> bool {
        self.initial.is_empty()
    }

    fn surface_centres(&mut self) {
        let p = &self.sim.state.particles;
        self.centres.clear();
        self.centres
            .extend(self.surface.iter().map(|&g| p.position(g)));
    }

    /// Indices into `surface` of the surface particles still in the bed: a surface
    /// particle more than r_max from where it started has been torn out (a chip dragged by
    /// a locked tread once its bonds broke). It takes no more tire load and no longer
    /// defines the surface the tire rolls on; without this a torn-out chip kept receiving
    /// the traction of its nodes and flew off at ~90 m/s, and the tire saw a 92 mm bump.
    fn attached_surface(&self) -> Vec<u32> {
        (0..self.surface.len())
            .filter(|&k| {
                (self.centres[k] - self.initial[self.surface[k] as usize]).norm() <= self.r_max
            })
            .map(|k| k as u32)
            .collect()
    }

    /// Builds the node ↔ particle map on the attached surface particles at their current
    /// centres (`surface_centres` first).
    fn build_map(&mut self) {
        // Kernel radius: 2.5 r_max reaches about five surface particles, enough for
        // linear-precision weights.
        let h = 2.5 * self.r_max;
        self.mapped = self.attached_surface();
        // Nodes beyond the footprint carry no force (see `set_field`); they read the
        // surface at the nearest point of the footprint (an edge extension), which the
        // kernel bins find at once instead of a search over all surface particles. A
        // grid that does not reach the specimen gets an empty map (zero displacement).
        let [lx, ly] = self.footprint;
        let reaches = self
            .nodes
            .iter()
            .any(|r| r.x > -h && r.x < lx + h && r.y > -h && r.y < ly + h);
        if !reaches {
            self.map.build(&[], &self.centres, &self.mapped, h);
            return;
        }
        let clamped: Vec<Vector3<f64>> = self
            .nodes
            .iter()
            .map(|r| Vector3::new(r.x.clamp(0.0, lx), r.y.clamp(0.0, ly), r.z))
            .collect();
        self.map.build(&clamped, &self.centres, &self.mapped, h);
    }

    /// Surface particles torn out of the bed (see [`Pavement::attached_surface`]).
    pub fn detached_count(&self) -> usize {
        self.surface.len() - self.mapped.len()
    }

    /// Sets the load for the next interval: the node forces (N, on the pavement) of the
    /// grid at wheel position `x_w` (specimen frame), held constant over the interval.
    /// Replaces any earlier load. The force and moment of the nodes over the specimen
    /// are conserved to round-off; nodes beyond its footprint are not applied.
    pub fn set_field(&mut self, x_w: f64, fx: &[f64], fy: &[f64], fz: &[f64]) {
        let n = self.grid.len();
        assert!(
            fx.len() == n && fy.len() == n && fz.len() == n,
            "field size must be nx*ny"
        );
        self.x_w = x_w;
        self.grid.nodes(x_w, &mut self.nodes);
        self.surface_centres();
        self.build_map();
        // Nodes beyond the specimen's footprint press on the road around it, which is
        // not modelled: their force is not applied (see `applied_force`).
        let [lx, ly] = self.footprint;
        self.node_forces.clear();
        self.node_forces.extend((0..n).map(|k| {
            let r = self.nodes[k];
            if r.x < 0.0 || r.x > lx || r.y < 0.0 || r.y > ly {
                Vector3::zeros()
            } else {
                Vector3::new(fx[k], fy[k], fz[k])
            }
        }));
        self.force.clear();
        self.force.resize(self.surface.len(), Vector3::zeros());
        self.torque.clear();
        self.torque.resize(self.surface.len(), Vector3::zeros());
        if self.map.nodes() == 0 {
            // the grid does not reach the specimen: every node force is zero (above)
            self.node_forces.clear();
        }
        self.map.apply_forces(
            &self.node_forces,
            &self.centres,
            &mut self.force,
            &mut self.torque,
        );
        let p = &mut self.sim.state.particles;
        for f in p.ext_force.iter_mut() {
            *f = Vector3::zeros();
        }
        for t in p.ext_torque.iter_mut() {
            *t = Vector3::zeros();
        }
        for (k, &g) in self.surface.iter().enumerate() {
            let i = p.idx(g);
            p.ext_force[i] = self.force[k];
            p.ext_torque[i] = self.torque[k];
        }
        if self.sim.params().sleep.is_some() {
            // a loaded particle is driven: wake it now (its neighbours follow through the
            // engine's acceleration test)
            for k in 0..self.surface.len() {
                if self.force[k] != Vector3::zeros() || self.torque[k] != Vector3::zeros() {
                    self.sim.wake(self.surface[k]);
                }
            }
        }
    }

    /// Total external force currently applied to the particles [N].
    pub fn applied_force(&self) -> Vector3<f64> {
        self.sim.state.particles.ext_force.iter().sum()
    }

    /// Advances by `interval` [s] (the engine sub-steps at its stable dt), skipping the
    /// steps of an unloaded specimen at rest (see [`PavementParams::idle_skip`]).
    pub fn advance(&mut self, interval: f64) -> Result<(), DemError> {
        if self.will_skip() {
            self.skip(interval);
            return Ok(());
        }
        self.version += 1;
        if self.idle == Idle::Active || interval <= 0.0 {
            return self.sim.advance(interval);
        }
        if !self.unloaded() {
            self.idle = Idle::Active;
            return self.sim.advance(interval);
        }
        // Unproven and unloaded: one step shows whether anything moves.
        let t_end = self.sim.state.time + interval;
        self.sim.advance(self.sim.dt().min(interval))?;
        let p = &self.sim.state.particles;
        let at_rest = (0..p.len()).all(|i| {
            p.vel[i].norm() <= STATIC_SPEED && p.omega[i].norm() * p.radius[i] <= STATIC_SPEED
        });
        if !at_rest {
            self.idle = Idle::Active;
            return self.sim.advance(t_end - self.sim.state.time);
        }
        self.idle = Idle::Static;
        self.skip(t_end - self.sim.state.time);
        Ok(())
    }

    /// Moves the clock of the resting, unloaded specimen without stepping.
    fn skip(&mut self, interval: f64) {
        self.skipped_steps += (interval / self.sim.dt()).round() as u64;
        self.sim.state.time += interval;
    }

    /// No load is applied to the particles.
    fn unloaded(&self) -> bool {
        let p = &self.sim.state.particles;
        p.ext_force
            .iter()
            .chain(&p.ext_torque)
            .all(|f| *f == Vector3::zeros())
    }

    /// The next [`Pavement::advance`] only moves the clock: the specimen has been proven
    /// at rest and is still unloaded (see [`PavementParams::idle_skip`]).
    pub fn will_skip(&self) -> bool {
        self.idle == Idle::Static && self.unloaded()
    }

    /// A number that changes whenever the DEM state may have changed (a stepped
    /// interval, a restore): outputs derived at an equal version are still valid.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// DEM steps skipped so far because the unloaded specimen was at rest.
    pub fn skipped_steps(&self) -> u64 {
        self.skipped_steps
    }

    /// Surface displacement at the grid nodes of the last `set_field` (consistent
    /// interpolation of the surface particles' displacements): (ux, uy, uz) [m].
    pub fn surface_displacement(&mut self, ux: &mut [f64], uy: &mut [f64], uz: &mut [f64]) {
        if self.map.nodes() == 0 {
            ux.fill(0.0);
            uy.fill(0.0);
            uz.fill(0.0);
            return;
        }
        self.surface_centres();
        if self.attached_surface() != self.mapped {
            // a particle left the bed during the step: it no longer defines the surface
            self.build_map();
        }
        let disp: Vec<Vector3<f64>> = self
            .surface
            .iter()
            .zip(&self.centres)
            .map(|(&g, c)| c - self.initial[g as usize])
            .collect();
        let rot = vec![Vector3::zeros(); disp.len()];
        let mut out = vec![Vector3::zeros(); self.map.nodes()];
        let initial: Vec<Vector3<f64>> = self
            .surface
            .iter()
            .map(|&g| self.initial[g as usize])
            .collect();
        self.map.interpolate(&initial, &disp, &rot, &mut out);
        for (k, u) in out.iter().enumerate() {
            ux[k] = u.x;
            uy[k] = u.y;
            uz[k] = u.z;
        }
    }

    /// Force of the particles on the bottom boundary [N] (seed 000 Fig. 10).
    pub fn bottom_force(&self) -> Vector3<f64> {
        self.sim.state.walls[self.bottom_wall].force
    }

    /// Displacement of the tracked surface particle from its initial position [m]
    /// (seed 000 Fig. 12).
    pub fn tracked_displacement(&self) -> Vector3<f64> {
        self.sim.state.particles.position(self.tracked) - self.initial[self.tracked as usize]
    }

    /// Contact statistics of the current state (computed on demand).
    pub fn contact_stats(&self) -> crate::stats::ContactStats {
        crate::stats::contact_stats(&self.sim.contact_forces(), |g| self.tag_of(g))
    }

    /// Per-layer contact statistics by phase pair (computed on demand).
    pub fn layer_contact_stats(&self, layers: usize) -> Vec<crate::stats::LayerContactStats> {
        self.layer_stats_of(&self.sim.contact_forces(), layers)
    }

    /// Both contact statistics from one extraction of the contact forces.
    pub fn all_contact_stats(
        &self,
        layers: usize,
    ) -> (
        crate::stats::ContactStats,
        Vec<crate::stats::LayerContactStats>,
    ) {
        let contacts = self.sim.contact_forces();
        (
            crate::stats::contact_stats(&contacts, |g| self.tag_of(g)),
            self.layer_stats_of(&contacts, layers),
        )
    }

    /// Tag of the particle with permanent id `g`.
    fn tag_of(&self, g: u32) -> u32 {
        let p = &self.sim.state.particles;
        p.tag[p.idx(g)]
    }

    fn layer_stats_of(
        &self,
        contacts: &[dem_engine::ContactForce],
        layers: usize,
    ) -> Vec<crate::stats::LayerContactStats> {
        crate::stats::layer_contact_stats(
            contacts,
            |g| self.tag_of(g),
            |g| self.cluster.get(g as usize).copied().unwrap_or(u32::MAX),
            layers,
        )
    }

    /// Observation particles, one per layer 0..layers (seed 001 reads "the particles at
    /// the midpoint of each layer"): the particle whose initial centre is nearest to
    /// (x, y, the layer's mid-depth), x and y in the specimen frame; `None` for a layer
    /// without particles.
    pub fn probes(&self, x: f64, y: f64, layers: usize) -> Vec<Option<u32>> {
        let p = &self.sim.state.particles;
        let mut z_range = vec![(f64::INFINITY, f64::NEG_INFINITY); layers];
        for (g, r) in self.initial.iter().enumerate() {
            let l = crate::specimen::layer_of(p.tag[p.idx(g as u32)]) as usize;
            if let Some(z) = z_range.get_mut(l) {
                *z = (z.0.min(r.z), z.1.max(r.z));
            }
        }
        let mut best: Vec<Option<(u32, f64)>> = vec![None; layers];
        for (g, r) in self.initial.iter().enumerate() {
            let l = crate::specimen::layer_of(p.tag[p.idx(g as u32)]) as usize;
            let Some(b) = best.get_mut(l) else { continue };
            let target = Vector3::new(x, y, 0.5 * (z_range[l].0 + z_range[l].1));
            let d = (r - target).norm_squared();
            if b.is_none_or(|(_, db)| d < db) {
                *b = Some((g as u32, d));
            }
        }
        best.into_iter().map(|b| b.map(|(g, _)| g)).collect()
    }

    /// Velocity [m/s] and rotation rate [rad/s] of the particle with permanent id `g`.
    pub fn particle_motion(&self, g: u32) -> (Vector3<f64>, Vector3<f64>) {
        let p = &self.sim.state.particles;
        let i = p.idx(g);
        (p.vel[i], p.omega[i])
    }

    /// Per-layer motion statistics (computed on demand).
    pub fn motion_stats(&self, layers: usize) -> Vec<crate::stats::MotionStats> {
        crate::stats::motion_stats(&self.sim.state.particles, layers)
    }

    /// Writes a ParaView frame of the current particles and contacts.
    pub fn write_vtk(&self, series: &mut crate::vtk::VtkSeries) -> Result<(), String> {
        let t = self.sim.state.time;
        series.write(
            t,
            &self.sim.state.particles,
            self.reach,
            &self.initial,
            &self.sim.contact_forces(),
        )
    }

    /// Total weight of the specimen [N].
    pub fn weight(&self) -> f64 {
        self.mass() * self.sim.params().gravity.norm()
    }

    /// Total mass of the specimen [kg]: the free spheres and the clumps (a clump
    /// member's engine mass is its clump's, counted once).
    pub fn mass(&self) -> f64 {
        let st = &self.sim.state;
        let p = &st.particles;
        let free: f64 = p
            .mass
            .iter()
            .zip(&p.body)
            .filter(|(_, b)| **b == dem_engine::NO_BODY)
            .map(|(m, _)| m)
            .sum();
        free + st.clumps.iter().map(|c| c.mass).sum::<f64>()
    }

    /// Rigid clumps (coarse aggregates with [`AggregateModel::RigidClump`]; 0 otherwise).
    pub fn clumps(&self) -> usize {
        self.sim.state.clumps.len()
    }

    /// Permanent ids of the surface particles (those the load is mapped onto).
    pub fn surface_ids(&self) -> &[u32] {
        &self.surface
    }

    /// Initial centre of every particle, by permanent id [m].
    pub fn initial_positions(&self) -> &[Vector3<f64>] {
        &self.initial
    }

    /// Loaded nodes of the last `set_field` without linear-precise weights.
    pub fn couple_nodes(&self) -> usize {
        self.map.couple_nodes(&self.node_forces)
    }

    /// Moment of the last `set_field`'s node forces not passed on to the particles
    /// (see [`SurfaceMap::moment_defect`]) [N·m]; the force is always passed on exactly.
    pub fn moment_defect(&self) -> Vector3<f64> {
        let p = &self.sim.state.particles;
        let centres: Vec<Vector3<f64>> = self.surface.iter().map(|&g| p.position(g)).collect();
        self.map.moment_defect(&self.node_forces, &centres)
    }

    /// The node → particle map of the last `set_field`.
    pub fn map(&self) -> &SurfaceMap {
        &self.map
    }

    /// Particles currently asleep (0 without sleeping).
    pub fn asleep(&self) -> usize {
        self.sim.asleep_count()
    }

    /// Specimen particles left out of the model as loose chips.
    pub fn pruned(&self) -> usize {
        self.pruned
    }

    /// Intact mastic bonds between particles.
    pub fn bonds(&self) -> usize {
        self.sim
            .state
            .neighbors
            .hist
            .iter()
            .filter(|h| h.bonded)
            .count()
    }

    /// Intact bonds of particles to the bottom boundary.
    pub fn bottom_bonds(&self) -> usize {
        let nl = &self.sim.state.neighbors;
        nl.walls
            .iter()
            .filter(|w| w.w as usize == self.bottom_wall && w.h.bonded)
            .count()
    }

    /// Intact bonds per particle, by permanent id.
    pub fn bonds_per_particle(&self) -> Vec<u32> {
        let st = &self.sim.state;
        let (p, nl) = (&st.particles, &st.neighbors);
        let mut nb = vec![0u32; p.len()];
        if nl.row_start.len() != p.len() + 1 {
            return nb; // no neighbour list built yet: no bonds
        }
        for i in 0..p.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                if nl.hist[k].bonded {
                    nb[p.gid[i] as usize] += 1;
                    nb[p.gid[nl.partner[k] as usize] as usize] += 1;
                }
            }
        }
        nb
    }

    /// Snapshot for rollback.
    pub fn save(&self) -> DemState {
        self.sim.save_state()
    }

    /// Restores a snapshot.
    pub fn restore(&mut self, s: &DemState) {
        self.version += 1;
        self.sim.restore_state(s);
    }
}

/// Which particles keep at least `min_bonds` neighbours within `gap` (surface to
/// surface) among the kept ones: removes the weakest repeatedly until stable.
pub fn well_bonded(pos: &[Vector3<f64>], radius: &[f64], gap: f64, min_bonds: u32) -> Vec<bool> {
    well_bonded_groups(pos, radius, gap, min_bonds, &[])
}

/// [`well_bonded`] for rigid bodies: particles with the same `group` (not `u32::MAX`; an
/// empty slice: none) are one body, kept or left out together, whose count is the number
/// of its neighbours within `gap` in other bodies. The result (the largest set in which
/// every body has `min_bonds` such neighbours) does not depend on the removal order.
pub fn well_bonded_groups(
    pos: &[Vector3<f64>],
    radius: &[f64],
    gap: f64,
    min_bonds: u32,
    group: &[u32],
) -> Vec<bool> {
    let n = pos.len();
    // body of each particle: its group's first particle, or itself
    let mut first: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    let body: Vec<usize> = (0..n)
        .map(|i| match group.get(i) {
            Some(&g) if g != u32::MAX => *first.entry(g).or_insert(i),
            _ => i,
        })
        .collect();
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let cell = 2.0 * r_max + gap;
    let key = |c: &Vector3<f64>| {
        (
            (c.x / cell).floor() as i64,
            (c.y / cell).floor() as i64,
            (c.z / cell).floor() as i64,
        )
    };
    let mut cells: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (i, c) in pos.iter().enumerate() {
        cells.entry(key(c)).or_default().push(i);
    }
    let mut nbrs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, c) in pos.iter().enumerate() {
        let (x, y, z) = key(c);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = cells.get(&(x + dx, y + dy, z + dz)) {
                        for &j in list {
                            if body[j] != body[i]
                                && (pos[j] - c).norm() - radius[i] - radius[j] < gap
                            {
                                nbrs[body[i]].push(body[j]);
                            }
                        }
                    }
                }
            }
        }
    }
    // bodies are indexed by their first particle; the others have no links
    let mut keep = vec![true; n];
    let mut count: Vec<u32> = nbrs.iter().map(|l| l.len() as u32).collect();
    let mut queue: Vec<usize> = (0..n)
        .filter(|&i| body[i] == i && count[i] < min_bonds)
        .collect();
    while let Some(i) = queue.pop() {
        if !keep[i] {
            continue;
        }
        keep[i] = false;
        for &j in &nbrs[i] {
            if keep[j] {
                count[j] -= 1;
                if count[j] < min_bonds {
                    queue.push(j);
                }
            }
        }
    }
    (0..n).map(|i| keep[body[i]]).collect()
}

/// The rigid clumps of the aggregates: `pos`, `radius`, `tags`, `clusters` of the clump
/// members, sorted by aggregate, appended to `p` as clump members (ids in that order) with
/// the engine's radius `r + reach` (not yet marked as members: the engine's `body` is set
/// when the clumps are pushed into its state); returns the clumps in aggregate order. Mass and inertia are those of the true, touching
/// balls (the sum of spheres).
fn clump_members(
    p: &mut Particles,
    pos: &[Vector3<f64>],
    radius: &[f64],
    tags: &[u32],
    clusters: &[u32],
    reach: f64,
    density: f64,
) -> Vec<dem_engine::clump::Clump> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < pos.len() {
        let end = start
            + clusters[start..]
                .iter()
                .take_while(|&&c| c == clusters[start])
                .count();
        // The lattice balls touch exactly; shrunk by 1e-9 the mass properties take the
        // exact sum-of-spheres branch (no volume sampling) and are scaled back below.
        let shrunk: Vec<f64> = radius[start..end]
            .iter()
            .map(|r| r * (1.0 - 1e-9))
            .collect();
        let mut c = dem_engine::clump::clump_from_spheres(&pos[start..end], &shrunk, density, 16);
        let exact: f64 = radius[start..end]
            .iter()
            .map(|r| density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        c.inertia *= exact / c.mass;
        c.mass = exact;
        for k in start..end {
            let id = p.add_sphere_mass(pos[k], radius[k] + reach, exact);
            let i = p.idx(id);
            p.inv_mass[i] = 0.0;
            p.inv_inertia[i] = 0.0;
            p.tag[i] = tags[k];
            c.members.push(id);
        }
        out.push(c);
        start = end;
    }
    out
}

/// Critical step [s] of the clump members whose stiffest contact is stiffer than the law's
/// `critical_km` (bonded to another aggregate: stone on stone), by the engine's rule for
/// its other spheres: `sqrt(m / (K_m L))`, `L = 2R`, `m` the clump's point mass at the
/// member ([`Simulation::critical_mass`]), `K_m` the member's stiffest bond material.
/// Returns (step, id of the limiting member; per clump its smallest such step, infinite
/// for clumps without such members).
fn stone_critical_dt(sim: &Simulation<Law>, law: &Law, reach: f64) -> (f64, u32, Vec<f64>) {
    let st = &sim.state;
    let (p, nl) = (&st.particles, &st.neighbors);
    let floor = law.critical_km.unwrap_or(0.0);
    let mut km = vec![0.0f64; p.len()];
    // without cohesion the neighbour list is not built yet: no bonds (a cohesionless
    // rigid-clump specimen used to index past its empty row starts here)
    let rows = if nl.row_start.len() == p.len() + 1 {
        p.len()
    } else {
        0
    };
    for i in 0..rows {
        for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
            let h = &nl.hist[k];
            if h.bonded {
                let e = law.moduli(h.mat).0;
                let j = nl.partner[k] as usize;
                km[i] = km[i].max(e);
                km[j] = km[j].max(e);
            }
        }
    }
    for w in nl.walls.iter().filter(|w| w.h.bonded) {
        let i = w.p as usize;
        km[i] = km[i].max(law.moduli(w.h.mat).0);
    }
    let mut best = (f64::INFINITY, u32::MAX);
    let mut per_clump = vec![f64::INFINITY; st.clumps.len()];
    for (i, &k) in km.iter().enumerate() {
        if p.body[i] == dem_engine::NO_BODY || k <= floor {
            continue;
        }
        let m = sim.critical_mass(p.gid[i]);
        let l = 2.0 * (p.radius[i] - reach);
        let c = (m / (k * l)).sqrt();
        let b = p.body[i] as usize;
        per_clump[b] = per_clump[b].min(c);
        if c < best.0 {
            best = (c, p.gid[i]);
        }
    }
    (best.0, best.1, per_clump)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::specimen::{Kind, SpecimenSpec};

    #[test]
    fn a_torn_out_surface_particle_takes_no_load_and_leaves_the_surface() {
        let specimen = Specimen::generate(&SpecimenSpec {
            kind: Kind::Lattice,
            length: 0.08,
            width: 0.08,
            thickness: 0.03,
            r_min: 0.005,
            r_max: 0.005,
            ..SpecimenSpec::default()
        })
        .unwrap();
        let grid = Grid {
            nx: 9,
            ny: 9,
            dx: 0.005,
            dy: 0.005,
            y_centre: 0.04,
        };
        let params = PavementParams {
            gravity: false,
            ..PavementParams::default()
        };
        let mut pave = Pavement::new(&specimen, params, grid).unwrap();
        let n = grid.len();
        let (fz, zero) = (vec![-1.0; n], vec![0.0; n]);
        pave.set_field(0.04, &zero, &zero, &fz);
        let centre = Vector3::new(0.04, 0.04, 0.0);
        let k = (0..pave.surface.len())
            .min_by(|&a, &b| {
                let d = |k: usize| (pave.centres[k] - centre).xy().norm();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        assert!(pave.force[k].z < 0.0 && pave.detached_count() == 0);
        // tear it out: 2 r_max above its place
        let i = pave.sim.state.particles.idx(pave.surface[k]);
        pave.sim.state.particles.pos[i].z += 0.01;
        pave.set_field(0.04, &zero, &zero, &fz);
        assert_eq!(pave.detached_count(), 1);
        assert_eq!(pave.force[k], Vector3::zeros());
        // the load still lands in full on the particles that are in the bed
        assert!((pave.applied_force().z + n as f64).abs() < 1e-9);
        // and the surface the tire sees has no 10 mm bump: nothing else moved
        let (mut ux, mut uy, mut uz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        pave.surface_displacement(&mut ux, &mut uy, &mut uz);
        assert!(uz.iter().all(|u| u.abs() < 1e-12), "{uz:?}");
    }
}
