//! The built `libfmu_pavement_dem.so` through its C ABI on a small lattice specimen:
//! a standalone plate load lands whole on the specimen and reaches the bottom,
//! statistics are computed when read, rollback and serialization replay identically,
//! and bad parameters or inputs are refused by name.

use fmi_export::FmuModel;
use fmi_export::testing::{ERROR, Fmi3, Instance, OK};
use fmu_pavement_dem::{PavementFmu, Vr};

mod common;
use common::lib;

/// The 0.06 × 0.06 × 0.02 m lattice of 5 mm balls under a 0.1 MPa plate, damped.
fn small<'a>(f: &'a Fmi3, name: &str) -> Instance<'a> {
    common::lattice_plate(
        f,
        name,
        [0.06, 0.06, 0.02],
        0.005,
        1e5,
        [0.03, 0.03, 0.03],
        &[(Vr::LocalDamping, 0.7)],
    )
}

#[test]
fn plate_load_reaches_the_bottom_and_statistics_are_read_on_demand() {
    let f = lib();
    let i = small(&f, "plate");
    assert_eq!(i.init(), OK);
    let applied = i.f64s(&[Vr::AppliedFz as u32])[0];
    assert!(
        (applied + 1e5 * 0.03 * 0.03).abs() < 1e-9,
        "applied {applied} N"
    );
    for k in 0..40 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let out = i.f64s(&[
        Vr::BottomFz as u32,
        Vr::TrackedUz as u32,
        Vr::MeanNormalForce as u32,
        Vr::StrongContactShare as u32,
    ]);
    let weight =
        9.81 * 2400.0 * (6.0 * 6.0 * 2.0) * 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
    assert!(
        (out[0] / (applied - weight) - 1.0).abs() < 0.1,
        "bottom {} N vs load + weight {} N",
        out[0],
        applied - weight
    );
    assert!(out[1] < 0.0, "the loaded surface moves down");
    assert!(
        out[2] > 0.0 && out[3] > 0.0 && out[3] < 1.0,
        "statistics {out:?}"
    );
    let (status, contacts) = i.get_i32(&[Vr::Contacts as u32], 1);
    assert_eq!(status, OK);
    assert!(contacts[0] > 100, "{} contacts", contacts[0]);
    // where the time went: DEM steps for 40 ms at dt, stage timers that add up
    let dt = i.f64s(&[Vr::Dt as u32])[0];
    let (status, counts) = i.get_i32(&[Vr::DemSteps as u32, Vr::Detached as u32], 2);
    assert_eq!(status, OK);
    assert!(
        (counts[0] as f64 - 0.04 / dt).abs() <= 41.0 && counts[1] == 0,
        "{counts:?} at dt {dt}"
    );
    let t = i.f64s(&[
        Vr::TimeNeighbor as u32,
        Vr::TimeDetection as u32,
        Vr::TimeForces as u32,
        Vr::TimeIntegration as u32,
    ]);
    assert!(
        t.iter().all(|x| *x >= 0.0) && t[2] > 0.0 && t[3] > 0.0,
        "{t:?}"
    );
}

