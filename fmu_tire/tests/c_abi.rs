//! The built `libfmu_tire.so` through its C ABI: a static load on a rigid road, a
//! rolling run with rollback and serialization replaying bit-identically, the field's
//! total force against the hub reaction, and bad input refused with named causes.

use fmi_export::FmuModel;
use fmi_export::testing::{ERROR, Fmi3, OK, cdylib_next_to_test};
use fmu_tire::{TireFmu, Vr};

fn lib() -> Fmi3 {
    Fmi3::load(&cdylib_next_to_test("fmu_tire"))
}

fn token() -> &'static str {
    TireFmu::INFO.instantiation_token
}

const NODES: usize = 81 * 41;

fn sum(v: &[f64]) -> f64 {
    v.iter().sum()
}

#[test]
fn static_load_gives_a_field_that_balances_the_hub() {
    let f = lib();
    let i = f.instantiate("static", token());
    assert_eq!(i.set_f64(&[Vr::HubZ as u32], &[0.285]), OK);
    assert_eq!(i.init(), OK);
    let hub = i.f64s(&[
        Vr::HubFz as u32,
        Vr::ContactFz as u32,
        Vr::PatchLength as u32,
    ]);
    let (status, fz) = i.get_f64(&[Vr::Fz as u32], NODES);
    assert_eq!(status, OK);
    assert!(
        hub[0] > 2000.0 && hub[0] < 8000.0,
        "hub load {} N at 26 mm deflection",
        hub[0]
    );
    // Force on the pavement is downward and equals the tread total to round-off.
    assert!(
        (sum(&fz) - hub[1]).abs() <= 1e-9 * hub[1].abs(),
        "{} vs {}",
        sum(&fz),
        hub[1]
    );
    assert!(hub[1] < 0.0);
    assert!(hub[2] > 0.05 && hub[2] < 0.25, "patch length {}", hub[2]);
}

#[test]
fn rolling_rollback_and_serialization_replay_bit_identically() {
    let f = lib();
    let a = f.instantiate("roll", token());
    assert_eq!(
        a.set_f64(&[Vr::Speed as u32, Vr::HubZ as u32], &[20.0, 0.285]),
        OK
    );
    assert_eq!(a.init(), OK);
    let h = 1e-4;
    for k in 0..5 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let state = a.get_state();
    for k in 5..10 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let outs = [
        Vr::HubFx as u32,
        Vr::HubFz as u32,
        Vr::Xw as u32,
        Vr::Omega as u32,
    ];
    let first = a.f64s(&outs);
    let first_field = a.get_f64(&[Vr::Fz as u32], NODES).1;
    assert!(
        (first[2] - 10.0 * h * 20.0).abs() < 1e-9,
        "x_w = {}",
        first[2]
    );
    assert_eq!(a.set_state(&state), OK);
    for k in 5..10 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    assert_eq!(a.f64s(&outs), first);
    assert_eq!(a.get_f64(&[Vr::Fz as u32], NODES).1, first_field);

    let bytes = a.serialize(&state);
    let b = f.instantiate("fresh", token());
    let (status, restored) = b.deserialize(&bytes);
    assert_eq!(status, OK);
    assert_eq!(b.set_state(&restored), OK);
    for k in 5..10 {
        assert_eq!(b.step(k as f64 * h, h), OK);
    }
    assert_eq!(b.f64s(&outs), first);
    assert_eq!(a.free_state(state), OK);
}

#[test]
fn bad_input_is_refused_with_its_cause() {
    let f = lib();
    let i = f.instantiate("nan", token());
    assert_eq!(i.set_f64(&[Vr::HubZ as u32], &[f64::NAN]), ERROR);
    assert!(i.logged(&["'hub_z'", "not finite"]));

    let i = f.instantiate("pressure", token());
    let pressure = fmu_tire::VARIABLES
        .iter()
        .find(|v| v.name == "pressure")
        .unwrap()
        .vr;
    assert_eq!(i.set_f64(&[pressure], &[-2.0e5]), ERROR);
    assert!(i.logged(&["'pressure'", "outside its range"]));

    let i = f.instantiate("radius", token());
    let radius = fmu_tire::VARIABLES
        .iter()
        .find(|v| v.name == "radius")
        .unwrap()
        .vr;
    assert_eq!(i.set_f64(&[radius], &[0.0]), ERROR);
    assert!(i.logged(&["'radius'"]));

    // A grid too small for the patch (5 × 5 nodes at 5 mm) fails at initialization.
    let i = f.instantiate("grid", token());
    assert_eq!(
        i.configure(&[(fmu_tire::VR_GRID_NX, 5), (fmu_tire::VR_GRID_NY, 5)]),
        OK
    );
    assert_ne!(i.init(), OK);
    let messages = i.messages();
    assert!(
        messages
            .iter()
            .any(|(_, m)| m.to_lowercase().contains("grid")),
        "{messages:?}"
    );

    // A hub below the rim: the road would penetrate the rim.
    let i = f.instantiate("rim", token());
    assert_eq!(i.set_f64(&[Vr::HubZ as u32], &[0.15]), OK);
    assert_ne!(i.init(), OK);
    let messages = i.messages();
    assert!(
        messages
            .iter()
            .any(|(_, m)| m.to_lowercase().contains("rim")),
        "{messages:?}"
    );
}

