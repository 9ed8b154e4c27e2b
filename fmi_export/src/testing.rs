//! A minimal FMI 3.0 importer for tests of the built FMU libraries through their C
//! ABI (feature `testing`). It calls the raw entry points exactly as a foreign
//! importer would and returns the raw status codes, so tests can assert on them;
//! each instance collects its own log messages (through `instanceEnvironment`), so
//! tests running in parallel do not see each other's messages.
#![allow(
    clippy::missing_safety_doc,
    clippy::type_complexity,
    missing_debug_implementations
)]

use std::ffi::{CStr, CString, c_char, c_void};
use std::path::Path;
use std::sync::Mutex;

use libloading::{Library, Symbol};

/// FMI status codes as integers.
pub const OK: i32 = 0;
/// `fmi3Discard`.
pub const DISCARD: i32 = 2;
/// `fmi3Error`.
pub const ERROR: i32 = 3;

type Messages = Mutex<Vec<(i32, String)>>;

unsafe extern "C" fn collect(
    env: *mut c_void,
    status: i32,
    _category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the instance's boxed message list; the message is NUL-terminated.
    let (list, text) = unsafe {
        (
            &*env.cast::<Messages>(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    if let Ok(mut m) = list.lock() {
        m.push((status, text));
    }
}

/// Path of a cdylib built next to the running test binary (`target/<profile>/deps`).
pub fn cdylib_next_to_test(lib_name: &str) -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    exe.parent()
        .unwrap_or(Path::new("."))
        .join(format!("lib{lib_name}.so"))
}

type Inst = *mut c_void;
type Log3 = unsafe extern "C" fn(*mut c_void, i32, *const c_char, *const c_char);

/// The FMI 3 functions of one library, resolved once.
pub struct Fmi3 {
    _lib: Library,
    instantiate: unsafe extern "C" fn(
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
    free: unsafe extern "C" fn(Inst),
    enter_init: unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> i32,
    exit_init: unsafe extern "C" fn(Inst) -> i32,
    enter_config: unsafe extern "C" fn(Inst) -> i32,
    exit_config: unsafe extern "C" fn(Inst) -> i32,
    terminate: unsafe extern "C" fn(Inst) -> i32,
    get_f64: unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> i32,
    set_f64: unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32,
    get_i32: unsafe extern "C" fn(Inst, *const u32, usize, *mut i32, usize) -> i32,
    set_i32: unsafe extern "C" fn(Inst, *const u32, usize, *const i32, usize) -> i32,
    get_u64: unsafe extern "C" fn(Inst, *const u32, usize, *mut u64, usize) -> i32,
    set_u64: unsafe extern "C" fn(Inst, *const u32, usize, *const u64, usize) -> i32,
    set_bool: unsafe extern "C" fn(Inst, *const u32, usize, *const u8, usize) -> i32,
    get_str: unsafe extern "C" fn(Inst, *const u32, usize, *mut *const c_char, usize) -> i32,
    set_str: unsafe extern "C" fn(Inst, *const u32, usize, *const *const c_char, usize) -> i32,
    do_step: unsafe extern "C" fn(
        Inst,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> i32,
    get_state: unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32,
    set_state: unsafe extern "C" fn(Inst, *mut c_void) -> i32,
    free_state: unsafe extern "C" fn(Inst, *mut *mut c_void) -> i32,
    state_size: unsafe extern "C" fn(Inst, *mut c_void, *mut usize) -> i32,
    serialize: unsafe extern "C" fn(Inst, *mut c_void, *mut u8, usize) -> i32,
    deserialize: unsafe extern "C" fn(Inst, *const u8, usize, *mut *mut c_void) -> i32,
}

fn sym<T: Copy>(lib: &Library, name: &str) -> T {
    // SAFETY: the caller names the FMI 3 function whose signature T is.
    let s: Symbol<T> =
        unsafe { lib.get(name.as_bytes()) }.unwrap_or_else(|e| panic!("symbol {name}: {e}"));
    *s
}

impl Fmi3 {
    /// Loads a built FMU library and resolves the functions.
    pub fn load(path: &Path) -> Self {
        // SAFETY: loading our own FMU library.
        let lib = unsafe { Library::new(path) }
            .unwrap_or_else(|e| panic!("loading {}: {e}", path.display()));
        Fmi3 {
            instantiate: sym(&lib, "fmi3InstantiateCoSimulation"),
            free: sym(&lib, "fmi3FreeInstance"),
            enter_init: sym(&lib, "fmi3EnterInitializationMode"),
            exit_init: sym(&lib, "fmi3ExitInitializationMode"),
            enter_config: sym(&lib, "fmi3EnterConfigurationMode"),
            exit_config: sym(&lib, "fmi3ExitConfigurationMode"),
            terminate: sym(&lib, "fmi3Terminate"),
            get_f64: sym(&lib, "fmi3GetFloat64"),
            set_f64: sym(&lib, "fmi3SetFloat64"),
            get_i32: sym(&lib, "fmi3GetInt32"),
            set_i32: sym(&lib, "fmi3SetInt32"),
            get_u64: sym(&lib, "fmi3GetUInt64"),
            set_u64: sym(&lib, "fmi3SetUInt64"),
            set_bool: sym(&lib, "fmi3SetBoolean"),
            get_str: sym(&lib, "fmi3GetString"),
            set_str: sym(&lib, "fmi3SetString"),
            do_step: sym(&lib, "fmi3DoStep"),
            get_state: sym(&lib, "fmi3GetFMUState"),
            set_state: sym(&lib, "fmi3SetFMUState"),
            free_state: sym(&lib, "fmi3FreeFMUState"),
            state_size: sym(&lib, "fmi3SerializedFMUStateSize"),
            serialize: sym(&lib, "fmi3SerializeFMUState"),
            deserialize: sym(&lib, "fmi3DeserializeFMUState"),
            _lib: lib,
        }
    }

    /// `fmi3InstantiateCoSimulation` with the collecting logger; NULL on failure.
    pub fn instantiate(&self, name: &str, token: &str) -> Instance<'_> {
        let name = CString::new(name).unwrap_or_default();
        let token = CString::new(token).unwrap_or_default();
        let log: Box<Messages> = Box::new(Mutex::new(Vec::new()));
        let env = (&*log as *const Messages).cast_mut().cast::<c_void>();
        // SAFETY: valid strings and callback; the other pointers may be NULL.
        let raw = unsafe {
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
                env,
                Some(collect),
                std::ptr::null(),
            )
        };
        Instance {
            api: self,
            raw,
            log,
        }
    }

    /// An instance handle around a raw pointer, e.g. NULL, to test refusals.
    pub fn raw(&self, raw: *mut c_void) -> Instance<'_> {
        Instance {
            api: self,
            raw,
            log: Box::new(Mutex::new(Vec::new())),
        }
    }
}

/// One instance; freed on drop.
pub struct Instance<'a> {
    api: &'a Fmi3,
    /// The raw `fmi3Instance` (NULL when instantiation failed).
    pub raw: *mut c_void,
    log: Box<Messages>,
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: NULL or our live instance.
        unsafe { (self.api.free)(self.raw) }
    }
}