#[test]
fn paraview_frames_are_written_at_the_interval() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-pave-vtk-{}", std::process::id()));
    let dir_s = dir.to_string_lossy().into_owned();
    let i = small(&f, "vtk");
    assert_eq!(i.set_str(&[Vr::VtkDir as u32], &[&dir_s]), OK);
    assert_eq!(i.set_f64(&[Vr::VtkInterval as u32], &[2e-3]), OK);
    assert_eq!(i.init(), OK);
    for k in 0..10 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    assert_eq!(
        pvd.matches("<DataSet").count(),
        6,
        "frames at 0, 2, 4, 6, 8, 10 ms"
    );
    assert!(dir.join("contacts_00005.vtk").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_specimen_cache_folder_is_a_string_parameter() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-pave-cache-{}", std::process::id()));
    let dir_s = dir.to_string_lossy().into_owned();
    let i = small(&f, "cache");
    assert_eq!(i.set_str(&[Vr::SpecimenCache as u32], &[&dir_s]), OK);
    assert_eq!(
        i.get_str(&[Vr::SpecimenCache as u32]),
        (OK, vec![dir_s.clone()])
    );
    assert_eq!(i.init(), OK);
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(files.len(), 1, "one cached specimen in {dir_s}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rollback_and_serialization_replay_identically() {
    let f = lib();
    let a = small(&f, "roll");
    assert_eq!(a.init(), OK);
    assert_eq!(a.step(0.0, 2e-3), OK);
    let state = a.get_state();
    assert_eq!(a.step(2e-3, 2e-3), OK);
    let outs = [
        Vr::BottomFz as u32,
        Vr::TrackedUz as u32,
        Vr::TrackedUx as u32,
    ];
    let first = a.f64s(&outs);
    assert_eq!(a.set_state(&state), OK);
    assert_eq!(a.step(2e-3, 2e-3), OK);
    assert_eq!(a.f64s(&outs), first);
    let bytes = a.serialize(&state);
    let b = f.instantiate("fresh", PavementFmu::INFO.instantiation_token);
    let (status, restored) = b.deserialize(&bytes);
    assert_eq!(status, OK);
    assert_eq!(b.set_state(&restored), OK);
    assert_eq!(b.step(2e-3, 2e-3), OK);
    assert_eq!(b.f64s(&outs), first);
    assert_eq!(a.free_state(state), OK);
}

#[test]
fn bad_parameters_and_inputs_are_refused_by_name() {
    let f = lib();
    let i = f.instantiate("thick", PavementFmu::INFO.instantiation_token);
    assert_eq!(i.set_f64(&[Vr::Thickness as u32], &[-0.04]), ERROR);
    assert!(i.logged(&["'thickness'"]));
    // an observation point off the specimen, or not a number
    assert_eq!(i.set_f64(&[Vr::ProbeXFraction as u32], &[1.5]), ERROR);
    assert!(i.logged(&["probe_x_fraction"]), "{:?}", i.messages());
    assert_eq!(i.set_f64(&[Vr::ProbeYFraction as u32], &[f64::NAN]), ERROR);
    assert!(i.logged(&["'probe_y_fraction'"]));

    // The default 41-node grid at 5 mm (0.2 m) does not fit across a 6 cm specimen.
    let i = f.instantiate("grid", PavementFmu::INFO.instantiation_token);
    assert_eq!(i.set_i32(&[Vr::SpecimenKind as u32], &[0]), OK);
    let vrs: Vec<u32> = [Vr::Length, Vr::Width, Vr::Thickness, Vr::RMin, Vr::RMax]
        .iter()
        .map(|&v| v as u32)
        .collect();
    assert_eq!(i.set_f64(&vrs, &[0.06, 0.06, 0.02, 0.005, 0.005]), OK);
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["contact grid", "does not fit"]));

    let i = small(&f, "nan");
    assert_eq!(i.init(), OK);
    let mut fz = vec![0.0; 81];
    fz[40] = f64::NAN;
    assert_eq!(i.set_f64(&[Vr::Fz as u32], &fz), ERROR);
    assert!(i.logged(&["'Fz[41]'", "not finite"]));
}

