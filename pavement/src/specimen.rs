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
    /// Seed 002's three asphalt layers AC-13 / AC-20 / AC-25 (4 / 6 / 8 cm, scaled to
    /// `thickness`): a simple-cubic lattice of balls of radius `r_max` (seed 002: 2 mm);
    /// coarse aggregates (≥ 4.75 mm, Table 2 gradations) as clusters of the lattice balls
    /// inside randomly placed spheres, mastic as the remaining balls, air voids 3 / 4 / 5 %
    /// by deleting mastic balls next to aggregates (seed 002's algorithm). Thicknesses,
    /// gradations, air voids and asphalt contents: [`SpecimenSpec::layers`] if given.
    Seed002,
    /// Seed 001's four layers AC-13 4 cm / HMAC-20 6 cm / ATB-25 8 cm / cement-stabilised
    /// base 18 cm (scaled to `thickness`), built as `Seed002` with the AC-13 / AC-20 /
    /// AC-25 gradations of seed 002 Table 2 and its air voids for the asphalt layers (seed 001
    /// gives neither); the base as base balls without voids. A user table
    /// ([`SpecimenSpec::layers`]) has four layers, the base without gradation.
    Seed001,
}

/// How the coarse aggregates of a layered kind are arranged (ignored by the other kinds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Packing {
    /// Random sequential addition without overlap, mastic between (the generator before
    /// 2026-12-20): the aggregates rarely touch (2 % of the contacts between two
    /// aggregates in the full seed-002 specimen).
    Random,
    /// An aggregate skeleton: aggregates placed at random without sharing a lattice site,
    /// then settled (moved down plane by plane, deepest first, until each rests on another
    /// aggregate or on its layer's lowest plane), the space freed at the top refilled by
    /// further rounds of placement and settling until each class's volume is placed (or
    /// the placement jams). A geometric compaction of the aggregates before the mastic
    /// fills the rest; seeded and reproducible like the rest.
    #[default]
    Settled,
}

/// How the coarse aggregates of a layered kind are modelled in the DEM (ignored by the kinds
/// without aggregates). The geometry (which lattice balls form an aggregate) is the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum AggregateModel {
    /// Each aggregate a cluster of lattice balls bonded to each other at
    /// `PavementParams::aggregate_ratio` × the layer's mastic modulus (deformable, its
    /// bonds are contacts; the explicit step shrinks like 1/√ratio).
    #[default]
    BondedCluster,
    /// Each aggregate one rigid dem_engine clump of its lattice balls (PFC's clump, seed 002
    /// "clumps of 2 mm balls"): no bonds or contacts inside an aggregate; contacts between
    /// aggregates and with the mastic as for the bonded cluster. The step is bounded by the
    /// clump's mass against the stiffness of its contacts.
    RigidClump,
}

impl AggregateModel {
    /// The FMU's integer code (0 bonded cluster, 1 rigid clump).
    pub fn from_code(code: i64) -> Option<Self> {
        match code {
            0 => Some(AggregateModel::BondedCluster),
            1 => Some(AggregateModel::RigidClump),
            _ => None,
        }
    }
}

/// Version of the generators and of the cache file: files of another version are rebuilt.
/// 2 (2026-12-20): `Packing` (settled aggregate skeleton by default) in the spec.
/// 3 (2026-12-20): `AggregateModel` in the spec (bonded clusters by default).
pub const CACHE_FORMAT: u32 = 3;

/// One layer of a layered specimen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerDef {
    /// Name (seed tables).
    pub name: &'static str,
    /// Share of the total thickness (the seed's thickness / total).
    pub share: f64,
    /// Passing rates [%] at the sieves 31.5, 26.5, 19, 16, 13.2, 9.5, 4.75 mm (seed 002
    /// Table 2); `None` for the base (no coarse aggregate clusters).
    pub passing: Option<[f64; 7]>,
    /// Air voids [%] (seed 002 Table 1).
    pub air_voids: f64,
    /// Asphalt content [%] (seed 002 Table 1).
    pub asphalt: f64,
}

/// One layer of a user layer table ([`SpecimenSpec::layers`]) of a layered kind, top layer
/// first. JSON (FMU parameter `layers`): `{"thickness":0.04,"passing":[100,100,100,100,95,
/// 76.5,53],"air_voids":3,"asphalt":6}`; seed 001's base: `{"thickness":0.18,
/// "air_voids":0}` (no `passing`, no `asphalt`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// Thickness [m]; the layers' thicknesses sum to the specimen's `thickness`.
    pub thickness: f64,
    /// Passing rates [%] at the sieves of [`SIEVES`] (31.5 … 4.75 mm), non-increasing
    /// towards the finer sieves, 100 at 31.5 mm; `None` only for seed 001's base.
    #[serde(default)]
    pub passing: Option<[f64; 7]>,
    /// Air voids [%], in [0, 30).
    pub air_voids: f64,
    /// Asphalt content [%] of the mix, in [0, 15]; required for an asphalt layer, absent
    /// (or 0) for seed 001's base.
    #[serde(default)]
    pub asphalt: Option<f64>,
}

impl LayerSpec {
    /// The seed's layer `def` as a table entry of thickness `share` × `total`.
    pub fn from_def(def: &LayerDef, total: f64) -> LayerSpec {
        LayerSpec {
            thickness: def.share * total,
            passing: def.passing,
            air_voids: def.air_voids,
            asphalt: def.passing.map(|_| def.asphalt),
        }
    }
}

