//! The only unsafe module: FMI 3.0 / 2.0 C ABI, symbol resolution and RAII instances.
//!
//! Call flow: [`Api::load`] opens the binary with libloading and resolves every required
//! function up front (a missing one is named in the error). [`Instance::new`] calls
//! `fmi3InstantiateCoSimulation` / `fmi2Instantiate` with a boxed [`LogState`] as the
//! instance environment; FMI 2's variadic logger is the C shim `tp_fmi2_logger`
//! (csrc/fmi2_logger.c), which formats and forwards to [`log_sink`]. Dropping an
//! [`Instance`] frees its saved FMU states, terminates it if initialised, and frees it.
#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use libloading::Library;

use crate::error::{Error, Result};
use crate::md::FmiVersion;

type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;
const DISCARD: Status = 2;
const ERROR: Status = 3;
const FATAL: Status = 4;

fn status_name(s: Status) -> &'static str {
    match s {
        OK => "OK",
        WARNING => "Warning",
        DISCARD => "Discard",
        ERROR => "Error",
        FATAL => "Fatal",
        5 => "Pending",
        _ => "an invalid status",
    }
}

type Ptr = *mut c_void;
type Vr = u32;

// ---- FMI 3.0 signatures -------------------------------------------------------------
type F3Log = unsafe extern "C" fn(Ptr, Status, *const c_char, *const c_char);
type F3Instantiate = unsafe extern "C" fn(
    *const c_char, // instanceName
    *const c_char, // instantiationToken
    *const c_char, // resourcePath
    bool,          // visible
    bool,          // loggingOn
    bool,          // eventModeUsed
    bool,          // earlyReturnAllowed
    *const Vr,     // requiredIntermediateVariables
    usize,
    Ptr,           // instanceEnvironment
    Option<F3Log>, // logMessage
    Ptr,           // intermediateUpdate (NULL)
) -> Ptr;
type F3Free = unsafe extern "C" fn(Ptr);
type F3EnterInit = unsafe extern "C" fn(Ptr, bool, f64, f64, bool, f64) -> Status;
type F3Simple = unsafe extern "C" fn(Ptr) -> Status;
type F3DoStep =
    unsafe extern "C" fn(Ptr, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
type F3GetF64 = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut f64, usize) -> Status;
type F3SetF64 = unsafe extern "C" fn(Ptr, *const Vr, usize, *const f64, usize) -> Status;
type F3GetI32 = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut i32, usize) -> Status;
type F3SetI32 = unsafe extern "C" fn(Ptr, *const Vr, usize, *const i32, usize) -> Status;
type F3GetU64 = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut u64, usize) -> Status;
type F3SetU64 = unsafe extern "C" fn(Ptr, *const Vr, usize, *const u64, usize) -> Status;
type F3GetBool = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut bool, usize) -> Status;
type F3SetBool = unsafe extern "C" fn(Ptr, *const Vr, usize, *const bool, usize) -> Status;
type F3SetStr = unsafe extern "C" fn(Ptr, *const Vr, usize, *const *const c_char, usize) -> Status;

// ---- FMI 2.0 signatures -------------------------------------------------------------
type F2Logger = unsafe extern "C" fn(Ptr, *const c_char, Status, *const c_char, *const c_char, ...);
#[repr(C)]
struct F2Callbacks {
    logger: F2Logger,
    allocate_memory: unsafe extern "C" fn(usize, usize) -> Ptr,
    free_memory: unsafe extern "C" fn(Ptr),
    step_finished: Ptr,
    component_environment: Ptr,
}
type F2Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const F2Callbacks,
    c_int,
    c_int,
) -> Ptr;
type F2Setup = unsafe extern "C" fn(Ptr, c_int, f64, f64, c_int, f64) -> Status;
type F2DoStep = unsafe extern "C" fn(Ptr, f64, f64, c_int) -> Status;
type F2GetReal = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut f64) -> Status;
type F2SetReal = unsafe extern "C" fn(Ptr, *const Vr, usize, *const f64) -> Status;
type F2GetInt = unsafe extern "C" fn(Ptr, *const Vr, usize, *mut c_int) -> Status;
type F2SetInt = unsafe extern "C" fn(Ptr, *const Vr, usize, *const c_int) -> Status;
type F2SetStr = unsafe extern "C" fn(Ptr, *const Vr, usize, *const *const c_char) -> Status;
type F2SetInputDer =
    unsafe extern "C" fn(Ptr, *const Vr, usize, *const c_int, *const f64) -> Status;

