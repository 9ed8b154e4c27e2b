//! Round trip through the C ABI of the built libraries: set inputs + `fmi3DoStep` +
//! get outputs, as an importer pays it per communication step. Prints a table.
//!
//! Needs the release libraries: `cargo xtask bench-abi` builds them and runs this.
#![allow(clippy::type_complexity)]

use std::ffi::{c_char, c_void};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use libloading::{Library, Symbol};

type Inst = *mut c_void;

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
            *const c_void,
            *const c_void,
        ) -> Inst,
    >,
    enter_init: Symbol<'a, unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> i32>,
    exit_init: Symbol<'a, unsafe extern "C" fn(Inst) -> i32>,
    set_i32: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *const i32, usize) -> i32>,
    get: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *mut f64, usize) -> i32>,
    set: Symbol<'a, unsafe extern "C" fn(Inst, *const u32, usize, *const f64, usize) -> i32>,
    step: Symbol<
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
    free: Symbol<'a, unsafe extern "C" fn(Inst)>,
}

impl<'a> Api<'a> {
    fn new(lib: &'a Library) -> Self {
        unsafe {
            Api {
                instantiate: lib.get(b"fmi3InstantiateCoSimulation").unwrap(),
                enter_init: lib.get(b"fmi3EnterInitializationMode").unwrap(),
                exit_init: lib.get(b"fmi3ExitInitializationMode").unwrap(),
                set_i32: lib.get(b"fmi3SetInt32").unwrap(),
                get: lib.get(b"fmi3GetFloat64").unwrap(),
                set: lib.get(b"fmi3SetFloat64").unwrap(),
                step: lib.get(b"fmi3DoStep").unwrap(),
                free: lib.get(b"fmi3FreeInstance").unwrap(),
            }
        }
    }

