//! `fmu_quartercar`: the 2-DOF quarter car of seed 001 as an FMI 3.0 / 2.0
//! co-simulation FMU. The physics is in the `quartercar` crate; this crate is the
//! variable table and the glue to the shared export layer.
//!
//! Tire modes (`tire_mode`): 0 = internal point-contact tire (kt, ct) on the built-in
//! road; 1 = external tire: the hub force `hub_force_z` (from `fmu_tire`) drives the
//! wheel; 2 = road height and rate given as inputs. Roads (`road_class`): 0 = flat,
//! 1…8 = ISO 8608 classes A…H.

use fmi_export::{FmuModel, Log, ModelError, ModelInfo, Values, Variable};
use quartercar::analysis::undamped_eigenfrequencies;
use quartercar::{Params, QuarterCar, RoadSpec, TireMode};
use serde::{Deserialize, Serialize};

/// Value references of `fmu_quartercar`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vr {
    Time = 0,
    M1 = 1,
    M2 = 2,
    Ks = 3,
    Cs = 4,
    Kt = 5,
    Ct = 6,
    G = 7,
    Speed = 8,
    X0 = 9,
    TireMode = 10,
    RoadClass = 11,
    RoadSeed = 12,
    RoadNMin = 13,
    RoadNMax = 14,
    RoadHarmonics = 15,
    RoadDx = 16,
    HubHeightStatic = 17,
    PreviewPoints = 18,
    PreviewDx = 19,
    StaticTireDeflection = 20,
    StaticSuspensionDeflection = 21,
    BodyFrequency = 22,
    WheelHopFrequency = 23,
    HubForceZ = 30,
    RoadHeightIn = 31,
    RoadRateIn = 32,
    Z1 = 40,
    Z2 = 41,
    Z1Dot = 42,
    Z2Dot = 43,
    Z1Ddot = 44,
    Z2Ddot = 45,
    Fd = 46,
    F = 47,
    Q = 48,
    QDot = 49,
    X = 50,
    HubZ = 51,
    HubVz = 52,
    RoadAhead = 53,
}

impl From<Vr> for u32 {
    fn from(v: Vr) -> u32 {
        v as u32
    }
}

const fn calc(vr: Vr, name: &'static str, description: &'static str) -> Variable {
    let mut v = Variable::output(vr as u32, name, description);
    v.causality = fmi_export::Causality::CalculatedParameter;
    v.variability = fmi_export::Variability::Fixed;
    v
}

/// Static load of the default corner, (40.5 + 345) · 9.81 N: start of `hub_force_z`.
const DEFAULT_STATIC_LOAD: f64 = (40.5 + 345.0) * 9.81;