// ---- FMU state (same shape in both versions) ----------------------------------------
type GetState = unsafe extern "C" fn(Ptr, *mut Ptr) -> Status;
type SetState = unsafe extern "C" fn(Ptr, Ptr) -> Status;
type FreeState = unsafe extern "C" fn(Ptr, *mut Ptr) -> Status;
type SerSize = unsafe extern "C" fn(Ptr, Ptr, *mut usize) -> Status;
type Ser = unsafe extern "C" fn(Ptr, Ptr, *mut u8, usize) -> Status;
type DeSer = unsafe extern "C" fn(Ptr, *const u8, usize, *mut Ptr) -> Status;

unsafe extern "C" {
    fn tp_fmi2_logger(
        env: Ptr,
        instance: *const c_char,
        status: Status,
        category: *const c_char,
        fmt: *const c_char,
        ...
    );
    fn tp_fmi2_calloc(n: usize, size: usize) -> Ptr;
    fn tp_fmi2_free(p: Ptr);
}

#[derive(Clone, Copy)]
struct StateFns {
    get: GetState,
    set: SetState,
    free: FreeState,
    ser: Option<(SerSize, Ser, DeSer)>,
}

#[derive(Clone, Copy)]
enum Fns {
    V3 {
        instantiate: F3Instantiate,
        free: F3Free,
        enter_init: F3EnterInit,
        exit_init: F3Simple,
        terminate: F3Simple,
        do_step: F3DoStep,
        get_f64: F3GetF64,
        set_f64: F3SetF64,
        get_i32: F3GetI32,
        set_i32: F3SetI32,
        get_u64: F3GetU64,
        set_u64: F3SetU64,
        get_bool: F3GetBool,
        set_bool: F3SetBool,
        set_str: F3SetStr,
        enter_config: Option<F3Simple>,
        exit_config: Option<F3Simple>,
    },
    V2 {
        instantiate: F2Instantiate,
        free: F3Free,
        setup: F2Setup,
        enter_init: F3Simple,
        exit_init: F3Simple,
        terminate: F3Simple,
        do_step: F2DoStep,
        get_real: F2GetReal,
        set_real: F2SetReal,
        get_int: F2GetInt,
        set_int: F2SetInt,
        get_bool: F2GetInt,
        set_bool: F2SetInt,
        set_str: F2SetStr,
        set_input_der: Option<F2SetInputDer>,
    },
}

/// A loaded FMU binary with every required function resolved.
pub struct Api {
    fns: Fns,
    state: Option<StateFns>,
    path: PathBuf,
    // Keep last: the library must outlive the function pointers above.
    _lib: Library,
}