/// Parses a layer table from JSON (the FMU's `layers` string): empty or blank text is
/// `None` (the seed's tables); otherwise a JSON list of [`LayerSpec`] objects. The error
/// quotes serde_json's message (with line and column). Not validated here: see
/// [`SpecimenSpec::validate`].
pub fn parse_layers(text: &str) -> Result<Option<Vec<LayerSpec>>, String> {
    if text.trim().is_empty() {
        return Ok(None);
    }
    serde_json::from_str::<Vec<LayerSpec>>(text)
        .map(Some)
        .map_err(|e| {
            format!(
                "not a JSON list of layers {{\"thickness\": m, \"passing\": [7 rates in %], \"air_voids\": %, \"asphalt\": %}}: \"{e}\""
            )
        })
}

/// Bond materials (mastic, intra-aggregate) per layer of a layered kind, from the seeds:
/// seed 002 Table 3 and text — mastic E = 500 MPa, parallel-bond strengths 1.2 MPa, coarse
/// aggregate 55 GPa; seed 001 Table 3/4 — 520 / 730 / 400 MPa with 5/6, 5/6, 6/5 MPa
/// strengths, base 600 MPa contact bonds 1 / 5 MPa. All linear elastic, as in the seeds.
/// The aggregate clusters' internal bonds (and those between touching aggregates) have
/// `ratio` × the layer's mastic modulus, at most the aggregate's 55 GPa (the model's
/// default ratio is 10: 55 GPa would cut the explicit time step ~10× more), and do not
/// break.
pub fn layer_materials(
    kind: &Kind,
    nu: f64,
    ratio: f64,
) -> Vec<(crate::cohesive::BondMaterial, crate::cohesive::BondMaterial)> {
    use crate::cohesive::{BondMaterial, BondStrength};
    let st = |sigma_c: f64, tau_c: f64| {
        Some(BondStrength {
            sigma_c,
            tau_c,
            radius_mult: 1.0,
        })
    };
    let layer = |e: f64, s: Option<BondStrength>| {
        (
            BondMaterial::elastic(e, nu, s),
            BondMaterial::elastic((ratio * e).min(55e9), nu, None),
        )
    };
    match kind {
        Kind::Seed002 => vec![layer(500e6, st(1.2e6, 1.2e6)); 3],
        Kind::Seed001 => vec![
            layer(520e6, st(5e6, 6e6)),
            layer(730e6, st(5e6, 6e6)),
            layer(400e6, st(6e6, 5e6)),
            layer(600e6, st(1e6, 5e6)),
        ],
        _ => Vec::new(),
    }
}

/// Sieve sizes of seed 002 Table 2 [mm].
pub const SIEVES: [f64; 7] = [31.5, 26.5, 19.0, 16.0, 13.2, 9.5, 4.75];
const AC13: [f64; 7] = [100.0, 100.0, 100.0, 100.0, 95.0, 76.5, 53.0];
const AC20: [f64; 7] = [100.0, 100.0, 95.0, 85.0, 71.0, 61.0, 41.0];
const AC25: [f64; 7] = [100.0, 95.0, 82.5, 74.0, 66.5, 55.0, 38.0];

impl Kind {
    /// The layers of a layered kind (empty for the single-layer kinds).
    pub fn layers(&self) -> Vec<LayerDef> {
        let l = |name, share, passing, air_voids, asphalt| LayerDef {
            name,
            share,
            passing,
            air_voids,
            asphalt,
        };
        match self {
            Kind::Seed002 => vec![
                l("AC-13", 4.0 / 18.0, Some(AC13), 3.0, 6.0),
                l("AC-20", 6.0 / 18.0, Some(AC20), 4.0, 5.0),
                l("AC-25", 8.0 / 18.0, Some(AC25), 5.0, 5.0),
            ],
            Kind::Seed001 => vec![
                l("AC-13", 4.0 / 36.0, Some(AC13), 3.0, 6.0),
                l("HMAC-20", 6.0 / 36.0, Some(AC20), 4.0, 5.0),
                l("ATB-25", 8.0 / 36.0, Some(AC25), 5.0, 5.0),
                l("base", 18.0 / 36.0, None, 0.0, 0.0),
            ],
            _ => Vec::new(),
        }
    }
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
    /// Arrangement of the coarse aggregates of the layered kinds. Default: settled.
    #[serde(default)]
    pub packing: Packing,
    /// Model of the coarse aggregates of the layered kinds (part of the cache key).
    /// Default: bonded clusters.
    #[serde(default)]
    pub aggregate_model: AggregateModel,
    /// User layer table of the layered kinds (seed 002: three asphalt layers; seed 001:
    /// three asphalt layers and the base), top first, as many layers as the kind has (the
    /// per-layer bond materials of [`layer_materials`] are mapped by layer index). `None`:
    /// the seeds' tables ([`Kind::layers`]). Part of the cache key only when given, so a
    /// spec without it keeps its cache file ([`Specimen::cache_path`]). Always serialised
    /// (no `skip_serializing_if`: the FMU state is postcard, which is not self-describing).
    #[serde(default)]
    pub layers: Option<Vec<LayerSpec>>,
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
            packing: Packing::Settled,
            aggregate_model: AggregateModel::BondedCluster,
            layers: None,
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
    /// A bad user layer table ([`SpecimenSpec::layers`]).
    #[error("specimen parameter 'layers': {0}")]
    Layers(String),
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
    /// Checks every field, the layer table included ([`SpecimenSpec::layers`]: see
    /// [`SpecimenSpec::validate_layers`]).
    pub fn validate(&self) -> Result<(), SpecimenError> {
        self.validate_box()?;
        self.validate_layers(true)
    }

