//! End-to-end: the C fixture packaged as FMI 2.0 and FMI 3.0 FMUs, run through SSP scenes.

use std::path::Path;

use master::archive::TempDir;
use master::coupling::{Master, VecObserver};
use master::fixture::{self, SceneOpts};
use master::fmu::Fmu;
use master::md::FmiVersion;
use master::ssp::{Overrides, Scene};

fn scene_dir(version: FmiVersion, interpolate: bool, opts: impl FnOnce(&mut SceneOpts)) -> TempDir {
    let d = TempDir::new("e2e").unwrap();
    let id = match version {
        FmiVersion::V3 => "mass3",
        FmiVersion::V2 => "mass2fmu",
    };
    fixture::write_fmu(d.path(), version, id, interpolate, true, None).unwrap();
    let mut o = SceneOpts {
        fmus: (format!("{id}.fmu"), format!("{id}.fmu")),
        field: false,
        settings: String::new(),
        mass1_ssv: None,
        transform: None,
        stop: 1.0,
        declare_connectors: false,
    };
    opts(&mut o);
    std::fs::write(
        d.path().join("SystemStructure.ssd"),
        fixture::oscillator_ssd(&o),
    )
    .unwrap();
    d
}

fn run(dir: &Path, ov: &Overrides) -> (VecObserver, master::coupling::Stats, Vec<String>) {
    let mut s = Scene::load(dir).unwrap();
    let (sys, set) = s.build(ov).unwrap();
    let names = sys.signals.iter().map(|s| s.name.clone()).collect();
    let mut m = Master::new(sys, set).unwrap();
    let mut obs = VecObserver::default();
    let st = m.run(&mut obs).unwrap();
    (obs, st, names)
}

fn col(names: &[String], n: &str) -> usize {
    names
        .iter()
        .position(|x| x == n)
        .unwrap_or_else(|| panic!("no signal {n} in {names:?}"))
}

fn max_err(obs: &VecObserver, names: &[String]) -> f64 {
    let (a, b) = (col(names, "mass1.x"), col(names, "mass2.x"));
    let pi = std::f64::consts::PI;
    let mut e: f64 = 0.0;
    for (t, v) in obs.t.iter().zip(&obs.v) {
        let (c1, c3) = ((2.0 * pi * t).cos(), (6.0 * pi * t).cos());
        e = e
            .max((v[a][0] - 0.5 * (c1 + c3)).abs())
            .max((v[b][0] - 0.5 * (c1 - c3)).abs());
    }
    e
}

#[test]
fn fmi3_and_fmi2_load_and_describe() {
    let d = TempDir::new("load").unwrap();
    for (v, id) in [(FmiVersion::V3, "m3"), (FmiVersion::V2, "m2")] {
        let p = fixture::write_fmu(d.path(), v, id, true, true, None).unwrap();
        let f = Fmu::load(&p).unwrap();
        assert_eq!(f.md.version, v);
        assert!(f.md.can_get_set_state);
        let (refs, len, _) = f.resolve("field").unwrap();
        assert_eq!(len, 3);
        assert_eq!(refs.len(), if v == FmiVersion::V3 { 1 } else { 3 });
        // several instances of one FMU; state save/restore/serialize round trip
        let mut a = f.instantiate("a", false).unwrap();
        let mut b = f.instantiate("b", false).unwrap();
        a.set_real(&[2, 4], &[4.0, 1.0]).unwrap();
        b.set_real(&[4], &[2.0]).unwrap();
        for i in [&mut a, &mut b] {
            i.enter_initialization(None, 0.0, Some(1.0)).unwrap();
            i.exit_initialization().unwrap();
        }
        a.save_state(0).unwrap();
        a.do_step(0.0, 0.1).unwrap();
        let mut x1 = [0.0];
        a.get_real(&[8], &mut x1).unwrap();
        assert!(
            (x1[0] - (2.0 * 0.1f64).cos()).abs() < 1e-12,
            "exact step of x'' = -4x"
        );
        let bytes = a.serialize_state(0).unwrap();
        a.deserialize_state(1, &bytes).unwrap();
        a.restore_state(1).unwrap();
        let mut x0 = [0.0];
        a.get_real(&[8], &mut x0).unwrap();
        assert_eq!(x0[0], 1.0);
        let mut xb = [0.0];
        b.get_real(&[8], &mut xb).unwrap();
        assert_eq!(xb[0], 2.0, "instances are independent");
        if v == FmiVersion::V2 {
            // a buffer shorter than the references is refused, not overrun
            let e = b.get_real(&[8, 9], &mut [0.0]).unwrap_err().to_string();
            assert!(e.contains("one value per reference"), "{e}");
        }
    }
}

