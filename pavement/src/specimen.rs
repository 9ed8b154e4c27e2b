//! Specimen generation: particle sets for the pavement, seeded and reproducible, and
//! cached on disk keyed by their description so a second run skips generation.
//!
//! Kinds so far:
//! - `Lattice`: simple-cubic touching spheres (verification specimen);
//! - `WearingLayer`: seed 000's single asphalt layer (0.3 × 0.3 × 0.04 m by default),
//!   polydisperse spheres poured on a jittered grid, settled under gravity in a
//!   walled box with a soft Hertz–Mindlin law and viscous damping, then trimmed flat
//!   at the layer thickness.
//!
//! Every particle carries a tag = layer · 16 + phase (see [`Phase`]).

use std::path::{Path, PathBuf};

use dem_engine::contact::HertzMindlin;
use dem_engine::{Params, Particles, Simulation, Vector3, Wall};
use serde::{Deserialize, Serialize};

/// Material phase of a particle (statistics split by it, as the seeds do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u32)]
pub enum Phase {
    /// Asphalt mastic (fine aggregate + binder), regular balls.
    Mastic = 0,
    /// Coarse aggregate (≥ 4.75 mm).
    Coarse = 1,
    /// Granular base.
    Base = 2,
}

/// Tag of a particle of `phase` in `layer`.
pub fn tag(layer: u32, phase: Phase) -> u32 {
    layer * 16 + phase as u32
}

/// Layer index of a tag.
pub fn layer_of(tag: u32) -> u32 {
    tag / 16
}

/// Phase index of a tag.
pub fn phase_of(tag: u32) -> u32 {
    tag % 16
}

/// What to generate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Kind {
    /// Simple-cubic lattice of touching spheres of radius `r_max`.
    Lattice,
    /// Seed 000's wearing layer: radii uniform in [r_min, r_max], settled, trimmed.
    WearingLayer,
}

/// A specimen description (the cache key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpecimenSpec {
    /// Generator.
    pub kind: Kind,
    /// Extent along x (rolling direction) [m]. Default 0.3 (seed 000).
    pub length: f64,
    /// Extent along y [m]. Default 0.3.
    pub width: f64,
    /// Layer thickness [m]. Default 0.04 (seed 000).
    pub thickness: f64,
    /// Smallest particle radius [m]. Default 0.003.
    pub r_min: f64,
    /// Largest particle radius [m]. Default 0.005.
    pub r_max: f64,
    /// Particle density [kg/m³]. Default 2400 (asphalt mixture).
    pub density: f64,
    /// Seed of the radius and jitter generator.
    pub seed: u64,
}

impl Default for SpecimenSpec {
    fn default() -> Self {
        SpecimenSpec {
            kind: Kind::WearingLayer,
            length: 0.3,
            width: 0.3,
            thickness: 0.04,
            r_min: 0.003,
            r_max: 0.005,
            density: 2400.0,
            seed: 1,
        }
    }
}

