//! Quarter-car co-simulation FMU.
