//! 2-DOF quarter-car kernel with ISO 8608 road (no FMI).
