//! Rolling resistance (type A / EPSD2): a sphere rolling on a plane stops at the distance the
//! capped rolling moment predicts, `s = v0² (m + I/R²) / (2 μ_r m g)`, and stays put.

use dem_engine::contact::{HertzMindlin, RollingResistance};
use dem_engine::{Params, Particles, Simulation, Vector3, Wall};

fn rolling_distance(mu_r: f64, v0: f64) -> (f64, f64, f64, f64) {
    let r = 0.005;
    let mut p = Particles::default();
    let g = p.add_sphere(Vector3::new(0.0, 0.0, r * 0.999), r, 2500.0);
    let model = RollingResistance::new(HertzMindlin::material(1e8, 0.3, 0.5, 0.5), mu_r);
    let mut sim = Simulation::new(model, Params::default(), p).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    sim.advance(0.05).unwrap(); // settle on the plane
    let x0 = sim.state.particles.position(g);
    // pure rolling: v = ω × (contact → centre), ω_y = v0 / R
    sim.state.particles.set_velocity(
        g,
        Vector3::new(v0, 0.0, 0.0),
        Vector3::new(0.0, v0 / r, 0.0),
    );
    sim.invalidate();
    let mut xmax = 0.0f64;
    let mut t_stop = f64::NAN;
    let dt = sim.dt();
    for k in 0..200_000 {
        sim.step().unwrap();
        let x = sim.state.particles.position(g).x - x0.x;
        if x > xmax {
            xmax = x;
        } else if sim.state.particles.velocity(g).x <= 0.0 {
            t_stop = k as f64 * dt;
            break;
        }
    }
    // stays put afterwards (the spring holds it)
    sim.advance(0.05).unwrap();
    let drift = (sim.state.particles.position(g).x - x0.x - xmax).abs();
    let s_pred = v0 * v0 * 1.4 / (2.0 * mu_r * 9.81);
    (xmax, s_pred, t_stop, drift)
}

#[test]
fn rolling_sphere_stops_at_the_predicted_distance() {
    for (mu_r, v0) in [(0.05, 0.1), (0.2, 0.2)] {
        let (s, s_pred, t, drift) = rolling_distance(mu_r, v0);
        let t_pred = v0 / (mu_r * 9.81 / 1.4);
        println!(
            "mu_r {mu_r}, v0 {v0} m/s: stopping distance {s:.5e} m (predicted {s_pred:.5e}, rel. err {:.2e}), time {t:.4e} s (predicted {t_pred:.4e}), drift after stop {drift:.1e} m",
            (s - s_pred).abs() / s_pred
        );
        assert!((s - s_pred).abs() < 0.02 * s_pred, "distance within 2 %");
        assert!(
            (t - t_pred).abs() < 0.02 * t_pred,
            "stopping time within 2 %"
        );
        assert!(
            drift < 0.01 * s_pred,
            "at rest the rolling spring holds the sphere"
        );
    }
}

#[test]
fn no_rolling_resistance_keeps_rolling() {
    let (s, _, t, _) = rolling_distance(1e-9, 0.1);
    assert!(
        t.is_nan() || s > 1.0,
        "without rolling resistance the sphere keeps rolling"
    );
}

#[test]
fn counter_rotating_pair_spins_down_at_the_capped_moment() {
    // two equal spheres pressed together by external forces, spinning in opposite senses
    // about y (rolling on each other without slip): each feels M = μ_r R* F_n against its
    // spin, R* = R/2, so ω(t) = ω0 − μ_r R* F t / I
    let (r, rho, f, mu_r, w0) = (0.005, 2500.0, 1.0, 0.1, 300.0);
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::new(0.0, 0.0, 0.0), r, rho);
    let b = p.add_sphere(Vector3::new(2.0 * r * 0.9995, 0.0, 0.0), r, rho);
    let model = RollingResistance::new(HertzMindlin::material(1e8, 0.3, 0.5, 0.5), mu_r);
    let prm = Params {
        gravity: Vector3::zeros(),
        viscous_damping: 0.0,
        ..Params::default()
    };
    let mut sim = Simulation::new(model, prm, p).unwrap();
    for (g, s) in [(a, 1.0), (b, -1.0)] {
        let i = sim.state.particles.idx(g);
        sim.state.particles.ext_force[i] = Vector3::new(s * f, 0.0, 0.0);
    }
    // settle the normal overlap under the pressing force (restitution damping)
    sim.advance(0.02).unwrap();
    for (g, s) in [(a, 1.0), (b, -1.0)] {
        let v = sim.state.particles.velocity(g);
        sim.state
            .particles
            .set_velocity(g, v, Vector3::new(0.0, s * w0, 0.0));
    }
    sim.invalidate();
    let m = sim.state.particles.mass[0];
    let inertia = 0.4 * m * r * r;
    let decel = mu_r * 0.5 * r * f / inertia; // rad/s²
    let t_stop = w0 / decel;
    // deceleration between 0.2 and 0.7 of the stopping time (after the spring has loaded)
    let spin = |s: &Simulation<RollingResistance<HertzMindlin>>, g: u32| {
        s.state.particles.omega[s.state.particles.idx(g)].y
    };
    sim.advance(0.2 * t_stop).unwrap();
    let (a1, b1) = (spin(&sim, a), spin(&sim, b));
    sim.advance(0.5 * t_stop).unwrap();
    let (a2, b2) = (spin(&sim, a), spin(&sim, b));
    let (da, db) = ((a1 - a2) / (0.5 * t_stop), (b2 - b1) / (0.5 * t_stop));
    println!(
        "spin-down rate: sphere a {da:.5e}, sphere b {db:.5e} rad/s², predicted {decel:.5e} (rel. err {:.2e}); ω at 0.7 t_stop {a2:.3} / {b2:.3} rad/s",
        (da - decel).abs() / decel
    );
    let (wa, wb, pred) = (da, -db, decel);
    assert!(
        (wa - pred).abs() < 0.02 * pred,
        "sphere a spins down at the capped moment"
    );
    assert!(
        (wb + pred).abs() < 0.02 * pred,
        "sphere b likewise, opposite sense"
    );
    assert!(a2 > 0.0 && b2 < 0.0, "still spinning at 0.7 t_stop");
}
