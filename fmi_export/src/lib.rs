//! Shared FMI 3.0 + 2.0 co-simulation export layer.
//!
//! A model implements [`FmuModel`] (one variable table, `initialize`, `do_step`) and
//! calls [`export_fmu!`] once in its cdylib crate. The layer then provides:
//!
//! - every function of the FMI 3.0 and FMI 2.0 C APIs (co-simulation; Model Exchange
//!   and Scheduled Execution are refused with a message), with the standard's state
//!   machine, in one shared library;
//! - `modelDescription.xml` for both versions, plus Markdown/HTML variable tables,
//!   generated from the table and exposed to the packager by the symbol
//!   `fmi_export_document(version, kind)`;
//! - get/set dispatch on a typed value store with range, finiteness, causality and
//!   state checks; arrays as FMI 3 arrays (sized by structural parameters, settable in
//!   Configuration Mode) and as FMI 2 `name[k]` scalars (k = 1..n);
//! - `get/setFMUState` (a clone) and `serialize/deserializeFMUState` (postcard, with a
//!   header naming the model build);
//! - safety at the boundary: NULL checks, `nValues` checks, panics caught and the
//!   instance poisoned, a non-finite output turned into Discard with the outputs
//!   restored.
//!
//! The unsafe code is confined to [`ffi`], [`fmi3`], [`fmi2`] and the macro's one-line
//! entry points. See ARCHITECTURE.md for the call flow.

pub mod description;
pub mod ffi;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod live;
pub mod model;
#[cfg(feature = "testing")]
pub mod testing;
pub mod values;
pub mod variables;

pub use instance::{Failure, Instance, Phase, Status, Version};
pub use live::{Kernel, Live};
pub use model::{FmuModel, Log, ModelError, ModelInfo};
pub use values::Values;
pub use variables::{Causality, Dim, Start, VarType, Variability, Variable};

