//! Contact laws, composed from small traits as in LAMMPS `pair granular`:
//! a [`NormalLaw`] (elastic normal force), a [`DampingLaw`] (normal/tangential dashpot
//! coefficient), a [`TangentialLaw`] (tangential spring + Coulomb cap). [`Granular`] composes
//! the three into a [`ContactModel`]. [`Burgers`] is a complete viscoelastic
//! [`ContactModel`] of its own; bonds ([`crate::bond`]) act in parallel with any model.
//!
//! Sign conventions used everywhere: `n` is the unit vector from particle i to particle j
//! (for a wall: from the particle *into* the wall), overlap `δ = R_i + R_j − |x_j − x_i| > 0`
//! in contact, `v_n = (v_rel · n)` with `v_rel` the velocity of j's contact point relative
//! to i's (negative when approaching, so `δ̇ = −v_n`), `v_t` its tangential part. A
//! [`PairForce`] holds the normal force magnitude `f_n` (compression positive) and the
//! tangential force `f_t` acting on i. The force on i is `−f_n n + f_t`, on j the opposite.

mod burgers;
mod granular;
pub mod lanes;
mod rolling;

pub use burgers::{Burgers, BurgersElement, BurgersState};
pub use granular::{
    Frictionless, Granular, Hertz, HertzMindlin, Hooke, LinearSpringDashpot, Mindlin, NoDamping,
    Restitution, TangentialSpring,
};
pub use rolling::{RollingResistance, RollingState};

use lanes::{PairForce2, PairGeom2};
use nalgebra::Vector3;
use serde::{Serialize, de::DeserializeOwned};

/// Geometry and kinematics of one contact, computed by the engine.
#[derive(Debug, Clone, Copy)]
pub struct PairGeom {
    /// unit normal from i to j (for walls: from the sphere into the wall)
    pub normal: Vector3<f64>,
    /// overlap δ (m), positive in contact
    pub overlap: f64,
    /// effective radius R* = R_i R_j / (R_i + R_j) (m); R_i for a wall
    pub r_eff: f64,
    /// effective mass m* = m_i m_j / (m_i + m_j) (kg); m_i for a wall or a fixed partner
    pub m_eff: f64,
    /// contact length L = R_i + R_j (m); 2 R_i for a wall (used by Burgers' E·L conversion)
    pub length: f64,
    /// normal relative velocity v_rel·n (m/s), negative when approaching
    pub vn: f64,
    /// tangential relative velocity at the contact point (m/s)
    pub vt: Vector3<f64>,
}

/// Force of one contact: normal magnitude (compression positive) and tangential force on i.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce {
    /// normal force (N), positive = repulsive
    pub fn_: f64,
    /// tangential force on particle i (N)
    pub ft: Vector3<f64>,
}

/// Per-contact history that the engine preserves across neighbour-list rebuilds and
/// particle reorderings and resets when the contact opens.
pub trait History:
    Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + Serialize + DeserializeOwned + 'static
{
    /// Rotate vector-valued state onto the current tangent plane (called before use).
    fn project(&mut self, n: &Vector3<f64>);
}

impl History for Vector3<f64> {
    /// Remove the normal component and restore the magnitude (LIGGGHTS/LAMMPS convention).
    /// When the removed part is tiny, `(ξ·n)² ≤ 1e-12 |ξ|²` (the normal turned by less than
    /// 1e-6 rad since the last step, the usual case in dense packings), the rescale
    /// `sqrt(|ξ|²/(|ξ|² − (ξ·n)²))` differs from 1 by less than 5e-13 and is skipped: this
    /// takes a division and a square root off the critical path of every sticking contact.
    #[inline]
    fn project(&mut self, n: &Vector3<f64>) {
        let dn = n.dot(self);
        let q = dn * dn;
        let m2 = self.norm_squared();
        *self -= *n * dn;
        if q > 1e-12 * m2 {
            let p2 = m2 - q;
            if p2 > 0.0 {
                *self *= (m2 / p2).sqrt();
            }
        }
    }
}

/// Constants of a contact law computed once per force evaluation and handed to every
/// contact ([`ContactModel::force_with`]), so that the contact loop does no per-law
/// divisions or square roots of constants.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LawConsts {
    /// law-defined values
    pub c: [f64; 12],
}

