//! Clumps: mass properties of overlapping spheres; free tumbling conserves energy and
//! angular momentum.

mod common;
use common::*;
use dem_engine::clump::mass_properties;
use dem_engine::contact::HertzMindlin;
use dem_engine::{Particles, Simulation, Vector3};

/// Exact (1-D quadrature of disks) mass, centre and inertia of two spheres of radius 1 at
/// z = 0 and z = d, density 1.
fn two_sphere_exact(d: f64) -> (f64, f64, f64, f64) {
    let n = 200_000;
    let (z0, z1) = (-1.0, d + 1.0);
    let h = (z1 - z0) / n as f64;
    let (mut m, mut mz, mut iax, mut iperp0) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        let z = z0 + (k as f64 + 0.5) * h;
        let r2a = (1.0 - z * z).max(0.0);
        let r2b = (1.0 - (z - d) * (z - d)).max(0.0);
        let r2 = r2a.max(r2b);
        let dm = std::f64::consts::PI * r2 * h;
        m += dm;
        mz += z * dm;
        iax += 0.5 * r2 * dm;
        iperp0 += (0.25 * r2 + z * z) * dm;
    }
    let zc = mz / m;
    (m, zc, iax, iperp0 - m * zc * zc)
}

#[test]
fn overlapping_spheres_mass_properties_vs_exact() {
    let d = 1.0; // overlap of one radius
    let (m, zc, iax, iperp) = two_sphere_exact(d);
    // analytic volume check of the quadrature: 2 spheres − lens
    let lens = std::f64::consts::PI * (4.0 + d) * (2.0 - d).powi(2) / 12.0;
    assert!(rel(m, 2.0 * 4.0 / 3.0 * std::f64::consts::PI - lens) < 1e-8);
    let c = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.0, 0.0, d)];
    for &res in &[40usize, 80, 160] {
        let mp = mass_properties(&c, &[1.0, 1.0], 1.0, res);
        let e = [
            rel(mp.mass, m),
            (mp.com.z - zc).abs(),
            rel(mp.inertia[(2, 2)], iax),
            rel(mp.inertia[(0, 0)], iperp),
        ];
        println!(
            "resolution {res}: mass {:.2e}, com {:.2e}, I_axis {:.2e}, I_perp {:.2e}",
            e[0], e[1], e[2], e[3]
        );
        if res >= 80 {
            assert!(
                e.iter().all(|&x| x < 3e-3),
                "sampling error too large at {res}: {e:?}"
            );
        }
        assert!(mp.inertia[(0, 1)].abs() < 1e-3 * iperp, "off-diagonal");
    }
    // non-overlapping: exact by the parallel-axis theorem
    let c2 = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 3.0)];
    let mp = mass_properties(&c2, &[1.0, 1.0], 1.0, 10);
    let ms = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(rel(mp.mass, 2.0 * ms) < 1e-14);
    assert!(rel(mp.inertia[(0, 0)], 2.0 * (0.4 * ms + ms * 1.5 * 1.5)) < 1e-14);
}

#[test]
fn free_tumbling_clump_conserves_energy_and_angular_momentum() {
    let mut sim = Simulation::new(
        HertzMindlin::material(1e7, 0.3, 0.5, 0.5),
        params(1e-5),
        Particles::default(),
    )
    .unwrap();
    let r = 1e-3;
    let centers = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.2e-3, 0.0, 0.0),
        Vector3::new(0.0, 0.8e-3, 0.3e-3),
    ];
    let ci = sim
        .add_clump(&centers, &[r, 0.8 * r, 0.6 * r], 2500.0, 60)
        .unwrap();
    {
        let c = &mut sim.state.clumps[ci];
        c.vel = Vector3::new(0.1, -0.05, 0.2);
        // spin mostly about the intermediate principal axis: the Dzhanibekov case
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| c.inertia[a].total_cmp(&c.inertia[b]));
        let mut wb = Vector3::repeat(4.0);
        wb[idx[1]] = 400.0;
        let w = c.q.transform_vector(&wb);
        c.set_omega(&w);
    }
    sim.step().unwrap();
    let c0 = sim.state.clumps[ci].clone();
    let t0 = sim.state.time;
    let (l0, e0) = (c0.ang_mom, c0.kinetic_energy());
    let mut worst_e = 0.0f64;
    let mut flips = 0;
    let mid = {
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| c0.inertia[a].total_cmp(&c0.inertia[b]));
        idx[1]
    };
    let mut last_sign = 1.0;
    for _ in 0..200 {
        sim.run(500).unwrap();
        let c = &sim.state.clumps[ci];
        worst_e = worst_e.max(rel(c.kinetic_energy(), e0));
        let wb = c.q.inverse_transform_vector(&c.omega());
        if wb[mid].signum() != last_sign {
            flips += 1;
            last_sign = wb[mid].signum();
        }
        // members follow the body
        let p = &sim.state.particles;
        let m0 = p.position(c.members[0]);
        assert!((m0 - c.member_pos(0)).norm() < 1e-15);
    }
    let c = &sim.state.clumps[ci];
    let dl = (c.ang_mom - l0).norm() / l0.norm();
    println!(
        "1e5 steps: |ΔL|/|L| = {dl:.2e}, max |ΔE|/E = {worst_e:.2e}, intermediate-axis flips {flips}"
    );
    assert!(dl < 1e-10, "round-off level only");
    assert!(worst_e < 1e-5);
    assert!(flips >= 2, "the intermediate-axis instability must show up");
    // centre of mass moves uniformly (no gravity)
    let t = sim.state.time - t0;
    assert!(
        (c.pos - (c0.pos + c0.vel * t)).norm() < 1e-12,
        "{:?}",
        c.pos - (c0.pos + c0.vel * t)
    );
}

#[test]
fn clump_falls_under_gravity_conserving_energy() {
    let mut prm = params(1e-5);
    prm.gravity = Vector3::new(0.0, 0.0, -9.81);
    let mut sim = Simulation::new(
        HertzMindlin::material(1e7, 0.3, 0.5, 0.5),
        prm,
        Particles::default(),
    )
    .unwrap();
    let centers = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.5e-3, 0.0, 0.0)];
    let ci = sim.add_clump(&centers, &[1e-3, 1e-3], 2500.0, 60).unwrap();
    sim.state.clumps[ci].set_omega(&Vector3::new(10.0, 20.0, 30.0));
    sim.step().unwrap();
    let e0 = sim.energy().total();
    sim.run(10_000).unwrap();
    let e1 = sim.energy().total();
    println!("energy {e0:.6e} → {e1:.6e}");
    assert!((e1 - e0).abs() < 1e-9 * sim.energy().translational.max(1e-12) + 1e-12);
}
