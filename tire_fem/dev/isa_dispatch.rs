//! Runtime dispatch of the tire step for the development binaries (`tire_bench`,
//! `bitcheck`), included by `#[path]`: AVX2 when the CPU has it, unless
//! `TIRE_ISA=baseline`. The FMU does the same in `fmu_tire::simd`. The kernel forbids
//! `unsafe`; the one call of its `#[target_feature]` entry point is here, after the CPU
//! check.

use tire_fem::{Inputs, Outputs, Result, Tire};

/// True if the step should run its AVX2 build on this CPU.
pub fn use_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::env::var("TIRE_ISA").map_or(true, |v| v != "baseline")
            && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// [`Tire::advance`], in its AVX2 build if `avx2` (from [`use_avx2`]).
pub fn advance<'t>(tire: &'t mut Tire, avx2: bool, dt: f64, inp: &Inputs) -> Result<&'t Outputs> {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only if `is_x86_feature_detected!("avx2")` was true
        // (`use_avx2`), the only precondition of the AVX2 build of the step.
        return unsafe { tire.advance_avx2(dt, inp) };
    }
    let _ = avx2;
    tire.advance(dt, inp)
}
