//! Granular contact laws (LAMMPS GRANULAR-style composition).

use super::{ContactModel, PairForce, PairGeom};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Elastic normal force law.
pub trait NormalLaw: Send + Sync + std::fmt::Debug + Clone {
    /// Elastic normal force (N), the stiffness used by the damping law (N/m) and the
    /// contact radius `a = sqrt(R* δ)` (m, 0 for non-Hertzian laws) at overlap `d` (m),
    /// effective radius `r_eff` (m).
    fn elastic(&self, d: f64, r_eff: f64) -> (f64, f64, f64);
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
}

/// No damping.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct NoDamping;
impl DampingLaw for NoDamping {
    #[inline]
    fn gamma(&self, _s: f64, _m: f64) -> f64 {
        0.0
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
}

/// Tangential law: spring stiffness and Coulomb friction.
pub trait TangentialLaw: Send + Sync + std::fmt::Debug + Clone {
    /// Tangential stiffness k_t (N/m) at overlap `d`, effective radius `r`, Hertz contact
    /// radius `a = sqrt(r d)` (given by the normal law; 0 for linear normal laws).
    fn kt(&self, d: f64, r: f64, a: f64) -> f64;
    /// Friction coefficient μ (0 = frictionless, the history is then not used).
    fn mu(&self) -> f64;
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
    fn mu(&self) -> f64 {
        self.mu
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
    fn mu(&self) -> f64 {
        self.mu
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

    #[inline]
    fn force(&self, g: &PairGeom, xi: &mut Vector3<f64>, dt: f64) -> PairForce {
        let (fe, sn, a) = self.normal.elastic(g.overlap, g.r_eff);
        let fn_ = fe - self.damping.gamma(sn, g.m_eff) * g.vn;
        let mu = self.tangential.mu();
        if mu == 0.0 {
            return PairForce {
                fn_,
                ft: Vector3::zeros(),
            };
        }
        let kt = self.tangential.kt(g.overlap, g.r_eff, a);
        let gt = self.damping.gamma(kt, g.m_eff);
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
