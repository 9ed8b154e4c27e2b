//! `fmu_pavement_dem`: the DEM asphalt layer of the `pavement` crate as an FMI 3.0 /
//! 2.0 co-simulation FMU.
//!
//! Input: the tire's contact-force field on the grid (`Fx`, `Fy`, `Fz`, grid_ny ×
//! grid_nx, x fastest, force on the pavement) at wheel position `x_w` (road frame);
//! or, standalone, a load generated inside the FMU (`load_mode`: 1 = static rectangular
//! plate, 2 = moving rectangle, 3 = seed 003's twin circular patches, 4 = a force field
//! read from `load_file`, format in `pavement::loads`). Specimens (`specimen`): lattice,
//! seed 000 wearing layer (default), seed 002 three layers, seed 001 four layers. By
//! default the contacts bonded at creation hold tension (cohesive Burgers, no local
//! damping; `cohesion`, `bond_*`). Outputs: the surface displacement at the grid nodes,
//! the force on the bottom boundary (seed 000 Fig. 10), the tracked surface particle's
//! displacement (Fig. 12), the load actually applied.
//!
//! The layered specimens' gradations, layer thicknesses, air voids and asphalt contents are
//! the seeds' by default; the string parameter `layers` (a JSON list, one object per layer,
//! as many as the specimen has) replaces them, checked at instantiation (a gradation whose
//! passing rate rises, thicknesses that do not sum to `thickness`, … are an Error naming
//! `layers` and the layer).
//!
//! Specimens are generated once per description and cached in the folder
//! `specimen_cache` (empty: `$TIREPAVE_SPECIMEN_CACHE`, else `tirepave-specimens` in the
//! system temporary folder); so is the state settled by `settle_time`
//! (`pavement::settled`): a second instantiation loads it instead of settling again. How
//! the specimen and the settled state were obtained is logged at instantiation (a rejected
//! or unwritable cache file as a warning).

use fmi_export::{FmuModel, Log, ModelError, ModelInfo, Values, Variable};
use pavement::cohesive::BondStrength;
use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{AggregateModel, CacheOutcome, Kind, Packing, Specimen, SpecimenSpec};
use serde::{Deserialize, Serialize};

/// Value references.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vr {
    Time = 0,
    SpecimenKind = 1,
    Length = 2,
    Width = 3,
    Thickness = 4,
    RMin = 5,
    RMax = 6,
    Density = 7,
    Seed = 8,
    SpecimenCache = 9,
    VtkDir = 26,
    VtkInterval = 27,
    Km = 10,
    Cm = 11,
    Kk = 12,
    Ck = 13,
    Nu = 14,
    DtSafety = 15,
    Threads = 16,
    Gravity = 17,
    LocalDamping = 18,
    GridNx = 20,
    GridNy = 21,
    GridDx = 22,
    GridDy = 23,
    GridYOffset = 24,
    SpecimenX0 = 25,
    LoadMode = 30,
    LoadPressure = 31,
    LoadLength = 32,
    LoadWidth = 33,
    LoadSpeed = 34,
    LoadX0 = 35,
    LoadRadius = 36,
    LoadSpacing = 37,
    LoadFile = 38,
    Xw = 40,
    Fx = 41,
    Fy = 42,
    Fz = 43,
    SurfaceUx = 50,
    SurfaceUy = 51,
    SurfaceUz = 52,
    BottomFx = 53,
    BottomFy = 54,
    BottomFz = 55,
    TrackedUx = 56,
    TrackedUy = 57,
    TrackedUz = 58,
    AppliedFx = 59,
    AppliedFy = 60,
    AppliedFz = 61,
    Particles = 62,
    Dt = 63,
    Contacts = 70,
    MeanNormalForce = 71,
    MaxNormalForce = 72,
    StrongContactShare = 73,
    StrongForceShare = 74,
    MasticMasticContacts = 75,
    MasticCoarseContacts = 76,
    CoarseCoarseContacts = 77,
    MasticMasticMean = 78,
    MasticCoarseMean = 79,
    CoarseCoarseMean = 80,
    NormalForceHistogram = 81,
    TopVRmsX = 82,
    TopVRmsY = 83,
    TopVRmsZ = 84,
    TopVMax = 85,
    TopWRmsX = 86,
    TopWRmsY = 87,
    TopWRmsZ = 88,
    Cohesion = 90,
    BondGap = 91,
    BondTension = 92,
    BondShear = 93,
    BondBottom = 94,
    MinBonds = 95,
    Friction = 96,
    Bonds = 97,
    Pruned = 98,
    Sleep = 99,
    SleepSpeed = 100,
    SleepAccel = 101,
    Asleep = 102,
    Detached = 103,
    DemSteps = 104,
    TimeNeighbor = 105,
    TimeDetection = 106,
    TimeForces = 107,
    TimeIntegration = 108,
    IdleSkip = 109,
    ProbeXFraction = 110,
    ProbeYFraction = 111,
    SkippedSteps = 112,
    LayerVRmsX = 113,
    LayerVRmsY = 114,
    LayerVRmsZ = 115,
    LayerVMax = 116,
    LayerWRmsX = 117,
    LayerWRmsY = 118,
    LayerWRmsZ = 119,
    ProbeVx = 120,
    ProbeVy = 121,
    ProbeVz = 122,
    ProbeWx = 123,
    ProbeWy = 124,
    ProbeWz = 125,
    PairContacts = 126,
    PairFnSum = 127,
    PairFnMax = 128,
    PairFtSum = 129,
    PairFtMax = 130,
    LayerFnHistogram = 131,
    LayerFtHistogram = 132,
    LayerInternalBonds = 133,
    AggregatePacking = 134,
    LayerInternalFnSum = 135,
    LayerInternalFnMax = 136,
    LayerInternalFtSum = 137,
    LayerInternalFtMax = 138,
    AggregateRatio = 139,
    AggregateModel = 140,
    SettleTime = 141,
    Layers = 142,
}

/// Slots of the per-layer outputs (layer 0 = top).
const LAYERS: usize = pavement::stats::MAX_LAYERS;
/// Slots of the per-layer, per-phase-pair outputs: index layer · 6 + pair.
const LAYER_PAIRS: usize = LAYERS * pavement::stats::PHASE_PAIRS.len();
/// Slots of the per-layer histograms: index layer · decades + decade.
const LAYER_DECADES: usize = LAYERS * pavement::stats::HISTOGRAM_DECADES;

/// A lazily computed per-layer statistic (an array of `len` slots).
const fn stat(
    vr: Vr,
    name: &'static str,
    unit: &'static str,
    len: usize,
    d: &'static str,
) -> Variable {
    Variable::output(vr as u32, name, d)
        .unit(unit)
        .array(len)
        .lazy()
}

impl From<Vr> for u32 {
    fn from(v: Vr) -> u32 {
        v as u32
    }
}

const NX: u32 = Vr::GridNx as u32;
const NY: u32 = Vr::GridNy as u32;

const fn p(
    vr: Vr,
    name: &'static str,
    start: f64,
    unit: &'static str,
    min: f64,
    max: f64,
    d: &'static str,
) -> Variable {
    Variable::parameter(vr as u32, name, start, d)
        .unit(unit)
        .range(min, max)
}

