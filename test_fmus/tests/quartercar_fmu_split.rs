//! The quarter-car FMU (fmu_quartercar, external-force mode) coupled by the master to an
//! in-process point-contact tire spring, against the monolithic exact solution of the
//! quartercar kernel: error vs macro step, FMI 3.0 and FMI 2.0.

use std::ffi::{CStr, c_char, c_int};
use std::path::{Path, PathBuf};

use master::archive::TempDir;
use master::coupling::{Algorithm, Connection, Master, Settings, Signal, System, VecObserver};
use master::fixture;
use master::fmu::{Fmu, ParamValue, set_parameter};
use master::md::FmiVersion;
use master::unit::TireSpring;
use quartercar::{Params, QuarterCar, RoadSpec, TireMode};

const Q0: f64 = 0.01; // road raised by 1 cm at t = 0

fn package(dir: &Path, version: FmiVersion) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().join("libfmu_quartercar.so");
    assert!(so.is_file(), "{} not built", so.display());
    let (v, plat) = match version {
        FmiVersion::V3 => (3, "x86_64-linux"),
        FmiVersion::V2 => (2, "linux64"),
    };
    // SAFETY: the project's own FMU library; fmi_export_document returns a static C string.
    let md = unsafe {
        let lib = libloading::Library::new(&so).unwrap();
        let f: libloading::Symbol<unsafe extern "C" fn(c_int, c_int) -> *const c_char> =
            lib.get("fmi_export_document").unwrap();
        CStr::from_ptr(f(v, 0)).to_string_lossy().into_owned()
    };
    let path = dir.join(format!("qc{v}.fmu"));
    fixture::write_zip(
        &path,
        &[
            ("modelDescription.xml".into(), md.into_bytes()),
            (
                format!("binaries/{plat}/fmu_quartercar.so"),
                std::fs::read(&so).unwrap(),
            ),
        ],
    )
    .unwrap();
    path
}

fn run(fmu: &Fmu, h: f64, p: usize) -> VecObserver {
    let mut car = fmu.unit("car", false).unwrap();
    for (name, val) in [
        ("tire_mode", ParamValue::Integer(1)),
        ("road_class", ParamValue::Integer(0)),
    ] {
        set_parameter(&mut car.inst, fmu.md.variable(name).unwrap(), &val).unwrap();
    }
    let vr = |n: &str| fmu.md.variable(n).unwrap().vr;
    let sig = |name: &str, unit, r| Signal {
        name: name.into(),
        unit,
        refs: vec![r],
        len: 1,
        unit_name: String::new(),
        integer: false,
    };
    let sys = System {
        units: vec![
            Box::new(car),
            Box::new({
                let p = Params::default();
                TireSpring {
                    static_load: p.static_load(),
                    kt: p.kt,
                    ct: p.ct,
                    road: Q0,
                    z: [0.0; 2],
                }
            }),
        ],
        signals: vec![
            sig("z1", 0, vr("z1")),
            sig("z1_dot", 0, vr("z1_dot")),
            sig("z2", 0, vr("z2")),
            sig("Fz", 1, 3),
        ],
        connections: vec![
            Connection {
                signal: 3,
                unit: 0,
                refs: vec![vr("hub_force_z")],
                factor: 1.0,
                offset: 0.0,
            },
            Connection {
                signal: 0,
                unit: 1,
                refs: vec![1],
                factor: 1.0,
                offset: 0.0,
            },
            Connection {
                signal: 1,
                unit: 1,
                refs: vec![2],
                factor: 1.0,
                offset: 0.0,
            },
        ],
    };
    let set = Settings {
        stop: 1.0,
        step: h,
        extrapolation: p,
        algorithm: Algorithm::Jacobi,
        ..Default::default()
    };
    let mut m = Master::new(sys, set).unwrap();
    let mut obs = VecObserver::default();
    m.run(&mut obs).unwrap();
    obs
}

/// Relative max error of z1, z2 vs the exact monolithic response to the road step.
fn error(obs: &VecObserver) -> f64 {
    // in coordinates relative to the raised road: z' = z - Q0, starting at (-Q0, 0, -Q0, 0)
    let mut qc = QuarterCar::new(
        Params::default(),
        TireMode::Internal,
        20.0,
        0.0,
        RoadSpec::Flat,
    )
    .unwrap();
    qc.set_state([-Q0, 0.0, -Q0, 0.0]);
    let mut t = 0.0;
    let mut e: f64 = 0.0;
    for (ti, v) in obs.t.iter().zip(&obs.v) {
        if *ti > t {
            qc.step(ti - t);
            t = *ti;
        }
        let s = qc.state();
        e = e
            .max((v[0][0] - (s[0] + Q0)).abs())
            .max((v[2][0] - (s[2] + Q0)).abs());
    }
    e / Q0
}

#[test]
fn quarter_car_fmu_split_at_the_tire_converges_to_the_monolithic_solution() {
    let d = TempDir::new("qcsplit").unwrap();
    for version in [FmiVersion::V3, FmiVersion::V2] {
        let fmu = Fmu::load(&package(d.path(), version)).unwrap();
        eprintln!("fmu_quartercar {version:?} (external force) + tire spring: relative max error");
        eprintln!(
            "{:>8} {:>11} {:>11} {:>11}",
            "h [ms]", "order 0", "order 1", "order 2"
        );
        let hs = [2e-3, 1e-3, 5e-4];
        let table: Vec<[f64; 3]> = hs
            .iter()
            .map(|&h| [0, 1, 2].map(|p| error(&run(&fmu, h, p))))
            .collect();
        for (h, r) in hs.iter().zip(&table) {
            eprintln!(
                "{:>8.2} {:>11.3e} {:>11.3e} {:>11.3e}",
                h * 1e3,
                r[0],
                r[1],
                r[2]
            );
        }
        let o0 = (table[1][0] / table[2][0]).log2();
        let o1 = (table[1][1] / table[2][1]).log2();
        eprintln!("observed orders: {o0:.2}, {o1:.2}");
        assert!(
            (o0 - 1.0).abs() < 0.25 && (o1 - 2.0).abs() < 0.25,
            "{o0} {o1}"
        );
        assert!(table.iter().all(|r| r[2] < r[1] && r[1] < r[0]));
    }
}
