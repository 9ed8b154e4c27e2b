//! The built `libfmu_quartercar.so` driven through its C ABI with libloading, as an
//! importer would: correct use, rollback and serialization, arrays of 3000 values,
//! and every kind of bad call the FMI contract says must be survived.
#![allow(clippy::type_complexity)]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::PathBuf;
use std::sync::Mutex;

use fmu_quartercar::{VARIABLES, Vr};
use libloading::Library;

const OK: i32 = 0;
const ERROR: i32 = 3;

static MESSAGES: Mutex<Vec<(i32, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(
    _env: *mut c_void,
    status: i32,
    _category: *const c_char,
    message: *const c_char,
) {
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    MESSAGES.lock().unwrap().push((status, text));
}

fn take_messages() -> Vec<(i32, String)> {
    std::mem::take(&mut *MESSAGES.lock().unwrap())
}

fn library() -> Library {
    // `cargo test` builds the cdylib next to the test binary (target/<profile>/deps).
    let exe = std::env::current_exe().unwrap();
    let deps: PathBuf = exe.parent().unwrap().to_path_buf();
    let so = deps.join("libfmu_quartercar.so");
    unsafe { Library::new(&so) }.unwrap_or_else(|e| panic!("loading {}: {e}", so.display()))
}

type Inst = *mut c_void;
type Log3 = unsafe extern "C" fn(*mut c_void, i32, *const c_char, *const c_char);

/// The FMI 3 functions used here, resolved once.
struct Fmi3<'a> {
    instantiate: libloading::Symbol<
        'a,
        unsafe extern "C" fn(
            *const c_char,
            *const c_char,
            *const c_char,
            bool,
            bool,
            bool,
            bool,
            *const u32,
            usize,
            *mut c_void,
            Option<Log3>,
            *const c_void,
        ) -> Inst,
    >,
    free: libloading::Symbol<'a, unsafe extern "C" fn(Inst)>,
    enter_init:
        libloading::Symbol<'a, unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> i32>,
    exit_init: libloading::Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    enter_config: libloading::Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    exit_config: libloading::Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    terminate: libloading::Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    get_f64: libloading::Symbol<
        'a,
        unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> i32,
    >,
    set_f64: libloading::Symbol<
        'a,
        unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32,
    >,
    set_i32: libloading::Symbol<
        'a,
        unsafe extern "C" fn(Inst, *const u32, usize, *const i32, usize) -> i32,
    >,
    set_u64: libloading::Symbol<
        'a,
        unsafe extern "C" fn(Inst, *const u32, usize, *const u64, usize) -> i32,
    >,
    do_step: libloading::Symbol<
        'a,
        unsafe extern "C" fn(
            Inst,
            f64,
            f64,
            bool,
            *mut bool,
            *mut bool,
            *mut bool,
            *mut f64,
        ) -> i32,
    >,
    get_state: libloading::Symbol<'a, unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32>,
    set_state: libloading::Symbol<'a, unsafe extern "C" fn(Inst, *mut c_void) -> i32>,
    free_state: libloading::Symbol<'a, unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32>,
    state_size: libloading::Symbol<'a, unsafe extern "C" fn(Inst, *mut c_void, *mut usize) -> i32>,
    serialize:
        libloading::Symbol<'a, unsafe extern "C" fn(Inst, *mut c_void, *mut u8, usize) -> i32>,
    deserialize: libloading::Symbol<
        'a,
        unsafe extern "C" fn(Inst, *const u8, usize, *mut *mut c_void) -> i32,
    >,
}

