//! Build automation: packaging FMUs, CI.
fn main() {}