    fn instance(&self, token: &str, ints: &[(u32, i32)]) -> Inst {
        let token = std::ffi::CString::new(token).unwrap();
        let i = unsafe {
            (self.instantiate)(
                c"bench".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        assert!(!i.is_null());
        for &(vr, v) in ints {
            assert_eq!(unsafe { (self.set_i32)(i, &vr, 1, &v, 1) }, 0);
        }
        unsafe {
            assert_eq!((self.enter_init)(i, false, 0.0, 0.0, false, 0.0), 0);
            assert_eq!((self.exit_init)(i), 0);
        }
        i
    }
}

/// Median over `reps` repetitions of the mean time per call of `f` over `n` calls [µs].
fn time_us(reps: usize, n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut samples: Vec<f64> = (0..reps)
        .map(|r| {
            let t = Instant::now();
            for k in 0..n {
                f(r * n + k);
            }
            t.elapsed().as_secs_f64() * 1e6 / n as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[reps / 2]
}

fn release_dir() -> PathBuf {
    // target/release/deps/<bench> → target/release
    std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf()
}

fn main() {
    let dir = release_dir();
    let qc = unsafe { Library::new(dir.join("libfmu_quartercar.so")) }
        .expect("libfmu_quartercar.so missing: run `cargo xtask bench-abi`");
    let echo = unsafe { Library::new(dir.join("examples/libfield_echo.so")) }
        .expect("examples/libfield_echo.so missing: run `cargo xtask bench-abi`");
    let qapi = Api::new(&qc);
    let eapi = Api::new(&echo);
    use fmu_quartercar::Vr;
    let token = <fmu_quartercar::QuarterCarFmu as fmi_export::FmuModel>::INFO.instantiation_token;
    let h = 1e-3;
    let outs: Vec<u32> = [
        Vr::Z1,
        Vr::Z2,
        Vr::Z1Dot,
        Vr::Z2Dot,
        Vr::Z2Ddot,
        Vr::F,
        Vr::HubZ,
        Vr::HubVz,
    ]
    .iter()
    .map(|&v| v as u32)
    .collect();
    let mut buf = vec![0.0; outs.len()];
    let mut rows = Vec::new();

    // Quarter car, external tire: set hub force, step, get 8 outputs.
    let i = qapi.instance(token, &[(Vr::TireMode as u32, 1)]);
    let fz = Vr::HubForceZ as u32;
    let t_ext = time_us(7, 100_000, |k| unsafe {
        let f = 3781.8 + 10.0 * ((k % 100) as f64);
        (qapi.set)(i, &fz, 1, &f, 1);
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        (qapi.step)(i, k as f64 * h, h, true, &mut a, &mut b, &mut c, &mut l);
        (qapi.get)(i, outs.as_ptr(), outs.len(), buf.as_mut_ptr(), buf.len());
        black_box(&buf);
    });
    unsafe { (qapi.free)(i) };
    rows.push((
        "quarter car, external tire, class-B road output: set 1 + doStep + get 8",
        t_ext,
        2.0,
    ));

    // The same on a flat road: the interface and the exact step alone.
    let i = qapi.instance(
        token,
        &[(Vr::TireMode as u32, 1), (Vr::RoadClass as u32, 0)],
    );
    let t_flat = time_us(7, 100_000, |k| unsafe {
        let f = 3781.8 + 10.0 * ((k % 100) as f64);
        (qapi.set)(i, &fz, 1, &f, 1);
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        (qapi.step)(i, k as f64 * h, h, true, &mut a, &mut b, &mut c, &mut l);
        (qapi.get)(i, outs.as_ptr(), outs.len(), buf.as_mut_ptr(), buf.len());
        black_box(&buf);
    });
    unsafe { (qapi.free)(i) };
    rows.push((
        "quarter car, external tire, flat road: set 1 + doStep + get 8",
        t_flat,
        2.0,
    ));

    // Quarter car, internal tire on the class-B road (1000 harmonics, 1 cm samples).
    let i = qapi.instance(token, &[]);
    let t_int = time_us(7, 100_000, |k| unsafe {
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        (qapi.step)(i, k as f64 * h, h, true, &mut a, &mut b, &mut c, &mut l);
        (qapi.get)(i, outs.as_ptr(), outs.len(), buf.as_mut_ptr(), buf.len());
        black_box(&buf);
    });
    unsafe { (qapi.free)(i) };
    rows.push(("quarter car, ISO road: doStep + get 8", t_int, f64::NAN));

    // 3000-value field: set u[3000] + get y[3000] (no step), then with the step.
    let e = eapi.instance("{field-echo-test-fmu-1}", &[]);
    let (u_vr, y_vr) = (3u32, 4u32);
    let u: Vec<f64> = (0..3000).map(|k| k as f64).collect();
    let mut y = vec![0.0; 3000];
    let t_field = time_us(7, 20_000, |_| unsafe {
        (eapi.set)(e, &u_vr, 1, u.as_ptr(), 3000);
        (eapi.get)(e, &y_vr, 1, y.as_mut_ptr(), 3000);
        black_box(&y);
    });
    rows.push(("3000-value field: set + get", t_field, 20.0));
    let t_field_step = time_us(7, 20_000, |k| unsafe {
        (eapi.set)(e, &u_vr, 1, u.as_ptr(), 3000);
        let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
        (eapi.step)(e, k as f64 * h, h, true, &mut a, &mut b, &mut c, &mut l);
        (eapi.get)(e, &y_vr, 1, y.as_mut_ptr(), 3000);
        black_box(&y);
    });
    unsafe { (eapi.free)(e) };
    rows.push((
        "3000-value field: set + doStep + get",
        t_field_step,
        f64::NAN,
    ));

    println!(
        "| round trip through the C ABI (FMI 3) | µs per call | target µs | ratio to target |"
    );
    println!("|---|---|---|---|");
    for (name, t, target) in &rows {
        if target.is_nan() {
            println!("| {name} | {t:.3} | – | – |");
        } else {
            println!("| {name} | {t:.3} | {target} | {:.3} |", t / target);
        }
    }
    println!();
    println!(
        "fmpy's ~700 µs per step for a 2000-value field (issue 2) vs our 3000-value set+step+get: {:.0}× faster",
        700.0 / t_field_step
    );
}
