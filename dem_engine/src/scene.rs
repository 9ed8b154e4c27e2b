//! Scene helpers: the performance-anchor bed (`../shared/bench/dem_anchor.liggghts`) and a
//! reader for LIGGGHTS `custom` dumps (`id x y z vx vy vz omegax omegay omegaz radius`).

use crate::{DemError, Particles, Vector3};
use rand::{RngExt, SeedableRng};

/// Anchor bed constants: R = 2 mm, ρ = 2700 kg/m³, lattice a = 4.4 mm, box 0.3×0.3×0.1 m.
pub const ANCHOR_RADIUS: f64 = 0.002;
/// density (kg/m³)
pub const ANCHOR_DENSITY: f64 = 2700.0;
/// box upper corner (m)
pub const ANCHOR_BOX: [f64; 3] = [0.3, 0.3, 0.1];

/// The jittered simple-cubic lattice of the anchor: points (i a, j a, k a), i, j = 1..67,
/// k = 1..nz, each coordinate displaced uniformly in [−0.2, 0.2] mm (seeded PCG; LIGGGHTS'
/// own random stream differs, the statistics do not).
pub fn anchor_lattice(nz: usize, seed: u64) -> Particles {
    let a = 0.0044;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut p = Particles::default();
    for k in 1..=nz {
        for j in 1..=67 {
            for i in 1..=67 {
                let mut x = Vector3::new(i as f64 * a, j as f64 * a, k as f64 * a);
                for c in 0..3 {
                    x[c] += rng.random_range(-0.0002..0.0002);
                }
                p.add_sphere(x, ANCHOR_RADIUS, ANCHOR_DENSITY);
            }
        }
    }
    p
}

/// Read a LIGGGHTS custom dump with columns `id x y z vx vy vz omegax omegay omegaz radius`
/// (ids may be in any order; particles are created in id order) with density `rho`.
pub fn read_liggghts_dump(path: &str, rho: f64) -> Result<Particles, DemError> {
    let text = std::fs::read_to_string(path).map_err(|source| DemError::Io {
        path: path.to_string(),
        source,
    })?;
    let mut lines = text.lines().enumerate();
    let mut rows: Vec<(u64, [f64; 10])> = Vec::new();
    let mut in_atoms = false;
    for (ln, line) in &mut lines {
        if line.starts_with("ITEM: ATOMS") {
            let cols: Vec<&str> = line.split_whitespace().skip(2).collect();
            let want = [
                "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "radius",
            ];
            if cols != want {
                return Err(DemError::Parse {
                    path: path.to_string(),
                    line: ln + 1,
                    what: format!("expected columns {want:?}, found {cols:?}"),
                });
            }
            in_atoms = true;
            continue;
        }
        if !in_atoms {
            continue;
        }
        if line.starts_with("ITEM:") {
            break;
        }
        let v: Vec<&str> = line.split_whitespace().collect();
        if v.len() < 11 {
            return Err(DemError::Parse {
                path: path.to_string(),
                line: ln + 1,
                what: "expected 11 columns".into(),
            });
        }
        let id: u64 = v[0].parse().map_err(|_| DemError::Parse {
            path: path.to_string(),
            line: ln + 1,
            what: format!("bad id `{}`", v[0]),
        })?;
        let mut f = [0.0; 10];
        for c in 0..10 {
            f[c] = v[c + 1].parse().map_err(|_| DemError::Parse {
                path: path.to_string(),
                line: ln + 1,
                what: format!("bad number `{}` in column {}", v[c + 1], c + 2),
            })?;
        }
        rows.push((id, f));
    }
    if rows.is_empty() {
        return Err(DemError::Parse {
            path: path.to_string(),
            line: 0,
            what: "no ITEM: ATOMS section".into(),
        });
    }
    rows.sort_by_key(|r| r.0);
    let mut p = Particles::default();
    for (_, f) in rows {
        let id = p.add_sphere(Vector3::new(f[0], f[1], f[2]), f[9], rho);
        p.set_velocity(
            id,
            Vector3::new(f[3], f[4], f[5]),
            Vector3::new(f[6], f[7], f[8]),
        );
    }
    Ok(p)
}
