//! Chung & Ooi (2011) benchmark tests 1–3 and oblique impact, against Hertz / rigid-body theory.

mod common;
use common::*;
use dem_engine::contact::{HertzMindlin, LinearSpringDashpot};
use dem_engine::{Particles, Simulation, Vector3, Wall};

const E: f64 = 4.8e10;
const NU: f64 = 0.2;
const RHO: f64 = 2800.0;
const R: f64 = 0.01;

fn mass() -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

#[test]
fn sphere_sphere_normal_impact_matches_hertz() {
    let model = HertzMindlin::material(E, NU, 1.0, 0.0);
    let es = E / (2.0 * (1.0 - NU * NU));
    let dt = 1e-8;
    let mut sim = Simulation::new(model, params(dt), pair(R, RHO, 1e-7, 10.0)).unwrap();
    let imp = run_impact(&mut sim, 0, 100_000, |s| {
        let p = &s.state.particles;
        2.0 * R - (p.position(1) - p.position(0)).norm()
    });
    let dmax = hertz_dmax(mass() / 2.0, R / 2.0, es, 20.0);
    let fmax = 4.0 / 3.0 * es * (R / 2.0).sqrt() * dmax.powf(1.5);
    let tc = HERTZ_TIME_FACTOR * dmax / 20.0;
    println!(
        "sphere-sphere: dmax {:.4e} (Hertz {:.4e}), Fmax {:.5e} (Hertz {:.5e}), tc {:.4e} (Hertz {:.4e})",
        imp.dmax, dmax, imp.fmax, fmax, imp.tc, tc
    );
    // issue numbers: 0.274 mm, 10.70 kN, 40.3 µs
    assert!(rel(dmax, 0.274e-3) < 0.005 && rel(fmax, 10.70e3) < 0.005 && rel(tc, 40.3e-6) < 0.005);
    assert!(rel(imp.dmax, dmax) < 0.01, "dmax {}", rel(imp.dmax, dmax));
    assert!(rel(imp.fmax, fmax) < 0.01, "fmax {}", rel(imp.fmax, fmax));
    assert!(rel(imp.tc, tc) < 0.01, "tc {}", rel(imp.tc, tc));
    // elastic: rebound at the impact speed
    assert!(rel(-imp.v_out.x, 10.0) < 1e-3, "rebound {}", imp.v_out.x);
}

#[test]
fn sphere_wall_normal_impact_matches_hertz() {
    let model = HertzMindlin::material(E, NU, 1.0, 0.0);
    // the wall is of the same material: E* = E / (2(1−ν²)), R* = R, m* = m
    let es = E / (2.0 * (1.0 - NU * NU));
    let mut p = Particles::default();
    let id = p.add_sphere(Vector3::new(0.0, 0.0, R + 1e-7), R, RHO);
    p.set_velocity(id, Vector3::new(0.0, 0.0, -10.0), Vector3::zeros());
    let mut sim = Simulation::new(model, params(1e-8), p).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    let imp = run_impact(&mut sim, 0, 100_000, |s| {
        R - s.state.particles.position(0).z
    });
    let dmax = hertz_dmax(mass(), R, es, 10.0);
    let fmax = 4.0 / 3.0 * es * R.sqrt() * dmax.powf(1.5);
    let tc = HERTZ_TIME_FACTOR * dmax / 10.0;
    println!(
        "sphere-wall: dmax {:.4e} (Hertz {:.4e}), Fmax {:.5e} (Hertz {:.5e}), tc {:.4e} (Hertz {:.4e})",
        imp.dmax, dmax, imp.fmax, fmax, imp.tc, tc
    );
    assert!(rel(imp.dmax, dmax) < 0.01);
    assert!(rel(imp.fmax, fmax) < 0.01);
    assert!(rel(imp.tc, tc) < 0.01);
    assert!(rel(imp.v_out.z, 10.0) < 1e-3);
    // the wall saw the reaction
    assert!(
        sim.state.walls[0].force.norm() < 1e-9,
        "wall force after separation"
    );
}

fn wall_rebound<M: dem_engine::contact::ContactModel>(model: M, v: f64, dt: f64) -> f64 {
    let mut p = Particles::default();
    let id = p.add_sphere(Vector3::new(0.0, 0.0, R + 1e-7), R, RHO);
    p.set_velocity(id, Vector3::new(0.0, 0.0, -v), Vector3::zeros());
    let mut sim = Simulation::new(model, params(dt), p).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    let imp = run_impact(&mut sim, 0, 1_000_000, |s| {
        R - s.state.particles.position(0).z
    });
    imp.v_out.z / v
}

