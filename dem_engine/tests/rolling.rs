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
