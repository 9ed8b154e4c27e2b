//! Rolling resistance: the elastic–plastic spring–dashpot model without dashpot ("type A"
//! of Ai et al. 2011, LIGGGHTS `rolling_friction epsd2`) added to any contact law.
//!
//! Per contact a rolling moment `M_r` (history, in the tangent plane) is loaded by the
//! relative rolling rotation and capped:
//! `M_r ← M_r − k_r ω_r dt`, `ω_r = (ω_i − ω_j) − ((ω_i − ω_j)·n) n`,
//! `k_r = 2.25 k_n μ_r² R*²` with the secant normal stiffness `k_n = F_n/δ`,
//! `|M_r| ≤ μ_r R* F_n`. The moment acts on i, the opposite on j (walls: on the sphere).
//! While a sphere rolls the moment sits at its cap, so a sphere rolling on a plane
//! decelerates at `a = μ_r R* F_n / ((I/R + m R))`; at rest the spring holds it
//! (no creep), unlike a purely viscous rolling law.

use super::lanes::{PairForce2, PairGeom2};
use super::{ContactModel, History, LawConsts, PairForce, PairGeom};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// History of a contact with rolling resistance: the inner law's history and the rolling
/// moment `M_r` on i (N·m).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "H: Serialize",
    deserialize = "H: serde::de::DeserializeOwned"
))]
pub struct RollingState<H> {
    /// history of the inner contact law
    pub inner: H,
    /// rolling moment on sphere i (N·m)
    pub mr: Vector3<f64>,
}

impl<H: History> History for RollingState<H> {
    #[inline]
    fn project(&mut self, n: &Vector3<f64>) {
        self.inner.project(n);
        self.mr.project(n);
    }
}

/// A contact law `inner` with rolling resistance coefficient `mu_r` (-).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RollingResistance<M> {
    /// the contact law for forces
    pub inner: M,
    /// rolling resistance coefficient μ_r (-): `|M_r| ≤ μ_r R* F_n`
    pub mu_r: f64,
}

impl<M: ContactModel> RollingResistance<M> {
    /// `inner` with rolling resistance `mu_r`.
    pub fn new(inner: M, mu_r: f64) -> Self {
        Self { inner, mu_r }
    }
}

impl<M: ContactModel> ContactModel for RollingResistance<M> {
    type History = RollingState<M::History>;
    const ROLLING: bool = true;

    #[inline(always)]
    fn force(&self, g: &PairGeom, h: &mut Self::History, dt: f64) -> PairForce {
        self.inner.force(g, &mut h.inner, dt)
    }

    fn law_consts(&self) -> LawConsts {
        self.inner.law_consts()
    }

    fn law_consts_dt(&self, dt: f64) -> LawConsts {
        self.inner.law_consts_dt(dt)
    }

    #[inline(always)]
    fn force_with(
        &self,
        g: &PairGeom,
        h: &mut Self::History,
        dt: f64,
        lc: &LawConsts,
    ) -> PairForce {
        self.inner.force_with(g, &mut h.inner, dt, lc)
    }

    #[inline(always)]
    fn force2(
        &self,
        g: &PairGeom2,
        h: &mut [Self::History; 2],
        dt: f64,
        lc: &LawConsts,
    ) -> PairForce2 {
        let mut hi = [h[0].inner, h[1].inner];
        let out = self.inner.force2(g, &mut hi, dt, lc);
        for (l, hl) in h.iter_mut().enumerate() {
            hl.inner = hi[l];
            hl.mr.project(&g.normal.lane(l));
        }
        out
    }

    #[inline]
    fn rolling_moment(
        &self,
        g: &PairGeom,
        fn_: f64,
        w_rel: &Vector3<f64>,
        h: &mut Self::History,
        dt: f64,
    ) -> Vector3<f64> {
        let n = &g.normal;
        let wr = w_rel - n * n.dot(w_rel);
        let kn = if g.overlap > 0.0 {
            fn_.max(0.0) / g.overlap
        } else {
            0.0
        };
        let kr = 2.25 * kn * self.mu_r * self.mu_r * g.r_eff * g.r_eff;
        h.mr -= wr * (kr * dt);
        let mmax = self.mu_r * g.r_eff * fn_.max(0.0);
        let m2 = h.mr.norm_squared();
        if m2 > mmax * mmax {
            h.mr *= if m2 > 0.0 { mmax / m2.sqrt() } else { 0.0 };
        }
        h.mr
    }

    fn elastic_energy(&self, g: &PairGeom, h: &Self::History) -> f64 {
        self.inner.elastic_energy(g, &h.inner)
    }

    fn critical_dt(&self, r: f64, m: f64) -> f64 {
        self.inner.critical_dt(r, m)
    }

    fn dt_limit_factor(&self) -> f64 {
        self.inner.dt_limit_factor()
    }

    fn lever_arm(&self, r: f64) -> f64 {
        self.inner.lever_arm(r)
    }
}
