//! Bad input the master must survive: one clear error, no panic, valid partial results.

use std::path::Path;
use std::process::Command;

use master::archive::TempDir;
use master::coupling::Master;
use master::fixture::{self, SceneOpts};
use master::fmu::Fmu;
use master::md::FmiVersion;
use master::results::ResultWriter;
use master::ssp::{Overrides, Scene};

fn err_of<T: std::fmt::Debug>(r: master::Result<T>) -> String {
    r.expect_err("expected an error").to_string()
}

fn opts(fmu: &str) -> SceneOpts {
    SceneOpts {
        fmus: (fmu.into(), fmu.into()),
        field: false,
        settings: "step=\"0.01\"".into(),
        mass1_ssv: Some("mass1.ssv".into()),
        transform: None,
        stop: 1.0,
        declare_connectors: false,
    }
}

/// A scene folder with the FMI 2 fixture; `edit` rewrites the SSD text, `ssv_extra`
/// adds parameter lines to mass1.ssv.
fn scene(edit: impl Fn(String) -> String, ssv_extra: &str) -> TempDir {
    let d = TempDir::new("bad").unwrap();
    fixture::write_fmu(d.path(), FmiVersion::V2, "mass", true, true, None).unwrap();
    let ssd = edit(fixture::oscillator_ssd(&opts("mass.fmu")));
    std::fs::write(d.path().join("SystemStructure.ssd"), ssd).unwrap();
    std::fs::write(d.path().join("mass1.ssv"), fixture::mass1_ssv(ssv_extra)).unwrap();
    d
}

fn check_err(edit: impl Fn(String) -> String, ssv_extra: &str) -> String {
    let d = scene(edit, ssv_extra);
    let mut s = Scene::load(d.path()).unwrap();
    err_of(s.check())
}

#[test]
fn corrupt_zip() {
    let d = TempDir::new("corrupt").unwrap();
    let p = d.path().join("broken.fmu");
    std::fs::write(&p, b"PK\x03\x04 this is not really a zip file").unwrap();
    let e = err_of(Fmu::load(&p));
    assert!(
        e.contains("broken.fmu") && e.contains("not a valid zip archive"),
        "{e}"
    );
}

