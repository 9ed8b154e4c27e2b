#![allow(clippy::needless_range_loop)]
//! Bad parameters and inputs give an error naming the cause, never NaN forces, and
//! leave the state unchanged.
use tire_fem::{Inputs, Params, Tire, TireError};

fn param_error(p: Params) -> &'static str {
    match Tire::new(p) {
        Err(TireError::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn invalid_parameters_are_named() {
    assert_eq!(
        param_error(Params {
            pressure: 0.0,
            ..Params::default()
        }),
        "pressure"
    );
    assert_eq!(
        param_error(Params {
            pressure: -2e5,
            ..Params::default()
        }),
        "pressure"
    );
    assert_eq!(
        param_error(Params {
            radius: 0.0,
            ..Params::default()
        }),
        "radius"
    );
    assert_eq!(
        param_error(Params {
            radius: -0.3,
            ..Params::default()
        }),
        "radius"
    );
    assert_eq!(
        param_error(Params {
            mu: f64::NAN,
            ..Params::default()
        }),
        "mu"
    );
    assert_eq!(
        param_error(Params {
            grid_ny: 5,
            ..Params::default()
        }),
        "grid_ny"
    );
    assert_eq!(
        param_error(Params {
            n_circ: 3,
            ..Params::default()
        }),
        "n_circ"
    );
    let msg = Tire::new(Params {
        pressure: 0.0,
        ..Params::default()
    })
    .unwrap_err()
    .to_string();
    assert!(msg.contains("pressure"), "{msg}");
}

fn loaded() -> (Tire, Inputs<'static>) {
    let p = Params::default();
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed: 10.0,
        ..Inputs::default()
    };
    tire.initialize(&inp).unwrap();
    (tire, inp)
}

#[test]
fn nan_hub_motion_is_rejected_and_state_kept() {
    let (mut tire, inp) = loaded();
    let before = tire.state().clone();
    for bad in [
        Inputs {
            hub_z: f64::NAN,
            ..inp
        },
        Inputs {
            hub_vz: f64::INFINITY,
            ..inp
        },
        Inputs {
            speed: f64::NAN,
            ..inp
        },
    ] {
        let e = tire.advance(1e-4, &bad).unwrap_err();
        assert!(matches!(e, TireError::NonFiniteInput { .. }), "{e}");
        assert!(!e.is_discard());
    }
    assert_eq!(tire.state(), &before);
    assert!(tire.outputs().hub_fz.is_finite());
    assert!((tire.outputs().hub_fz - 5000.0).abs() < 200.0);
}

#[test]
fn grid_too_small_for_the_patch_is_reported() {
    // half-length 0.04 m < patch half-length ≈ 0.08 m
    let p = Params {
        grid_nx: 17,
        grid_dx: 0.005,
        ..Params::default()
    };
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        ..Inputs::default()
    };
    let e = tire.initialize(&inp).unwrap_err();
    assert!(matches!(e, TireError::GridTooSmall { .. }), "{e}");
    assert!(e.to_string().contains("grid"));
}

#[test]
fn road_displacement_penetrating_the_rim_is_reported() {
    let (mut tire, inp) = loaded();
    let g = tire.grid();
    let mut uz = vec![0.0; g.len()];
    // a 0.15 m bump under the wheel centre: above the rim bottom (hub_z − 0.1905)
    let c = g.index(g.nx / 2, g.ny / 2);
    uz[c] = 0.15;
    let bad = Inputs {
        surface_uz: Some(&uz),
        ..inp
    };
    let e = tire.advance(1e-4, &bad).unwrap_err();
    assert!(matches!(e, TireError::RoadPenetratesRim { .. }), "{e}");
    // the message names the field node and its value
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("surface_uz[{c}] = 0.1500")) && msg.contains("(40, 20)"),
        "{msg}"
    );
    let wrong = vec![0.0; 3];
    let e = tire
        .advance(
            1e-4,
            &Inputs {
                surface_uz: Some(&wrong),
                ..inp
            },
        )
        .unwrap_err();
    assert!(matches!(e, TireError::FieldSize { .. }), "{e}");
    let e = tire
        .advance(
            1e-4,
            &Inputs {
                road_height: 0.2,
                ..inp
            },
        )
        .unwrap_err();
    assert!(matches!(e, TireError::RoadPenetratesRim { .. }), "{e}");
}

#[test]
fn surface_displacement_field_lowers_the_load() {
    // a uniform 2 mm settlement of the pavement under the patch unloads the tire by ≈ K·2 mm
    let (mut tire, inp) = loaded();
    let fz0 = tire.outputs().hub_fz;
    let g = tire.grid();
    let uz = vec![-0.002; g.len()];
    let with = Inputs {
        surface_uz: Some(&uz),
        ..inp
    };
    let mut fz = 0.0;
    for _ in 0..400 {
        fz = tire.advance(1e-4, &with).unwrap().hub_fz;
    }
    let drop = fz0 - fz;
    println!(
        "Fz {fz0:.1} -> {fz:.1} N: drop {drop:.1} N for 2 mm (K ≈ {:.0} kN/m)",
        drop / 0.002 / 1e3
    );
    assert!(drop > 0.002 * 120e3 && drop < 0.002 * 260e3);
}

/// An error inside a step (here: the patch outgrows the grid after the hub has been
/// pushed down while rolling) rolls the whole state back, tips included, and the tire
/// continues from it bit for bit as if the failed call had not happened.
#[test]
fn failure_inside_a_step_rolls_back_the_whole_state() {
    let p = Params {
        grid_nx: 41, // 0.2 m: holds the 5 kN patch (0.164 m), not a much deeper one
        ..Params::default()
    };
    let r0 = p.radius;
    let mk = || {
        let mut t = Tire::new(p.clone()).unwrap();
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed: 20.0,
            ..Inputs::default()
        };
        t.initialize(&inp).unwrap();
        for _ in 0..30 {
            t.advance(1e-4, &inp).unwrap();
        }
        (t, inp)
    };
    let (mut tire, inp) = mk();
    let before = tire.state().clone();
    let deep = Inputs {
        hub_z: inp.hub_z - 0.03,
        ..inp
    };
    let e = tire.advance(5e-3, &deep).unwrap_err();
    assert!(matches!(e, TireError::GridTooSmall { .. }), "{e}");
    assert_eq!(tire.state(), &before, "state rolled back");
    // continuing gives exactly the run that never saw the failed call
    let (mut twin, _) = mk();
    for _ in 0..5 {
        let a = tire.advance(1e-4, &inp).unwrap().clone();
        let b = twin.advance(1e-4, &inp).unwrap().clone();
        assert_eq!(a, b);
    }
}