impl std::fmt::Debug for Api {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Api")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

fn sym<T: Copy>(lib: &Library, path: &Path, name: &str) -> Result<T> {
    // SAFETY: T is the function-pointer type the FMI standard gives for `name`.
    let s = unsafe { lib.get::<T>(name) }.map_err(|_| Error::MissingSymbol {
        path: path.to_path_buf(),
        symbol: name.to_string(),
    })?;
    Ok(*s)
}

fn opt_sym<T: Copy>(lib: &Library, name: &str) -> Option<T> {
    // SAFETY: as in `sym`.
    unsafe { lib.get::<T>(name) }.ok().map(|s| *s)
}

impl Api {
    /// Opens `path` and resolves the functions for `version`. State functions are
    /// required when `need_state` (the FMU declares canGetAndSetFMUState), serialization
    /// when `need_serialize`; `fmi2SetRealInputDerivatives` when `need_input_der`.
    pub fn load(
        path: &Path,
        version: FmiVersion,
        need_state: bool,
        need_serialize: bool,
        need_input_der: bool,
    ) -> Result<Self> {
        // SAFETY: loading runs the library's initialisers; an FMU binary is trusted code
        // by the nature of FMI (the user asked to run it).
        let lib = unsafe { Library::new(path) }.map_err(|e| Error::Library {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let p = path;
        let fns = match version {
            FmiVersion::V3 => Fns::V3 {
                instantiate: sym(&lib, p, "fmi3InstantiateCoSimulation")?,
                free: sym(&lib, p, "fmi3FreeInstance")?,
                enter_init: sym(&lib, p, "fmi3EnterInitializationMode")?,
                exit_init: sym(&lib, p, "fmi3ExitInitializationMode")?,
                terminate: sym(&lib, p, "fmi3Terminate")?,
                do_step: sym(&lib, p, "fmi3DoStep")?,
                get_f64: sym(&lib, p, "fmi3GetFloat64")?,
                set_f64: sym(&lib, p, "fmi3SetFloat64")?,
                get_i32: sym(&lib, p, "fmi3GetInt32")?,
                set_i32: sym(&lib, p, "fmi3SetInt32")?,
                get_u64: sym(&lib, p, "fmi3GetUInt64")?,
                set_u64: sym(&lib, p, "fmi3SetUInt64")?,
                get_bool: sym(&lib, p, "fmi3GetBoolean")?,
                set_bool: sym(&lib, p, "fmi3SetBoolean")?,
                set_str: sym(&lib, p, "fmi3SetString")?,
                enter_config: opt_sym(&lib, "fmi3EnterConfigurationMode"),
                exit_config: opt_sym(&lib, "fmi3ExitConfigurationMode"),
            },
            FmiVersion::V2 => Fns::V2 {
                instantiate: sym(&lib, p, "fmi2Instantiate")?,
                free: sym(&lib, p, "fmi2FreeInstance")?,
                setup: sym(&lib, p, "fmi2SetupExperiment")?,
                enter_init: sym(&lib, p, "fmi2EnterInitializationMode")?,
                exit_init: sym(&lib, p, "fmi2ExitInitializationMode")?,
                terminate: sym(&lib, p, "fmi2Terminate")?,
                do_step: sym(&lib, p, "fmi2DoStep")?,
                get_real: sym(&lib, p, "fmi2GetReal")?,
                set_real: sym(&lib, p, "fmi2SetReal")?,
                get_int: sym(&lib, p, "fmi2GetInteger")?,
                set_int: sym(&lib, p, "fmi2SetInteger")?,
                get_bool: sym(&lib, p, "fmi2GetBoolean")?,
                set_bool: sym(&lib, p, "fmi2SetBoolean")?,
                set_str: sym(&lib, p, "fmi2SetString")?,
                set_input_der: if need_input_der {
                    Some(sym(&lib, p, "fmi2SetRealInputDerivatives")?)
                } else {
                    opt_sym(&lib, "fmi2SetRealInputDerivatives")
                },
            },
        };
        let names: [&str; 6] = match version {
            FmiVersion::V3 => [
                "fmi3GetFMUState",
                "fmi3SetFMUState",
                "fmi3FreeFMUState",
                "fmi3SerializedFMUStateSize",
                "fmi3SerializeFMUState",
                "fmi3DeserializeFMUState",
            ],
            FmiVersion::V2 => [
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2FreeFMUstate",
                "fmi2SerializedFMUstateSize",
                "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate",
            ],
        };
        let state = if need_state {
            let ser = if need_serialize {
                Some((
                    sym(&lib, p, names[3])?,
                    sym(&lib, p, names[4])?,
                    sym(&lib, p, names[5])?,
                ))
            } else {
                None
            };
            Some(StateFns {
                get: sym(&lib, p, names[0])?,
                set: sym(&lib, p, names[1])?,
                free: sym(&lib, p, names[2])?,
                ser,
            })
        } else {
            None
        };
        Ok(Self {
            fns,
            state,
            path: path.to_path_buf(),
            _lib: lib,
        })
    }

    /// FMI version of the resolved functions.
    pub fn version(&self) -> FmiVersion {
        match self.fns {
            Fns::V3 { .. } => FmiVersion::V3,
            Fns::V2 { .. } => FmiVersion::V2,
        }
    }

    /// Whether input derivatives can be set (FMI 2 `fmi2SetRealInputDerivatives`).
    pub fn has_input_derivatives(&self) -> bool {
        matches!(
            self.fns,
            Fns::V2 {
                set_input_der: Some(_),
                ..
            }
        )
    }
}

/// Messages an instance logged, shared with the logger callbacks.
#[derive(Debug, Default)]
pub struct LogState {
    /// Instance name.
    pub name: String,
    /// Echo every message to stderr.
    pub echo: bool,
    /// The last message with status Warning or worse.
    pub last_problem: Mutex<String>,
    /// Count of messages with status Warning or worse.
    pub problems: Mutex<Vec<String>>,
}

impl LogState {
    fn record(&self, status: Status, category: &str, msg: &str) {
        let seen = self.problems.lock().map(|p| p.len()).unwrap_or(0);
        if self.echo || (status >= WARNING && seen < 20) {
            eprintln!("[{}] {} {category}: {msg}", self.name, status_name(status));
        } else if status >= WARNING && seen == 20 {
            eprintln!(
                "[{}] further warnings are only counted (see summary.json)",
                self.name
            );
        }
        if status >= WARNING {
            if let Ok(mut l) = self.last_problem.lock() {
                *l = msg.to_string();
            }
            if let Ok(mut p) = self.problems.lock()
                && p.len() < 100
            {
                p.push(format!("{} {category}: {msg}", status_name(status)));
            }
        }
    }
}

/// Environment block handed to the C shim (layout matches `tp_log_env`).
#[repr(C)]
struct LogEnv {
    sink: unsafe extern "C" fn(Ptr, *const c_char, Status, *const c_char, *const c_char),
    user: Ptr,
}

fn cstr_lossy(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings valid for the call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// Non-variadic sink called by the C shim with the formatted FMI 2 message.
unsafe extern "C" fn log_sink(
    user: Ptr,
    _inst: *const c_char,
    status: Status,
    category: *const c_char,
    msg: *const c_char,
) {
    if user.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `user` is the `LogState` owned by the Instance, alive while it lives.
        let st = unsafe { &*(user as *const LogState) };
        st.record(status, &cstr_lossy(category), &cstr_lossy(msg));
    });
}

/// FMI 3 logMessage callback.
unsafe extern "C" fn log3(env: Ptr, status: Status, category: *const c_char, msg: *const c_char) {
    if env.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `env` is the `LogState` owned by the Instance, alive while it lives.
        let st = unsafe { &*(env as *const LogState) };
        st.record(status, &cstr_lossy(category), &cstr_lossy(msg));
    });
}

