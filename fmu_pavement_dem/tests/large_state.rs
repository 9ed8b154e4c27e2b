//! Issue 5: FMU state get/set/serialize on a specimen of 10⁵ particles (the master's
//! rollback), through the built `libfmu_pavement_dem.so`. A loaded lattice of
//! 100 × 100 × 10 balls: a rolled-back step and a step from the serialized state,
//! restored in another instance, give the same outputs bit for bit. Prints the
//! byte count and the times (BENCHMARKS.md).

use std::time::Instant;

use fmi_export::FmuModel;
use fmi_export::testing::{Fmi3, Instance, OK};
use fmu_pavement_dem::{PavementFmu, Vr};

mod common;
use common::lib;

/// 0.4 × 0.4 × 0.04 m at 4 mm spacing = 100 × 100 × 10 = 10⁵ balls, a 0.2 MPa plate.
fn lattice_of_1e5<'a>(f: &'a Fmi3, name: &str) -> Instance<'a> {
    common::lattice_plate(f, name, [0.4, 0.4, 0.04], 0.002, 2e5, [0.1, 0.1, 0.2], &[])
}

#[test]
fn state_of_1e5_particles_rolls_back_and_serializes_bit_identically() {
    let f = lib();
    let a = lattice_of_1e5(&f, "big");
    assert_eq!(a.init(), OK);
    let (status, n) = a.get_i32(&[Vr::Particles as u32], 1);
    assert_eq!(status, OK);
    assert!(n[0] >= 100_000, "{} particles", n[0]);
    // a few DEM steps per communication step keep the test short
    let h = 4.0 * a.f64s(&[Vr::Dt as u32])[0];
    assert_eq!(a.step(0.0, h), OK);

    let clock = Instant::now();
    let state = a.get_state();
    let t_get = clock.elapsed();
    let outs = [
        Vr::BottomFz as u32,
        Vr::TrackedUz as u32,
        Vr::TrackedUx as u32,
        Vr::MeanNormalForce as u32,
    ];
    assert_eq!(a.step(h, h), OK);
    let first = a.f64s(&outs);
    assert!(first.iter().all(|x| x.is_finite()), "{first:?}");
    assert!(first[0] != 0.0, "the step moved the specimen: {first:?}");

    let clock = Instant::now();
    assert_eq!(a.set_state(&state), OK);
    let t_set = clock.elapsed();
    assert_eq!(a.step(h, h), OK);
    assert_eq!(a.f64s(&outs), first, "rolled back and stepped again");

    let clock = Instant::now();
    let bytes = a.serialize(&state);
    let t_ser = clock.elapsed();
    let b = f.instantiate("fresh", PavementFmu::INFO.instantiation_token);
    let clock = Instant::now();
    let (status, restored) = b.deserialize(&bytes);
    let t_de = clock.elapsed();
    assert_eq!(status, OK);
    assert_eq!(b.set_state(&restored), OK);
    assert_eq!(b.step(h, h), OK);
    assert_eq!(b.f64s(&outs), first, "restored in another instance");
    eprintln!(
        "{} particles: serialized {:.1} MB; get {:.1} ms, set {:.1} ms, serialize {:.1} ms, \
         deserialize {:.1} ms (wall)",
        n[0],
        bytes.len() as f64 / 1e6,
        t_get.as_secs_f64() * 1e3,
        t_set.as_secs_f64() * 1e3,
        t_ser.as_secs_f64() * 1e3,
        t_de.as_secs_f64() * 1e3
    );
    assert_eq!(a.free_state(state), OK);
    assert_eq!(b.free_state(restored), OK);
}
