//! PFC-style parallel bonds and contact bonds, acting in parallel with the contact law.
//!
//! A bond between spheres i and j has radius `R̄ = λ min(R_i, R_j)`, area `A = π R̄²`,
//! second moment `I = π R̄⁴ / 4` and polar moment `J = π R̄⁴ / 2`. Its force and moment are
//! built incrementally from the relative motion at the contact point (PFC 4 formulation):
//!
//! `ΔF̄n = k̄n A Δδ` (compression positive, `Δδ = −v_n dt`), `ΔF̄s = k̄s A v_t dt`,
//! `ΔM̄t = k̄s J Δθ_n`, `ΔM̄b = k̄n I Δθ_s`, with `Δθ = (ω_j − ω_i) dt` split into twist
//! `Δθ_n = (Δθ·n) n` and bending `Δθ_s = Δθ − Δθ_n`.
//!
//! Maximum stresses: `σ = −F̄n/A + |M̄b| R̄ / I`, `τ = |F̄s|/A + |M̄t| R̄ / J`; the bond breaks
//! when `σ ≥ σ_c` or `τ ≥ τ_c` and is removed. A *contact bond* is the same with
//! `moments = false` (no moment is carried: M̄t = M̄b = 0), as in seed 001.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Bond constants.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct BondParams {
    /// normal stiffness per area k̄n (Pa/m)
    pub kn: f64,
    /// shear stiffness per area k̄s (Pa/m)
    pub ks: f64,
    /// tensile strength σ_c (Pa)
    pub sigma_c: f64,
    /// shear strength τ_c (Pa)
    pub tau_c: f64,
    /// radius multiplier λ (-), default 1
    pub radius_mult: f64,
    /// true: parallel bond (carries moments); false: contact bond (no moment)
    pub moments: bool,
}

impl BondParams {
    /// Bond radius R̄ (m) for spheres of radius `ri`, `rj`.
    pub fn radius(&self, ri: f64, rj: f64) -> f64 {
        self.radius_mult * ri.min(rj)
    }
    /// (A, I, J) for spheres `ri`, `rj`.
    pub fn section(&self, ri: f64, rj: f64) -> (f64, f64, f64) {
        let r = self.radius(ri, rj);
        let a = std::f64::consts::PI * r * r;
        let i = 0.25 * std::f64::consts::PI * r.powi(4);
        (a, i, 2.0 * i)
    }
}

/// Why a bond broke.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
pub enum BreakMode {
    /// σ ≥ σ_c
    Tension,
    /// τ ≥ τ_c
    Shear,
}

/// A bond between permanent ids `i` < `j` (order as given).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Bond {
    /// permanent id of the first sphere
    pub i: u32,
    /// permanent id of the second sphere
    pub j: u32,
    /// index into the bond types of the state
    pub kind: u32,
    /// normal force (N), compression positive
    pub fn_: f64,
    /// shear force on i (N)
    pub fs: Vector3<f64>,
    /// twisting moment on i about n (N·m)
    pub mt: f64,
    /// bending moment on i (N·m)
    pub mb: Vector3<f64>,
}

impl Bond {
    /// A fresh, unloaded bond.
    pub fn new(i: u32, j: u32, kind: u32) -> Self {
        Self {
            i,
            j,
            kind,
            fn_: 0.0,
            fs: Vector3::zeros(),
            mt: 0.0,
            mb: Vector3::zeros(),
        }
    }
}

/// Record of a broken bond.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct BondBreak {
    /// permanent ids
    pub i: u32,
    /// permanent ids
    pub j: u32,
    /// time of breakage (s)
    pub time: f64,
    /// mode
    pub mode: BreakMode,
    /// σ at breakage (Pa)
    pub sigma: f64,
    /// τ at breakage (Pa)
    pub tau: f64,
    /// normal force at breakage (N), compression positive
    pub fn_: f64,
    /// |shear force| at breakage (N)
    pub fs: f64,
    /// |twist moment| at breakage (N·m)
    pub mt: f64,
    /// |bending moment| at breakage (N·m)
    pub mb: f64,
}

/// Outcome of one bond update.
#[derive(Debug, Clone, Copy)]
pub struct BondResult {
    /// force on i (N)
    pub force: Vector3<f64>,
    /// tangential (shear) part of the force on i, for the lever-arm torque (N)
    pub fs: Vector3<f64>,
    /// moment on i (N·m)
    pub moment: Vector3<f64>,
    /// maximum tensile stress σ (Pa)
    pub sigma: f64,
    /// maximum shear stress τ (Pa)
    pub tau: f64,
}

/// Incremental parallel/contact-bond update (see module docs). `n` from i to j, `vn`, `vt`
/// relative contact-point velocity of j w.r.t. i, `dw = ω_j − ω_i`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn force_bond(
    p: &BondParams,
    b: &mut Bond,
    n: &Vector3<f64>,
    ri: f64,
    rj: f64,
    vn: f64,
    vt: &Vector3<f64>,
    dw: &Vector3<f64>,
    dt: f64,
) -> BondResult {
    let (a, ii, jj) = p.section(ri, rj);
    let rb = p.radius(ri, rj);
    // rotate the shear force and bending moment with the contact plane
    crate::contact::History::project(&mut b.fs, n);
    crate::contact::History::project(&mut b.mb, n);
    b.fn_ += p.kn * a * (-vn * dt);
    b.fs += vt * (p.ks * a * dt);
    if p.moments {
        let twist = dw.dot(n);
        b.mt += p.ks * jj * twist * dt;
        b.mb += (dw - n * twist) * (p.kn * ii * dt);
    }
    let sigma = -b.fn_ / a + b.mb.norm() * rb / ii;
    let tau = b.fs.norm() / a + b.mt.abs() * rb / jj;
    BondResult {
        force: -n * b.fn_ + b.fs,
        fs: b.fs,
        moment: n * b.mt + b.mb,
        sigma,
        tau,
    }
}