/// Outcome of a `doStep` that did not fail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// The step was completed.
    Done,
    /// The FMU refused the step (Discard); it may be retried smaller after a rollback.
    Discard,
    /// The FMU asks to end the simulation.
    Terminate,
}

/// Lifecycle stage of an instance, for RAII clean-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Instantiated,
    Initialized,
    Terminated,
}

/// A live FMU instance; terminated and freed on drop.
pub struct Instance {
    api: Arc<Api>,
    ptr: Ptr,
    stage: Stage,
    log: Box<LogState>,
    _env: Box<LogEnv>,
    _callbacks: Option<Box<F2Callbacks>>,
    states: Vec<Ptr>,
    failed: std::cell::Cell<Status>,
    scratch_i32: Vec<c_int>,
    scratch_bool: Vec<bool>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.log.name)
            .field("stage", &self.stage)
            .finish_non_exhaustive()
    }
}

// SAFETY: an FMI instance may be used from any thread as long as calls are not
// concurrent; `&mut self` on every call guarantees that.
unsafe impl Send for Instance {}

fn cstring(s: &str, what: &str) -> Result<CString> {
    CString::new(s).map_err(|_| Error::Usage(format!("{what} '{s}' contains a NUL byte")))
}

impl Instance {
    /// Instantiates a co-simulation instance. `resources` is the FMU's `resources/`
    /// folder (passed as a path for FMI 3, as a `file://` URI for FMI 2).
    pub fn new(
        api: Arc<Api>,
        name: &str,
        token: &str,
        resources: &Path,
        echo_log: bool,
    ) -> Result<Self> {
        let log = Box::new(LogState {
            name: name.to_string(),
            echo: echo_log,
            ..Default::default()
        });
        let user = &*log as *const LogState as Ptr;
        let env = Box::new(LogEnv {
            sink: log_sink,
            user,
        });
        let c_name = cstring(name, "instance name")?;
        let c_token = cstring(token, "instantiation token")?;
        let mut res = resources.to_string_lossy().into_owned();
        if !res.ends_with('/') {
            res.push('/');
        }
        let mut callbacks = None;
        let ptr = match api.fns {
            Fns::V3 { instantiate, .. } => {
                let c_res = cstring(&res, "resource path")?;
                // SAFETY: all pointers are valid NUL-terminated strings / the boxed LogState,
                // which outlives the instance (dropped after fmi3FreeInstance).
                unsafe {
                    instantiate(
                        c_name.as_ptr(),
                        c_token.as_ptr(),
                        c_res.as_ptr(),
                        false,
                        echo_log,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        user,
                        Some(log3),
                        std::ptr::null_mut(),
                    )
                }
            }
            Fns::V2 { instantiate, .. } => {
                let uri = format!("file://{res}");
                let c_res = cstring(&uri, "resource URI")?;
                let cb = Box::new(F2Callbacks {
                    logger: tp_fmi2_logger,
                    allocate_memory: tp_fmi2_calloc,
                    free_memory: tp_fmi2_free,
                    step_finished: std::ptr::null_mut(),
                    component_environment: &*env as *const LogEnv as Ptr,
                });
                // SAFETY: the callbacks struct and env are boxed and kept alive in the
                // Instance until after fmi2FreeInstance (FMI 2 requires this).
                let p = unsafe {
                    instantiate(
                        c_name.as_ptr(),
                        1,
                        c_token.as_ptr(),
                        c_res.as_ptr(),
                        &*cb,
                        0,
                        c_int::from(echo_log),
                    )
                };
                callbacks = Some(cb);
                p
            }
        };
        if ptr.is_null() {
            let msg = log
                .last_problem
                .lock()
                .map(|m| m.clone())
                .unwrap_or_default();
            return Err(Error::Fmi {
                instance: name.to_string(),
                function: "instantiate",
                status: "NULL",
                message: msg,
            });
        }
        Ok(Self {
            api,
            ptr,
            stage: Stage::Instantiated,
            log,
            _env: env,
            _callbacks: callbacks,
            states: Vec::new(),
            failed: std::cell::Cell::new(OK),
            scratch_i32: Vec::new(),
            scratch_bool: Vec::new(),
        })
    }

