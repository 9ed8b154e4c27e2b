//! One FMU instance, independent of the FMI version: the state machine, checked
//! get/set on the value store, stepping, and FMU state snapshots. Safe Rust only; the
//! C entry points in [`crate::fmi3`] and [`crate::fmi2`] are thin wrappers around it.

use serde::{Deserialize, Serialize};

use crate::model::{FmuModel, Log, ModelError};
use crate::values::{Values, fmi2_split_vr};
use crate::variables::{Causality, VarType, Variability, Variable};

/// FMI status codes shared by both versions (same numeric values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Done, with a logged warning.
    Warning = 1,
    /// Not done; the importer may retry (smaller step, after rollback).
    Discard = 2,
    /// Not done; the instance cannot go on (only get, reset, terminate, free).
    Error = 3,
    /// The whole FMU is unusable.
    Fatal = 4,
}

/// Why a call did not succeed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure {
    /// The step was discarded (see [`ModelError::Discard`]).
    #[error("{0}")]
    Discard(String),
    /// A bad argument or a model error: the instance enters the Error state.
    #[error("{0}")]
    Error(String),
    /// The function is not allowed in the current state: returns Error, state unchanged.
    #[error("{0}")]
    IllegalCall(String),
}

impl Failure {
    /// Status reported to the importer.
    pub fn status(&self) -> Status {
        match self {
            Failure::Discard(_) => Status::Discard,
            Failure::Error(_) | Failure::IllegalCall(_) => Status::Error,
        }
    }
}

/// Result of one FMI call.
pub type CallResult<T = ()> = Result<T, Failure>;

/// Which standard the importer speaks (value-reference encoding of arrays differs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Version {
    /// FMI 2.0: arrays as `name[k]` scalars.
    Fmi2,
    /// FMI 3.0: arrays addressed as a whole.
    Fmi3,
}

/// The FMI state machine (co-simulation states of both versions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// After instantiate / reset.
    Instantiated,
    /// FMI 3 Configuration Mode (structural parameters settable).
    Configuration,
    /// Between enter/exit initialization mode.
    Initialization,
    /// FMI 3 Event Mode (only when the importer asked for it; this layer has no events).
    Event,
    /// Stepping (FMI 2: stepComplete).
    Step,
    /// After terminate.
    Terminated,
    /// After a call returned Error.
    Error,
}

/// The importer's logger, behind the version-specific callback.
pub trait HostLogger {
    /// Sends one message (already formatted; callers pass it through "%s").
    fn log(&self, status: Status, category: &str, message: &str);
}

/// A logger that drops everything (callback was NULL).
#[derive(Debug)]
pub struct NoLogger;
impl HostLogger for NoLogger {
    fn log(&self, _: Status, _: &str, _: &str) {}
}

/// Log categories this layer declares in both model descriptions.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Warnings"),
    ("logStatusDiscard", "Discarded steps"),
    ("logStatusError", "Errors"),
    ("logAll", "Everything, including informational messages"),
];

struct ModelLog<'a> {
    host: &'a dyn HostLogger,
    on: bool,
}

impl Log for ModelLog<'_> {
    fn info(&self, message: &str) {
        if self.on {
            self.host.log(Status::Ok, "logAll", message);
        }
    }
    fn warning(&self, message: &str) {
        if self.on {
            self.host.log(Status::Warning, "logStatusWarning", message);
        }
    }
}

/// Everything that `get/setFMUState` saves and restores.
#[derive(Serialize, Deserialize)]
#[serde(bound = "M: FmuModel")]
pub struct Snapshot<M: FmuModel> {
    phase: Phase,
    time: f64,
    start_time: f64,
    values: Values,
    model: Option<M>,
    dirty: bool,
    /// Lazy outputs are up to date with the state.
    lazy_fresh: bool,
    /// Inputs were set since the last step: direct-feedthrough outputs are stale.
    inputs_changed: bool,
}

