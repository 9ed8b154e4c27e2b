#![allow(clippy::needless_range_loop)]
//! Rolling on a rigid road: locked wheel, free rolling, small-slip stiffness and the
//! adhesion zone vs the brush model. The brush closed forms are written here from the
//! theory (rigid carcass, bristle deflection d(s) = κ s/(1 + κ) at distance s behind
//! the leading edge in adhesion, sliding where c_p|d| ≥ μ q(s)), fed with the tire's
//! own contact length and pressure profile per tread column.
use tire_fem::{DriveMode, Inputs, Params, Tire};

const DEFLECTION_5KN: f64 = 0.0319;

fn rolling_tire(p: Params, speed: f64, mode: DriveMode, slip: f64) -> (Tire, Inputs<'static>) {
    rolling_tire_at(p, speed, mode, slip, DEFLECTION_5KN)
}

/// Deflection giving Fz ≈ `fz` in static equilibrium (secant iterations).
fn deflection_for(p: &Params, fz: f64) -> f64 {
    let mut tire = Tire::new(p.clone()).unwrap();
    let mut f = |d: f64| {
        tire.initialize(&Inputs {
            hub_z: p.radius - d,
            ..Inputs::default()
        })
        .unwrap()
        .hub_fz
    };
    let (mut d0, mut f0) = (0.01, f(0.01));
    let mut d1 = d0 * fz / f0;
    for _ in 0..6 {
        let f1 = f(d1);
        if (f1 - fz).abs() < 0.002 * fz {
            break;
        }
        let d2 = d1 + (fz - f1) * (d1 - d0) / (f1 - f0);
        (d0, f0, d1) = (d1, f1, d2);
    }
    d1
}

fn rolling_tire_at(
    p: Params,
    speed: f64,
    mode: DriveMode,
    slip: f64,
    defl: f64,
) -> (Tire, Inputs<'static>) {
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - defl,
        speed,
        drive_mode: mode,
        slip,
        ..Inputs::default()
    };
    tire.initialize(&inp).unwrap();
    (tire, inp)
}

/// Runs `t_total` seconds with macro step `dt`, averaging hub and contact forces over
/// the last `t_avg` seconds.
fn run_avg(
    tire: &mut Tire,
    inp: &Inputs,
    dt: f64,
    t_total: f64,
    t_avg: f64,
) -> ([f64; 2], [f64; 2]) {
    let n = (t_total / dt).round() as usize;
    let na = (t_avg / dt).round() as usize;
    let mut hub = [0.0; 2];
    let mut con = [0.0; 2];
    for s in 0..n {
        let o = tire.advance(dt, inp).unwrap();
        if s >= n - na {
            hub[0] += o.hub_fx / na as f64;
            hub[1] += o.hub_fz / na as f64;
            con[0] += -o.contact_force[0] / na as f64;
            con[1] += -o.contact_force[2] / na as f64;
        }
    }
    (hub, con)
}

#[test]
fn locked_wheel_gives_minus_mu_fz() {
    let p = Params::default();
    let mu = p.mu;
    let (mut tire, inp) = rolling_tire(p, 10.0, DriveMode::Slip, -1.0);
    let (hub, con) = run_avg(&mut tire, &inp, 1e-4, 0.06, 0.03);
    println!(
        "locked: hub Fx/Fz = {:.4}, contact Fx/Fz = {:.4}",
        hub[0] / hub[1],
        con[0] / con[1]
    );
    assert!((con[0] / con[1] + mu).abs() < 0.01 * mu);
    assert!(
        (hub[0] / hub[1] + mu).abs() < 0.01 * mu,
        "hub Fx/Fz = {}",
        hub[0] / hub[1]
    );
    let (n, ns) = tire
        .contact_points()
        .fold((0, 0), |(n, s), c| (n + 1, s + c.sliding as usize));
    println!("sliding tread points: {ns} of {n}");
    assert!(ns as f64 >= 0.97 * n as f64);
}

#[test]
fn free_rolling_longitudinal_force_is_below_one_percent_of_fz() {
    let (mut tire, inp) = rolling_tire(Params::default(), 10.0, DriveMode::Torque, 0.0);
    let (hub, con) = run_avg(&mut tire, &inp, 1e-4, 0.16, 0.08);
    let o = tire.outputs();
    println!(
        "free rolling: hub Fx = {:.1} N, Fz = {:.1} N, contact Fx = {:.1} N, omega = {:.3} rad/s (r_w = {:.4} m), Mrr = {:.2} N·m",
        hub[0],
        hub[1],
        con[0],
        o.omega,
        10.0 / o.omega,
        o.rolling_resistance_moment
    );
    assert!(hub[0].abs() < 0.01 * hub[1], "hub Fx {}", hub[0]);
    assert!(con[0].abs() < 0.01 * con[1], "contact Fx {}", con[0]);
    assert!((hub[1] - 5000.0).abs() < 150.0);
}

/// Stiff-carcass tire (tangential foundation ×180, belt membrane ×10, no lateral
/// sidewall coupling) with an isotropic tread: the brush model's rigid-carcass assumptions hold.
fn stiff_carcass() -> Params {
    let d = Params::default();
    Params {
        found_tangential: 3e7,
        found_lateral_coupling: 0.0,
        belt_membrane_circ: 10.0 * d.belt_membrane_circ,
        belt_shear: 10.0 * d.belt_shear,
        tread_normal_stiffness: d.tread_shear_stiffness,
        damp_tangential: 3000.0,
        ..d
    }
}

