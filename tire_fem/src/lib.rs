//! Finite-element tire kernel: belt, foundations, brush tread, rolling contact (no FMI).