// Clone by hand so that `clone_from` reaches the model's `clone_from`: a model can
// then restore a snapshot into its live, expensive-to-build state (factorizations,
// neighbour lists) instead of rebuilding it.
impl<M: FmuModel> Clone for Snapshot<M> {
    fn clone(&self) -> Self {
        Snapshot {
            phase: self.phase,
            time: self.time,
            start_time: self.start_time,
            values: self.values.clone(),
            model: self.model.clone(),
            dirty: self.dirty,
            lazy_fresh: self.lazy_fresh,
            inputs_changed: self.inputs_changed,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.phase = source.phase;
        self.time = source.time;
        self.start_time = source.start_time;
        self.values.clone_from(&source.values);
        self.model.clone_from(&source.model);
        self.dirty = source.dirty;
        self.lazy_fresh = source.lazy_fresh;
        self.inputs_changed = source.inputs_changed;
    }
}

impl<M: FmuModel> std::fmt::Debug for Snapshot<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Snapshot")
            .field("phase", &self.phase)
            .field("time", &self.time)
            .finish()
    }
}

const SERIAL_MAGIC: &[u8; 8] = b"FMIXSTv1";

/// One instance of model `M`.
pub struct Instance<M: FmuModel> {
    /// Name given at instantiation (prefix of every log message).
    pub name: String,
    version: Version,
    logger: Box<dyn HostLogger>,
    logging_on: bool,
    event_mode_used: bool,
    /// Set after a panic: every later call except free returns Error.
    pub(crate) poisoned: bool,
    state: Snapshot<M>,
    /// Float values before the current step (restored when a step fails).
    pre_step_floats: Vec<f64>,
    /// C copies of the strings handed out by the last string get (valid until the next).
    string_cache: Vec<std::ffi::CString>,
}

impl<M: FmuModel> std::fmt::Debug for Instance<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("model", &M::INFO.model_identifier)
            .field("phase", &self.state.phase)
            .field("time", &self.state.time)
            .finish()
    }
}

fn vars<M: FmuModel>() -> &'static [Variable] {
    M::VARIABLES
}

impl<M: FmuModel> Instance<M> {
    /// A new instance in the Instantiated state. The token is checked against the model's.
    pub fn new(
        name: &str,
        token: Option<&str>,
        version: Version,
        logger: Box<dyn HostLogger>,
        logging_on: bool,
        event_mode_used: bool,
    ) -> CallResult<Self> {
        if name.trim().is_empty() {
            return Err(Failure::Error("instanceName must not be empty".into()));
        }
        if let Some(t) = token
            && t != M::INFO.instantiation_token
        {
            return Err(Failure::Error(format!(
                "instantiation token '{t}' does not match this FMU's '{}' (modelDescription.xml from another build?)",
                M::INFO.instantiation_token
            )));
        }
        crate::variables::check_table(vars::<M>())
            .map_err(|e| Failure::Error(format!("variable table: {e}")))?;
        Ok(Instance {
            name: name.to_owned(),
            version,
            logger,
            logging_on,
            event_mode_used,
            poisoned: false,
            state: Snapshot {
                phase: Phase::Instantiated,
                time: 0.0,
                start_time: 0.0,
                values: Values::new(vars::<M>()),
                model: None,
                dirty: true,
                lazy_fresh: false,
                inputs_changed: false,
            },
            pre_step_floats: Vec::new(),
            string_cache: Vec::new(),
        })
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.state.phase
    }

    /// Current simulation time.
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// The value store (read-only).
    pub fn values(&self) -> &Values {
        &self.state.values
    }

    /// The model, once initialized.
    pub fn model(&self) -> Option<&M> {
        self.state.model.as_ref()
    }

    /// Sends a message to the host logger. Errors and discards always go out;
    /// other messages only with logging on.
    pub fn log(&self, status: Status, message: &str) {
        let category = match status {
            Status::Ok => "logAll",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error | Status::Fatal => "logStatusError",
        };
        if self.logging_on || status >= Status::Discard {
            self.logger
                .log(status, category, &format!("{}: {message}", self.name));
        }
    }

    /// Applies a failed call's consequence on the state machine.
    pub fn on_failure(&mut self, failure: &Failure) {
        if let Failure::Error(_) = failure {
            self.state.phase = Phase::Error;
        }
    }

