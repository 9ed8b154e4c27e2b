//! Burgers contact: creep compliance, complex modulus (seed 000 eqs. 2–4) and the
//! continuum → contact conversion K = E·L on a simple-cubic specimen.

mod common;
use common::*;
use dem_engine::contact::{Burgers, BurgersElement};
use dem_engine::{Particles, Simulation, Vector3};

const R: f64 = 0.002;
const RHO: f64 = 2700.0;

/// Sphere 1 pushed by a constant force F against fixed sphere 0: overlap = F·J_c(t) with
/// the contact compliance J_c of K = E·L, C = η·L (L = 2R).
#[test]
fn creep_under_constant_force_matches_compliance() {
    let el = BurgersElement::SEED_000;
    let l = 2.0 * R;
    let ec = el.scaled(l);
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::zeros(), R, RHO);
    let d0 = 1e-9;
    let b = p.add_sphere(Vector3::new(2.0 * R - d0, 0.0, 0.0), R, RHO);
    p.fix(a);
    let f = 0.1;
    let ib = p.idx(b);
    p.ext_force[ib] = Vector3::new(-f, 0.0, 0.0);
    let m = p.mass[p.idx(b)];
    let w = (ec.km / m).sqrt();
    let mut prm = params(1.0);
    prm.dt = None;
    prm.viscous_damping = w; // kills the Maxwell-spring/mass oscillation within ~0.1 ms
    let mut sim = Simulation::new(Burgers::new(el, 0.35), prm, p).unwrap();
    println!(
        "critical dt {:.3e} s, dt {:.3e} s (explicit; seed 000 used 5e-5 s implicitly)",
        sim.critical_dt(),
        sim.dt()
    );
    let mut worst = 0.0f64;
    for &t in &[0.005, 0.01, 0.02, 0.05, 0.1, 0.2] {
        sim.advance(t - sim.state.time).unwrap();
        let p = &sim.state.particles;
        let ov = 2.0 * R - (p.position(b) - p.position(a)).norm() - d0;
        let th = f * ec.creep_compliance(t);
        println!(
            "t = {t:.3} s: overlap {ov:.5e} m, F·J(t) {th:.5e} m, rel {:.2e}",
            rel(ov, th)
        );
        worst = worst.max(rel(ov, th));
    }
    assert!(worst < 0.005, "creep error {worst}");
}

/// Prescribed sinusoidal compression u = a sin ωt: steady-state force amplitude / a and
/// phase vs |E*| = 1/|D*| and φ = atan(D''/D') of seed 000 eqs. 2–4 (continuum values,
/// contact values divided by L).
#[test]
fn complex_modulus_matches_seed_eqs_2_to_4() {
    let el = BurgersElement::SEED_000;
    let l = 2.0 * R;
    for &hz in &[0.1, 1.0, 5.0, 10.0, 25.0] {
        let w = 2.0 * std::f64::consts::PI * hz;
        let period = 1.0 / hz;
        let nper = 2000usize;
        let dt = period / nper as f64;
        let amp = 1e-7;
        let mut p = Particles::default();
        let a = p.add_sphere(Vector3::zeros(), R, RHO);
        let b = p.add_sphere(Vector3::new(2.0 * R - 1e-6, 0.0, 0.0), R, RHO);
        p.fix(a);
        p.fix(b);
        let mut sim = Simulation::new(Burgers::new(el, 0.35), params(dt), p).unwrap();
        // run past the transient (slowest relaxation time 0.17 s), then fit one+ periods
        let t_fit = (2.5f64).max(2.0 * period);
        let n_fit_start = (t_fit / dt).ceil() as usize;
        let n_total = n_fit_start + 2 * nper;
        let (mut ss, mut sc, mut s1, mut fs, mut fc, mut f1) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut scc, mut ssc) = (0.0, 0.0);
        for k in 0..n_total {
            let t_mid = (k as f64 + 0.5) * dt;
            sim.state.particles.set_velocity(
                b,
                Vector3::new(-amp * w * (w * t_mid).cos(), 0.0, 0.0),
                Vector3::zeros(),
            );
            sim.step().unwrap();
            if k >= n_fit_start {
                let t = (k + 1) as f64 * dt;
                let pp = &sim.state.particles;
                let fx = pp.force[pp.idx(b)].x; // compression force on b
                let (s, c) = ((w * t).sin(), (w * t).cos());
                ss += s * s;
                sc += s * c;
                s1 += s;
                scc += c * c;
                ssc += c;
                fs += fx * s;
                fc += fx * c;
                f1 += fx;
            }
        }
        // least squares F ≈ A sin + B cos + C (normal equations, 3×3)
        let nn = (n_total - n_fit_start) as f64;
        let mtx = nalgebra::Matrix3::new(ss, sc, s1, sc, scc, ssc, s1, ssc, nn);
        let rhs = nalgebra::Vector3::new(fs, fc, f1);
        let x = mtx.lu().solve(&rhs).unwrap();
        let k_abs = (x[0] * x[0] + x[1] * x[1]).sqrt() / amp;
        let phase = x[1].atan2(x[0]);
        let (d1, d2) = el.complex_compliance(w);
        let e_star = 1.0 / (d1 * d1 + d2 * d2).sqrt();
        let phi = (d2 / d1).atan();
        println!(
            "{hz:>5.1} Hz: |E*| DEM {:.5e} Pa, eqs 2-4 {:.5e} Pa (rel {:.2e}); phase DEM {:.3}°, eqs {:.3}°",
            k_abs / l,
            e_star,
            rel(k_abs / l, e_star),
            phase.to_degrees(),
            phi.to_degrees()
        );
        assert!(rel(k_abs / l, e_star) < 0.01, "|E*| at {hz} Hz");
        assert!(rel(phase, phi) < 0.01, "phase at {hz} Hz");
    }
}