#[test]
fn a_force_field_file_drives_the_load_and_a_malformed_one_is_refused() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("pave-field-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 9 x 9 grid: frame 0 presses 81 N down, frame 2 ms lifts nothing (zero).
    let mut text = String::from("# test field\ngrid 9 9\nframe 0\n");
    text.push_str(&"0 0 -1\n".repeat(81));
    text.push_str("frame 2e-3\n");
    text.push_str(&"0 0 0\n".repeat(81));
    let good = dir.join("good.txt");
    std::fs::write(&good, &text).unwrap();
    let i = small(&f, "file");
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[4]), OK);
    assert_eq!(
        i.set_str(&[Vr::LoadFile as u32], &[good.to_str().unwrap()]),
        OK
    );
    assert_eq!(i.init(), OK);
    assert!((i.f64s(&[Vr::AppliedFz as u32])[0] + 81.0).abs() < 1e-9);
    for k in 0..3 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    // at t = 3 ms the second frame (zero) applies
    assert_eq!(i.f64s(&[Vr::AppliedFz as u32])[0], 0.0);

    let bad = dir.join("bad.txt");
    std::fs::write(&bad, text.replacen("0 0 -1\n", "0 0\n", 1)).unwrap();
    let i = small(&f, "bad file");
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[4]), OK);
    assert_eq!(
        i.set_str(&[Vr::LoadFile as u32], &[bad.to_str().unwrap()]),
        OK
    );
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["bad.txt", "line 4", "three numbers"]));

    let i = small(&f, "wrong grid");
    std::fs::write(&bad, text.replace("grid 9 9", "grid 3 27")).unwrap();
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[4]), OK);
    assert_eq!(
        i.set_str(&[Vr::LoadFile as u32], &[bad.to_str().unwrap()]),
        OK
    );
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["3 x 27", "9 x 9"]));

    let i = small(&f, "no file");
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[4]), OK);
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["load_file"]));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn twin_circular_patches_carry_pressure_times_their_area() {
    let f = lib();
    let i = small(&f, "twin");
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[3]), OK);
    // Two 1 cm patches 2 cm apart on the 4 x 4 cm grid at 1e5 Pa.
    assert_eq!(
        i.set_f64(
            &[Vr::LoadRadius as u32, Vr::LoadSpacing as u32],
            &[0.01, 0.02]
        ),
        OK
    );
    assert_eq!(i.init(), OK);
    let applied = i.f64s(&[Vr::AppliedFz as u32])[0];
    let exact = -1e5 * 2.0 * std::f64::consts::PI * 0.01 * 0.01;
    assert!(
        (applied - exact).abs() < 0.02 * exact.abs(),
        "{applied} vs {exact}"
    );
    assert_eq!(i.step(0.0, 1e-3), OK);
}

#[test]
fn sleeping_particles_fall_asleep_unloaded_and_wake_under_the_load() {
    let f = lib();
    let i = small(&f, "sleep");
    // no gravity, no load: the bonded lattice is at rest and falls asleep (idle_skip
    // off: it would skip the unloaded steps altogether)
    assert_eq!(
        i.set_bool(
            &[Vr::Sleep as u32, Vr::Gravity as u32, Vr::IdleSkip as u32],
            &[true, false, false]
        ),
        OK
    );
    // the field input (zero until set), grid centred on the specimen
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[0]), OK);
    assert_eq!(i.set_f64(&[Vr::Xw as u32], &[0.03]), OK);
    assert_eq!(i.init(), OK);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let (st, v) = i.get_i32(&[Vr::Particles as u32, Vr::Asleep as u32], 2);
    assert_eq!(st, OK);
    assert!(v[0] > 0);
    assert_eq!(v[1], v[0], "all asleep at rest: {v:?}");
    // a load wakes the loaded particles
    assert_eq!(i.set_f64(&[Vr::Fz as u32], &[-1.0; 81]), OK);
    assert_eq!(i.step(5e-3, 1e-3), OK);
    let (_, v) = i.get_i32(&[Vr::Particles as u32, Vr::Asleep as u32], 2);
    assert!(
        v[1] < v[0],
        "{} of {} still asleep under the load",
        v[1],
        v[0]
    );
}