/// An FMU state pointer owned by the test.
pub struct FmuState(pub *mut c_void);

impl Instance<'_> {
    /// Takes (and clears) the messages this instance logged so far.
    pub fn messages(&self) -> Vec<(i32, String)> {
        self.log
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// True if a message logged since the last check contains every needle.
    pub fn logged(&self, needles: &[&str]) -> bool {
        self.messages()
            .iter()
            .any(|(_, m)| needles.iter().all(|n| m.contains(n)))
    }

    /// Is the instance non-NULL?
    pub fn is_valid(&self) -> bool {
        !self.raw.is_null()
    }
    /// Enter and exit Initialization Mode at t = 0; returns the exit status.
    pub fn init(&self) -> i32 {
        // SAFETY: FMI call with valid arguments.
        unsafe {
            let s = (self.api.enter_init)(self.raw, false, 0.0, 0.0, false, 0.0);
            if s != OK {
                return s;
            }
            (self.api.exit_init)(self.raw)
        }
    }
    /// Enter Configuration Mode, set UInt64 structural parameters, exit.
    pub fn configure(&self, sizes: &[(u32, u64)]) -> i32 {
        // SAFETY: FMI calls with valid arguments.
        unsafe {
            let mut s = (self.api.enter_config)(self.raw);
            for (vr, n) in sizes {
                s = s.max((self.api.set_u64)(self.raw, vr, 1, n, 1));
            }
            s.max((self.api.exit_config)(self.raw))
        }
    }
    /// `fmi3DoStep`.
    pub fn step(&self, t: f64, h: f64) -> i32 {
        let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
        // SAFETY: valid out-pointers.
        unsafe { (self.api.do_step)(self.raw, t, h, true, &mut a, &mut b, &mut c, &mut last) }
    }
    /// `fmi3Terminate`.
    pub fn terminate(&self) -> i32 {
        // SAFETY: FMI call.
        unsafe { (self.api.terminate)(self.raw) }
    }
    /// `fmi3GetFloat64` of `n` values; (status, values).
    pub fn get_f64(&self, vrs: &[u32], n: usize) -> (i32, Vec<f64>) {
        let mut out = vec![f64::NAN; n];
        // SAFETY: buffers of the announced sizes.
        let s =
            unsafe { (self.api.get_f64)(self.raw, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        (s, out)
    }
    /// `fmi3GetFloat64` that must succeed.
    pub fn f64s(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_f64(vrs, vrs.len());
        assert_eq!(s, OK, "fmi3GetFloat64({vrs:?})");
        v
    }
    /// `fmi3SetFloat64`.
    pub fn set_f64(&self, vrs: &[u32], values: &[f64]) -> i32 {
        // SAFETY: buffers of the announced sizes.
        unsafe {
            (self.api.set_f64)(
                self.raw,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    /// `fmi3SetFloat64` with raw pointers (to pass NULL).
    pub unsafe fn set_f64_raw(
        &self,
        vrs: *const u32,
        nvr: usize,
        values: *const f64,
        n: usize,
    ) -> i32 {
        // SAFETY: the caller chooses the pointers on purpose.
        unsafe { (self.api.set_f64)(self.raw, vrs, nvr, values, n) }
    }
    /// `fmi3GetFloat64` with raw pointers (to pass NULL).
    pub unsafe fn get_f64_raw(
        &self,
        vrs: *const u32,
        nvr: usize,
        values: *mut f64,
        n: usize,
    ) -> i32 {
        // SAFETY: the caller chooses the pointers on purpose.
        unsafe { (self.api.get_f64)(self.raw, vrs, nvr, values, n) }
    }
    /// `fmi3GetInt32` of `n` values.
    pub fn get_i32(&self, vrs: &[u32], n: usize) -> (i32, Vec<i32>) {
        let mut out = vec![0; n];
        // SAFETY: buffers of the announced sizes.
        let s =
            unsafe { (self.api.get_i32)(self.raw, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        (s, out)
    }
    /// `fmi3SetInt32`.
    pub fn set_i32(&self, vrs: &[u32], values: &[i32]) -> i32 {
        // SAFETY: buffers of the announced sizes.
        unsafe {
            (self.api.set_i32)(
                self.raw,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    /// `fmi3GetUInt64` of `n` values.
    pub fn get_u64(&self, vrs: &[u32], n: usize) -> (i32, Vec<u64>) {
        let mut out = vec![0; n];
        // SAFETY: buffers of the announced sizes.
        let s =
            unsafe { (self.api.get_u64)(self.raw, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        (s, out)
    }
    /// `fmi3SetBoolean`.
    pub fn set_bool(&self, vrs: &[u32], values: &[bool]) -> i32 {
        let bytes: Vec<u8> = values.iter().map(|&b| u8::from(b)).collect();
        // SAFETY: buffers of the announced sizes.
        unsafe {
            (self.api.set_bool)(
                self.raw,
                vrs.as_ptr(),
                vrs.len(),
                bytes.as_ptr(),
                bytes.len(),
            )
        }
    }
    /// `fmi3SetString`.
    pub fn set_str(&self, vrs: &[u32], values: &[&str]) -> i32 {
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(*s).unwrap_or_default())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: buffers of the announced sizes, strings alive for the call.
        unsafe { (self.api.set_str)(self.raw, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len()) }
    }
    /// `fmi3GetString` of `vrs.len()` scalars.
    pub fn get_str(&self, vrs: &[u32]) -> (i32, Vec<String>) {
        let mut ptrs = vec![std::ptr::null::<c_char>(); vrs.len()];
        // SAFETY: buffers of the announced sizes; the FMU keeps the strings alive.
        let s = unsafe {
            (self.api.get_str)(
                self.raw,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
                ptrs.len(),
            )
        };
        let out = ptrs
            .iter()
            // SAFETY: non-NULL pointers from the FMU are NUL-terminated.
            .map(|&p| {
                if p.is_null() {
                    String::new()
                } else {
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        (s, out)
    }
    /// `fmi3GetFMUState` into a new state.
    pub fn get_state(&self) -> FmuState {
        let mut s = std::ptr::null_mut();
        // SAFETY: valid out-pointer.
        assert_eq!(unsafe { (self.api.get_state)(self.raw, &mut s) }, OK);
        FmuState(s)
    }
    /// `fmi3SetFMUState`.
    pub fn set_state(&self, state: &FmuState) -> i32 {
        // SAFETY: a state from this library.
        unsafe { (self.api.set_state)(self.raw, state.0) }
    }
    /// `fmi3FreeFMUState`.
    pub fn free_state(&self, mut state: FmuState) -> i32 {
        // SAFETY: a state from this library.
        unsafe { (self.api.free_state)(self.raw, &mut state.0) }
    }
    /// `fmi3SerializedFMUStateSize` + `fmi3SerializeFMUState`.
    pub fn serialize(&self, state: &FmuState) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: valid pointers and sizes.
        unsafe {
            assert_eq!((self.api.state_size)(self.raw, state.0, &mut size), OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(
                (self.api.serialize)(self.raw, state.0, bytes.as_mut_ptr(), size),
                OK
            );
            bytes
        }
    }
    /// `fmi3DeserializeFMUState` into a new state; (status, state).
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, FmuState) {
        let mut s = std::ptr::null_mut();
        // SAFETY: valid buffer and out-pointer.
        let status =
            unsafe { (self.api.deserialize)(self.raw, bytes.as_ptr(), bytes.len(), &mut s) };
        (status, FmuState(s))
    }
}