#[test]
fn zip_slip_and_links_rejected() {
    let d = TempDir::new("slip").unwrap();
    let outside = d.path().join("evil.txt");
    for (name, reason) in [
        ("../evil.txt", "'..' path component"),
        ("binaries/../../evil.txt", "'..' path component"),
        ("/tmp/evil_master_test.txt", "absolute path"),
    ] {
        let p = d.path().join("sub").join("slip.fmu");
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        fixture::write_zip(
            &p,
            &[
                ("modelDescription.xml".into(), b"<x/>".to_vec()),
                (name.into(), b"owned".to_vec()),
            ],
        )
        .unwrap();
        let e = err_of(Fmu::load(&p));
        assert!(
            e.contains("unsafe archive entry") && e.contains(reason),
            "{e}"
        );
        assert!(!outside.exists() && !Path::new("/tmp/evil_master_test.txt").exists());
    }
    // a symbolic link entry
    let p = d.path().join("link.fmu");
    {
        let f = std::fs::File::create(&p).unwrap();
        let mut z = zip::ZipWriter::new(f);
        z.add_symlink(
            "resources/passwd",
            "/etc/passwd",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        z.finish().unwrap();
    }
    let e = err_of(Fmu::load(&p));
    assert!(e.contains("symbolic link"), "{e}");
}

#[test]
fn model_description_missing_and_duplicate_value_references() {
    let d = TempDir::new("md").unwrap();
    let md = fixture::model_description(FmiVersion::V3, "m", false);
    let missing = md.replacen(" valueReference=\"6\"", "", 1);
    let p = fixture::write_fmu(d.path(), FmiVersion::V3, "m", false, true, Some(missing)).unwrap();
    let e = err_of(Fmu::load(&p));
    assert!(
        e.contains("modelDescription.xml:")
            && e.contains("name=\"F_in\"")
            && e.contains("missing attribute 'valueReference'"),
        "{e}"
    );
    let dup = md.replacen("valueReference=\"7\"", "valueReference=\"6\"", 1);
    let p = fixture::write_fmu(d.path(), FmiVersion::V3, "m", false, true, Some(dup)).unwrap();
    let e = err_of(Fmu::load(&p));
    assert!(
        e.contains("duplicate valueReference 6") && e.contains("'F_in'"),
        "{e}"
    );
}

#[test]
fn binary_missing_a_function() {
    let d = TempDir::new("nostep").unwrap();
    for (v, sym) in [
        (FmiVersion::V2, "fmi2DoStep"),
        (FmiVersion::V3, "fmi3DoStep"),
    ] {
        let p = fixture::write_fmu(d.path(), v, "m", false, false, None).unwrap();
        let e = err_of(Fmu::load(&p));
        assert!(
            e.contains(&format!("does not export required function '{sym}'")),
            "{e}"
        );
    }
}

#[test]
fn fmu_error_mid_run_keeps_results_up_to_the_failure() {
    let d = scene(
        |s| s,
        "    <ssv:Parameter name=\"fail_time\"><ssv:Real value=\"0.5\"/></ssv:Parameter>\n",
    );
    let mut s = Scene::load(d.path()).unwrap();
    let (sys, set) = s.build(&Overrides::default()).unwrap();
    let out = d.path().join("out");
    let mut w = ResultWriter::create(&out, &sys.signals).unwrap();
    let mut m = Master::new(sys, set).unwrap();
    let e = err_of(m.run(&mut w));
    drop(w);
    assert!(
        e.contains("instance 'mass1'")
            && e.contains("fmi2DoStep returned Error")
            && e.contains("injected failure"),
        "{e}"
    );
    // the FMI 2 variadic logger shim formatted "%s (t=%g)"
    assert!(e.contains("fail_time reached (t=0.5)"), "{e}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let ncol = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == ncol));
    let t_last: f64 = lines
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((t_last - 0.5).abs() < 1e-9, "last written time {t_last}");
}

#[test]
fn fmu_discard_is_retried_with_smaller_steps() {
    let d = scene(
        |s| s,
        "    <ssv:Parameter name=\"discard_h\"><ssv:Real value=\"0.006\"/></ssv:Parameter>\n",
    );
    let mut s = Scene::load(d.path()).unwrap();
    let (sys, set) = s.build(&Overrides::default()).unwrap();
    let mut m = Master::new(sys, set).unwrap();
    let mut obs = master::coupling::VecObserver::default();
    let st = m.run(&mut obs).unwrap();
    // discarded, retried at half size, and the reduced step is held for a while
    assert!(
        st.discarded >= 5 && st.discarded < 40,
        "discarded {}",
        st.discarded
    );
    assert!((st.t_end - 1.0).abs() < 1e-12);
    assert!(st.h_max_used <= 0.006 + 1e-15);
    // every 0.01 grid point is still hit
    for k in 1..=100 {
        let t = k as f64 * 0.01;
        assert!(
            obs.t.iter().any(|&x| (x - t).abs() < 1e-9),
            "grid point {t} missing"
        );
    }
}

#[test]
fn scene_errors_name_file_line_element() {
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|s: String| s.replace("startElement=\"mass2\"", "startElement=\"massX\"")),
            "unknown component 'massX'",
        ),
        (
            Box::new(|s: String| s.replace("startConnector=\"Fc\"", "startConnector=\"Fq\"")),
            "has no connector 'Fq'",
        ),
        (
            Box::new(|s: String| {
                s.replacen(
                    "source=\"mass.fmu\">",
                    "source=\"mass.fmu\">\n        <ssd:Connectors><ssd:Connector name=\"x\" kind=\"output\"><ssc:Integer/></ssd:Connector></ssd:Connectors>",
                    1,
                )
            }),
            "type mismatch",
        ),
        (
            Box::new(|s: String| s.replace("startConnector=\"Fc\"", "startConnector=\"field\"")),
            "dimension mismatch",
        ),
        (
            Box::new(|s: String| s.replace("endConnector=\"F_in\"", "endConnector=\"x\"")),
            "output connected to an output",
        ),
        (
            Box::new(|s: String| {
                s.replace(
                    "<ssd:Connections>",
                    "<ssd:Connections>\n      <ssd:Connection startElement=\"mass2\" startConnector=\"Fc\" endElement=\"mass1\" endConnector=\"F_in\"/>",
                )
            }),
            "has two sources",
        ),
        (
            Box::new(|s: String| s.replace("startConnector=\"Fc\"", "startConnector=\"v\"")),
            "unit mismatch: 'm/s' cannot be converted to 'N'",
        ),
    ];
    for (edit, want) in cases {
        let e = check_err(edit, "");
        assert!(
            e.contains("SystemStructure.ssd:") && e.contains(want),
            "expected '{want}' in: {e}"
        );
        assert!(
            e.contains("<Connection") || e.contains("<Connector"),
            "element named: {e}"
        );
    }
    let e = check_err(
        |s| s,
        "    <ssv:Parameter name=\"stiffness\"><ssv:Real value=\"1\"/></ssv:Parameter>\n",
    );
    assert!(
        e.contains("mass1.ssv:")
            && e.contains("Parameter name=\"stiffness\"")
            && e.contains("has no variable 'stiffness'"),
        "{e}"
    );
}