#[test]
fn an_unloaded_specimen_at_rest_is_skipped_until_the_load_arrives() {
    let f = lib();
    let dem_steps = |i: &Instance| {
        i.get_i32(&[Vr::DemSteps as u32, Vr::SkippedSteps as u32], 2)
            .1
    };
    // gravity off: the lattice bonded in place is in equilibrium
    let i = small(&f, "idle");
    assert_eq!(i.set_bool(&[Vr::Gravity as u32], &[false]), OK);
    assert_eq!(i.set_i32(&[Vr::LoadMode as u32], &[0]), OK);
    assert_eq!(i.set_f64(&[Vr::Xw as u32], &[0.03]), OK);
    assert_eq!(i.init(), OK);
    let dt = i.f64s(&[Vr::Dt as u32])[0];
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let v = dem_steps(&i);
    assert_eq!(v[0], 1, "one step proves the specimen static: {v:?}");
    assert!(
        (v[1] as f64 - 5e-3 / dt).abs() < 3.0,
        "skipped {v:?}, dt {dt}"
    );
    assert_eq!(i.f64s(&[Vr::TrackedUz as u32])[0], 0.0);
    // the load arrives: from now on every interval is stepped
    assert_eq!(i.set_f64(&[Vr::Fz as u32], &[-1.0; 81]), OK);
    assert_eq!(i.step(5e-3, 1e-3), OK);
    let loaded = dem_steps(&i);
    assert!(loaded[0] as f64 >= 1.0 + 1e-3 / dt - 1.0, "{loaded:?}");
    assert_eq!(loaded[1], v[1]);
    assert!(i.f64s(&[Vr::TrackedUz as u32])[0] < 0.0);
    // the load goes away again: still stepped (the layer is moving now)
    assert_eq!(i.set_f64(&[Vr::Fz as u32], &[0.0; 81]), OK);
    assert_eq!(i.step(6e-3, 1e-3), OK);
    let after = dem_steps(&i);
    assert!(after[0] > loaded[0] && after[1] == loaded[1], "{after:?}");

    // gravity on: the unsettled lattice moves on its own, nothing is skipped
    let g = small(&f, "gravity");
    assert_eq!(g.set_i32(&[Vr::LoadMode as u32], &[0]), OK);
    assert_eq!(g.set_f64(&[Vr::Xw as u32], &[0.03]), OK);
    assert_eq!(g.init(), OK);
    for k in 0..3 {
        assert_eq!(g.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let v = dem_steps(&g);
    assert_eq!(v[1], 0, "{v:?}");
    assert!(v[0] as f64 >= 3e-3 / dt - 1.0, "{v:?}");
}

#[test]
fn per_layer_statistics_and_observation_particles_are_read_on_demand() {
    let f = lib();
    let i = small(&f, "layers");
    assert_eq!(i.init(), OK);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let arr = |vr: Vr, n: usize| {
        let (status, v) = i.get_f64(&[vr as u32], n);
        assert_eq!(status, OK, "{vr:?}");
        v
    };
    let (status, contacts) = i.get_i32(&[Vr::Contacts as u32], 1);
    assert_eq!(status, OK);
    let pairs = arr(Vr::PairContacts, 24);
    assert_eq!(pairs.len(), 24);
    // a one-layer mastic lattice: every contact is mastic-mastic in layer 0
    assert_eq!(pairs[0], contacts[0] as f64);
    assert!(pairs[1..].iter().all(|&n| n == 0.0), "{pairs:?}");
    let (fn_sum, fn_max) = (arr(Vr::PairFnSum, 24)[0], arr(Vr::PairFnMax, 24)[0]);
    let mean = i.f64s(&[Vr::MeanNormalForce as u32])[0];
    assert!(
        (fn_sum / pairs[0] - mean).abs() <= 1e-9 * mean,
        "{fn_sum} {mean}"
    );
    assert!(fn_max >= mean && fn_max == i.f64s(&[Vr::MaxNormalForce as u32])[0]);
    let hist = arr(Vr::LayerFnHistogram, 32);
    assert_eq!(hist.len(), 32);
    assert!(hist[..8].iter().sum::<f64>() <= pairs[0] && hist[8..].iter().all(|&n| n == 0.0));
    // the observation particle of layer 0 moves under the plate, the empty layers read 0
    let vz = arr(Vr::ProbeVz, 4);
    let rms = arr(Vr::LayerVRmsZ, 4);
    assert!(vz[0] != 0.0 && vz[1..].iter().all(|&v| v == 0.0), "{vz:?}");
    assert!(
        rms[0] > 0.0 && rms[0] == i.f64s(&[Vr::TopVRmsZ as u32])[0],
        "{rms:?}"
    );
}

/// Geometry and plate load of the small seed-002 specimen (10 x 10 x 11 balls of 2 mm
/// under 0.1 MPa on a 2 cm square) that the aggregate tests share: value references and
/// values.
fn small_seed002_reals() -> (Vec<u32>, Vec<f64>) {
    let vrs = [
        Vr::Length,
        Vr::Width,
        Vr::Thickness,
        Vr::RMin,
        Vr::RMax,
        Vr::GridDx,
        Vr::GridDy,
        Vr::LoadPressure,
        Vr::LoadLength,
        Vr::LoadWidth,
        Vr::LoadX0,
    ]
    .iter()
    .map(|&v| v as u32)
    .collect();
    let vals = vec![
        0.04, 0.04, 0.045, 0.002, 0.002, 0.004, 0.004, 1e5, 0.02, 0.02, 0.02,
    ];
    (vrs, vals)
}

/// The small seed-002 specimen (`specimen` 2, a 5 × 5 grid at 4 mm, the reals of
/// [`small_seed002_reals`]) with the integer parameters `ints` and the real parameters
/// `extra` on top.
fn small_seed002<'a>(
    f: &'a Fmi3,
    name: &str,
    ints: &[(Vr, i32)],
    extra: &[(Vr, f64)],
) -> Instance<'a> {
    let i = f.instantiate(name, PavementFmu::INFO.instantiation_token);
    assert_eq!(
        i.configure(&[(Vr::GridNx as u32, 5), (Vr::GridNy as u32, 5)]),
        OK
    );
    let mut ivrs = vec![Vr::SpecimenKind as u32];
    let mut ivals = vec![2];
    for &(v, x) in ints {
        ivrs.push(v as u32);
        ivals.push(x);
    }
    assert_eq!(i.set_i32(&ivrs, &ivals), OK);
    let (mut vrs, mut vals) = small_seed002_reals();
    for &(v, x) in extra {
        vrs.push(v as u32);
        vals.push(x);
    }
    assert_eq!(i.set_f64(&vrs, &vals), OK);
    i
}

