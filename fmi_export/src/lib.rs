//! Shared FMI 3.0 + 2.0 co-simulation export layer.
