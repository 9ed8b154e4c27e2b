//! FMI 2.0 co-simulation entry points, generic over the model. Arrays appear as
//! `name[k]` scalars whose value references encode (array, element).
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::{Handle, c_str, guard, panic_message, slice, to_c_string, write_out};
use crate::instance::{Failure, HostLogger, Instance, NoLogger, Status, Version};
use crate::model::FmuModel;

/// `fmi2CallbackLogger`: C-variadic; we always call it with the format "%s".
pub type CallbackLogger = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    /// Logger (may be NULL).
    pub logger: Option<CallbackLogger>,
    /// Unused by this FMU (`canNotUseMemoryManagementFunctions`).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// Unused by this FMU.
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Unused (no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// Passed back to the logger.
    pub component_environment: *mut c_void,
}

struct Fmi2Logger {
    callback: CallbackLogger,
    env: *mut c_void,
    instance_name: std::ffi::CString,
}

impl HostLogger for Fmi2Logger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: callback and environment come from the importer for this instance;
        // the message goes through "%s" so no '%' in it is ever interpreted.
        unsafe {
            (self.callback)(
                self.env,
                self.instance_name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// `fmi2Type`: co-simulation.
pub const FMI2_COSIMULATION: c_int = 1;
/// `fmi2StatusKind` values.
const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
const FMI2_TERMINATED: c_int = 3;

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2Instantiate`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    // SAFETY: NUL-terminated or NULL by the FMI contract.
    let name = unsafe { c_str(instance_name) };
    let name_c = to_c_string(name.unwrap_or(M::INFO.model_identifier));
    // SAFETY: `functions` is NULL or points to the importer's struct for this call.
    let (callback, env) = match unsafe { functions.as_ref() } {
        Some(f) => (f.logger, f.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    let logger: Box<dyn HostLogger> = match callback {
        Some(callback) => Box::new(Fmi2Logger {
            callback,
            env,
            instance_name: name_c,
        }),
        None => Box::new(NoLogger),
    };
    let fail = |logger: &dyn HostLogger, msg: &str| {
        logger.log(
            Status::Error,
            "logStatusError",
            &format!("fmi2Instantiate: {msg}"),
        );
        std::ptr::null_mut()
    };
    if functions.is_null() {
        eprintln!(
            "{}: fmi2Instantiate: functions is NULL",
            M::INFO.model_identifier
        );
        return std::ptr::null_mut();
    }
    let Some(name) = name else {
        return fail(logger.as_ref(), "instanceName is NULL or not UTF-8");
    };
    if fmu_type != FMI2_COSIMULATION {
        return fail(
            logger.as_ref(),
            "this FMU supports Co-Simulation only (fmuType must be fmi2CoSimulation)",
        );
    }
    // SAFETY: as above.
    let Some(guid) = (unsafe { c_str(guid) }) else {
        return fail(logger.as_ref(), "fmuGUID is NULL or not UTF-8");
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        Instance::<M>::new(
            name,
            Some(guid),
            Version::Fmi2,
            logger,
            logging_on != 0,
            false,
        )
    }));
    match made {
        Ok(Ok(inst)) => Handle::into_raw(inst),
        Ok(Err(failure)) => {
            if let Some(callback) = callback {
                let l = Fmi2Logger {
                    callback,
                    env,
                    instance_name: to_c_string(name),
                };
                fail(&l, &failure.to_string())
            } else {
                std::ptr::null_mut()
            }
        }
        Err(payload) => {
            eprintln!(
                "{name}: fmi2Instantiate panicked: {}",
                panic_message(&*payload)
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance`.
pub unsafe fn free_instance<M: FmuModel>(c: *mut c_void) {
    // SAFETY: by the FMI contract `c` is NULL or ours.
    unsafe { Handle::<M>::free(c) }
}

/// `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: *mut c_void,
    logging_on: c_int,
    n_categories: usize,
    categories: *const *const c_char,
) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", |inst| {
            let cats = slice(categories, n_categories, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for &cat in cats {
                names.push(
                    c_str(cat)
                        .ok_or_else(|| Failure::Error("a category is NULL or not UTF-8".into()))?,
                );
            }
            inst.set_debug_logging(logging_on != 0, &names)
        }) as c_int
    }
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.set_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        }) as c_int
    }
}

/// `fmi2EnterInitializationMode` (start time from `fmi2SetupExperiment`).
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: *mut c_void) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2EnterInitializationMode", |inst| {
            let t = inst.time();
            inst.enter_initialization_mode(t, None)
        }) as c_int
    }
}

/// Functions taking only the instance.
pub unsafe fn simple<M: FmuModel>(
    c: *mut c_void,
    call: &str,
    f: fn(&mut Instance<M>) -> crate::instance::CallResult,
) -> c_int {
    unsafe { guard::<M>(c, call, f) as c_int }
}

/// A function this FMU does not offer.
pub unsafe fn unsupported<M: FmuModel>(c: *mut c_void, call: &str, why: &str) -> c_int {
    unsafe {
        guard::<M>(c, call, |_| {
            Err(Failure::IllegalCall(format!("not supported: {why}")))
        }) as c_int
    }
}

/// `fmi2DoStep`.
pub unsafe fn do_step<M: FmuModel>(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> c_int {
    unsafe { guard::<M>(c, "fmi2DoStep", |inst| inst.do_step(t, h)) as c_int }
}

/// `fmi2GetStatus`: only meaningful after fmi2Pending, which this FMU never returns.
pub unsafe fn get_status<M: FmuModel>(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2GetStatus", |_| {
            Err(Failure::Discard(
                "fmi2GetStatus: this FMU never returns fmi2Pending".into(),
            ))
        }) as c_int
    }
}

/// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
pub unsafe fn get_real_status<M: FmuModel>(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2GetRealStatus", |inst| {
            if kind != FMI2_LAST_SUCCESSFUL_TIME {
                return Err(Failure::Discard(format!(
                    "status kind {kind} has no Real value"
                )));
            }
            write_out(value, inst.last_successful_time(), "value")
        }) as c_int
    }
}

/// `fmi2GetBooleanStatus(fmi2Terminated)`.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> c_int {
    unsafe {
        guard::<M>(c, "fmi2GetBooleanStatus", |_| {
            if kind != FMI2_TERMINATED {
                return Err(Failure::Discard(format!(
                    "status kind {kind} has no Boolean value"
                )));
            }
            write_out(value, 0, "value")
        }) as c_int
    }
}
