//! Quarter-car accuracy against independent references: a fine RK4 integration of
//! the same ODE, closed-form statics, the ISO 8608 PSD, and the frequency-response
//! RMS of body acceleration.

use quartercar::analysis::{body_accel_rms, welch_psd};
use quartercar::road::{N0, iso8608_gd0};
use quartercar::{Params, QuarterCar, RoadSpec, TireMode};

/// Right-hand side of seed 001 eq. (1) with z up, written out independently.
fn rhs(p: &Params, s: [f64; 4], q: f64, qd: f64) -> [f64; 4] {
    let [z1, v1, z2, v2] = s;
    let susp = p.ks * (z2 - z1) + p.cs * (v2 - v1);
    let tire = p.kt * (q - z1) + p.ct * (qd - v1);
    [v1, (susp + tire) / p.m1, v2, -susp / p.m2]
}

/// RK4 with step `dt` aligned to the road's breakpoints (the input is linear between them).
fn rk4_reference(p: &Params, road: impl Fn(f64) -> (f64, f64), t_end: f64, dt: f64) -> [f64; 4] {
    let mut s = [0.0; 4];
    let n = (t_end / dt).round() as usize;
    for i in 0..n {
        let t = i as f64 * dt;
        // Within one RK step the road is linear: evaluate at the step's midpoint slope.
        let (q0, _) = road(t);
        let (q1, _) = road(t + 0.5 * dt);
        let (q2, _) = road(t + dt);
        let qd = (q2 - q0) / dt;
        let k1 = rhs(p, s, q0, qd);
        let s2: Vec<f64> = (0..4).map(|j| s[j] + 0.5 * dt * k1[j]).collect();
        let k2 = rhs(p, [s2[0], s2[1], s2[2], s2[3]], q1, qd);
        let s3: Vec<f64> = (0..4).map(|j| s[j] + 0.5 * dt * k2[j]).collect();
        let k3 = rhs(p, [s3[0], s3[1], s3[2], s3[3]], q1, qd);
        let s4: Vec<f64> = (0..4).map(|j| s[j] + dt * k3[j]).collect();
        let k4 = rhs(p, [s4[0], s4[1], s4[2], s4[3]], q2, qd);
        for j in 0..4 {
            s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    s
}

#[test]
fn ramp_step_road_is_exact_for_every_communication_step() {
    // A 2 cm ramp-step between x = 1.0 and 1.2 m at 20 m/s: breakpoints at t = 0.05, 0.06 s.
    let profile = RoadSpec::Profile {
        x: vec![0.0, 1.0, 1.2, 100.0],
        q: vec![0.0, 0.0, 0.02, 0.02],
    };
    let p = Params::default();
    let road = |t: f64| {
        let x = 20.0 * t;
        let q = if x < 1.0 {
            0.0
        } else if x < 1.2 {
            0.1 * (x - 1.0)
        } else {
            0.02
        };
        (q, 0.0)
    };
    let t_end = 0.5;
    let reference = rk4_reference(&p, road, t_end, 2e-6);
    for h in [1e-4, 1e-3, 7e-3, 0.025, 0.1] {
        let mut car = QuarterCar::new(p, TireMode::Internal, 20.0, 0.0, profile.clone()).unwrap();
        // Whole steps of h, then one shorter step to land on t_end (variable step size).
        let n = (t_end / h + 1e-9).floor() as usize;
        for _ in 0..n {
            car.step(h);
        }
        let rest = t_end - car.time();
        if rest > 1e-12 {
            car.step(rest);
        }
        assert!((car.time() - t_end).abs() < 1e-10, "time {}", car.time());
        let s = car.state();
        let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for j in 0..4 {
            let err = (s[j] - reference[j]).abs() / scale;
            assert!(
                err <= 1e-9,
                "h = {h}: state {j} = {} vs {} (rel. err {err:e})",
                s[j],
                reference[j]
            );
        }
    }
}

#[test]
fn external_hub_force_matches_rk4() {
    // External mode: a constant extra hub force of 500 N for 0.3 s, body and wheel free.
    let p = Params::default();
    let mut car = QuarterCar::new(p, TireMode::External, 0.0, 0.0, RoadSpec::Flat).unwrap();
    car.set_hub_force(p.static_load() + 500.0);
    for _ in 0..30 {
        car.step(0.01);
    }
    // Reference: same equations, tire force replaced by +500 N.
    let mut s = [0.0f64; 4];
    let dt = 1e-6;
    let f = |s: [f64; 4]| {
        let susp = p.ks * (s[2] - s[0]) + p.cs * (s[3] - s[1]);
        [s[1], (susp + 500.0) / p.m1, s[3], -susp / p.m2]
    };
    for _ in 0..300_000 {
        let k1 = f(s);
        let a = |k: [f64; 4], c: f64| {
            [
                s[0] + c * k[0],
                s[1] + c * k[1],
                s[2] + c * k[2],
                s[3] + c * k[3],
            ]
        };
        let k2 = f(a(k1, 0.5 * dt));
        let k3 = f(a(k2, 0.5 * dt));
        let k4 = f(a(k3, dt));
        for j in 0..4 {
            s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    let got = car.state();
    for j in 0..4 {
        assert!(
            (got[j] - s[j]).abs() <= 1e-9 * s[j].abs().max(1e-3),
            "state {j}: {} vs {}",
            got[j],
            s[j]
        );
    }
}

#[test]
fn static_deflections_are_closed_form() {
    let p = Params::default();
    let car = QuarterCar::new(p, TireMode::Internal, 20.0, 0.0, RoadSpec::Flat).unwrap();
    let (tire, susp) = car.static_deflections();
    assert!(
        (tire / ((p.m1 + p.m2) * p.g / p.kt) - 1.0).abs() < 1e-12,
        "tire {tire}"
    );
    assert!(
        (susp / (p.m2 * p.g / p.ks) - 1.0).abs() < 1e-12,
        "suspension {susp}"
    );
}

#[test]
fn iso_road_psd_has_class_level_and_slope() {
    let dx = 0.01;
    let spec = RoadSpec::iso(1, 42); // class B
    let mut car = QuarterCar::new(Params::default(), TireMode::Internal, 1.0, 0.0, spec).unwrap();
    // Sample the road through the model's own outputs (q under the wheel) at dx.
    let n = 1 << 20;
    let mut q = Vec::with_capacity(n);
    for _ in 0..n {
        q.push(car.outputs().q);
        car.step(dx);
    }
    let (f, psd) = welch_psd(&q, dx, 1 << 14);
    let gd0 = iso8608_gd0(1);
    let (mut sx, mut sy, mut sxx, mut sxy, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // Octave bands from 0.02 to 2.56 cycles/m: level within ±15 %.
    let mut lo = 0.02;
    while lo * 2.0 <= 2.6 {
        let hi = lo * 2.0;
        let (mut meas, mut want) = (0.0, 0.0);
        for (fi, pi) in f.iter().zip(&psd) {
            if *fi >= lo && *fi < hi {
                meas += pi;
                want += gd0 * (fi / N0).powf(-2.0);
                sx += fi.ln();
                sy += pi.ln();
                sxx += fi.ln() * fi.ln();
                sxy += fi.ln() * pi.ln();
                m += 1.0;
            }
        }
        let ratio = meas / want;
        assert!(
            (ratio - 1.0).abs() <= 0.15,
            "band {lo}-{hi} 1/m: PSD ratio {ratio}"
        );
        lo = hi;
    }
    let slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    assert!((slope + 2.0).abs() <= 0.1, "log-log slope {slope}");
}

#[test]
fn body_acceleration_rms_matches_frequency_response() {
    let p = Params::default();
    let (v, class) = (20.0, 1);
    let spec = RoadSpec::iso(class, 3);
    let mut car = QuarterCar::new(p, TireMode::Internal, v, 0.0, spec).unwrap();
    let h = 1e-3;
    // Let the start transient decay, then average over 300 s.
    for _ in 0..5_000 {
        car.step(h);
    }
    let n = 300_000;
    let mut sum2 = 0.0;
    for _ in 0..n {
        car.step(h);
        sum2 += car.outputs().z2_ddot.powi(2);
    }
    let rms = (sum2 / n as f64).sqrt();
    let gd0 = iso8608_gd0(class);
    let expected = body_accel_rms(&p, v, |n| gd0 * (n / N0).powf(-2.0), 0.011, 2.83, 4000);
    assert!(
        (rms / expected - 1.0).abs() <= 0.10,
        "RMS {rms} vs {expected} m/s2"
    );
}
