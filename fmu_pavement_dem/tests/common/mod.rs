//! Set-up shared by the C-ABI test binaries: the built library and a lattice specimen
//! loaded by the FMU's own static plate.

use fmi_export::FmuModel;
use fmi_export::testing::{Fmi3, Instance, OK, cdylib_next_to_test};
use fmu_pavement_dem::{PavementFmu, Vr};

pub fn lib() -> Fmi3 {
    Fmi3::load(&cdylib_next_to_test("fmu_pavement_dem"))
}

/// A simple-cubic lattice (`specimen` 0) of `size` = [length, width, thickness] m with
/// balls of radius `r`, a 9 × 9 grid and a static plate (`load_mode` 1) of `pressure` Pa
/// over `plate` = [length, width, x0] m; `extra` real parameters follow.
pub fn lattice_plate<'a>(
    f: &'a Fmi3,
    name: &str,
    size: [f64; 3],
    r: f64,
    pressure: f64,
    plate: [f64; 3],
    extra: &[(Vr, f64)],
) -> Instance<'a> {
    let i = f.instantiate(name, PavementFmu::INFO.instantiation_token);
    assert_eq!(
        i.configure(&[(Vr::GridNx as u32, 9), (Vr::GridNy as u32, 9)]),
        OK
    );
    assert_eq!(
        i.set_i32(&[Vr::SpecimenKind as u32, Vr::LoadMode as u32], &[0, 1]),
        OK
    );
    let mut reals = vec![
        (Vr::Length, size[0]),
        (Vr::Width, size[1]),
        (Vr::Thickness, size[2]),
        (Vr::RMin, r),
        (Vr::RMax, r),
        (Vr::LoadPressure, pressure),
        (Vr::LoadLength, plate[0]),
        (Vr::LoadWidth, plate[1]),
        (Vr::LoadX0, plate[2]),
    ];
    reals.extend_from_slice(extra);
    let vrs: Vec<u32> = reals.iter().map(|&(v, _)| v as u32).collect();
    let vals: Vec<f64> = reals.iter().map(|&(_, x)| x).collect();
    assert_eq!(i.set_f64(&vrs, &vals), OK);
    i
}