    /// `fmi*SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        for c in categories {
            if !LOG_CATEGORIES.iter().any(|(n, _)| n == c) {
                return Err(Failure::Error(format!(
                    "unknown log category '{c}' (known: {})",
                    LOG_CATEGORIES
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        }
        self.logging_on = on;
        Ok(())
    }

    fn require(&self, call: &str, allowed: &[Phase]) -> CallResult {
        if allowed.contains(&self.state.phase) {
            Ok(())
        } else {
            Err(Failure::IllegalCall(format!(
                "{call} is not allowed in state {:?} (allowed in: {:?})",
                self.state.phase, allowed
            )))
        }
    }

    /// `fmi3EnterConfigurationMode`.
    pub fn enter_configuration_mode(&mut self) -> CallResult {
        if self.state.phase == Phase::Step {
            return Err(Failure::IllegalCall(
                "fmi3EnterConfigurationMode in Step Mode needs tunable structural parameters; this FMU has none".into(),
            ));
        }
        self.require("fmi3EnterConfigurationMode", &[Phase::Instantiated])?;
        self.state.phase = Phase::Configuration;
        Ok(())
    }

    /// `fmi3ExitConfigurationMode`: array sizes follow the structural parameters from here on.
    pub fn exit_configuration_mode(&mut self) -> CallResult {
        self.require("fmi3ExitConfigurationMode", &[Phase::Configuration])?;
        self.state.values.relayout(vars::<M>());
        self.state.phase = Phase::Instantiated;
        Ok(())
    }

    /// `fmi3EnterInitializationMode` / `fmi2SetupExperiment` + `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        self.require("EnterInitializationMode", &[Phase::Instantiated])?;
        self.set_experiment(start_time, stop_time)?;
        self.state.phase = Phase::Initialization;
        Ok(())
    }

    /// Start and stop time (FMI 2 `fmi2SetupExperiment`).
    pub fn set_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> CallResult {
        self.require("SetupExperiment", &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(Failure::Error(format!(
                "startTime must be finite, was {start_time}"
            )));
        }
        if let Some(stop) = stop_time
            && (stop.is_nan() || stop < start_time)
        {
            return Err(Failure::Error(format!(
                "stopTime ({stop}) must not be before startTime ({start_time})"
            )));
        }
        self.state.start_time = start_time;
        self.state.time = start_time;
        self.set_time_variable();
        Ok(())
    }

    fn set_time_variable(&mut self) {
        if let Some(t) = vars::<M>()
            .iter()
            .find(|v| v.causality == Causality::Independent)
        {
            let time = self.state.time;
            self.state.values.set_f64(t.vr, time);
        }
    }

    /// Builds the model from the current values if anything changed since the last build.
    fn ensure_model(&mut self) -> CallResult {
        if self.state.model.is_some() && !self.state.dirty {
            return Ok(());
        }
        let log = ModelLog {
            host: self.logger.as_ref(),
            on: self.logging_on,
        };
        let model = M::initialize(&mut self.state.values, self.state.start_time, &log)
            .map_err(model_failure)?;
        self.state.model = Some(model);
        self.state.dirty = false;
        self.state.lazy_fresh = false;
        self.check_outputs_finite("initialization")
    }

    /// `fmi*ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.require("ExitInitializationMode", &[Phase::Initialization])?;
        self.ensure_model()?;
        self.state.phase = if self.event_mode_used && self.version == Version::Fmi3 {
            Phase::Event
        } else {
            Phase::Step
        };
        Ok(())
    }

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> CallResult {
        self.require("fmi3EnterEventMode", &[Phase::Step])?;
        self.state.phase = Phase::Event;
        Ok(())
    }

    /// `fmi3EnterStepMode`.
    pub fn enter_step_mode(&mut self) -> CallResult {
        self.require("fmi3EnterStepMode", &[Phase::Event])?;
        self.state.phase = Phase::Step;
        Ok(())
    }

    /// `fmi3UpdateDiscreteStates`: this layer's models have no discrete events.
    pub fn update_discrete_states(&mut self) -> CallResult {
        self.require("fmi3UpdateDiscreteStates", &[Phase::Event])
    }