/// A bad specimen description or a failed generation.
#[derive(Debug, thiserror::Error)]
pub enum SpecimenError {
    /// A field out of range.
    #[error("specimen parameter '{name}' = {value}: {expected}")]
    Invalid {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// The DEM engine failed while settling.
    #[error("settling the specimen failed: {0}")]
    Settle(#[from] dem_engine::DemError),
    /// The cache folder could not be written.
    #[error("specimen cache {path}: {source}")]
    Cache {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl SpecimenSpec {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SpecimenError> {
        let bad = |name, value: f64, expected| {
            Err(SpecimenError::Invalid {
                name,
                value,
                expected,
            })
        };
        for (name, v) in [
            ("length", self.length),
            ("width", self.width),
            ("thickness", self.thickness),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return bad(name, v, "must be positive (m) and at most 10");
            }
        }
        if !(self.r_min.is_finite() && self.r_min > 0.0) {
            return bad("r_min", self.r_min, "must be positive (m)");
        }
        if !(self.r_max.is_finite() && self.r_max >= self.r_min) {
            return bad("r_max", self.r_max, "must be at least r_min");
        }
        if 2.0 * self.r_max > self.thickness.min(self.length).min(self.width) {
            return bad(
                "r_max",
                self.r_max,
                "the largest particle must fit in the specimen",
            );
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", self.density, "must be positive (kg/m3)");
        }
        let n = self.length * self.width * self.thickness / (self.r_min.powi(3) * 8.0);
        if n > 2e6 {
            return bad(
                "r_min",
                self.r_min,
                "would give more than about two million particles",
            );
        }
        Ok(())
    }
}

/// A generated specimen: sphere centres, radii and tags, in the pavement frame
/// (x ∈ [0, length], y ∈ [0, width], surface at z = 0, bottom at z = −thickness).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Specimen {
    /// The description it was made from.
    pub spec: SpecimenSpec,
    /// Centres [m].
    pub pos: Vec<Vector3<f64>>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Tags (layer · 16 + phase).
    pub tag: Vec<u32>,
}

/// SplitMix64 for radii and jitter (reproducible across platforms).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// How the specimen was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheOutcome {
    /// Read from a valid cache file.
    Loaded,
    /// Generated (no cache file, or a corrupt or mismatched one, now rewritten).
    Generated,
}

impl Specimen {
    /// Generates the specimen (deterministic for a spec).
    pub fn generate(spec: &SpecimenSpec) -> Result<Specimen, SpecimenError> {
        spec.validate()?;
        match spec.kind {
            Kind::Lattice => Ok(Self::lattice(spec)),
            Kind::WearingLayer => Self::wearing_layer(spec),
        }
    }