struct Profile {
    /// per column: leading-edge x, trailing-edge x, (x, pressure, sliding) sorted front to back
    cols: Vec<Vec<(f64, f64, bool)>>,
}

fn profile(tire: &Tire) -> Profile {
    let ncols = tire.model().n_cols;
    let mut cols = vec![Vec::new(); ncols];
    for c in tire.contact_points() {
        if c.force[2] > 0.0 {
            cols[c.column].push((c.position[0], c.force[2] / c.area, c.sliding));
        }
    }
    for c in &mut cols {
        c.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    }
    Profile { cols }
}

#[test]
fn small_slip_stiffness_and_adhesion_zone_match_brush_theory() {
    let p = stiff_carcass();
    let cp = p.tread_shear_stiffness;
    let mu = p.mu;
    let w_col = (p.tread_width - (p.ribs as f64 - 1.0) * p.groove_width)
        / (p.ribs * p.tread_cols_per_rib) as f64;
    let ds = p.radius * std::f64::consts::TAU / p.n_circ as f64 / p.tread_sub as f64;
    let defl = deflection_for(&p, 5000.0);
    let mut fx = Vec::new();
    let slips = [-0.002, 0.0, 0.002, -0.03];
    for &k in &slips {
        let (mut tire, inp) = rolling_tire_at(p.clone(), 5.0, DriveMode::Slip, k, defl);
        let (hub, con) = run_avg(&mut tire, &inp, 1e-4, 0.06, 0.01);
        let prof = profile(&tire);
        // brush: full-adhesion slope C = Σ_cols c_p w L²/2 with the tire's own lengths
        let c_brush: f64 = prof
            .cols
            .iter()
            .filter(|c| !c.is_empty())
            .map(|c| {
                let l = c[0].0 - c[c.len() - 1].0 + ds;
                cp * w_col * l * l / 2.0
            })
            .sum();
        println!(
            "k = {k:+.3}: hub Fx {:.1} N, contact Fx {:.1} N, Fz {:.1} N, C_brush {:.0} N",
            hub[0], con[0], con[1], c_brush
        );
        fx.push((k, con[0], c_brush, prof, con[1]));
    }
    // small-slip slope from k = −0.2 %, 0, +0.2 % (least squares through 3 points)
    let slope = (fx[2].1 - fx[0].1) / (fx[2].0 - fx[0].0);
    let curvature = (fx[2].1 - 2.0 * fx[1].1 + fx[0].1).abs();
    println!(
        "Fx(0) = {:.1} N, second difference {:.1} N",
        fx[1].1, curvature
    );
    let c_brush = (fx[0].2 + fx[1].2 + fx[2].2) / 3.0;
    println!(
        "C_Fκ: FEM {slope:.0} N, brush {c_brush:.0} N (ratio {:.3})",
        slope / c_brush
    );
    assert!((slope / c_brush - 1.0).abs() < 0.06);
    // adhesion zone at k = −3 %: leading edge to first sliding point, centre columns
    let (k, _, _, prof, _) = &fx[3];
    let d_rate = k.abs() / (1.0 + k);
    let mut checked = 0;
    for col in &prof.cols {
        if col.len() < 10 {
            continue;
        }
        let x_lead = col[0].0 + 0.5 * ds;
        let fem = col
            .iter()
            .find(|c| c.2)
            .map(|c| x_lead - c.0 - 0.5 * ds)
            .unwrap_or(x_lead - col[col.len() - 1].0);
        // brush closed form with this column's own pressure q(s)
        // (the leading sample is only partly loaded: the criterion starts behind it)
        let brush = col
            .iter()
            .skip(1)
            .find(|c| cp * d_rate * (x_lead - c.0) >= mu * c.1)
            .map(|c| x_lead - c.0 - 0.5 * ds)
            .unwrap_or(x_lead - col[col.len() - 1].0);
        println!(
            "adhesion length: FEM {:.1} mm, brush {:.1} mm",
            fem * 1e3,
            brush * 1e3
        );
        assert!(
            (fem - brush).abs() <= 2.0 * ds + 0.1 * brush,
            "fem {fem} brush {brush}"
        );
        checked += 1;
    }
    assert!(checked >= 4);
    // sliding part: force below saturation μFz
    assert!(fx[3].1.abs() < mu * fx[3].4);
}

#[test]
fn drive_torque_is_balanced_by_traction_about_the_axle() {
    let (mut tire, inp) = rolling_tire(Params::default(), 10.0, DriveMode::Torque, 0.0);
    let torque = 300.0;
    let drive = Inputs {
        drive_torque: torque,
        ..inp
    };
    let (hub, _) = run_avg(&mut tire, &drive, 1e-4, 0.12, 0.06);
    let o = tire.outputs();
    // moment balance about the axle: T = F_x h_axle + M_rr (h_axle = hub height above road)
    let fx_expected = (torque - o.rolling_resistance_moment) / inp.hub_z;
    println!(
        "drive torque {torque} N·m: Fx {:.1} N (balance {:.1} N), slip {:.4}, omega {:.3}",
        hub[0], fx_expected, o.slip, o.omega
    );
    assert!(o.slip > 0.0);
    assert!((hub[0] - fx_expected).abs() < 0.03 * fx_expected);
}
