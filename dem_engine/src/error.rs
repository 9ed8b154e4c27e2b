//! Error type of the engine. Every variant names the particle / parameter / time involved.

/// Errors returned by the DEM engine.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A requested time step is above the stable explicit limit.
    #[error(
        "time step dt = {dt:e} s exceeds the stable limit {limit:e} s (critical {critical:e} s of particle {particle}); use dt <= {limit:e} s or leave dt unset"
    )]
    UnstableTimeStep {
        /// requested dt (s)
        dt: f64,
        /// refused above this value (s)
        limit: f64,
        /// critical time of the limiting particle (s)
        critical: f64,
        /// global id of the limiting particle
        particle: u32,
    },
    /// A non-finite or runaway value appeared during a step.
    #[error("blow-up at t = {time:e} s (step {step}): particle {particle} has {what} = {value:e}")]
    BlowUp {
        /// simulation time at the start of the failing step (s)
        time: f64,
        /// step counter
        step: u64,
        /// global id of the first offending particle
        particle: u32,
        /// which quantity failed ("velocity", "position", "angular velocity", "speed")
        what: &'static str,
        /// offending value (may be NaN)
        value: f64,
    },
    /// A parameter is out of range.
    #[error("invalid parameter `{name}` = {value:e}: expected {expected}")]
    InvalidParameter {
        /// parameter name
        name: &'static str,
        /// given value
        value: f64,
        /// what was expected
        expected: &'static str,
    },
    /// A particle definition is invalid.
    #[error("particle {particle}: {what}")]
    InvalidParticle {
        /// global id
        particle: u32,
        /// what is wrong
        what: String,
    },
    /// A periodic axis is too short for the cell list.
    #[error(
        "periodic axis {axis}: box length {length:e} m holds only {cells} cells of {cell:e} m; need >= 3"
    )]
    PeriodicTooSmall {
        /// axis index 0..3
        axis: usize,
        /// box length (m)
        length: f64,
        /// resulting number of cells
        cells: usize,
        /// cell size (m)
        cell: f64,
    },
    /// Reading an input file failed.
    #[error("{path}: line {line}: {what}")]
    Parse {
        /// file path
        path: String,
        /// 1-based line number (0 = whole file)
        line: usize,
        /// what was expected
        what: String,
    },
    /// I/O error while reading a file.
    #[error("{path}: {source}")]
    Io {
        /// file path
        path: String,
        /// underlying error
        source: std::io::Error,
    },
    /// (De)serialisation of a saved state failed.
    #[error("state serialisation: {0}")]
    Serde(#[from] serde_json::Error),
}