#[test]
fn fmi2_scene_error_orders_with_input_interpolation() {
    // interpolating FMI 2 inputs: orders 1, 2, 3
    for p in 0..=2usize {
        let d = scene_dir(FmiVersion::V2, true, |o| {
            o.settings = format!("extrapolation=\"{p}\" record=\"mass1.x mass2.x\"")
        });
        let e: Vec<f64> = [1.0 / 400.0, 1.0 / 800.0]
            .iter()
            .map(|&h| {
                let (obs, _, names) = run(
                    d.path(),
                    &Overrides {
                        step: Some(h),
                        ..Default::default()
                    },
                );
                max_err(&obs, &names)
            })
            .collect();
        let order = (e[0] / e[1]).log2();
        eprintln!("FMI 2 scene, extrapolation {p}: errors {e:?}, order {order:.3}");
        assert!((order - (p as f64 + 1.0)).abs() < 0.2, "order {order}");
    }
}

#[test]
fn fmi3_field_connection_equals_scalar_connection() {
    let ds = scene_dir(FmiVersion::V3, false, |o| {
        o.settings = "step=\"0.002\" extrapolation=\"1\"".into()
    });
    let df = scene_dir(FmiVersion::V3, false, |o| {
        o.field = true;
        o.settings = "step=\"0.002\" extrapolation=\"1\"".into();
    });
    let (a, _, na) = run(ds.path(), &Overrides::default());
    let (b, _, nb) = run(df.path(), &Overrides::default());
    let (ia, ib) = (col(&na, "mass1.x"), col(&nb, "mass1.x"));
    assert_eq!(a.t.len(), b.t.len());
    let mut dmax: f64 = 0.0;
    for (va, vb) in a.v.iter().zip(&b.v) {
        dmax = dmax.max((va[ia][0] - vb[ib][0]).abs());
    }
    assert!(dmax < 1e-12, "field vs scalar coupling differ by {dmax}");
    // FMI 3 cannot interpolate inputs: mid-step evaluation gives order 2 for p = 1 and 2
    for p in 1..=2 {
        let d = scene_dir(FmiVersion::V3, false, |o| {
            o.settings = format!("extrapolation=\"{p}\"")
        });
        let e: Vec<f64> = [1.0 / 400.0, 1.0 / 800.0]
            .iter()
            .map(|&h| {
                let (obs, _, names) = run(
                    d.path(),
                    &Overrides {
                        step: Some(h),
                        ..Default::default()
                    },
                );
                max_err(&obs, &names)
            })
            .collect();
        let order = (e[0] / e[1]).log2();
        eprintln!(
            "FMI 3 (no input interpolation), extrapolation {p}: errors {e:?}, order {order:.3}"
        );
        assert!((order - 2.0).abs() < 0.2, "order {order}");
    }
    // the field is recorded as a 3-element signal
    assert_eq!(b.v[0][col(&nb, "mass2.field")].len(), 3);
}

#[test]
fn ssv_file_and_linear_transformation_are_applied() {
    let d = scene_dir(FmiVersion::V2, false, |o| {
        o.mass1_ssv = Some("mass1.ssv".into());
        o.transform = Some((2.0, 0.5));
        o.settings = "step=\"0.01\"".into();
        o.stop = 0.1;
    });
    std::fs::write(d.path().join("mass1.ssv"), fixture::mass1_ssv("")).unwrap();
    let (obs, _, names) = run(d.path(), &Overrides::default());
    // with x_in = 2 x1 + 0.5 at t=0, mass2's output Fc = kc (x2 - x_in) = -kc * 2.5
    let kc = 16.0 * std::f64::consts::PI.powi(2);
    let fc = obs.v[0][col(&names, "mass2.Fc")][0];
    assert!((fc + 2.5 * kc).abs() < 1e-9, "Fc(0) = {fc}");
    // and mass1 got k and x0 from the .ssv file
    assert_eq!(obs.v[0][col(&names, "mass1.x")][0], 1.0);
}

#[test]
fn connector_units_are_converted() {
    let d = scene_dir(FmiVersion::V2, false, |_| {});
    let p = d.path().join("SystemStructure.ssd");
    let ssd = std::fs::read_to_string(&p).unwrap();
    let ssd = ssd
        .replacen(
            "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"m2\">",
            "<ssd:Connectors><ssd:Connector name=\"x_in\" kind=\"input\"><ssc:Real unit=\"mm\"/></ssd:Connector><ssd:Connector name=\"Fc\" kind=\"output\"><ssc:Real unit=\"N\"/></ssd:Connector></ssd:Connectors>\n<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"m2\">",
            1,
        )
        .replace(
            "<ssd:DefaultExperiment",
            "<ssd:Units><ssc:Unit name=\"mm\"><ssc:BaseUnit m=\"1\" factor=\"0.001\"/></ssc:Unit><ssc:Unit name=\"m\"><ssc:BaseUnit m=\"1\"/></ssc:Unit></ssd:Units>\n  <ssd:DefaultExperiment",
        );
    std::fs::write(&p, ssd).unwrap();
    let mut s = Scene::load(d.path()).unwrap();
    let plan = s.check().unwrap();
    let c = plan
        .connections
        .iter()
        .find(|c| c.from_name == "x")
        .unwrap();
    assert!(
        (c.factor - 1000.0).abs() < 1e-9 && c.offset == 0.0,
        "factor {} offset {}",
        c.factor,
        c.offset
    );
}
