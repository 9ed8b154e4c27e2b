//! Verification runs of the pavement model against elasticity (used by tests and
//! examples): a simple-cubic lattice under a uniform pressure on a circular area, compared
//! with Boussinesq (half-space) and with the layered-elastic solution of the lattice's own
//! geometry (one layer on a rigid bonded base, [`crate::layered`]).
//!
//! The lattice is isotropic when the shear and normal contact stiffnesses are equal
//! (`k_t = k_n`, i.e. Poisson ratio ν = −0.5 in the Burgers shear conversion): with
//! spacing s and `K = E·L = E·s`, its affine elastic constants are `C11 = E`, `C12 = 0`,
//! `C44 = E/2`: an isotropic solid with modulus E and Poisson ratio 0. The Burgers element
//! is made elastic (Maxwell dashpot and Kelvin spring 1e20: no creep, no delay), the
//! contacts bonded (they hold tension), the bottom bonded (rigid rough base), gravity off,
//! PFC local damping 0.7 to reach the static state.

use dem_engine::Vector3;
use dem_engine::contact::BurgersElement;

use crate::layered::{AxisResponse, Base, Layer, LayeredSystem, boussinesq_axis};
use crate::model::{Cohesion, Grid, Pavement, PavementParams};
use crate::specimen::{Kind, Specimen, SpecimenSpec};

/// Result of [`lattice_circular_load`].
#[derive(Debug, Clone)]
pub struct CircularLoadCheck {
    /// Particles.
    pub particles: usize,
    /// Lattice spacing s [m].
    pub spacing: f64,
    /// Load radius a [m] and mean pressure of the applied node forces [Pa].
    pub radius: f64,
    /// Pressure: total applied force / (π a²) [Pa].
    pub pressure: f64,
    /// Lattice modulus E (= Km) [Pa].
    pub modulus: f64,
    /// Layer thickness H [m].
    pub thickness: f64,
    /// Deflection of the particle on the axis at the top (centre at depth s/2) [m], down
    /// positive; with the layered (rigid base) and Boussinesq values at that depth.
    pub deflection: (f64, AxisResponse, AxisResponse),
    /// (depth z, lattice σ_zz, layered, Boussinesq) on the axis at the contacts between
    /// layers [m, Pa] (compression negative).
    pub stress: Vec<(f64, f64, f64, f64)>,
    /// DEM time simulated and relative change of the deflection over its last 10 %.
    pub settled: (f64, f64),
}

