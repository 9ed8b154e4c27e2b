//! Burgers viscoelastic contact (Maxwell in series with Kelvin–Voigt) in normal and shear.

use super::{ContactModel, History, LawConsts, PairForce, PairGeom};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One Burgers element (continuum values): Maxwell spring `km` (Pa) and dashpot `cm` (Pa·s)
/// in series with a Kelvin–Voigt spring `kk` (Pa) ∥ dashpot `ck` (Pa·s).
///
/// Continuum → contact conversion (asphalt-DEM literature, e.g. You & Buttlar / Liu et al.):
/// for a contact of length `L = R_A + R_B` the contact stiffnesses and viscosities are
/// `K = E·L` (N/m) and `C = η·L` (N·s/m). On a simple-cubic lattice of spacing L this makes
/// the lattice's uniaxial creep compliance equal to the continuum one (tested).
///
/// Creep compliance (continuum): `J(t) = 1/Km + t/Cm + (1/Kk)(1 − exp(−Kk t / Ck))`;
/// complex compliance (seed 000 eqs. 2–4): `D' = 1/Km + Kk/(Kk² + ω²Ck²)`,
/// `D'' = 1/(ω Cm) + ω Ck/(Kk² + ω²Ck²)`, `|E*| = 1/sqrt(D'² + D''²)`, `tan φ = D''/D'`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct BurgersElement {
    /// Maxwell stiffness Km (Pa); seed 000 Table 1: 9.48e7
    pub km: f64,
    /// Maxwell viscosity Cm (Pa·s); seed 000: 1.02e7
    pub cm: f64,
    /// Kelvin stiffness Kk (Pa); seed 000: 1.70e8
    pub kk: f64,
    /// Kelvin viscosity Ck (Pa·s); seed 000: 1.79e6
    pub ck: f64,
}

impl BurgersElement {
    /// Seed 000 Table 1 (T = 15 °C).
    pub const SEED_000: Self = Self {
        km: 9.48e7,
        cm: 1.02e7,
        kk: 1.70e8,
        ck: 1.79e6,
    };

    /// Scale all four constants (continuum → contact: `s = L`; normal → shear: `1/(2(1+ν))`).
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            km: self.km * s,
            cm: self.cm * s,
            kk: self.kk * s,
            ck: self.ck * s,
        }
    }

    /// Creep compliance J(t) (1/Pa for continuum values, m/N for contact values).
    pub fn creep_compliance(&self, t: f64) -> f64 {
        1.0 / self.km + t / self.cm + (1.0 - (-self.kk * t / self.ck).exp()) / self.kk
    }

    /// Storage and loss compliance (D', D'') at angular frequency `w` (rad/s).
    pub fn complex_compliance(&self, w: f64) -> (f64, f64) {
        let den = self.kk * self.kk + w * w * self.ck * self.ck;
        (
            1.0 / self.km + self.kk / den,
            1.0 / (w * self.cm) + w * self.ck / den,
        )
    }

    /// Coefficients of the central-difference (trapezoidal) update for step `dt`:
    /// returns `(a, b, c, d)` with
    /// `A = 1 + Kk dt/(2Ck)`, `B = 1 − Kk dt/(2Ck)`, `C = 1/Km + dt/(2Cm) + dt/(2 Ck A)`,
    /// `D = 1/Km − dt/(2Cm) − dt/(2 Ck A)`.
    #[inline]
    pub fn coeffs(&self, dt: f64) -> (f64, f64, f64, f64) {
        let a = 1.0 + self.kk * dt / (2.0 * self.ck);
        let b = 1.0 - self.kk * dt / (2.0 * self.ck);
        let e = dt / (2.0 * self.ck * a);
        let c = 1.0 / self.km + dt / (2.0 * self.cm) + e;
        let d = 1.0 / self.km - dt / (2.0 * self.cm) - e;
        (a, b, c, d)
    }
}