/// The variable table (one declaration: model descriptions, dispatch and docs).
pub const VARIABLES: &[Variable] = &[
    Variable::time(Vr::Time as u32),
    Variable::parameter(Vr::M1 as u32, "m1", 40.5, "Unsprung (wheel) mass, seed 001 Table 1").unit("kg").range(1e-3, 1e4),
    Variable::parameter(Vr::M2 as u32, "m2", 345.0, "Sprung mass per corner (Table 1's 1380 kg is the whole vehicle)").unit("kg").range(1e-3, 1e5),
    Variable::parameter(Vr::Ks as u32, "ks", 17_000.0, "Suspension stiffness").unit("N/m").range(1e-3, 1e8),
    Variable::parameter(Vr::Cs as u32, "cs", 1_500.0, "Suspension damping").unit("N.s/m").range(0.0, 1e7),
    Variable::parameter(Vr::Kt as u32, "kt", 192_000.0, "Tire vertical stiffness (point-contact tire)").unit("N/m").range(1e-3, 1e9),
    Variable::parameter(Vr::Ct as u32, "ct", 850.0, "Tire vertical damping (point-contact tire)").unit("N.s/m").range(0.0, 1e7),
    Variable::parameter(Vr::G as u32, "g", 9.81, "Gravitational acceleration").unit("m/s2").range(0.0, 100.0),
    Variable::parameter(Vr::Speed as u32, "v", 20.0, "Vehicle speed").unit("m/s").range(0.0, 100.0),
    Variable::parameter(Vr::X0 as u32, "x0", 0.0, "Start position along the road").unit("m").range(-1e7, 1e7),
    Variable::int_parameter(Vr::TireMode as u32, "tire_mode", 0, "0 = internal point-contact tire, 1 = external hub force input, 2 = road height/rate inputs").range(0.0, 2.0),
    Variable::int_parameter(Vr::RoadClass as u32, "road_class", 2, "0 = flat road, 1..8 = ISO 8608 class A..H (class mean Gd(0.1/m) = 16e-6 * 4^(class-1) m3)").range(0.0, 8.0),
    Variable::int_parameter(Vr::RoadSeed as u32, "road_seed", 1, "Seed of the random road phases").range(0.0, 2147483647.0),
    Variable::parameter(Vr::RoadNMin as u32, "road_n_min", 0.011, "Lowest spatial frequency of the road").unit("1/m").range(1e-6, 100.0),
    Variable::parameter(Vr::RoadNMax as u32, "road_n_max", 2.83, "Highest spatial frequency of the road").unit("1/m").range(1e-6, 100.0),
    Variable::int_parameter(Vr::RoadHarmonics as u32, "road_harmonics", 1000, "Number of road harmonics").range(1.0, 100000.0),
    Variable::parameter(Vr::RoadDx as u32, "road_dx", 0.01, "Road sampling distance (linear between samples)").unit("m").range(1e-5, 10.0),
    Variable::parameter(Vr::HubHeightStatic as u32, "hub_height_static", 0.3, "Hub height above the road at static equilibrium (tire loaded radius)").unit("m").range(0.0, 10.0),
    Variable::structural(Vr::PreviewPoints as u32, "n_road_ahead", 3000, "Number of points of the road_ahead profile"),
    Variable::parameter(Vr::PreviewDx as u32, "road_ahead_dx", 0.001, "Spacing of the road_ahead profile points").unit("m").range(1e-6, 1.0),
    calc(Vr::StaticTireDeflection, "static_tire_deflection", "Static tire deflection (m1 + m2) g / kt").unit("m"),
    calc(Vr::StaticSuspensionDeflection, "static_suspension_deflection", "Static suspension deflection m2 g / ks").unit("m"),
    calc(Vr::BodyFrequency, "f_body", "Undamped body-mode eigenfrequency").unit("Hz"),
    calc(Vr::WheelHopFrequency, "f_wheel_hop", "Undamped wheel-hop eigenfrequency").unit("Hz"),
    Variable::input(Vr::HubForceZ as u32, "hub_force_z", DEFAULT_STATIC_LOAD, "Total vertical force of the tire on the hub, upward (tire_mode = 1)").unit("N").range(-1e7, 1e7),
    Variable::input(Vr::RoadHeightIn as u32, "road_height_in", 0.0, "Road height under the wheel (tire_mode = 2)").unit("m").range(-10.0, 10.0),
    Variable::input(Vr::RoadRateIn as u32, "road_rate_in", 0.0, "Road height rate under the wheel (tire_mode = 2)").unit("m/s").range(-1e3, 1e3),
    Variable::output(Vr::Z1 as u32, "z1", "Wheel displacement from static equilibrium, up").unit("m"),
    Variable::output(Vr::Z2 as u32, "z2", "Body displacement from static equilibrium, up").unit("m"),
    Variable::output(Vr::Z1Dot as u32, "z1_dot", "Wheel velocity").unit("m/s"),
    Variable::output(Vr::Z2Dot as u32, "z2_dot", "Body velocity").unit("m/s"),
    Variable::output(Vr::Z1Ddot as u32, "z1_ddot", "Wheel acceleration").unit("m/s2"),
    Variable::output(Vr::Z2Ddot as u32, "z2_ddot", "Body acceleration").unit("m/s2"),
    Variable::output(Vr::Fd as u32, "Fd", "Dynamic tire load (seed 001 eq. 2), compression positive").unit("N"),
    Variable::output(Vr::F as u32, "F", "Total tire load on the road F = M g + Fd (seed 001 eq. 3)").unit("N"),
    Variable::output(Vr::Q as u32, "q", "Road height under the wheel").unit("m"),
    Variable::output(Vr::QDot as u32, "q_dot", "Road height rate under the wheel").unit("m/s"),
    Variable::output(Vr::X as u32, "x", "Travelled distance (wheel position along the road)").unit("m"),
    Variable::output(Vr::HubZ as u32, "hub_z", "Hub height above the road reference, hub_height_static + z1").unit("m"),
    Variable::output(Vr::HubVz as u32, "hub_vz", "Hub vertical velocity").unit("m/s"),
    Variable::output(Vr::RoadAhead as u32, "road_ahead", "Road heights at x + (k - (n-1)/2) road_ahead_dx, k = 0..n-1 (computed only when read)")
        .unit("m")
        .array_sized_by(Vr::PreviewPoints as u32)
        .lazy(),
];

