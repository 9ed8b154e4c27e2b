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
    /// Lattice planes of the layer (first, last).
    pub planes: (usize, usize),
    /// Lattice planes between which the strain was measured: the layer's planes without
    /// the loaded top plane of the specimen and without the layer's own first and last
    /// plane (interfaces), when at least two planes are left; otherwise all its planes.
    pub gauge: (usize, usize),
    /// Constrained (oedometric) modulus M = σ_v/ε_v [Pa].
    pub constrained: f64,
    /// Lateral stress ratio K0 = σ_h/σ_v on the frictionless side walls.
    pub k0: f64,
    /// Poisson ratio ν = K0/(1+K0).
    pub nu: f64,
    /// Young's modulus E = M (1+ν)(1−2ν)/(1−ν) [Pa].
    pub e: f64,
    /// The constrained modulus from all the layer's planes (loaded top plane and
    /// interface planes included: the earlier definition) [Pa], for comparison.
    pub constrained_all_planes: f64,
}

/// Virtual test: the specimen in its mould with frictionless side walls under a uniform
/// pressure `p` on its whole top, gravity off, static state by local damping 0.7. Per
/// layer: vertical strain between its top and bottom lattice planes (mean particle
/// displacement per plane) and lateral stress from the side-wall contacts of its particles;
/// hence M, K0, ν, E of the layer as built (bonds, packing, voids, aggregates). For
/// lattice-based specimens (seed 002 / 001 kinds; a `Lattice` is given elastic bonds of
/// modulus [`LATTICE_TEST_MODULUS`], whose affine value the test must return).
pub fn calibrate_layers(
    specimen: &Specimen,
    p: f64,
    bond_nu: f64,
) -> Result<Vec<LayerModulus>, String> {
    let s = &specimen.spec;
    let a = 2.0 * s.r_max;
    let params = PavementParams {
        burgers: BurgersElement {
            km: LATTICE_TEST_MODULUS,
            cm: 1e20,
            kk: 1e20,
            ck: 1e20,
        },
        nu: bond_nu,
        gravity: false,
        local_damping: 0.7,
        friction: 0.0,
        cohesion: Some(Cohesion::for_r_min(s.r_min)),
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
    let e_max = crate::specimen::layer_materials(&s.kind, 0.35, crate::model::AGGREGATE_RATIO)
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
        // Gauge planes: away from the loaded top plane (its balls over voids sink into them,
        // a surface effect, not the layer's bulk response) and from the interfaces.
        let (g0, g1) = if k1 >= k0 + 3 {
            (k0 + 1, k1 - 1)
        } else if k0 == 0 && k1 >= 2 {
            (1, k1)
        } else {
            (k0, k1)
        };
        let strain = (u[g1] - u[g0]) / ((g1 - g0) as f64 * a); // compression: u[g0] < u[g1]
        let constrained = p / strain.abs().max(1e-300);
        let constrained_all_planes =
            p / ((u[k1] - u[k0]) / ((k1 - k0) as f64 * a)).abs().max(1e-300);
        // side walls are walls 1..=4 (model.rs); their normal force on the gauge planes
        let mut fh = 0.0;
        for cf in forces
            .iter()
            .filter(|c| c.wall.is_some_and(|w| (1..=4).contains(&w)))
        {
            let k = plane_of(pave.initial_positions()[cf.i as usize].z).min(nz - 1);
            if (g0..=g1).contains(&k) {
                fh += cf.force.norm();
            }
        }
        let _ = pp;
        let h = (g1 - g0 + 1) as f64 * a;
        let sigma_h = fh / (2.0 * (s.length + s.width) * h);
        let k0r = sigma_h / p;
        let nu = k0r / (1.0 + k0r);
        let e = constrained * (1.0 + nu) * (1.0 - 2.0 * nu) / (1.0 - nu);
        out.push(LayerModulus {
            layer: l,
            planes: (k0, k1),
            gauge: (g0, g1),
            constrained,
            k0: k0r,
            nu,
            e,
            constrained_all_planes,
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
    /// Particles (after pruning loose balls with fewer than 3 bonds).
    pub particles: usize,
    /// The layered-elastic system used (per-layer calibrated E, ν; rigid base).
    pub system: LayeredSystem,
    /// Pressure (applied force / π a²) [Pa] and radius [m].
    pub load: (f64, f64),
    /// Deflection, same definition on both sides: DEM — the work-conjugate mean
    /// Σ F_i u_i / Σ F_i over the loaded balls (vertical force and displacement); layered
    /// — the mean of u_z over the loaded disk at the depth of the top balls' centres
    /// (s/2) [m], down positive.
    pub deflection: (f64, f64),
    /// Loaded balls (nonzero vertical load).
    pub loaded: usize,
    /// Median deflection of the top-plane balls within max(1.5 s, a/2) of the axis, and the
    /// layered value on the axis at depth s/2 [m] (secondary: a local measure).
    pub axis_deflection: (f64, f64),
    /// (depth, DEM σ_zz over the columns within max(1.5 s, a/2) of the axis, layered σ_zz
    /// averaged over the same columns' centres, layered σ_zz on the axis) at every plane
    /// interface [m, Pa].
    pub stress: Vec<(f64, f64, f64, f64)>,
    /// (depth, DEM σ_zz over the columns whose centres lie within the loaded circle r ≤ a,
    /// layered σ_zz averaged over the same columns' centres) at every plane interface
    /// [m, Pa]: an average over the load's footprint, less sensitive to the single
    /// aggregates and voids under the axis.
    pub disk_stress: Vec<(f64, f64, f64)>,
    /// (depth of the plane's centres, DEM mean u_z of the plane's balls in the columns within
    /// max(1.5 s, a/2) of the axis, layered u_z averaged over the same columns' centres) for
    /// every lattice plane [m]: where the two deflections part.
    pub profile: Vec<(f64, f64, f64)>,
    /// Bonds at the start and intact at the end.
    pub bonds: (usize, usize),
    /// DEM time simulated [s] and the relative change of the deflection over the last
    /// settling chunk.
    pub settled: (f64, f64),
}

/// A lattice-based (layered) specimen under a uniform pressure `p` on a circle of radius
/// `a` centred on its top, static (local damping 0.7, gravity off), against the layered
/// elastic solution with each layer's calibrated modulus `moduli` (from
/// [`calibrate_layers`] on the same specimen) on a rigid bonded
/// base. Layer thicknesses are those of the specimen's lattice planes. Balls with fewer
/// than 3 bonds are pruned (as in the calibration).
pub fn layered_circular_load(
    specimen: &Specimen,
    moduli: &[LayerModulus],
    a: f64,
    p: f64,
    bond_nu: f64,
) -> Result<LayeredCheck, String> {
    layered_patches_load(specimen, moduli, a, p, bond_nu, &[0.0])
}

/// [`layered_circular_load`] with several circular patches of radius `a` centred at the
/// x offsets `centres` from the specimen's centre (seed 003's twin patches: two), the
/// layered solution by superposition. Deflection: the work-conjugate mean over all loaded
/// balls ↔ the mean over the patches of each patch's disk mean of all patches' u_z
/// ([`LayeredSystem::disk_mean_at`]); the "axis" columns are those around the specimen's
/// centre (between twin patches), the "disk" columns those inside any patch.
pub fn layered_patches_load(
    specimen: &Specimen,
    moduli: &[LayerModulus],
    a: f64,
    p: f64,
    bond_nu: f64,
    centres: &[f64],
) -> Result<LayeredCheck, String> {
    let s = &specimen.spec;
    if centres.is_empty() {
        return Err("at least one patch centre is needed".into());
    }
    let reach = centres.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let sp = 2.0 * s.r_max;
    let nz = (s.thickness / sp).floor() as usize;
    if a <= sp || 2.0 * a >= s.width || 2.0 * (a + reach) >= s.length {
        return Err(format!(
            "load radius {a} m (patches at x offsets {centres:?} m) must exceed one spacing ({sp} m) and fit the specimen"
        ));
    }
    let params = PavementParams {
        // a `Lattice` gets the elastic bonds of the calibration (layered kinds use their
        // seeds' bond materials whatever this is)
        burgers: BurgersElement {
            km: LATTICE_TEST_MODULUS,
            cm: 1e20,
            kk: 1e20,
            ck: 1e20,
        },
        nu: bond_nu,
        gravity: false,
        local_damping: 0.7,
        cohesion: Some(Cohesion::for_r_min(s.r_min)),
        ..PavementParams::default()
    };
    let d = 0.25 * sp;
    let m = 2 * ((a / d).ceil() as usize + 1) + 1;
    let mx = 2 * (((a + reach) / d).ceil() as usize + 1) + 1;
    let grid = Grid {
        nx: mx,
        ny: m,
        dx: d,
        dy: d,
        y_centre: 0.5 * s.width,
    };
    let mut pave = Pavement::new(specimen, params, grid).map_err(|e| e.to_string())?;
    let fz = crate::loads::pressure_field(mx, m, d, d, p, 16, |x, y| {
        centres.iter().any(|c| (x - c).powi(2) + y * y < a * a)
    });
    let zero = vec![0.0; mx * m];
    pave.set_field(0.5 * s.length, &zero, &zero, &fz);
    let pressure = -pave.applied_force().z / (centres.len() as f64 * std::f64::consts::PI * a * a);
    // layered σ_zz / u_z at a point (x, y offsets from the specimen's centre), superposed
    let off = |x: f64, y: f64| -> Vec<f64> { centres.iter().map(|c| (x - c).hypot(y)).collect() };
    let bonds0 = pave.bonds();
    // loaded balls and their vertical loads
    let loads: Vec<(u32, f64)> = {
        let pp = &pave.simulation().state.particles;
        (0..pave.len() as u32)
            .map(|g| (g, -pp.ext_force[pp.idx(g)].z))
            .filter(|&(_, f)| f != 0.0)
            .collect()
    };
    let total: f64 = loads.iter().map(|&(_, f)| f).sum();
    let centre = Vector3::new(0.5 * s.length, 0.5 * s.width, 0.0);
    // columns averaged for the stress and the profile: within max(1.5 s, a/2) of the axis
    // (the aggregates are up to several spacings across: a wider average is less noisy)
    let rho = (1.5 * sp).max(0.5 * a);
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
    let deflect = |pave: &Pavement| {
        loads
            .iter()
            .map(|&(g, f)| -f * pave.tracked_displacement_of(g).z)
            .sum::<f64>()
            / total
    };
    let e_max = moduli.iter().map(|l| l.e).fold(1e8, f64::max);
    let wave = s.thickness / (10.0 * e_max / s.density).sqrt();
    let mut last = 0.0;
    let (mut t, mut change) = (0.0, f64::INFINITY);
    for _ in 0..60 {
        pave.advance(10.0 * wave).map_err(|e| e.to_string())?;
        t += 10.0 * wave;
        let w = deflect(&pave);
        change = ((w - last) / w).abs();
        last = w;
        if change < 1e-4 {
            break;
        }
    }
    let w = deflect(&pave);
    let w_axis = {
        let mut u: Vec<f64> = top
            .iter()
            .map(|&g| -pave.tracked_displacement_of(g).z)
            .collect();
        u.sort_by(f64::total_cmp);
        u.get(u.len() / 2).copied().unwrap_or(0.0)
    };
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
        if planes == 0 {
            continue;
        }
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
    let deflection = (
        w,
        centres
            .iter()
            .map(|c| {
                centres
                    .iter()
                    .map(|o| {
                        system
                            .disk_mean_at(pressure, a, (c - o).abs(), 0.5 * sp, 400.0)
                            .uz
                    })
                    .sum::<f64>()
            })
            .sum::<f64>()
            / centres.len() as f64,
    );
    let sum_at = |x: f64, y: f64, z: f64, uz: bool| -> f64 {
        off(x, y)
            .iter()
            .map(|&r| {
                let v = system.at(pressure, a, r, z, 400.0);
                if uz { v.uz } else { v.szz }
            })
            .sum()
    };
    let axis_deflection = (w_axis, sum_at(0.0, 0.0, 0.5 * sp, true));
    // stress at plane interfaces: vertical contact forces between planes k, k+1 of the
    // columns near the axis, over their cells
    let forces = pave.simulation().contact_forces();
    let near_set: std::collections::HashSet<u32> = near.iter().copied().collect();
    let columns: Vec<(f64, f64)> = {
        let mut cols = std::collections::BTreeSet::new();
        for &g in &near {
            let c = pave.initial_positions()[g as usize];
            cols.insert(((c.x / sp) as i64, (c.y / sp) as i64));
        }
        cols.iter()
            .map(|&(i, j)| {
                (
                    (i as f64 + 0.5) * sp - centre.x,
                    (j as f64 + 0.5) * sp - centre.y,
                )
            })
            .collect()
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
    let mut profile = Vec::new();
    for k in 0..nz {
        let balls: Vec<u32> = near
            .iter()
            .copied()
            .filter(|&g| plane_of(pave.initial_positions()[g as usize].z) == k)
            .collect();
        if balls.is_empty() {
            continue;
        }
        let z = (k as f64 + 0.5) * sp;
        let dem = balls
            .iter()
            .map(|&g| -pave.tracked_displacement_of(g).z)
            .sum::<f64>()
            / balls.len() as f64;
        let lay = columns
            .iter()
            .map(|&(x, y)| sum_at(x, y, z, true))
            .sum::<f64>()
            / columns.len() as f64;
        profile.push((z, dem, lay));
    }
    let mut stress = Vec::new();
    for (k, f) in sum.iter().enumerate().take(nz - 1) {
        let z = (k + 1) as f64 * sp;
        let mean = columns
            .iter()
            .map(|&(x, y)| sum_at(x, y, z, false))
            .sum::<f64>()
            / columns.len() as f64;
        stress.push((
            z,
            -f / (columns.len() as f64 * sp * sp),
            mean,
            sum_at(0.0, 0.0, z, false),
        ));
    }
    // the same over the columns inside the loaded circle
    let disk_stress = {
        let inside = |g: u32| {
            let c = pave.initial_positions()[g as usize];
            centres
                .iter()
                .any(|o| (c.x - centre.x - o).hypot(c.y - centre.y) <= a)
        };
        let mut cols = std::collections::BTreeSet::new();
        for g in (0..pave.len() as u32).filter(|&g| inside(g)) {
            let c = pave.initial_positions()[g as usize];
            cols.insert(((c.x / sp) as i64, (c.y / sp) as i64));
        }
        let radii: Vec<(f64, f64)> = cols
            .iter()
            .map(|&(i, j)| {
                (
                    (i as f64 + 0.5) * sp - centre.x,
                    (j as f64 + 0.5) * sp - centre.y,
                )
            })
            .collect();
        let mut sum = vec![0.0; nz];
        for cf in &forces {
            let Some(j) = cf.j else { continue };
            if !(inside(cf.i) && inside(j)) {
                continue;
            }
            let (ki, kj) = (
                plane_of(pave.initial_positions()[cf.i as usize].z),
                plane_of(pave.initial_positions()[j as usize].z),
            );
            if ki.abs_diff(kj) != 1 || cf.normal.z.abs() < 0.9 {
                continue;
            }
            sum[ki.min(kj)] += if ki < kj { cf.force.z } else { -cf.force.z };
        }
        sum.iter()
            .enumerate()
            .take(nz - 1)
            .map(|(k, f)| {
                let z = (k + 1) as f64 * sp;
                let lay = radii
                    .iter()
                    .map(|&(x, y)| sum_at(x, y, z, false))
                    .sum::<f64>()
                    / radii.len() as f64;
                (z, -f / (radii.len() as f64 * sp * sp), lay)
            })
            .collect()
    };
    Ok(LayeredCheck {
        particles: pave.len(),
        system,
        load: (pressure, a),
        deflection,
        loaded: loads.len(),
        axis_deflection,
        stress,
        disk_stress,
        profile,
        bonds: (bonds0, pave.bonds()),
        settled: (t, change),
    })
}

/// The layers of a lattice-based specimen as [`LayerModulus`] records with a nominal
/// modulus `e` and Poisson ratio `nu` (no test run): the starting point of
/// [`calibrate_by_plate`] when the confined test is skipped (the back-calculated E does not
/// depend on the starting E; ν is then the nominal one).
pub fn nominal_layers(specimen: &Specimen, e: f64, nu: f64) -> Vec<LayerModulus> {
    let sp = 2.0 * specimen.spec.r_max;
    let nz = (specimen.spec.thickness / sp).floor() as usize;
    let plane_of = |z: f64| ((-z / sp) - 0.5).round().max(0.0) as usize;
    let nl = specimen.spec.kind.layers().len().max(1);
    let mut planes = vec![(usize::MAX, 0usize); nl];
    for (c, &t) in specimen.pos.iter().zip(&specimen.tag) {
        let (k, l) = (
            plane_of(c.z).min(nz.saturating_sub(1)),
            (crate::specimen::layer_of(t) as usize).min(nl - 1),
        );
        planes[l] = (planes[l].0.min(k), planes[l].1.max(k));
    }
    planes
        .iter()
        .enumerate()
        .filter(|(_, p)| p.0 != usize::MAX)
        .map(|(layer, &p)| LayerModulus {
            layer,
            planes: p,
            gauge: p,
            constrained: e,
            k0: 0.0,
            nu,
            e,
            constrained_all_planes: e,
        })
        .collect()
}

/// Calibration by a virtual plate-load test, per layer: a homogeneous block of the layer's
/// material (same generator, [`Specimen::layer_block`], aggregates no larger than the
/// layer is thick in `specimen`), `block` = (side, thickness) [m], on a rigid bonded base,
/// under the same circular load (radius `a`, pressure `p`) as the check; the layer's E is
/// back-calculated from the work-conjugate deflection with the layered solution of the
/// block (one layer, rigid base, ν of the confined test `confined`): the deflection of a
/// homogeneous layer is ∝ 1/E at fixed ν, so `E = E_confined · w_layered / w_DEM`. The
/// state the layer is in under a local load (shear, the loaded surface) is in the test; the
/// other layers and the interfaces are not. Returns the moduli and each block's check.
pub fn calibrate_by_plate(
    specimen: &Specimen,
    confined: &[LayerModulus],
    block: (f64, f64),
    a: f64,
    p: f64,
    bond_nu: f64,
) -> Result<Vec<(LayerModulus, LayeredCheck)>, String> {
    let s = &specimen.spec;
    let sp = 2.0 * s.r_max;
    let mut out = Vec::new();
    for c in confined {
        let h = (c.planes.1 - c.planes.0 + 1) as f64 * sp;
        let spec = SpecimenSpec {
            length: block.0,
            width: block.0,
            thickness: block.1,
            ..s.clone()
        };
        let b = Specimen::layer_block(&spec, c.layer, h).map_err(|e| e.to_string())?;
        let r = layered_circular_load(&b, std::slice::from_ref(c), a, p, bond_nu)?;
        let (w, wl) = r.deflection;
        if !(w.is_finite() && w > 0.0) {
            return Err(format!(
                "plate test of layer {}: deflection {w} is not positive",
                c.layer
            ));
        }
        let m = LayerModulus {
            e: c.e * wl / w,
            ..c.clone()
        };
        out.push((m, r));
    }
    Ok(out)
}
