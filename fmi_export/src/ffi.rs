//! Pieces shared by the FMI 3 and FMI 2 entry points: the instance handle, the guard
//! every entry point goes through, and checked pointer conversions.
//!
//! This module and its two callers are the only unsafe code of the export layer.

use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::instance::{CallResult, Failure, Instance, Status};
use crate::model::FmuModel;

const HANDLE_MAGIC: u64 = 0x7469_7265_7061_7665; // "tirepave"

/// What the importer's `fmi3Instance` / `fmi2Component` points at.
#[repr(C)]
pub struct Handle<M: FmuModel> {
    magic: u64,
    pub(crate) inst: Instance<M>,
}

impl<M: FmuModel> std::fmt::Debug for Handle<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.inst.fmt(f)
    }
}

impl<M: FmuModel> Handle<M> {
    /// Boxes an instance and hands out the raw pointer.
    pub(crate) fn into_raw(inst: Instance<M>) -> *mut c_void {
        Box::into_raw(Box::new(Handle {
            magic: HANDLE_MAGIC,
            inst,
        }))
        .cast()
    }

    /// Frees an instance. NULL and foreign pointers are ignored.
    ///
    /// # Safety
    /// `ptr` must be NULL or a pointer returned by [`Handle::into_raw`] not yet freed.
    pub(crate) unsafe fn free(ptr: *mut c_void) {
        if ptr.is_null() {
            return;
        }
        let handle = ptr.cast::<Handle<M>>();
        // SAFETY: the caller guarantees `ptr` came from `into_raw`; the magic check
        // catches the commonest misuse (a pointer of another FMU) before the drop.
        unsafe {
            if (*handle).magic != HANDLE_MAGIC {
                return;
            }
            (*handle).magic = 0;
            let boxed = Box::from_raw(handle);
            let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
        }
    }
}

/// Message of a caught panic.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_owned()
    }
}

/// Runs `f` on the instance behind `ptr`: NULL and poisoned instances are refused,
/// failures are logged and applied to the state machine, panics are caught, logged,
/// and poison the instance. Never unwinds.
///
/// # Safety
/// `ptr` must be NULL or a live pointer returned by an instantiate function of model `M`.
pub(crate) unsafe fn guard<M: FmuModel>(
    ptr: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> Status {
    if ptr.is_null() {
        eprintln!(
            "{}: {call}: the instance argument is NULL",
            M::INFO.model_identifier
        );
        return Status::Error;
    }
    // SAFETY: non-NULL, and by the caller's contract a live Handle<M>.
    let handle = unsafe { &mut *ptr.cast::<Handle<M>>() };
    if handle.magic != HANDLE_MAGIC {
        eprintln!(
            "{}: {call}: the instance argument is not a live instance of this FMU",
            M::INFO.model_identifier
        );
        return Status::Error;
    }
    let inst = &mut handle.inst;
    if inst.poisoned {
        inst.log(
            Status::Error,
            &format!("{call}: the instance is unusable after an internal error; free it and instantiate anew"),
        );
        return Status::Error;
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(())) => Status::Ok,
        Ok(Err(failure)) => {
            inst.log(failure.status(), &format!("{call}: {failure}"));
            inst.on_failure(&failure);
            failure.status()
        }
        Err(payload) => {
            inst.poisoned = true;
            inst.log(
                Status::Error,
                &format!(
                    "{call}: internal error (panic: {}); the instance is poisoned",
                    panic_message(&*payload)
                ),
            );
            Status::Error
        }
    }
}

/// Every `fmi*Get{Type}`: checked slices from the C arrays, then the typed copy `get`.
///
/// # Safety
/// `instance` as for [`guard`]; non-NULL arrays must hold the announced elements.
pub unsafe fn get_values<M: FmuModel, T>(
    instance: *mut c_void,
    call: &str,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut T,
    n_values: usize,
    get: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> CallResult,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(instance, call, |inst| {
            get(
                inst,
                slice(vrs, n_vrs, "valueReferences")?,
                slice_mut(values, n_values, "values")?,
            )
        })
    }
}

