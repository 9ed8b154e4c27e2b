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

/// Bond modulus given to a `Lattice` specimen by [`calibrate_layers`] [Pa].
pub const LATTICE_TEST_MODULUS: f64 = 5e8;

/// The calibrated elastic constants of one layer from the virtual confined-compression
/// test ([`calibrate_layers`]).
#[derive(Debug, Clone)]
pub struct LayerModulus {
    /// Layer index.
    pub layer: usize,
    /// Lattice planes of the layer used for the strain.
    pub planes: (usize, usize),
    /// Constrained (oedometric) modulus M = σ_v/ε_v [Pa].
    pub constrained: f64,
    /// Lateral stress ratio K0 = σ_h/σ_v on the frictionless side walls.
    pub k0: f64,
    /// Poisson ratio ν = K0/(1+K0).
    pub nu: f64,
    /// Young's modulus E = M (1+ν)(1−2ν)/(1−ν) [Pa].
    pub e: f64,
}

/// Virtual test: the specimen in its mould with frictionless side walls under a uniform
/// pressure `p` on its whole top, gravity off, static state by local damping 0.7. Per
/// layer: vertical strain between its top and bottom lattice planes (mean particle
/// displacement per plane) and lateral stress from the side-wall contacts of its particles;
/// hence M, K0, ν, E of the layer as built (bonds, packing, voids, aggregates). For
/// lattice-based specimens (seed 002 / 001 kinds; a `Lattice` is given elastic bonds of
/// modulus [`LATTICE_TEST_MODULUS`], whose affine value the test must return).
pub fn calibrate_layers(specimen: &Specimen, p: f64) -> Result<Vec<LayerModulus>, String> {
    let s = &specimen.spec;
    let a = 2.0 * s.r_max;
    let params = PavementParams {
        burgers: BurgersElement {
            km: LATTICE_TEST_MODULUS,
            cm: 1e20,
            kk: 1e20,
            ck: 1e20,
        },
        gravity: false,
        local_damping: 0.7,
        friction: 0.0,
        cohesion: Some(Cohesion {
            min_bonds: 0,
            ..Cohesion::for_r_min(s.r_min)
        }),
        ..PavementParams::default()
    };
    // Full-cover grid: one node per s/2 cell over the footprint.
    let (nx, ny) = (
        (s.length / (0.5 * a)).round() as usize,
        (s.width / (0.5 * a)).round() as usize,
    );
    let grid = Grid {
        nx,
        ny,
        dx: s.length / nx as f64,
        dy: s.width / ny as f64,
        y_centre: 0.5 * s.width,
    };
    let mut pave = Pavement::new(specimen, params, grid).map_err(|e| e.to_string())?;
    let fz = vec![-p * grid.dx * grid.dy; nx * ny];
    let zero = vec![0.0; nx * ny];
    pave.set_field(0.5 * s.length, &zero, &zero, &fz);
    let e_max = crate::specimen::layer_materials(&s.kind, 0.35)
        .iter()
        .map(|(m, _)| m.normal.km)
        .fold(1e8, f64::max);
    let wave = s.thickness / (e_max / s.density).sqrt();
    let plane_of = |z: f64| ((-z / a) - 0.5).round().max(0.0) as usize;
    let nz = (s.thickness / a).floor() as usize;
    let mean_uz = |pave: &Pavement| {
        let pp = &pave.simulation().state.particles;
        let mut sum = vec![0.0; nz];
        let mut cnt = vec![0usize; nz];
        for (g, x0) in pave.initial_positions().iter().enumerate() {
            let k = plane_of(x0.z).min(nz - 1);
            sum[k] += pp.position(g as u32).z - x0.z;
            cnt[k] += 1;
        }
        sum.iter()
            .zip(&cnt)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
            .collect::<Vec<f64>>()
    };
    let mut last = 0.0;
    for _ in 0..60 {
        pave.advance(10.0 * wave).map_err(|e| e.to_string())?;
        let u = mean_uz(&pave);
        if ((u[0] - last) / u[0]).abs() < 1e-4 {
            break;
        }
        last = u[0];
    }
    let u = mean_uz(&pave);
    // Layer of each plane (from the particles' tags).
    let nl = s.kind.layers().len().max(1);
    let mut plane_layer = vec![usize::MAX; nz];
    for (x0, t) in pave.initial_positions().iter().zip(pave_tags(&pave)) {
        let k = plane_of(x0.z).min(nz - 1);
        plane_layer[k] = plane_layer[k].min(crate::specimen::layer_of(t) as usize);
    }
    let forces = pave.simulation().contact_forces();
    let pp = &pave.simulation().state.particles;
    let mut out = Vec::new();
    for l in 0..nl {
        let planes: Vec<usize> = (0..nz).filter(|&k| plane_layer[k] == l).collect();
        let (Some(&k0), Some(&k1)) = (planes.first(), planes.last()) else {
            continue;
        };
        if k1 <= k0 {
            continue;
        }
        let strain = (u[k1] - u[k0]) / ((k1 - k0) as f64 * a); // compression: u[k0] < u[k1]
        let constrained = p / strain.abs().max(1e-300);
        // side walls are walls 1..=4 (model.rs); their normal force on this layer's planes
        let mut fh = 0.0;
        for cf in forces
            .iter()
            .filter(|c| c.wall.is_some_and(|w| (1..=4).contains(&w)))
        {
            let k = plane_of(pave.initial_positions()[cf.i as usize].z).min(nz - 1);
            if (k0..=k1).contains(&k) {
                fh += cf.force.norm();
            }
        }
        let _ = pp;
        let h = (k1 - k0 + 1) as f64 * a;
        let sigma_h = fh / (2.0 * (s.length + s.width) * h);
        let k0r = sigma_h / p;
        let nu = k0r / (1.0 + k0r);
        let e = constrained * (1.0 + nu) * (1.0 - 2.0 * nu) / (1.0 - nu);
        out.push(LayerModulus {
            layer: l,
            planes: (k0, k1),
            constrained,
            k0: k0r,
            nu,
            e,
        });
    }
    Ok(out)
}

