//! Granular contact laws (LAMMPS GRANULAR-style composition).

use super::lanes::{F2, PairForce2, PairGeom2, V2};
use super::{ContactModel, LawConsts, PairForce, PairGeom};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Elastic normal force law.
pub trait NormalLaw: Send + Sync + std::fmt::Debug + Clone {
    /// Elastic normal force (N), the stiffness used by the damping law (N/m) and the
    /// contact radius `a = sqrt(R* δ)` (m, 0 for non-Hertzian laws) at overlap `d` (m),
    /// effective radius `r_eff` (m).
    fn elastic(&self, d: f64, r_eff: f64) -> (f64, f64, f64);
    /// [`NormalLaw::elastic`] of two contacts (default: lane by lane).
    #[inline(always)]
    fn elastic2(&self, d: F2, r_eff: F2) -> (F2, F2, F2) {
        let a = self.elastic(d.0[0], r_eff.0[0]);
        let b = self.elastic(d.0[1], r_eff.0[1]);
        (F2::new(a.0, b.0), F2::new(a.1, b.1), F2::new(a.2, b.2))
    }
    /// Stored elastic energy (J).
    fn energy(&self, d: f64, r_eff: f64) -> f64;
    /// True for Hertzian (stiffness growing with overlap) laws.
    fn hertzian(&self) -> bool;
    /// A stiffness for the time-step estimate (N/m), only for non-Hertzian laws.
    fn stiffness(&self) -> f64;
    /// Young's modulus E (Pa) and Poisson ratio ν for Hertzian laws (Rayleigh time).
    fn material(&self) -> (f64, f64);
}

/// Linear spring `F = k_n δ`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Hooke {
    /// normal stiffness k_n (N/m)
    pub kn: f64,
}
impl NormalLaw for Hooke {
    #[inline]
    fn elastic(&self, d: f64, _r: f64) -> (f64, f64, f64) {
        (self.kn * d, self.kn, 0.0)
    }
    #[inline(always)]
    fn elastic2(&self, d: F2, _r: F2) -> (F2, F2, F2) {
        (d * self.kn, F2::splat(self.kn), F2::splat(0.0))
    }
    fn energy(&self, d: f64, _r: f64) -> f64 {
        0.5 * self.kn * d * d
    }
    fn hertzian(&self) -> bool {
        false
    }
    fn stiffness(&self) -> f64 {
        self.kn
    }
    fn material(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// Hertz: `F = 4/3 E* sqrt(R*) δ^{3/2}`; damping stiffness `S_n = 2 E* sqrt(R* δ)`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Hertz {
    /// effective modulus E* = [(1−ν₁²)/E₁ + (1−ν₂²)/E₂]⁻¹ (Pa)
    pub e_eff: f64,
    /// Poisson ratio ν of the material (-), used only by the Rayleigh time; default 0.3
    pub nu: f64,
}
impl Hertz {
    /// Same material on both sides: E* = E / (2 (1 − ν²)).
    pub fn from_material(e: f64, nu: f64) -> Self {
        Self {
            e_eff: e / (2.0 * (1.0 - nu * nu)),
            nu,
        }
    }
}
impl NormalLaw for Hertz {
    #[inline]
    fn elastic(&self, d: f64, r: f64) -> (f64, f64, f64) {
        let a = (r * d).sqrt();
        (4.0 / 3.0 * self.e_eff * a * d, 2.0 * self.e_eff * a, a)
    }
    #[inline(always)]
    fn elastic2(&self, d: F2, r: F2) -> (F2, F2, F2) {
        let a = (r * d).sqrt();
        let e = F2::splat(self.e_eff);
        (e * (4.0 / 3.0) * a * d, e * 2.0 * a, a)
    }
    fn energy(&self, d: f64, r: f64) -> f64 {
        8.0 / 15.0 * self.e_eff * r.sqrt() * d.powf(2.5)
    }
    fn hertzian(&self) -> bool {
        true
    }
    fn stiffness(&self) -> f64 {
        0.0
    }
    fn material(&self) -> (f64, f64) {
        (self.e_eff * 2.0 * (1.0 - self.nu * self.nu), self.nu)
    }
}

/// Dashpot coefficient law.
pub trait DampingLaw: Send + Sync + std::fmt::Debug + Clone {
    /// Damping coefficient γ (N·s/m) for stiffness `s` (N/m) and effective mass `m` (kg).
    fn gamma(&self, s: f64, m: f64) -> f64;
    /// [`DampingLaw::gamma`] of two contacts (default: lane by lane).
    #[inline(always)]
    fn gamma2(&self, s: F2, m: F2) -> F2 {
        F2::new(self.gamma(s.0[0], m.0[0]), self.gamma(s.0[1], m.0[1]))
    }
    /// True when `gamma(s, m) = c · sqrt(s m)` for a constant c (then the tangential
    /// coefficient follows from the normal one by the constant stiffness ratio, saving a
    /// square root per contact); default false.
    fn sqrt_law(&self) -> bool {
        false
    }
}

/// No damping.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct NoDamping;
impl DampingLaw for NoDamping {
    #[inline]
    fn gamma(&self, _s: f64, _m: f64) -> f64 {
        0.0
    }
    fn sqrt_law(&self) -> bool {
        true
    }
}

/// Restitution-based dashpot `γ = c · (−β) · sqrt(S m*)` with `β = ln e / sqrt(ln² e + π²)`;
/// `c = 2 sqrt(5/6)` for Hertz (LIGGGHTS `hertz`, Tsuji-type) and `c = 2` for a linear
/// spring (exact restitution e for the linear spring-dashpot).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Restitution {
    /// `c · (−β)`, precomputed
    pub factor: f64,
}
impl Restitution {
    fn beta(e: f64) -> f64 {
        if e >= 1.0 {
            return 0.0;
        }
        let l = e.ln();
        l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
    }
    /// For Hertzian contacts with restitution coefficient `e` (0 < e ≤ 1).
    pub fn hertz(e: f64) -> Self {
        Self {
            factor: -2.0 * (5.0f64 / 6.0).sqrt() * Self::beta(e),
        }
    }
    /// For linear springs with restitution coefficient `e` (0 < e ≤ 1).
    pub fn linear(e: f64) -> Self {
        Self {
            factor: -2.0 * Self::beta(e),
        }
    }
}
impl DampingLaw for Restitution {
    #[inline]
    fn gamma(&self, s: f64, m: f64) -> f64 {
        self.factor * (s * m).sqrt()
    }
    #[inline(always)]
    fn gamma2(&self, s: F2, m: F2) -> F2 {
        F2::splat(self.factor) * (s * m).sqrt()
    }
    fn sqrt_law(&self) -> bool {
        true
    }
}