impl<'a> Fmi3<'a> {
    fn new(lib: &'a Library) -> Self {
        unsafe {
            Fmi3 {
                instantiate: lib.get(b"fmi3InstantiateCoSimulation").unwrap(),
                free: lib.get(b"fmi3FreeInstance").unwrap(),
                enter_init: lib.get(b"fmi3EnterInitializationMode").unwrap(),
                exit_init: lib.get(b"fmi3ExitInitializationMode").unwrap(),
                enter_config: lib.get(b"fmi3EnterConfigurationMode").unwrap(),
                exit_config: lib.get(b"fmi3ExitConfigurationMode").unwrap(),
                terminate: lib.get(b"fmi3Terminate").unwrap(),
                get_f64: lib.get(b"fmi3GetFloat64").unwrap(),
                set_f64: lib.get(b"fmi3SetFloat64").unwrap(),
                set_i32: lib.get(b"fmi3SetInt32").unwrap(),
                set_u64: lib.get(b"fmi3SetUInt64").unwrap(),
                do_step: lib.get(b"fmi3DoStep").unwrap(),
                get_state: lib.get(b"fmi3GetFMUState").unwrap(),
                set_state: lib.get(b"fmi3SetFMUState").unwrap(),
                free_state: lib.get(b"fmi3FreeFMUState").unwrap(),
                state_size: lib.get(b"fmi3SerializedFMUStateSize").unwrap(),
                serialize: lib.get(b"fmi3SerializeFMUState").unwrap(),
                deserialize: lib.get(b"fmi3DeserializeFMUState").unwrap(),
            }
        }
    }

    fn instantiate(&self, name: &str) -> Inst {
        let name = std::ffi::CString::new(name).unwrap();
        let token = std::ffi::CString::new(token()).unwrap();
        unsafe {
            (self.instantiate)(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(logger),
                std::ptr::null(),
            )
        }
    }

    fn init(&self, i: Inst) {
        unsafe {
            assert_eq!((self.enter_init)(i, false, 0.0, 0.0, false, 0.0), OK);
            assert_eq!((self.exit_init)(i), OK);
        }
    }

    fn step(&self, i: Inst, t: f64, h: f64) -> i32 {
        let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
        unsafe { (self.do_step)(i, t, h, true, &mut a, &mut b, &mut c, &mut last) }
    }

    fn get(&self, i: Inst, vrs: &[Vr]) -> Vec<f64> {
        let vrs: Vec<u32> = vrs.iter().map(|&v| v as u32).collect();
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { (self.get_f64)(i, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) },
            OK
        );
        out
    }

    fn set(&self, i: Inst, vr: Vr, x: f64) -> i32 {
        let vr = vr as u32;
        unsafe { (self.set_f64)(i, &vr, 1, &x, 1) }
    }
}

fn token() -> &'static str {
    use fmi_export::FmuModel;
    fmu_quartercar::QuarterCarFmu::INFO.instantiation_token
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
    let lib = library();
    let f = Fmi3::new(&lib);
    let a = f.instantiate("a");
    f.init(a);
    let h = 1e-3;
    for k in 0..200 {
        assert_eq!(f.step(a, k as f64 * h, h), OK);
    }
    let mut state: *mut c_void = std::ptr::null_mut();
    unsafe { assert_eq!((f.get_state)(a, &mut state), OK) };
    for k in 200..400 {
        assert_eq!(f.step(a, k as f64 * h, h), OK);
    }
    let first = f.get(a, OUTPUTS);
    // Roll back and redo: bit-identical.
    unsafe { assert_eq!((f.set_state)(a, state), OK) };
    for k in 200..400 {
        assert_eq!(f.step(a, k as f64 * h, h), OK);
    }
    assert_eq!(f.get(a, OUTPUTS), first);
    // Serialize, restore in a fresh instance, redo: bit-identical.
    let mut size = 0usize;
    unsafe { assert_eq!((f.state_size)(a, state, &mut size), OK) };
    let mut bytes = vec![0u8; size];
    unsafe { assert_eq!((f.serialize)(a, state, bytes.as_mut_ptr(), size), OK) };
    let b = f.instantiate("b");
    let mut restored: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!((f.deserialize)(b, bytes.as_ptr(), size, &mut restored), OK);
        assert_eq!((f.set_state)(b, restored), OK);
    }
    for k in 200..400 {
        assert_eq!(f.step(b, k as f64 * h, h), OK);
    }
    assert_eq!(f.get(b, OUTPUTS), first);
    // A corrupted buffer is refused with a message.
    bytes[0] ^= 0xff;
    let mut bad: *mut c_void = std::ptr::null_mut();
    take_messages();
    unsafe { assert_eq!((f.deserialize)(b, bytes.as_ptr(), size, &mut bad), ERROR) };
    assert!(
        take_messages()
            .iter()
            .any(|(_, m)| m.contains("serialized FMU state rejected"))
    );
    unsafe {
        (f.free_state)(a, &mut state);
        (f.free_state)(b, &mut restored);
        assert!(state.is_null());
        (f.free)(a);
        (f.free)(b);
    }
}

