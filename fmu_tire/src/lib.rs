//! `fmu_tire`: the FEM tire of `tire_fem` as an FMI 3.0 / 2.0 co-simulation FMU.
//!
//! Inputs: hub height and vertical velocity (from `fmu_quartercar`), speed, slip or
//! drive torque, road height, and the pavement surface displacement on the contact
//! grid. Outputs: the contact-force field on the pavement (Fx, Fy, Fz per grid node,
//! grid_ny × grid_nx, x fastest), hub forces and moment, patch size and pressures,
//! wheel position x_w. Parameter names are the field names of `tire_fem::Params`;
//! a test checks that the table and `Params::default()` agree field by field.
//!
//! ParaView output: String parameter `vtk_dir` (empty = off, the default) and
//! `vtk_interval` [s] (default 1e-3). The folder is created at initialization (an error
//! there names it); a frame (`tread_k.vtk`, `belt_k.vtk`, `field_k.vtk` + `tread.pvd`,
//! `belt.pvd`, `field.pvd`, see `tire_fem::vtk`) is written at initialization and at the
//! first `doStep` end at or after each start + k·interval; a write error is an FMU
//! `Error` naming the file. A restored earlier state drops the frames after it.

use fmi_export::{FmuModel, Log, ModelError, ModelInfo, Values, VarType, Variable};
use serde::{Deserialize, Serialize};
use tire_fem::{DriveMode, Inputs, Params, State, Tire};

/// First value reference of the parameters (in table order).
const P: u32 = 1;

/// Value references of the structural grid parameters.
pub const VR_GRID_NX: u32 = 60;
/// See [`VR_GRID_NX`].
pub const VR_GRID_NY: u32 = 61;

/// Value references of inputs and outputs.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vr {
    Time = 0,
    DriveMode = 70,
    SurfaceCoupled = 71,
    VtkDir = 72,
    VtkInterval = 73,
    HubZ = 100,
    HubVz = 101,
    Speed = 102,
    Slip = 103,
    DriveTorque = 104,
    RoadHeight = 105,
    SurfaceUz = 106,
    Fx = 200,
    Fy = 201,
    Fz = 202,
    HubFx = 210,
    HubFy = 211,
    HubFz = 212,
    HubMy = 213,
    RollingResistanceMoment = 214,
    PatchLength = 215,
    PatchWidth = 216,
    PeakPressure = 217,
    MeanPressure = 218,
    Xw = 219,
    Omega = 220,
    SlipOut = 221,
    ContactFx = 222,
    ContactFy = 223,
    ContactFz = 224,
    ContactPoints = 225,
    ContactWindow = 226,
}

impl From<Vr> for u32 {
    fn from(v: Vr) -> u32 {
        v as u32
    }
}

const fn real(
    k: u32,
    name: &'static str,
    start: f64,
    unit: &'static str,
    min: f64,
    max: f64,
    d: &'static str,
) -> Variable {
    Variable::parameter(P + k, name, start, d)
        .unit(unit)
        .range(min, max)
}

const fn int(
    k: u32,
    name: &'static str,
    start: i64,
    min: f64,
    max: f64,
    d: &'static str,
) -> Variable {
    Variable::int_parameter(P + k, name, start, d).range(min, max)
}

/// Number of `tire_fem::Params` fields exposed as parameters (value references 1..).
pub const N_PARAMS: usize = 46;