/// Tangential law: spring stiffness and Coulomb friction.
pub trait TangentialLaw: Send + Sync + std::fmt::Debug + Clone {
    /// Tangential stiffness k_t (N/m) at overlap `d`, effective radius `r`, Hertz contact
    /// radius `a = sqrt(r d)` (given by the normal law; 0 for linear normal laws).
    fn kt(&self, d: f64, r: f64, a: f64) -> f64;
    /// [`TangentialLaw::kt`] of two contacts (default: lane by lane).
    #[inline(always)]
    fn kt2(&self, d: F2, r: F2, a: F2) -> F2 {
        F2::new(
            self.kt(d.0[0], r.0[0], a.0[0]),
            self.kt(d.0[1], r.0[1], a.0[1]),
        )
    }
    /// Friction coefficient μ (0 = frictionless, the history is then not used).
    fn mu(&self) -> f64;
    /// `k_t / S_n` when it is the same for every overlap and pair with normal law `normal`
    /// (Mindlin on Hertz: `4G*/E*`; a linear spring on a linear spring: `k_t/k_n`);
    /// default `None`.
    fn stiffness_ratio<N: NormalLaw>(&self, _normal: &N) -> Option<f64> {
        None
    }
}

/// No tangential force.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Frictionless;
impl TangentialLaw for Frictionless {
    fn kt(&self, _d: f64, _r: f64, _a: f64) -> f64 {
        0.0
    }
    fn mu(&self) -> f64 {
        0.0
    }
}

/// Linear tangential spring `k_t` with Coulomb cap μ.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct TangentialSpring {
    /// tangential stiffness (N/m)
    pub kt: f64,
    /// friction coefficient (-)
    pub mu: f64,
}
impl TangentialLaw for TangentialSpring {
    #[inline]
    fn kt(&self, _d: f64, _r: f64, _a: f64) -> f64 {
        self.kt
    }
    #[inline(always)]
    fn kt2(&self, _d: F2, _r: F2, _a: F2) -> F2 {
        F2::splat(self.kt)
    }
    fn mu(&self) -> f64 {
        self.mu
    }
    fn stiffness_ratio<N: NormalLaw>(&self, normal: &N) -> Option<f64> {
        (!normal.hertzian() && normal.stiffness() > 0.0).then(|| self.kt / normal.stiffness())
    }
}