    /// The layers the generator builds: the user table if given (named after the seed's
    /// layers, shares = thickness / sum of the thicknesses), else the seed's
    /// ([`Kind::layers`]). Empty for the single-layer kinds.
    pub fn layer_defs(&self) -> Vec<LayerDef> {
        let seed = self.kind.layers();
        let Some(table) = &self.layers else {
            return seed;
        };
        let total: f64 = table.iter().map(|l| l.thickness).sum();
        seed.iter()
            .zip(table)
            .map(|(d, l)| LayerDef {
                name: d.name,
                share: l.thickness / total,
                passing: l.passing,
                air_voids: l.air_voids,
                asphalt: l.asphalt.unwrap_or(0.0),
            })
            .collect()
    }

    /// Checks the user layer table, if any: only for the layered kinds, as many layers as
    /// the kind has, each thickness positive, (`check_sum`) their sum equal to `thickness`
    /// within 1e-6 m, passing rates (asphalt layers only, not seed 001's base) finite,
    /// within 0..100, 100 at 31.5 mm and non-increasing towards the finer sieves (a rising
    /// rate would make a negative retained fraction: a gradation that does not sum), air
    /// voids in [0, 30) %, asphalt content in [0, 15] % (none for the base), and room left
    /// for the mastic (coarse volume share + voids < 1). Errors name the layer.
    pub fn validate_layers(&self, check_sum: bool) -> Result<(), SpecimenError> {
        let Some(table) = &self.layers else {
            return Ok(());
        };
        let err = |m: String| Err(SpecimenError::Layers(m));
        let seed = self.kind.layers();
        let kind_name = match self.kind {
            Kind::Seed002 => "seed 002 (specimen 2)",
            Kind::Seed001 => "seed 001 (specimen 3)",
            Kind::Lattice => "the lattice (specimen 0)",
            Kind::WearingLayer => "seed 000's wearing layer (specimen 1)",
        };
        if seed.is_empty() {
            return err(format!(
                "{kind_name} has a single layer: a layer table is only for the layered specimens (seed 002, seed 001)"
            ));
        }
        let names: Vec<&str> = seed.iter().map(|d| d.name).collect();
        if table.len() != seed.len() {
            return err(format!(
                "{} layers given, {kind_name} has {} ({}), top first",
                table.len(),
                seed.len(),
                names.join(", ")
            ));
        }
        for (li, (l, d)) in table.iter().zip(&seed).enumerate() {
            let at = format!("layer {li} ({})", d.name);
            if !(l.thickness.is_finite() && l.thickness > 0.0) {
                return err(format!(
                    "{at}: thickness {} m must be positive",
                    l.thickness
                ));
            }
            if !(l.air_voids.is_finite() && (0.0..30.0).contains(&l.air_voids)) {
                return err(format!(
                    "{at}: air voids {} % must be in [0, 30)",
                    l.air_voids
                ));
            }
            match (d.passing.is_some(), l.passing, l.asphalt) {
                (false, Some(_), _) => {
                    return err(format!(
                        "{at}: the base has no aggregate gradation (give no 'passing')"
                    ));
                }
                (false, None, Some(a)) if a != 0.0 => {
                    return err(format!(
                        "{at}: the base has no asphalt (asphalt {a} %: give none)"
                    ));
                }
                (true, None, _) => {
                    return err(format!(
                        "{at}: 'passing' missing: an asphalt layer needs its passing rates [%] at the sieves {SIEVES:?} mm"
                    ));
                }
                (true, _, None) => {
                    return err(format!("{at}: 'asphalt' (asphalt content, %) missing"));
                }
                _ => {}
            }
            if let Some(a) = l.asphalt
                && !(a.is_finite() && (0.0..=15.0).contains(&a))
            {
                return err(format!("{at}: asphalt content {a} % must be in [0, 15]"));
            }
            let Some(p) = l.passing else { continue };
            for (c, &x) in p.iter().enumerate() {
                if !(x.is_finite() && (0.0..=100.0).contains(&x)) {
                    return err(format!(
                        "{at}: passing rate {x} % at the {} mm sieve must be within 0..100",
                        SIEVES[c]
                    ));
                }
            }
            if p[0] != 100.0 {
                return err(format!(
                    "{at}: passing rate {} % at the 31.5 mm sieve must be 100 (the generator has no class above 31.5 mm: the retained fractions would not sum to the coarse share)",
                    p[0]
                ));
            }
            for c in 1..p.len() {
                if p[c] > p[c - 1] {
                    return err(format!(
                        "{at}: passing rate rises from {} % at the {} mm sieve to {} % at the {} mm sieve: the gradation does not sum (the fraction retained between them would be negative); passing rates must not increase towards the finer sieves",
                        p[c - 1],
                        SIEVES[c - 1],
                        p[c],
                        SIEVES[c]
                    ));
                }
            }
            let coarse = coarse_volume_share(&LayerDef {
                name: d.name,
                share: 0.0,
                passing: l.passing,
                air_voids: l.air_voids,
                asphalt: l.asphalt.unwrap_or(0.0),
            });
            if coarse + l.air_voids / 100.0 >= 1.0 {
                return err(format!(
                    "{at}: coarse aggregates ({:.1} % of the volume) and air voids ({} %) leave no room for the mastic",
                    100.0 * coarse,
                    l.air_voids
                ));
            }
        }
        if check_sum {
            let total: f64 = table.iter().map(|l| l.thickness).sum();
            if (total - self.thickness).abs() > 1e-6 {
                return err(format!(
                    "the layers' thicknesses sum to {total} m but thickness is {} m",
                    self.thickness
                ));
            }
        }
        Ok(())
    }

