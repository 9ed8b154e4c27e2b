//! Co-simulation master: loads FMI 3.0/2.0 FMUs, runs SSP scenes.
//!
//! Module map: [`archive`] (safe unzip), [`xml`] (element tree with lines), [`md`]
//! (modelDescription), [`ffi`] (the only unsafe code: C ABI, RAII instances), [`fmu`]
//! (loaded FMUs), [`unit`] (the trait the algorithms use), [`coupling`] (algorithms),
//! [`ssp`] (SSD/SSV parsing and scene building), [`results`] (CSV, field file, summary).
#![deny(unsafe_code)]

pub mod archive;
pub mod coupling;
pub mod error;
pub mod ffi;
pub mod fixture;
pub mod fmu;
pub mod md;
pub mod results;
pub mod ssp;
pub mod unit;
pub mod xml;

pub use error::{Error, Result};