    /// Instance name.
    pub fn name(&self) -> &str {
        &self.log.name
    }

    /// Problems (warnings and errors) the instance has logged.
    pub fn logged_problems(&self) -> Vec<String> {
        self.log
            .problems
            .lock()
            .map(|p| p.clone())
            .unwrap_or_default()
    }

    /// FMI 2 calls take one value per reference: a shorter buffer would be overrun.
    fn check_len2(&self, refs: usize, values: usize) -> Result<()> {
        if refs == values {
            Ok(())
        } else {
            Err(Error::Usage(format!(
                "instance '{}': FMI 2 needs one value per reference ({refs} references, {values} values)",
                self.log.name
            )))
        }
    }

    fn check(&self, function: &'static str, s: Status) -> Result<()> {
        match s {
            OK | WARNING => Ok(()),
            _ => Err(self.fmi_err(function, s)),
        }
    }

    fn fmi_err(&self, function: &'static str, s: Status) -> Error {
        if s >= ERROR && s > self.failed.get() {
            self.failed.set(s);
        }
        Error::Fmi {
            instance: self.log.name.clone(),
            function,
            status: status_name(s),
            message: self
                .log
                .last_problem
                .lock()
                .map(|m| m.clone())
                .unwrap_or_default(),
        }
    }

    /// FMI 3 `EnterConfigurationMode` (to set structural parameters after instantiation).
    pub fn enter_configuration_mode(&mut self) -> Result<()> {
        self.configuration_call(true)
    }

    /// FMI 3 `ExitConfigurationMode`.
    pub fn exit_configuration_mode(&mut self) -> Result<()> {
        self.configuration_call(false)
    }

    fn configuration_call(&mut self, enter: bool) -> Result<()> {
        let name = if enter {
            "fmi3EnterConfigurationMode"
        } else {
            "fmi3ExitConfigurationMode"
        };
        let f = match self.api.fns {
            Fns::V3 {
                enter_config,
                exit_config,
                ..
            } => {
                if enter {
                    enter_config
                } else {
                    exit_config
                }
            }
            Fns::V2 { .. } => {
                return Err(Error::Usage(
                    "configuration mode does not exist in FMI 2.0".into(),
                ));
            }
        };
        let f = f.ok_or_else(|| Error::MissingSymbol {
            path: self.api.path.clone(),
            symbol: name.to_string(),
        })?;
        // SAFETY: live instance of this API.
        let s = unsafe { f(self.ptr) };
        self.check(name, s)
    }

    /// `SetupExperiment` (FMI 2) + `EnterInitializationMode`.
    pub fn enter_initialization(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<()> {
        let (td, tol) = (tolerance.is_some(), tolerance.unwrap_or(0.0));
        let (sd, st) = (stop.is_some(), stop.unwrap_or(0.0));
        match self.api.fns {
            // SAFETY: ptr is a live instance of this API.
            Fns::V3 { enter_init, .. } => {
                let s = unsafe { enter_init(self.ptr, td, tol, start, sd, st) };
                self.check("fmi3EnterInitializationMode", s)?;
            }
            Fns::V2 {
                setup, enter_init, ..
            } => {
                // SAFETY: as above.
                let s =
                    unsafe { setup(self.ptr, c_int::from(td), tol, start, c_int::from(sd), st) };
                self.check("fmi2SetupExperiment", s)?;
                // SAFETY: as above.
                let s = unsafe { enter_init(self.ptr) };
                self.check("fmi2EnterInitializationMode", s)?;
            }
        }
        self.stage = Stage::Initialized;
        Ok(())
    }

    /// `ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<()> {
        let (f, name) = match self.api.fns {
            Fns::V3 { exit_init, .. } => (exit_init, "fmi3ExitInitializationMode"),
            Fns::V2 { exit_init, .. } => (exit_init, "fmi2ExitInitializationMode"),
        };
        // SAFETY: ptr is a live instance of this API.
        let s = unsafe { f(self.ptr) };
        self.check(name, s)
    }