/// The variable table.
pub const VARIABLES: &[Variable] = &[
    Variable::time(Vr::Time as u32),
    Variable::int_parameter(
        Vr::SpecimenKind as u32,
        "specimen",
        1,
        "0 = simple-cubic lattice (verification), 1 = seed 000 wearing layer, 2 = seed 002 three layers (AC-13/AC-20/AC-25, lattice of r_max balls, thicknesses 4/6/8 scaled to 'thickness'), 3 = seed 001 four layers (AC-13/HMAC-20/ATB-25/base 4/6/8/18 scaled); the layered specimens' thicknesses, gradations, air voids and asphalt contents can be set in 'layers'",
    )
    .range(0.0, 3.0),
    p(
        Vr::Length,
        "length",
        0.3,
        "m",
        1e-3,
        10.0,
        "Specimen length along x (seed 000: 0.3 m)",
    ),
    p(
        Vr::Width,
        "width",
        0.3,
        "m",
        1e-3,
        10.0,
        "Specimen width along y (seed 000: 0.3 m)",
    ),
    p(
        Vr::Thickness,
        "thickness",
        0.04,
        "m",
        1e-3,
        10.0,
        "Layer thickness (seed 000: 0.04 m)",
    ),
    p(
        Vr::RMin,
        "r_min",
        0.003,
        "m",
        1e-5,
        0.5,
        "Smallest particle radius",
    ),
    p(
        Vr::RMax,
        "r_max",
        0.005,
        "m",
        1e-5,
        0.5,
        "Largest particle radius (lattice: the radius)",
    ),
    p(
        Vr::Density,
        "density",
        2400.0,
        "kg/m3",
        1.0,
        2e4,
        "Particle density",
    ),
    Variable::int_parameter(Vr::Seed as u32, "seed", 1, "Seed of the specimen generator")
        .range(0.0, 2147483647.0),
    Variable::int_parameter(
        Vr::AggregatePacking as u32,
        "aggregate_packing",
        1,
        "Coarse aggregates of the layered specimens (2, 3): 1 = settled skeleton (placed at random, then moved down until each rests on another aggregate or its layer's lowest plane, refilled to the gradation's volume), 0 = random sequential addition with mastic between (before 2026-12-20: aggregates rarely touch)",
    )
    .range(0.0, 1.0),
    Variable::int_parameter(
        Vr::AggregateModel as u32,
        "aggregate_model",
        0,
        "Coarse aggregates of the layered specimens (2, 3): 0 = bonded clusters of lattice balls (bonds inside an aggregate at aggregate_ratio x the mastic), 1 = rigid clumps (one rigid body per aggregate, no contacts inside it; the step is bounded by the clump's point mass at its stone-on-stone contacts)",
    )
    .range(0.0, 1.0),
    Variable::string_parameter(
        Vr::Layers as u32,
        "layers",
        "",
        "Layer table of the layered specimens (2: three asphalt layers, 3: three asphalt layers + base), top first, as many layers as the specimen has (each keeps its layer's bond materials); empty = the seeds' tables (seed 002 Table 1/2, thicknesses 4/6/8(/18) scaled to 'thickness'). JSON list, e.g. [{\"thickness\":0.04,\"passing\":[100,100,100,100,95,76.5,53],\"air_voids\":3,\"asphalt\":6}, ...]: thickness [m] (the layers sum to 'thickness' within 1e-6 m), passing [%] at the sieves 31.5, 26.5, 19, 16, 13.2, 9.5, 4.75 mm (100 at 31.5 mm, non-increasing towards the finer sieves; none for the base), air_voids [%] in [0, 30), asphalt [%] in [0, 15] (none for the base). Checked at instantiation: a bad table is an Error naming 'layers' and the fault",
    ),
    p(
        Vr::SettleTime,
        "settle_time",
        0.0,
        "s",
        0.0,
        1.0,
        "Before t = 0, settle the unloaded specimen under gravity for this long with PFC local damping 0.7 (then the damping of local_damping, everything stopped, displacements measured from the settled state); 0 = as generated (bonded in place at zero force). The settled state is cached in specimen_cache (settled-<key>.bin, keyed by the specimen, every parameter of the settling and settle_time): a second instantiation loads it (bitwise the same state); a corrupt or mismatched file is rebuilt with a warning; a folder that cannot be written gives a warning and the settled state is used",
    ),
    p(
        Vr::AggregateRatio,
        "aggregate_ratio",
        10.0,
        "1",
        1.0,
        1000.0,
        "Layered specimens: modulus of the bonds inside a coarse aggregate and between touching aggregates over the layer's mastic modulus (capped at 55 GPa; seed 002 Table 3: 110). The explicit step shrinks like 1/sqrt(ratio)",
    ),
    Variable::string_parameter(
        Vr::VtkDir as u32,
        "vtk_dir",
        "",
        "Folder for ParaView frames of particles and contacts (empty: none)",
    ),
    p(
        Vr::VtkInterval,
        "vtk_interval",
        1e-3,
        "s",
        1e-7,
        1e6,
        "Time between ParaView frames",
    ),
    Variable::string_parameter(
        Vr::SpecimenCache as u32,
        "specimen_cache",
        "",
        "Folder of the specimen cache and of the settled-state cache of settle_time (empty: $TIREPAVE_SPECIMEN_CACHE, else the folder tirepave-specimens in the system temporary folder)",
    ),
    p(
        Vr::Km,
        "Km",
        9.48e7,
        "Pa",
        1.0,
        1e12,
        "Burgers Maxwell stiffness (seed 000 Table 1), continuum",
    ),
    p(
        Vr::Cm,
        "Cm",
        1.02e7,
        "Pa.s",
        1e-3,
        1e15,
        "Burgers Maxwell viscosity, continuum",
    ),
    p(
        Vr::Kk,
        "Kk",
        1.70e8,
        "Pa",
        1.0,
        1e12,
        "Burgers Kelvin stiffness, continuum",
    ),
    p(
        Vr::Ck,
        "Ck",
        1.79e6,
        "Pa.s",
        1e-3,
        1e15,
        "Burgers Kelvin viscosity, continuum",
    ),
    p(
        Vr::Nu,
        "nu",
        0.35,
        "1",
        0.0,
        0.499,
        "Poisson ratio for the shear constants",
    ),
    p(
        Vr::DtSafety,
        "dt_safety",
        0.15,
        "1",
        1e-3,
        0.5,
        "Fraction of the critical time step",
    ),
    Variable::int_parameter(
        Vr::Threads as u32,
        "threads",
        1,
        "DEM worker threads (results deterministic per count)",
    )
    .range(1.0, 256.0),
    Variable::bool_parameter(Vr::Gravity as u32, "gravity", true, "Include gravity"),
    p(
        Vr::LocalDamping,
        "local_damping",
        0.0,
        "1",
        0.0,
        0.99,
        "PFC local damping (non-physical; 0: only the Burgers dashpots dissipate. The cohesionless packing needs 0.7 under a moving load)",
    ),
    Variable::bool_parameter(
        Vr::Cohesion as u32,
        "cohesion",
        true,
        "Mastic bonds: Burgers contacts hold tension between pairs closer than bond_gap at creation",
    ),
    p(
        Vr::BondGap,
        "bond_gap",
        0.1,
        "1",
        0.0,
        0.9,
        "Bonding gap as a fraction of r_min (also the reach of a bond before it is lost)",
    ),
    p(
        Vr::BondTension,
        "bond_tension",
        5e6,
        "Pa",
        0.0,
        1e12,
        "Bond tensile strength (seed 001 Table 3 AC-13: 5 MPa; seed 002: 1.2 MPa); 0: unbreakable",
    ),
    p(
        Vr::BondShear,
        "bond_shear",
        6e6,
        "Pa",
        0.0,
        1e12,
        "Bond shear strength (seed 001 Table 3 AC-13 cohesion: 6 MPa; seed 002: 1.2 MPa)",
    ),
    Variable::bool_parameter(
        Vr::BondBottom as u32,
        "bond_bottom",
        true,
        "Bond the layer to its bottom support (tack coat)",
    ),
    Variable::int_parameter(
        Vr::MinBonds as u32,
        "min_bonds",
        3,
        "Particles with fewer bonds are left out as loose chips",
    )
    .range(0.0, 12.0),
    Variable::bool_parameter(
        Vr::Sleep as u32,
        "sleep",
        false,
        "Sleeping particles: at rest and unloaded they are not integrated until a load or neighbour wakes them (no speed-up measured on the 0.3 m seed-000 layer: the pass wakes it all)",
    ),
    Variable::bool_parameter(
        Vr::IdleSkip as u32,
        "idle_skip",
        true,
        "Skip the DEM steps while no load has reached the specimen and it is at rest (proven by one step; exact for a specimen in equilibrium): a long approach of the wheel costs nothing",
    ),
    p(
        Vr::ProbeXFraction,
        "probe_x_fraction",
        0.5,
        "1",
        0.0,
        1.0,
        "Observation particles (probe_*): one per layer, nearest to this fraction of the specimen length, the probe_y_fraction of its width and the layer's mid-depth (seed 001)",
    ),
    p(
        Vr::ProbeYFraction,
        "probe_y_fraction",
        0.5,
        "1",
        0.0,
        1.0,
        "Observation particles: fraction of the specimen width",
    ),
    p(
        Vr::SleepSpeed,
        "sleep_speed",
        1e-5,
        "m/s",
        1e-12,
        1e3,
        "Sleep: quiet speed limit",
    ),
    p(
        Vr::SleepAccel,
        "sleep_accel",
        0.1,
        "m/s2",
        1e-12,
        1e6,
        "Sleep: acceleration limit to fall and stay asleep",
    ),
    p(
        Vr::Friction,
        "friction",
        0.5,
        "1",
        0.0,
        10.0,
        "Coulomb friction of unbonded contacts and walls",
    ),
    Variable::structural(
        NX,
        "grid_nx",
        81,
        "Contact-grid nodes along x (as the tire's)",
    ),
    Variable::structural(
        NY,
        "grid_ny",
        41,
        "Contact-grid nodes along y (as the tire's)",
    ),
    p(
        Vr::GridDx,
        "grid_dx",
        0.005,
        "m",
        1e-5,
        1.0,
        "Contact-grid spacing along x",
    ),
    p(
        Vr::GridDy,
        "grid_dy",
        0.005,
        "m",
        1e-5,
        1.0,
        "Contact-grid spacing along y",
    ),
    p(
        Vr::GridYOffset,
        "grid_y_offset",
        0.0,
        "m",
        -10.0,
        10.0,
        "Lateral offset of the wheel path from the specimen centre line",
    ),
    p(
        Vr::SpecimenX0,
        "specimen_x0",
        0.0,
        "m",
        -1e7,
        1e7,
        "Road position of the specimen's x = 0 edge",
    ),
    Variable::int_parameter(
        Vr::LoadMode as u32,
        "load_mode",
        0,
        "0 = field input from the tire, 1 = static rectangular plate, 2 = moving rectangle, 3 = seed 003's twin circular patches (moving with load_speed), 4 = force field read from load_file",
    )
    .range(0.0, 4.0),
    p(
        Vr::LoadRadius,
        "load_radius",
        0.109,
        "m",
        1e-4,
        10.0,
        "Radius of each twin circular patch (load_mode 3; seed 003: 0.109 m at 0.8 MPa, 30 kN)",
    ),
    p(
        Vr::LoadSpacing,
        "load_spacing",
        2.0 * 0.109 + 0.10,
        "m",
        0.0,
        10.0,
        "Lateral centre distance of the twin patches (seed 003: 0.10 m clear, 0.318 m centres)",
    ),
    Variable::string_parameter(
        Vr::LoadFile as u32,
        "load_file",
        "",
        "Force-field file for load_mode 4 (format: pavement::loads docs / README); read at instantiation",
    ),
    p(
        Vr::LoadPressure,
        "load_pressure",
        0.7e6,
        "Pa",
        0.0,
        1e9,
        "Standalone load pressure (seed 002: 0.7 MPa)",
    ),
    p(
        Vr::LoadLength,
        "load_length",
        0.19,
        "m",
        1e-4,
        10.0,
        "Standalone load extent along x (seed 002 plate: 0.19 m)",
    ),
    p(
        Vr::LoadWidth,
        "load_width",
        0.19,
        "m",
        1e-4,
        10.0,
        "Standalone load extent along y",
    ),
    p(
        Vr::LoadSpeed,
        "load_speed",
        0.0,
        "m/s",
        0.0,
        100.0,
        "Speed of the moving rectangle (load_mode 2)",
    ),
    p(
        Vr::LoadX0,
        "load_x0",
        0.15,
        "m",
        -10.0,
        10.0,
        "Specimen x of the load centre at t = 0",
    ),
    Variable::input(
        Vr::Xw as u32,
        "x_w",
        0.0,
        "Wheel (grid centre) position along the road",
    )
    .unit("m")
    .range(-1e7, 1e7),
    Variable::input(
        Vr::Fx as u32,
        "Fx",
        0.0,
        "Contact force on the pavement per grid node, x",
    )
    .unit("N")
    .range(-1e7, 1e7)
    .array_grid(NY, NX),
    Variable::input(
        Vr::Fy as u32,
        "Fy",
        0.0,
        "Contact force on the pavement per grid node, y",
    )
    .unit("N")
    .range(-1e7, 1e7)
    .array_grid(NY, NX),
    Variable::input(
        Vr::Fz as u32,
        "Fz",
        0.0,
        "Contact force on the pavement per grid node, z",
    )
    .unit("N")
    .range(-1e7, 1e7)
    .array_grid(NY, NX),
    Variable::output(
        Vr::SurfaceUx as u32,
        "surface_ux",
        "Surface displacement at the grid nodes, x",
    )
    .unit("m")
    .array_grid(NY, NX),
    Variable::output(
        Vr::SurfaceUy as u32,
        "surface_uy",
        "Surface displacement at the grid nodes, y",
    )
    .unit("m")
    .array_grid(NY, NX),
    Variable::output(
        Vr::SurfaceUz as u32,
        "surface_uz",
        "Surface displacement at the grid nodes, z (to the tire's surface_uz)",
    )
    .unit("m")
    .array_grid(NY, NX),
    Variable::output(
        Vr::BottomFx as u32,
        "bottom_fx",
        "Force of the particles on the bottom boundary, x",
    )
    .unit("N"),
    Variable::output(
        Vr::BottomFy as u32,
        "bottom_fy",
        "Force of the particles on the bottom boundary, y",
    )
    .unit("N"),
    Variable::output(
        Vr::BottomFz as u32,
        "bottom_fz",
        "Force of the particles on the bottom boundary, z",
    )
    .unit("N"),
    Variable::output(
        Vr::TrackedUx as u32,
        "tracked_ux",
        "Displacement of the tracked surface particle, x",
    )
    .unit("m"),
    Variable::output(
        Vr::TrackedUy as u32,
        "tracked_uy",
        "Displacement of the tracked surface particle, y",
    )
    .unit("m"),
    Variable::output(
        Vr::TrackedUz as u32,
        "tracked_uz",
        "Displacement of the tracked surface particle, z",
    )
    .unit("m"),
    Variable::output(
        Vr::AppliedFx as u32,
        "applied_fx",
        "Total load applied to the particles, x",
    )
    .unit("N"),
    Variable::output(
        Vr::AppliedFy as u32,
        "applied_fy",
        "Total load applied to the particles, y",
    )
    .unit("N"),
    Variable::output(
        Vr::AppliedFz as u32,
        "applied_fz",
        "Total load applied to the particles, z",
    )
    .unit("N"),
    Variable::int_output(Vr::Particles as u32, "particles", "Number of particles"),
    Variable::int_output(
        Vr::Bonds as u32,
        "bonds",
        "Intact mastic bonds between particles",
    )
    .lazy(),
    Variable::int_output(
        Vr::Asleep as u32,
        "asleep",
        "Particles asleep (0 without sleeping)",
    ),
    Variable::int_output(
        Vr::Pruned as u32,
        "pruned",
        "Specimen particles left out as loose chips (fewer than min_bonds bonds)",
    ),
    Variable::output(Vr::Dt as u32, "dt", "DEM time step").unit("s"),
    Variable::int_output(
        Vr::Detached as u32,
        "detached",
        "Surface particles torn out of the bed (more than r_max from their place): no longer loaded, no longer the surface",
    ),
    Variable::int_output(Vr::DemSteps as u32, "dem_steps", "DEM steps taken (including rolled-back ones)"),
    Variable::output(
        Vr::TimeNeighbor as u32,
        "time_neighbor_search",
        "Wall time spent in neighbour search so far (diagnostic; includes rolled-back steps)",
    )
    .unit("s"),
    Variable::output(
        Vr::TimeDetection as u32,
        "time_contact_detection",
        "Wall time spent in the rebuild test so far (diagnostic)",
    )
    .unit("s"),
    Variable::output(
        Vr::TimeForces as u32,
        "time_forces",
        "Wall time spent in contact, wall and bond forces so far (diagnostic)",
    )
    .unit("s"),
    Variable::output(
        Vr::TimeIntegration as u32,
        "time_integration",
        "Wall time spent integrating so far (diagnostic)",
    )
    .unit("s"),
    // Statistics: computed only when read (lazy), from the current contact forces.
    Variable::int_output(
        Vr::Contacts as u32,
        "contacts",
        "Particle-particle contacts",
    )
    .lazy(),
    Variable::output(
        Vr::MeanNormalForce as u32,
        "mean_normal_force",
        "Mean contact normal force",
    )
    .unit("N")
    .lazy(),
    Variable::output(
        Vr::MaxNormalForce as u32,
        "max_normal_force",
        "Largest contact normal force",
    )
    .unit("N")
    .lazy(),
    Variable::output(
        Vr::StrongContactShare as u32,
        "strong_contact_share",
        "Share of contacts with normal force above the mean (strong network)",
    )
    .unit("1")
    .lazy(),
    Variable::output(
        Vr::StrongForceShare as u32,
        "strong_force_share",
        "Share of the total normal force carried by the strong network",
    )
    .unit("1")
    .lazy(),
    Variable::int_output(
        Vr::MasticMasticContacts as u32,
        "mastic_mastic_contacts",
        "Contacts between two mastic particles",
    )
    .lazy(),
    Variable::int_output(
        Vr::MasticCoarseContacts as u32,
        "mastic_coarse_contacts",
        "Contacts between mastic and coarse aggregate",
    )
    .lazy(),
    Variable::int_output(
        Vr::CoarseCoarseContacts as u32,
        "coarse_coarse_contacts",
        "Contacts between two coarse aggregates",
    )
    .lazy(),
    Variable::output(
        Vr::MasticMasticMean as u32,
        "mastic_mastic_mean_force",
        "Mean normal force, mastic-mastic",
    )
    .unit("N")
    .lazy(),
    Variable::output(
        Vr::MasticCoarseMean as u32,
        "mastic_coarse_mean_force",
        "Mean normal force, mastic-coarse",
    )
    .unit("N")
    .lazy(),
    Variable::output(
        Vr::CoarseCoarseMean as u32,
        "coarse_coarse_mean_force",
        "Mean normal force, coarse-coarse",
    )
    .unit("N")
    .lazy(),
    Variable::output(
        Vr::NormalForceHistogram as u32,
        "normal_force_histogram",
        "Contacts per decade of normal force, [1e-4*10^k, 1e-4*10^(k+1)) N",
    )
    .unit("1")
    .array(pavement::stats::HISTOGRAM_DECADES)
    .lazy(),
    Variable::output(
        Vr::TopVRmsX as u32,
        "top_v_rms_x",
        "RMS particle velocity of the top layer, x",
    )
    .unit("m/s")
    .lazy(),
    Variable::output(
        Vr::TopVRmsY as u32,
        "top_v_rms_y",
        "RMS particle velocity of the top layer, y",
    )
    .unit("m/s")
    .lazy(),
    Variable::output(
        Vr::TopVRmsZ as u32,
        "top_v_rms_z",
        "RMS particle velocity of the top layer, z",
    )
    .unit("m/s")
    .lazy(),
    Variable::output(
        Vr::TopVMax as u32,
        "top_v_max",
        "Largest particle speed of the top layer",
    )
    .unit("m/s")
    .lazy(),
    Variable::output(
        Vr::TopWRmsX as u32,
        "top_w_rms_x",
        "RMS rotation rate of the top layer, x",
    )
    .unit("rad/s")
    .lazy(),
    Variable::output(
        Vr::TopWRmsY as u32,
        "top_w_rms_y",
        "RMS rotation rate of the top layer, y",
    )
    .unit("rad/s")
    .lazy(),
    Variable::output(
        Vr::TopWRmsZ as u32,
        "top_w_rms_z",
        "RMS rotation rate of the top layer, z",
    )
    .unit("rad/s")
    .lazy(),
    Variable::int_output(
        Vr::SkippedSteps as u32,
        "skipped_steps",
        "DEM steps skipped while the unloaded specimen was at rest (idle_skip)",
    ),
    stat(Vr::LayerVRmsX, "layer_v_rms_x", "m/s", LAYERS, "RMS particle velocity per layer (0 = top), x"),
    stat(Vr::LayerVRmsY, "layer_v_rms_y", "m/s", LAYERS, "RMS particle velocity per layer, y"),
    stat(Vr::LayerVRmsZ, "layer_v_rms_z", "m/s", LAYERS, "RMS particle velocity per layer, z"),
    stat(Vr::LayerVMax, "layer_v_max", "m/s", LAYERS, "Largest particle speed per layer"),
    stat(Vr::LayerWRmsX, "layer_w_rms_x", "rad/s", LAYERS, "RMS rotation rate per layer, x"),
    stat(Vr::LayerWRmsY, "layer_w_rms_y", "rad/s", LAYERS, "RMS rotation rate per layer, y"),
    stat(Vr::LayerWRmsZ, "layer_w_rms_z", "rad/s", LAYERS, "RMS rotation rate per layer, z"),
    stat(Vr::ProbeVx, "probe_vx", "m/s", LAYERS, "Velocity of each layer's observation particle, x"),
    stat(Vr::ProbeVy, "probe_vy", "m/s", LAYERS, "Velocity of each layer's observation particle, y"),
    stat(Vr::ProbeVz, "probe_vz", "m/s", LAYERS, "Velocity of each layer's observation particle, z"),
    stat(Vr::ProbeWx, "probe_wx", "rad/s", LAYERS, "Rotation rate of each layer's observation particle, x"),
    stat(Vr::ProbeWy, "probe_wy", "rad/s", LAYERS, "Rotation rate of each layer's observation particle, y"),
    stat(Vr::ProbeWz, "probe_wz", "rad/s", LAYERS, "Rotation rate of each layer's observation particle, z"),
    stat(
        Vr::PairContacts,
        "layer_pair_contacts",
        "1",
        LAYER_PAIRS,
        "Contacts per layer and phase pair, index layer*6 + pair, pairs mastic-mastic, mastic-coarse, coarse-coarse, mastic-base, coarse-base, base-base (an interface contact counts in the upper layer)",
    ),
    stat(Vr::PairFnSum, "layer_pair_fn_sum", "N", LAYER_PAIRS, "Sum of normal-force magnitudes per layer and phase pair"),
    stat(Vr::PairFnMax, "layer_pair_fn_max", "N", LAYER_PAIRS, "Largest normal force per layer and phase pair"),
    stat(Vr::PairFtSum, "layer_pair_ft_sum", "N", LAYER_PAIRS, "Sum of tangential-force magnitudes per layer and phase pair"),
    stat(Vr::PairFtMax, "layer_pair_ft_max", "N", LAYER_PAIRS, "Largest tangential force per layer and phase pair"),
    stat(
        Vr::LayerInternalBonds,
        "layer_internal_bonds",
        "1",
        LAYERS,
        "Bonds inside one coarse aggregate per layer (a rigid clump in PFC: not counted as contacts in layer_pair_*)",
    ),
    stat(
        Vr::LayerInternalFnSum,
        "layer_internal_fn_sum",
        "N",
        LAYERS,
        "Sum of normal-force magnitudes of the bonds inside one coarse aggregate, per layer (with layer_pair_fn_sum: seed 002's 'in coarse aggregates' if an aggregate is a bonded ball cluster)",
    ),
    stat(
        Vr::LayerInternalFnMax,
        "layer_internal_fn_max",
        "N",
        LAYERS,
        "Largest normal force of a bond inside one coarse aggregate, per layer",
    ),
    stat(
        Vr::LayerInternalFtSum,
        "layer_internal_ft_sum",
        "N",
        LAYERS,
        "Sum of tangential-force magnitudes of the bonds inside one coarse aggregate, per layer",
    ),
    stat(
        Vr::LayerInternalFtMax,
        "layer_internal_ft_max",
        "N",
        LAYERS,
        "Largest tangential force of a bond inside one coarse aggregate, per layer",
    ),
    stat(
        Vr::LayerFnHistogram,
        "layer_fn_histogram",
        "1",
        LAYER_DECADES,
        "Contacts per layer and decade of normal force, index layer*8 + k, decade [1e-4*10^k, 1e-4*10^(k+1)) N",
    ),
    stat(
        Vr::LayerFtHistogram,
        "layer_ft_histogram",
        "1",
        LAYER_DECADES,
        "Contacts per layer and decade of tangential force, index layer*8 + k",
    ),
];