#[test]
fn aggregate_packing_and_ratio_are_parameters_and_bad_values_are_refused_by_name() {
    let f = lib();
    let i = f.instantiate("packing", PavementFmu::INFO.instantiation_token);
    assert_eq!(i.set_i32(&[Vr::AggregatePacking as u32], &[2]), ERROR);
    assert!(i.logged(&["aggregate_packing"]), "{:?}", i.messages());
    assert_eq!(i.set_f64(&[Vr::AggregateRatio as u32], &[0.5]), ERROR);
    assert!(i.logged(&["aggregate_ratio"]), "{:?}", i.messages());
    assert_eq!(i.set_f64(&[Vr::AggregateRatio as u32], &[f64::NAN]), ERROR);
    assert!(i.logged(&["'aggregate_ratio'"]), "{:?}", i.messages());
    // a small seed-002 specimen (10 x 10 x 11 balls of 2 mm) with each packing: the
    // settled skeleton has more balls of one aggregate touching another's
    let internal = |packing: i32| {
        let i = small_seed002(
            &f,
            "seed002",
            &[(Vr::AggregatePacking, packing), (Vr::LoadMode, 1)],
            &[],
        );
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        assert_eq!(i.step(0.0, 1e-5), OK);
        let (rc, cc) = i.get_f64(&[Vr::PairContacts as u32], 24);
        assert_eq!(rc, OK);
        let (rc, fn_sum) = i.get_f64(&[Vr::LayerInternalFnSum as u32], 4);
        assert_eq!(rc, OK);
        let (rc, fn_max) = i.get_f64(&[Vr::LayerInternalFnMax as u32], 4);
        assert_eq!(rc, OK);
        assert!(fn_sum.iter().zip(&fn_max).all(|(s, m)| s >= m && *m >= 0.0));
        assert!(
            fn_sum[..3].iter().sum::<f64>() > 0.0,
            "internal bonds loaded"
        );
        // coarse-coarse (different aggregates) contacts over the three layers
        (0..3).map(|l| cc[l * 6 + 2]).sum::<f64>()
    };
    let (random, settled) = (internal(0), internal(1));
    assert!(
        settled > 2.0 * random,
        "aggregate-aggregate contacts: settled {settled}, random {random}"
    );
}