    /// `DoStep(t, h)`. Error/Fatal become `Err`; Discard is an outcome.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        match self.api.fns {
            Fns::V3 { do_step, .. } => {
                let (mut ev, mut term, mut early, mut last) = (false, false, false, t);
                // SAFETY: out-pointers are valid locals.
                let s = unsafe {
                    do_step(
                        self.ptr, t, h, false, &mut ev, &mut term, &mut early, &mut last,
                    )
                };
                match s {
                    OK | WARNING if term => Ok(StepOutcome::Terminate),
                    OK | WARNING => Ok(StepOutcome::Done),
                    DISCARD if term => Ok(StepOutcome::Terminate),
                    DISCARD => Ok(StepOutcome::Discard),
                    _ => Err(self.fmi_err("fmi3DoStep", s)),
                }
            }
            Fns::V2 { do_step, .. } => {
                // SAFETY: ptr is a live instance.
                let s = unsafe { do_step(self.ptr, t, h, 0) };
                match s {
                    OK | WARNING => Ok(StepOutcome::Done),
                    DISCARD => Ok(StepOutcome::Discard),
                    _ => Err(self.fmi_err("fmi2DoStep", s)),
                }
            }
        }
    }

    /// Gets Float64/Real values. FMI 3: `out.len()` is the total number of array
    /// elements of `vrs`; FMI 2: one value per reference.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        match self.api.fns {
            // SAFETY: slices give valid pointers and lengths.
            Fns::V3 { get_f64, .. } => {
                let s = unsafe {
                    get_f64(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    )
                };
                self.check("fmi3GetFloat64", s)
            }
            Fns::V2 { get_real, .. } => {
                self.check_len2(vrs.len(), out.len())?;
                // SAFETY: as above, lengths equal.
                let s = unsafe { get_real(self.ptr, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                self.check("fmi2GetReal", s)
            }
        }
    }

    /// Sets Float64/Real values (see [`Instance::get_real`] for lengths).
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Result<()> {
        match self.api.fns {
            // SAFETY: slices give valid pointers and lengths.
            Fns::V3 { set_f64, .. } => {
                let s = unsafe {
                    set_f64(self.ptr, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len())
                };
                self.check("fmi3SetFloat64", s)
            }
            Fns::V2 { set_real, .. } => {
                self.check_len2(vrs.len(), vals.len())?;
                // SAFETY: as above.
                let s = unsafe { set_real(self.ptr, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
                self.check("fmi2SetReal", s)
            }
        }
    }

    /// Sets FMI 2 input derivatives of order `order` (1 or 2) for scalar reals.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], order: i32, vals: &[f64]) -> Result<()> {
        match self.api.fns {
            Fns::V2 {
                set_input_der: Some(f),
                ..
            } => {
                let orders = vec![order; vrs.len()];
                // SAFETY: equal-length slices.
                let s = unsafe {
                    f(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        orders.as_ptr(),
                        vals.as_ptr(),
                    )
                };
                self.check("fmi2SetRealInputDerivatives", s)
            }
            _ => Err(Error::Usage(format!(
                "instance '{}' cannot interpolate inputs",
                self.log.name
            ))),
        }
    }

    /// Gets Int32/Integer values.
    pub fn get_int(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<()> {
        if self.api.version() == FmiVersion::V2 {
            self.check_len2(vrs.len(), out.len())?;
        }
        let s = match self.api.fns {
            // SAFETY: slices give valid pointers and lengths.
            Fns::V3 { get_i32, .. } => unsafe {
                get_i32(
                    self.ptr,
                    vrs.as_ptr(),
                    vrs.len(),
                    out.as_mut_ptr(),
                    out.len(),
                )
            },
            // SAFETY: c_int is i32 on supported platforms.
            Fns::V2 { get_int, .. } => unsafe {
                get_int(self.ptr, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
            },
        };
        self.check("GetInt32/GetInteger", s)
    }

    /// Sets Int32/Integer values.
    pub fn set_int(&mut self, vrs: &[u32], vals: &[i32]) -> Result<()> {
        if self.api.version() == FmiVersion::V2 {
            self.check_len2(vrs.len(), vals.len())?;
        }
        let s = match self.api.fns {
            // SAFETY: slices give valid pointers and lengths.
            Fns::V3 { set_i32, .. } => unsafe {
                set_i32(self.ptr, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len())
            },
            // SAFETY: as above.
            Fns::V2 { set_int, .. } => unsafe {
                set_int(self.ptr, vrs.as_ptr(), vrs.len(), vals.as_ptr())
            },
        };
        self.check("SetInt32/SetInteger", s)
    }

    /// Gets FMI 3 UInt64 values.
    pub fn get_u64(&mut self, vrs: &[u32], out: &mut [u64]) -> Result<()> {
        match self.api.fns {
            Fns::V3 { get_u64, .. } => {
                // SAFETY: slices give valid pointers and lengths.
                let s = unsafe {
                    get_u64(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    )
                };
                self.check("fmi3GetUInt64", s)
            }
            Fns::V2 { .. } => Err(Error::Usage(
                "UInt64 variables do not exist in FMI 2.0".into(),
            )),
        }
    }

    /// Sets FMI 3 UInt64 values.
    pub fn set_u64(&mut self, vrs: &[u32], vals: &[u64]) -> Result<()> {
        match self.api.fns {
            Fns::V3 { set_u64, .. } => {
                // SAFETY: slices give valid pointers and lengths.
                let s = unsafe {
                    set_u64(self.ptr, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len())
                };
                self.check("fmi3SetUInt64", s)
            }
            Fns::V2 { .. } => Err(Error::Usage(
                "UInt64 variables do not exist in FMI 2.0".into(),
            )),
        }
    }

    /// Gets Boolean values.
    pub fn get_bool(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<()> {
        if self.api.version() == FmiVersion::V2 {
            self.check_len2(vrs.len(), out.len())?;
        }
        let s = match self.api.fns {
            Fns::V3 { get_bool, .. } => {
                // SAFETY: slices give valid pointers and lengths.
                unsafe {
                    get_bool(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    )
                }
            }
            Fns::V2 { get_bool, .. } => {
                self.scratch_i32.resize(vrs.len(), 0);
                // SAFETY: scratch has vrs.len() elements.
                let s = unsafe {
                    get_bool(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        self.scratch_i32.as_mut_ptr(),
                    )
                };
                for (o, &v) in out.iter_mut().zip(&self.scratch_i32) {
                    *o = v != 0;
                }
                s
            }
        };
        self.check("GetBoolean", s)
    }

    /// Sets Boolean values.
    pub fn set_bool(&mut self, vrs: &[u32], vals: &[bool]) -> Result<()> {
        if self.api.version() == FmiVersion::V2 {
            self.check_len2(vrs.len(), vals.len())?;
        }
        let s = match self.api.fns {
            Fns::V3 { set_bool, .. } => {
                self.scratch_bool.clear();
                self.scratch_bool.extend_from_slice(vals);
                // SAFETY: slices give valid pointers and lengths.
                unsafe {
                    set_bool(
                        self.ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        self.scratch_bool.as_ptr(),
                        vals.len(),
                    )
                }
            }
            Fns::V2 { set_bool, .. } => {
                self.scratch_i32.clear();
                self.scratch_i32
                    .extend(vals.iter().map(|&b| c_int::from(b)));
                // SAFETY: scratch has vrs.len() elements.
                unsafe { set_bool(self.ptr, vrs.as_ptr(), vrs.len(), self.scratch_i32.as_ptr()) }
            }
        };
        self.check("SetBoolean", s)
    }

    /// Sets one String value.
    pub fn set_string(&mut self, vr: u32, val: &str) -> Result<()> {
        let c = cstring(val, "string value")?;
        let p = c.as_ptr();
        let s = match self.api.fns {
            // SAFETY: one valid pointer to a NUL-terminated string.
            Fns::V3 { set_str, .. } => unsafe { set_str(self.ptr, &vr, 1, &p, 1) },
            // SAFETY: as above.
            Fns::V2 { set_str, .. } => unsafe { set_str(self.ptr, &vr, 1, &p) },
        };
        self.check("SetString", s)
    }

    fn state_fns(&self) -> Result<StateFns> {
        self.api.state.ok_or_else(|| {
            Error::Usage(format!(
                "instance '{}': the FMU does not declare canGetAndSetFMUState; rollback impossible",
                self.log.name
            ))
        })
    }

    /// Saves the FMU state into `slot` (reusing its memory when it already holds one).
    pub fn save_state(&mut self, slot: usize) -> Result<()> {
        let f = self.state_fns()?;
        if self.states.len() <= slot {
            self.states.resize(slot + 1, std::ptr::null_mut());
        }
        // SAFETY: the slot holds NULL or a state from this instance; FMI overwrites it in place.
        let s = unsafe { (f.get)(self.ptr, &mut self.states[slot]) };
        self.check("GetFMUState", s)
    }

    /// Restores the state saved in `slot`.
    pub fn restore_state(&mut self, slot: usize) -> Result<()> {
        let f = self.state_fns()?;
        let st = self
            .states
            .get(slot)
            .copied()
            .unwrap_or(std::ptr::null_mut());
        if st.is_null() {
            return Err(Error::Usage(format!(
                "instance '{}': no saved state in slot {slot}",
                self.log.name
            )));
        }
        // SAFETY: st is a state obtained from this instance.
        let s = unsafe { (f.set)(self.ptr, st) };
        self.check("SetFMUState", s)
    }

    /// Serializes the state in `slot` to bytes.
    pub fn serialize_state(&mut self, slot: usize) -> Result<Vec<u8>> {
        let f = self.state_fns()?;
        let (size_f, ser_f, _) = f.ser.ok_or_else(|| {
            Error::Usage(format!(
                "instance '{}': the FMU cannot serialize its state",
                self.log.name
            ))
        })?;
        let st = self
            .states
            .get(slot)
            .copied()
            .unwrap_or(std::ptr::null_mut());
        if st.is_null() {
            return Err(Error::Usage(format!(
                "instance '{}': no saved state in slot {slot}",
                self.log.name
            )));
        }
        let mut n = 0usize;
        // SAFETY: valid state and out-pointer.
        let s = unsafe { size_f(self.ptr, st, &mut n) };
        self.check("SerializedFMUStateSize", s)?;
        let mut buf = vec![0u8; n];
        // SAFETY: buf has n bytes.
        let s = unsafe { ser_f(self.ptr, st, buf.as_mut_ptr(), n) };
        self.check("SerializeFMUState", s)?;
        Ok(buf)
    }

    /// Deserializes bytes into `slot` (restore it with [`Instance::restore_state`]).
    pub fn deserialize_state(&mut self, slot: usize, bytes: &[u8]) -> Result<()> {
        let f = self.state_fns()?;
        let (_, _, de_f) = f.ser.ok_or_else(|| {
            Error::Usage(format!(
                "instance '{}': the FMU cannot serialize its state",
                self.log.name
            ))
        })?;
        if self.states.len() <= slot {
            self.states.resize(slot + 1, std::ptr::null_mut());
        }
        if !self.states[slot].is_null() {
            // SAFETY: frees a state of this instance; slot set to NULL by the FMU.
            let _ = unsafe { (f.free)(self.ptr, &mut self.states[slot]) };
            self.states[slot] = std::ptr::null_mut();
        }
        // SAFETY: bytes slice valid; out-pointer valid.
        let s = unsafe {
            de_f(
                self.ptr,
                bytes.as_ptr(),
                bytes.len(),
                &mut self.states[slot],
            )
        };
        self.check("DeserializeFMUState", s)
    }

    /// `Terminate` (idempotent).
    pub fn terminate(&mut self) -> Result<()> {
        if self.stage != Stage::Initialized || self.failed.get() >= ERROR {
            return Ok(());
        }
        self.stage = Stage::Terminated;
        let (f, name) = match self.api.fns {
            Fns::V3 { terminate, .. } => (terminate, "fmi3Terminate"),
            Fns::V2 { terminate, .. } => (terminate, "fmi2Terminate"),
        };
        // SAFETY: live instance.
        let s = unsafe { f(self.ptr) };
        self.check(name, s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.failed.get() == FATAL {
            // FMI: after Fatal no function may be called, not even FreeInstance.
            return;
        }
        if let Some(f) = self.api.state {
            for st in &mut self.states {
                if !st.is_null() {
                    // SAFETY: a state of this instance, freed once.
                    let _ = unsafe { (f.free)(self.ptr, st) };
                    *st = std::ptr::null_mut();
                }
            }
        }
        let _ = self.terminate();
        let free = match self.api.fns {
            Fns::V3 { free, .. } | Fns::V2 { free, .. } => free,
        };
        // SAFETY: ptr is live and freed exactly once; log/env boxes outlive this call.
        unsafe { free(self.ptr) };
    }
}