/// Everything needed to rebuild the model (and the FMU state's identity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    spec: SpecimenSpec,
    burgers: [f64; 4],
    nu: f64,
    dt_safety: f64,
    threads: usize,
    gravity: bool,
    local_damping: f64,
    friction: f64,
    /// (quiet speed, acceleration limit) of sleeping, if on
    #[serde(default)]
    sleep: Option<(f64, f64)>,
    /// (gap as a fraction of r_min, tension, shear, bond bottom, min bonds)
    cohesion: Option<(f64, f64, f64, bool, u32)>,
    grid: (usize, usize, f64, f64, f64),
    specimen_x0: f64,
    cache_dir: String,
    #[serde(default)]
    idle_skip: bool,
    #[serde(default = "default_aggregate_ratio")]
    aggregate_ratio: f64,
    /// Settling time under gravity with damping before t = 0 (0: none).
    #[serde(default)]
    settle_time: f64,
}

impl Config {
    /// The folder of the specimen and settled-state caches: `specimen_cache`, else
    /// `$TIREPAVE_SPECIMEN_CACHE`, else `tirepave-specimens` in the temporary folder.
    fn cache_folder(&self) -> std::path::PathBuf {
        if self.cache_dir.is_empty() {
            std::env::var_os("TIREPAVE_SPECIMEN_CACHE")
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|| std::env::temp_dir().join("tirepave-specimens"))
        } else {
            std::path::PathBuf::from(&self.cache_dir)
        }
    }
}