    /// `fmi*DoStep` from `time` over `step`.
    pub fn do_step(&mut self, time: f64, step: f64) -> CallResult {
        self.require("DoStep", &[Phase::Step])?;
        if step.is_nan() || step <= 0.0 || !step.is_finite() {
            return Err(Failure::Error(format!(
                "communicationStepSize must be positive and finite, was {step}"
            )));
        }
        let now = self.state.time;
        if !time.is_finite() || (time - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(Failure::Error(format!(
                "currentCommunicationPoint {time} does not match the FMU's time {now}"
            )));
        }
        self.save_step_outputs();
        let log = ModelLog {
            host: self.logger.as_ref(),
            on: self.logging_on,
        };
        let Some(model) = self.state.model.as_mut() else {
            return Err(Failure::Error("model not initialized".into()));
        };
        self.state.lazy_fresh = false;
        self.state.inputs_changed = false;
        match model.do_step(&mut self.state.values, now, step, &log) {
            Ok(()) => {
                self.state.time = now + step;
                self.set_time_variable();
                if let Err(f) = self.check_outputs_finite("the step") {
                    self.restore_pre_step_floats();
                    self.state.time = now;
                    self.set_time_variable();
                    return Err(Failure::Discard(f.to_string()));
                }
                Ok(())
            }
            Err(e) => {
                self.restore_pre_step_floats();
                if let ModelError::Discard {
                    last_successful_time: Some(t),
                    ..
                } = &e
                {
                    self.state.time = *t;
                }
                self.set_time_variable();
                Err(model_failure(e))
            }
        }
    }