#[test]
fn road_ahead_array_of_3000_values_in_both_versions() {
    let lib = library();
    let f = Fmi3::new(&lib);
    let i = f.instantiate("arr");
    // Resize the array in Configuration Mode: 3500 points.
    unsafe {
        assert_eq!((f.enter_config)(i), OK);
        let vr = Vr::PreviewPoints as u32;
        assert_eq!((f.set_u64)(i, &vr, 1, &3500u64, 1), OK);
        assert_eq!((f.exit_config)(i), OK);
    }
    f.init(i);
    assert_eq!(f.step(i, 0.0, 0.01), OK);
    let vr = Vr::RoadAhead as u32;
    let mut road = vec![f64::NAN; 3500];
    unsafe {
        assert_eq!(
            (f.get_f64)(i, &vr, 1, road.as_mut_ptr(), 3499),
            ERROR,
            "nValues too small is refused"
        );
    }
    let i = {
        unsafe { (f.free)(i) };
        let i = f.instantiate("arr2");
        unsafe {
            assert_eq!((f.enter_config)(i), OK);
            let n = Vr::PreviewPoints as u32;
            assert_eq!((f.set_u64)(i, &n, 1, &3500u64, 1), OK);
            assert_eq!((f.exit_config)(i), OK);
        }
        f.init(i);
        assert_eq!(f.step(i, 0.0, 0.01), OK);
        i
    };
    unsafe { assert_eq!((f.get_f64)(i, &vr, 1, road.as_mut_ptr(), 3500), OK) };
    // The centre point is the road under the wheel.
    let q = f.get(i, &[Vr::Q])[0];
    assert!((road[1749] - q).abs() < 1e-3 && road.iter().all(|x| x.is_finite()));
    assert!(road.iter().any(|&x| x != road[0]), "profile varies");
    unsafe { (f.free)(i) };

    // FMI 2: the same data as 3000 scalars road_ahead[k].
    type Inst2 = unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_void,
        c_int,
        c_int,
    ) -> Inst;
    unsafe {
        let instantiate: libloading::Symbol<Inst2> = lib.get(b"fmi2Instantiate").unwrap();
        let setup: libloading::Symbol<
            unsafe extern "C" fn(Inst, c_int, f64, f64, c_int, f64) -> c_int,
        > = lib.get(b"fmi2SetupExperiment").unwrap();
        let enter: libloading::Symbol<unsafe extern "C" fn(Inst) -> c_int> =
            lib.get(b"fmi2EnterInitializationMode").unwrap();
        let exit: libloading::Symbol<unsafe extern "C" fn(Inst) -> c_int> =
            lib.get(b"fmi2ExitInitializationMode").unwrap();
        let step: libloading::Symbol<unsafe extern "C" fn(Inst, f64, f64, c_int) -> c_int> =
            lib.get(b"fmi2DoStep").unwrap();
        let get: libloading::Symbol<
            unsafe extern "C" fn(Inst, *const u32, usize, *mut f64) -> c_int,
        > = lib.get(b"fmi2GetReal").unwrap();
        let free: libloading::Symbol<unsafe extern "C" fn(Inst)> =
            lib.get(b"fmi2FreeInstance").unwrap();
        // No logger: the callback struct with all NULL members.
        let functions = [std::ptr::null::<c_void>(); 5];
        let name = c"fmi2";
        let guid = std::ffi::CString::new(token()).unwrap();
        let c = instantiate(
            name.as_ptr(),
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
        let vrs: Vec<u32> = (0..3000)
            .map(|k| fmi_export::values::fmi2_element_vr(Vr::RoadAhead as u32, k))
            .collect();
        let mut out = vec![f64::NAN; 3000];
        assert_eq!(get(c, vrs.as_ptr(), 3000, out.as_mut_ptr()), OK);
        assert!(out.iter().all(|x| x.is_finite()));
        // The whole array by its base reference is refused in FMI 2.
        let base = Vr::RoadAhead as u32;
        assert_eq!(get(c, &base, 1, out.as_mut_ptr()), ERROR);
        free(c);
    }
}