    /// Checks the fields other than the layer table.
    fn validate_box(&self) -> Result<(), SpecimenError> {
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
    /// Coarse-aggregate cluster of each particle (`u32::MAX`: none); empty for kinds
    /// without clusters.
    #[serde(default)]
    pub cluster: Vec<u32>,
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
            Kind::Seed002 | Kind::Seed001 => Ok(Self::layered(spec)),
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
            cluster: Vec::new(),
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
            cluster: Vec::new(),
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

    /// Seed 002's generation algorithm on a simple-cubic lattice (see [`Kind::Seed002`]).
    /// The lattice is bonded in place, so it is at equilibrium by construction (no
    /// settling: the bonds start unloaded).
    fn layered(spec: &SpecimenSpec) -> Specimen {
        Self::layered_from(spec, &spec.layer_defs(), None)
    }

    /// A homogeneous block of layer `layer`'s material of a layered kind (seed 002 / 001),
    /// made by the same generator as the layered specimen (gradation, clusters, voids, the
    /// layer's bond materials through its tags) but filling the whole `spec` box: for
    /// calibrating the layer's modulus away from the other layers and from interfaces.
    /// Aggregates are limited to the diameter `max_aggregate` (the layer's thickness in the
    /// specimen it stands for: the generator skips classes larger than the layer). The
    /// layer is `spec`'s ([`SpecimenSpec::layer_defs`]: its layer table if given, checked
    /// except that its thicknesses need not sum to the block's `thickness`).
    pub fn layer_block(
        spec: &SpecimenSpec,
        layer: usize,
        max_aggregate: f64,
    ) -> Result<Specimen, SpecimenError> {
        // the block's box, and the layer table of the specimen it stands for (whose
        // thicknesses sum to that specimen's thickness, not the block's)
        spec.validate_box()?;
        spec.validate_layers(false)?;
        let layers = spec.layer_defs();
        let Some(def) = layers.get(layer) else {
            return Err(SpecimenError::Invalid {
                name: "layer",
                value: layer as f64,
                expected: "a layer of a layered kind (seed 002: 0..3, seed 001: 0..4)",
            });
        };
        if !(max_aggregate.is_finite() && max_aggregate > 0.0) {
            return Err(SpecimenError::Invalid {
                name: "max_aggregate",
                value: max_aggregate,
                expected: "must be positive (m)",
            });
        }
        let one = LayerDef { share: 1.0, ..*def };
        Ok(Self::layered_from(
            spec,
            &[one],
            Some((layer, max_aggregate)),
        ))
    }

    /// The generator of [`Specimen::layered`] for the given layers; `block = Some((l,
    /// d_max))`: one layer standing for layer `l` (tags, seed stream), aggregates ≤ d_max.
    fn layered_from(
        spec: &SpecimenSpec,
        layers: &[LayerDef],
        block: Option<(usize, f64)>,
    ) -> Specimen {
        let layer_id = |li: usize| block.map_or(li, |(l, _)| l) as u32;
        let d_cap = block.map_or(f64::INFINITY, |(_, d)| d);
        let r = spec.r_max;
        let a = 2.0 * r;
        let (nx, ny, nz) = (
            (spec.length / a).floor() as usize,
            (spec.width / a).floor() as usize,
            (spec.thickness / a).floor() as usize,
        );
        // Layer of a depth (share boundaries of the total thickness).
        let mut bounds = Vec::new();
        let mut acc = 0.0;
        for l in layers {
            acc += l.share * spec.thickness;
            bounds.push(acc);
        }
        let layer_of_depth = |d: f64| {
            bounds
                .iter()
                .position(|&b| d < b)
                .unwrap_or(layers.len() - 1)
        };
        let site = |i: usize, j: usize, k: usize| {
            Vector3::new(
                (i as f64 + 0.5) * a,
                (j as f64 + 0.5) * a,
                -(k as f64 + 0.5) * a,
            )
        };
        let idx = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;
        let n = nx * ny * nz;
        let mut layer = vec![0u32; n];
        for k in 0..nz {
            let l = layer_of_depth((k as f64 + 0.5) * a) as u32;
            for j in 0..ny {
                for i in 0..nx {
                    layer[idx(i, j, k)] = l;
                }
            }
        }
        let mut cluster = vec![u32::MAX; n];
        let mut rng = Rng(spec.seed
            ^ 0x5eed_0002
            ^ block.map_or(0, |(l, _)| (l as u64 + 1) * 0x9e37_79b9_7f4a_7c15));
        let mut next_cluster = 0u32;
        let mut top = 0.0;
        if spec.packing == Packing::Settled {
            let lattice = Lattice { nx, ny, nz, a };
            settled_aggregates(
                spec,
                layers,
                &layer,
                &lattice,
                d_cap,
                &mut rng,
                &mut cluster,
            );
        } else {
            // Random sequential addition (the generator before 2026-12-20), unchanged.
            for (li, l) in layers.iter().enumerate() {
                let h = l.share * spec.thickness;
                let (z0, z1) = (top, top + h);
                top = z1;
                let Some(passing) = l.passing else { continue };
                // Coarse aggregate volume share of the mix: mass share retained on 4.75 mm
                // × aggregate share of the mix (1 − asphalt content) × bulk / apparent
                // density (2.4 / 2.8, seed 002).
                let coarse_mass = 1.0 - passing[6] / 100.0;
                let target = coarse_mass * (1.0 - l.asphalt / 100.0) * 2.4 / 2.8;
                let volume = spec.length * spec.width * h;
                // Largest classes first; each class's aggregates as spheres of diameter
                // uniform in the class, placed at random without overlap (random sequential
                // addition, 200 tries each), kept inside the layer.
                let mut placed: Vec<(Vector3<f64>, f64)> = Vec::new();
                for c in 0..6 {
                    let share = (passing[c] - passing[c + 1]) / 100.0 / coarse_mass.max(1e-12);
                    if share <= 0.0 {
                        continue;
                    }
                    let (dmax, dmin) = (SIEVES[c] * 1e-3, SIEVES[c + 1] * 1e-3);
                    let mut want = share * target * volume;
                    let mut tries = 0;
                    while want > 0.0 && tries < 20_000 {
                        tries += 1;
                        let d = dmin + (dmax - dmin) * rng.next();
                        let rad = 0.5 * d;
                        if d > h || d > d_cap || d > spec.length || d > spec.width {
                            continue;
                        }
                        let c0 = Vector3::new(
                            rad + (spec.length - d) * rng.next(),
                            rad + (spec.width - d) * rng.next(),
                            -(z0 + rad + (h - d) * rng.next()),
                        );
                        if placed.iter().any(|(p, q)| (p - c0).norm() < q + rad) {
                            continue;
                        }
                        placed.push((c0, rad));
                        want -= std::f64::consts::PI / 6.0 * d * d * d;
                    }
                }
                // Lattice balls inside an aggregate sphere form its cluster.
                for (c0, rad) in &placed {
                    let id = next_cluster;
                    let mut any = false;
                    let lo = |x: f64| ((x / a) - 0.5).floor().max(0.0) as usize;
                    let (i0, i1) = (lo(c0.x - rad), lo(c0.x + rad) + 1);
                    let (j0, j1) = (lo(c0.y - rad), lo(c0.y + rad) + 1);
                    let (k0, k1) = (lo(-c0.z - rad), lo(-c0.z + rad) + 1);
                    for k in k0..=k1.min(nz.saturating_sub(1)) {
                        for j in j0..=j1.min(ny.saturating_sub(1)) {
                            for i in i0..=i1.min(nx.saturating_sub(1)) {
                                let m = idx(i, j, k);
                                if layer[m] as usize == li && (site(i, j, k) - c0).norm() <= *rad {
                                    cluster[m] = id;
                                    any = true;
                                }
                            }
                        }
                    }
                    if any {
                        next_cluster += 1;
                    }
                }
            }
        }
        // Air voids: delete mastic balls next to an aggregate ball (then any mastic ball if
        // those run out), at random, until the layer's void share of sites is reached.
        let mut keep = vec![true; n];
        for (li, l) in layers.iter().enumerate() {
            if l.air_voids <= 0.0 {
                continue;
            }
            let sites: Vec<usize> = (0..n).filter(|&m| layer[m] as usize == li).collect();
            let want = (l.air_voids / 100.0 * sites.len() as f64).round() as usize;
            let near_coarse = |m: usize| {
                let (i, j, k) = (m % nx, (m / nx) % ny, m / (nx * ny));
                let mut near = false;
                for (di, dj, dk) in [
                    (1i64, 0i64, 0i64),
                    (-1, 0, 0),
                    (0, 1, 0),
                    (0, -1, 0),
                    (0, 0, 1),
                    (0, 0, -1),
                ] {
                    let (ii, jj, kk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                    if ii >= 0
                        && jj >= 0
                        && kk >= 0
                        && (ii as usize) < nx
                        && (jj as usize) < ny
                        && (kk as usize) < nz
                    {
                        near |= cluster[idx(ii as usize, jj as usize, kk as usize)] != u32::MAX;
                    }
                }
                near
            };
            let mut first: Vec<usize> = sites
                .iter()
                .copied()
                .filter(|&m| cluster[m] == u32::MAX && near_coarse(m))
                .collect();
            let mut rest: Vec<usize> = sites
                .iter()
                .copied()
                .filter(|&m| cluster[m] == u32::MAX && !near_coarse(m))
                .collect();
            // Fisher–Yates with the specimen's generator
            for list in [&mut first, &mut rest] {
                for q in (1..list.len()).rev() {
                    let w = (rng.next() * (q + 1) as f64) as usize;
                    list.swap(q, w.min(q));
                }
            }
            for &m in first.iter().chain(&rest).take(want) {
                keep[m] = false;
            }
        }
        let mut s = Specimen {
            spec: spec.clone(),
            pos: Vec::new(),
            radius: Vec::new(),
            tag: Vec::new(),
            cluster: Vec::new(),
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let m = idx(i, j, k);
                    if !keep[m] {
                        continue;
                    }
                    let li = layer[m] as usize;
                    let phase = if layers[li].passing.is_none() {
                        Phase::Base
                    } else if cluster[m] != u32::MAX {
                        Phase::Coarse
                    } else {
                        Phase::Mastic
                    };
                    s.pos.push(site(i, j, k));
                    s.radius.push(r);
                    s.tag.push(tag(layer_id(li), phase));
                    s.cluster.push(cluster[m]);
                }
            }
        }
        s
    }