#[test]
fn aggregate_model_rigid_clumps_have_no_contacts_inside_and_bad_values_are_refused_by_name() {
    let f = lib();
    let i = f.instantiate("model", PavementFmu::INFO.instantiation_token);
    assert_eq!(i.set_i32(&[Vr::AggregateModel as u32], &[2]), ERROR);
    assert!(i.logged(&["aggregate_model"]), "{:?}", i.messages());
    assert_eq!(i.set_i32(&[Vr::AggregateModel as u32], &[-1]), ERROR);
    // the small seed-002 specimen of the packing test (settled), bonded then rigid:
    // (coarse-coarse contacts between aggregates, bonds inside aggregates) over 3 layers
    let run = |model: i32| {
        let i = small_seed002(
            &f,
            "seed002",
            &[
                (Vr::AggregatePacking, 1),
                (Vr::AggregateModel, model),
                (Vr::LoadMode, 1),
            ],
            &[],
        );
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        assert_eq!(i.step(0.0, 1e-5), OK);
        let (rc, cc) = i.get_f64(&[Vr::PairContacts as u32], 24);
        assert_eq!(rc, OK);
        let (rc, internal) = i.get_f64(&[Vr::LayerInternalBonds as u32], 4);
        assert_eq!(rc, OK);
        let (rc, fn_sum) = i.get_f64(&[Vr::LayerInternalFnSum as u32], 4);
        assert_eq!(rc, OK);
        let (rc, uz) = i.get_f64(&[Vr::TrackedUz as u32], 1);
        assert_eq!(rc, OK);
        assert!(uz[0].is_finite() && uz[0] < 0.0, "tracked uz {uz:?}");
        (
            (0..3).map(|l| cc[l * 6 + 2]).sum::<f64>(),
            internal.iter().sum::<f64>(),
            fn_sum.iter().sum::<f64>(),
        )
    };
    let (bonded, rigid) = (run(0), run(1));
    assert!(
        bonded.1 > 0.0 && bonded.2 > 0.0,
        "bonded clusters: {bonded:?}"
    );
    assert_eq!((rigid.1, rigid.2), (0.0, 0.0), "rigid clumps: {rigid:?}");
    // the contacts between different aggregates are there in both models
    assert!(
        rigid.0 > 0.0 && (rigid.0 / bonded.0 - 1.0).abs() < 0.05,
        "coarse-coarse contacts: rigid {} against bonded {}",
        rigid.0,
        bonded.0
    );
}

#[test]
fn settle_time_settles_the_specimen_under_gravity_before_t0_and_bad_values_are_refused() {
    let f = lib();
    let i = f.instantiate("settle", PavementFmu::INFO.instantiation_token);
    assert_eq!(i.set_f64(&[Vr::SettleTime as u32], &[-1.0]), ERROR);
    assert!(i.logged(&["settle_time"]), "{:?}", i.messages());
    // a small rigid-clump seed-002 specimen, unloaded, undamped, under gravity: the largest
    // layer speed after 0.2 ms with and without settling (measured 2026-12-20: 5.8e-4 m/s
    // as generated, 3.8e-15 m/s after 2 ms of settling)
    let run = |settle: f64| {
        let i = f.instantiate("seed002", PavementFmu::INFO.instantiation_token);
        assert_eq!(
            i.configure(&[(Vr::GridNx as u32, 5), (Vr::GridNy as u32, 5)]),
            OK
        );
        assert_eq!(
            i.set_i32(
                &[Vr::SpecimenKind as u32, Vr::AggregateModel as u32],
                &[2, 1]
            ),
            OK
        );
        let vrs: Vec<u32> = [
            Vr::Length,
            Vr::Width,
            Vr::Thickness,
            Vr::RMin,
            Vr::RMax,
            Vr::GridDx,
            Vr::GridDy,
            Vr::SettleTime,
        ]
        .iter()
        .map(|&v| v as u32)
        .collect();
        let vals = [0.04, 0.04, 0.045, 0.002, 0.002, 0.004, 0.004, settle];
        assert_eq!(i.set_f64(&vrs, &vals), OK);
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        assert_eq!(i.step(0.0, 2e-4), OK);
        let (rc, v) = i.get_f64(&[Vr::LayerVMax as u32], 4);
        assert_eq!(rc, OK);
        v[..3].iter().copied().fold(0.0, f64::max)
    };
    let (raw, settled) = (run(0.0), run(2e-3));
    println!("largest speed after 0.2 ms: {raw:.3e} m/s as generated, {settled:.3e} m/s settled");
    assert!(raw > 1e-6, "the unsettled specimen sags: {raw}");
    assert!(settled < 1e-6 * raw, "settled {settled} against {raw}");
}

