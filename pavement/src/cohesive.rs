//! Cohesive Burgers contact: the asphalt mastic between particles that were bonded when the
//! specimen was made holds tension as well as compression (seed 000's Burgers model acting
//! on bonded contacts, as PFC's Burgers model does), with PFC-style bond strength.
//!
//! The engine evaluates a contact law only while two spheres overlap. To let a bonded pair
//! pull apart, every sphere is given to the engine with its radius *inflated* by a fixed
//! `reach` a (m); the law subtracts it again, so it sees the true overlap
//! `δ = δ_engine − 2a` (pairs) or `δ_engine − a` (walls) and the true contact length
//! `L = L_engine − 2a`. Inflating additively keeps the engine's torque lever arms
//! `R_i − δ_engine/2 = R_i,true − δ/2` exact. Walls are told apart from pairs by the
//! engine's geometry: `R* = L/2` for a wall, `R* ≤ L/4` for a pair.
//!
//! State per contact: the Burgers state (normal and shear) and a `bonded` flag. Pairs within
//! a gap `g_b` when the model is built are flagged bonded by [`crate::model::Pavement`]
//! (writing the engine's per-pair history once); the engine keeps a history while the
//! inflated spheres overlap and resets it to the default (unbonded) when they separate, so a
//! bond is lost for good once the true gap exceeds 2a, or when its strength is exceeded.
//!
//! - **Bonded** contacts: Burgers in normal and shear in tension and compression; the bond
//!   breaks when `σ = −F_n/A ≥ σ_c` or `τ = |F_s|/A ≥ τ_c`, `A = π (λ min(R_i, R_j))²`
//!   (PFC parallel bond stresses without the moment terms; seed 002 Table 3:
//!   σ_c = τ_c = 1.2 MPa for the mastic). A broken bond becomes an unbonded contact.
//! - **Unbonded** contacts (new ones, broken bonds, walls): Burgers in compression only,
//!   starting from zero when the true spheres touch; the normal force is clamped at zero
//!   (no tension) and the shear force by Coulomb `|F_s| ≤ μ F_n`.
//!
//! The Burgers update is dem_engine's central-difference (trapezoidal) scheme with the
//! per-contact constants `K = E·L`, `C = η·L` (continuum → contact, see dem_engine README).

use dem_engine::Vector3;
use dem_engine::contact::lanes::{F2, M2, PairForce2, PairGeom2, V2};
use dem_engine::contact::{
    BurgersElement, BurgersState, ContactModel, History, LawConsts, PairForce, PairGeom,
};
use serde::{Deserialize, Serialize};

/// Bond strength (PFC parallel-bond stresses, no moment terms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BondStrength {
    /// Tensile strength σ_c [Pa] (seed 002 Table 3: 1.2 MPa).
    pub sigma_c: f64,
    /// Shear strength τ_c [Pa] (seed 002 Table 3: 1.2 MPa).
    pub tau_c: f64,
    /// Bond radius multiplier λ: `R̄ = λ min(R_i, R_j)` (PFC default 1).
    pub radius_mult: f64,
}

impl BondStrength {
    /// Seed 002 Table 3 (pb_nstr = pb_sstr = 1.2 MPa; the mastic's tensile strength at 15 °C).
    pub const SEED_002: Self = Self {
        sigma_c: 1.2e6,
        tau_c: 1.2e6,
        radius_mult: 1.0,
    };
}

impl BondStrength {
    /// Seed 001 Table 3, upper layer (AC-13): normal strength 5 MPa, cohesion 6 MPa.
    pub const SEED_001_UPPER: Self = Self {
        sigma_c: 5e6,
        tau_c: 6e6,
        radius_mult: 1.0,
    };
}

/// Per-contact state: Burgers state plus the bond flag and the bond's material.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CohesiveState {
    /// Burgers element state (normal force, Kelvin displacement, shear force, shear Kelvin).
    pub b: BurgersState,
    /// True for a pair bonded at specimen creation whose bond is intact.
    pub bonded: bool,
    /// Index of the bond's material in [`CohesiveBurgers::extra`] plus one (0: the main
    /// material). Unbonded contacts use the main material.
    #[serde(default)]
    pub mat: u8,
}

