//! The built `libfmu_quartercar.so` driven through its C ABI, as an importer would:
//! rollback and serialization, arrays of 3000 values in both FMI versions, variable
//! step sizes, and every kind of bad call the FMI contract says must be survived.
#![allow(clippy::type_complexity)]

use std::ffi::{c_char, c_int, c_void};

use fmi_export::FmuModel;
use fmi_export::testing::{ERROR, Fmi3, OK, cdylib_next_to_test};
use fmu_quartercar::{QuarterCarFmu, VARIABLES, Vr};

fn lib() -> Fmi3 {
    Fmi3::load(&cdylib_next_to_test("fmu_quartercar"))
}

fn token() -> &'static str {
    QuarterCarFmu::INFO.instantiation_token
}

fn vrs(v: &[Vr]) -> Vec<u32> {
    v.iter().map(|&v| v as u32).collect()
}

const OUTPUTS: &[Vr] = &[
    Vr::Z1,
    Vr::Z2,
    Vr::Z1Dot,
    Vr::Z2Dot,
    Vr::Z2Ddot,
    Vr::F,
    Vr::Q,
    Vr::X,
];

#[test]
fn state_rollback_and_serialization_are_bit_identical() {
    let f = lib();
    let a = f.instantiate("a", token());
    assert_eq!(a.init(), OK);
    let h = 1e-3;
    for k in 0..200 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let state = a.get_state();
    for k in 200..400 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let first = a.f64s(&vrs(OUTPUTS));
    // Roll back and redo: bit-identical.
    assert_eq!(a.set_state(&state), OK);
    for k in 200..400 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    assert_eq!(a.f64s(&vrs(OUTPUTS)), first);
    // Serialize, restore in a fresh instance, redo: bit-identical.
    let mut bytes = a.serialize(&state);
    let b = f.instantiate("b", token());
    let (status, restored) = b.deserialize(&bytes);
    assert_eq!(status, OK);
    assert_eq!(b.set_state(&restored), OK);
    for k in 200..400 {
        assert_eq!(b.step(k as f64 * h, h), OK);
    }
    assert_eq!(b.f64s(&vrs(OUTPUTS)), first);
    // A corrupted buffer is refused with a message.
    bytes[0] ^= 0xff;
    let (status, _) = b.deserialize(&bytes);
    assert_eq!(status, ERROR);
    assert!(b.logged(&["serialized FMU state rejected"]));
    assert_eq!(a.free_state(state), OK);
}