/// Simple-cubic specimen (3 × 3 × 4 spheres, spacing L = 2R) of Burgers contacts under a
/// constant uniaxial stress σ: macroscopic creep strain = σ·J(t) of the *continuum* values,
/// which checks the conversion K = E·L, C = η·L.
#[test]
fn simple_cubic_specimen_creep_equals_continuum_compliance() {
    let el = BurgersElement::SEED_000;
    let l = 2.0 * R;
    let nz = 4;
    let d0 = 1e-9; // tiny initial overlap so the contacts exist
    let s = l - d0;
    let mut p = Particles::default();
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for k in 0..nz {
        for j in 0..3 {
            for i in 0..3 {
                let id = p.add_sphere(
                    Vector3::new(i as f64 * s, j as f64 * s, k as f64 * s),
                    R,
                    RHO,
                );
                if k == 0 {
                    bottom.push(id);
                }
                if k == nz - 1 {
                    top.push(id);
                }
            }
        }
    }
    let sigma = 2e4; // Pa
    for &id in &bottom {
        p.fix(id);
    }
    for &id in &top {
        let i = p.idx(id);
        p.ext_force[i] = Vector3::new(0.0, 0.0, -sigma * l * l);
    }
    let m = p.mass[0];
    let mut prm = params(1.0);
    prm.dt = None;
    prm.viscous_damping = (el.km * l / m).sqrt();
    let mut sim = Simulation::new(Burgers::new(el, 0.35), prm, p).unwrap();
    let h0 = (nz - 1) as f64 * s;
    let z_top = |sim: &Simulation<Burgers>| {
        top.iter()
            .map(|&id| sim.state.particles.position(id).z)
            .sum::<f64>()
            / top.len() as f64
    };
    let mut worst = 0.0f64;
    for &t in &[0.01, 0.05, 0.1] {
        sim.advance(t - sim.state.time).unwrap();
        let eps = (h0 - z_top(&sim)) / ((nz - 1) as f64 * l);
        let th = sigma * el.creep_compliance(t);
        println!(
            "t = {t:.2} s: strain {eps:.5e}, σ J(t) {th:.5e}, rel {:.2e}",
            rel(eps, th)
        );
        worst = worst.max(rel(eps, th));
    }
    assert!(worst < 0.005, "specimen creep {worst}");
}

/// Shear creep: sphere 1 pressed against fixed sphere 0 by a constant normal force and
/// pushed sideways by a constant tangential force (its rotation locked, so the contact point
/// moves with its centre; no friction limit): tangential displacement = F_t·J_s(t) with the
/// shear element `K_s = K·L/(2(1+ν))` (normal → shear through ν).
#[test]
fn shear_creep_under_constant_tangential_force_matches_compliance() {
    let el = BurgersElement::SEED_000;
    let nu = 0.35;
    let l = 2.0 * R;
    let es = el.scaled(l / (2.0 * (1.0 + nu)));
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::zeros(), R, RHO);
    let d0 = 1e-9;
    let b = p.add_sphere(Vector3::new(2.0 * R - d0, 0.0, 0.0), R, RHO);
    p.fix(a);
    let (fnrm, ft) = (0.1, 0.05);
    let ib = p.idx(b);
    p.ext_force[ib] = Vector3::new(-fnrm, ft, 0.0);
    p.inv_inertia[ib] = 0.0; // no rotation: the contact point moves with the centre
    let m = p.mass[ib];
    let mut prm = params(1.0);
    prm.dt = None;
    // as in the normal test (kills the Maxwell-spring/mass ringing); the damping force
    // c·m·v on the creeping sphere is what remains of the error (3e-3 at 5 ms, 1.6e-4 at 0.2 s)
    prm.viscous_damping = (el.scaled(l).km / m).sqrt();
    let mut sim = Simulation::new(Burgers::new(el, nu), prm, p).unwrap();
    let mut worst = 0.0f64;
    for &t in &[0.005, 0.01, 0.02, 0.05, 0.1, 0.2] {
        sim.advance(t - sim.state.time).unwrap();
        let p = &sim.state.particles;
        let uy = p.position(b).y - p.position(a).y;
        let th = ft * es.creep_compliance(t);
        println!(
            "t = {t:.3} s: tangential displacement {uy:.5e} m, F_t·J_s(t) {th:.5e} m, rel {:.2e}",
            rel(uy, th)
        );
        worst = worst.max(rel(uy, th));
    }
    assert!(worst < 0.005, "shear creep error {worst}");
}