fn default_aggregate_ratio() -> f64 {
    pavement::model::AGGREGATE_RATIO
}

type DemState = pavement::model::DemState;

/// PFC local damping of the settling before t = 0 (`settle_time`).
const SETTLE_DAMPING: f64 = 0.7;

/// How the DEM pavement is built and its state moved (see [`fmi_export::Live`]).
#[derive(Debug)]
pub struct PavementKernel;

impl fmi_export::Kernel for PavementKernel {
    type Config = Config;
    type State = DemState;
    type Model = Pavement;
    fn build(config: &Config) -> Result<Pavement, ModelError> {
        let dir = config.cache_folder();
        let path = Specimen::cache_path(&config.spec, &dir);
        let existed = path.exists();
        let (specimen, how) = Specimen::load_or_generate(&config.spec, &dir)
            .map_err(|e| ModelError::error(e.to_string()))?;
        let note = match (how, existed) {
            (CacheOutcome::Loaded, _) => {
                (false, format!("specimen loaded from {}", path.display()))
            }
            (CacheOutcome::Generated, false) => (
                false,
                format!("specimen generated and cached in {}", path.display()),
            ),
            (CacheOutcome::Generated, true) => (
                true,
                format!(
                    "specimen cache {} rejected (corrupt, mismatched or of another format): specimen generated again and rewritten",
                    path.display()
                ),
            ),
        };
        let [km, cm, kk, ck] = config.burgers;
        let params = PavementParams {
            burgers: dem_engine::contact::BurgersElement { km, cm, kk, ck },
            nu: config.nu,
            dt_safety: config.dt_safety,
            threads: config.threads,
            gravity: config.gravity,
            local_damping: config.local_damping,
            friction: config.friction,
            sleep: config.sleep.map(|(speed, accel)| dem_engine::SleepParams {
                speed,
                accel,
                ..dem_engine::SleepParams::default()
            }),
            cohesion: config
                .cohesion
                .map(|(gap, sigma, tau, bottom, min_bonds)| Cohesion {
                    gap: gap * config.spec.r_min,
                    strength: (sigma > 0.0 && tau > 0.0).then_some(BondStrength {
                        sigma_c: sigma,
                        tau_c: tau,
                        radius_mult: 1.0,
                    }),
                    bond_bottom: bottom,
                    min_bonds,
                }),
            idle_skip: config.idle_skip,
            aggregate_ratio: config.aggregate_ratio,
        };
        let (nx, ny, dx, dy, y) = config.grid;
        let grid = Grid {
            nx,
            ny,
            dx,
            dy,
            y_centre: y,
        };
        let mut pave =
            Pavement::new(&specimen, params, grid).map_err(|e| ModelError::error(e.to_string()))?;
        pave.note(note.0, note.1);
        if config.settle_time > 0.0 {
            pave.settle_cached(config.settle_time, SETTLE_DAMPING, &dir)
                .map_err(|e| ModelError::error(format!("settling the specimen: {e}")))?;
        }
        Ok(pave)
    }