/// The FMU model: the kernel plus what the glue needs between steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuarterCarFmu {
    car: QuarterCar,
    hub_height_static: f64,
    road_ahead_dx: f64,
    warned_lift_off: bool,
}

fn param_error(e: quartercar::ParamsError) -> ModelError {
    ModelError::error(e.to_string())
}

impl QuarterCarFmu {
    fn from_values(values: &Values) -> Result<Self, ModelError> {
        let params = Params {
            m1: values.f64(Vr::M1),
            m2: values.f64(Vr::M2),
            ks: values.f64(Vr::Ks),
            cs: values.f64(Vr::Cs),
            kt: values.f64(Vr::Kt),
            ct: values.f64(Vr::Ct),
            g: values.f64(Vr::G),
        };
        let mode = match values.int(Vr::TireMode) {
            0 => TireMode::Internal,
            1 => TireMode::External,
            2 => TireMode::RoadInput,
            m => {
                return Err(ModelError::error(format!(
                    "tire_mode = {m}: expected 0, 1 or 2"
                )));
            }
        };
        let class = values.int(Vr::RoadClass);
        let spec = match class {
            0 => RoadSpec::Flat,
            1..=8 => RoadSpec::Iso8608 {
                class: (class - 1) as usize,
                seed: values.int(Vr::RoadSeed) as u64,
                n_min: values.f64(Vr::RoadNMin),
                n_max: values.f64(Vr::RoadNMax),
                harmonics: values.int(Vr::RoadHarmonics) as usize,
                dx: values.f64(Vr::RoadDx),
            },
            c => {
                return Err(ModelError::error(format!(
                    "road_class = {c}: expected 0 (flat) or 1..8 (A..H)"
                )));
            }
        };
        let car = QuarterCar::new(
            params,
            mode,
            values.f64(Vr::Speed),
            values.f64(Vr::X0),
            spec,
        )
        .map_err(param_error)?;
        Ok(QuarterCarFmu {
            car,
            hub_height_static: values.f64(Vr::HubHeightStatic),
            road_ahead_dx: values.f64(Vr::PreviewDx),
            warned_lift_off: false,
        })
    }

    fn read_inputs(&mut self, values: &Values) {
        match self.car.mode() {
            TireMode::External => self.car.set_hub_force(values.f64(Vr::HubForceZ)),
            TireMode::RoadInput => self
                .car
                .set_road_input(values.f64(Vr::RoadHeightIn), values.f64(Vr::RoadRateIn)),
            TireMode::Internal => {}
        }
    }