/// The variable table.
pub const VARIABLES: &[Variable] = &[
    Variable::time(Vr::Time as u32),
    real(
        0,
        "radius",
        0.311,
        "m",
        0.1,
        1.5,
        "Unloaded outer radius at the tread centre R0 (185/65R15)",
    ),
    real(1, "width", 0.185, "m", 0.05, 0.6, "Section width"),
    real(
        2,
        "tread_width",
        0.145,
        "m",
        0.02,
        0.6,
        "Belt / tread width (the meshed width)",
    ),
    real(
        3,
        "rim_radius",
        0.1905,
        "m",
        0.01,
        1.5,
        "Rim radius (15 in rim)",
    ),
    real(
        4,
        "tread_depth",
        0.009,
        "m",
        0.001,
        0.05,
        "Tread rubber depth between belt and road",
    ),
    real(
        5,
        "crown_radius",
        0.6,
        "m",
        0.05,
        1e6,
        "Lateral crown radius of the tread surface",
    ),
    real(6, "pressure", 2.2e5, "Pa", 1.0, 1e6, "Inflation pressure"),
    real(
        7,
        "belt_membrane_circ",
        4e6,
        "N/m",
        1e-6,
        1e10,
        "Circumferential membrane stiffness of the belt E_theta h",
    ),
    real(
        8,
        "belt_membrane_lat",
        1e5,
        "N/m",
        1e-6,
        1e10,
        "Lateral membrane stiffness E_y h",
    ),
    real(
        9,
        "belt_shear",
        3e5,
        "N/m",
        1e-6,
        1e10,
        "In-plane shear stiffness G h",
    ),
    real(
        10,
        "belt_bending_circ",
        8.0,
        "N.m",
        1e-9,
        1e6,
        "Circumferential bending stiffness per unit width",
    ),
    real(
        11,
        "belt_bending_lat",
        12.0,
        "N.m",
        1e-9,
        1e6,
        "Lateral bending stiffness per unit width",
    ),
    real(
        12,
        "belt_twist",
        6.0,
        "N.m",
        0.0,
        1e6,
        "Twisting stiffness per unit width",
    ),
    real(
        13,
        "belt_areal_mass",
        16.0,
        "kg/m2",
        1e-6,
        1e3,
        "Areal mass of belt + tread",
    ),
    real(
        14,
        "found_radial",
        0.0,
        "N/m2",
        0.0,
        1e9,
        "Radial foundation stiffness at zero pressure k_r0",
    ),
    real(
        15,
        "found_radial_pressure",
        1.2,
        "m",
        0.0,
        1e3,
        "Pressure coefficient of the radial foundation (k_r = k_r0 + lambda_r p)",
    ),
    real(
        16,
        "found_tangential",
        1.0e5,
        "N/m2",
        0.0,
        1e9,
        "Tangential foundation stiffness at zero pressure k_t0",
    ),
    real(
        17,
        "found_tangential_pressure",
        0.5,
        "m",
        0.0,
        1e3,
        "Pressure coefficient of the tangential foundation",
    ),
    real(
        18,
        "found_lateral",
        2.0e5,
        "N/m2",
        0.0,
        1e9,
        "Lateral foundation stiffness k_y",
    ),
    real(
        19,
        "found_lateral_coupling",
        1.0,
        "1",
        -2.0,
        2.0,
        "Sidewall bulging coupling nu_s of the lateral foundation (0 = off)",
    ),
    real(
        20,
        "damp_radial",
        150.0,
        "N.s/m2",
        0.0,
        1e6,
        "Radial foundation damping c_r",
    ),
    real(
        21,
        "damp_tangential",
        125.0,
        "N.s/m2",
        0.0,
        1e6,
        "Tangential foundation damping c_t",
    ),
    real(
        22,
        "damp_lateral",
        200.0,
        "N.s/m2",
        0.0,
        1e6,
        "Lateral foundation damping c_y",
    ),
    real(
        23,
        "tread_normal_stiffness",
        2.5e8,
        "N/m3",
        1e-6,
        1e12,
        "Tread normal stiffness per contact area",
    ),
    real(
        24,
        "tread_shear_stiffness",
        1.2e8,
        "N/m3",
        1e-6,
        1e12,
        "Tread shear stiffness per contact area",
    ),
    int(
        25,
        "ribs",
        5,
        1.0,
        20.0,
        "Number of ribs (longitudinal grooves between them)",
    ),
    real(
        26,
        "groove_width",
        0.010,
        "m",
        0.0,
        0.6,
        "Groove width between ribs",
    ),
    real(
        27,
        "mu",
        0.8,
        "1",
        0.0,
        3.0,
        "Coulomb friction coefficient tread-road",
    ),
    real(
        28,
        "rim_inertia",
        0.6,
        "kg.m2",
        1e-6,
        100.0,
        "Rotational inertia of rim + wheel about the axle (belt excluded)",
    ),
    real(
        29,
        "rolling_radius",
        0.0,
        "m",
        0.0,
        1.5,
        "Free-rolling radius for the slip definition (0 = automatic)",
    ),
    int(
        30,
        "n_circ",
        100,
        24.0,
        1000.0,
        "Belt nodes around the circumference",
    ),
    int(31, "n_lat", 7, 2.0, 41.0, "Belt nodes across the width"),
    int(
        32,
        "tread_sub",
        4,
        1.0,
        16.0,
        "Tread sample points per belt element along the circumference",
    ),
    int(
        33,
        "tread_cols_per_rib",
        2,
        1.0,
        8.0,
        "Tread columns per rib",
    ),
    real(
        34,
        "contact_window",
        0.45,
        "rad",
        0.05,
        std::f64::consts::FRAC_PI_2,
        "Floor of the contact-search window half-angle (the window is sized from the deflection and grown when needed)",
    ),
    Variable::structural(
        VR_GRID_NX,
        "grid_nx",
        81,
        "Contact-grid nodes along x (rolling direction)",
    ),
    Variable::structural(
        VR_GRID_NY,
        "grid_ny",
        41,
        "Contact-grid nodes along y (lateral)",
    ),
    real(
        35,
        "grid_dx",
        0.005,
        "m",
        1e-5,
        1.0,
        "Contact-grid spacing along x",
    ),
    real(
        36,
        "grid_dy",
        0.005,
        "m",
        1e-5,
        1.0,
        "Contact-grid spacing along y",
    ),
    real(
        37,
        "max_substep",
        1e-4,
        "s",
        1e-7,
        1e-2,
        "Largest internal time step",
    ),
    real(
        38,
        "newmark_dissipation",
        0.05,
        "1",
        0.0,
        0.5,
        "Newmark numerical dissipation a (gamma = 1/2 + a)",
    ),
    real(
        39,
        "tolerance",
        1e-8,
        "m",
        1e-14,
        1e-3,
        "Contact iteration tolerance",
    ),
    int(
        40,
        "max_iterations",
        40,
        1.0,
        10000.0,
        "Contact iterations per sub-step",
    ),
    real(
        41,
        "belt_translation_damping",
        7000.0,
        "N.s/m",
        0.0,
        1e5,
        "Damping of the belt's rigid translation relative to the hub (vertical/longitudinal)",
    ),
    real(
        42,
        "preroll_time",
        0.06,
        "s",
        0.0,
        1.0,
        "Pre-roll of the initialization at speed > 0 (hub held): steady rolling tread and spin at t = 0",
    ),
    real(
        43,
        "single_solve_tolerance",
        1e-7,
        "m",
        0.0,
        1e-3,
        "Accept a sub-step after one solve when the contact forces re-evaluated at its result move the belt by less than this (estimate of the next fixed-point update; 0 = always iterate to tolerance)",
    ),
    Variable::int_parameter(
        Vr::DriveMode as u32,
        "drive_mode",
        0,
        "0 = torque balance (free rolling at drive_torque = 0), 1 = prescribed slip",
    )
    .range(0.0, 1.0),
    Variable::bool_parameter(
        Vr::SurfaceCoupled as u32,
        "surface_coupled",
        false,
        "Use the surface_uz input (false: rigid road)",
    ),
    Variable::string_parameter(
        Vr::VtkDir as u32,
        "vtk_dir",
        "",
        "Folder for ParaView frames (legacy VTK + tread.pvd, belt.pvd, field.pvd): tread points with pressure, forces, stick/slip, rib; belt nodes with velocity; contact field (empty: none)",
    ),
    Variable::parameter(
        Vr::VtkInterval as u32,
        "vtk_interval",
        1e-3,
        "Time between ParaView frames (a frame at initialization, then at the first doStep end at or after each start + k*interval)",
    )
    .unit("s")
    .range(1e-7, 1e6),
    Variable::input(
        Vr::HubZ as u32,
        "hub_z",
        0.285,
        "Wheel-centre height above the pavement datum z = 0",
    )
    .unit("m")
    .range(0.0, 2.0),
    Variable::input(
        Vr::HubVz as u32,
        "hub_vz",
        0.0,
        "Wheel-centre vertical velocity",
    )
    .unit("m/s")
    .range(-100.0, 100.0),
    Variable::input(
        Vr::Speed as u32,
        "speed",
        0.0,
        "Forward speed of the wheel centre",
    )
    .unit("m/s")
    .range(0.0, 100.0),
    Variable::input(
        Vr::Slip as u32,
        "slip",
        0.0,
        "Longitudinal slip k (seed 000 eq. 1; -1 locks the wheel), drive_mode = 1",
    )
    .unit("1")
    .range(-1.0, 0.95),
    Variable::input(
        Vr::DriveTorque as u32,
        "drive_torque",
        0.0,
        "Drive (+) / brake (-) torque on the rim about +y, drive_mode = 0",
    )
    .unit("N.m")
    .range(-1e5, 1e5),
    Variable::input(
        Vr::RoadHeight as u32,
        "road_height",
        0.0,
        "Road base height q under the wheel",
    )
    .unit("m")
    .range(-10.0, 10.0),
    Variable::input(
        Vr::SurfaceUz as u32,
        "surface_uz",
        0.0,
        "Pavement surface displacement on the contact grid (rows y, columns x)",
    )
    .unit("m")
    .range(-1.0, 1.0)
    .array_grid(VR_GRID_NY, VR_GRID_NX),
    Variable::output(
        Vr::Fx as u32,
        "Fx",
        "Contact force on the pavement per grid node, x",
    )
    .unit("N")
    .array_grid(VR_GRID_NY, VR_GRID_NX),
    Variable::output(
        Vr::Fy as u32,
        "Fy",
        "Contact force on the pavement per grid node, y",
    )
    .unit("N")
    .array_grid(VR_GRID_NY, VR_GRID_NX),
    Variable::output(
        Vr::Fz as u32,
        "Fz",
        "Contact force on the pavement per grid node, z (negative: pressing down)",
    )
    .unit("N")
    .array_grid(VR_GRID_NY, VR_GRID_NX),
    Variable::output(
        Vr::HubFx as u32,
        "hub_fx",
        "Longitudinal force of the tire on the hub (< 0 braking)",
    )
    .unit("N"),
    Variable::output(
        Vr::HubFy as u32,
        "hub_fy",
        "Lateral force of the tire on the hub",
    )
    .unit("N"),
    Variable::output(
        Vr::HubFz as u32,
        "hub_fz",
        "Vertical force of the tire on the hub (> 0 carries the car)",
    )
    .unit("N"),
    Variable::output(
        Vr::HubMy as u32,
        "hub_my",
        "Torque of the tire on the rim about +y",
    )
    .unit("N.m"),
    Variable::output(
        Vr::RollingResistanceMoment as u32,
        "rolling_resistance_moment",
        "Sum (x_k - x_w) N_k of the contact pressure",
    )
    .unit("N.m"),
    Variable::output(
        Vr::PatchLength as u32,
        "patch_length",
        "Contact patch length",
    )
    .unit("m"),
    Variable::output(Vr::PatchWidth as u32, "patch_width", "Contact patch width").unit("m"),
    Variable::output(
        Vr::PeakPressure as u32,
        "peak_pressure",
        "Peak contact pressure",
    )
    .unit("Pa"),
    Variable::output(
        Vr::MeanPressure as u32,
        "mean_pressure",
        "Mean contact pressure over the loaded rib area",
    )
    .unit("Pa"),
    Variable::output(
        Vr::Xw as u32,
        "x_w",
        "Wheel-centre position along the pavement (grid centre)",
    )
    .unit("m"),
    Variable::output(Vr::Omega as u32, "omega", "Wheel angular velocity").unit("rad/s"),
    Variable::output(
        Vr::SlipOut as u32,
        "slip_out",
        "Realised longitudinal slip k",
    )
    .unit("1"),
    Variable::output(
        Vr::ContactFx as u32,
        "contact_fx",
        "Total tread force on the pavement, x",
    )
    .unit("N"),
    Variable::output(
        Vr::ContactFy as u32,
        "contact_fy",
        "Total tread force on the pavement, y",
    )
    .unit("N"),
    Variable::output(
        Vr::ContactFz as u32,
        "contact_fz",
        "Total tread force on the pavement, z",
    )
    .unit("N"),
    Variable::int_output(
        Vr::ContactPoints as u32,
        "contact_points",
        "Tread points in contact",
    ),
    Variable::output(
        Vr::ContactWindow as u32,
        "contact_window_used",
        "Half-angle of the contact-search window of the last step (sized from the deflection and road input, grown when contact reached its edge)",
    )
    .unit("rad"),
];

