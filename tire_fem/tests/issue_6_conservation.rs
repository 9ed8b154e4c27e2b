#![allow(clippy::needless_range_loop)]
//! Field/hub force and moment balance, energy conservation, state rollback.
use tire_fem::{DriveMode, Inputs, Params, State, Tire};

const DEFL: f64 = 0.0319;

fn loaded(p: Params, speed: f64) -> (Tire, Inputs<'static>) {
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - DEFL,
        speed,
        ..Inputs::default()
    };
    tire.initialize(&inp).unwrap();
    (tire, inp)
}

#[test]
fn static_grid_field_force_and_moment_equal_hub_reaction() {
    static_balance(Params::default());
}

#[test]
fn static_balance_holds_with_lateral_sidewall_coupling() {
    static_balance(Params {
        found_lateral_coupling: 1.0,
        ..Params::default()
    });
}

fn static_balance(p: Params) {
    let (tire, inp) = loaded(p, 0.0);
    let o = tire.outputs();
    let (f, m) = o.field.totals(inp.road_height, [0.0, 0.0, inp.hub_z]);
    let fz = o.hub_fz;
    println!(
        "hub F = ({:.6}, {:.6}, {:.6}) N; grid F = ({:.6}, {:.6}, {:.6}) N",
        o.hub_fx, o.hub_fy, o.hub_fz, f[0], f[1], f[2]
    );
    println!(
        "grid M about wheel centre = {m:?}; tread-point M = {:?}; hub torque = {:.4}",
        o.contact_moment, o.hub_my
    );
    // force: the hub reaction (sidewall + air path) balances the field to round-off
    assert!((f[0] + o.hub_fx).abs() < 1e-8 * fz);
    assert!((f[1] + o.hub_fy).abs() < 1e-8 * fz);
    assert!((f[2] + o.hub_fz).abs() < 1e-8 * fz);
    assert!(fz > 4800.0 && fz < 5800.0);
    // moment: the grid reproduces the tread-point moment to round-off
    for c in 0..3 {
        assert!(
            (m[c] - o.contact_moment[c]).abs() < 1e-9 * fz * 0.3,
            "component {c}"
        );
    }
    // and the rim torque through the sidewalls balances it (linear kinematics: to O(u²))
    assert!(
        (m[1] + o.hub_my).abs() < 1e-3 * fz * 0.3,
        "My grid {} vs hub {}",
        m[1],
        o.hub_my
    );
}

#[test]
fn rolling_grid_field_equals_hub_force_plus_belt_inertia() {
    let (mut tire, inp) = loaded(Params::default(), 30.0);
    let mut worst = 0.0f64;
    for _ in 0..150 {
        let o = tire.advance(1e-4, &inp).unwrap().clone();
        let (f, _) = o.field.totals(0.0, [0.0, 0.0, inp.hub_z]);
        let ma = tire.belt_inertial_force();
        for c in 0..3 {
            let hub = [o.hub_fx, o.hub_fy, o.hub_fz][c];
            worst = worst.max((-f[c] - ma[c] - hub).abs() / o.hub_fz);
        }
    }
    println!("max |(-F_grid - Σma) - F_hub| / Fz = {worst:.2e}");
    // exact up to the fixed-point tolerance (frame forces lag one iterate; with a
    // tolerance of 1e-12 m the residual drops to ~1e-7)
    assert!(worst < 2e-4);
}

#[test]
fn energy_drift_over_one_revolution_at_30_mps_without_damping() {
    energy_drift(40, 1e-3);
}

#[test]
fn fast_mode_single_solve_energy_drift() {
    // semi-explicit contact (one solve per sub-step): same bound
    energy_drift(1, 1e-3);
}

#[test]
fn energy_ledger_balances_with_default_damping() {
    // dampers on: their dissipation (trapezoidal u̇ᵀCu̇ + c_h|v̄|²) enters the ledger
    energy_drift_with(
        Params {
            newmark_dissipation: 0.0,
            ..Params::default()
        },
        2e-3,
    );
}

fn energy_drift(max_iterations: usize, limit: f64) {
    let p = Params {
        max_iterations,
        damp_radial: 0.0,
        damp_tangential: 0.0,
        damp_lateral: 0.0,
        belt_translation_damping: 0.0,
        newmark_dissipation: 0.0,
        ..Params::default()
    };
    energy_drift_with(p, limit);
}