    fn state(p: &Pavement) -> DemState {
        p.save()
    }
    fn restore(p: &mut Pavement, s: &DemState) -> Result<(), ModelError> {
        p.restore(s);
        Ok(())
    }
}

/// The FMU model: a snapshot holds only the DEM `State`, and restoring one puts it into
/// the live model (no specimen rebuild on rollback).
#[derive(Debug, Serialize, Deserialize)]
pub struct PavementFmu {
    model: fmi_export::Live<PavementKernel>,
    /// Scratch: the node forces of the current interval.
    #[serde(skip)]
    field: [Vec<f64>; 3],
    /// ParaView output (not part of the FMU state: frames are files).
    #[serde(skip)]
    vtk: Option<(pavement::vtk::VtkSeries, f64, f64)>,
    /// The force-field file of load_mode 4 (read at instantiation; a parameter, not state).
    #[serde(skip)]
    file: Option<pavement::loads::FieldFile>,
    /// Observation particles per layer (found at the first read; depend on parameters).
    #[serde(skip)]
    probes: Option<Vec<Option<u32>>>,
    /// `Pavement::version` at which the lazy outputs were last computed: while the
    /// specimen is skipped (idle) they stay valid and are not recomputed.
    #[serde(skip)]
    lazy_version: Option<u64>,
}

