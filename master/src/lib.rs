//! Co-simulation master: loads FMI 3.0/2.0 FMUs, runs SSP scenes.