/// A further bond material (layered specimens: per layer and phase pair).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BondMaterial {
    /// Continuum Burgers constants, normal (elastic: Cm, Kk, Ck = 1e20).
    pub normal: BurgersElement,
    /// Shear constants.
    pub shear: BurgersElement,
    /// Strength (`None`: unbreakable).
    pub strength: Option<BondStrength>,
}

impl BondMaterial {
    /// A linear-elastic bond of modulus `e` (Burgers with no creep and no delay), shear
    /// through `nu`.
    pub fn elastic(e: f64, nu: f64, strength: Option<BondStrength>) -> Self {
        let normal = BurgersElement {
            km: e,
            cm: 1e20,
            kk: 1e20,
            ck: 1e20,
        };
        BondMaterial {
            normal,
            shear: normal.scaled(1.0 / (2.0 * (1.0 + nu))),
            strength,
        }
    }
}

impl History for CohesiveState {
    #[inline]
    fn project(&mut self, n: &Vector3<f64>) {
        self.b.project(n);
    }
}

/// Burgers contact acting in tension on bonded pairs (see module docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CohesiveBurgers {
    /// Continuum Burgers constants, normal direction.
    pub normal: BurgersElement,
    /// Continuum Burgers constants, shear (`normal / (2(1+ν))`).
    pub shear: BurgersElement,
    /// Radius inflation a [m] the engine's spheres carry (0 without cohesion).
    pub reach: f64,
    /// Coulomb friction of unbonded contacts (infinite: no slip).
    pub friction: f64,
    /// Bond strength; `None`: bonds never break by stress.
    pub strength: Option<BondStrength>,
    /// Further bond materials (`CohesiveState::mat` = index + 1).
    pub extra: Vec<BondMaterial>,
    /// Modulus [Pa] that bounds [`ContactModel::critical_dt`]: `None` (default) takes the
    /// stiffest material for every sphere; with rigid aggregate clumps the model sets the
    /// stiffest material a free sphere can meet (its mastic) and bounds the clumps' step
    /// itself (`Pavement`: clump mass against the stiffness of its contacts).
    #[serde(default)]
    pub critical_km: Option<f64>,
}

impl CohesiveBurgers {
    /// Normal constants `e`, shear through Poisson ratio `nu`.
    pub fn new(
        e: BurgersElement,
        nu: f64,
        reach: f64,
        friction: f64,
        strength: Option<BondStrength>,
    ) -> Self {
        Self {
            normal: e,
            shear: e.scaled(1.0 / (2.0 * (1.0 + nu))),
            reach,
            friction,
            strength,
            extra: Vec::new(),
            critical_km: None,
        }
    }

    /// Normal Maxwell modulus Km of the stiffest material [Pa].
    pub fn stiffest_km(&self) -> f64 {
        self.extra
            .iter()
            .map(|x| x.normal.km)
            .fold(self.normal.km, f64::max)
    }

    /// Instantaneous (Maxwell) normal and shear moduli [Pa] of material `mat`
    /// (`CohesiveState::mat`; 0: the main material).
    pub fn moduli(&self, mat: u8) -> (f64, f64) {
        match mat {
            0 => (self.normal.km, self.shear.km),
            k => {
                let m = &self.extra[k as usize - 1];
                (m.normal.km, m.shear.km)
            }
        }
    }

    /// The constants of a contact's material: (normal, shear, strength).
    #[inline]
    fn material(
        &self,
        h: &CohesiveState,
    ) -> (&BurgersElement, &BurgersElement, Option<&BondStrength>) {
        match h.mat {
            0 => (&self.normal, &self.shear, self.strength.as_ref()),
            k => {
                let m = &self.extra[k as usize - 1];
                (&m.normal, &m.shear, m.strength.as_ref())
            }
        }
    }