fn pave_tags(pave: &Pavement) -> Vec<u32> {
    let p = &pave.simulation().state.particles;
    (0..pave.len() as u32).map(|g| p.tag[p.idx(g)]).collect()
}

/// Result of [`layered_circular_load`].
#[derive(Debug, Clone)]
pub struct LayeredCheck {
    /// Particles.
    pub particles: usize,
    /// The layered-elastic system used (per-layer calibrated E, ν; rigid base).
    pub system: LayeredSystem,
    /// Pressure (applied force / π a²) [Pa] and radius [m].
    pub load: (f64, f64),
    /// Median deflection of the top-plane particles within 1.5 spacings of the axis, and the
    /// layered-elastic value at depth s/2 [m], down positive.
    pub deflection: (f64, f64),
    /// (depth, DEM σ_zz averaged over the columns within 1.5 spacings of the axis,
    /// layered σ_zz on the axis) at every plane interface [m, Pa].
    pub stress: Vec<(f64, f64, f64)>,
    /// Bonds at the start and intact at the end.
    pub bonds: (usize, usize),
}

/// A lattice-based (layered) specimen under a uniform pressure `p` on a circle of radius
/// `a` centred on its top, static (local damping 0.7, gravity off), against the layered
/// elastic solution with each layer's calibrated modulus `moduli` (from
/// [`calibrate_layers`] on the same specimen) on a rigid bonded base. Layer thicknesses are
/// those of the specimen's lattice planes.
pub fn layered_circular_load(
    specimen: &Specimen,
    moduli: &[LayerModulus],
    a: f64,
    p: f64,
) -> Result<LayeredCheck, String> {
    let s = &specimen.spec;
    let sp = 2.0 * s.r_max;
    let nz = (s.thickness / sp).floor() as usize;
    let params = PavementParams {
        gravity: false,
        local_damping: 0.7,
        cohesion: Some(Cohesion {
            min_bonds: 0,
            ..Cohesion::for_r_min(s.r_min)
        }),
        ..PavementParams::default()
    };
    let d = 0.25 * sp;
    let m = 2 * ((a / d).ceil() as usize + 1) + 1;
    let grid = Grid {
        nx: m,
        ny: m,
        dx: d,
        dy: d,
        y_centre: 0.5 * s.width,
    };
    let mut pave = Pavement::new(specimen, params, grid).map_err(|e| e.to_string())?;
    let fz = crate::loads::pressure_field(m, m, d, d, p, 16, |x, y| x * x + y * y < a * a);
    let zero = vec![0.0; m * m];
    pave.set_field(0.5 * s.length, &zero, &zero, &fz);
    let pressure = -pave.applied_force().z / (std::f64::consts::PI * a * a);
    let bonds0 = pave.bonds();
    let centre = Vector3::new(0.5 * s.length, 0.5 * s.width, 0.0);
    let rho = 1.5 * sp;
    let plane_of = |z: f64| ((-z / sp) - 0.5).round().max(0.0) as usize;
    let near: Vec<u32> = (0..pave.len() as u32)
        .filter(|&g| {
            let c = pave.initial_positions()[g as usize];
            (c.x - centre.x).hypot(c.y - centre.y) <= rho
        })
        .collect();
    let top: Vec<u32> = near
        .iter()
        .copied()
        .filter(|&g| plane_of(pave.initial_positions()[g as usize].z) == 0)
        .collect();
    // median: a top ball left without bonds by the voids drops into the hole below it
    // (≈ 2 mm, whatever the load) and must not dominate a mean
    let deflect = |pave: &Pavement| {
        let mut u: Vec<f64> = top
            .iter()
            .map(|&g| -pave.tracked_displacement_of(g).z)
            .collect();
        u.sort_by(f64::total_cmp);
        u.get(u.len() / 2).copied().unwrap_or(0.0)
    };
    let e_max = moduli.iter().map(|l| l.e).fold(1e8, f64::max);
    let wave = s.thickness / (10.0 * e_max / s.density).sqrt();
    let mut last = 0.0;
    for _ in 0..60 {
        pave.advance(10.0 * wave).map_err(|e| e.to_string())?;
        let w = deflect(&pave);
        if ((w - last) / w).abs() < 1e-4 {
            break;
        }
        last = w;
    }
    let w = deflect(&pave);
    // layers from the specimen's planes
    let tags = pave_tags(&pave);
    let mut plane_layer = vec![usize::MAX; nz];
    for (x0, t) in pave.initial_positions().iter().zip(&tags) {
        let k = plane_of(x0.z).min(nz - 1);
        plane_layer[k] = plane_layer[k].min(crate::specimen::layer_of(*t) as usize);
    }
    let mut layers = Vec::new();
    for l in moduli {
        let planes = plane_layer.iter().filter(|&&x| x == l.layer).count();
        layers.push(Layer {
            e: l.e,
            nu: l.nu.clamp(0.0, 0.49),
            h: planes as f64 * sp,
        });
    }
    let system = LayeredSystem {
        layers,
        base: Base::Rigid,
    };
    system.validate()?;
    let deflection = (w, system.axis(pressure, a, 0.5 * sp, 400.0).uz);
    // stress at plane interfaces: vertical contact forces between planes k, k+1 of the
    // columns near the axis, over their cells
    let forces = pave.simulation().contact_forces();
    let near_set: std::collections::HashSet<u32> = near.iter().copied().collect();
    let cells = {
        let mut cols = std::collections::HashSet::new();
        for &g in &near {
            let c = pave.initial_positions()[g as usize];
            cols.insert(((c.x / sp) as i64, (c.y / sp) as i64));
        }
        cols.len()
    };
    let mut sum = vec![0.0; nz];
    for cf in &forces {
        let Some(j) = cf.j else { continue };
        if !(near_set.contains(&cf.i) && near_set.contains(&j)) {
            continue;
        }
        let (zi, zj) = (
            pave.initial_positions()[cf.i as usize].z,
            pave.initial_positions()[j as usize].z,
        );
        let (ki, kj) = (plane_of(zi), plane_of(zj));
        if ki.abs_diff(kj) != 1 || cf.normal.z.abs() < 0.9 {
            continue;
        }
        // force on the upper particle, vertical
        let up = if ki < kj { cf.force.z } else { -cf.force.z };
        sum[ki.min(kj)] += up;
    }
    let mut stress = Vec::new();
    for (k, f) in sum.iter().enumerate().take(nz - 1) {
        let z = (k + 1) as f64 * sp;
        stress.push((
            z,
            -f / (cells as f64 * sp * sp),
            system.axis(pressure, a, z, 400.0).szz,
        ));
    }
    Ok(LayeredCheck {
        particles: pave.len(),
        system,
        load: (pressure, a),
        deflection,
        stress,
        bonds: (bonds0, pave.bonds()),
    })
}