/// Every `fmi*Set{Type}`: checked slices from the C arrays, then the typed copy `set`.
///
/// # Safety
/// As for [`get_values`].
pub unsafe fn set_values<M: FmuModel, T>(
    instance: *mut c_void,
    call: &str,
    vrs: *const u32,
    n_vrs: usize,
    values: *const T,
    n_values: usize,
    set: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> CallResult,
) -> Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(instance, call, |inst| {
            set(
                inst,
                slice(vrs, n_vrs, "valueReferences")?,
                slice(values, n_values, "values")?,
            )
        })
    }
}

/// FMI 3 UInt64 values as the store's i64, refusing values above i64::MAX.
pub fn u64_to_i64(values: &[u64]) -> CallResult<Vec<i64>> {
    values
        .iter()
        .map(|&x| i64::try_from(x).map_err(|_| Failure::Error(format!("value {x} is too large"))))
        .collect()
}

/// UTF-8 strings from an array of C strings, refusing NULL and invalid UTF-8.
///
/// # Safety
/// Every non-NULL pointer must point to a NUL-terminated string.
pub unsafe fn c_strings<'a>(ptrs: &[*const c_char]) -> CallResult<Vec<&'a str>> {
    ptrs.iter()
        .enumerate()
        // SAFETY: forwarded contract.
        .map(|(k, &p)| {
            unsafe { c_str(p) }
                .ok_or_else(|| Failure::Error(format!("string value {k} is NULL or not UTF-8")))
        })
        .collect()
}

/// A slice from a C array, refusing NULL when elements are expected.
///
/// # Safety
/// If non-NULL, `ptr` must point to `n` valid elements for the call's duration.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> CallResult<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::Error(format!(
            "argument '{what}' is NULL but {n} elements were announced"
        )));
    }
    if !ptr.is_aligned() {
        return Err(Failure::Error(format!("argument '{what}' is not aligned")));
    }
    // SAFETY: non-NULL, aligned, and the caller guarantees n valid elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// A mutable slice from a C array, refusing NULL when elements are expected.
///
/// # Safety
/// If non-NULL, `ptr` must point to `n` writable elements for the call's duration.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &str,
) -> CallResult<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(Failure::Error(format!(
            "argument '{what}' is NULL but {n} elements were announced"
        )));
    }
    if !ptr.is_aligned() {
        return Err(Failure::Error(format!("argument '{what}' is not aligned")));
    }
    // SAFETY: non-NULL, aligned, and the caller guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// Writes through an out-pointer, refusing NULL.
///
/// # Safety
/// If non-NULL, `ptr` must be valid for a write of `T`.
pub(crate) unsafe fn write_out<T>(ptr: *mut T, value: T, what: &str) -> CallResult {
    if ptr.is_null() {
        return Err(Failure::Error(format!("out-argument '{what}' is NULL")));
    }
    // SAFETY: non-NULL and valid by the caller's contract.
    unsafe { ptr.write(value) };
    Ok(())
}

/// A UTF-8 string from a C string (None for NULL).
///
/// # Safety
/// If non-NULL, `ptr` must point to a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(ptr: *const c_char) -> Option<&'a str> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(ptr) }.to_str().ok()
}

/// Turns a message into a C string (interior NULs replaced).
pub(crate) fn to_c_string(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', "?")).unwrap_or_default()
}

/// The generated documents a cdylib exposes to the packager: version 3 or 2, kind
/// 0 = modelDescription.xml, 1 = Markdown variable table, 2 = HTML page. The string is
/// leaked on purpose (a packaging call, a few kB, once per process).
pub fn document<M: FmuModel>(version: i32, kind: i32) -> *const c_char {
    let text = match (version, kind) {
        (3, 0) => crate::description::fmi3_model_description(&M::INFO, M::VARIABLES),
        (2, 0) => crate::description::fmi2_model_description(&M::INFO, M::VARIABLES),
        (_, 1) => crate::description::markdown_table(&M::INFO, M::VARIABLES),
        (_, 2) => crate::description::html_page(&M::INFO, M::VARIABLES),
        _ => return std::ptr::null(),
    };
    Box::leak(to_c_string(&text).into_boxed_c_str()).as_ptr()
}