/// Point count of a legacy-VTK file from its `POINTS` or `DIMENSIONS` line (the
/// header is text).
fn vtk_points(path: &std::path::Path) -> usize {
    let b = std::fs::read(path).unwrap();
    let text = String::from_utf8_lossy(&b[..300.min(b.len())]).into_owned();
    if let Some(l) = text.lines().find(|l| l.starts_with("POINTS ")) {
        return l.split_whitespace().nth(1).unwrap().parse().unwrap();
    }
    let l = text.lines().find(|l| l.starts_with("DIMENSIONS ")).unwrap();
    l.split_whitespace()
        .skip(1)
        .map(|d| d.parse::<usize>().unwrap())
        .product()
}

#[test]
fn paraview_frames_at_the_interval_and_none_by_default() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-tire-vtk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let dir_s = dir.to_string_lossy().into_owned();
    let i = f.instantiate("vtk", token());
    assert_eq!(i.get_str(&[Vr::VtkDir as u32]), (OK, vec![String::new()]));
    assert_eq!(i.f64s(&[Vr::VtkInterval as u32]), vec![1e-3]);
    assert_eq!(i.set_str(&[Vr::VtkDir as u32], &[&dir_s]), OK);
    assert_eq!(i.set_f64(&[Vr::VtkInterval as u32], &[3e-4]), OK);
    assert_eq!(
        i.set_f64(&[Vr::Speed as u32, Vr::HubZ as u32], &[20.0, 0.285]),
        OK
    );
    assert_eq!(i.init(), OK);
    let h = 1e-4;
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * h, h), OK);
    }
    // rollback to 0.3 ms and redo: the frames after it are replaced, not duplicated
    let state = i.get_state();
    for k in 5..10 {
        assert_eq!(i.step(k as f64 * h, h), OK);
    }
    assert_eq!(i.set_state(&state), OK);
    for k in 5..10 {
        assert_eq!(i.step(k as f64 * h, h), OK);
    }
    // the collections are complete once the instance is freed
    drop(i);
    let pvd = std::fs::read_to_string(dir.join("tread.pvd")).unwrap();
    assert_eq!(
        pvd.matches("<DataSet").count(),
        4,
        "frames at 0, 0.3, 0.6, 0.9 ms: {pvd}"
    );
    assert!(pvd.contains("file=\"tread_00003.vtk\""), "{pvd}");
    assert!(!dir.join("tread_00004.vtk").exists());
    assert_eq!(vtk_points(&dir.join("tread_00003.vtk")), 100 * 4 * 10);
    assert_eq!(vtk_points(&dir.join("belt_00003.vtk")), 100 * 7);
    assert_eq!(vtk_points(&dir.join("field_00003.vtk")), NODES);
    let _ = std::fs::remove_dir_all(&dir);

    // off by default: no folder, no file
    let i = f.instantiate("novtk", token());
    assert_eq!(i.init(), OK);
    assert_eq!(i.step(0.0, h), OK);
}

#[test]
fn a_bad_vtk_folder_is_an_error_at_initialization() {
    let f = lib();
    let file = std::env::temp_dir().join(format!("fmu-tire-vtk-file-{}", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let bad = file.join("frames").to_string_lossy().into_owned();
    let i = f.instantiate("badvtk", token());
    assert_eq!(i.set_str(&[Vr::VtkDir as u32], &[&bad]), OK);
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["vtk_dir", "frames"]), "{:?}", i.messages());
    let _ = std::fs::remove_file(&file);
}