/// Internal state of a Burgers contact.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BurgersState {
    /// normal force (N), compression positive
    pub fn_: f64,
    /// Kelvin displacement, normal (m)
    pub uk_n: f64,
    /// shear force on i (N)
    pub fs: Vector3<f64>,
    /// Kelvin displacement, shear (m)
    pub uk_s: Vector3<f64>,
}

impl History for BurgersState {
    #[inline]
    fn project(&mut self, n: &Vector3<f64>) {
        self.fs.project(n);
        self.uk_s.project(n);
    }
}

/// Burgers contact in normal and shear direction, discretised by the central-difference
/// (trapezoidal, A-stable) scheme used in PFC:
///
/// Kelvin: `u_k^{n+1} = (B u_k^n + dt/(2Ck) (F^{n+1} + F^n)) / A`,
/// total: `F^{n+1} = (Δu − (B/A − 1) u_k^n + D F^n) / C`,
/// with `Δu = −v_n dt` (normal, compression positive) or `v_t dt` (shear, vector).
///
/// The contact exists while the spheres overlap; the force may become tensile while they
/// overlap (Maxwell relaxation), as in PFC's Burgers model. Optional Coulomb cap on the
/// shear force (`friction`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Burgers {
    /// continuum Burgers constants in the normal direction
    pub normal: BurgersElement,
    /// continuum Burgers constants in shear; default `normal / (2 (1 + ν))`
    pub shear: BurgersElement,
    /// Coulomb friction coefficient on the shear force; `None` = no slip
    pub friction: Option<f64>,
}

impl Burgers {
    /// Normal constants `e`, shear from normal through Poisson ratio `nu` (`G = E / (2(1+ν))`).
    pub fn new(e: BurgersElement, nu: f64) -> Self {
        Self {
            normal: e,
            shear: e.scaled(1.0 / (2.0 * (1.0 + nu))),
            friction: None,
        }
    }
}

impl Burgers {
    /// The update written with the scaled element (reference form of `force_with`).
    #[cfg(test)]
    fn force_reference(&self, g: &PairGeom, h: &mut BurgersState, dt: f64) -> PairForce {
        let l = g.length;
        let en = self.normal.scaled(l);
        let (a, b, c, d) = en.coeffs(dt);
        let du = -g.vn * dt;
        let f_old = h.fn_;
        let f_new = (du - (b / a - 1.0) * h.uk_n + d * f_old) / c;
        h.uk_n = (b * h.uk_n + dt / (2.0 * en.ck) * (f_new + f_old)) / a;
        h.fn_ = f_new;

        let es = self.shear.scaled(l);
        let (a, b, c, d) = es.coeffs(dt);
        let dus = g.vt * dt;
        let fs_old = h.fs;
        let mut fs = (dus - h.uk_s * (b / a - 1.0) + fs_old * d) / c;
        if let Some(mu) = self.friction {
            let cap = mu * f_new.max(0.0);
            let m = fs.norm();
            if m > cap && m > 0.0 {
                fs *= cap / m;
            }
        }
        h.uk_s = (h.uk_s * b + (fs + fs_old) * (dt / (2.0 * es.ck))) / a;
        h.fs = fs;
        PairForce { fn_: f_new, ft: fs }
    }
}

impl ContactModel for Burgers {
    type History = BurgersState;

    #[inline]
    fn force(&self, g: &PairGeom, h: &mut BurgersState, dt: f64) -> PairForce {
        self.force_with(g, h, dt, &self.law_consts_dt(dt))
    }