#[test]
fn the_settled_state_is_cached_loaded_bitwise_and_a_corrupt_file_rebuilt_with_a_warning() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-pave-settled-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let folder = dir.to_string_lossy().to_string();
    // the small rigid-clump seed-002 specimen settled 1 ms, loaded by the plate for 0.2 ms:
    // (log of the instantiation, every output read bitwise)
    let run = || {
        let i = small_seed002(
            &f,
            "settled",
            &[(Vr::AggregateModel, 1), (Vr::LoadMode, 1)],
            &[(Vr::SettleTime, 1e-3)],
        );
        assert_eq!(i.set_str(&[Vr::SpecimenCache as u32], &[&folder]), OK);
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        let log: Vec<String> = i.messages().into_iter().map(|(_, m)| m).collect();
        assert_eq!(i.step(0.0, 2e-4), OK);
        let outs = [
            Vr::BottomFz,
            Vr::TrackedUz,
            Vr::MeanNormalForce,
            Vr::StrongContactShare,
        ];
        let mut bits: Vec<u64> = i
            .f64s(&outs.map(|v| v as u32))
            .iter()
            .map(|x| x.to_bits())
            .collect();
        let (rc, v) = i.get_f64(&[Vr::LayerVMax as u32], 4);
        assert_eq!(rc, OK);
        bits.extend(v.iter().map(|x| x.to_bits()));
        (log, bits)
    };
    let has = |log: &[String], needles: &[&str]| {
        log.iter().any(|m| needles.iter().all(|n| m.contains(n)))
    };
    let (log1, fresh) = run();
    assert!(
        has(&log1, &["specimen generated and cached in"]),
        "{log1:?}"
    );
    assert!(has(&log1, &["specimen settled", "written"]), "{log1:?}");
    let (log2, loaded) = run();
    assert!(has(&log2, &["specimen loaded from"]), "{log2:?}");
    assert!(has(&log2, &["settled state loaded from"]), "{log2:?}");
    assert_eq!(
        loaded, fresh,
        "the run from the cached settled state differs"
    );
    // a corrupt file: rebuilt with a warning naming the reason, the same results
    let file = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("settled-"))
        })
        .expect("a settled-state file in the cache folder");
    let mut bytes = std::fs::read(&file).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&file, &bytes).unwrap();
    let (log3, rebuilt) = run();
    assert!(has(&log3, &["rejected", "checksum"]), "{log3:?}");
    assert_eq!(rebuilt, fresh);
    let (log4, again) = run();
    assert!(has(&log4, &["settled state loaded from"]), "{log4:?}");
    assert_eq!(again, fresh);
    // a corrupt specimen file: regenerated with a warning, the same specimen, so the
    // settled state still loads
    let spec_file = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("specimen-"))
        })
        .expect("a specimen file in the cache folder");
    let text = std::fs::read_to_string(&spec_file).unwrap();
    std::fs::write(&spec_file, &text[..text.len() / 2]).unwrap();
    let (log5, regenerated) = run();
    assert!(
        has(&log5, &["specimen cache", "rejected", "generated again"]),
        "{log5:?}"
    );
    assert!(has(&log5, &["settled state loaded from"]), "{log5:?}");
    assert_eq!(regenerated, fresh);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "timing of the seed-000 layer (~1 min: generates it); run with --ignored --nocapture"]
