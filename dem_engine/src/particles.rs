//! Particle storage (structure of arrays) and the builder used to create particle sets.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Marker for "not part of a clump" in [`Particles::body`].
pub const NO_BODY: u32 = u32::MAX;

/// Spheres as a structure of arrays. Index `i` is the *local* index, which changes when the
/// engine reorders particles along the cell list; `gid[i]` is the permanent id given at creation
/// (0..n in creation order). Use [`Particles::local_of`] to find a particle by id.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Particles {
    /// permanent id of the particle at local index i
    pub gid: Vec<u32>,
    /// centre position (m)
    pub pos: Vec<Vector3<f64>>,
    /// translational velocity (m/s)
    pub vel: Vec<Vector3<f64>>,
    /// angular velocity (rad/s)
    pub omega: Vec<Vector3<f64>>,
    /// total force of the last force evaluation (N), gravity and external included
    pub force: Vec<Vector3<f64>>,
    /// total torque of the last force evaluation (N·m)
    pub torque: Vec<Vector3<f64>>,
    /// constant external force added every step (N), e.g. a load applied by a master
    pub ext_force: Vec<Vector3<f64>>,
    /// constant external torque added every step (N·m)
    pub ext_torque: Vec<Vector3<f64>>,
    /// radius (m)
    pub radius: Vec<f64>,
    /// mass (kg); for clump members the mass of the whole clump (used in contact damping)
    pub mass: Vec<f64>,
    /// 1/mass (1/kg); 0 for fixed or velocity-driven particles
    pub inv_mass: Vec<f64>,
    /// 1/moment of inertia (1/(kg·m²)); 0 for fixed rotation
    pub inv_inertia: Vec<f64>,
    /// clump index or [`NO_BODY`]
    pub body: Vec<u32>,
    /// material / group tag chosen by the user (not used by the kernel)
    pub tag: Vec<u32>,
    /// local index of each permanent id
    pub local_of: Vec<u32>,
    /// orientation (body → world) of each sphere; integrated only with
    /// `Params::track_orientation`
    #[serde(default)]
    pub orient: Vec<UnitQuaternion<f64>>,
    /// sleep state (see `Params::sleep`): 1 = asleep (not integrated, its contacts with
    /// other sleepers and static walls frozen), 0 = awake
    #[serde(default)]
    pub asleep: Vec<u8>,
    /// consecutive quiet steps of an awake particle (sleep criterion)
    #[serde(default)]
    pub quiet: Vec<u32>,
    /// force of the frozen (not evaluated) contacts of a sleeping particle (N)
    #[serde(default)]
    pub frozen_force: Vec<Vector3<f64>>,
    /// torque of the frozen contacts of a sleeping particle (N·m)
    #[serde(default)]
    pub frozen_torque: Vec<Vector3<f64>>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Add a free sphere of density `rho` (kg/m³); returns its permanent id.
    pub fn add_sphere(&mut self, pos: Vector3<f64>, radius: f64, rho: f64) -> u32 {
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.add_sphere_mass(pos, radius, m)
    }

    /// Add a free sphere of given mass (kg); the moment of inertia is 2/5 m R².
    pub fn add_sphere_mass(&mut self, pos: Vector3<f64>, radius: f64, mass: f64) -> u32 {
        let id = self.pos.len() as u32;
        self.gid.push(id);
        self.pos.push(pos);
        self.vel.push(Vector3::zeros());
        self.omega.push(Vector3::zeros());
        self.force.push(Vector3::zeros());
        self.torque.push(Vector3::zeros());
        self.ext_force.push(Vector3::zeros());
        self.ext_torque.push(Vector3::zeros());
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass
            .push(if mass > 0.0 { 1.0 / mass } else { 0.0 });
        let inertia = 0.4 * mass * radius * radius;
        self.inv_inertia
            .push(if inertia > 0.0 { 1.0 / inertia } else { 0.0 });
        self.body.push(NO_BODY);
        self.tag.push(0);
        self.local_of.push(id);
        self.orient.push(UnitQuaternion::identity());
        if self.asleep.len() == id as usize {
            self.asleep.push(0);
            self.quiet.push(0);
            self.frozen_force.push(Vector3::zeros());
            self.frozen_torque.push(Vector3::zeros());
        }
        self.ensure_sleep_arrays();
        id
    }

    /// Give the sleep arrays the particle count; when they do not match (e.g. a state
    /// written before sleeping existed) every particle is made awake with nothing frozen.
    pub fn ensure_sleep_arrays(&mut self) {
        let n = self.pos.len();
        if self.asleep.len() != n
            || self.quiet.len() != n
            || self.frozen_force.len() != n
            || self.frozen_torque.len() != n
        {
            self.asleep = vec![0; n];
            self.quiet = vec![0; n];
            self.frozen_force = vec![Vector3::zeros(); n];
            self.frozen_torque = vec![Vector3::zeros(); n];
        }
    }

    /// True if particle `gid` is asleep.
    pub fn is_asleep(&self, gid: u32) -> bool {
        self.asleep.get(self.idx(gid)).is_some_and(|&s| s != 0)
    }

    /// Local index of permanent id `gid`.
    #[inline]
    pub fn idx(&self, gid: u32) -> usize {
        self.local_of[gid as usize] as usize
    }

    /// Make particle `gid` kinematically driven: it keeps the velocity and angular velocity
    /// it has (set them with [`Particles::set_velocity`]); forces do not move it.
    pub fn fix(&mut self, gid: u32) {
        let i = self.idx(gid);
        self.inv_mass[i] = 0.0;
        self.inv_inertia[i] = 0.0;
    }

    /// Set velocity and angular velocity of particle `gid`.
    pub fn set_velocity(&mut self, gid: u32, v: Vector3<f64>, w: Vector3<f64>) {
        let i = self.idx(gid);
        self.vel[i] = v;
        self.omega[i] = w;
    }

    /// Position of particle `gid`.
    pub fn position(&self, gid: u32) -> Vector3<f64> {
        self.pos[self.idx(gid)]
    }
    /// Velocity of particle `gid`.
    pub fn velocity(&self, gid: u32) -> Vector3<f64> {
        self.vel[self.idx(gid)]
    }

    /// Apply a permutation: new local index k takes old local index `order[k]`.
    pub(crate) fn permute(
        &mut self,
        order: &[u32],
        tmp_v: &mut Vec<Vector3<f64>>,
        tmp_s: &mut Vec<f64>,
        tmp_u: &mut Vec<u32>,
        tmp_q: &mut Vec<UnitQuaternion<f64>>,
    ) {
        fn pv(a: &mut Vec<Vector3<f64>>, order: &[u32], tmp: &mut Vec<Vector3<f64>>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&o| a[o as usize]));
            std::mem::swap(a, tmp);
        }
        fn ps(a: &mut Vec<f64>, order: &[u32], tmp: &mut Vec<f64>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&o| a[o as usize]));
            std::mem::swap(a, tmp);
        }
        fn pu(a: &mut Vec<u32>, order: &[u32], tmp: &mut Vec<u32>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&o| a[o as usize]));
            std::mem::swap(a, tmp);
        }
        pv(&mut self.pos, order, tmp_v);
        pv(&mut self.vel, order, tmp_v);
        pv(&mut self.omega, order, tmp_v);
        pv(&mut self.force, order, tmp_v);
        pv(&mut self.torque, order, tmp_v);
        pv(&mut self.ext_force, order, tmp_v);
        pv(&mut self.ext_torque, order, tmp_v);
        ps(&mut self.radius, order, tmp_s);
        ps(&mut self.mass, order, tmp_s);
        ps(&mut self.inv_mass, order, tmp_s);
        ps(&mut self.inv_inertia, order, tmp_s);
        pu(&mut self.gid, order, tmp_u);
        pu(&mut self.body, order, tmp_u);
        pu(&mut self.tag, order, tmp_u);
        self.ensure_sleep_arrays();
        pv(&mut self.frozen_force, order, tmp_v);
        pv(&mut self.frozen_torque, order, tmp_v);
        pu(&mut self.quiet, order, tmp_u);
        {
            tmp_u.clear();
            tmp_u.extend(order.iter().map(|&o| self.asleep[o as usize] as u32));
            for (a, &t) in self.asleep.iter_mut().zip(tmp_u.iter()) {
                *a = t as u8;
            }
        }
        if self.orient.len() == order.len() {
            tmp_q.clear();
            tmp_q.extend(order.iter().map(|&k| self.orient[k as usize]));
            std::mem::swap(&mut self.orient, tmp_q);
        }
        for (i, &g) in self.gid.iter().enumerate() {
            self.local_of[g as usize] = i as u32;
        }
    }
}
