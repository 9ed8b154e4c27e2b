//! FMI 3.0 co-simulation entry points, generic over the model. The `export_fmu!` macro
//! emits one `extern "C"` symbol per function, each a one-line call into this module.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::{Handle, c_str, guard, panic_message, slice, slice_mut, to_c_string, write_out};
use crate::instance::{
    CallResult, Failure, HostLogger, Instance, NoLogger, Snapshot, Status, Version,
};
use crate::model::FmuModel;

/// `fmi3LogMessageCallback`.
pub type LogMessageCallback = unsafe extern "C" fn(
    env: *mut c_void,
    status: i32,
    category: *const c_char,
    message: *const c_char,
);

struct Fmi3Logger {
    callback: LogMessageCallback,
    env: *mut c_void,
}

impl HostLogger for Fmi3Logger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: the importer gave us this callback and environment for the instance's life.
        unsafe { (self.callback)(self.env, status as i32, category.as_ptr(), message.as_ptr()) };
    }
}

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3InstantiateCoSimulation`.
pub unsafe fn instantiate_co_simulation<M: FmuModel>(
    instance_name: *const c_char,
    token: *const c_char,
    logging_on: bool,
    event_mode_used: bool,
    env: *mut c_void,
    log_message: Option<LogMessageCallback>,
) -> *mut c_void {
    let logger: Box<dyn HostLogger> = match log_message {
        Some(callback) => Box::new(Fmi3Logger { callback, env }),
        None => Box::new(NoLogger),
    };
    // SAFETY: NUL-terminated strings or NULL by the FMI contract.
    let (name, token) = unsafe { (c_str(instance_name), c_str(token)) };
    let Some(name) = name else {
        logger.log(
            Status::Error,
            "logStatusError",
            "fmi3InstantiateCoSimulation: instanceName is NULL or not UTF-8",
        );
        return std::ptr::null_mut();
    };
    let Some(token) = token else {
        logger.log(
            Status::Error,
            "logStatusError",
            &format!(
                "{name}: fmi3InstantiateCoSimulation: instantiationToken is NULL or not UTF-8"
            ),
        );
        return std::ptr::null_mut();
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        Instance::<M>::new(
            name,
            Some(token),
            Version::Fmi3,
            logger,
            logging_on,
            event_mode_used,
        )
    }));
    match made {
        Ok(Ok(inst)) => Handle::into_raw(inst),
        Ok(Err(failure)) => {
            if let Some(cb) = log_message {
                Fmi3Logger { callback: cb, env }.log(
                    Status::Error,
                    "logStatusError",
                    &format!("{name}: fmi3InstantiateCoSimulation: {failure}"),
                );
            }
            std::ptr::null_mut()
        }
        Err(payload) => {
            eprintln!(
                "{name}: fmi3InstantiateCoSimulation panicked: {}",
                panic_message(&*payload)
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateModelExchange` / `fmi3InstantiateScheduledExecution`: not offered.
pub unsafe fn instantiate_unsupported<M: FmuModel>(
    instance_name: *const c_char,
    env: *mut c_void,
    log_message: Option<LogMessageCallback>,
    kind: &str,
) -> *mut c_void {
    if let Some(cb) = log_message {
        // SAFETY: NUL-terminated or NULL by the FMI contract.
        let name = unsafe { c_str(instance_name) }.unwrap_or(M::INFO.model_identifier);
        Fmi3Logger { callback: cb, env }.log(
            Status::Error,
            "logStatusError",
            &format!(
                "{name}: {} supports Co-Simulation only, not {kind}",
                M::INFO.model_identifier
            ),
        );
    }
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
pub unsafe fn free_instance<M: FmuModel>(instance: *mut c_void) {
    // SAFETY: by the FMI contract `instance` is NULL or ours.
    unsafe { Handle::<M>::free(instance) }
}

/// `fmi3SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    instance: *mut c_void,
    logging_on: bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> i32 {
    unsafe {
        guard::<M>(instance, "fmi3SetDebugLogging", |inst| {
            let cats = slice(categories, n_categories, "categories")?;
            let mut names = Vec::with_capacity(cats.len());
            for &c in cats {
                names.push(
                    c_str(c)
                        .ok_or_else(|| Failure::Error("a category is NULL or not UTF-8".into()))?,
                );
            }
            inst.set_debug_logging(logging_on, &names)
        }) as i32
    }
}

/// `fmi3EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> i32 {
    unsafe {
        guard::<M>(instance, "fmi3EnterInitializationMode", |inst| {
            inst.enter_initialization_mode(start_time, stop_time_defined.then_some(stop_time))
        }) as i32
    }
}

/// Functions taking only the instance.
pub unsafe fn simple<M: FmuModel>(
    instance: *mut c_void,
    call: &str,
    f: fn(&mut Instance<M>) -> crate::instance::CallResult,
) -> i32 {
    unsafe { guard::<M>(instance, call, f) as i32 }
}

/// A function this FMU does not offer (Model Exchange, clocks, derivatives, ...).
pub unsafe fn unsupported<M: FmuModel>(instance: *mut c_void, call: &str, why: &str) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            Err(Failure::IllegalCall(format!("not supported: {why}")))
        }) as i32
    }
}

