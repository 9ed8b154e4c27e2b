//! End-to-end tests and whole-unit benchmarks across crates. The benchmarks load
//! the built FMU libraries through their C ABI (see `benches/`).