fn energy_drift_with(p: Params, limit: f64) {
    let max_iterations = p.max_iterations;
    let (mut tire, inp) = loaded(p, 30.0);
    tire.start_energy_tracking();
    let rev = std::f64::consts::TAU * 0.3055 / 30.0;
    let n = (rev / 1e-4).ceil() as usize;
    let mut worst = 0.0f64;
    let mut e0 = 0.0;
    for s in 0..n {
        let o = tire.advance(1e-4, &inp).unwrap();
        if s == 0 {
            e0 = o.energy;
        }
        worst = worst.max(o.energy_error.abs());
    }
    let st = tire.state();
    println!(
        "max_iterations {max_iterations}: one revolution ({n} steps): E0 = {e0:.2} J, work in {:.3} J, dissipated (sliding + dampers) {:.3} J, max |drift| = {worst:.2e}",
        st.work_in, st.dissipated
    );
    assert!(worst < limit);
}

#[test]
fn state_roundtrip_through_json_reproduces_the_run() {
    let (mut a, inp) = loaded(Params::default(), 20.0);
    let braking = Inputs {
        drive_mode: DriveMode::Slip,
        slip: -0.1,
        ..inp
    };
    for _ in 0..30 {
        a.advance(1e-4, &braking).unwrap();
    }
    let json = serde_json::to_string(a.state()).unwrap();
    let saved: State = serde_json::from_str(&json).unwrap();
    let mut b = Tire::new(Params::default()).unwrap();
    b.set_state(saved.clone()).unwrap();
    // outputs recomputed from the restored state (contact re-evaluated at the committed
    // displacement: equal to the iteration tolerance)
    assert!((a.outputs().hub_fz - b.outputs().hub_fz).abs() < 1e-6 * a.outputs().hub_fz);
    println!(
        "Fx after restore: {} vs {}",
        a.outputs().contact_force[0],
        b.outputs().contact_force[0]
    );
    assert!(
        (a.outputs().contact_force[0] - b.outputs().contact_force[0]).abs()
            < 1e-4 * a.outputs().hub_fz
    );
    for _ in 0..20 {
        let oa = a.advance(1e-4, &braking).unwrap().clone();
        let ob = b.advance(1e-4, &braking).unwrap().clone();
        assert_eq!(oa, ob);
    }
    // rollback on the first tire
    a.set_state(saved).unwrap();
    let oa = a.advance(1e-4, &braking).unwrap().clone();
    let mut c = Tire::new(Params::default()).unwrap();
    c.set_state(serde_json::from_str(&json).unwrap()).unwrap();
    let oc = c.advance(1e-4, &braking).unwrap().clone();
    assert_eq!(oa, oc);
}

#[test]
fn braking_torque_through_sidewalls_balances_the_field_moment() {
    let (mut tire, inp) = loaded(Params::default(), 10.0);
    let braking = Inputs {
        drive_mode: DriveMode::Slip,
        slip: -0.03,
        ..inp
    };
    let n = 600;
    let (mut my_grid, mut my_hub) = (0.0, 0.0);
    for s in 0..n {
        let o = tire.advance(1e-4, &braking).unwrap();
        if s >= n - 200 {
            let (_, m) = o.field.totals(0.0, [0.0, 0.0, inp.hub_z]);
            my_grid += m[1] / 200.0;
            my_hub += o.hub_my / 200.0;
        }
    }
    let fx = tire.outputs().hub_fx;
    println!(
        "braking k = -3 %: field M_y about wheel centre {my_grid:.1} N·m, torque on rim {my_hub:.1} N·m, Fx {fx:.0} N"
    );
    // steady braking: the torque the tire passes to the rim equals the moment of the
    // road forces on the tire (= −moment of the field on the pavement) up to the belt's
    // angular-momentum change (in hub_my) and the bristle-deflection lever tip vs P₀
    assert!(my_grid.abs() > 100.0);
    assert!(
        (my_hub + my_grid).abs() < 0.03 * my_grid.abs(),
        "{my_hub} vs {my_grid}"
    );
}