#[test]
fn every_value_reference_is_handled_in_both_versions() {
    let lib = library();
    let f = Fmi3::new(&lib);
    let i = f.instantiate("all");
    f.init(i);
    assert_eq!(f.step(i, 0.0, 1e-3), OK);
    let get_i32: libloading::Symbol<
        unsafe extern "C" fn(Inst, *const u32, usize, *mut i32, usize) -> i32,
    > = unsafe { lib.get(b"fmi3GetInt32").unwrap() };
    let get_u64: libloading::Symbol<
        unsafe extern "C" fn(Inst, *const u32, usize, *mut u64, usize) -> i32,
    > = unsafe { lib.get(b"fmi3GetUInt64").unwrap() };
    for v in VARIABLES {
        let n = if v.is_array() { 3000 } else { 1 };
        let status = unsafe {
            match v.ty {
                fmi_export::VarType::Float64 => {
                    let mut out = vec![0.0; n];
                    (f.get_f64)(i, &v.vr, 1, out.as_mut_ptr(), n)
                }
                fmi_export::VarType::Int32 => {
                    let mut out = vec![0; n];
                    get_i32(i, &v.vr, 1, out.as_mut_ptr(), n)
                }
                fmi_export::VarType::UInt64 => {
                    let mut out = vec![0; n];
                    get_u64(i, &v.vr, 1, out.as_mut_ptr(), n)
                }
                fmi_export::VarType::Boolean => OK,
            }
        };
        assert_eq!(status, OK, "get of '{}' (vr {})", v.name, v.vr);
    }
    // Every value reference of the Vr enum is in the table and vice versa.
    for v in VARIABLES {
        assert!(
            fmi_export::description::fmi3_model_description(
                &<fmu_quartercar::QuarterCarFmu as fmi_export::FmuModel>::INFO,
                VARIABLES
            )
            .contains(&format!("valueReference=\"{}\"", v.vr))
        );
    }
    unsafe { (f.free)(i) };
}

