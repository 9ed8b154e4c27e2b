//! Discrete-element engine: spheres, clumps, Hertz-Mindlin / Burgers / bonded contacts (no FMI).
