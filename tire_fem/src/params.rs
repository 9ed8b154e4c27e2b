//! Tire parameters: every field documents its unit, default and admissible range;
//! [`Params::validate`] checks them and names the offending field.
//!
//! Defaults describe a 185/65R15 passenger tire at 2.2 bar (seed `000` §2) and are
//! calibrated so that the vertical stiffness at 5 kN is 192 kN/m (seed `001`), see the
//! calibration table in `tire_fem/README.md`.

use crate::error::{Result, TireError};
use serde::{Deserialize, Serialize};

/// Parameters of the FEM tire. All SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    // ---- size ---------------------------------------------------------------------
    /// Unloaded outer radius at the tread centre R0 [m]. Default 0.311, range (0.1, 1.5].
    pub radius: f64,
    /// Section width [m] (185 mm); used for the lateral extent checks and docs.
    /// Default 0.185, range (0.05, 0.6].
    pub width: f64,
    /// Belt / tread width b (the meshed width) [m]. Default 0.145, range (0.02, width].
    pub tread_width: f64,
    /// Rim radius (15 in rim: 0.1905) [m]. Default 0.1905, range (0, radius - tread_depth).
    pub rim_radius: f64,
    /// Tread (rubber) depth between belt and road surface h_t [m]. Default 0.009,
    /// range (0.001, 0.05).
    pub tread_depth: f64,
    /// Crown (lateral) radius of the tread surface R_c [m]: the tread radius drops by
    /// y²/(2R_c) towards the shoulders. Default 0.6, range [0.05, 1e6].
    pub crown_radius: f64,
    // ---- inflation ----------------------------------------------------------------
    /// Inflation pressure p [Pa]. Default 2.2e5, range (0, 1e6].
    pub pressure: f64,
    // ---- belt (orthotropic membrane + bending network) ------------------------------
    /// Circumferential membrane stiffness of the belt E_θ·h [N/m]. Default 4e6,
    /// range (0, 1e10].
    pub belt_membrane_circ: f64,
    /// Lateral membrane stiffness E_y·h [N/m]. Default 1e5, range (0, 1e10].
    pub belt_membrane_lat: f64,
    /// In-plane shear stiffness G·h [N/m]. Default 3e5, range (0, 1e10].
    pub belt_shear: f64,
    /// Circumferential bending stiffness per unit width D_θ [N·m]. Default 8,
    /// range (0, 1e6].
    pub belt_bending_circ: f64,
    /// Lateral bending stiffness per unit width D_y [N·m]. Default 12, range (0, 1e6].
    pub belt_bending_lat: f64,
    /// Twisting stiffness per unit width D_θy [N·m]. Default 6, range [0, 1e6].
    pub belt_twist: f64,
    /// Areal mass of belt + tread ρh [kg/m²]. Default 16, range (0, 1e3].
    pub belt_areal_mass: f64,
    // ---- foundations (sidewall + air), per metre of circumference, whole width -----
    /// Radial foundation stiffness at zero pressure k_r0 [N/m²]. Default 0 (the
    /// radial support of the inflated sidewall is pneumatic).
    /// Range [0, 1e9]. Effective k_r = k_r0 + λ_r·p.
    pub found_radial: f64,
    /// Pressure coefficient of the radial foundation λ_r [m] (sidewall membrane
    /// tension from inflation). Default 1.2, range [0, 1e3].
    pub found_radial_pressure: f64,
    /// Tangential foundation stiffness at zero pressure k_t0 [N/m²]. Default 1.0e5,
    /// range [0, 1e9]. Effective k_t = k_t0 + λ_t·p.
    pub found_tangential: f64,
    /// Pressure coefficient of the tangential foundation λ_t [m]. Default 0.5, range [0, 1e3].
    pub found_tangential_pressure: f64,
    /// Lateral foundation stiffness k_y [N/m²]. Default 2.0e5, range [0, 1e9].
    pub found_lateral: f64,
    /// Lateral–radial coupling ν_s of the sidewall foundation [-]: the lateral
    /// spring acts on u_y + ν_s (y/(b/2)) w, so a radially compressed belt edge
    /// (w < 0) is pushed outwards (sidewall bulging, ν_s > 0); with the tread sticking
    /// this puts the largest lateral contact stresses on the shoulder ribs (seed 000
    /// Fig. 4c). It also stiffens the shoulders radially. Default 1.0, range [-2, 2].
    pub found_lateral_coupling: f64,
    /// Radial foundation damping c_r [N·s/m²]. Default 150, range [0, 1e6].
    /// Viscous, so it makes a rolling resistance ∝ speed (≈ 84 % of the model's):
    /// calibrated with `damp_tangential` to F_x = 0.28 / 0.56 / 0.92 % of F_z at
    /// 10 / 20 / 30 m/s (below the 1 % of issue 6 up to 30 m/s; README "Damping").
    pub damp_radial: f64,
    /// Tangential foundation damping c_t [N·s/m²]. Default 125, range [0, 1e6].
    pub damp_tangential: f64,
    /// Belt-translation damper c_h [N·s/m]: viscous force −c_h v̄ on the belt centre
    /// of mass relative to the rim (hysteresis of the sidewall/air in the rigid-ring
    /// mode). It damps hub-vs-belt vertical/longitudinal motion but does no work in
    /// steady rolling, so it adds vertical damping without rolling resistance.
    /// Default 7000 (with c_r, c_t: vertical damping of the loaded tire 967 / 748
    /// N·s/m at 5 / 10 Hz standing, 722 N·s/m at 10 Hz and 20 m/s vs seed 001's
    /// 850 N·s/m), range [0, 1e5].
    pub belt_translation_damping: f64,
    /// Lateral foundation damping c_y [N·s/m²]. Default 200, range [0, 1e6].
    pub damp_lateral: f64,
    // ---- tread (brush elements on ribs) ---------------------------------------------
    /// Normal (compression) stiffness of the tread per unit contact area [N/m³]
    /// (≈ E_tread/h_t). Default 2.5e8, range (0, 1e12].
    pub tread_normal_stiffness: f64,
    /// Shear stiffness of the tread per unit area c_p [N/m³] (≈ G_tread/h_t).
    /// Default 1.2e8, range (0, 1e12].
    pub tread_shear_stiffness: f64,
    /// Number of ribs (longitudinal grooves between them). Default 5, range [1, 20].
    pub ribs: usize,
    /// Groove width between ribs [m]. Default 0.010, range [0, tread_width/ribs).
    pub groove_width: f64,
    /// Coulomb friction coefficient μ [-]. Default 0.8, range [0, 3].
    pub mu: f64,
    // ---- rim -----------------------------------------------------------------------
    /// Rotational inertia of rim + wheel about the axle (belt excluded) [kg·m²].
    /// Default 0.6, range (0, 100].
    pub rim_inertia: f64,
    /// Free-rolling radius r_w used to convert slip k into ω (seed 000 eq. 1)
    /// [m]. 0 = automatic: R_b + 0.4·h_t (see `effective_rolling_radius`). Default 0.
    pub rolling_radius: f64,
    // ---- mesh ----------------------------------------------------------------------
    /// Belt nodes around the circumference N_c. Default 100, range [24, 1000].
    pub n_circ: usize,
    /// Belt nodes across the width N_w. Default 7, range [2, 41].
    pub n_lat: usize,
    /// Tread sample points per belt element along the circumference. Default 4, range [1, 16].
    pub tread_sub: usize,
    /// Tread columns per rib across its width. Default 2, range [1, 8].
    pub tread_cols_per_rib: usize,
    /// Floor of the half-angle of the angular contact-search window around the contact
    /// centre [rad]. The kernel sizes the window every sub-step from the deflection and
    /// road input (never smaller than this) and grows the floor by 30 % (logged) when
    /// contact reaches the window edge. Default 0.45 (patch half-angle at 5 kN ≈
    /// 0.27 rad), range (0.05, π/2].
    pub contact_window: f64,
    // ---- contact-force grid (tire frame) ---------------------------------------------
    /// Grid nodes along x (rolling direction). Default 81, range [2, 4096].
    pub grid_nx: usize,
    /// Grid nodes along y (lateral). Default 41, range [2, 4096].
    pub grid_ny: usize,
    /// Grid spacing along x [m]. Default 0.005, range (0, 1].
    pub grid_dx: f64,
    /// Grid spacing along y [m]. Default 0.005, range (0, 1].
    pub grid_dy: f64,
    // ---- integration -----------------------------------------------------------------
    /// Largest internal sub-step h [s]. Default 1e-4, range [1e-7, 1e-2].
    pub max_substep: f64,
    /// Newmark numerical dissipation a ≥ 0: γ = ½ + a, β = (γ + ½)²/4 (a = 0 is the
    /// energy-conserving average-acceleration rule). Default 0.05, range [0, 0.5].
    pub newmark_dissipation: f64,
    /// Convergence tolerance of the contact fixed-point iteration on the displacement
    /// update (max norm) [m]. Default 1e-8, range (0, 1e-3].
    pub tolerance: f64,
    /// Maximum fixed-point iterations per sub-step. Default 40, range [1, 1000].
    /// 1 = "fast mode": one solve per sub-step with the contact and frame forces of
    /// the predictor (semi-explicit; stable while c_n A ≪ a₀ m, i.e. h ≲ 1e-4 s).
    pub max_iterations: usize,
    /// Single-solve acceptance threshold [m]: after the first solve of a sub-step the
    /// contact is evaluated again at the result (this is the next fixed-point pass);
    /// if the contact forces changed so little that the local displacement response
    /// max_i |Δf_i|/(a₀ m_i) (rim: |ΔQ_θ| R_b/(a₀ I_rim)) — an estimate of the next
    /// fixed-point update — is below this value and at most 10 % of the contact
    /// points slide, the sub-step is accepted after one solve, with the forces and
    /// tread states of the re-evaluation (consistent with the accepted displacement).
    /// Otherwise the fixed point continues to `tolerance` as usual. 0 = off. Default 1e-7 (4e-5 of the mean normal tread
    /// deflection at 5 kN; measured errors against the fully iterated model in README
    /// "Time integration"), range [0, 1e-3].
    #[serde(default)]
    pub single_solve_tolerance: f64,
    /// Pre-roll time of `initialize` at speed > 0 [s]: after the equilibrium, the tire
    /// rolls this long at the start inputs with the hub held, so the tread deflection of
    /// rolling and (torque mode) the free-rolling spin are established before t = 0;
    /// then time, x_w and the tread tips are shifted back. 0 = start from the
    /// equilibrium with steady-rolling belt rates only. Default 0.06, range [0, 1].
    pub preroll_time: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            radius: 0.311,
            width: 0.185,
            tread_width: 0.145,
            rim_radius: 0.1905,
            tread_depth: 0.009,
            crown_radius: 0.6,
            pressure: 2.2e5,
            belt_membrane_circ: 4e6,
            belt_membrane_lat: 1e5,
            belt_shear: 3e5,
            belt_bending_circ: 8.0,
            belt_bending_lat: 12.0,
            belt_twist: 6.0,
            belt_areal_mass: 16.0,
            found_radial: 0.0,
            found_radial_pressure: 1.2,
            found_tangential: 1.0e5,
            found_tangential_pressure: 0.5,
            found_lateral: 2.0e5,
            found_lateral_coupling: 1.0,
            damp_radial: 150.0,
            damp_tangential: 125.0,
            damp_lateral: 200.0,
            belt_translation_damping: 7000.0,
            tread_normal_stiffness: 2.5e8,
            tread_shear_stiffness: 1.2e8,
            ribs: 5,
            groove_width: 0.010,
            mu: 0.8,
            rim_inertia: 0.6,
            rolling_radius: 0.0,
            n_circ: 100,
            n_lat: 7,
            tread_sub: 4,
            tread_cols_per_rib: 2,
            contact_window: 0.45,
            grid_nx: 81,
            grid_ny: 41,
            grid_dx: 0.005,
            grid_dy: 0.005,
            max_substep: 1e-4,
            newmark_dissipation: 0.05,
            tolerance: 1e-8,
            max_iterations: 40,
            single_solve_tolerance: 1e-7,
            preroll_time: 0.06,
        }
    }
}

