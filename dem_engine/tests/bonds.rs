//! Parallel bonds: breakage in tension, shear and twist at the loads of the PFC formulas;
//! a bonded cantilever against the analytic (discrete Timoshenko) bond beam.

mod common;
use common::*;
use dem_engine::bond::{BondParams, BreakMode};
use dem_engine::contact::LinearSpringDashpot;
use dem_engine::{Particles, Simulation, Vector3};

const R: f64 = 1e-3;
const RHO: f64 = 2700.0;

fn bonded_pair(
    v: Vector3<f64>,
    w: Vector3<f64>,
    bp: BondParams,
) -> Simulation<LinearSpringDashpot> {
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::zeros(), R, RHO);
    let b = p.add_sphere(Vector3::new(2.0 * R, 0.0, 0.0), R, RHO);
    p.fix(a);
    p.fix(b);
    p.set_velocity(b, v, w);
    let mut sim = Simulation::new(
        LinearSpringDashpot::linear(1e3, 0.0, 1.0, 0.0),
        params(1e-6),
        p,
    )
    .unwrap();
    let k = sim.add_bond_type(bp);
    sim.add_bond(0, 1, k).unwrap();
    sim
}

fn run_to_break(sim: &mut Simulation<LinearSpringDashpot>) -> dem_engine::bond::BondBreak {
    for _ in 0..1_000_000 {
        sim.step().unwrap();
        if let Some(b) = sim.state.broken_bonds.first() {
            assert!(sim.state.bonds.is_empty());
            return *b;
        }
    }
    panic!("bond did not break");
}

const BP: BondParams = BondParams {
    kn: 1e12,
    ks: 4e11,
    sigma_c: 1e6,
    tau_c: 1.5e6,
    radius_mult: 1.0,
    moments: true,
};

#[test]
fn bond_breaks_in_tension_at_sigma_c_area() {
    let mut sim = bonded_pair(Vector3::new(1e-4, 0.0, 0.0), Vector3::zeros(), BP);
    let (a, _, _) = BP.section(R, R);
    let br = run_to_break(&mut sim);
    println!(
        "tension: broke at F = {:.6} N, σ_c A = {:.6} N, t = {:.4e} s",
        -br.fn_,
        BP.sigma_c * a,
        br.time
    );
    assert_eq!(br.mode, BreakMode::Tension);
    assert!(rel(-br.fn_, BP.sigma_c * a) < 1e-3);
    // and the time is the one of the linear spring: F = kn A v t
    assert!(rel(br.time, BP.sigma_c / (BP.kn * 1e-4)) < 2e-3);
}

#[test]
fn bond_breaks_in_shear_at_tau_c_area() {
    let mut sim = bonded_pair(Vector3::new(0.0, 1e-4, 0.0), Vector3::zeros(), BP);
    let (a, _, _) = BP.section(R, R);
    let br = run_to_break(&mut sim);
    println!(
        "shear: broke at Fs = {:.6} N, τ_c A = {:.6} N",
        br.fs,
        BP.tau_c * a
    );
    assert_eq!(br.mode, BreakMode::Shear);
    assert!(rel(br.fs, BP.tau_c * a) < 2e-3);
}

#[test]
fn bond_breaks_in_twist_at_tau_c_j_over_r() {
    let mut sim = bonded_pair(Vector3::zeros(), Vector3::new(1e-1, 0.0, 0.0), BP);
    let (_, _, j) = BP.section(R, R);
    let br = run_to_break(&mut sim);
    let mt = BP.tau_c * j / R;
    println!(
        "twist: broke at Mt = {:.6e} N·m, τ_c J / R = {:.6e} N·m",
        br.mt, mt
    );
    assert_eq!(br.mode, BreakMode::Shear);
    assert!(rel(br.mt, mt) < 2e-3);
}

#[test]
fn contact_bond_carries_no_moment() {
    let cb = BondParams {
        moments: false,
        ..BP
    };
    let mut sim = bonded_pair(Vector3::zeros(), Vector3::new(1e-1, 0.0, 0.0), cb);
    sim.run(2000).unwrap();
    assert_eq!(
        sim.state.bonds.len(),
        1,
        "pure twist never breaks a contact bond"
    );
    assert_eq!(sim.state.bonds[0].mt, 0.0);
    assert!(sim.state.bonds[0].mb.norm() == 0.0);
}

/// Cantilever of 11 bonded spheres, clamped at sphere 0, tip load P. Static deflection vs
/// the exact discrete bond-beam solution (each bond: rotation M/(k̄n I), shear slip
/// V/(k̄s A) at the contact point half-way between the centres); equals Timoshenko's
/// P L³/(3EI) + P L/(κGA) with EI = k̄n I L₀, κGA = k̄s A L₀ up to the −m/12 term.
#[test]
fn bonded_cantilever_deflects_as_bond_beam() {
    let nb = 10usize;
    let l0 = 2.0 * R;
    let mut p = Particles::default();
    for k in 0..=nb {
        p.add_sphere(Vector3::new(k as f64 * l0, 0.0, 0.0), R, RHO);
    }
    p.fix(0);
    let pload = 0.01;
    let tip = p.idx(nb as u32);
    p.ext_force[tip] = Vector3::new(0.0, 0.0, -pload);
    let bp = BondParams {
        sigma_c: 1e12,
        tau_c: 1e12,
        ..BP
    };
    let mut prm = params(1.0);
    prm.dt = None;
    let mut sim = Simulation::new(LinearSpringDashpot::linear(1e3, 0.0, 1.0, 0.0), prm, p).unwrap();
    let k = sim.add_bond_type(bp);
    for i in 0..nb as u32 {
        sim.add_bond(i, i + 1, k).unwrap();
    }
    // critical damping of the first bending mode
    let (a, ii, _) = bp.section(R, R);
    let ei = bp.kn * ii * l0;
    let m = sim.state.particles.mass[0];
    let len = nb as f64 * l0;
    let w1 = 3.516 * (ei / (m / l0 * len.powi(4))).sqrt();
    let mut prm = sim.params().clone();
    prm.viscous_damping = 2.0 * w1;
    let mut sim2 = Simulation::new(sim.model.clone(), prm, sim.state.particles.clone()).unwrap();
    let k = sim2.add_bond_type(bp);
    for i in 0..nb as u32 {
        sim2.add_bond(i, i + 1, k).unwrap();
    }
    sim2.advance(40.0 / w1).unwrap();
    let w_dem = -sim2.state.particles.position(nb as u32).z;
    // exact discrete solution
    let (mut th, mut w) = (0.0f64, 0.0f64);
    for b in 0..nb {
        let mom = pload * (nb as f64 - b as f64 - 0.5) * l0;
        let th1 = th + mom / (bp.kn * ii);
        w += 0.5 * l0 * (th + th1) + pload / (bp.ks * a);
        th = th1;
    }
    let timo = pload * len.powi(3) / (3.0 * ei) + pload * len / (bp.ks * a * l0);
    println!(
        "tip deflection DEM {w_dem:.6e} m, bond beam {w:.6e} m (rel {:.2e}), Timoshenko {timo:.6e} m; {} steps of {:.2e} s",
        rel(w_dem, w),
        sim2.state.steps,
        sim2.dt()
    );
    assert!(rel(w_dem, w) < 0.02);
    assert!(rel(w, timo) < 0.01);
}