/// Emits the FMI 3.0 and FMI 2.0 C entry points for model type `$m`.
///
/// Use exactly once, in the crate root of a `cdylib` whose library name equals
/// `$m::INFO.model_identifier`.
#[macro_export]
macro_rules! export_fmu {
    ($m:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments, unsafe_code)]
        mod __fmi_entry_points {
            use super::*;
            use ::std::ffi::{c_char, c_int, c_void};
            use $crate::{fmi2 as f2, fmi3 as f3, VarType};
            use $crate::ffi::{get_values as get, set_values as set};
            type M = $m;
            type U32 = *const u32;

            // ---- packaging -------------------------------------------------------
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi_export_document(version: c_int, kind: c_int) -> *const c_char {
                $crate::ffi::document::<M>(version, kind)
            }

            // ---- FMI 3.0 ---------------------------------------------------------
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char { f3::get_version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(i: *mut c_void, on: bool, n: usize, c: *const *const c_char) -> i32 { unsafe { f3::set_debug_logging::<M>(i, on, n, c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: *const c_char, token: *const c_char, _res: *const c_char, _vis: bool, log_on: bool, event_mode: bool, _early: bool, _req: U32, _nreq: usize, env: *mut c_void, log: Option<f3::LogMessageCallback>, _upd: *const c_void) -> *mut c_void { unsafe { f3::instantiate_co_simulation::<M>(name, token, log_on, event_mode, env, log) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: *const c_char, _t: *const c_char, _r: *const c_char, _v: bool, _l: bool, env: *mut c_void, log: Option<f3::LogMessageCallback>) -> *mut c_void { unsafe { f3::instantiate_unsupported::<M>(name, env, log, "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(name: *const c_char, _t: *const c_char, _r: *const c_char, _v: bool, _l: bool, env: *mut c_void, log: Option<f3::LogMessageCallback>, _cu: *const c_void, _lp: *const c_void, _up: *const c_void) -> *mut c_void { unsafe { f3::instantiate_unsupported::<M>(name, env, log, "Scheduled Execution") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(i: *mut c_void) { unsafe { f3::free_instance::<M>(i) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(i: *mut c_void, td: bool, tol: f64, t0: f64, sd: bool, t1: f64) -> i32 { unsafe { f3::enter_initialization_mode::<M>(i, td, tol, t0, sd, t1) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3ExitInitializationMode", |s| s.exit_initialization_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3EnterEventMode", |s| s.enter_event_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3Terminate", |s| s.terminate()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3Reset", |s| s.reset()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(i: *mut c_void, vr: U32, nvr: usize, v: *mut f64, nv: usize) -> i32 { unsafe { get::<M, _>(i, "fmi3GetFloat64", vr, nvr, v, nv, |s, r, o| s.get_f64(r, o)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(i: *mut c_void, vr: U32, nvr: usize, v: *const f64, nv: usize) -> i32 { unsafe { set::<M, _>(i, "fmi3SetFloat64", vr, nvr, v, nv, |s, r, x| s.set_f64(r, x)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(i: *mut c_void, vr: U32, nvr: usize, v: *mut i32, nv: usize) -> i32 { unsafe { get::<M, _>(i, "fmi3GetInt32", vr, nvr, v, nv, |s, r, o| s.get_int(r, &[VarType::Int32], o, |x| x as i32)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(i: *mut c_void, vr: U32, nvr: usize, v: *const i32, nv: usize) -> i32 { unsafe { set::<M, _>(i, "fmi3SetInt32", vr, nvr, v, nv, |s, r, x| s.set_int(r, &[VarType::Int32], &x.iter().map(|&x| x as i64).collect::<Vec<_>>())) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(i: *mut c_void, vr: U32, nvr: usize, v: *mut u64, nv: usize) -> i32 { unsafe { get::<M, _>(i, "fmi3GetUInt64", vr, nvr, v, nv, |s, r, o| s.get_int(r, &[VarType::UInt64], o, |x| x as u64)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(i: *mut c_void, vr: U32, nvr: usize, v: *const u64, nv: usize) -> i32 { unsafe { set::<M, _>(i, "fmi3SetUInt64", vr, nvr, v, nv, |s, r, x| s.set_int(r, &[VarType::UInt64], &$crate::ffi::u64_to_i64(x)?)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(i: *mut c_void, vr: U32, nvr: usize, v: *mut bool, nv: usize) -> i32 { unsafe { get::<M, _>(i, "fmi3GetBoolean", vr, nvr, v, nv, |s, r, o| s.get_bool(r, o, |b| b)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(i: *mut c_void, vr: U32, nvr: usize, v: *const u8, nv: usize) -> i32 { unsafe { set::<M, _>(i, "fmi3SetBoolean", vr, nvr, v, nv, |s, r, x| s.set_bool(r, &x.iter().map(|&b| b != 0).collect::<Vec<_>>())) as i32 } }
            $crate::__no_such_type_fmi3!(
                fmi3GetFloat32 "Float32", fmi3SetFloat32 "Float32", fmi3GetInt8 "Int8", fmi3SetInt8 "Int8",
                fmi3GetUInt8 "UInt8", fmi3SetUInt8 "UInt8", fmi3GetInt16 "Int16", fmi3SetInt16 "Int16",
                fmi3GetUInt16 "UInt16", fmi3SetUInt16 "UInt16", fmi3GetUInt32 "UInt32", fmi3SetUInt32 "UInt32",
                fmi3GetInt64 "Int64", fmi3SetInt64 "Int64"
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(i: *mut c_void, vr: U32, nvr: usize, v: *mut *const c_char, nv: usize) -> i32 { unsafe { get::<M, _>(i, "fmi3GetString", vr, nvr, v, nv, |s, r, o| s.get_str(r, o)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(i: *mut c_void, vr: U32, nvr: usize, v: *const *const c_char, nv: usize) -> i32 { unsafe { set::<M, _>(i, "fmi3SetString", vr, nvr, v, nv, |s, r, x| s.set_str(r, &$crate::ffi::c_strings(x)?)) as i32 } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(i: *mut c_void, vr: U32, nvr: usize, _s: *mut usize, _v: *mut *const u8, _nv: usize) -> i32 { unsafe { f3::no_such_type::<M>(i, "fmi3GetBinary", "Binary", vr, nvr) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(i: *mut c_void, vr: U32, nvr: usize, _s: *const usize, _v: *const *const u8, _nv: usize) -> i32 { unsafe { f3::no_such_type::<M>(i, "fmi3SetBinary", "Binary", vr, nvr) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(i: *mut c_void, vr: U32, nvr: usize, _v: *mut bool) -> i32 { unsafe { f3::no_such_type::<M>(i, "fmi3GetClock", "Clock", vr, nvr) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(i: *mut c_void, vr: U32, nvr: usize, _v: *const bool) -> i32 { unsafe { f3::no_such_type::<M>(i, "fmi3SetClock", "Clock", vr, nvr) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(i: *mut c_void, _vr: u32, _n: *mut usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetNumberOfVariableDependencies", "dependency information is not provided") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(i: *mut c_void, _d: u32, _e: *mut usize, _iv: *mut u32, _ei: *mut usize, _k: *mut c_int, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetVariableDependencies", "dependency information is not provided") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(i: *mut c_void, s: *mut *mut c_void) -> i32 { unsafe { f3::get_fmu_state::<M>("fmi3GetFMUState", i, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(i: *mut c_void, s: *mut c_void) -> i32 { unsafe { f3::set_fmu_state::<M>("fmi3SetFMUState", i, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(i: *mut c_void, s: *mut *mut c_void) -> i32 { unsafe { f3::free_fmu_state::<M>("fmi3FreeFMUState", i, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(i: *mut c_void, s: *mut c_void, n: *mut usize) -> i32 { unsafe { f3::serialized_fmu_state_size::<M>("fmi3SerializedFMUStateSize", i, s, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(i: *mut c_void, s: *mut c_void, b: *mut u8, n: usize) -> i32 { unsafe { f3::serialize_fmu_state::<M>("fmi3SerializeFMUState", i, s, b, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(i: *mut c_void, b: *const u8, n: usize, s: *mut *mut c_void) -> i32 { unsafe { f3::deserialize_fmu_state::<M>("fmi3DeserializeFMUState", i, b, n, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(i: *mut c_void, _u: U32, _nu: usize, _k: U32, _nk: usize, _s: *const f64, _ns: usize, _o: *mut f64, _no: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(i: *mut c_void, _u: U32, _nu: usize, _k: U32, _nk: usize, _s: *const f64, _ns: usize, _o: *mut f64, _no: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3EnterConfigurationMode", |s| s.enter_configuration_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3ExitConfigurationMode", |s| s.exit_configuration_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(i: *mut c_void, _vr: U32, _n: usize, _v: *mut f64, _q: *mut c_int) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetIntervalDecimal", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(i: *mut c_void, _vr: U32, _n: usize, _c: *mut u64, _r: *mut u64, _q: *mut c_int) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetIntervalFraction", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(i: *mut c_void, _vr: U32, _n: usize, _v: *mut f64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetShiftDecimal", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(i: *mut c_void, _vr: U32, _n: usize, _c: *mut u64, _r: *mut u64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetShiftFraction", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(i: *mut c_void, _vr: U32, _n: usize, _v: *const f64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetIntervalDecimal", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(i: *mut c_void, _vr: U32, _n: usize, _c: *const u64, _r: *const u64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetIntervalFraction", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(i: *mut c_void, _vr: U32, _n: usize, _v: *const f64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetShiftDecimal", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(i: *mut c_void, _vr: U32, _n: usize, _c: *const u64, _r: *const u64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetShiftFraction", "this FMU has no clocks") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3EvaluateDiscreteStates", |s| s.update_discrete_states()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(i: *mut c_void, a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64) -> i32 { unsafe { f3::update_discrete_states::<M>(i, a, b, c, d, e, t) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(i: *mut c_void) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3EnterContinuousTimeMode", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(i: *mut c_void, _n: bool, _e: *mut bool, _t: *mut bool) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3CompletedIntegratorStep", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(i: *mut c_void, _t: f64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetTime", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(i: *mut c_void, _x: *const f64, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3SetContinuousStates", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(i: *mut c_void, _x: *mut f64, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetContinuousStateDerivatives", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(i: *mut c_void, _x: *mut f64, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetEventIndicators", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(i: *mut c_void, _x: *mut f64, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetContinuousStates", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(i: *mut c_void, _x: *mut f64, _n: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetNominalsOfContinuousStates", "Model Exchange") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(i: *mut c_void, n: *mut usize) -> i32 { unsafe { f3::get_zero_count::<M>(i, "fmi3GetNumberOfEventIndicators", n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(i: *mut c_void, n: *mut usize) -> i32 { unsafe { f3::get_zero_count::<M>(i, "fmi3GetNumberOfContinuousStates", n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(i: *mut c_void) -> i32 { unsafe { f3::simple::<M>(i, "fmi3EnterStepMode", |s| s.enter_step_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(i: *mut c_void, _vr: U32, _n: usize, _o: *const i32, _v: *mut f64, _nv: usize) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(i: *mut c_void, t: f64, h: f64, nsp: bool, ev: *mut bool, term: *mut bool, early: *mut bool, last: *mut f64) -> i32 { unsafe { f3::do_step::<M>(i, t, h, nsp, ev, term, early, last) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(i: *mut c_void, _c: u32, _t: f64) -> i32 { unsafe { f3::unsupported::<M>(i, "fmi3ActivateModelPartition", "Scheduled Execution") } }

            // ---- FMI 2.0 ---------------------------------------------------------
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char { f2::get_types_platform() }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char { f2::get_version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: *mut c_void, on: c_int, n: usize, cats: *const *const c_char) -> c_int { unsafe { f2::set_debug_logging::<M>(c, on, n, cats) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(name: *const c_char, ty: c_int, guid: *const c_char, res: *const c_char, f: *const f2::CallbackFunctions, vis: c_int, log_on: c_int) -> *mut c_void { unsafe { f2::instantiate::<M>(name, ty, guid, res, f, vis, log_on) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) { unsafe { f2::free_instance::<M>(c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: *mut c_void, td: c_int, tol: f64, t0: f64, sd: c_int, t1: f64) -> c_int { unsafe { f2::setup_experiment::<M>(c, td, tol, t0, sd, t1) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int { unsafe { f2::enter_initialization_mode::<M>(c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int { unsafe { f2::simple::<M>(c, "fmi2ExitInitializationMode", |s| s.exit_initialization_mode()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int { unsafe { f2::simple::<M>(c, "fmi2Terminate", |s| s.terminate()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int { unsafe { f2::simple::<M>(c, "fmi2Reset", |s| s.reset()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: U32, n: usize, v: *mut f64) -> c_int { unsafe { get::<M, _>(c, "fmi2GetReal", vr, n, v, n, |s, r, o| s.get_f64(r, o)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: U32, n: usize, v: *const f64) -> c_int { unsafe { set::<M, _>(c, "fmi2SetReal", vr, n, v, n, |s, r, x| s.set_f64(r, x)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: U32, n: usize, v: *mut c_int) -> c_int { unsafe { get::<M, _>(c, "fmi2GetInteger", vr, n, v, n, |s, r, o| s.get_int(r, &[VarType::Int32, VarType::UInt64], o, |x| x as c_int)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: U32, n: usize, v: *const c_int) -> c_int { unsafe { set::<M, _>(c, "fmi2SetInteger", vr, n, v, n, |s, r, x| s.set_int(r, &[VarType::Int32, VarType::UInt64], &x.iter().map(|&x| x as i64).collect::<Vec<_>>())) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: U32, n: usize, v: *mut c_int) -> c_int { unsafe { get::<M, _>(c, "fmi2GetBoolean", vr, n, v, n, |s, r, o| s.get_bool(r, o, c_int::from)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: U32, n: usize, v: *const c_int) -> c_int { unsafe { set::<M, _>(c, "fmi2SetBoolean", vr, n, v, n, |s, r, x| s.set_bool(r, &x.iter().map(|&b| b != 0).collect::<Vec<_>>())) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, vr: U32, n: usize, v: *mut *const c_char) -> c_int { unsafe { get::<M, _>(c, "fmi2GetString", vr, n, v, n, |s, r, o| s.get_str(r, o)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(c: *mut c_void, vr: U32, n: usize, v: *const *const c_char) -> c_int { unsafe { set::<M, _>(c, "fmi2SetString", vr, n, v, n, |s, r, x| s.set_str(r, &$crate::ffi::c_strings(x)?)) as c_int } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, s: *mut *mut c_void) -> c_int { unsafe { f3::get_fmu_state::<M>("fmi2GetFMUstate", c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, s: *mut c_void) -> c_int { unsafe { f3::set_fmu_state::<M>("fmi2SetFMUstate", c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, s: *mut *mut c_void) -> c_int { unsafe { f3::free_fmu_state::<M>("fmi2FreeFMUstate", c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, s: *mut c_void, n: *mut usize) -> c_int { unsafe { f3::serialized_fmu_state_size::<M>("fmi2SerializedFMUstateSize", c, s, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: *mut c_void, s: *mut c_void, b: *mut u8, n: usize) -> c_int { unsafe { f3::serialize_fmu_state::<M>("fmi2SerializeFMUstate", c, s, b, n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: *mut c_void, b: *const u8, n: usize, s: *mut *mut c_void) -> c_int { unsafe { f3::deserialize_fmu_state::<M>("fmi2DeSerializeFMUstate", c, b, n, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: *mut c_void, _u: U32, _nu: usize, _k: U32, _nk: usize, _dk: *const f64, _du: *mut f64) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: *mut c_void, _vr: U32, _n: usize, _o: *const c_int, _v: *const f64) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: *mut c_void, _vr: U32, _n: usize, _o: *const c_int, _v: *mut f64) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, nsp: c_int) -> c_int { unsafe { f2::do_step::<M>(c, t, h, nsp) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2CancelStep", "steps are synchronous") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, k: c_int, v: *mut c_int) -> c_int { unsafe { f2::get_status::<M>(c, k, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, k: c_int, v: *mut f64) -> c_int { unsafe { f2::get_real_status::<M>(c, k, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _k: c_int, _v: *mut c_int) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2GetIntegerStatus", "no Integer status kinds") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, k: c_int, v: *mut c_int) -> c_int { unsafe { f2::get_boolean_status::<M>(c, k, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: *mut c_void, _k: c_int, _v: *mut *const c_char) -> c_int { unsafe { f2::unsupported::<M>(c, "fmi2GetStringStatus", "no String status kinds") } }
        }
    };
}

/// Internal: get/set entry points for FMI 3 types this layer has no variables of.
#[doc(hidden)]
#[macro_export]
macro_rules! __no_such_type_fmi3 {
    ($($name:ident $ty:literal),* $(,)?) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(i: *mut ::std::ffi::c_void, vr: *const u32, nvr: usize, _v: *mut ::std::ffi::c_void, _nv: usize) -> i32 {
                unsafe { $crate::fmi3::no_such_type::<M>(i, stringify!($name), $ty, vr, nvr) }
            }
        )*
    };
}