/// How the FE tire is built and its state moved (see [`fmi_export::Live`]).
#[derive(Debug)]
pub struct TireKernel;

impl fmi_export::Kernel for TireKernel {
    type Config = Params;
    type State = State;
    type Model = Tire;
    fn build(params: &Params) -> Result<Tire, ModelError> {
        Tire::new(params.clone()).map_err(kernel_error)
    }
    fn state(tire: &Tire) -> State {
        tire.state().clone()
    }
    fn restore(tire: &mut Tire, state: &State) -> Result<(), ModelError> {
        tire.set_state(state.clone()).map_err(kernel_error)
    }
}

/// The FMU model: a snapshot carries only the kernel's `State`, and restoring one puts
/// it into the live tire, so rollback never rebuilds the FE model or its factorization.
#[derive(Debug, Serialize, Deserialize)]
pub struct TireFmu {
    tire: fmi_export::Live<TireKernel>,
    /// ParaView output (not part of the FMU state: frames are files).
    #[serde(skip)]
    vtk: Option<Frames>,
}

/// The ParaView series and its schedule.
#[derive(Debug)]
struct Frames {
    series: tire_fem::VtkSeries,
    start: f64,
    interval: f64,
    next: f64,
}

fn vtk_error(e: tire_fem::TireError) -> ModelError {
    ModelError::error(format!("vtk_dir output: {e}"))
}

