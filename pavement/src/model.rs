//! The pavement under a tire: a DEM specimen with Burgers contacts in a walled mould,
//! loaded by the contact-force field of the tire-frame grid, reporting the surface
//! displacement at the grid nodes and the force on the bottom boundary.
//!
//! Frames (DESIGN.md): x rolling, y lateral, z up, surface at z = 0. The grid node
//! (ix, iy) lies at x = x_w + (ix − (nx−1)/2) dx, y = y_c + (iy − (ny−1)/2) dy, index
//! iy·nx + ix; forces are those of the tire ON the pavement.

use dem_engine::contact::{Burgers, BurgersElement};
use dem_engine::{DemError, Params, Particles, Simulation, Vector3, Wall};

use crate::mapping::{SurfaceMap, surface_particles};
use crate::specimen::Specimen;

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
        }
    }
}

/// The loaded pavement.
#[derive(Debug)]
pub struct Pavement {
    sim: Simulation<Burgers>,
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
}

impl Pavement {
    /// Builds the model on a specimen in its mould (bottom and four side walls).
    pub fn new(specimen: &Specimen, params: PavementParams, grid: Grid) -> Result<Self, DemError> {
        let mut p = Particles::default();
        for ((c, r), tag) in specimen.pos.iter().zip(&specimen.radius).zip(&specimen.tag) {
            let gid = p.add_sphere(*c, *r, specimen.spec.density);
            let i = p.idx(gid);
            p.tag[i] = *tag;
        }
        let engine = Params {
            gravity: if params.gravity {
                Vector3::new(0.0, 0.0, -9.81)
            } else {
                Vector3::zeros()
            },
            dt_safety: params.dt_safety,
            threads: params.threads,
            local_damping: params.local_damping,
            ..Params::default()
        };
        let mut sim = Simulation::new(Burgers::new(params.burgers, params.nu), engine, p)?;
        let s = &specimen.spec;
        let bottom_wall = sim.add_wall(Wall::new(
            Vector3::new(0.0, 0.0, -s.thickness),
            Vector3::z(),
        ));
        sim.add_wall(Wall::new(Vector3::zeros(), Vector3::x()));
        sim.add_wall(Wall::new(Vector3::new(s.length, 0.0, 0.0), -Vector3::x()));
        sim.add_wall(Wall::new(Vector3::zeros(), Vector3::y()));
        sim.add_wall(Wall::new(Vector3::new(0.0, s.width, 0.0), -Vector3::y()));
        let surface = surface_particles(&specimen.pos, &specimen.radius, 2.0 * s.r_max, s.r_max);
        let centre = Vector3::new(0.5 * s.length, 0.5 * s.width, 0.0);
        let tracked = surface
            .iter()
            .copied()
            .min_by(|&a, &b| {
                let da = (specimen.pos[a as usize] - centre).norm_squared();
                let db = (specimen.pos[b as usize] - centre).norm_squared();
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        Ok(Pavement {
            sim,
            grid,
            surface,
            initial: specimen.pos.clone(),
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
        })
    }

    /// The DEM simulation (diagnostics, counters, contact forces).
    pub fn simulation(&self) -> &Simulation<Burgers> {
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
        // Kernel radius: 2.5 r_max reaches about five surface particles, enough for
        // linear-precision weights.
        let h = 2.5
            * self
                .sim
                .state
                .particles
                .radius
                .iter()
                .copied()
                .fold(0.0, f64::max);
        let list: Vec<u32> = (0..self.surface.len() as u32).collect();
        self.map.build(&self.nodes, &self.centres, &list, h);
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
    }

    /// Total external force currently applied to the particles [N].
    pub fn applied_force(&self) -> Vector3<f64> {
        self.sim.state.particles.ext_force.iter().sum()
    }

    /// Advances by `interval` [s] (the engine sub-steps at its stable dt).
    pub fn advance(&mut self, interval: f64) -> Result<(), DemError> {
        self.sim.advance(interval)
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
        let p = &self.sim.state.particles;
        crate::stats::contact_stats(&self.sim.contact_forces(), |g| p.tag[p.idx(g)])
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
            &self.initial,
            &self.sim.contact_forces(),
        )
    }

    /// Total weight of the specimen [N].
    pub fn weight(&self) -> f64 {
        let p = &self.sim.state.particles;
        p.mass.iter().sum::<f64>() * self.sim.params().gravity.norm()
    }

    /// Snapshot for rollback.
    pub fn save(
        &self,
    ) -> dem_engine::State<<Burgers as dem_engine::contact::ContactModel>::History> {
        self.sim.save_state()
    }

    /// Restores a snapshot.
    pub fn restore(
        &mut self,
        s: &dem_engine::State<<Burgers as dem_engine::contact::ContactModel>::History>,
    ) {
        self.sim.restore_state(s);
    }
}