    /// Per element (normal, shear) and unit contact length (the constants scale with the
    /// length L = R_i + R_j: `C = C₁/L`, `D = D₁/L`, `dt/(2 Ck A) = e₁/L`; A, B do not
    /// depend on L): `B/A − 1`, `1/C₁`, `D₁/C₁`, `B/A`, `e₁`; `c[10]` = dt. The update is then
    /// `F ← (Δu − (B/A − 1) u_k) L/C₁ + (D₁/C₁) F`, `u_k ← (B/A) u_k + (e₁/L)(F_new + F_old)`:
    /// one division per contact (1/L) instead of fourteen.
    fn law_consts_dt(&self, dt: f64) -> LawConsts {
        let mut c = [0.0; 12];
        for (k, e) in [self.normal, self.shear].iter().enumerate() {
            let a = 1.0 + e.kk * dt / (2.0 * e.ck);
            let b = 1.0 - e.kk * dt / (2.0 * e.ck);
            let e1 = dt / (2.0 * e.ck * a);
            let c1 = 1.0 / e.km + dt / (2.0 * e.cm) + e1;
            let d1 = 1.0 / e.km - dt / (2.0 * e.cm) - e1;
            c[5 * k..5 * k + 5].copy_from_slice(&[b / a - 1.0, 1.0 / c1, d1 / c1, b / a, e1]);
        }
        c[10] = dt;
        LawConsts { c }
    }

    #[inline]
    fn force_with(&self, g: &PairGeom, h: &mut BurgersState, dt: f64, lc: &LawConsts) -> PairForce {
        if lc.c[10] != dt {
            return self.force_with(g, h, dt, &self.law_consts_dt(dt));
        }
        let c = &lc.c;
        let l = g.length;
        let inv_l = 1.0 / l;
        let du = -g.vn * dt;
        let f_old = h.fn_;
        let f_new = (du - c[0] * h.uk_n) * (l * c[1]) + c[2] * f_old;
        h.uk_n = c[3] * h.uk_n + (c[4] * inv_l) * (f_new + f_old);
        h.fn_ = f_new;
        let dus = g.vt * dt;
        let fs_old = h.fs;
        let mut fs = (dus - h.uk_s * c[5]) * (l * c[6]) + fs_old * c[7];
        if let Some(mu) = self.friction {
            let cap = mu * f_new.max(0.0);
            let m = fs.norm();
            if m > cap && m > 0.0 {
                fs *= cap / m;
            }
        }
        h.uk_s = h.uk_s * c[8] + (fs + fs_old) * (c[9] * inv_l);
        h.fs = fs;
        PairForce { fn_: f_new, ft: fs }
    }

    /// Energy stored in the Maxwell and Kelvin springs (J).
    fn elastic_energy(&self, g: &PairGeom, h: &BurgersState) -> f64 {
        let en = self.normal.scaled(g.length);
        let es = self.shear.scaled(g.length);
        0.5 * h.fn_ * h.fn_ / en.km
            + 0.5 * en.kk * h.uk_n * h.uk_n
            + 0.5 * h.fs.norm_squared() / es.km
            + 0.5 * es.kk * h.uk_s.norm_squared()
    }

    /// `sqrt(m / K)` with the instantaneous contact stiffness `K = Km·L`, `L = 2R`.
    fn critical_dt(&self, r: f64, m: f64) -> f64 {
        (m / (self.normal.km * 2.0 * r)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hoisted_update_equals_the_scaled_element_form() {
        let mut m = Burgers::new(BurgersElement::SEED_000, 0.35);
        m.friction = Some(0.5);
        let dt = 1.3e-6;
        let mut h1 = BurgersState::default();
        let mut h2 = h1;
        let mut worst = 0.0f64;
        for k in 0..2000 {
            let s = k as f64 * 0.01;
            let g = PairGeom {
                normal: Vector3::z(),
                overlap: 1e-5,
                r_eff: 1e-3,
                m_eff: 1e-5,
                length: 2e-3 * (1.0 + 0.3 * s.sin()),
                vn: -1e-2 * (3.0 * s).cos(),
                vt: Vector3::new(1e-2 * s.cos(), 5e-3 * (2.0 * s).sin(), 0.0),
            };
            let a = m.force(&g, &mut h1, dt);
            let b = m.force_reference(&g, &mut h2, dt);
            let scale = b.fn_.abs().max(b.ft.norm()).max(1e-30);
            worst = worst
                .max((a.fn_ - b.fn_).abs() / scale)
                .max((a.ft - b.ft).norm() / scale);
        }
        assert!(
            worst < 1e-9,
            "hoisted form vs scaled-element form: {worst:e}"
        );
    }
}