/// Runs the lattice check: `n` × `n` columns (odd: one column on the axis), `nz` layers of
/// spheres of radius `r`, load radius `a_over_s` spacings, pressure `p`.
pub fn lattice_circular_load(
    n: usize,
    nz: usize,
    r: f64,
    a_over_s: f64,
    p: f64,
) -> Result<CircularLoadCheck, String> {
    if n.is_multiple_of(2) {
        return Err("the lattice needs an odd number of columns (one on the axis)".into());
    }
    let s = 2.0 * r;
    let l = n as f64 * s;
    let h = nz as f64 * s;
    let spec = SpecimenSpec {
        kind: Kind::Lattice,
        length: l,
        width: l,
        thickness: h * (1.0 + 1e-9),
        r_min: r,
        r_max: r,
        ..SpecimenSpec::default()
    };
    let specimen = Specimen::generate(&spec).map_err(|e| e.to_string())?;
    let e = 1e8;
    let params = PavementParams {
        burgers: BurgersElement {
            km: e,
            cm: 1e20,
            kk: 1e20,
            ck: 1e20,
        },
        nu: -0.5,
        gravity: false,
        local_damping: 0.7,
        dt_safety: 0.1,
        cohesion: Some(Cohesion {
            strength: None,
            min_bonds: 0,
            ..Cohesion::for_r_min(r)
        }),
        ..PavementParams::default()
    };
    // Node forces: p × (cell ∩ circle), by 16 × 16 sub-samples per cell, on a grid of
    // spacing s/4 covering the circle.
    let a = a_over_s * s;
    let d = 0.25 * s;
    let m = 2 * ((a / d).ceil() as usize + 1) + 1;
    let grid = Grid {
        nx: m,
        ny: m,
        dx: d,
        dy: d,
        y_centre: 0.5 * l,
    };
    let mut pave = Pavement::new(&specimen, params, grid).map_err(|e| e.to_string())?;
    let mut fz = vec![0.0; m * m];
    let sub = 16;
    for iy in 0..m {
        for ix in 0..m {
            let (x, y) = (
                (ix as f64 - (m as f64 - 1.0) / 2.0) * d,
                (iy as f64 - (m as f64 - 1.0) / 2.0) * d,
            );
            let mut inside = 0;
            for sy in 0..sub {
                for sx in 0..sub {
                    let px = x + ((sx as f64 + 0.5) / sub as f64 - 0.5) * d;
                    let py = y + ((sy as f64 + 0.5) / sub as f64 - 0.5) * d;
                    inside += (px * px + py * py < a * a) as usize;
                }
            }
            fz[iy * m + ix] = -p * d * d * inside as f64 / (sub * sub) as f64;
        }
    }
    let zero = vec![0.0; m * m];
    pave.set_field(0.5 * l, &zero, &zero, &fz);
    let total = -pave.applied_force().z;
    let pressure = total / (std::f64::consts::PI * a * a);
    // Axis column: i = j = (n − 1)/2; gid = k n² + j n + i.
    let c = (n - 1) / 2;
    let axis = |k: usize| (k * n * n + c * n + c) as u32;
    // Static state: the slowest mode is the layer's vertical one, period ~ 4H/c_p.
    let wave = h / (e / 2400.0f64).sqrt();
    let chunk = 10.0 * wave;
    let mut last = 0.0;
    let mut t = 0.0;
    let mut change = f64::INFINITY;
    for _ in 0..40 {
        pave.advance(chunk).map_err(|e| e.to_string())?;
        t += chunk;
        let w = -pave.tracked_displacement_of(axis(0)).z;
        change = ((w - last) / w).abs();
        last = w;
        if change < 1e-4 {
            break;
        }
    }
    let w_top = last;
    let layered = LayeredSystem {
        layers: vec![Layer { e, nu: 0.0, h }],
        base: Base::Rigid,
    };
    let z_top = 0.5 * s;
    let deflection = (
        w_top,
        layered.axis(pressure, a, z_top, 400.0),
        boussinesq_axis(pressure, a, e, 0.0, z_top),
    );
    // Vertical stress from the axis column's vertical contacts.
    let forces = pave.simulation().contact_forces();
    let mut stress = Vec::new();
    for k in 0..nz - 1 {
        let (gi, gj) = (axis(k), axis(k + 1));
        let f = forces.iter().find(|cf| {
            cf.j.is_some_and(|j| (cf.i == gi && j == gj) || (cf.i == gj && j == gi))
        });
        if let Some(cf) = f {
            // force on the upper particle i from the lower one, vertical component; the
            // contact is compressive when the lower pushes the upper up.
            let fz_on_upper = if cf.i == gi { cf.force.z } else { -cf.force.z };
            let z = (k + 1) as f64 * s;
            stress.push((
                z,
                -fz_on_upper / (s * s),
                layered.axis(pressure, a, z, 400.0).szz,
                boussinesq_axis(pressure, a, e, 0.0, z).szz,
            ));
        }
    }
    Ok(CircularLoadCheck {
        particles: pave.len(),
        spacing: s,
        radius: a,
        pressure,
        modulus: e,
        thickness: h,
        deflection,
        stress,
        settled: (t, change),
    })
}

impl Pavement {
    /// Displacement of particle `gid` from its initial position [m].
    pub fn tracked_displacement_of(&self, gid: u32) -> Vector3<f64> {
        self.simulation().state.particles.position(gid) - self.initial_positions()[gid as usize]
    }
}