// By hand: a derived `clone_from` would replace the live model instead of restoring into it.
impl Clone for PavementFmu {
    fn clone(&self) -> Self {
        PavementFmu {
            model: self.model.clone(),
            field: Default::default(),
            vtk: None,
            file: self.file.clone(),
            probes: self.probes.clone(),
            lazy_version: None,
        }
    }
    fn clone_from(&mut self, source: &Self) {
        self.model.clone_from(&source.model);
        self.lazy_version = None;
    }
}

impl PavementFmu {
    fn live(&mut self) -> Result<&mut Pavement, ModelError> {
        self.model.get()
    }

    /// Writes a ParaView frame when its time has come (frames at start + k·interval).
    fn write_frame(&mut self, now: f64) -> Result<(), ModelError> {
        let Some((mut series, mut next, interval)) = self.vtk.take() else {
            return Ok(());
        };
        let result = if now >= next - 1e-9 * interval {
            while next <= now + 1e-9 * interval {
                next += interval;
            }
            self.live()
                .and_then(|p| p.write_vtk(&mut series).map_err(ModelError::error))
        } else {
            Ok(())
        };
        self.vtk = Some((series, next, interval));
        result
    }

    /// The load for the interval starting at `time`: the input field, or a generated one.
    fn load(&mut self, values: &Values, time: f64) -> f64 {
        let (nx, ny, dx, dy, _) = self.model.config().grid;
        let n = nx * ny;
        for f in &mut self.field {
            f.resize(n, 0.0);
        }
        match values.int(Vr::LoadMode) {
            0 => {
                for (k, vr) in [Vr::Fx, Vr::Fy, Vr::Fz].into_iter().enumerate() {
                    self.field[k].copy_from_slice(values.f64s(vr));
                }
                values.f64(Vr::Xw) - self.model.config().specimen_x0
            }
            4 => {
                let speed = values.f64(Vr::LoadSpeed);
                match self.file.as_ref().and_then(|f| f.at(time)) {
                    Some(f) => {
                        for (dst, src) in self.field.iter_mut().zip(f) {
                            dst.copy_from_slice(src);
                        }
                    }
                    None => self.field.iter_mut().for_each(|f| f.fill(0.0)),
                }
                values.f64(Vr::LoadX0) + speed * time
            }
            mode => {
                // A uniform pressure on a rectangle or on the twin circles centred on the
                // grid: node forces are pressure × the node's cell area inside the shape.
                let (lx, ly) = (values.f64(Vr::LoadLength), values.f64(Vr::LoadWidth));
                let pressure = values.f64(Vr::LoadPressure);
                let speed = if mode >= 2 {
                    values.f64(Vr::LoadSpeed)
                } else {
                    0.0
                };
                let fz = if mode == 3 {
                    let shape = pavement::loads::twin_circles(
                        values.f64(Vr::LoadRadius),
                        values.f64(Vr::LoadSpacing),
                    );
                    pavement::loads::pressure_field(nx, ny, dx, dy, pressure, 8, shape)
                } else {
                    // exact cell ∩ rectangle areas
                    let overlap = |c: f64, d: f64, half: f64| {
                        ((c + 0.5 * d).min(half) - (c - 0.5 * d).max(-half)).max(0.0)
                    };
                    let mut fz = vec![0.0; n];
                    for iy in 0..ny {
                        for ix in 0..nx {
                            let x = (ix as f64 - (nx as f64 - 1.0) / 2.0) * dx;
                            let y = (iy as f64 - (ny as f64 - 1.0) / 2.0) * dy;
                            let area = overlap(x, dx, 0.5 * lx) * overlap(y, dy, 0.5 * ly);
                            fz[iy * nx + ix] = -pressure * area;
                        }
                    }
                    fz
                };
                self.field[0].fill(0.0);
                self.field[1].fill(0.0);
                self.field[2].copy_from_slice(&fz);
                values.f64(Vr::LoadX0) + speed * time
            }
        }
    }