    fn write_outputs(&mut self, values: &mut Values, log: &dyn Log) {
        let o = self.car.outputs();
        for (vr, x) in [
            (Vr::Z1, o.z1),
            (Vr::Z2, o.z2),
            (Vr::Z1Dot, o.z1_dot),
            (Vr::Z2Dot, o.z2_dot),
            (Vr::Z1Ddot, o.z1_ddot),
            (Vr::Z2Ddot, o.z2_ddot),
            (Vr::Fd, o.fd),
            (Vr::F, o.f),
            (Vr::Q, o.q),
            (Vr::QDot, o.q_dot),
            (Vr::X, o.x),
            (Vr::HubZ, self.hub_height_static + o.z1),
            (Vr::HubVz, o.z1_dot),
        ] {
            values.set_f64(vr, x);
        }
        if o.f < 0.0 && !self.warned_lift_off && self.car.mode() != TireMode::External {
            self.warned_lift_off = true;
            log.warning(&format!(
                "tire load F = {:.1} N < 0 at x = {:.3} m: the point-contact tire would lift off; lift-off is not modelled (the spring pulls)",
                o.f, o.x
            ));
        }
    }
}

impl FmuModel for QuarterCarFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "fmu_quartercar",
        model_identifier: "fmu_quartercar",
        instantiation_token: "{6f1d3c2a-9b7e-4e51-a0c4-qc0000000003}",
        description: "2-DOF quarter car (seed 001 eqs. 1-3) on an ISO 8608 road, integrated exactly per step; internal point-contact tire or external hub force.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: (0.0, 10.0, 1e-3),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn initialize(values: &mut Values, start_time: f64, log: &dyn Log) -> Result<Self, ModelError> {
        let mut m = Self::from_values(values)?;
        m.car.set_time(start_time);
        m.read_inputs(values);
        let (tire, susp) = m.car.static_deflections();
        let (fb, fw) = undamped_eigenfrequencies(m.car.params());
        values.set_f64(Vr::StaticTireDeflection, tire);
        values.set_f64(Vr::StaticSuspensionDeflection, susp);
        values.set_f64(Vr::BodyFrequency, fb);
        values.set_f64(Vr::WheelHopFrequency, fw);
        m.write_outputs(values, log);
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        log: &dyn Log,
    ) -> Result<(), ModelError> {
        self.read_inputs(values);
        let before = (self.car.state(), self.car.time());
        self.car.set_time(time);
        self.car.step(step);
        if !self.car.is_finite() {
            self.car.set_state(before.0);
            self.car.set_time(before.1);
            return Err(ModelError::discard(format!(
                "state became non-finite in the step from t = {time} s over {step} s (inputs: hub_force_z = {}, road_height_in = {})",
                values.f64(Vr::HubForceZ),
                values.f64(Vr::RoadHeightIn)
            )));
        }
        self.write_outputs(values, log);
        Ok(())
    }

    /// Direct feedthrough: with an external tire the load F, Fd and the wheel
    /// acceleration follow the hub force at once; with road inputs, Fd and q do.
    fn refresh_outputs(&mut self, values: &mut Values) -> Result<(), ModelError> {
        struct Quiet;
        impl Log for Quiet {
            fn info(&self, _: &str) {}
            fn warning(&self, _: &str) {}
        }
        self.read_inputs(values);
        self.write_outputs(values, &Quiet);
        Ok(())
    }

    fn refresh_lazy(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let x = self.car.outputs().x;
        let dx = self.road_ahead_dx;
        let ahead = values.f64s_mut(Vr::RoadAhead);
        let centre = (ahead.len() as f64 - 1.0) / 2.0;
        for (k, q) in ahead.iter_mut().enumerate() {
            *q = self.car.road_height(x + (k as f64 - centre) * dx);
        }
        Ok(())
    }
}

fmi_export::export_fmu!(QuarterCarFmu);
