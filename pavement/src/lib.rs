//! The pavement model that `fmu_pavement_dem` wraps, built on `dem_engine`; no FMI.
//!
//! - [`mapping`]: tire-grid node forces onto surface particles, conserving total force
//!   and moment r × F to round-off and dropping nothing in gaps; particle
//!   displacements back to the nodes by the transposed (consistent) interpolation;
//! - [`specimen`]: seeded specimen generators with an on-disk cache;
//! - [`cohesive`]: Burgers contacts that hold tension on the pairs bonded at creation;
//! - [`layered`]: layered linear elasticity (Burmister) by Hankel transform, Boussinesq;
//! - [`loads`]: standalone loads (pressure shapes, seed 003's twin patches, field files);
//! - [`model`]: the specimen in its mould with Burgers contacts, loaded by the grid;
//! - [`settled`]: on-disk cache of the settled DEM state (`Pavement::settle_cached`);
//! - [`stats`]: contact-force statistics by phase, strong/weak network, per-layer motion;
//! - [`verify`]: lattice under a circular load vs Boussinesq / layered elasticity;
//! - [`vtk`]: ParaView frames of particles and contacts with `.pvd` time series.
#![forbid(unsafe_code)]

pub mod cohesive;
pub mod layered;
pub mod loads;
pub mod mapping;
pub mod model;
pub mod settled;
pub mod specimen;
pub mod stats;
pub mod verify;
pub mod vtk;

pub use mapping::{SurfaceMap, surface_particles};
