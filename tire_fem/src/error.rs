//! Error type of the tire kernel.
//!
//! Every error names its cause (the parameter, the input variable, the tread point or
//! the stage that failed) so that an FMI wrapper can forward the message verbatim and
//! map it onto a status: [`TireError::is_discard`] tells which errors are recoverable
//! by retrying a smaller communication step (FMI `Discard`) and which are `Error`.

use thiserror::Error;

/// Errors of parameter validation, input checking and time stepping.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TireError {
    /// A parameter is outside its documented range or not finite.
    #[error("parameter `{name}` = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Field name in [`crate::Params`].
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Human-readable range.
        expected: &'static str,
    },
    /// An input variable is NaN or infinite.
    #[error("input `{name}` is not finite ({value})")]
    NonFiniteInput {
        /// Input name as in [`crate::Inputs`].
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// An input is finite but outside its admissible range.
    #[error("input `{name}` = {value} is invalid: expected {expected}")]
    InvalidInput {
        /// Input name as in [`crate::Inputs`].
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Human-readable range.
        expected: &'static str,
    },
    /// The surface-displacement field has the wrong length.
    #[error("input `surface_uz` has {got} values, expected nx*ny = {expected}")]
    FieldSize {
        /// Length received.
        got: usize,
        /// nx*ny of the contact grid.
        expected: usize,
    },
    /// The contact patch reaches outside the contact-force grid.
    #[error(
        "contact grid too small: tread point at x-x_w = {x:.4} m, y = {y:.4} m lies outside \
         the grid half-extent ({half_x:.4} m, {half_y:.4} m); increase grid_nx/grid_ny or spacing"
    )]
    GridTooSmall {
        /// Longitudinal position of the tread point relative to the wheel centre.
        x: f64,
        /// Lateral position of the tread point.
        y: f64,
        /// Half-length of the grid (m).
        half_x: f64,
        /// Half-width of the grid (m).
        half_y: f64,
    },
    /// The road surface (base height plus displacement field) rises above the rim.
    #[error(
        "road penetrates the rim: road height {road_z:.4} m at x-x_w = {x:.4} m is above the \
         rim bottom {rim_z:.4} m ({origin})"
    )]
    RoadPenetratesRim {
        /// Road height at the offending point (m).
        road_z: f64,
        /// Rim bottom height (m).
        rim_z: f64,
        /// Longitudinal position relative to the wheel centre (m).
        x: f64,
        /// Which input makes up the road height there (base height, field node).
        origin: String,
    },
    /// Tread points in contact at the edge of the angular contact-search window.
    #[error(
        "contact at the edge of the contact-search window (half-angle {window:.3} rad) although \
         it spans the whole circumference"
    )]
    ContactWindowTooSmall {
        /// Half-angle of the window (rad).
        window: f64,
    },
    /// The implicit sub-step did not converge, even after halving.
    #[error(
        "sub-step did not converge at t = {time:.6} s after {iterations} iterations \
         (residual {residual:.3e} m, step {step:.3e} s)"
    )]
    NoConvergence {
        /// Simulation time at the start of the failing sub-step (s).
        time: f64,
        /// Iterations performed.
        iterations: usize,
        /// Last update norm (m).
        residual: f64,
        /// Smallest sub-step tried (s).
        step: f64,
    },
    /// The state became non-finite or exceeded physical bounds.
    #[error("numerical blow-up in stage `{stage}` at t = {time:.6} s: {what}")]
    Diverged {
        /// Stage name.
        stage: &'static str,
        /// Simulation time (s).
        time: f64,
        /// Description.
        what: String,
    },
    /// The system matrix was not positive definite.
    #[error("matrix factorisation failed at row {row} (pivot {pivot:.3e}): {what}")]
    Factorization {
        /// Row of the failing pivot.
        row: usize,
        /// Pivot value.
        pivot: f64,
        /// Which matrix.
        what: &'static str,
    },
    /// Writing an output file failed (ParaView frames of [`crate::vtk`]).
    #[error("writing {path}: {message}")]
    Io {
        /// The file or folder.
        path: String,
        /// The operating-system error.
        message: String,
    },
    /// A state passed to `set_state` does not match the mesh.
    #[error("state does not match the model: {what}")]
    StateMismatch {
        /// What differs.
        what: String,
    },
}

impl TireError {
    /// `true` for errors where the master may retry with a smaller communication step
    /// (FMI `Discard`): non-convergence and blow-up. All others are `Error`.
    pub fn is_discard(&self) -> bool {
        matches!(self, Self::NoConvergence { .. } | Self::Diverged { .. })
    }
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, TireError>;
