//! Regular lattices with normal and shear springs under homogeneous uniaxial strain:
//! C11, C12 from the contact forces of an interior sphere → uniaxial (100) modulus
//! E = (C11 − C12)(C11 + 2 C12)/(C11 + C12) and Poisson ratio ν = C12/(C11 + C12), vs the
//! closed-form affine values (exact for Bravais lattices: every sphere is a centre of
//! symmetry, so there is no non-affine relaxation and no particle spin).

mod common;
use common::*;
use dem_engine::contact::LinearSpringDashpot;
use dem_engine::{Particles, Simulation, Vector3};

const KN: f64 = 1e5;
const KT: f64 = 4e4;

/// Affine closed form: σ_ij = (1/(2V)) Σ_c s n_j [k_n ε s n_x² n_i + k_t ε s (n_x δ_ix − n_x² n_i)]
/// (compression positive) for unit compressive strain ε along x.
fn affine(dirs: &[Vector3<f64>], s: f64, vol: f64) -> (f64, f64) {
    let mut c = [0.0; 3];
    for n in dirs {
        for i in 0..3 {
            let ex = if i == 0 { 1.0 } else { 0.0 };
            let f = KN * s * n.x * n.x * n[i] + KT * s * (n.x * ex - n.x * n.x * n[i]);
            c[i] += f * s * n[i];
        }
    }
    (c[0] / (2.0 * vol), c[1] / (2.0 * vol))
}

fn e_nu(c11: f64, c12: f64) -> (f64, f64) {
    (
        (c11 - c12) * (c11 + 2.0 * c12) / (c11 + c12),
        c12 / (c11 + c12),
    )
}

/// Build the lattice (points), drive it affinely to strain `eps` along x, return (C11, C12).
fn simulate(points: &[Vector3<f64>], s: f64, vol: f64) -> (f64, f64) {
    let r = 0.5 * s * (1.0 + 1e-9); // a hair of initial overlap so the contacts exist
    let mut p = Particles::default();
    for x in points {
        p.add_sphere(*x, r, 2500.0);
    }
    let c = points.iter().fold(Vector3::zeros(), |a, b| a + b) / points.len() as f64;
    let centre = (0..points.len())
        .min_by(|&a, &b| (points[a] - c).norm().total_cmp(&(points[b] - c).norm()))
        .unwrap() as u32;
    let xc = points[centre as usize];
    let eps_rate = 1.0; // 1/s
    let eps = 1e-5;
    let nsteps = 1000;
    let dt = eps / eps_rate / nsteps as f64;
    for (g, x) in points.iter().enumerate() {
        p.fix(g as u32);
        p.set_velocity(
            g as u32,
            Vector3::new(-eps_rate * (x.x - xc.x), 0.0, 0.0),
            Vector3::zeros(),
        );
    }
    let mut sim =
        Simulation::new(LinearSpringDashpot::linear(KN, KT, 1.0, 1e6), params(dt), p).unwrap();
    let stress = |sim: &Simulation<LinearSpringDashpot>| {
        let mut sg = [0.0; 3];
        let mut n = 0;
        for cf in sim.contact_forces() {
            let (f, d) = if cf.i == centre {
                (cf.force, cf.normal * s)
            } else if cf.j == Some(centre) {
                (-cf.force, -cf.normal * s)
            } else {
                continue;
            };
            n += 1;
            for i in 0..3 {
                sg[i] -= f[i] * d[i] / (2.0 * vol);
            }
        }
        (sg, n)
    };
    sim.step().unwrap();
    let (s0, n0) = stress(&sim);
    sim.run(nsteps - 1).unwrap();
    let (s1, n1) = stress(&sim);
    assert_eq!(n0, n1);
    let de = eps * (nsteps - 1) as f64 / nsteps as f64;
    println!("  contacts of the centre sphere: {n1}");
    ((s1[0] - s0[0]) / de, (s1[1] - s0[1]) / de)
}

#[test]
fn simple_cubic_lattice_modulus_and_poisson_ratio() {
    let s = 2e-3;
    let mut pts = Vec::new();
    for k in 0..5 {
        for j in 0..5 {
            for i in 0..5 {
                pts.push(Vector3::new(i as f64, j as f64, k as f64) * s);
            }
        }
    }
    let dirs: Vec<_> = [Vector3::x(), Vector3::y(), Vector3::z()]
        .iter()
        .flat_map(|d| [*d, -*d])
        .collect();
    let vol = s * s * s;
    let (c11t, c12t) = affine(&dirs, s, vol);
    let (et, nut) = e_nu(c11t, c12t);
    assert!(
        rel(et, KN / s) < 1e-12 && nut.abs() < 1e-12,
        "SC closed form: E = kn/s, ν = 0"
    );
    let (c11, c12) = simulate(&pts, s, vol);
    let (e, nu) = e_nu(c11, c12);
    println!("SC : E = {e:.6e} Pa (affine {et:.6e}), ν = {nu:.3e} (affine {nut:.3e})");
    assert!(rel(e, et) < 0.01 && nu.abs() < 0.01);
}

#[test]
fn fcc_lattice_modulus_and_poisson_ratio() {
    let s = 2e-3; // nearest-neighbour distance
    let a = s * 2f64.sqrt();
    let basis = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.5, 0.5, 0.0),
        Vector3::new(0.5, 0.0, 0.5),
        Vector3::new(0.0, 0.5, 0.5),
    ];
    let mut pts = Vec::new();
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                for b in &basis {
                    pts.push((Vector3::new(i as f64, j as f64, k as f64) + b) * a);
                }
            }
        }
    }
    let mut dirs = Vec::new();
    for (p, q) in [(0, 1), (0, 2), (1, 2)] {
        for sp in [-1.0, 1.0] {
            for sq in [-1.0, 1.0] {
                let mut d = Vector3::zeros();
                d[p] = sp;
                d[q] = sq;
                dirs.push(d / 2f64.sqrt());
            }
        }
    }
    let vol = a * a * a / 4.0;
    let (c11t, c12t) = affine(&dirs, s, vol);
    let (et, nut) = e_nu(c11t, c12t);
    // with k_t = 0 the FCC central-force lattice has the Cauchy relation C12 = C44 = C11/2
    let (c11t0, c12t0) = {
        let mut c = [0.0; 2];
        for n in &dirs {
            c[0] += KN * s * s * n.x.powi(4);
            c[1] += KN * s * s * n.x * n.x * n.y * n.y;
        }
        (c[0] / (2.0 * vol), c[1] / (2.0 * vol))
    };
    assert!(rel(c12t0, 0.5 * c11t0) < 1e-12);
    let (c11, c12) = simulate(&pts, s, vol);
    let (e, nu) = e_nu(c11, c12);
    println!("FCC: C11 {c11:.6e} (affine {c11t:.6e}), C12 {c12:.6e} (affine {c12t:.6e})");
    println!("FCC: E = {e:.6e} Pa (affine {et:.6e}), ν = {nu:.5} (affine {nut:.5})");
    assert!(rel(e, et) < 0.01);
    assert!(rel(nu, nut) < 0.01);
}