    /// True overlap, true contact length and whether `g` is a wall contact.
    #[inline]
    fn true_geometry(&self, g: &PairGeom) -> (f64, f64, bool) {
        let wall = g.r_eff > 0.375 * g.length;
        let a = self.reach;
        let ov = g.overlap - if wall { a } else { 2.0 * a };
        (ov, g.length - 2.0 * a, wall)
    }

    /// Smaller true radius of a pair from the engine's (inflated) R* and L.
    #[inline]
    fn min_radius(&self, g: &PairGeom) -> f64 {
        // R_i R_j = R* L, R_i + R_j = L  →  R_min = (L − sqrt(L² − 4 R* L)) / 2
        let l = g.length;
        let disc = (l * l - 4.0 * g.r_eff * l).max(0.0);
        0.5 * (l - disc.sqrt()) - self.reach
    }
}

/// Lane-wise `!a`.
#[inline(always)]
fn not(a: M2) -> M2 {
    M2([!a.0[0], !a.0[1]])
}

/// Mask from two bools.
#[inline(always)]
fn mask2(a: bool, b: bool) -> M2 {
    M2([(a as u64).wrapping_neg(), (b as u64).wrapping_neg()])
}

/// Four constants of a Burgers element per lane.
#[derive(Clone, Copy)]
struct Element2 {
    km: F2,
    cm: F2,
    kk: F2,
    ck: F2,
}

impl Element2 {
    #[inline(always)]
    fn of(e0: &BurgersElement, e1: &BurgersElement) -> Self {
        Self {
            km: F2::new(e0.km, e1.km),
            cm: F2::new(e0.cm, e1.cm),
            kk: F2::new(e0.kk, e1.kk),
            ck: F2::new(e0.ck, e1.ck),
        }
    }
    /// [`BurgersElement::scaled`] per lane.
    #[inline(always)]
    fn scaled(&self, s: F2) -> Self {
        Self {
            km: self.km * s,
            cm: self.cm * s,
            kk: self.kk * s,
            ck: self.ck * s,
        }
    }
}

/// [`coeffs`] per lane (the same operations in the same order).
#[inline(always)]
fn coeffs2(e: &Element2, dt: F2) -> (F2, F2, F2, F2) {
    let one = F2::splat(1.0);
    let two = F2::splat(2.0);
    let a = one + e.kk * dt / (two * e.ck);
    let b = one - e.kk * dt / (two * e.ck);
    let x = dt / (two * e.ck * a);
    (
        a,
        b,
        one / e.km + dt / (two * e.cm) + x,
        one / e.km - dt / (two * e.cm) - x,
    )
}

/// Trapezoidal Burgers coefficients (as dem_engine): `(A, B, C, D)`.
#[inline]
fn coeffs(e: &BurgersElement, dt: f64) -> (f64, f64, f64, f64) {
    let a = 1.0 + e.kk * dt / (2.0 * e.ck);
    let b = 1.0 - e.kk * dt / (2.0 * e.ck);
    let x = dt / (2.0 * e.ck * a);
    (
        a,
        b,
        1.0 / e.km + dt / (2.0 * e.cm) + x,
        1.0 / e.km - dt / (2.0 * e.cm) - x,
    )
}

impl ContactModel for CohesiveBurgers {
    type History = CohesiveState;