impl Frames {
    /// Writes a frame at communication time `now` if its time has come; `from` is the
    /// start of the step (earlier frames than `from` after a rollback are dropped).
    fn at(&mut self, from: f64, now: f64, tire: &Tire) -> Result<(), ModelError> {
        let eps = 1e-9 * self.interval;
        if self.series.last_time().is_some_and(|t| t > from + eps) {
            self.series.discard_after(from + eps).map_err(vtk_error)?;
            self.next = self
                .series
                .last_time()
                .map_or(self.start, |t| t + self.interval);
        }
        if now < self.next - eps {
            return Ok(());
        }
        while self.next <= now + eps {
            self.next += self.interval;
        }
        self.series.write(now, tire).map_err(vtk_error)
    }
}

// By hand: a derived `clone_from` would replace the live tire instead of restoring into it.
impl Clone for TireFmu {
    fn clone(&self) -> Self {
        TireFmu {
            tire: self.tire.clone(),
            vtk: None,
        }
    }
    fn clone_from(&mut self, source: &Self) {
        self.tire.clone_from(&source.tire);
    }
}

fn kernel_error(e: tire_fem::TireError) -> ModelError {
    if e.is_discard() {
        ModelError::discard(e.to_string())
    } else {
        ModelError::error(e.to_string())
    }
}