/// Mindlin no-slip stiffness `k_t = 8 G* sqrt(R* δ)` with Coulomb cap μ.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Mindlin {
    /// effective shear modulus G* = [2(2−ν₁)(1+ν₁)/E₁ + 2(2−ν₂)(1+ν₂)/E₂]⁻¹ (Pa)
    pub g_eff: f64,
    /// friction coefficient (-)
    pub mu: f64,
}
impl Mindlin {
    /// Same material on both sides: G* = E / (4 (2 − ν)(1 + ν)).
    pub fn from_material(e: f64, nu: f64, mu: f64) -> Self {
        Self {
            g_eff: e / (4.0 * (2.0 - nu) * (1.0 + nu)),
            mu,
        }
    }
}
impl TangentialLaw for Mindlin {
    #[inline]
    fn kt(&self, d: f64, r: f64, a: f64) -> f64 {
        8.0 * self.g_eff * if a > 0.0 { a } else { (r * d).sqrt() }
    }
    #[inline(always)]
    fn kt2(&self, d: F2, r: F2, a: F2) -> F2 {
        let z = F2::splat(0.0);
        let aa = if a.gt(z).all() {
            a
        } else {
            F2::select(a.gt(z), a, (r * d).sqrt())
        };
        F2::splat(8.0 * self.g_eff) * aa
    }
    fn mu(&self) -> f64 {
        self.mu
    }
    fn stiffness_ratio<N: NormalLaw>(&self, normal: &N) -> Option<f64> {
        let (e, nu) = normal.material();
        let e_eff = e / (2.0 * (1.0 - nu * nu));
        (normal.hertzian() && e_eff > 0.0).then(|| 4.0 * self.g_eff / e_eff)
    }
}

/// Composition normal + damping + tangential, with tangential history (the spring
/// displacement ξ, projected onto the tangent plane every step).
///
/// Normal: `f_n = F_e(δ) − γ_n v_n` with `γ_n = damping.gamma(S_n, m*)`.
/// Tangential: `ξ ← ξ + v_t dt`, `f_t = k_t ξ + γ_t v_t`, `γ_t = damping.gamma(k_t, m*)`;
/// if `|f_t| > μ |f_n|` then `f_t ← μ |f_n| f_t/|f_t|` and `ξ ← (f_t − γ_t v_t)/k_t`
/// (LAMMPS/LIGGGHTS "tangential history").
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Granular<N, D, T> {
    /// normal law
    pub normal: N,
    /// damping law (normal and tangential)
    pub damping: D,
    /// tangential law
    pub tangential: T,
}

/// Hertz–Mindlin with Coulomb friction and restitution damping (LIGGGHTS `hertz` +
/// `tangential history`).
pub type HertzMindlin = Granular<Hertz, Restitution, Mindlin>;
/// Linear spring-dashpot with linear tangential spring.
pub type LinearSpringDashpot = Granular<Hooke, Restitution, TangentialSpring>;

impl HertzMindlin {
    /// Hertz–Mindlin for one material: Young's modulus `e` (Pa), Poisson ratio `nu`,
    /// restitution `rest`, friction `mu`.
    pub fn material(e: f64, nu: f64, rest: f64, mu: f64) -> Self {
        Granular {
            normal: Hertz::from_material(e, nu),
            damping: Restitution::hertz(rest),
            tangential: Mindlin::from_material(e, nu, mu),
        }
    }
}

impl LinearSpringDashpot {
    /// Linear spring-dashpot: `kn`, `kt` (N/m), restitution `rest`, friction `mu`.
    pub fn linear(kn: f64, kt: f64, rest: f64, mu: f64) -> Self {
        Granular {
            normal: Hooke { kn },
            damping: Restitution::linear(rest),
            tangential: TangentialSpring { kt, mu },
        }
    }
}

impl<N: NormalLaw, D: DampingLaw, T: TangentialLaw> ContactModel for Granular<N, D, T> {
    type History = Vector3<f64>;

    #[inline(always)]
    fn force(&self, g: &PairGeom, xi: &mut Vector3<f64>, dt: f64) -> PairForce {
        self.force_with(g, xi, dt, &self.law_consts())
    }

    /// `c[0]` = `γ_t/γ_n = sqrt(k_t/S_n)` when that ratio is a constant of the law (see
    /// [`TangentialLaw::stiffness_ratio`], [`DampingLaw::sqrt_law`]), else −1.
    fn law_consts(&self) -> LawConsts {
        let r = match self.tangential.stiffness_ratio(&self.normal) {
            Some(ratio) if self.damping.sqrt_law() && ratio >= 0.0 => ratio.sqrt(),
            _ => -1.0,
        };
        let mut c = [0.0; 12];
        c[0] = r;
        LawConsts { c }
    }