/// A complete contact law used by the engine for sphere–sphere and sphere–wall contacts.
pub trait ContactModel: Send + Sync + std::fmt::Debug + Clone {
    /// Contact history type (tangential spring, internal viscoelastic state, ...).
    type History: History;

    /// Force of a closed contact (overlap > 0). `h` is the history (already projected on
    /// the tangent plane by the engine); `dt` the time step (s).
    fn force(&self, g: &PairGeom, h: &mut Self::History, dt: f64) -> PairForce;

    /// True for laws with a rolling moment ([`ContactModel::rolling_moment`]); default false.
    const ROLLING: bool = false;

    /// Rolling moment on i (N·m) of a closed contact with normal force `fn_` (N) and
    /// relative angular velocity `w_rel = ω_i − ω_j` (rad/s; `ω_i` for a wall), called by
    /// the engine after the force when [`ContactModel::ROLLING`] is true; default zero.
    #[inline(always)]
    fn rolling_moment(
        &self,
        _g: &PairGeom,
        _fn: f64,
        _w_rel: &Vector3<f64>,
        _h: &mut Self::History,
        _dt: f64,
    ) -> Vector3<f64> {
        Vector3::zeros()
    }

    /// Constants for [`ContactModel::force_with`]; default all zero.
    fn law_consts(&self) -> LawConsts {
        LawConsts::default()
    }

    /// Constants for [`ContactModel::force_with`] at time step `dt` (the engine calls this
    /// once per force evaluation); default [`ContactModel::law_consts`].
    fn law_consts_dt(&self, _dt: f64) -> LawConsts {
        self.law_consts()
    }

    /// [`ContactModel::force`] with the constants of [`ContactModel::law_consts`] (the
    /// engine's kernel calls this); the default ignores them.
    #[inline(always)]
    fn force_with(
        &self,
        g: &PairGeom,
        h: &mut Self::History,
        dt: f64,
        _lc: &LawConsts,
    ) -> PairForce {
        self.force(g, h, dt)
    }

    /// Two closed contacts at once (the engine's kernel works in lane pairs, see
    /// [`lanes`]). Unlike [`ContactModel::force`], the histories are *not* yet projected:
    /// this method projects them onto the current tangent planes first. The default does
    /// both contacts one after the other with the scalar methods; laws override it with
    /// lane arithmetic.
    #[inline(always)]
    fn force2(
        &self,
        g: &PairGeom2,
        h: &mut [Self::History; 2],
        dt: f64,
        lc: &LawConsts,
    ) -> PairForce2 {
        let mut out = PairForce2::default();
        for (l, hl) in h.iter_mut().enumerate() {
            let gl = g.lane(l);
            hl.project(&gl.normal);
            let f = self.force_with(&gl, hl, dt, lc);
            out.fn_.0[l] = f.fn_;
            out.ft.x.0[l] = f.ft.x;
            out.ft.y.0[l] = f.ft.y;
            out.ft.z.0[l] = f.ft.z;
        }
        out
    }

    /// Stored elastic energy of the contact (J); used by energy diagnostics.
    fn elastic_energy(&self, g: &PairGeom, h: &Self::History) -> f64;

    /// Critical time step (s) of a particle of radius `r` (m) and mass `m` (kg) in contact
    /// with an identical particle: the Rayleigh time for Hertzian laws, `sqrt(m / k)` for
    /// laws with a constant stiffness k.
    fn critical_dt(&self, r: f64, m: f64) -> f64;

    /// Largest time step accepted, as a multiple of [`ContactModel::critical_dt`].
    fn dt_limit_factor(&self) -> f64 {
        1.0
    }

    /// Lever arm (m) of a contact's tangential force on a sphere of engine radius `r`
    /// touching a neighbour at rest: the distance from its centre to the contact point
    /// (`r − overlap/2` in the force kernels). [`crate::Simulation::critical_mass`] takes
    /// a clump member's tangential mobility there. Default `r` (contacts start when the
    /// spheres touch); a law whose spheres are inflated by a bonding reach, so that its
    /// resting contacts overlap by about twice the reach, returns the true radius
    /// `r − reach`.
    fn lever_arm(&self, r: f64) -> f64 {
        r
    }
}