    fn write_outputs(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let pave = self.live()?;
        let (ux, uy, uz) = (
            values.f64s(Vr::SurfaceUx).len(),
            values.f64s(Vr::SurfaceUy).len(),
            values.f64s(Vr::SurfaceUz).len(),
        );
        let (mut a, mut b, mut c) = (vec![0.0; ux], vec![0.0; uy], vec![0.0; uz]);
        pave.surface_displacement(&mut a, &mut b, &mut c);
        let bottom = pave.bottom_force();
        let tracked = pave.tracked_displacement();
        let applied = pave.applied_force();
        let (n, dt, pruned, asleep) = (pave.len(), pave.dt(), pave.pruned(), pave.asleep());
        let detached = pave.detached_count();
        let counters = &pave.simulation().counters;
        let stage_times = [
            (Vr::TimeNeighbor, counters.neighbor_search.as_secs_f64()),
            (Vr::TimeDetection, counters.contact_detection.as_secs_f64()),
            (Vr::TimeForces, counters.forces.as_secs_f64()),
            (Vr::TimeIntegration, counters.integration.as_secs_f64()),
        ];
        let dem_steps = counters.steps;
        let skipped = pave.skipped_steps();
        values.f64s_mut(Vr::SurfaceUx).copy_from_slice(&a);
        values.f64s_mut(Vr::SurfaceUy).copy_from_slice(&b);
        values.f64s_mut(Vr::SurfaceUz).copy_from_slice(&c);
        for (vr, x) in [
            (Vr::BottomFx, bottom.x),
            (Vr::BottomFy, bottom.y),
            (Vr::BottomFz, bottom.z),
            (Vr::TrackedUx, tracked.x),
            (Vr::TrackedUy, tracked.y),
            (Vr::TrackedUz, tracked.z),
            (Vr::AppliedFx, applied.x),
            (Vr::AppliedFy, applied.y),
            (Vr::AppliedFz, applied.z),
            (Vr::Dt, dt),
        ] {
            values.set_f64(vr, x);
        }
        values.set_int(Vr::Particles, n as i64);
        values.set_int(Vr::Pruned, pruned as i64);
        values.set_int(Vr::Asleep, asleep as i64);
        values.set_int(Vr::Detached, detached as i64);
        values.set_int(Vr::DemSteps, i64::try_from(dem_steps).unwrap_or(i64::MAX));
        values.set_int(Vr::SkippedSteps, i64::try_from(skipped).unwrap_or(i64::MAX));
        for (vr, x) in stage_times {
            values.set_f64(vr, x);
        }
        Ok(())
    }
}

fn config_from(values: &Values) -> Result<Config, ModelError> {
    let spec = SpecimenSpec {
        kind: match values.int(Vr::SpecimenKind) {
            0 => Kind::Lattice,
            2 => Kind::Seed002,
            3 => Kind::Seed001,
            _ => Kind::WearingLayer,
        },
        length: values.f64(Vr::Length),
        width: values.f64(Vr::Width),
        thickness: values.f64(Vr::Thickness),
        r_min: values.f64(Vr::RMin),
        r_max: values.f64(Vr::RMax),
        density: values.f64(Vr::Density),
        seed: values.int(Vr::Seed) as u64,
        packing: match values.int(Vr::AggregatePacking) {
            0 => Packing::Random,
            1 => Packing::Settled,
            other => {
                return Err(ModelError::error(format!(
                    "parameter 'aggregate_packing' = {other}: must be 0 (random) or 1 (settled)"
                )));
            }
        },
        aggregate_model: {
            let code = values.int(Vr::AggregateModel);
            AggregateModel::from_code(code).ok_or_else(|| {
                ModelError::error(format!(
                    "parameter 'aggregate_model' = {code}: must be 0 (bonded clusters) or 1 (rigid clumps)"
                ))
            })?
        },
        layers: pavement::specimen::parse_layers(values.str(Vr::Layers))
            .map_err(|e| ModelError::error(format!("parameter 'layers': {e}")))?,
    };
    spec.validate()
        .map_err(|e| ModelError::error(e.to_string()))?;
    let (nx, ny) = (
        values.int(Vr::GridNx) as usize,
        values.int(Vr::GridNy) as usize,
    );
    let (dx, dy) = (values.f64(Vr::GridDx), values.f64(Vr::GridDy));
    let y = 0.5 * spec.width + values.f64(Vr::GridYOffset);
    if y - 0.5 * (ny as f64 - 1.0) * dy < -1e-12
        || y + 0.5 * (ny as f64 - 1.0) * dy > spec.width + 1e-12
    {
        return Err(ModelError::error(format!(
            "the contact grid ({ny} nodes at {dy} m across, centred at y = {y} m) does not fit on the specimen width {} m",
            spec.width
        )));
    }
    Ok(Config {
        burgers: [
            values.f64(Vr::Km),
            values.f64(Vr::Cm),
            values.f64(Vr::Kk),
            values.f64(Vr::Ck),
        ],
        nu: values.f64(Vr::Nu),
        dt_safety: values.f64(Vr::DtSafety),
        threads: values.int(Vr::Threads) as usize,
        gravity: values.bool(Vr::Gravity),
        local_damping: values.f64(Vr::LocalDamping),
        friction: values.f64(Vr::Friction),
        sleep: values
            .bool(Vr::Sleep)
            .then(|| (values.f64(Vr::SleepSpeed), values.f64(Vr::SleepAccel))),
        cohesion: values.bool(Vr::Cohesion).then(|| {
            (
                values.f64(Vr::BondGap),
                values.f64(Vr::BondTension),
                values.f64(Vr::BondShear),
                values.bool(Vr::BondBottom),
                values.int(Vr::MinBonds).max(0) as u32,
            )
        }),
        grid: (nx, ny, dx, dy, y),
        specimen_x0: values.f64(Vr::SpecimenX0),
        cache_dir: values.str(Vr::SpecimenCache).to_string(),
        idle_skip: values.bool(Vr::IdleSkip),
        aggregate_ratio: values.f64(Vr::AggregateRatio),
        settle_time: values.f64(Vr::SettleTime),
        spec,
    })
}

impl FmuModel for PavementFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "fmu_pavement_dem",
        model_identifier: "fmu_pavement_dem",
        instantiation_token: "{9a4f2d61-0c3b-4e8a-b7d5-pave00000001}",
        description: "DEM asphalt layer (Burgers contacts of seed 000 Table 1 that hold tension on the mastic bonds made at creation) in a walled mould, loaded by the tire's contact-force field; returns the surface displacement and the bottom boundary force.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: (0.0, 0.01, 1e-4),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn initialize(values: &mut Values, start_time: f64, log: &dyn Log) -> Result<Self, ModelError> {
        let vtk = match values.str(Vr::VtkDir) {
            "" => None,
            dir => Some((
                pavement::vtk::VtkSeries::new(std::path::Path::new(dir))
                    .map_err(ModelError::error)?,
                start_time,
                values.f64(Vr::VtkInterval),
            )),
        };
        let file = if values.int(Vr::LoadMode) == 4 {
            let path = values.str(Vr::LoadFile);
            if path.is_empty() {
                return Err(ModelError::error(
                    "load_mode 4 needs a force-field file in load_file".to_string(),
                ));
            }
            let f = pavement::loads::FieldFile::read(std::path::Path::new(path))
                .map_err(ModelError::error)?;
            let (nx, ny) = (
                values.int(Vr::GridNx) as usize,
                values.int(Vr::GridNy) as usize,
            );
            if (f.nx, f.ny) != (nx, ny) {
                return Err(ModelError::error(format!(
                    "force-field file {path}: its grid is {} x {} nodes, the FMU's grid_nx x grid_ny is {nx} x {ny}",
                    f.nx, f.ny
                )));
            }
            Some(f)
        } else {
            None
        };
        let mut m = PavementFmu {
            model: fmi_export::Live::new(config_from(values)?),
            field: Default::default(),
            vtk,
            file,
            probes: None,
            lazy_version: None,
        };
        for n in m.live()?.take_notes() {
            if n.warning {
                log.warning(&n.text);
            } else {
                log.info(&n.text);
            }
        }
        let x = m.load(values, start_time);
        let field = std::mem::take(&mut m.field);
        m.live()?.set_field(x, &field[0], &field[1], &field[2]);
        m.field = field;
        m.write_frame(start_time)?;
        m.write_outputs(values)?;
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        _log: &dyn Log,
    ) -> Result<(), ModelError> {
        let x = self.load(values, time);
        let field = std::mem::take(&mut self.field);
        let result = self.live().and_then(|pave| {
            pave.set_field(x, &field[0], &field[1], &field[2]);
            // A skipped interval (unloaded specimen at rest) cannot fail: no snapshot.
            let before = (!pave.will_skip()).then(|| pave.save());
            pave.advance(step).map_err(|e| {
                // Leave the state at the start of the step so a smaller retry is legal.
                if let Some(before) = &before {
                    pave.restore(before);
                }
                ModelError::discard(e.to_string())
            })
        });
        self.field = field;
        result?;
        self.write_frame(time + step)?;
        self.write_outputs(values)
    }

    fn refresh_lazy(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let version = self.live()?.version();
        if self.lazy_version == Some(version) {
            return Ok(());
        }
        self.refresh_stats(values)?;
        self.lazy_version = Some(version);
        Ok(())
    }
}

