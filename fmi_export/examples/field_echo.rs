//! A minimal array FMU for tests and benchmarks of the export layer: an input field
//! `u[n]` (n a structural parameter, default 3000) is scaled by `gain` into `y[n]`
//! at every step; `sum_y` integrates Σ y over time. Built as a cdylib example, it is
//! not shipped, but it exercises arrays, structural parameters and state in both
//! FMI versions.

use fmi_export::{FmuModel, Log, ModelError, ModelInfo, Values, Variable};
use serde::{Deserialize, Serialize};

pub const VARIABLES: &[Variable] = &[
    Variable::time(0),
    Variable::structural(1, "n", 3000, "Field size"),
    Variable::parameter(2, "gain", 2.0, "y = gain * u")
        .tunable()
        .range(-1e6, 1e6),
    Variable::input(3, "u", 0.0, "Input field")
        .unit("N")
        .array_sized_by(1)
        .range(-1e12, 1e12),
    Variable::output(4, "y", "Output field")
        .unit("N")
        .array_sized_by(1),
    Variable::output(5, "sum_y", "Time integral of the sum of y").unit("N.s"),
    Variable::bool_parameter(
        6,
        "panic_in_step",
        false,
        "Test hook: panic inside doStep (to test the guard)",
    )
    .tunable(),
];

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FieldEcho {
    integral: f64,
}

impl FmuModel for FieldEcho {
    const INFO: ModelInfo = ModelInfo {
        model_name: "field_echo",
        model_identifier: "field_echo",
        instantiation_token: "{field-echo-test-fmu-1}",
        description: "Array round-trip test FMU",
        version: "1",
        default_experiment: (0.0, 1.0, 1e-3),
    };
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn initialize(values: &mut Values, _t: f64, _log: &dyn Log) -> Result<Self, ModelError> {
        let gain = values.f64(2u32);
        let u = values.f64s(3u32).to_vec();
        for (y, u) in values.f64s_mut(4u32).iter_mut().zip(u) {
            *y = gain * u;
        }
        Ok(FieldEcho { integral: 0.0 })
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _t: f64,
        h: f64,
        _log: &dyn Log,
    ) -> Result<(), ModelError> {
        if values.bool(6u32) {
            panic!("panic_in_step requested");
        }
        let gain = values.f64(2u32);
        let (u, y) = values.f64s_in_out(3u32, 4u32);
        let mut sum = 0.0;
        for (y, u) in y.iter_mut().zip(u) {
            *y = gain * u;
            sum += *y;
        }
        if !sum.is_finite() {
            return Err(ModelError::discard(format!("sum of y overflowed ({sum})")));
        }
        self.integral += sum * h;
        values.set_f64(5u32, self.integral);
        Ok(())
    }
}

fmi_export::export_fmu!(FieldEcho);
