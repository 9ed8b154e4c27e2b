//! The master running scenes of `tf_mass` FMUs built with the project's own export layer
//! (FMI 3.0 and 2.0), against the master's C fixture FMU and with injected failures.

use std::ffi::{CStr, c_char, c_int};
use std::path::{Path, PathBuf};

use master::archive::TempDir;
use master::coupling::{Master, Stats, VecObserver};
use master::fixture::{self, SceneOpts};
use master::md::FmiVersion;
use master::ssp::{Overrides, Scene};

/// `cargo test` builds the cdylibs next to the test binary (target/<profile>/deps).
fn cdylib_named(lib: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("deps folder");
    let so = deps.join(format!("lib{lib}.so"));
    assert!(so.is_file(), "{} not built", so.display());
    so
}

fn cdylib() -> PathBuf {
    cdylib_named("tf_mass")
}

fn document(so: &Path, version: c_int) -> String {
    // SAFETY: our own freshly built FMU library; `fmi_export_document` returns a static
    // NUL-terminated string (see fmi_export::export_fmu!).
    unsafe {
        let lib = libloading::Library::new(so).expect("load cdylib");
        let f: libloading::Symbol<unsafe extern "C" fn(c_int, c_int) -> *const c_char> =
            lib.get("fmi_export_document").expect("fmi_export_document");
        let p = f(version, 0);
        assert!(!p.is_null());
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// Packages tf_mass as `dir/tf_mass<suffix>.fmu`.
fn package(dir: &Path, version: FmiVersion) -> String {
    let so = cdylib();
    let (v, plat, name) = match version {
        FmiVersion::V3 => (3, "x86_64-linux", "tf_mass.fmu"),
        FmiVersion::V2 => (2, "linux64", "tf_mass_fmi2.fmu"),
    };
    let md = document(&so, v);
    fixture::write_zip(
        &dir.join(name),
        &[
            ("modelDescription.xml".into(), md.into_bytes()),
            (
                format!("binaries/{plat}/tf_mass.so"),
                std::fs::read(&so).unwrap(),
            ),
        ],
    )
    .unwrap();
    name.to_string()
}

fn scene(fmu: &str, dir: &Path, field: bool, extra_ssv: &str) {
    let o = SceneOpts {
        fmus: (fmu.into(), fmu.into()),
        field,
        settings: "step=\"0.01\" extrapolation=\"0\" refreshOutputs=\"false\"".into(),
        mass1_ssv: Some("mass1.ssv".into()),
        transform: None,
        stop: 1.0,
        declare_connectors: true,
    };
    std::fs::write(dir.join("SystemStructure.ssd"), fixture::oscillator_ssd(&o)).unwrap();
    std::fs::write(dir.join("mass1.ssv"), fixture::mass1_ssv(extra_ssv)).unwrap();
}

fn run(dir: &Path) -> master::Result<(VecObserver, Stats, Vec<String>)> {
    let mut s = Scene::load(dir)?;
    let (sys, set) = s.build(&Overrides::default())?;
    let names = sys.signals.iter().map(|s| s.name.clone()).collect();
    let mut m = Master::new(sys, set)?;
    let mut obs = VecObserver::default();
    let st = m.run(&mut obs)?;
    Ok((obs, st, names))
}

fn series(obs: &VecObserver, names: &[String], n: &str) -> Vec<f64> {
    let i = names.iter().position(|x| x == n).unwrap();
    obs.v.iter().map(|v| v[i][0]).collect()
}

#[test]
fn fmi_export_fmus_match_the_c_fixture_in_both_versions() {
    // reference: the C fixture (FMI 2, inputs held), same scene
    let r = TempDir::new("ref").unwrap();
    fixture::write_fmu(r.path(), FmiVersion::V2, "mass", false, true, None).unwrap();
    scene("mass.fmu", r.path(), false, "");
    let (ro, _, rn) = run(r.path()).unwrap();
    let want = series(&ro, &rn, "mass1.x");
    for (version, field) in [
        (FmiVersion::V3, false),
        (FmiVersion::V2, false),
        (FmiVersion::V3, true),
        (FmiVersion::V2, true),
    ] {
        let d = TempDir::new("tf").unwrap();
        let f = package(d.path(), version);
        scene(&f, d.path(), field, "");
        let (o, st, n) = run(d.path()).unwrap();
        assert_eq!(st.steps, 100);
        let got = series(&o, &n, "mass1.x");
        let dmax = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!("tf_mass {version:?} field={field}: max |x1 - C fixture| = {dmax:.2e}");
        assert!(dmax < 1e-12, "{version:?} field={field}: {dmax}");
        // Integer outputs are recorded (as numbers): doStep count 0, 1, ..., 100
        let steps = series(&o, &n, "mass1.steps");
        assert!(
            steps.iter().enumerate().all(|(k, &s)| s == k as f64) && steps.len() == 101,
            "{version:?}: {steps:?}"
        );
    }
}

#[test]
fn fmi_export_discard_is_retried_and_error_ends_the_run() {
    for version in [FmiVersion::V3, FmiVersion::V2] {
        let d = TempDir::new("tfd").unwrap();
        let f = package(d.path(), version);
        scene(
            &f,
            d.path(),
            false,
            "    <ssv:Parameter name=\"discard_h\"><ssv:Real value=\"0.004\"/></ssv:Parameter>\n",
        );
        let (_, st, _) = run(d.path()).unwrap();
        assert!(
            st.discarded > 0 && st.h_max_used <= 0.004 && (st.t_end - 1.0).abs() < 1e-12,
            "{st:?}"
        );

        scene(
            &f,
            d.path(),
            false,
            "    <ssv:Parameter name=\"fail_time\"><ssv:Real value=\"0.3\"/></ssv:Parameter>\n",
        );
        let e = run(d.path()).expect_err("must fail").to_string();
        assert!(
            e.contains("instance 'mass1'") && e.contains("DoStep returned Error"),
            "{e}"
        );
    }
}

#[test]
fn fmi3_structural_parameter_sizes_a_recorded_array() {
    // the project's quarter-car FMU: n_road_ahead (structural) sizes the road_ahead output
    let so = cdylib_named("fmu_quartercar");
    let d = TempDir::new("qc").unwrap();
    fixture::write_zip(
        &d.path().join("qc.fmu"),
        &[
            ("modelDescription.xml".into(), document(&so, 3).into_bytes()),
            (
                "binaries/x86_64-linux/fmu_quartercar.so".into(),
                std::fs::read(&so).unwrap(),
            ),
        ],
    )
    .unwrap();
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="qc"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="car" type="application/x-fmu-sharedlibrary" source="qc.fmu">
      <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="n_road_ahead"><ssv:Integer value="101"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    </ssd:Component>
  </ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.05"/>
  <ssd:Annotations><ssc:Annotation type="org.tirepave.master"><Settings step="1e-3" record="car.z1 car.road_ahead"/></ssc:Annotation></ssd:Annotations>
</ssd:SystemStructureDescription>"#;
    std::fs::write(d.path().join("SystemStructure.ssd"), ssd).unwrap();
    let (o, st, n) = run(d.path()).unwrap();
    assert_eq!(st.steps, 50);
    let i = n.iter().position(|x| x == "car.road_ahead").unwrap();
    assert!(
        o.v.iter()
            .all(|v| v[i].len() == 101 && v[i].iter().all(|x| x.is_finite()))
    );
}