/// Chung & Ooi test 3: coefficient of restitution sweep. The linear spring-dashpot reproduces
/// e exactly (analytic damping); Hertz with the LIGGGHTS restitution damping reproduces it to
/// within the accuracy of that closed-form β(e) (measured deviations are printed).
#[test]
fn restitution_sweep() {
    let m = mass();
    let kn = 1e7;
    let tc_lin = std::f64::consts::PI * (m / kn).sqrt();
    for &e in &[0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let lin = wall_rebound(
            LinearSpringDashpot::linear(kn, 0.0, e, 0.0),
            1.0,
            tc_lin / 2000.0,
        );
        let hz = wall_rebound(HertzMindlin::material(E, NU, e, 0.0), 3.9, 2e-8);
        println!("e = {e:.2}: linear {lin:.5}, Hertz {hz:.5}");
        assert!(
            (lin - e).abs() < 0.005 * e.max(0.1),
            "linear e {lin} vs {e}"
        );
        assert!((hz - e).abs() < 0.05, "hertz e {hz} vs {e}");
    }
    // Hertz with Tsuji-type damping: restitution independent of impact speed
    let model = HertzMindlin::material(E, NU, 0.5, 0.0);
    let e1 = wall_rebound(model.clone(), 0.5, 4e-8);
    let e2 = wall_rebound(model, 5.0, 2e-8);
    println!("Hertz e(0.5 m/s) = {e1:.5}, e(5 m/s) = {e2:.5}");
    assert!((e1 - e2).abs() < 2e-3);
}

/// Oblique frictional impact on a wall (Chung & Ooi tests 5–6 behaviour). For incidence
/// tanθ = v_t/v_n above the gross-sliding limit 7/2 μ (1+e), rigid-body theory gives
/// v_t' = v_t − μ(1+e) v_n and ω' = −5/2 μ (1+e) v_n / R; below it the contact sticks and
/// the rebound spin reverses its trend (tangential restitution of the contact point < 1).
#[test]
fn oblique_impact_sliding_regime_and_rebound_angle() {
    let mu = 0.3;
    let e = 1.0;
    let v = 5.0;
    let limit = 3.5 * mu * (1.0 + e);
    let mut prev_ratio = f64::NEG_INFINITY;
    for deg in [5.0f64, 15.0, 30.0, 45.0, 60.0, 70.0, 80.0] {
        let th = deg.to_radians();
        let (vt, vn) = (v * th.sin(), v * th.cos());
        let mut p = Particles::default();
        let id = p.add_sphere(Vector3::new(0.0, 0.0, R + 1e-7), R, RHO);
        p.set_velocity(id, Vector3::new(vt, 0.0, -vn), Vector3::zeros());
        let mut sim =
            Simulation::new(HertzMindlin::material(E, NU, e, mu), params(1e-8), p).unwrap();
        sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
        let imp = run_impact(&mut sim, 0, 1_000_000, |s| {
            R - s.state.particles.position(0).z
        });
        let ratio = imp.v_out.x / vt;
        let rebound = (imp.v_out.x / imp.v_out.z).atan().to_degrees();
        let spin = imp.w_out.y * R / vn; // normalised ω' R / v_n
        // Chung & Ooi's normalised contact-point velocities Ψ = 2 v_ct / (μ (1+e) v_n)
        let psi1 = 2.0 * vt / (mu * (1.0 + e) * vn);
        let psi2 = 2.0 * (imp.v_out.x - imp.w_out.y * R) / (mu * (1.0 + e) * vn);
        println!(
            "θ = {deg:>4.1}°: v_t'/v_t = {ratio:.4}, rebound angle {rebound:.2}°, ω'R/v_n = {spin:.4}, Ψ1 = {psi1:.3}, Ψ2 = {psi2:.3}"
        );
        assert!(rel(imp.v_out.z, vn) < 2e-3, "normal restitution");
        if th.tan() > limit * 1.05 {
            let ratio_th = 1.0 - mu * (1.0 + e) * vn / vt;
            let spin_th = 2.5 * mu * (1.0 + e);
            assert!(
                (ratio - ratio_th).abs() < 0.01,
                "sliding v_t ratio {ratio} vs {ratio_th}"
            );
            assert!(rel(spin, spin_th) < 0.01, "spin {spin} vs {spin_th}");
            assert!(
                (psi2 - (psi1 - 7.0)).abs() < 0.02 * psi1,
                "Ψ2 = Ψ1 − 7 in gross sliding"
            );
        } else {
            // sticking (Mindlin compliance, Maw et al.): the contact-point velocity may reverse;
            // its magnitude stays within 5 % of the incoming one (the LIGGGHTS total-
            // displacement form k_t(δ)·ξ is not exactly energy-consistent) and above the
            // gross-sliding bound
            assert!(
                psi2.abs() <= psi1 * 1.05 && psi2 >= psi1 - 7.0 - 1e-3,
                "Ψ2 = {psi2}"
            );
        }
        // kinetic energy never grows (friction only dissipates; the normal law is elastic)
        let m = mass();
        let ke_out =
            0.5 * m * imp.v_out.norm_squared() + 0.5 * 0.4 * m * R * R * imp.w_out.norm_squared();
        assert!(ke_out <= 0.5 * m * v * v * (1.0 + 1e-4));
        if th.tan() > limit * 1.05 {
            assert!(
                ratio > prev_ratio,
                "tangential restitution grows with incidence in sliding"
            );
        }
        prev_ratio = ratio;
    }
}