    #[inline]
    fn force(&self, g: &PairGeom, h: &mut CohesiveState, dt: f64) -> PairForce {
        let (ov, l, _wall) = self.true_geometry(g);
        if !h.bonded && ov <= 0.0 {
            // Within reach but not touching, and no mastic bridge: no force.
            if h.b != BurgersState::default() {
                h.b = BurgersState::default();
            }
            return PairForce::default();
        }
        let (normal, shear, strength) = self.material(h);
        let en = normal.scaled(l);
        let (a, b, c, d) = coeffs(&en, dt);
        let du = -g.vn * dt;
        let f_old = h.b.fn_;
        let mut f_new = (du - (b / a - 1.0) * h.b.uk_n + d * f_old) / c;
        if !h.bonded && f_new < 0.0 {
            f_new = 0.0;
        }
        h.b.uk_n = (b * h.b.uk_n + dt / (2.0 * en.ck) * (f_new + f_old)) / a;
        h.b.fn_ = f_new;

        let es = shear.scaled(l);
        let (a, b, c, d) = coeffs(&es, dt);
        let fs_old = h.b.fs;
        let mut fs = (g.vt * dt - h.b.uk_s * (b / a - 1.0) + fs_old * d) / c;
        if !h.bonded {
            let cap = self.friction * f_new;
            let m = fs.norm();
            if m > cap && m > 0.0 {
                fs *= cap / m;
            }
        }
        h.b.uk_s = (h.b.uk_s * b + (fs + fs_old) * (dt / (2.0 * es.ck))) / a;
        h.b.fs = fs;

        if h.bonded
            && let Some(s) = strength
        {
            let r = s.radius_mult * self.min_radius(g);
            let area = std::f64::consts::PI * r * r;
            let sigma = -f_new / area;
            let tau = fs.norm() / area;
            if sigma >= s.sigma_c || tau >= s.tau_c {
                // The mastic bridge fails: from now on an unbonded contact, starting from
                // rest (it carries compression again once the true spheres touch).
                *h = CohesiveState::default();
                return PairForce::default();
            }
        }
        PairForce { fn_: f_new, ft: fs }
    }

    /// Two contacts in lane arithmetic: bitwise the same forces and states as
    /// [`CohesiveBurgers::force`] on each lane after projecting its history (the default
    /// `force2`), with the twenty divisions of a contact done two at a time. Branches of the
    /// scalar law are lane masks (both sides computed, one selected); the bond-breaking
    /// test is evaluated per lane.
    #[inline(always)]
    fn force2(
        &self,
        g: &PairGeom2,
        h: &mut [CohesiveState; 2],
        dt: f64,
        _lc: &LawConsts,
    ) -> PairForce2 {
        for (l, hl) in h.iter_mut().enumerate() {
            hl.project(&g.normal.lane(l));
        }
        let dt2 = F2::splat(dt);
        let reach = F2::splat(self.reach);
        // true geometry
        let wall = g.r_eff.gt(g.length * 0.375);
        let ov = g.overlap - F2::select(wall, reach, reach * 2.0);
        let l = g.length - reach * 2.0;
        let bonded = mask2(h[0].bonded, h[1].bonded);
        let z = F2::splat(0.0);
        // not bonded and not touching (`ov <= 0`, false for NaN as in the scalar law): no
        // force, state reset
        let idle = not(bonded).and(z.ge(ov));
        let (m0, m1) = (self.material(&h[0]), self.material(&h[1]));
        // normal
        let en = Element2::of(m0.0, m1.0).scaled(l);
        let (a, b, c, d) = coeffs2(&en, dt2);
        let du = -g.vn * dt2;
        let f_old = F2::new(h[0].b.fn_, h[1].b.fn_);
        let uk_n = F2::new(h[0].b.uk_n, h[1].b.uk_n);
        let mut f_new = (du - (b / a - F2::splat(1.0)) * uk_n + d * f_old) / c;
        // unbonded: no tension (`f_new < 0`)
        f_new = F2::select(not(bonded).and(z.gt(f_new)), z, f_new);
        let uk_n = (b * uk_n + dt2 / (F2::splat(2.0) * en.ck) * (f_new + f_old)) / a;
        // shear
        let es = Element2::of(m0.1, m1.1).scaled(l);
        let (a, b, c, d) = coeffs2(&es, dt2);
        let fs_old = V2::from_pair(&h[0].b.fs, &h[1].b.fs);
        let uk_s = V2::from_pair(&h[0].b.uk_s, &h[1].b.uk_s);
        let q = b / a - F2::splat(1.0);
        let num = g.vt.scale(dt2) - uk_s.scale(q) + fs_old.scale(d);
        let mut fs = V2 {
            x: num.x / c,
            y: num.y / c,
            z: num.z / c,
        };
        let cap = f_new * self.friction;
        let m = fs.norm_squared().sqrt();
        let slip = not(bonded).and(m.gt(cap)).and(m.gt(z));
        if slip.any() {
            fs = V2::select(slip, &fs.scale(cap / m), &fs);
        }
        let e = dt2 / (F2::splat(2.0) * es.ck);
        let sum = (fs + fs_old).scale(e);
        let uk_s = V2 {
            x: (uk_s.x * b + sum.x) / a,
            y: (uk_s.y * b + sum.y) / a,
            z: (uk_s.z * b + sum.z) / a,
        };
        let mut out = PairForce2 { fn_: f_new, ft: fs };
        for (ln, (hl, mat)) in h.iter_mut().zip([m0, m1]).enumerate() {
            if idle.lane(ln) {
                if hl.b != BurgersState::default() {
                    hl.b = BurgersState::default();
                }
                zero_lane(&mut out, ln);
                continue;
            }
            hl.b.fn_ = f_new.lane(ln);
            hl.b.uk_n = uk_n.lane(ln);
            hl.b.fs = fs.lane(ln);
            hl.b.uk_s = uk_s.lane(ln);
            if hl.bonded
                && let Some(s) = mat.2
            {
                let r = s.radius_mult * self.min_radius(&g.lane(ln));
                let area = std::f64::consts::PI * r * r;
                let sigma = -f_new.lane(ln) / area;
                let tau = m.lane(ln) / area;
                if sigma >= s.sigma_c || tau >= s.tau_c {
                    *hl = CohesiveState::default();
                    zero_lane(&mut out, ln);
                }
            }
        }
        out
    }