fn settled_cache_timing_of_the_seed_000_layer() {
    // thread CPU time (/proc/thread-self/schedstat, ns): the FMU runs in this thread
    let cpu = || {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
            .map_or(f64::NAN, |ns| ns * 1e-9)
    };
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-pave-settle-timing-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let folder = dir.to_string_lossy().to_string();
    for run in ["first (generate, settle 10 ms)", "second (both caches)"] {
        let i = f.instantiate("seed000", PavementFmu::INFO.instantiation_token);
        assert_eq!(i.set_str(&[Vr::SpecimenCache as u32], &[&folder]), OK);
        assert_eq!(i.set_f64(&[Vr::SettleTime as u32], &[0.01]), OK);
        let t0 = cpu();
        let w0 = std::time::Instant::now();
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        println!(
            "{run}: initialisation {:.3} s CPU, {:.3} s wall; {:?}",
            cpu() - t0,
            w0.elapsed().as_secs_f64(),
            i.messages()
                .iter()
                .map(|(_, m)| m.as_str())
                .collect::<Vec<_>>()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_layer_table_is_a_string_parameter_and_bad_tables_are_refused_at_instantiation() {
    let f = lib();
    let dir = std::env::temp_dir().join(format!("fmu-pave-layers-{}", std::process::id()));
    let dir_s = dir.to_string_lossy().into_owned();
    // the small seed-002 specimen (10 x 10 x 11 balls of 2 mm, 4.5 cm) with a layer table
    let make = |name: &str, layers: &str| {
        let i = small_seed002(&f, name, &[(Vr::LoadMode, 1)], &[]);
        assert_eq!(
            i.set_str(
                &[Vr::Layers as u32, Vr::SpecimenCache as u32],
                &[layers, &dir_s]
            ),
            OK
        );
        i
    };
    let table = |voids: [f64; 3], thick: [f64; 3], sieve_475: f64| {
        format!(
            "[{{\"thickness\":{},\"passing\":[100,100,100,100,95,76.5,{sieve_475}],\"air_voids\":{},\"asphalt\":6}},\
              {{\"thickness\":{},\"passing\":[100,100,95,85,71,61,41],\"air_voids\":{},\"asphalt\":5}},\
              {{\"thickness\":{},\"passing\":[100,95,82.5,74,66.5,55,38],\"air_voids\":{},\"asphalt\":5}}]",
            thick[0], voids[0], thick[1], voids[1], thick[2], voids[2]
        )
    };
    // A passing rate that rises towards the finer sieve (80 % at 4.75 mm after 76.5 % at
    // 9.5 mm): Error, the message names the parameter, the layer and the fault.
    let i = make("rising", &table([3.0, 4.0, 5.0], [0.01, 0.015, 0.02], 80.0));
    assert_eq!(i.get_str(&[Vr::Layers as u32]).0, OK);
    assert_eq!(i.init(), ERROR);
    assert!(
        i.logged(&[
            "'layers'",
            "layer 0 (AC-13)",
            "passing rate rises",
            "does not sum"
        ]),
        "{:?}",
        i.messages()
    );
    // thicknesses that sum to 4.4 cm on a 4.5 cm specimen
    let i = make("sum", &table([3.0, 4.0, 5.0], [0.01, 0.015, 0.019], 53.0));
    assert_eq!(i.init(), ERROR);
    assert!(
        i.logged(&[
            "'layers'",
            "the layers' thicknesses sum to 0.044 m but thickness is 0.045 m"
        ]),
        "{:?}",
        i.messages()
    );
    // not JSON: the parse error quoted
    let i = make("json", "[{thickness: 0.01}]");
    assert_eq!(i.init(), ERROR);
    assert!(
        i.logged(&["'layers'", "not a JSON list of layers", "line 1 column 3"]),
        "{:?}",
        i.messages()
    );
    assert!(!dir.exists(), "no specimen generated for a refused table");
    // a valid table is used: 10 % air voids in every layer leave fewer balls than the
    // seed's 3 / 4 / 5 % (1100 sites: 110 deleted against 47; measured 2026-12-20 with the
    // loose balls pruned: 965 against 1047 particles)
    let count = |layers: &str| {
        let i = make("ok", layers);
        assert_eq!(i.init(), OK, "{:?}", i.messages());
        let (rc, n) = i.get_i32(&[Vr::Particles as u32], 1);
        assert_eq!(rc, OK);
        n[0]
    };
    let (seed, custom) = (
        count(""),
        count(&table([10.0, 10.0, 10.0], [0.01, 0.015, 0.02], 53.0)),
    );
    println!("particles: seed tables {seed}, 10 % voids {custom}");
    assert!(
        custom < seed && seed - custom > 40,
        "particles: seed tables {seed}, 10 % voids {custom}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