    /// The cache file for a spec in `dir`.
    pub fn cache_path(spec: &SpecimenSpec, dir: &Path) -> PathBuf {
        let mut json = serde_json::to_string(spec).unwrap_or_default();
        if spec.layers.is_none() {
            // a spec without a layer table keeps the key it had before the tables
            // (2026-12-20): its JSON then was this one without the field
            json = json.replacen(",\"layers\":null", "", 1);
        }
        let key = format!("{CACHE_FORMAT}:{json}");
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
            && file.format == CACHE_FORMAT
            && file.specimen.spec == *spec
            && file.checksum == file.specimen.checksum()
        {
            return Ok((file.specimen, CacheOutcome::Loaded));
        }
        let specimen = Self::generate(spec)?;
        let file = CacheFile {
            format: CACHE_FORMAT,
            checksum: specimen.checksum(),
            specimen,
        };
        std::fs::create_dir_all(dir).map_err(|source| SpecimenError::Cache {
            path: dir.to_path_buf(),
            source,
        })?;
        // Write to a temporary name and rename: a crash never leaves a half file.
        let tmp = crate::settled::unique_tmp(&path);
        let text = serde_json::to_string(&file).unwrap_or_default();
        std::fs::write(&tmp, text)
            .and_then(|_| std::fs::rename(&tmp, &path))
            .map_err(|source| {
                let _ = std::fs::remove_file(&tmp);
                SpecimenError::Cache {
                    path: path.clone(),
                    source,
                }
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
        for c in &self.cluster {
            bytes.extend_from_slice(&c.to_le_bytes());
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

/// A layered specimen's simple-cubic lattice: site (i, j, k) at ((i + ½) a, (j + ½) a,
/// −(k + ½) a), index (k·ny + j)·nx + i.
struct Lattice {
    nx: usize,
    ny: usize,
    nz: usize,
    a: f64,
}

impl Lattice {
    /// The sites of layer `li` whose centres lie in the sphere (c, rad), in index order.
    fn sites_in_sphere(&self, layer: &[u32], li: usize, c: Vector3<f64>, rad: f64) -> Vec<usize> {
        let a = self.a;
        let lo = |x: f64| ((x / a) - 0.5).floor().max(0.0) as usize;
        let (i0, i1) = (
            lo(c.x - rad),
            (lo(c.x + rad) + 1).min(self.nx.saturating_sub(1)),
        );
        let (j0, j1) = (
            lo(c.y - rad),
            (lo(c.y + rad) + 1).min(self.ny.saturating_sub(1)),
        );
        let (k0, k1) = (
            lo(-c.z - rad),
            (lo(-c.z + rad) + 1).min(self.nz.saturating_sub(1)),
        );
        let mut out = Vec::new();
        for k in k0..=k1 {
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let m = (k * self.ny + j) * self.nx + i;
                    let p = Vector3::new(
                        (i as f64 + 0.5) * a,
                        (j as f64 + 0.5) * a,
                        -(k as f64 + 0.5) * a,
                    );
                    if layer[m] as usize == li && (p - c).norm() <= rad {
                        out.push(m);
                    }
                }
            }
        }
        out
    }
}

/// Coarse-aggregate volume share of a layer's mix: mass share retained on 4.75 mm ×
/// aggregate share of the mix (1 − asphalt content) × bulk / apparent density (2.4 / 2.8,
/// seed 002). 0 for a layer without gradation (the base).
pub fn coarse_volume_share(l: &LayerDef) -> f64 {
    l.passing.map_or(0.0, |p| {
        (1.0 - p[6] / 100.0) * (1.0 - l.asphalt / 100.0) * 2.4 / 2.8
    })
}

/// Most rounds of placement and settling per layer ([`Packing::Settled`]).
const SETTLE_ROUNDS: usize = 8;

/// [`Packing::Settled`]: per layer, each class (largest first) placed at random until its
/// volume share of the layer's lattice volume is reached, an aggregate being the lattice
/// sites of the layer inside a sphere of diameter uniform in the class, refused if it
/// shares a site with an aggregate already placed or would overshoot the class's remaining
/// volume by more than it leaves short (20 000 tries per class and round; an overshoot is
/// taken off the next class); then
/// every aggregate of the layer settles ([`settle`]); rounds repeat in the space the settling
/// freed until every class is placed, nothing more fits, or [`SETTLE_ROUNDS`]. Writes the
/// aggregate ids (consecutive from 0) into `cluster`.
fn settled_aggregates(
    spec: &SpecimenSpec,
    layers: &[LayerDef],
    layer: &[u32],
    lat: &Lattice,
    d_cap: f64,
    rng: &mut Rng,
    cluster: &mut [u32],
) {
    let plane = lat.nx * lat.ny;
    let cell = lat.a.powi(3);
    let mut next = 0u32;
    let mut top = 0.0;
    for (li, l) in layers.iter().enumerate() {
        let h = l.share * spec.thickness;
        let z0 = top;
        top += h;
        let Some(passing) = l.passing else { continue };
        let planes = (0..lat.nz).filter(|&k| layer[k * plane] as usize == li);
        let (count, k_floor) = planes.fold((0usize, 0usize), |(c, _), k| (c + 1, k));
        if count == 0 {
            continue;
        }
        let coarse_mass = (1.0 - passing[6] / 100.0).max(1e-12);
        let volume = (count * plane) as f64 * cell;
        let mut want = [0.0f64; 6];
        for (c, w) in want.iter_mut().enumerate() {
            *w = (passing[c] - passing[c + 1]) / 100.0 / coarse_mass
                * coarse_volume_share(l)
                * volume;
        }
        let fits = h.min(d_cap).min(spec.length).min(spec.width);
        let first = next;
        let mut members: Vec<Vec<usize>> = Vec::new();
        for _ in 0..SETTLE_ROUNDS {
            let mut placed_any = false;
            for c in 0..6 {
                let (dmax, dmin) = (SIEVES[c] * 1e-3, SIEVES[c + 1] * 1e-3);
                if want[c] <= 0.0 || dmin > fits {
                    continue;
                }
                let mut tries = 0;
                while want[c] > 0.0 && tries < 20_000 {
                    tries += 1;
                    let d = dmin + (dmax - dmin) * rng.next();
                    if d > fits {
                        continue;
                    }
                    let rad = 0.5 * d;
                    let c0 = Vector3::new(
                        rad + (spec.length - d) * rng.next(),
                        rad + (spec.width - d) * rng.next(),
                        -(z0 + rad + (h - d) * rng.next()),
                    );
                    let sites = lat.sites_in_sphere(layer, li, c0, rad);
                    let vol = sites.len() as f64 * cell;
                    // the class's last aggregate may not overshoot its volume by more
                    // than it would leave short
                    if sites.is_empty()
                        || vol > 2.0 * want[c]
                        || sites.iter().any(|&m| cluster[m] != u32::MAX)
                    {
                        continue;
                    }
                    for &m in &sites {
                        cluster[m] = next;
                    }
                    next += 1;
                    want[c] -= vol;
                    members.push(sites);
                    placed_any = true;
                }
                // a class's overshoot (its last aggregate) is taken off the next class, so
                // the layer's total is within half of one of the smallest aggregates
                if want[c] < 0.0 && c + 1 < want.len() {
                    want[c + 1] += want[c];
                    want[c] = 0.0;
                }
            }
            settle(&mut members, first, cluster, plane, k_floor);
            if !placed_any || want.iter().all(|&w| w <= 0.0) {
                break;
            }
        }
    }
}

/// Settles a layer's aggregates (`members[q]`: the sites of aggregate `first + q`) onto
/// each other: deepest first, an aggregate moves down one lattice plane at a time while
/// none of its sites has the layer's lowest plane `k_floor` or another aggregate's site
/// directly below; passes repeat until nothing moves. A move never makes two aggregates
/// share a site (the site below each of its sites is its own or free). At the end every
/// aggregate rests on another (a site of one directly above a site of the other: in
/// contact, bonded stone on stone by the model) or on the layer's lowest plane.
fn settle(
    members: &mut [Vec<usize>],
    first: u32,
    cluster: &mut [u32],
    plane: usize,
    k_floor: usize,
) {
    let rests = |sites: &[usize], id: u32, cluster: &[u32]| {
        sites.iter().any(|&m| {
            m / plane >= k_floor || {
                let b = cluster[m + plane];
                b != u32::MAX && b != id
            }
        })
    };
    loop {
        let mut moved = false;
        let mut order: Vec<usize> = (0..members.len()).collect();
        order.sort_by_key(|&q| {
            std::cmp::Reverse(members[q].iter().max().copied().unwrap_or(0) / plane)
        });
        for q in order {
            let id = first + q as u32;
            while !rests(&members[q], id, cluster) {
                for &m in &members[q] {
                    cluster[m] = u32::MAX;
                }
                for m in members[q].iter_mut() {
                    *m += plane;
                    cluster[*m] = id;
                }
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
}

#[derive(Serialize, Deserialize)]
struct CacheFile {
    /// [`CACHE_FORMAT`] of the writer (files without it are older: 0).
    #[serde(default)]
    format: u32,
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
    fn seed_002_layers_have_their_voids_aggregates_and_phases_and_are_cached() {
        let spec = SpecimenSpec {
            kind: Kind::Seed002,
            length: 0.06,
            width: 0.06,
            thickness: 0.045,
            r_min: 0.002,
            r_max: 0.002,
            ..SpecimenSpec::default()
        };
        let a = Specimen::generate(&spec).unwrap();
        assert_eq!(a, Specimen::generate(&spec).unwrap(), "reproducible");
        let other = Specimen::generate(&SpecimenSpec {
            seed: 2,
            ..spec.clone()
        })
        .unwrap();
        assert_ne!(a.checksum(), other.checksum(), "the seed matters");
        let (n, nz) = (15usize, 11usize);
        // planes per layer by centre depth: 0.2, 0.6 | 1.0 .. 2.2 | 2.6 .. 4.2 cm
        let planes = [2usize, 4, 5];
        assert_eq!(planes.iter().sum::<usize>(), nz);
        for (l, ld) in Kind::Seed002.layers().iter().enumerate() {
            let count = |ph: Phase| a.tag.iter().filter(|&&t| t == tag(l as u32, ph)).count();
            let sites = n * n * planes[l];
            let kept = count(Phase::Mastic) + count(Phase::Coarse);
            let voids = 100.0 * (1.0 - kept as f64 / sites as f64);
            assert!(
                (voids - ld.air_voids).abs() < 0.3,
                "layer {l}: voids {voids} %"
            );
            assert!(
                count(Phase::Coarse) > sites / 5,
                "layer {l}: coarse {}",
                count(Phase::Coarse)
            );
            assert!(count(Phase::Mastic) > sites / 4);
        }
        // every coarse ball belongs to a cluster, no mastic ball does
        for (t, c) in a.tag.iter().zip(&a.cluster) {
            assert_eq!(phase_of(*t) == Phase::Coarse as u32, *c != u32::MAX);
        }
        let dir =
            std::env::temp_dir().join(format!("pavement-layered-test-{}", std::process::id()));
        let (b, first) = Specimen::load_or_generate(&spec, &dir).unwrap();
        let (c, second) = Specimen::load_or_generate(&spec, &dir).unwrap();
        assert_eq!(
            (first, second),
            (CacheOutcome::Generated, CacheOutcome::Loaded)
        );
        assert_eq!(b, c);
        assert_eq!(a, c);
        let _ = std::fs::remove_dir_all(&dir);
        // seed 001: four layers, the base without aggregates or voids
        let s1 = Specimen::generate(&SpecimenSpec {
            kind: Kind::Seed001,
            thickness: 0.09,
            ..spec
        })
        .unwrap();
        let base = s1.tag.iter().filter(|&&t| t == tag(3, Phase::Base)).count();
        assert_eq!(
            base,
            n * n * 11,
            "base: 18/36 of 9 cm = 4.5 cm = 11 planes, no voids"
        );
        assert!(s1.tag.iter().all(|&t| layer_of(t) < 4));
    }

    /// Contacts between two different aggregates (face-adjacent lattice balls of two
    /// clusters) and whether every aggregate rests on another or on its layer's lowest
    /// plane.
    fn skeleton(s: &Specimen) -> (usize, bool) {
        let a = 2.0 * s.spec.r_max;
        let key = |c: &Vector3<f64>| {
            (
                (c.x / a).floor() as i64,
                (c.y / a).floor() as i64,
                (-c.z / a).floor() as i64,
            )
        };
        let at: std::collections::HashMap<_, usize> =
            s.pos.iter().enumerate().map(|(m, c)| (key(c), m)).collect();
        // lowest plane of each layer
        let mut floor = std::collections::HashMap::new();
        for (c, t) in s.pos.iter().zip(&s.tag) {
            let k = key(c).2;
            let f = floor.entry(layer_of(*t)).or_insert(k);
            *f = (*f).max(k);
        }
        let mut touching = 0;
        let mut rests = std::collections::HashMap::new();
        for (m, c) in s.pos.iter().enumerate() {
            let id = s.cluster[m];
            if id == u32::MAX {
                continue;
            }
            let (i, j, k) = key(c);
            let r = rests.entry(id).or_insert(false);
            *r |= k == floor[&layer_of(s.tag[m])];
            for (d, down) in [((1, 0, 0), false), ((0, 1, 0), false), ((0, 0, 1), true)] {
                if let Some(&n) = at.get(&(i + d.0, j + d.1, k + d.2)) {
                    let other = s.cluster[n];
                    if other != u32::MAX && other != id {
                        touching += 1;
                        *r |= down;
                    }
                }
            }
        }
        (touching, rests.values().all(|&r| r))
    }

    #[test]
    fn settled_aggregates_form_a_skeleton_with_the_gradations_volume() {
        let spec = SpecimenSpec {
            kind: Kind::Seed002,
            length: 0.08,
            width: 0.08,
            thickness: 0.09,
            r_min: 0.002,
            r_max: 0.002,
            ..SpecimenSpec::default()
        };
        assert_eq!(spec.packing, Packing::Settled, "the default");
        let s = Specimen::generate(&spec).unwrap();
        assert_eq!(s, Specimen::generate(&spec).unwrap(), "reproducible");
        let old = Specimen::generate(&SpecimenSpec {
            packing: Packing::Random,
            ..spec.clone()
        })
        .unwrap();
        let (touching, all_rest) = skeleton(&s);
        let (touching_old, all_rest_old) = skeleton(&old);
        assert!(
            all_rest,
            "every settled aggregate rests on one or on its layer's floor"
        );
        assert!(!all_rest_old, "random placement leaves aggregates floating");
        assert!(
            touching > 3 * touching_old,
            "aggregate contacts settled {touching}, random {touching_old}"
        );
        // coarse share of each layer's lattice sites against the volume target
        let (n, planes) = (20usize, [5usize, 7, 10]);
        for (l, ld) in Kind::Seed002.layers().iter().enumerate() {
            let coarse = s
                .tag
                .iter()
                .filter(|&&t| t == tag(l as u32, Phase::Coarse))
                .count();
            let share = coarse as f64 / (n * n * planes[l]) as f64;
            let target = coarse_volume_share(ld);
            assert!(
                (share - target).abs() < 0.02,
                "layer {l}: coarse {share:.3} of the sites, target {target:.3}"
            );
            let kept = s.tag.iter().filter(|&&t| layer_of(t) == l as u32).count();
            let voids = 100.0 * (1.0 - kept as f64 / (n * n * planes[l]) as f64);
            assert!(
                (voids - ld.air_voids).abs() < 0.3,
                "layer {l}: voids {voids} %"
            );
        }
        // a cache file of an older format is rebuilt
        let dir = std::env::temp_dir().join(format!("pavement-format-test-{}", std::process::id()));
        let (_, first) = Specimen::load_or_generate(&spec, &dir).unwrap();
        let path = Specimen::cache_path(&spec, &dir);
        let text = std::fs::read_to_string(&path).unwrap();
        let needle = format!("\"format\":{CACHE_FORMAT}");
        assert!(text.contains(&needle));
        std::fs::write(&path, text.replacen(&needle, "\"format\":1", 1)).unwrap();
        let (c, second) = Specimen::load_or_generate(&spec, &dir).unwrap();
        let (_, third) = Specimen::load_or_generate(&spec, &dir).unwrap();
        assert_eq!(
            (first, second, third),
            (
                CacheOutcome::Generated,
                CacheOutcome::Generated,
                CacheOutcome::Loaded
            )
        );
        assert_eq!(c, s);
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