/// The parameters of the table as `tire_fem::Params`, through serde by field name.
pub fn params_from_values(values: &Values) -> Result<Params, ModelError> {
    // Kernel defaults first, so a kernel parameter the table does not (yet) expose
    // keeps its default; the table test below makes sure there is none.
    let mut map = match serde_json::to_value(Params::default()) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    };
    for v in VARIABLES.iter().filter(|v| {
        matches!(
            v.causality,
            fmi_export::Causality::Parameter | fmi_export::Causality::StructuralParameter
        ) && v.vr < Vr::DriveMode as u32
    }) {
        let value = match v.ty {
            VarType::Float64 => serde_json::Value::from(values.f64(v.vr)),
            VarType::Int32 | VarType::UInt64 => serde_json::Value::from(values.int(v.vr)),
            VarType::Boolean => serde_json::Value::from(values.bool(v.vr)),
            VarType::String => serde_json::Value::from(values.str(v.vr)),
        };
        map.insert(v.name.to_string(), value);
    }
    let params: Params = serde_json::from_value(serde_json::Value::Object(map))
        .map_err(|e| ModelError::error(format!("tire parameters: {e}")))?;
    params.validate().map_err(kernel_error)?;
    Ok(params)
}

impl TireFmu {
    fn write_outputs(tire: &Tire, values: &mut Values) {
        let o = tire.outputs();
        values.f64s_mut(Vr::Fx).copy_from_slice(&o.field.fx);
        values.f64s_mut(Vr::Fy).copy_from_slice(&o.field.fy);
        values.f64s_mut(Vr::Fz).copy_from_slice(&o.field.fz);
        for (vr, x) in [
            (Vr::HubFx, o.hub_fx),
            (Vr::HubFy, o.hub_fy),
            (Vr::HubFz, o.hub_fz),
            (Vr::HubMy, o.hub_my),
            (Vr::RollingResistanceMoment, o.rolling_resistance_moment),
            (Vr::PatchLength, o.patch_length),
            (Vr::PatchWidth, o.patch_width),
            (Vr::PeakPressure, o.peak_pressure),
            (Vr::MeanPressure, o.mean_pressure),
            (Vr::Xw, o.x_w),
            (Vr::Omega, o.omega),
            (Vr::SlipOut, o.slip),
            (Vr::ContactFx, o.contact_force[0]),
            (Vr::ContactFy, o.contact_force[1]),
            (Vr::ContactFz, o.contact_force[2]),
        ] {
            values.set_f64(vr, x);
        }
        values.set_int(Vr::ContactPoints, o.contact_points as i64);
        values.set_f64(Vr::ContactWindow, tire.contact_window());
    }
}