    #[inline(always)]
    fn force_with(
        &self,
        g: &PairGeom,
        xi: &mut Vector3<f64>,
        dt: f64,
        lc: &LawConsts,
    ) -> PairForce {
        let (fe, sn, a) = self.normal.elastic(g.overlap, g.r_eff);
        let gn = self.damping.gamma(sn, g.m_eff);
        let fn_ = fe - gn * g.vn;
        let mu = self.tangential.mu();
        if mu == 0.0 {
            return PairForce {
                fn_,
                ft: Vector3::zeros(),
            };
        }
        let kt = self.tangential.kt(g.overlap, g.r_eff, a);
        let gt = if lc.c[0] >= 0.0 {
            gn * lc.c[0]
        } else {
            self.damping.gamma(kt, g.m_eff)
        };
        *xi += g.vt * dt;
        let mut ft = *xi * kt + g.vt * gt;
        let cap = mu * fn_.abs();
        let f2 = ft.norm_squared();
        if f2 > cap * cap {
            ft *= cap / f2.sqrt();
            if kt > 0.0 {
                *xi = (ft - g.vt * gt) * (1.0 / kt);
            }
        }
        PairForce { fn_, ft }
    }

    #[inline(always)]
    fn force2(
        &self,
        g: &PairGeom2,
        h: &mut [Vector3<f64>; 2],
        dt: f64,
        lc: &LawConsts,
    ) -> PairForce2 {
        let n = g.normal;
        // projection of the histories (as `History::project` for `Vector3`, lane-wise)
        let mut xi = V2::from_pair(&h[0], &h[1]);
        let dn = n.dot(&xi);
        let q = dn * dn;
        let m2 = xi.norm_squared();
        xi -= n.scale(dn);
        let p2 = m2 - q;
        let z = F2::splat(0.0);
        let resc = q.gt(m2 * 1e-12).and(p2.gt(z));
        // branch-free: in the anchor bed one of the two lanes needs the rescale in ~60 % of
        // the calls, an unpredictable branch
        let s = F2::select(resc, (m2 / p2).sqrt(), F2::splat(1.0));
        xi = xi.scale(s);
        let (fe, sn, a) = self.normal.elastic2(g.overlap, g.r_eff);
        let gn = self.damping.gamma2(sn, g.m_eff);
        let fn_ = fe - gn * g.vn;
        let mu = self.tangential.mu();
        if mu == 0.0 {
            *h = [xi.lane(0), xi.lane(1)];
            return PairForce2 {
                fn_,
                ft: V2::default(),
            };
        }
        let kt = self.tangential.kt2(g.overlap, g.r_eff, a);
        let gt = if lc.c[0] >= 0.0 {
            gn * lc.c[0]
        } else {
            self.damping.gamma2(kt, g.m_eff)
        };
        xi += g.vt.scale(F2::splat(dt));
        let mut ft = xi.scale(kt) + g.vt.scale(gt);
        let cap = fn_.abs() * mu;
        let f2 = ft.norm_squared();
        let slide = f2.gt(cap * cap);
        if slide.any() {
            let fs = ft.scale(cap / f2.sqrt());
            let xs = (fs - g.vt.scale(gt)).scale(F2::splat(1.0) / kt);
            let xs = V2::select(kt.gt(z), &xs, &xi);
            ft = V2::select(slide, &fs, &ft);
            xi = V2::select(slide, &xs, &xi);
        }
        *h = [xi.lane(0), xi.lane(1)];
        PairForce2 { fn_, ft }
    }

    fn elastic_energy(&self, g: &PairGeom, xi: &Vector3<f64>) -> f64 {
        let kt = if self.tangential.mu() > 0.0 {
            self.tangential.kt(g.overlap, g.r_eff, 0.0)
        } else {
            0.0
        };
        self.normal.energy(g.overlap, g.r_eff) + 0.5 * kt * xi.norm_squared()
    }

    /// Hertz: Rayleigh time `T_R = π R sqrt(ρ/G) / (0.1631 ν + 0.8766)` with ρ from m and R
    /// and G, ν recovered from E* and G* of one material. Linear: `sqrt(m / k_n)`.
    fn critical_dt(&self, r: f64, m: f64) -> f64 {
        if self.normal.hertzian() {
            let (e, nu) = self.normal.material();
            let rho = m / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
            let g = e / (2.0 * (1.0 + nu));
            std::f64::consts::PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766)
        } else {
            let k = self
                .normal
                .stiffness()
                .max(3.5 * self.tangential.kt(0.0, r, 0.0));
            (m / k).sqrt()
        }
    }

    /// Hertz: refused above 0.5 T_R (LIGGGHTS' check/timestep/gran warns above 0.2 T_R).
    /// Linear: refused above `sqrt(m/k)`, the limit `2/ω` of a particle held by two equal
    /// springs (ω² = 4k/m at most for a pair with m* = m/2 on both sides).
    fn dt_limit_factor(&self) -> f64 {
        if self.normal.hertzian() { 0.5 } else { 1.0 }
    }
}