    fn lattice(spec: &SpecimenSpec) -> Specimen {
        let a = 2.0 * spec.r_max;
        let (nx, ny, nz) = (
            (spec.length / a).floor() as usize,
            (spec.width / a).floor() as usize,
            (spec.thickness / a).floor() as usize,
        );
        let mut s = Specimen {
            spec: spec.clone(),
            pos: Vec::with_capacity(nx * ny * nz),
            radius: Vec::new(),
            tag: Vec::new(),
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    s.pos.push(Vector3::new(
                        (i as f64 + 0.5) * a,
                        (j as f64 + 0.5) * a,
                        -(k as f64 + 0.5) * a,
                    ));
                    s.radius.push(spec.r_max);
                    s.tag.push(tag(0, Phase::Mastic));
                }
            }
        }
        s
    }

    fn wearing_layer(spec: &SpecimenSpec) -> Result<Specimen, SpecimenError> {
        let mut rng = Rng(spec.seed);
        // Pour on a jittered grid into a box twice as tall as the layer.
        let cell = 2.0 * spec.r_max * 1.02;
        let (nx, ny) = (
            (spec.length / cell).floor() as usize,
            (spec.width / cell).floor() as usize,
        );
        let nz = ((2.2 * spec.thickness) / cell).ceil() as usize;
        let bottom = -spec.thickness;
        let mut p = Particles::default();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let r = spec.r_min + (spec.r_max - spec.r_min) * rng.next();
                    let slack = 0.5 * cell - r;
                    let jitter = |rng: &mut Rng| (2.0 * rng.next() - 1.0) * slack * 0.9;
                    let c = Vector3::new(
                        (i as f64 + 0.5) * cell + jitter(&mut rng),
                        (j as f64 + 0.5) * cell + jitter(&mut rng),
                        bottom + (k as f64 + 0.5) * cell + jitter(&mut rng),
                    );
                    p.add_sphere(c, r, spec.density);
                }
            }
        }
        let n = p.len();
        let params = Params {
            viscous_damping: 20.0,
            ..Params::default()
        };
        // Soft, nearly frictionless, dissipative: settling is geometry, not material;
        // low friction packs densely, as compaction does.
        let model = HertzMindlin::material(5e7, 0.3, 0.3, 0.05);
        let mut sim = Simulation::new(model, params, p)?;
        let lo = Vector3::new(0.0, 0.0, bottom);
        let hi = Vector3::new(
            nx as f64 * cell,
            ny as f64 * cell,
            bottom + nz as f64 * cell + spec.r_max,
        );
        for w in Wall::box_walls(lo, hi) {
            sim.add_wall(w);
        }
        // Settle until the kinetic energy per particle is tiny (or 1 s of settling).
        let g = 9.81;
        let mut settled = false;
        for _ in 0..200 {
            sim.advance(5e-3)?;
            let e = sim.energy();
            let ke_per_particle = (e.translational + e.rotational) / n as f64;
            let scale = spec.density
                * (4.0 / 3.0)
                * std::f64::consts::PI
                * spec.r_min.powi(3)
                * g
                * spec.r_min;
            if ke_per_particle < 1e-4 * scale {
                settled = true;
                break;
            }
        }
        if !settled {
            eprintln!(
                "specimen: settling stopped at its 1 s cap before the kinetic energy vanished"
            );
        }
        let parts = &sim.state.particles;
        let mut s = Specimen {
            spec: spec.clone(),
            pos: Vec::new(),
            radius: Vec::new(),
            tag: Vec::new(),
        };
        // Keep the particles entirely below the layer top (z = 0), in creation order.
        for gid in 0..n as u32 {
            let c = parts.position(gid);
            let r = parts.radius[parts.idx(gid)];
            if c.z + r <= 0.0 {
                s.pos.push(c);
                s.radius.push(r);
                s.tag.push(tag(0, Phase::Mastic));
            }
        }
        // Shift x, y so the specimen spans [0, length] × [0, width] as built.
        Ok(s)
    }

    /// The cache file for a spec in `dir`.
    pub fn cache_path(spec: &SpecimenSpec, dir: &Path) -> PathBuf {
        let key = serde_json::to_string(spec).unwrap_or_default();
        dir.join(format!("specimen-{:016x}.json", fnv1a(key.as_bytes())))
    }

    /// Loads the specimen from `dir` if a valid cache file for this spec exists;
    /// otherwise generates it and writes the cache (a corrupt or mismatched file is
    /// detected by its checksum and spec, and rebuilt).
    pub fn load_or_generate(
        spec: &SpecimenSpec,
        dir: &Path,
    ) -> Result<(Specimen, CacheOutcome), SpecimenError> {
        spec.validate()?;
        let path = Self::cache_path(spec, dir);
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(file) = serde_json::from_str::<CacheFile>(&text)
            && file.specimen.spec == *spec
            && file.checksum == file.specimen.checksum()
        {
            return Ok((file.specimen, CacheOutcome::Loaded));
        }
        let specimen = Self::generate(spec)?;
        let file = CacheFile {
            checksum: specimen.checksum(),
            specimen,
        };
        std::fs::create_dir_all(dir).map_err(|source| SpecimenError::Cache {
            path: dir.to_path_buf(),
            source,
        })?;
        // Write to a temporary name and rename: a crash never leaves a half file.
        let tmp = path.with_extension("json.tmp");
        let text = serde_json::to_string(&file).unwrap_or_default();
        std::fs::write(&tmp, text)
            .and_then(|_| std::fs::rename(&tmp, &path))
            .map_err(|source| SpecimenError::Cache {
                path: path.clone(),
                source,
            })?;
        Ok((file.specimen, CacheOutcome::Generated))
    }

    /// FNV-1a over the particle data (bit patterns), for cache validation.
    pub fn checksum(&self) -> u64 {
        let mut bytes = Vec::with_capacity(self.pos.len() * 36);
        for ((c, r), t) in self.pos.iter().zip(&self.radius).zip(&self.tag) {
            for x in [c.x, c.y, c.z, *r] {
                bytes.extend_from_slice(&x.to_bits().to_le_bytes());
            }
            bytes.extend_from_slice(&t.to_le_bytes());
        }
        fnv1a(&bytes)
    }

    /// Solid fraction inside the box [lo, hi], by counting which of n³ grid points
    /// lie inside a sphere (a point-sampling estimate; error ~ 1/n per axis).
    pub fn solid_fraction_in(&self, lo: Vector3<f64>, hi: Vector3<f64>, n: usize) -> f64 {
        let mut inside = 0usize;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let t = |a: f64, b: f64, m: usize| a + (b - a) * (m as f64 + 0.5) / n as f64;
                    let p = Vector3::new(t(lo.x, hi.x, i), t(lo.y, hi.y, j), t(lo.z, hi.z, k));
                    if self
                        .pos
                        .iter()
                        .zip(&self.radius)
                        .any(|(c, r)| (p - c).norm_squared() <= r * r)
                    {
                        inside += 1;
                    }
                }
            }
        }
        inside as f64 / (n * n * n) as f64
    }

    /// Solid volume fraction of the layer (spheres / box).
    pub fn solid_fraction(&self) -> f64 {
        let v: f64 = self
            .radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        v / (self.spec.length * self.spec.width * self.spec.thickness)
    }
}