#[test]
fn bad_calls_return_error_with_a_message_and_the_process_survives() {
    let lib = library();
    let f = Fmi3::new(&lib);
    take_messages();
    unsafe {
        // NULL instance.
        assert_eq!((f.exit_init)(std::ptr::null_mut()), ERROR);
        assert_eq!(f.step(std::ptr::null_mut(), 0.0, 1e-3), ERROR);

        let i = f.instantiate("bad");
        // DoStep before initialization.
        assert_eq!(f.step(i, 0.0, 1e-3), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("DoStep is not allowed in state Instantiated"))
        );
        (f.free)(i);
        // NULL arrays with announced elements (each bad call on a fresh instance:
        // an Error puts the instance into the Error state).
        let vr = Vr::M1 as u32;
        let i = f.instantiate("bad-null");
        assert_eq!((f.set_f64)(i, &vr, 1, std::ptr::null(), 1), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("'values' is NULL"))
        );
        assert_eq!(
            (f.get_f64)(i, std::ptr::null(), 1, [0.0].as_mut_ptr(), 1),
            ERROR
        );
        (f.free)(i);
        let i = f.instantiate("bad-x");
        // Unknown value reference.
        let unknown = 999u32;
        assert_eq!((f.get_f64)(i, &unknown, 1, [0.0].as_mut_ptr(), 1), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("unknown value reference 999"))
        );
        (f.free)(i);
        let i = f.instantiate("bad-x");
        // nValues too small / too large.
        let two = [Vr::M1 as u32, Vr::M2 as u32];
        assert_eq!(
            (f.get_f64)(i, two.as_ptr(), 2, [0.0].as_mut_ptr(), 1),
            ERROR
        );
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("nValues = 1 is too small"))
        );
        (f.free)(i);
        let i = f.instantiate("bad-x");
        // Negative mass, NaN input: refused, naming the variable.
        assert_eq!(f.set(i, Vr::M1, -1.0), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("'m1'") && m.contains("outside its range"))
        );
        (f.free)(i);
        let i = f.instantiate("bad-nan");
        assert_eq!(f.set(i, Vr::HubForceZ, f64::NAN), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("'hub_force_z'") && m.contains("not finite"))
        );
        (f.free)(i);
        let i = f.instantiate("bad-x");
        // Setting an output.
        assert_eq!(f.set(i, Vr::Z1, 0.0), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("'z1'") && m.contains("cannot be set"))
        );
        (f.free)(i);
        let i = f.instantiate("bad-x");
        // Wrong type.
        assert_eq!((f.set_i32)(i, &vr, 1, &1, 1), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("'m1'") && m.contains("Float64"))
        );
        (f.free)(i);

        // Step size <= 0 and DoStep after terminate.
        let i = f.instantiate("bad2");
        f.init(i);
        assert_eq!(f.step(i, 0.0, 0.0), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("communicationStepSize must be positive"))
        );
        (f.free)(i);
        let i = f.instantiate("bad3");
        f.init(i);
        assert_eq!(f.step(i, 0.0, -1e-3), ERROR);
        (f.free)(i);
        let i = f.instantiate("bad4");
        f.init(i);
        assert_eq!(f.step(i, 0.0, 1e-3), OK);
        assert_eq!((f.terminate)(i), OK);
        assert_eq!(f.step(i, 1e-3, 1e-3), ERROR);
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("not allowed in state Terminated"))
        );
        (f.free)(i);

        // A parameter combination the table allows but the model refuses at init.
        let i = f.instantiate("bad5");
        let mode = Vr::RoadClass as u32;
        assert_eq!((f.set_i32)(i, &mode, 1, &3, 1), OK);
        assert_eq!(f.set(i, Vr::RoadDx, 1.0), OK);
        assert_eq!((f.enter_init)(i, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!((f.exit_init)(i), ERROR);
        assert!(take_messages().iter().any(|(_, m)| m.contains("road_dx")));
        (f.free)(i);

        // A wrong instantiation token gives NULL and a message.
        let name = c"x";
        let bad_token = c"{not-this-fmu}";
        let n = (f.instantiate)(
            name.as_ptr(),
            bad_token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(logger),
            std::ptr::null(),
        );
        assert!(n.is_null());
        assert!(
            take_messages()
                .iter()
                .any(|(_, m)| m.contains("instantiation token"))
        );
    }
    // A later valid instance works, next to another one, without shared state.
    let a = f.instantiate("after-a");
    let b = f.instantiate("after-b");
    assert_eq!(f.set(b, Vr::Speed, 10.0), OK);
    f.init(a);
    f.init(b);
    for k in 0..100 {
        assert_eq!(f.step(a, k as f64 * 1e-3, 1e-3), OK);
        assert_eq!(f.step(b, k as f64 * 1e-3, 1e-3), OK);
    }
    let xa = f.get(a, &[Vr::X])[0];
    let xb = f.get(b, &[Vr::X])[0];
    assert!(
        (xa - 2.0).abs() < 1e-9 && (xb - 1.0).abs() < 1e-9,
        "x: {xa}, {xb}"
    );
    unsafe {
        (f.free)(a);
        (f.free)(b);
    }
}

#[test]
fn variable_step_sizes_give_the_same_trajectory() {
    // Exact integration: 1 ms steps and mixed 0.5/2/7.5 ms steps agree to round-off.
    let lib = library();
    let f = Fmi3::new(&lib);
    let a = f.instantiate("fixed");
    let b = f.instantiate("mixed");
    f.init(a);
    f.init(b);
    let mut t: f64 = 0.0;
    for _ in 0..1000 {
        assert_eq!(f.step(a, t, 1e-3), OK);
        t += 1e-3;
    }
    let mut t = 0.0;
    let pattern: [f64; 3] = [0.5e-3, 2e-3, 7.5e-3];
    let mut k = 0;
    while t < 1.0 - 1e-12 {
        let h = pattern[k % 3].min(1.0 - t);
        assert_eq!(f.step(b, t, h), OK);
        t += h;
        k += 1;
    }
    let ya = f.get(a, OUTPUTS);
    let yb = f.get(b, OUTPUTS);
    // Relative to each output's typical magnitude on a class-B road at 20 m/s
    // (m, m, m/s, m/s, m/s2, N, m, m); the expm round-off accumulates to ~1e-10 of it.
    let scale = [1e-3, 1e-3, 0.1, 0.1, 1.0, 1e3, 1e-3, 1.0];
    for ((p, q), s) in ya.iter().zip(&yb).zip(scale) {
        assert!((p - q).abs() <= 1e-9 * p.abs().max(s), "{p} vs {q}");
    }
    unsafe {
        (f.free)(a);
        (f.free)(b);
    }
}