impl PavementFmu {
    /// All lazy outputs from the current state.
    fn refresh_stats(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let pave = self.live()?;
        let (c, layers) = pave.all_contact_stats(LAYERS);
        values.set_int(Vr::Bonds, pave.bonds() as i64);
        let motion = pave.motion_stats(LAYERS);
        let top = motion[0];
        let phase = |a: usize, b: usize| c.by_phase[a][b];
        for (vr, n) in [
            (Vr::Contacts, c.all.count),
            (Vr::MasticMasticContacts, phase(0, 0).count),
            (Vr::MasticCoarseContacts, phase(0, 1).count),
            (Vr::CoarseCoarseContacts, phase(1, 1).count),
        ] {
            values.set_int(vr, n as i64);
        }
        for (vr, x) in [
            (Vr::MeanNormalForce, c.all.mean()),
            (Vr::MaxNormalForce, c.all.max),
            (Vr::StrongContactShare, c.strong_share),
            (Vr::StrongForceShare, c.strong_force_share),
            (Vr::MasticMasticMean, phase(0, 0).mean()),
            (Vr::MasticCoarseMean, phase(0, 1).mean()),
            (Vr::CoarseCoarseMean, phase(1, 1).mean()),
            (Vr::TopVRmsX, top.v_rms[0]),
            (Vr::TopVRmsY, top.v_rms[1]),
            (Vr::TopVRmsZ, top.v_rms[2]),
            (Vr::TopVMax, top.v_max),
            (Vr::TopWRmsX, top.w_rms[0]),
            (Vr::TopWRmsY, top.w_rms[1]),
            (Vr::TopWRmsZ, top.w_rms[2]),
        ] {
            values.set_f64(vr, x);
        }
        for (h, n) in values
            .f64s_mut(Vr::NormalForceHistogram)
            .iter_mut()
            .zip(c.histogram)
        {
            *h = n as f64;
        }
        self.refresh_layers(values, &layers, &motion)
    }

    /// The per-layer outputs: motion statistics, the observation particles, contact
    /// statistics by phase pair and histograms (seed 001 Figs. 13–18, seed 002 Table 4
    /// and Figs. 5–7).
    fn refresh_layers(
        &mut self,
        values: &mut Values,
        layers: &[pavement::stats::LayerContactStats],
        motion: &[pavement::stats::MotionStats],
    ) -> Result<(), ModelError> {
        let config = self.model.config();
        let (fx, fy) = (
            values.f64(Vr::ProbeXFraction) * config.spec.length,
            values.f64(Vr::ProbeYFraction) * config.spec.width,
        );
        let cached = self.probes.take();
        let pave = self.live()?;
        let probes = cached.unwrap_or_else(|| pave.probes(fx, fy, LAYERS));
        let probe_motion: Vec<_> = probes
            .iter()
            .map(|g| g.map(|g| pave.particle_motion(g)))
            .collect();
        self.probes = Some(probes);
        let fill = |values: &mut Values, vr: Vr, f: &dyn Fn(usize) -> f64| {
            for (k, x) in values.f64s_mut(vr).iter_mut().enumerate() {
                *x = f(k);
            }
        };
        for (k, vr) in [Vr::LayerVRmsX, Vr::LayerVRmsY, Vr::LayerVRmsZ]
            .into_iter()
            .enumerate()
        {
            fill(values, vr, &|l| motion[l].v_rms[k]);
        }
        for (k, vr) in [Vr::LayerWRmsX, Vr::LayerWRmsY, Vr::LayerWRmsZ]
            .into_iter()
            .enumerate()
        {
            fill(values, vr, &|l| motion[l].w_rms[k]);
        }
        fill(values, Vr::LayerVMax, &|l| motion[l].v_max);
        let probe = |l: usize, rotation: bool, k: usize| {
            probe_motion[l].map_or(0.0, |(v, w)| if rotation { w[k] } else { v[k] })
        };
        for (k, vr) in [Vr::ProbeVx, Vr::ProbeVy, Vr::ProbeVz]
            .into_iter()
            .enumerate()
        {
            fill(values, vr, &|l| probe(l, false, k));
        }
        for (k, vr) in [Vr::ProbeWx, Vr::ProbeWy, Vr::ProbeWz]
            .into_iter()
            .enumerate()
        {
            fill(values, vr, &|l| probe(l, true, k));
        }
        // per layer and phase pair, index layer · pairs + pair
        let pairs = pavement::stats::PHASE_PAIRS.len();
        type PairStat = fn(&pavement::stats::LayerContactStats, usize) -> f64;
        let pair_stats: [(Vr, PairStat); 5] = [
            (Vr::PairContacts, |s, q| s.normal[q].count as f64),
            (Vr::PairFnSum, |s, q| s.normal[q].sum),
            (Vr::PairFnMax, |s, q| s.normal[q].max),
            (Vr::PairFtSum, |s, q| s.tangential[q].sum),
            (Vr::PairFtMax, |s, q| s.tangential[q].max),
        ];
        for (vr, stat) in pair_stats {
            fill(values, vr, &|i| stat(&layers[i / pairs], i % pairs));
        }
        fill(values, Vr::LayerInternalBonds, &|l| {
            layers[l].internal.count as f64
        });
        fill(values, Vr::LayerInternalFnSum, &|l| layers[l].internal.sum);
        fill(values, Vr::LayerInternalFnMax, &|l| layers[l].internal.max);
        fill(values, Vr::LayerInternalFtSum, &|l| {
            layers[l].internal_tangential.sum
        });
        fill(values, Vr::LayerInternalFtMax, &|l| {
            layers[l].internal_tangential.max
        });
        let decades = pavement::stats::HISTOGRAM_DECADES;
        fill(values, Vr::LayerFnHistogram, &|i| {
            layers[i / decades].normal_histogram[i % decades] as f64
        });
        fill(values, Vr::LayerFtHistogram, &|i| {
            layers[i / decades].tangential_histogram[i % decades] as f64
        });
        Ok(())
    }
}

fmi_export::export_fmu!(PavementFmu);