    /// Energy stored in the Maxwell and Kelvin springs (J).
    fn elastic_energy(&self, g: &PairGeom, h: &CohesiveState) -> f64 {
        let (_, l, _) = self.true_geometry(g);
        let (normal, shear, _) = self.material(h);
        let en = normal.scaled(l);
        let es = shear.scaled(l);
        0.5 * h.b.fn_ * h.b.fn_ / en.km
            + 0.5 * en.kk * h.b.uk_n * h.b.uk_n
            + 0.5 * h.b.fs.norm_squared() / es.km
            + 0.5 * es.kk * h.b.uk_s.norm_squared()
    }

    /// `sqrt(m / K)` with the instantaneous stiffness `K = Km·L`, `L = 2R` (true radius),
    /// of the stiffest material (or of [`CohesiveBurgers::critical_km`] when set).
    fn critical_dt(&self, r: f64, m: f64) -> f64 {
        let l = (2.0 * (r - self.reach)).max(1e-300);
        let km = self.critical_km.unwrap_or_else(|| self.stiffest_km());
        (m / (km * l)).sqrt()
    }

    /// The true radius `r − reach`: a pair bonded at creation overlaps by 2·reach minus
    /// its gap, so its contact point lies within reach/2 of the true surface.
    fn lever_arm(&self, r: f64) -> f64 {
        (r - self.reach).max(0.0)
    }
}

