//! 2-DOF quarter-car kernel (seed 001, eqs. 1–3) on an ISO 8608 road.
//!
//! Pavement frame: x along the road, z up. Displacements `z1` (unsprung, wheel) and
//! `z2` (sprung, body) are measured from the static equilibrium, so gravity appears
//! only in the static tire load `M g`, M = m1 + m2.
//!
//! - [`params`]: parameters with units, defaults and range checks;
//! - [`road`]: ISO 8608 roads by harmonic superposition, piecewise-linear profiles;
//! - [`expm`]: matrix exponential and the exact discretization of a linear system
//!   with a piecewise-linear input;
//! - [`model`]: the quarter car and its exact step;
//! - [`analysis`]: closed-form eigenfrequencies, frequency responses, PSD estimation.
#![forbid(unsafe_code)]

pub mod analysis;
pub mod expm;
pub mod model;
pub mod params;
pub mod road;

pub use model::{Outputs, QuarterCar, TireMode};
pub use params::{Params, ParamsError};
pub use road::{Road, RoadSpec};