fn inputs(values: &Values) -> Inputs<'_> {
    Inputs {
        hub_z: values.f64(Vr::HubZ),
        hub_vz: values.f64(Vr::HubVz),
        speed: values.f64(Vr::Speed),
        drive_mode: if values.int(Vr::DriveMode) == 1 {
            DriveMode::Slip
        } else {
            DriveMode::Torque
        },
        slip: values.f64(Vr::Slip),
        drive_torque: values.f64(Vr::DriveTorque),
        road_height: values.f64(Vr::RoadHeight),
        surface_uz: values
            .bool(Vr::SurfaceCoupled)
            .then(|| values.f64s(Vr::SurfaceUz)),
    }
}

/// Forwards the kernel's log messages (contact-window growth) to the host as warnings.
fn forward_messages(tire: &mut Tire, log: &dyn Log) {
    for m in tire.take_messages() {
        log.warning(&m);
    }
}

impl FmuModel for TireFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "fmu_tire",
        model_identifier: "fmu_tire",
        instantiation_token: "{3b8e6c1e-5a0f-4c7e-9d2b-tire00000001}",
        description: "FEM tire (185/65R15 defaults): deformable belt on sidewall/air foundations with a brush tread on ribs, free rolling or braking; outputs the contact-force field on the pavement.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: (0.0, 0.1, 1e-4),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn initialize(values: &mut Values, start_time: f64, log: &dyn Log) -> Result<Self, ModelError> {
        let vtk = match values.str(Vr::VtkDir) {
            "" => None,
            dir => {
                let interval = values.f64(Vr::VtkInterval);
                if !(interval > 0.0 && interval.is_finite()) {
                    return Err(ModelError::error(format!(
                        "vtk_interval = {interval} s is invalid: expected > 0"
                    )));
                }
                Some(Frames {
                    series: tire_fem::VtkSeries::new(std::path::Path::new(dir))
                        .map_err(vtk_error)?,
                    start: start_time,
                    interval,
                    next: start_time,
                })
            }
        };
        let mut m = TireFmu {
            tire: fmi_export::Live::new(params_from_values(values)?),
            vtk,
        };
        let tire = m.tire.get()?;
        let r = tire.initialize(&inputs(values)).map(|_| ());
        forward_messages(tire, log);
        r.map_err(kernel_error)?;
        Self::write_outputs(tire, values);
        if let Some(f) = m.vtk.as_mut() {
            f.at(start_time, start_time, tire)?;
        }
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        log: &dyn Log,
    ) -> Result<(), ModelError> {
        let tire = self.tire.get()?;
        let r = simd::advance(tire, step, &inputs(values)).map(|_| ());
        forward_messages(tire, log);
        r.map_err(kernel_error)?;
        Self::write_outputs(tire, values);
        match self.vtk.as_mut() {
            Some(f) => f.at(time, time + step, tire),
            None => Ok(()),
        }
    }
}

fmi_export::export_fmu!(TireFmu);

/// Runtime dispatch of the tire step to the widest instruction set the CPU has.
///
/// The kernel (`tire_fem`, `#![forbid(unsafe_code)]`) offers [`Tire::advance`] for
/// the build target (x86-64 baseline: SSE2) and `Tire::advance_avx2`, the same code
/// compiled with AVX2 (no FMA, so the results are bitwise identical). Calling a
/// `#[target_feature]` function from code without that feature is `unsafe`; the
/// check that makes it sound is here, in the glue (the only place for `unsafe`).
pub mod simd {
    use tire_fem::{Inputs, Outputs, Result, Tire};