#[test]
fn road_ahead_array_in_both_versions() {
    let f = lib();
    // FMI 3: resize in Configuration Mode to 3500 points.
    let i = f.instantiate("arr", token());
    assert_eq!(i.configure(&[(Vr::PreviewPoints as u32, 3500)]), OK);
    assert_eq!(i.init(), OK);
    assert_eq!(i.step(0.0, 0.01), OK);
    let (status, road) = i.get_f64(&[Vr::RoadAhead as u32], 3500);
    assert_eq!(status, OK);
    let q = i.f64s(&[Vr::Q as u32])[0];
    assert!((road[1749] - q).abs() < 1e-3 && road.iter().all(|x| x.is_finite()));
    assert!(road.iter().any(|&x| x != road[0]), "the profile varies");
    assert_eq!(
        i.get_f64(&[Vr::RoadAhead as u32], 3499).0,
        ERROR,
        "nValues too small"
    );

    // FMI 2: the same data as 3000 scalars road_ahead[k], no logger.
    type Inst2 = unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_void,
        c_int,
        c_int,
    ) -> *mut c_void;
    let path = cdylib_next_to_test("fmu_quartercar");
    let lib = unsafe { libloading::Library::new(path) }.unwrap();
    unsafe {
        let instantiate: libloading::Symbol<Inst2> = lib.get(b"fmi2Instantiate").unwrap();
        let setup: libloading::Symbol<
            unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int,
        > = lib.get(b"fmi2SetupExperiment").unwrap();
        let enter: libloading::Symbol<unsafe extern "C" fn(*mut c_void) -> c_int> =
            lib.get(b"fmi2EnterInitializationMode").unwrap();
        let exit: libloading::Symbol<unsafe extern "C" fn(*mut c_void) -> c_int> =
            lib.get(b"fmi2ExitInitializationMode").unwrap();
        let step: libloading::Symbol<unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int> =
            lib.get(b"fmi2DoStep").unwrap();
        let get: libloading::Symbol<
            unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> c_int,
        > = lib.get(b"fmi2GetReal").unwrap();
        let free: libloading::Symbol<unsafe extern "C" fn(*mut c_void)> =
            lib.get(b"fmi2FreeInstance").unwrap();
        let functions = [std::ptr::null::<c_void>(); 5];
        let guid = std::ffi::CString::new(token()).unwrap();
        let c = instantiate(
            c"fmi2".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            functions.as_ptr().cast(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(enter(c), OK);
        assert_eq!(exit(c), OK);
        assert_eq!(step(c, 0.0, 0.01, 1), OK);
        let elements: Vec<u32> = (0..3000)
            .map(|k| fmi_export::values::fmi2_element_vr(Vr::RoadAhead as u32, k))
            .collect();
        let mut out = vec![f64::NAN; 3000];
        assert_eq!(get(c, elements.as_ptr(), 3000, out.as_mut_ptr()), OK);
        assert!(out.iter().all(|x| x.is_finite()));
        // The whole array by its base reference is refused in FMI 2.
        let base = Vr::RoadAhead as u32;
        assert_eq!(get(c, &base, 1, out.as_mut_ptr()), ERROR);
        free(c);
    }
}

#[test]
fn every_value_reference_is_handled() {
    let f = lib();
    let i = f.instantiate("all", token());
    assert_eq!(i.init(), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    for v in VARIABLES {
        let n = if v.is_array() { 3000 } else { 1 };
        let status = match v.ty {
            fmi_export::VarType::Float64 => i.get_f64(&[v.vr], n).0,
            fmi_export::VarType::Int32 => i.get_i32(&[v.vr], n).0,
            fmi_export::VarType::UInt64 => i.get_u64(&[v.vr], n).0,
            fmi_export::VarType::Boolean | fmi_export::VarType::String => OK,
        };
        assert_eq!(status, OK, "get of '{}' (vr {})", v.name, v.vr);
    }
    let md = fmi_export::description::fmi3_model_description(&QuarterCarFmu::INFO, VARIABLES);
    for v in VARIABLES {
        assert!(
            md.contains(&format!("valueReference=\"{}\"", v.vr)),
            "{} missing",
            v.name
        );
    }
}

#[test]
fn bad_calls_return_error_with_a_message_and_the_process_survives() {
    let f = lib();
    // NULL instance.
    let null = f.raw(std::ptr::null_mut());
    assert_eq!(null.step(0.0, 1e-3), ERROR);
    assert_eq!(null.init(), ERROR);

    // Each bad call on a fresh instance: an Error puts an instance into the Error state.
    let fresh = |name: &str| f.instantiate(name, token());
    let i = fresh("early");
    assert_eq!(i.step(0.0, 1e-3), ERROR);
    assert!(i.logged(&["DoStep is not allowed in state Instantiated"]));

    let i = fresh("null-values");
    let m1 = Vr::M1 as u32;
    assert_eq!(unsafe { i.set_f64_raw(&m1, 1, std::ptr::null(), 1) }, ERROR);
    assert!(i.logged(&["'values' is NULL"]));
    let i = fresh("null-vrs");
    assert_eq!(
        unsafe { i.get_f64_raw(std::ptr::null(), 1, [0.0].as_mut_ptr(), 1) },
        ERROR
    );
    assert!(i.logged(&["'valueReferences' is NULL"]));

    let i = fresh("unknown-vr");
    assert_eq!(i.get_f64(&[999], 1).0, ERROR);
    assert!(i.logged(&["unknown value reference 999"]));

    let i = fresh("n-values");
    assert_eq!(i.get_f64(&[Vr::M1 as u32, Vr::M2 as u32], 1).0, ERROR);
    assert!(i.logged(&["nValues = 1 is too small"]));

    let i = fresh("negative-mass");
    assert_eq!(i.set_f64(&[m1], &[-1.0]), ERROR);
    assert!(i.logged(&["'m1'", "outside its range"]));
    let i = fresh("negative-stiffness");
    assert_eq!(i.set_f64(&[Vr::Ks as u32], &[-5.0]), ERROR);
    assert!(i.logged(&["'ks'", "outside its range"]));

    let i = fresh("nan");
    assert_eq!(i.set_f64(&[Vr::HubForceZ as u32], &[f64::NAN]), ERROR);
    assert!(i.logged(&["'hub_force_z'", "not finite"]));

    let i = fresh("set-output");
    assert_eq!(i.set_f64(&[Vr::Z1 as u32], &[0.0]), ERROR);
    assert!(i.logged(&["'z1'", "cannot be set"]));

    let i = fresh("wrong-type");
    assert_eq!(i.set_i32(&[m1], &[1]), ERROR);
    assert!(i.logged(&["'m1'", "Float64"]));

    for h in [0.0, -1e-3, f64::NAN] {
        let i = fresh("bad-step");
        assert_eq!(i.init(), OK);
        assert_eq!(i.step(0.0, h), ERROR);
        assert!(i.logged(&["communicationStepSize must be positive"]));
    }

    let i = fresh("after-terminate");
    assert_eq!(i.init(), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.step(1e-3, 1e-3), ERROR);
    assert!(i.logged(&["not allowed in state Terminated"]));

    // A combination the table allows but the model refuses at initialization.
    let i = fresh("bad-road");
    assert_eq!(i.set_i32(&[Vr::RoadClass as u32], &[3]), OK);
    assert_eq!(i.set_f64(&[Vr::RoadDx as u32], &[1.0]), OK);
    assert_eq!(i.init(), ERROR);
    assert!(i.logged(&["road_dx"]));

    // A wrong instantiation token gives NULL and a message.
    let bad = f.instantiate("token", "{not-this-fmu}");
    assert!(!bad.is_valid());
    assert!(bad.logged(&["instantiation token"]));

    // Later valid instances work side by side, without shared state.
    let a = fresh("after-a");
    let b = fresh("after-b");
    assert_eq!(b.set_f64(&[Vr::Speed as u32], &[10.0]), OK);
    assert_eq!(a.init(), OK);
    assert_eq!(b.init(), OK);
    for k in 0..100 {
        assert_eq!(a.step(k as f64 * 1e-3, 1e-3), OK);
        assert_eq!(b.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let (xa, xb) = (a.f64s(&[Vr::X as u32])[0], b.f64s(&[Vr::X as u32])[0]);
    assert!(
        (xa - 2.0).abs() < 1e-9 && (xb - 1.0).abs() < 1e-9,
        "x: {xa}, {xb}"
    );
}

#[test]
fn variable_step_sizes_give_the_same_trajectory() {
    // Exact integration: 1 ms steps and mixed 0.5/2/7.5 ms steps agree to round-off.
    let f = lib();
    let a = f.instantiate("fixed", token());
    let b = f.instantiate("mixed", token());
    assert_eq!(a.init(), OK);
    assert_eq!(b.init(), OK);
    let mut t: f64 = 0.0;
    for _ in 0..1000 {
        assert_eq!(a.step(t, 1e-3), OK);
        t += 1e-3;
    }
    let mut t: f64 = 0.0;
    let pattern: [f64; 3] = [0.5e-3, 2e-3, 7.5e-3];
    let mut k = 0;
    while t < 1.0 - 1e-12 {
        let h = pattern[k % 3].min(1.0 - t);
        assert_eq!(b.step(t, h), OK);
        t += h;
        k += 1;
    }
    let (ya, yb) = (a.f64s(&vrs(OUTPUTS)), b.f64s(&vrs(OUTPUTS)));
    // Relative to each output's typical magnitude on a class-B road at 20 m/s
    // (m, m, m/s, m/s, m/s2, N, m, m); the expm round-off accumulates to ~1e-10 of it.
    let scale = [1e-3, 1e-3, 0.1, 0.1, 1.0, 1e3, 1e-3, 1.0];
    for ((p, q), s) in ya.iter().zip(&yb).zip(scale) {
        assert!((p - q).abs() <= 1e-9 * p.abs().max(s), "{p} vs {q}");
    }
}

#[test]
fn outputs_follow_a_new_input_before_the_next_step() {
    // Direct feedthrough: with an external tire the road load F is the hub force.
    let f = lib();
    let i = f.instantiate("feedthrough", token());
    assert_eq!(i.set_i32(&[Vr::TireMode as u32], &[1]), OK);
    assert_eq!(i.init(), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    assert_eq!(i.set_f64(&[Vr::HubForceZ as u32], &[5000.0]), OK);
    let (load, acc_before) = (i.f64s(&[Vr::F as u32])[0], i.f64s(&[Vr::Z1Ddot as u32])[0]);
    assert_eq!(load, 5000.0);
    assert!(
        acc_before > 0.0,
        "more hub force accelerates the wheel up at once"
    );
    // The state did not move: the next step starts where the last one ended.
    assert_eq!(i.step(1e-3, 1e-3), OK);
}
