//! The export layer through the C ABI of its example FMU `field_echo` (arrays sized
//! by a structural parameter, a panic hook): array round trips after reconfiguration,
//! and a panic caught, logged and poisoning only its own instance.
#![allow(clippy::type_complexity)]

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;

use libloading::{Library, Symbol};

type Inst = *mut c_void;
type Log3 = unsafe extern "C" fn(*mut c_void, i32, *const c_char, *const c_char);
static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn logger(_env: *mut c_void, _status: i32, _category: *const c_char, message: *const c_char) {
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned();
    MESSAGES.lock().unwrap().push(text);
}

fn library() -> Library {
    // cargo test builds examples into target/<profile>/examples.
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().parent().unwrap().join("examples/libfield_echo.so");
    unsafe { Library::new(&so) }.unwrap_or_else(|e| panic!("{}: {e}", so.display()))
}

struct Api<'a> {
    instantiate: Symbol<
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
    enter_config: Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    exit_config: Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    enter_init: Symbol<'a, unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> i32>,
    exit_init: Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    set_u64: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *const u64, usize) -> i32>,
    set_bool: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *const u8, usize) -> i32>,
    get: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> i32>,
    set: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32>,
    step: Symbol<'a, unsafe extern "C" fn(Inst, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> i32>,
    free: Symbol<'a, unsafe extern "C" fn(Inst)>,
}

impl<'a> Api<'a> {
    fn new(lib: &'a Library) -> Self {
        unsafe {
            Api {
                instantiate: lib.get(b"fmi3InstantiateCoSimulation").unwrap(),
                enter_config: lib.get(b"fmi3EnterConfigurationMode").unwrap(),
                exit_config: lib.get(b"fmi3ExitConfigurationMode").unwrap(),
                enter_init: lib.get(b"fmi3EnterInitializationMode").unwrap(),
                exit_init: lib.get(b"fmi3ExitInitializationMode").unwrap(),
                set_u64: lib.get(b"fmi3SetUInt64").unwrap(),
                set_bool: lib.get(b"fmi3SetBoolean").unwrap(),
                get: lib.get(b"fmi3GetFloat64").unwrap(),
                set: lib.get(b"fmi3SetFloat64").unwrap(),
                step: lib.get(b"fmi3DoStep").unwrap(),
                free: lib.get(b"fmi3FreeInstance").unwrap(),
            }
        }
    }

    fn instance(&self, n: Option<u64>) -> Inst {
        let i = unsafe {
            (self.instantiate)(
                c"echo".as_ptr(),
                c"{field-echo-test-fmu-1}".as_ptr(),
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
        };
        assert!(!i.is_null());
        if let Some(n) = n {
            unsafe {
                assert_eq!((self.enter_config)(i), 0);
                assert_eq!((self.set_u64)(i, &1, 1, &n, 1), 0);
                assert_eq!((self.exit_config)(i), 0);
            }
        }
        unsafe {
            assert_eq!((self.enter_init)(i, false, 0.0, 0.0, false, 0.0), 0);
            assert_eq!((self.exit_init)(i), 0);
        }
        i
    }

    fn step(&self, i: Inst, t: f64, h: f64) -> i32 {
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        unsafe { (self.step)(i, t, h, true, &mut a, &mut b, &mut c, &mut l) }
    }
}

#[test]
fn field_of_5000_values_round_trips_after_reconfiguration() {
    let lib = library();
    let api = Api::new(&lib);
    let i = api.instance(Some(5000));
    let u: Vec<f64> = (0..5000).map(|k| k as f64 * 0.5).collect();
    let mut y = vec![0.0; 5000];
    unsafe {
        assert_eq!((api.set)(i, &3, 1, u.as_ptr(), 5000), 0);
        assert_eq!(api.step(i, 0.0, 0.1), 0);
        assert_eq!((api.get)(i, &4, 1, y.as_mut_ptr(), 5000), 0);
    }
    for (k, v) in y.iter().enumerate() {
        assert_eq!(*v, 2.0 * u[k]);
    }
    // The default size is refused now.
    unsafe {
        assert_eq!((api.get)(i, &4, 1, y.as_mut_ptr(), 3000), 3);
        (api.free)(i);
    }
}

#[test]
fn a_panic_is_caught_logged_and_poisons_only_its_instance() {
    let lib = library();
    let api = Api::new(&lib);
    let victim = api.instance(None);
    let bystander = api.instance(None);
    MESSAGES.lock().unwrap().clear();
    unsafe {
        assert_eq!((api.set_bool)(victim, &6, 1, &1u8, 1), 0);
        assert_eq!(api.step(victim, 0.0, 0.1), 3, "a panic must come back as Error");
        // Every later call on the victim is refused...
        let mut y = [0.0];
        assert_eq!((api.get)(victim, &5, 1, y.as_mut_ptr(), 1), 3);
        // ...while the other instance goes on.
        assert_eq!(api.step(bystander, 0.0, 0.1), 0);
        (api.free)(victim);
        (api.free)(bystander);
    }
    let messages = MESSAGES.lock().unwrap().clone();
    assert!(
        messages.iter().any(|m| m.contains("panic_in_step requested") && m.contains("poisoned")),
        "{messages:?}"
    );
    assert!(messages.iter().any(|m| m.contains("unusable after an internal error")), "{messages:?}");
    // A new instance works.
    let fresh = api.instance(None);
    assert_eq!(api.step(fresh, 0.0, 0.1), 0);
    unsafe { (api.free)(fresh) };
}
