//! Finite-element tire kernel: belt, foundations, brush tread, rolling contact (no FMI).
//!
//! A 185/65R15 passenger tire as a deformable belt (membrane + bending network on
//! N_c × N_w nodes) carried by distributed radial/tangential/lateral sidewall-and-air
//! foundations with pressure stiffening, on a rim that follows the hub, with a brush
//! tread on longitudinal ribs (Coulomb stick/slip). Implicit Newmark integration with
//! a once-built envelope pattern and reused factorisations. See `README.md` for the
//! model, calibration and verification.
//!
//! The API is shaped for a thin FMI wrapper:
//! - [`Params`] (validated, every field with unit/default/range),
//! - [`Tire::new`], [`Tire::initialize`] (static equilibrium at the first inputs),
//! - [`Tire::advance`]`(interval, &Inputs) -> Result<&Outputs>` with sub-stepping and
//!   rollback on error,
//! - [`Tire::state`] / [`Tire::set_state`] with a serde-serialisable [`State`],
//! - [`TireError`] with [`TireError::is_discard`] for the FMI status.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// Index loops over small fixed-size blocks read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod circulant;
pub mod envelope;
pub mod error;
pub mod grid;
pub mod model;
pub mod params;
pub mod tire;
pub mod vtk;

pub use error::{Result, TireError};
pub use grid::{ContactField, ContactGrid};
pub use params::Params;
pub use tire::{
    BeltNodeState, ContactPointInfo, Counters, DriveMode, Inputs, Outputs, State, Tip, Tire,
    TreadPointState,
};
pub use vtk::VtkSeries;
