//! Discrete-element engine: spheres, clumps, Hertz-Mindlin / Burgers / bonded contacts (no FMI).
//!
//! See `README.md` of this crate for the module map, the contact-law composition, the time
//! step rule, the Burgers continuum → contact conversion and the determinism guarantees.
#![forbid(unsafe_code)]

pub mod bond;
pub mod clump;
pub mod contact;
mod error;
pub mod neighbor;
pub mod particles;
pub mod scene;
pub mod sim;
pub mod wall;

pub use error::DemError;
pub use nalgebra::Vector3;
pub use particles::{NO_BODY, Particles};
pub use sim::{ContactForce, Counters, Energy, Params, Simulation, SleepParams, State};
pub use wall::Wall;
