//! The pavement model that `fmu_pavement_dem` wraps, built on `dem_engine`; no FMI.
//!
//! - [`mapping`]: tire-grid node forces onto surface particles, conserving total force
//!   and moment r × F to round-off and dropping nothing in gaps; particle
//!   displacements back to the nodes by the transposed (consistent) interpolation.
#![forbid(unsafe_code)]

pub mod mapping;

pub use mapping::{SurfaceMap, surface_particles};