#[test]
fn unconnected_inputs_warn() {
    let d = scene(|s| s, "");
    let mut s = Scene::load(d.path()).unwrap();
    s.check().unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("'mass1.x_in' is not connected")),
        "{:?}",
        s.warnings
    );
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("'mass2.f_in' is not connected")),
        "{:?}",
        s.warnings
    );
    // an input the scene gives a value is deliberately unconnected: no warning for it
    let d = scene(
        |s| s,
        "    <ssv:Parameter name=\"x_in\"><ssv:Real value=\"0\"/></ssv:Parameter>\n",
    );
    let mut s = Scene::load(d.path()).unwrap();
    s.check().unwrap();
    assert!(
        !s.warnings.iter().any(|w| w.contains("'mass1.x_in'"))
            && s.warnings.iter().any(|w| w.contains("'mass2.f_in'")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn cli_run_check_info_and_failure_exit_codes() {
    let exe = env!("CARGO_BIN_EXE_master");
    let d = scene(|s| s, "");
    let out = d.path().join("out");
    let o = Command::new(exe)
        .args(["run", "--quiet", "--stop-time", "0.2", "--out"])
        .arg(&out)
        .arg(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["steps"], 20);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(
        csv.starts_with("time [s],") && csv.contains("mass1.x [m]"),
        "{}",
        &csv[..100]
    );
    assert_eq!(csv.lines().count(), 22);
    // fields file readable
    let ff = master::results::read_fields(&out.join("fields.bin")).unwrap();
    assert_eq!(ff.times.len(), 21);
    assert!(ff.names.contains(&"mass2.field".to_string()));

    let o = Command::new(exe)
        .arg("check")
        .arg(d.path())
        .output()
        .unwrap();
    assert!(
        o.status.success()
            && String::from_utf8_lossy(&o.stdout)
                .contains("OK (2 components, 1 FMUs, 2 connections)")
    );

    let o = Command::new(exe)
        .arg("info")
        .arg(d.path().join("mass.fmu"))
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && info.contains("x_in") && info.contains("N/m"),
        "{info}"
    );

    // a failing run: exit 1, one clear message, summary says failed
    let bad = scene(
        |s| s,
        "    <ssv:Parameter name=\"fail_time\"><ssv:Real value=\"0.05\"/></ssv:Parameter>\n",
    );
    let out = bad.path().join("out");
    let o = Command::new(exe)
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .arg(bad.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("error: instance 'mass1': fmi2DoStep returned Error")
            && !err.contains("panicked"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");

    // a bad scene: exit 1
    let bad = scene(
        |s| s.replace("startElement=\"mass2\"", "startElement=\"nobody\""),
        "",
    );
    let o = Command::new(exe)
        .arg("check")
        .arg(bad.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown component 'nobody'"));

    // --set replaces a scene parameter: the good scene now fails at t = 0.05
    let (code, err) = master_run(d.path(), "out_set", &["--set", "mass1.fail_time=0.05"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("fmi2DoStep returned Error"), "{err}");
    // --setting overrides the annotation (here the macro step: 0.2 s / 0.05 = 4 steps)
    let (code, err) = master_run(
        d.path(),
        "out_setting",
        &["--stop-time", "0.2", "--setting", "step=0.05"],
    );
    assert_eq!(code, Some(0), "{err}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path().join("out_setting/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["steps"], 4);
    // bad values are named; divergenceLimit stops a run (the oscillator's coupling force,
    // x0 = 1, is far beyond 0.5); errorSignals must name a connected output
    for (args, want) in [
        (&["--set", "nobody.x=1"][..], "no component 'nobody'"),
        (
            &["--set", "mass1.no_such_var=1"],
            "'mass1' has no variable 'no_such_var'",
        ),
        (&["--set", "mass1.fail_time=abc"], "'abc' is not a number"),
        (&["--set", "mass1.fail_time"], "expected comp.var=value"),
        (
            &["--setting", "errTolRel=abc"],
            "errTolRel=\"abc\": expected a number",
        ),
        (
            &["--setting", "divergenceLimit=0.5"],
            "exceeds divergenceLimit 5e-1",
        ),
        (
            &["--adaptive", "--setting", "errorSignals=mass1.nothing"],
            "errorSignals: 'mass1.nothing' is not a connected output",
        ),
    ] {
        let (code, err) = master_run(d.path(), "out_bad", args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    let (code, err) = master_run(
        d.path(),
        "out_error_signals",
        &[
            "--adaptive",
            "--stop-time",
            "0.2",
            "--setting",
            "errorSignals=mass1.x",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
}

/// `master run --quiet ARGS --out DIR/OUT DIR`: exit code and standard error.
fn master_run(dir: &std::path::Path, out: &str, args: &[&str]) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_master"))
        .args(["run", "--quiet"])
        .args(args)
        .arg("--out")
        .arg(dir.join(out))
        .arg(dir)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