    /// Instruction set the step runs with.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Isa {
        /// The build target's baseline (x86-64: SSE2).
        Baseline,
        /// AVX2 (x86-64 CPUs that report it).
        Avx2,
    }

    /// The widest [`Isa`] this CPU runs (`Avx2` if `is_x86_feature_detected!("avx2")`).
    /// `TIRE_ISA=baseline` in the environment forces the baseline (for comparisons).
    pub fn detected() -> Isa {
        static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *ISA.get_or_init(|| {
            if std::env::var("TIRE_ISA").is_ok_and(|v| v == "baseline") {
                return Isa::Baseline;
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
            Isa::Baseline
        })
    }

    /// [`Tire::advance`] with the instruction set of [`detected`].
    pub fn advance<'t>(tire: &'t mut Tire, interval: f64, inp: &Inputs) -> Result<&'t Outputs> {
        advance_with(detected(), tire, interval, inp)
    }

    /// [`Tire::advance`] with `isa`, falling back to the baseline if this CPU lacks it.
    pub fn advance_with<'t>(
        isa: Isa,
        tire: &'t mut Tire,
        interval: f64,
        inp: &Inputs,
    ) -> Result<&'t Outputs> {
        #[cfg(target_arch = "x86_64")]
        if isa == Isa::Avx2 && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `advance_avx2` is safe code compiled with AVX2 enabled; its only
            // precondition is that the CPU supports AVX2, checked just above.
            return unsafe { tire.advance_avx2(interval, inp) };
        }
        let _ = isa;
        tire.advance(interval, inp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_defaults_equal_kernel_defaults_field_by_field() {
        let defaults = serde_json::to_value(Params::default()).unwrap();
        let fields = defaults.as_object().unwrap();
        let values = Values::new(VARIABLES);
        let from_table = serde_json::to_value(params_from_values(&values).unwrap()).unwrap();
        for (name, want) in fields {
            assert!(
                VARIABLES.iter().any(|v| v.name == name),
                "Params field '{name}' is not in the FMU table"
            );
            assert_eq!(from_table.get(name), Some(want), "parameter '{name}'");
        }
        assert_eq!(
            fields.len(),
            N_PARAMS,
            "every Params field is a parameter of the FMU"
        );
    }

    /// Bits of everything a step produces that the FMU outputs.
    fn fingerprint(acc: &mut u64, o: &tire_fem::Outputs) {
        let scalars = [
            o.hub_fx,
            o.hub_fy,
            o.hub_fz,
            o.hub_my,
            o.omega,
            o.peak_pressure,
        ];
        let field = o.field.fx.iter().chain(&o.field.fy).chain(&o.field.fz);
        for v in scalars.iter().chain(field) {
            *acc = (*acc ^ v.to_bits()).wrapping_mul(0x100000001b3);
        }
    }

    #[test]
    fn dispatched_step_is_bitwise_the_baseline_step() {
        // free rolling and a locked wheel at 30 m/s with a hub oscillation: the AVX2
        // build of the step (where the CPU has it) must give the same bits
        for (mode, k) in [(DriveMode::Torque, 0.0), (DriveMode::Slip, -1.0)] {
            let run = |isa: simd::Isa| {
                let p = Params::default();
                let z0 = p.radius - 0.0319;
                let mut tire = Tire::new(p).unwrap();
                let inp = |t: f64| Inputs {
                    hub_z: z0 + 5e-4 * (60.0 * t).sin(),
                    hub_vz: 0.03 * (60.0 * t).cos(),
                    speed: 30.0,
                    drive_mode: mode,
                    slip: k,
                    ..Inputs::default()
                };
                tire.initialize(&inp(0.0)).unwrap();
                let mut acc = 0xcbf29ce484222325u64;
                for s in 1..=60 {
                    let o =
                        simd::advance_with(isa, &mut tire, 1e-4, &inp(s as f64 * 1e-4)).unwrap();
                    fingerprint(&mut acc, o);
                }
                acc
            };
            let base = run(simd::Isa::Baseline);
            let wide = run(simd::Isa::Avx2);
            assert_eq!(
                base, wide,
                "{mode:?} k = {k}: AVX2 step differs from the baseline"
            );
        }
    }
}