    /// Float ranges of the outputs a step computes (lazy ones excluded: they are
    /// recomputed on demand anyway).
    fn step_output_ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let values = &self.state.values;
        vars::<M>().iter().enumerate().filter_map(move |(row, v)| {
            let computed = v.ty == VarType::Float64
                && !v.lazy
                && matches!(v.causality, Causality::Output | Causality::Local);
            computed.then(|| {
                let s = values.slot(row);
                s.offset..s.offset + s.len
            })
        })
    }

    fn save_step_outputs(&mut self) {
        let mut saved = std::mem::take(&mut self.pre_step_floats);
        saved.clear();
        let floats = self.state.values.floats();
        for r in self.step_output_ranges() {
            saved.extend_from_slice(&floats[r]);
        }
        self.pre_step_floats = saved;
    }

    fn restore_pre_step_floats(&mut self) {
        let ranges: Vec<_> = self.step_output_ranges().collect();
        let saved = std::mem::take(&mut self.pre_step_floats);
        let floats = self.state.values.floats_mut();
        let mut at = 0;
        for r in ranges {
            let n = r.len();
            if at + n <= saved.len() {
                floats[r].copy_from_slice(&saved[at..at + n]);
            }
            at += n;
        }
        self.pre_step_floats = saved;
    }

    /// Time the model's state is at (FMI 2 `fmi2LastSuccessfulTime`, FMI 3 `lastSuccessfulTime`).
    pub fn last_successful_time(&self) -> f64 {
        self.state.time
    }

    fn check_outputs_finite(&self, when: &str) -> CallResult {
        let values = &self.state.values;
        for v in vars::<M>() {
            if v.ty != VarType::Float64
                || v.lazy
                || !matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter
                )
            {
                continue;
            }
            if let Some(k) = values.f64s(v.vr).iter().position(|x| !x.is_finite()) {
                return Err(Failure::Discard(format!(
                    "output '{}'{} is not finite after {when} at t = {}",
                    v.name,
                    if v.is_array() {
                        format!(" element {k}")
                    } else {
                        String::new()
                    },
                    self.state.time
                )));
            }
        }
        Ok(())
    }

    /// `fmi*Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.require(
            "Terminate",
            &[
                Phase::Step,
                Phase::Event,
                Phase::Initialization,
                Phase::Error,
            ],
        )?;
        self.state.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi*Reset`: back to Instantiated with start values.
    pub fn reset(&mut self) -> CallResult {
        self.state = Snapshot {
            phase: Phase::Instantiated,
            time: 0.0,
            start_time: 0.0,
            values: Values::new(vars::<M>()),
            model: None,
            dirty: true,
            lazy_fresh: false,
            inputs_changed: false,
        };
        Ok(())
    }

    /// Resolves one value reference into (table row, element range) for this version.
    fn resolve(
        &self,
        vr: u32,
        ty: &[VarType],
    ) -> CallResult<(&'static Variable, std::ops::Range<usize>)> {
        let values = &self.state.values;
        let (base, element) = match self.version {
            Version::Fmi3 => (vr, None),
            Version::Fmi2 => fmi2_split_vr(vr),
        };
        let Some(row) = values.row(base) else {
            return Err(Failure::Error(format!("unknown value reference {vr}")));
        };
        let var = &vars::<M>()[row];
        if !ty.contains(&var.ty) {
            return Err(Failure::Error(format!(
                "variable '{}' (value reference {vr}) is a {}, not a {}",
                var.name,
                var.ty.fmi3_name(),
                ty[0].fmi3_name()
            )));
        }
        let slot = values.slot(row);
        let range = match element {
            None if self.version == Version::Fmi2 && var.is_array() => {
                return Err(Failure::Error(format!(
                    "'{}' is an array; in FMI 2.0 address its elements {}[1]..{}[{}]",
                    var.name, var.name, var.name, slot.len
                )));
            }
            None => slot.offset..slot.offset + slot.len,
            Some(k) if var.is_array() && k < slot.len => slot.offset + k..slot.offset + k + 1,
            Some(k) => {
                return Err(Failure::Error(format!(
                    "value reference {vr} addresses element {} of '{}', which has {} elements",
                    k + 1,
                    var.name,
                    slot.len
                )));
            }
        };
        Ok((var, range))
    }

    /// Checks that `var` may be set now.
    fn check_settable(&self, var: &Variable) -> CallResult {
        let phase = self.state.phase;
        let ok = match (var.causality, var.variability) {
            (Causality::StructuralParameter, _) => phase == Phase::Configuration,
            (Causality::Parameter, Variability::Tunable) => matches!(
                phase,
                Phase::Instantiated
                    | Phase::Configuration
                    | Phase::Initialization
                    | Phase::Step
                    | Phase::Event
            ),
            (Causality::Parameter, Variability::Fixed) => {
                matches!(
                    phase,
                    Phase::Instantiated | Phase::Configuration | Phase::Initialization
                )
            }
            (Causality::Input, _) => matches!(
                phase,
                Phase::Instantiated | Phase::Initialization | Phase::Step | Phase::Event
            ),
            _ => {
                return Err(Failure::Error(format!(
                    "variable '{}' has causality {} and variability {}: it cannot be set",
                    var.name,
                    var.causality.as_str(),
                    var.variability.as_str()
                )));
            }
        };
        if ok {
            Ok(())
        } else if var.causality == Causality::StructuralParameter {
            Err(Failure::Error(format!(
                "structural parameter '{}' can only be set in Configuration Mode (call fmi3EnterConfigurationMode after instantiation)",
                var.name
            )))
        } else {
            Err(Failure::Error(format!(
                "variable '{}' ({} {}) cannot be set in state {:?}",
                var.name,
                var.variability.as_str(),
                var.causality.as_str(),
                phase
            )))
        }
    }

    #[inline]
    fn check_range(var: &Variable, x: f64, k: usize) -> CallResult {
        let in_range =
            x.is_finite() && !var.min.is_some_and(|m| x < m) && !var.max.is_some_and(|m| x > m);
        if in_range {
            return Ok(());
        }
        let at = if var.is_array() {
            format!("[{}]", k + 1)
        } else {
            String::new()
        };
        if !x.is_finite() {
            return Err(Failure::Error(format!(
                "value {x} for '{}{at}' is not finite",
                var.name
            )));
        }
        if var.min.is_some_and(|m| x < m) || var.max.is_some_and(|m| x > m) {
            return Err(Failure::Error(format!(
                "value {x} for '{}{at}' is outside its range [{}, {}]{}",
                var.name,
                var.min.map_or("-inf".into(), |m| m.to_string()),
                var.max.map_or("inf".into(), |m| m.to_string()),
                var.unit.map_or(String::new(), |u| format!(" {u}"))
            )));
        }
        Ok(())
    }

    /// Outputs are computed lazily in Initialization Mode (after a set, before exit),
    /// and lazy outputs on their first read after a step.
    fn before_get(&mut self, vrs: &[u32]) -> CallResult {
        if self.state.phase == Phase::Initialization && self.state.dirty {
            self.ensure_model()?;
        }
        if self.state.inputs_changed
            && matches!(self.state.phase, Phase::Step | Phase::Event)
            && let Some(model) = self.state.model.as_mut()
        {
            model
                .refresh_outputs(&mut self.state.values)
                .map_err(model_failure)?;
            self.state.inputs_changed = false;
            self.state.lazy_fresh = false;
        }
        if !self.state.lazy_fresh
            && self.reads_lazy(vrs)
            && let Some(model) = self.state.model.as_mut()
        {
            model
                .refresh_lazy(&mut self.state.values)
                .map_err(model_failure)?;
            self.state.lazy_fresh = true;
        }
        Ok(())
    }

    fn reads_lazy(&self, vrs: &[u32]) -> bool {
        let table = vars::<M>();
        if !table.iter().any(|v| v.lazy) {
            return false;
        }
        vrs.iter().any(|&vr| {
            let base = match self.version {
                Version::Fmi3 => vr,
                Version::Fmi2 => fmi2_split_vr(vr).0,
            };
            self.state.values.row(base).is_some_and(|r| table[r].lazy)
        })
    }

    /// Walks `vrs`, checking each, and calls `visit(store range, value index range)`.
    fn walk(
        &self,
        vrs: &[u32],
        types: &[VarType],
        n_values: usize,
        mut visit: impl FnMut(&'static Variable, std::ops::Range<usize>, usize) -> CallResult,
    ) -> CallResult {
        let mut index = 0;
        for &vr in vrs {
            let (var, range) = self.resolve(vr, types)?;
            let len = range.len();
            if index + len > n_values {
                return Err(Failure::Error(format!(
                    "nValues = {n_values} is too small: '{}' alone needs elements {}..{}",
                    var.name,
                    index,
                    index + len
                )));
            }
            visit(var, range, index)?;
            index += len;
        }
        if index != n_values {
            return Err(Failure::Error(format!(
                "nValues = {n_values} but the value references address {index} values"
            )));
        }
        Ok(())
    }

    /// Get `Float64` values.
    pub fn get_f64(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.before_get(vrs)?;
        let floats = self.state.values.floats();
        self.walk(vrs, &[VarType::Float64], out.len(), |_, r, i| {
            out[i..i + r.len()].copy_from_slice(&floats[r]);
            Ok(())
        })
    }

    /// Set `Float64` values (finite, in range, settable now).
    pub fn set_f64(&mut self, vrs: &[u32], input: &[f64]) -> CallResult {
        self.walk(vrs, &[VarType::Float64], input.len(), |var, r, i| {
            self.check_settable(var)?;
            for (k, &x) in input[i..i + r.len()].iter().enumerate() {
                Self::check_range(var, x, k)?;
            }
            Ok(())
        })?;
        self.store(vrs, &[VarType::Float64], input, Values::floats_mut)
    }

    /// Copies checked `input` into the store (after `walk` validated every reference).
    fn store<T: Clone>(
        &mut self,
        vrs: &[u32],
        types: &[VarType],
        input: &[T],
        storage: fn(&mut Values) -> &mut [T],
    ) -> CallResult {
        let mut index = 0;
        for &vr in vrs {
            let (_, r) = self.resolve(vr, types)?;
            let len = r.len();
            storage(&mut self.state.values)[r].clone_from_slice(&input[index..index + len]);
            index += len;
        }
        self.mark_dirty();
        Ok(())
    }

    fn mark_dirty(&mut self) {
        match self.state.phase {
            Phase::Instantiated | Phase::Configuration | Phase::Initialization => {
                self.state.dirty = true
            }
            Phase::Step | Phase::Event => self.state.inputs_changed = true,
            Phase::Terminated | Phase::Error => {}
        }
    }

    /// Get integer values (`Int32`, `UInt64`; FMI 2 `Integer`) converted by `conv`.
    pub fn get_int<T: Copy>(
        &mut self,
        vrs: &[u32],
        types: &[VarType],
        out: &mut [T],
        conv: impl Fn(i64) -> T,
    ) -> CallResult {
        self.before_get(vrs)?;
        let ints = self.state.values.ints();
        self.walk(vrs, types, out.len(), |_, r, i| {
            for (o, &x) in out[i..i + r.len()].iter_mut().zip(&ints[r]) {
                *o = conv(x);
            }
            Ok(())
        })
    }

    /// Set integer values.
    pub fn set_int(&mut self, vrs: &[u32], types: &[VarType], input: &[i64]) -> CallResult {
        self.walk(vrs, types, input.len(), |var, r, i| {
            self.check_settable(var)?;
            for (k, &x) in input[i..i + r.len()].iter().enumerate() {
                Self::check_range(var, x as f64, k)?;
                if var.ty == VarType::UInt64 && x < 0 {
                    return Err(Failure::Error(format!(
                        "'{}' must not be negative, was {x}",
                        var.name
                    )));
                }
            }
            Ok(())
        })?;
        self.store(vrs, types, input, Values::ints_mut)
    }

    /// Get boolean values.
    pub fn get_bool<T: Copy>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        conv: impl Fn(bool) -> T,
    ) -> CallResult {
        self.before_get(vrs)?;
        let bools = self.state.values.bools();
        self.walk(vrs, &[VarType::Boolean], out.len(), |_, r, i| {
            for (o, &x) in out[i..i + r.len()].iter_mut().zip(&bools[r]) {
                *o = conv(x);
            }
            Ok(())
        })
    }

    /// Set boolean values.
    pub fn set_bool(&mut self, vrs: &[u32], input: &[bool]) -> CallResult {
        self.walk(vrs, &[VarType::Boolean], input.len(), |var, _, _| {
            self.check_settable(var)
        })?;
        self.store(vrs, &[VarType::Boolean], input, Values::bools_mut)
    }

    /// Get string values: pointers to copies owned by the instance, valid until the
    /// next string get.
    pub fn get_str(&mut self, vrs: &[u32], out: &mut [*const std::ffi::c_char]) -> CallResult {
        self.before_get(vrs)?;
        let mut cache = std::mem::take(&mut self.string_cache);
        cache.clear();
        let strings = self.state.values.strings();
        let result = self.walk(vrs, &[VarType::String], out.len(), |_, r, _| {
            for s in &strings[r] {
                cache.push(crate::ffi::to_c_string(s));
            }
            Ok(())
        });
        for (o, c) in out.iter_mut().zip(&cache) {
            *o = c.as_ptr();
        }
        self.string_cache = cache;
        result
    }

    /// Set string values.
    pub fn set_str(&mut self, vrs: &[u32], input: &[&str]) -> CallResult {
        self.walk(vrs, &[VarType::String], input.len(), |var, _, _| {
            self.check_settable(var)
        })?;
        let owned: Vec<String> = input.iter().map(|s| s.to_string()).collect();
        self.store(vrs, &[VarType::String], &owned, Values::strings_mut)
    }

    /// `fmi*GetFMUState`: a full copy of the instance's state.
    pub fn get_state(&self) -> Box<Snapshot<M>> {
        Box::new(self.state.clone())
    }

    /// `fmi*SetFMUState`: restores a copy (also the state-machine phase).
    pub fn set_state(&mut self, snapshot: &Snapshot<M>) {
        self.state.clone_from(snapshot);
    }

    /// Overwrites an existing snapshot in place (FMI allows reusing the state pointer).
    pub fn update_state(&self, snapshot: &mut Snapshot<M>) {
        snapshot.clone_from(&self.state);
    }

    /// `fmi*SerializeFMUState`.
    pub fn serialize_state(snapshot: &Snapshot<M>) -> CallResult<Vec<u8>> {
        let mut bytes = SERIAL_MAGIC.to_vec();
        let token = M::INFO.instantiation_token.as_bytes();
        bytes.extend_from_slice(&(token.len() as u32).to_le_bytes());
        bytes.extend_from_slice(token);
        postcard::to_extend(snapshot, bytes)
            .map_err(|e| Failure::Error(format!("serializing FMU state: {e}")))
    }

    /// `fmi*DeserializeFMUState`: checks the header and that the layout matches this build.
    pub fn deserialize_state(bytes: &[u8]) -> CallResult<Box<Snapshot<M>>> {
        let bad = |why: &str| Failure::Error(format!("serialized FMU state rejected: {why}"));
        let rest = bytes
            .strip_prefix(SERIAL_MAGIC.as_slice())
            .ok_or_else(|| bad("wrong magic bytes"))?;
        let (len, rest) = rest
            .split_at_checked(4)
            .ok_or_else(|| bad("truncated header"))?;
        let len = u32::from_le_bytes([len[0], len[1], len[2], len[3]]) as usize;
        let (token, rest) = rest
            .split_at_checked(len)
            .ok_or_else(|| bad("truncated token"))?;
        if token != M::INFO.instantiation_token.as_bytes() {
            return Err(bad(
                "it was saved by another model or build (instantiation token differs)",
            ));
        }
        let snapshot: Snapshot<M> = postcard::from_bytes(rest).map_err(|e| bad(&e.to_string()))?;
        if !snapshot.values.matches_table(vars::<M>()) {
            return Err(bad("its variable layout does not match this FMU"));
        }
        Ok(Box::new(snapshot))
    }
}

fn model_failure(e: ModelError) -> Failure {
    match e {
        ModelError::Discard { message, .. } => Failure::Discard(message),
        ModelError::Error(message) => Failure::Error(message),
    }
}
