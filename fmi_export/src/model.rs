//! The one trait a model implements to become an FMU.

use serde::{Serialize, de::DeserializeOwned};

use crate::values::Values;
use crate::variables::Variable;

/// Static facts about the model, written into both model descriptions.
#[derive(Debug, Clone, Copy)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier` = cdylib name = `.fmu` file stem.
    pub model_identifier: &'static str,
    /// FMI 3 `instantiationToken` / FMI 2 `guid`; change it when the variable table changes.
    pub instantiation_token: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Model version string.
    pub version: &'static str,
    /// Default experiment: start time, stop time, step size (s).
    pub default_experiment: (f64, f64, f64),
}

/// Status a model returns when it cannot do what was asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The step could not be completed (too large, blow-up): the importer may roll back
    /// and retry smaller. The model's state is at `last_successful_time` (None: it did not move).
    #[error("{message}")]
    Discard {
        /// What happened, naming the variable, element or particle.
        message: String,
        /// Time the model's state is at after the failed step (None: unchanged).
        last_successful_time: Option<f64>,
    },
    /// A wrong parameter or input, or an internal failure: the instance cannot go on.
    #[error("{0}")]
    Error(String),
}

impl ModelError {
    /// A Discard that left the state untouched.
    pub fn discard(message: impl Into<String>) -> Self {
        ModelError::Discard {
            message: message.into(),
            last_successful_time: None,
        }
    }

    /// An Error.
    pub fn error(message: impl Into<String>) -> Self {
        ModelError::Error(message.into())
    }
}

/// Messages a model may send to the importer's logger.
pub trait Log {
    /// An informational message (category `logAll`).
    fn info(&self, message: &str);
    /// A warning (category `logStatusWarning`).
    fn warning(&self, message: &str);
}

/// A Rust model that the layer exports as an FMI 3.0 and FMI 2.0 co-simulation FMU.
///
/// The layer owns the [`Values`] store: parameters and inputs arrive there through
/// `fmi*Set*`, the model reads them, computes, and writes its outputs back.
/// `Clone` backs `get/setFMUState` (`clone` for a snapshot, `clone_from` to restore one
/// into the live model), serde backs `serialize/deserializeFMUState`.
pub trait FmuModel: Clone + Serialize + DeserializeOwned + Send + 'static {
    /// Names, token, default experiment.
    const INFO: ModelInfo;
    /// The variable table.
    const VARIABLES: &'static [Variable];

    /// Builds the model from the parameters in `values` (after the importer set them)
    /// and writes the initial outputs. Called on `ExitInitializationMode`, and on a
    /// get during Initialization Mode after a set, so outputs are consistent there too.
    /// Parameter errors are returned as [`ModelError::Error`] naming the parameter.
    fn initialize(values: &mut Values, start_time: f64, log: &dyn Log) -> Result<Self, ModelError>;

    /// Advances from `time` to `time + step` with the inputs currently in `values`,
    /// then writes the outputs. On `Discard` the state must be at `last_successful_time`
    /// (or unchanged), and outputs must stay finite.
    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        step: f64,
        log: &dyn Log,
    ) -> Result<(), ModelError>;

    /// Recomputes the outputs that depend directly on inputs, after the importer set
    /// new inputs at the current communication point and before it reads outputs (FMI
    /// direct feedthrough). The state must not change. Default: outputs stay those
    /// computed at the end of the last step (right for models without feedthrough, and
    /// for those whose algebraic outputs need a solve they do only in a step).
    fn refresh_outputs(&mut self, _values: &mut Values) -> Result<(), ModelError> {
        Ok(())
    }

    /// Computes the outputs marked `lazy` in the table. Called before a get that
    /// reads one of them, at most once per step, so costly outputs (statistics,
    /// previews) cost nothing in scenes that never read them.
    fn refresh_lazy(&mut self, _values: &mut Values) -> Result<(), ModelError> {
        Ok(())
    }
}