/// Zero force in lane `l`.
#[inline(always)]
fn zero_lane(f: &mut PairForce2, l: usize) {
    f.fn_.0[l] = 0.0;
    f.ft.x.0[l] = 0.0;
    f.ft.y.0[l] = 0.0;
    f.ft.z.0[l] = 0.0;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom(overlap: f64, r: f64, reach: f64, vn: f64) -> PairGeom {
        let ri = r + reach;
        PairGeom {
            normal: Vector3::z(),
            overlap,
            r_eff: 0.5 * ri,
            m_eff: 1e-3,
            length: 2.0 * ri,
            vn,
            vt: Vector3::zeros(),
        }
    }

    /// xorshift64* in [0, 1)
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn sym(&mut self, a: f64) -> f64 {
            a * (2.0 * self.next() - 1.0)
        }
        fn v3(&mut self, a: f64) -> Vector3<f64> {
            Vector3::new(self.sym(a), self.sym(a), self.sym(a))
        }
    }

    fn bits(f: f64) -> u64 {
        f.to_bits()
    }

    fn same_state(a: &CohesiveState, b: &CohesiveState) -> bool {
        let v = |x: &Vector3<f64>| [bits(x.x), bits(x.y), bits(x.z)];
        a.bonded == b.bonded
            && a.mat == b.mat
            && bits(a.b.fn_) == bits(b.b.fn_)
            && bits(a.b.uk_n) == bits(b.b.uk_n)
            && v(&a.b.fs) == v(&b.b.fs)
            && v(&a.b.uk_s) == v(&b.b.uk_s)
    }

    #[test]
    fn two_lane_law_equals_the_scalar_law_bitwise_on_random_states() {
        // random geometries and states (bonded or not, two materials, touching or not, in
        // tension beyond the strength, sliding): `force2` must give bitwise the forces and
        // states of the scalar path (project, then `force`, lane by lane)
        let mut m = CohesiveBurgers::new(
            BurgersElement::SEED_000,
            0.35,
            2e-4,
            0.5,
            Some(BondStrength::SEED_002),
        );
        m.extra.push(BondMaterial::elastic(3e8, 0.3, None));
        m.extra.push(BondMaterial::elastic(
            1e9,
            0.25,
            Some(BondStrength::SEED_001_UPPER),
        ));
        let lc = m.law_consts_dt(1e-6);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut idle, mut broke, mut slid, mut clamped, mut n) = (0, 0, 0, 0, 0);
        for _ in 0..200_000 {
            let dt = 1e-7 + 2e-6 * rng.next();
            let mut geo = [PairGeom {
                normal: Vector3::z(),
                overlap: 0.0,
                r_eff: 0.0,
                m_eff: 1e-5,
                length: 0.0,
                vn: 0.0,
                vt: Vector3::zeros(),
            }; 2];
            let mut hs = [CohesiveState::default(); 2];
            for (g, h) in geo.iter_mut().zip(hs.iter_mut()) {
                let (ri, rj) = (
                    1e-3 + 3e-3 * rng.next() + m.reach,
                    1e-3 + 3e-3 * rng.next() + m.reach,
                );
                let nrm = rng.v3(1.0) + Vector3::new(0.0, 0.0, 0.1);
                g.normal = nrm.normalize();
                g.overlap = 4.0 * m.reach * rng.next();
                g.r_eff = ri * rj / (ri + rj);
                g.length = ri + rj;
                g.vn = rng.sym(0.05);
                g.vt = rng.v3(0.05);
                if rng.next() < 0.05 {
                    g.overlap = 0.0; // exactly the reach: true gap zero
                }
                h.bonded = rng.next() < 0.5;
                h.mat = (3.0 * rng.next()) as u8;
                if rng.next() < 0.9 {
                    h.b = BurgersState {
                        fn_: rng.sym(40.0),
                        uk_n: rng.sym(1e-7),
                        fs: rng.v3(25.0),
                        uk_s: rng.v3(1e-7),
                    };
                }
            }
            let g2 = PairGeom2 {
                normal: V2::from_pair(&geo[0].normal, &geo[1].normal),
                overlap: F2::new(geo[0].overlap, geo[1].overlap),
                r_eff: F2::new(geo[0].r_eff, geo[1].r_eff),
                m_eff: F2::new(geo[0].m_eff, geo[1].m_eff),
                length: F2::new(geo[0].length, geo[1].length),
                vn: F2::new(geo[0].vn, geo[1].vn),
                vt: V2::from_pair(&geo[0].vt, &geo[1].vt),
            };
            let mut lanes = hs;
            let f2 = m.force2(&g2, &mut lanes, dt, &lc);
            for l in 0..2 {
                let mut h = hs[l];
                h.project(&g2.lane(l).normal);
                let before = h;
                let f = m.force(&g2.lane(l), &mut h, dt);
                let got = (f2.fn_.lane(l), f2.ft.lane(l));
                assert!(
                    bits(got.0) == bits(f.fn_)
                        && [bits(got.1.x), bits(got.1.y), bits(got.1.z)]
                            == [bits(f.ft.x), bits(f.ft.y), bits(f.ft.z)],
                    "force: lanes {got:?} vs scalar {f:?} (state {before:?})"
                );
                assert!(
                    same_state(&lanes[l], &h),
                    "state: lanes {:?} vs scalar {h:?} (before {before:?})",
                    lanes[l]
                );
                n += 1;
                let (ov, _, _) = m.true_geometry(&g2.lane(l));
                if !before.bonded && ov <= 0.0 {
                    idle += 1;
                } else if before.bonded && !h.bonded {
                    broke += 1;
                } else if !before.bonded && f.fn_ == 0.0 {
                    clamped += 1;
                } else if !before.bonded && f.ft.norm() >= 0.5 * f.fn_ * (1.0 - 1e-12) {
                    slid += 1;
                }
            }
        }
        println!(
            "{n} contacts: {idle} idle, {broke} bonds broken, {clamped} tension clamped, {slid} sliding"
        );
        for (what, k) in [
            ("idle", idle),
            ("broken", broke),
            ("clamped", clamped),
            ("sliding", slid),
        ] {
            assert!(k > n / 100, "too few {what} contacts in the sample: {k}");
        }
    }

    #[test]
    fn bonded_pair_holds_tension_and_breaks_at_its_strength() {
        let r = 0.004;
        let reach = 0.2 * r;
        let s = BondStrength::SEED_002;
        let m = CohesiveBurgers::new(BurgersElement::SEED_000, 0.35, reach, 0.5, Some(s));
        let dt = 1e-7;
        let v = 1e-2; // separating at 1 cm/s
        let mut h = CohesiveState {
            bonded: true,
            ..Default::default()
        };
        let area = std::f64::consts::PI * r * r;
        let mut ov = 2.0 * reach; // true overlap 0 at start
        let mut peak_tension: f64 = 0.0;
        let mut broke_at = None;
        for k in 0..200_000 {
            ov -= v * dt;
            let f = m.force(&geom(ov, r, reach, v), &mut h, dt);
            peak_tension = peak_tension.max(-f.fn_);
            if !h.bonded {
                broke_at = Some(k);
                assert_eq!(f.fn_, 0.0);
                break;
            }
        }
        assert!(broke_at.is_some(), "the bond must break in tension");
        // It broke at σ_c within one step's force increment (Km·L·v·dt ≈ 8e-5 N).
        let fc = s.sigma_c * area;
        assert!(
            (peak_tension - fc).abs() < 1e-3 * fc,
            "peak tension {peak_tension} N vs σ_c A = {fc} N"
        );
        // An unbonded pair carries no tension.
        let mut u = CohesiveState::default();
        let f = m.force(&geom(2.0 * reach + 1e-6, r, reach, v), &mut u, dt);
        assert!(f.fn_ >= 0.0);
        let f = m.force(&geom(2.0 * reach - 1e-6, r, reach, v), &mut u, dt);
        assert_eq!(f.fn_, 0.0);
        assert_eq!(u, CohesiveState::default());
    }

    #[test]
    fn bonded_compression_matches_plain_burgers_with_true_length() {
        // The inflation is invisible to the law: the force history under compression equals
        // dem_engine's Burgers on the true contact length.
        let r = 0.003;
        let reach = 0.1 * r;
        let m = CohesiveBurgers::new(BurgersElement::SEED_000, 0.35, reach, 0.5, None);
        let plain = dem_engine::contact::Burgers::new(BurgersElement::SEED_000, 0.35);
        let (mut h, mut hp) = (CohesiveState::default(), BurgersState::default());
        let dt = 1e-7;
        let v = -0.05;
        let mut ov = 0.0;
        for _ in 0..1000 {
            ov -= v * dt;
            let f = m.force(&geom(ov + 2.0 * reach, r, reach, v), &mut h, dt);
            let fp = plain.force(&geom(ov, r, 0.0, v), &mut hp, dt);
            assert!((f.fn_ - fp.fn_).abs() <= 1e-12 * fp.fn_.abs().max(1e-9));
        }
        assert!(h.b.fn_ > 0.0);
    }
}