/// Get/set of a type this FMU declares no variables of: fine for zero references,
/// otherwise names what the reference really is.
pub unsafe fn no_such_type<M: FmuModel>(
    instance: *mut c_void,
    call: &str,
    type_name: &str,
    vrs: *const u32,
    n_vrs: usize,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            let vrs = slice(vrs, n_vrs, "valueReferences")?;
            match vrs.first() {
                None => Ok(()),
                Some(&vr) => match M::VARIABLES.iter().find(|v| v.vr == vr) {
                    Some(v) => Err(Failure::Error(format!(
                        "variable '{}' (value reference {vr}) is a {}, not a {type_name}",
                        v.name,
                        v.ty.fmi3_name()
                    ))),
                    None => Err(Failure::Error(format!("unknown value reference {vr}"))),
                },
            }
        }) as i32
    }
}

/// `fmi3DoStep`.
pub unsafe fn do_step<M: FmuModel>(
    instance: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> i32 {
    unsafe {
        guard::<M>(instance, "fmi3DoStep", |inst| {
            let result = inst.do_step(current_communication_point, communication_step_size);
            write_out(event_handling_needed, false, "eventHandlingNeeded")?;
            write_out(terminate_simulation, false, "terminateSimulation")?;
            write_out(early_return, false, "earlyReturn")?;
            write_out(
                last_successful_time,
                inst.last_successful_time(),
                "lastSuccessfulTime",
            )?;
            result
        }) as i32
    }
}

/// `fmi3UpdateDiscreteStates`: no events, nothing to update.
pub unsafe fn update_discrete_states<M: FmuModel>(
    instance: *mut c_void,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> i32 {
    unsafe {
        guard::<M>(instance, "fmi3UpdateDiscreteStates", |inst| {
            inst.update_discrete_states()?;
            write_out(
                discrete_states_need_update,
                false,
                "discreteStatesNeedUpdate",
            )?;
            write_out(terminate_simulation, false, "terminateSimulation")?;
            write_out(nominals_changed, false, "nominalsOfContinuousStatesChanged")?;
            write_out(values_changed, false, "valuesOfContinuousStatesChanged")?;
            write_out(next_event_time_defined, false, "nextEventTimeDefined")?;
            write_out(next_event_time, 0.0, "nextEventTime")
        }) as i32
    }
}

/// `fmi3GetNumberOfContinuousStates` / `fmi3GetNumberOfEventIndicators`: zero.
pub unsafe fn get_zero_count<M: FmuModel>(instance: *mut c_void, call: &str, n: *mut usize) -> i32 {
    unsafe { guard::<M>(instance, call, |_| write_out(n, 0, "n")) as i32 }
}

/// `fmi3GetFMUState` / `fmi2GetFMUstate`: a new snapshot, or an update of `*state` when it is not NULL.
pub unsafe fn get_fmu_state<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    state: *mut *mut c_void,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |inst| {
            if state.is_null() {
                return Err(Failure::Error("out-argument 'FMUState' is NULL".into()));
            }
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(inst.get_state()).cast();
            } else {
                inst.update_state(&mut *existing);
            }
            Ok(())
        }) as i32
    }
}

/// The snapshot behind an `FMUState` argument, refusing NULL.
///
/// # Safety
/// `state` must be NULL or a snapshot made by this library for model `M`.
unsafe fn snapshot_ref<'a, M: FmuModel>(state: *mut c_void) -> CallResult<&'a Snapshot<M>> {
    // SAFETY: NULL or a live snapshot by the caller's contract.
    unsafe { state.cast::<Snapshot<M>>().as_ref() }
        .ok_or_else(|| Failure::Error("argument 'FMUState' is NULL".into()))
}

/// `fmi3SetFMUState`.
pub unsafe fn set_fmu_state<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    state: *mut c_void,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |inst| {
            let snapshot = snapshot_ref::<M>(state)?;
            inst.set_state(snapshot);
            Ok(())
        }) as i32
    }
}

/// `fmi3FreeFMUState`.
pub unsafe fn free_fmu_state<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    state: *mut *mut c_void,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            if state.is_null() || (*state).is_null() {
                return Ok(());
            }
            drop(Box::from_raw((*state).cast::<Snapshot<M>>()));
            *state = std::ptr::null_mut();
            Ok(())
        }) as i32
    }
}

/// `fmi3SerializedFMUStateSize`.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            let snapshot = snapshot_ref::<M>(state)?;
            let bytes = Instance::<M>::serialize_state(snapshot)?;
            write_out(size, bytes.len(), "size")
        }) as i32
    }
}

/// `fmi3SerializeFMUState`.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    state: *mut c_void,
    buffer: *mut u8,
    size: usize,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            let snapshot = snapshot_ref::<M>(state)?;
            let bytes = Instance::<M>::serialize_state(snapshot)?;
            if bytes.len() != size {
                return Err(Failure::Error(format!(
                    "size = {size} but the serialized state has {} bytes (call fmi3SerializedFMUStateSize)",
                    bytes.len()
                )));
            }
            slice_mut(buffer, size, "serializedState")?.copy_from_slice(&bytes);
            Ok(())
        }) as i32
    }
}

/// `fmi3DeserializeFMUState`.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    call: &str,
    instance: *mut c_void,
    buffer: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> i32 {
    unsafe {
        guard::<M>(instance, call, |_| {
            if state.is_null() {
                return Err(Failure::Error("out-argument 'FMUState' is NULL".into()));
            }
            let bytes = slice(buffer, size, "serializedState")?;
            let snapshot = Instance::<M>::deserialize_state(bytes)?;
            let existing = (*state).cast::<Snapshot<M>>();
            if existing.is_null() {
                *state = Box::into_raw(snapshot).cast();
            } else {
                *existing = *snapshot;
            }
            Ok(())
        }) as i32
    }
}