fn check(name: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(TireError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}

fn check_n(
    name: &'static str,
    value: usize,
    lo: usize,
    hi: usize,
    expected: &'static str,
) -> Result<()> {
    check(name, value as f64, value >= lo && value <= hi, expected)
}

impl Params {
    /// Belt radius R_b = R0 − h_t [m].
    pub fn belt_radius(&self) -> f64 {
        self.radius - self.tread_depth
    }

    /// Effective radial foundation stiffness k_r = k_r0 + λ_r p [N/m²].
    pub fn kr(&self) -> f64 {
        self.found_radial + self.found_radial_pressure * self.pressure
    }

    /// Effective tangential foundation stiffness k_t = k_t0 + λ_t p [N/m²].
    pub fn kt(&self) -> f64 {
        self.found_tangential + self.found_tangential_pressure * self.pressure
    }

    /// Free-rolling radius used for the slip definition [m]: the parameter, or if 0
    /// the automatic value R_b + 0.4·h_t (the measured free-rolling radius of the
    /// default tire at 5 kN, 0.3055 m, see README).
    pub fn effective_rolling_radius(&self) -> f64 {
        if self.rolling_radius > 0.0 {
            self.rolling_radius
        } else {
            self.belt_radius() + 0.4 * self.tread_depth
        }
    }

    /// Checks every field; the error names the first offending parameter.
    pub fn validate(&self) -> Result<()> {
        let p = self;
        check(
            "radius",
            p.radius,
            p.radius > 0.1 && p.radius <= 1.5,
            "0.1 < radius <= 1.5 m",
        )?;
        check(
            "width",
            p.width,
            p.width > 0.05 && p.width <= 0.6,
            "0.05 < width <= 0.6 m",
        )?;
        check(
            "tread_width",
            p.tread_width,
            p.tread_width > 0.02 && p.tread_width <= p.width,
            "0.02 < tread_width <= width",
        )?;
        check(
            "tread_depth",
            p.tread_depth,
            p.tread_depth > 0.001 && p.tread_depth < 0.05,
            "0.001 < tread_depth < 0.05 m",
        )?;
        check(
            "rim_radius",
            p.rim_radius,
            p.rim_radius > 0.0 && p.rim_radius < p.radius - p.tread_depth - 0.02,
            "0 < rim_radius < radius - tread_depth - 0.02 m",
        )?;
        check(
            "crown_radius",
            p.crown_radius,
            p.crown_radius >= 0.05 && p.crown_radius <= 1e6,
            "0.05 <= crown_radius <= 1e6 m",
        )?;
        let half = 0.5 * p.tread_width;
        check(
            "crown_radius",
            p.crown_radius,
            half * half / (2.0 * p.crown_radius) < 0.8 * p.tread_depth,
            "crown drop (tread_width/2)²/(2 crown_radius) < 0.8 tread_depth",
        )?;
        check(
            "pressure",
            p.pressure,
            p.pressure > 0.0 && p.pressure <= 1e6,
            "0 < pressure <= 1e6 Pa",
        )?;
        let pos = |name, v: f64, hi: f64, e| check(name, v, v > 0.0 && v <= hi, e);
        let nonneg = |name, v: f64, hi: f64, e| check(name, v, (0.0..=hi).contains(&v), e);
        pos(
            "belt_membrane_circ",
            p.belt_membrane_circ,
            1e10,
            "0 < value <= 1e10 N/m",
        )?;
        pos(
            "belt_membrane_lat",
            p.belt_membrane_lat,
            1e10,
            "0 < value <= 1e10 N/m",
        )?;
        pos("belt_shear", p.belt_shear, 1e10, "0 < value <= 1e10 N/m")?;
        pos(
            "belt_bending_circ",
            p.belt_bending_circ,
            1e6,
            "0 < value <= 1e6 N·m",
        )?;
        pos(
            "belt_bending_lat",
            p.belt_bending_lat,
            1e6,
            "0 < value <= 1e6 N·m",
        )?;
        nonneg("belt_twist", p.belt_twist, 1e6, "0 <= value <= 1e6 N·m")?;
        pos(
            "belt_areal_mass",
            p.belt_areal_mass,
            1e3,
            "0 < value <= 1e3 kg/m²",
        )?;
        nonneg(
            "found_radial",
            p.found_radial,
            1e9,
            "0 <= value <= 1e9 N/m²",
        )?;
        nonneg(
            "found_radial_pressure",
            p.found_radial_pressure,
            1e3,
            "0 <= value <= 1e3 m",
        )?;
        nonneg(
            "belt_translation_damping",
            p.belt_translation_damping,
            1e5,
            "0 <= value <= 1e5 N·s/m",
        )?;
        check(
            "found_lateral_coupling",
            p.found_lateral_coupling,
            (-2.0..=2.0).contains(&p.found_lateral_coupling),
            "-2 <= value <= 2",
        )?;
        nonneg(
            "found_tangential",
            p.found_tangential,
            1e9,
            "0 <= value <= 1e9 N/m²",
        )?;
        nonneg(
            "found_tangential_pressure",
            p.found_tangential_pressure,
            1e3,
            "0 <= value <= 1e3 m",
        )?;
        nonneg(
            "found_lateral",
            p.found_lateral,
            1e9,
            "0 <= value <= 1e9 N/m²",
        )?;
        check("found_radial", p.kr(), p.kr() > 0.0, "k_r0 + λ_r p > 0")?;
        check("found_tangential", p.kt(), p.kt() > 0.0, "k_t0 + λ_t p > 0")?;
        check(
            "found_lateral",
            p.found_lateral,
            p.found_lateral > 0.0,
            "found_lateral > 0",
        )?;
        nonneg(
            "damp_radial",
            p.damp_radial,
            1e6,
            "0 <= value <= 1e6 N·s/m²",
        )?;
        nonneg(
            "damp_tangential",
            p.damp_tangential,
            1e6,
            "0 <= value <= 1e6 N·s/m²",
        )?;
        nonneg(
            "damp_lateral",
            p.damp_lateral,
            1e6,
            "0 <= value <= 1e6 N·s/m²",
        )?;
        pos(
            "tread_normal_stiffness",
            p.tread_normal_stiffness,
            1e12,
            "0 < value <= 1e12 N/m³",
        )?;
        pos(
            "tread_shear_stiffness",
            p.tread_shear_stiffness,
            1e12,
            "0 < value <= 1e12 N/m³",
        )?;
        check_n("ribs", p.ribs, 1, 20, "1 <= ribs <= 20")?;
        check(
            "groove_width",
            p.groove_width,
            p.groove_width >= 0.0 && p.groove_width * (p.ribs as f64 - 1.0) < 0.8 * p.tread_width,
            "0 <= groove_width, grooves cover < 80 % of tread_width",
        )?;
        nonneg("mu", p.mu, 3.0, "0 <= mu <= 3")?;
        pos(
            "rim_inertia",
            p.rim_inertia,
            100.0,
            "0 < value <= 100 kg·m²",
        )?;
        check(
            "rolling_radius",
            p.rolling_radius,
            p.rolling_radius == 0.0
                || (p.rolling_radius > 0.5 * p.radius && p.rolling_radius <= p.radius),
            "0 (automatic) or 0.5 radius < value <= radius",
        )?;
        check_n("n_circ", p.n_circ, 24, 1000, "24 <= n_circ <= 1000")?;
        check_n("n_lat", p.n_lat, 2, 41, "2 <= n_lat <= 41")?;
        check_n("tread_sub", p.tread_sub, 1, 16, "1 <= tread_sub <= 16")?;
        check_n(
            "tread_cols_per_rib",
            p.tread_cols_per_rib,
            1,
            8,
            "1 <= tread_cols_per_rib <= 8",
        )?;
        check(
            "contact_window",
            p.contact_window,
            p.contact_window > 0.05 && p.contact_window <= std::f64::consts::FRAC_PI_2,
            "0.05 < contact_window <= pi/2 rad",
        )?;
        check(
            "contact_window",
            p.contact_window,
            p.contact_window > 3.0 * std::f64::consts::TAU / p.n_circ as f64,
            "contact_window > 3 belt elements",
        )?;
        check_n("grid_nx", p.grid_nx, 2, 4096, "2 <= grid_nx <= 4096")?;
        check_n("grid_ny", p.grid_ny, 2, 4096, "2 <= grid_ny <= 4096")?;
        pos("grid_dx", p.grid_dx, 1.0, "0 < grid_dx <= 1 m")?;
        pos("grid_dy", p.grid_dy, 1.0, "0 < grid_dy <= 1 m")?;
        let half_y = 0.5 * (p.grid_ny as f64 - 1.0) * p.grid_dy;
        check(
            "grid_ny",
            p.grid_ny as f64,
            half_y > 0.5 * p.tread_width,
            "grid half-width (grid_ny-1)*grid_dy/2 > tread_width/2 (grid too small for the patch)",
        )?;
        let half_x = 0.5 * (p.grid_nx as f64 - 1.0) * p.grid_dx;
        check(
            "grid_nx",
            p.grid_nx as f64,
            half_x > 0.03,
            "grid half-length (grid_nx-1)*grid_dx/2 > 0.03 m (grid too small for the patch)",
        )?;
        check(
            "max_substep",
            p.max_substep,
            (1e-7..=1e-2).contains(&p.max_substep),
            "1e-7 <= max_substep <= 1e-2 s",
        )?;
        nonneg(
            "newmark_dissipation",
            p.newmark_dissipation,
            0.5,
            "0 <= value <= 0.5",
        )?;
        check(
            "tolerance",
            p.tolerance,
            p.tolerance > 0.0 && p.tolerance <= 1e-3,
            "0 < tolerance <= 1e-3 m",
        )?;
        check_n(
            "max_iterations",
            p.max_iterations,
            1,
            1000,
            "1 <= max_iterations <= 1000",
        )?;
        check(
            "single_solve_tolerance",
            p.single_solve_tolerance,
            (0.0..=1e-3).contains(&p.single_solve_tolerance),
            "0 <= single_solve_tolerance <= 1e-3 m",
        )?;
        check(
            "preroll_time",
            p.preroll_time,
            (0.0..=1.0).contains(&p.preroll_time),
            "0 <= preroll_time <= 1 s",
        )?;
        Ok(())
    }
}