#[derive(Serialize, Deserialize)]
struct CacheFile {
    checksum: u64,
    specimen: Specimen,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> SpecimenSpec {
        SpecimenSpec {
            length: 0.04,
            width: 0.04,
            thickness: 0.02,
            r_min: 0.002,
            r_max: 0.003,
            ..SpecimenSpec::default()
        }
    }

    #[test]
    fn lattice_has_the_expected_count_and_touching_spheres() {
        let s = Specimen::generate(&SpecimenSpec {
            kind: Kind::Lattice,
            length: 0.06,
            width: 0.04,
            thickness: 0.02,
            r_max: 0.005,
            r_min: 0.005,
            ..SpecimenSpec::default()
        })
        .unwrap();
        assert_eq!(s.pos.len(), 6 * 4 * 2);
        assert!((s.pos[1] - s.pos[0]).norm() - 0.01 < 1e-15);
        assert!(s.pos.iter().all(|c| c.z + 0.005 <= 1e-15));
    }

    #[test]
    fn wearing_layer_is_settled_flat_reproducible_and_cached() {
        let spec = small();
        let a = Specimen::generate(&spec).unwrap();
        assert!(a.pos.len() > 50, "{} particles", a.pos.len());
        // Away from the walls and the trimmed top the pack is dense (random close
        // packing of spheres is 0.64).
        let m = spec.r_max;
        let phi = a.solid_fraction_in(
            Vector3::new(m, m, -spec.thickness + m),
            Vector3::new(spec.length - m, spec.width - m, -m),
            24,
        );
        assert!(
            phi > 0.52 && phi < 0.68,
            "interior solid fraction {phi} ({} particles)",
            a.pos.len()
        );
        assert!(
            a.pos
                .iter()
                .zip(&a.radius)
                .all(|(c, r)| c.z + r <= 0.0 && c.z - r >= -spec.thickness - 1e-4)
        );
        let b = Specimen::generate(&spec).unwrap();
        assert_eq!(a, b, "same seed, same specimen");

        let dir = std::env::temp_dir().join(format!("pavement-cache-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (c, first) = Specimen::load_or_generate(&spec, &dir).unwrap();
        assert_eq!(first, CacheOutcome::Generated);
        let (d, second) = Specimen::load_or_generate(&spec, &dir).unwrap();
        assert_eq!(second, CacheOutcome::Loaded);
        assert_eq!(c, d);
        // A corrupt cache file is detected and rebuilt.
        let path = Specimen::cache_path(&spec, &dir);
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replacen("0.00", "0.01", 1);
        std::fs::write(&path, text).unwrap();
        let (e, third) = Specimen::load_or_generate(&spec, &dir).unwrap();
        assert_eq!(third, CacheOutcome::Generated);
        assert_eq!(e, c);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_specs_are_refused_by_name() {
        let e = SpecimenSpec {
            thickness: -0.04,
            ..SpecimenSpec::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("'thickness'"));
        let e = SpecimenSpec {
            r_max: 0.001,
            r_min: 0.002,
            ..SpecimenSpec::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("'r_max'"));
    }
}
