//! `tf_mass`: an oscillator mass as an FMI 3.0 / 2.0 co-simulation FMU, for the master's
//! tests (same variables and equations as the master's C fixture):
//!
//! `m x'' = -k x - kc (x - x_in) + F_in + Σ f_in[i]`, integrated exactly over a step
//! with the inputs held. Outputs: `x`, `v`, `Fc = kc (x - x_in)` (computed at the end of
//! the step with the held `x_in`), `field[3] = Fc · (0.2, 0.3, 0.5)`.
//!
//! Failure injection: `doStep` returns Error once `t + h > fail_time`, Discard when
//! `h > discard_h` (state unchanged).
#![deny(unsafe_code)]

use fmi_export::{FmuModel, Log, ModelError, ModelInfo, Values, Variable};
use serde::{Deserialize, Serialize};

/// Value references (the same numbers as the C fixture where they exist).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vr {
    /// Independent time.
    Time = 0,
    /// Mass.
    M = 1,
    /// Wall spring.
    K = 2,
    /// Coupling spring.
    Kc = 3,
    /// Initial displacement.
    X0 = 4,
    /// Initial velocity.
    V0 = 5,
    /// External force input.
    FIn = 6,
    /// Coupled position input.
    XIn = 7,
    /// Displacement.
    X = 8,
    /// Velocity.
    V = 9,
    /// Coupling force.
    Fc = 10,
    /// Error injection time.
    FailTime = 11,
    /// Discard threshold.
    DiscardH = 12,
    /// Force field output.
    Field = 14,
    /// Force field input.
    FIn3 = 17,
    Steps = 18,
}

impl From<Vr> for u32 {
    fn from(v: Vr) -> u32 {
        v as u32
    }
}

/// The variable table.
pub const VARIABLES: &[Variable] = &[
    Variable::time(Vr::Time as u32),
    Variable::parameter(Vr::M as u32, "m", 1.0, "Mass")
        .unit("kg")
        .range(1e-9, 1e9),
    Variable::parameter(Vr::K as u32, "k", 0.0, "Spring to the wall")
        .unit("N/m")
        .range(0.0, 1e12),
    Variable::parameter(Vr::Kc as u32, "kc", 0.0, "Coupling spring to x_in")
        .unit("N/m")
        .range(0.0, 1e12),
    Variable::parameter(Vr::X0 as u32, "x0", 0.0, "Initial displacement")
        .unit("m")
        .range(-1e6, 1e6),
    Variable::parameter(Vr::V0 as u32, "v0", 0.0, "Initial velocity")
        .unit("m/s")
        .range(-1e6, 1e6),
    Variable::parameter(
        Vr::FailTime as u32,
        "fail_time",
        1e300,
        "doStep returns Error once t + h exceeds this",
    )
    .unit("s"),
    Variable::parameter(
        Vr::DiscardH as u32,
        "discard_h",
        1e300,
        "doStep returns Discard for steps larger than this",
    )
    .unit("s"),
    Variable::input(Vr::FIn as u32, "F_in", 0.0, "External force").unit("N"),
    Variable::input(
        Vr::XIn as u32,
        "x_in",
        0.0,
        "Position the coupling spring is attached to",
    )
    .unit("m"),
    Variable::input(
        Vr::FIn3 as u32,
        "f_in",
        0.0,
        "Force field; its sum acts on the mass",
    )
    .unit("N")
    .array(3),
    Variable::output(Vr::X as u32, "x", "Displacement").unit("m"),
    Variable::output(Vr::V as u32, "v", "Velocity").unit("m/s"),
    Variable::output(Vr::Fc as u32, "Fc", "Coupling force kc (x - x_in)").unit("N"),
    Variable::output(Vr::Field as u32, "field", "Fc split as (0.2, 0.3, 0.5)")
        .unit("N")
        .array(3),
    Variable::int_output(Vr::Steps as u32, "steps", "doStep calls completed"),
];

/// The model state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mass {
    x: f64,
    v: f64,
    steps: i64,
}

fn write_outputs(m: &Mass, values: &mut Values) {
    let fc = values.f64(Vr::Kc) * (m.x - values.f64(Vr::XIn));
    values.set_f64(Vr::X, m.x);
    values.set_f64(Vr::V, m.v);
    values.set_f64(Vr::Fc, fc);
    values.set_int(Vr::Steps, m.steps);
    for (o, w) in values.f64s_mut(Vr::Field).iter_mut().zip([0.2, 0.3, 0.5]) {
        *o = fc * w;
    }
}

impl FmuModel for Mass {
    const INFO: ModelInfo = ModelInfo {
        model_name: "tf_mass",
        model_identifier: "tf_mass",
        instantiation_token: "{5f0c6a2e-7b1d-4c8e-9a3f-tf-mass-0001}",
        description: "Oscillator mass with failure injection (master test FMU)",
        version: "0.1.0",
        default_experiment: (0.0, 1.0, 1e-3),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn initialize(values: &mut Values, _start: f64, _log: &dyn Log) -> Result<Self, ModelError> {
        let m = Mass {
            x: values.f64(Vr::X0),
            v: values.f64(Vr::V0),
            steps: 0,
        };
        write_outputs(&m, values);
        Ok(m)
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        h: f64,
        _log: &dyn Log,
    ) -> Result<(), ModelError> {
        if time + h > values.f64(Vr::FailTime) + 1e-12 {
            return Err(ModelError::error(format!(
                "injected failure: fail_time reached at t = {time}"
            )));
        }
        if h > values.f64(Vr::DiscardH) {
            return Err(ModelError::discard(format!(
                "step {h} larger than discard_h, discarding"
            )));
        }
        let (m, k, kc) = (values.f64(Vr::M), values.f64(Vr::K), values.f64(Vr::Kc));
        let f: f64 = values.f64(Vr::FIn) + values.f64s(Vr::FIn3).iter().sum::<f64>();
        let a0 = (kc * values.f64(Vr::XIn) + f) / m;
        let w2 = (k + kc) / m;
        let (x, v) = (self.x, self.v);
        (self.x, self.v) = if w2 > 0.0 {
            let w = w2.sqrt();
            let xe = a0 / w2;
            let (c, s) = ((w * h).cos(), (w * h).sin());
            ((x - xe) * c + v / w * s + xe, -(x - xe) * w * s + v * c)
        } else {
            (x + v * h + 0.5 * a0 * h * h, v + a0 * h)
        };
        self.steps += 1;
        write_outputs(self, values);
        Ok(())
    }
}

fmi_export::export_fmu!(Mass);
