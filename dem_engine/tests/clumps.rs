//! Clumps: mass properties of overlapping spheres; free tumbling conserves energy and
//! angular momentum.

mod common;
use common::*;
use dem_engine::clump::mass_properties;
use dem_engine::contact::{ContactModel, HertzMindlin, LinearSpringDashpot};
use dem_engine::{Params, Particles, Simulation, Vector3, Wall};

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

/// Three unequal, partly overlapping spheres (an irregular aggregate-like clump) above a
/// floor, spinning.
fn dropped_clump(local: f64, viscous: f64) -> Simulation<HertzMindlin> {
    let prm = Params {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        dt: Some(2e-6),
        local_damping: local,
        viscous_damping: viscous,
        ..Params::default()
    };
    // restitution 1: the contact law dissipates nothing but friction
    let mut sim = Simulation::new(
        HertzMindlin::material(5e7, 0.3, 1.0, 0.5),
        prm,
        Particles::default(),
    )
    .unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    let z = 3e-3;
    let centers = [
        Vector3::new(0.0, 0.0, z),
        Vector3::new(1.3e-3, 0.2e-3, z + 0.3e-3),
        Vector3::new(0.3e-3, 0.9e-3, z - 0.2e-3),
    ];
    let ci = sim
        .add_clump(&centers, &[1e-3, 0.8e-3, 0.6e-3], 2700.0, 60)
        .unwrap();
    let c = &mut sim.state.clumps[ci];
    c.vel = Vector3::new(0.05, 0.0, -0.2);
    c.set_omega(&Vector3::new(30.0, -50.0, 20.0));
    sim
}

/// Energy above the final rest state is what the test watches; the total is recorded every
/// `every` steps.
fn energies(sim: &mut Simulation<HertzMindlin>, n: usize, every: u64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|_| {
            sim.run(every).unwrap();
            let e = sim.energy();
            (e.total(), e.translational + e.rotational)
        })
        .collect()
}

#[test]
fn local_damping_brings_a_dropped_clump_to_rest_with_monotone_energy() {
    for (local, viscous) in [(0.7, 0.0), (0.0, 200.0), (0.0, 0.0)] {
        let mut sim = dropped_clump(local, viscous);
        let e0 = sim.energy();
        let ev = energies(&mut sim, 300, 500); // 0.3 s
        let (e_end, k_end) = *ev.last().unwrap();
        let drop = e0.total() - e_end; // energy lost (J)
        let mut worst_rise = 0.0f64;
        let mut prev = e0.total();
        for &(e, _) in &ev {
            worst_rise = worst_rise.max(e - prev);
            prev = e;
        }
        let k0 = e0.translational + e0.rotational;
        let weight = sim.state.clumps[0].mass * 9.81;
        let floor = sim.state.walls[0].force.z;
        println!(
            "local {local}, viscous {viscous}: kinetic {k0:.3e} → {k_end:.3e} J, energy lost \
             {drop:.3e} J, largest rise between samples {:.1e} of it, floor/weight {:.6}",
            worst_rise / drop,
            -floor / weight
        );
        if local > 0.0 || viscous > 0.0 {
            assert!(k_end < 1e-9 * k0, "damped clump must come to rest");
            assert!(worst_rise <= 1e-6 * drop, "energy must decay monotonically");
            assert!(
                (-floor / weight - 1.0).abs() < 1e-4,
                "at rest the floor carries the weight"
            );
        } else {
            // control: without damping (restitution 1) it keeps bouncing and rocking
            assert!(k_end > 1e-3 * k0, "undamped clump must not be at rest");
        }
    }
}

#[test]
fn local_damping_of_a_free_clump_per_degree_of_freedom() {
    // PFC local damping on a free clump: translation under gravity and rotation under a
    // constant torque about a principal axis both accelerate at (1 − α) of the undamped
    // rate once moving (the first half kick starts from rest: sign(0) = 0, undamped)
    let alpha = 0.3;
    let (dt, n) = (1e-5, 1000u64);
    let prm = Params {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        dt: Some(dt),
        local_damping: alpha,
        ..Params::default()
    };
    let mut sim = Simulation::new(
        HertzMindlin::material(1e7, 0.3, 0.5, 0.5),
        prm,
        Particles::default(),
    )
    .unwrap();
    // symmetric about x: y is a principal axis
    let centers = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.5e-3, 0.0, 0.0)];
    let ci = sim.add_clump(&centers, &[1e-3, 1e-3], 2500.0, 60).unwrap();
    let t0 = 1e-9;
    let g0 = sim.state.clumps[ci].members[0];
    let i0 = sim.state.particles.idx(g0);
    sim.state.particles.ext_torque[i0] = Vector3::new(0.0, t0, 0.0);
    sim.run(n).unwrap();
    let c = &sim.state.clumps[ci];
    let eff = 0.5 * dt + (1.0 - alpha) * (n as f64 - 0.5) * dt;
    let vz = -9.81 * eff;
    let ly = t0 * eff;
    println!(
        "v_z {:.15e} (expected {vz:.15e}), L_y {:.15e} (expected {ly:.15e})",
        c.vel.z, c.ang_mom.y
    );
    assert!(rel(c.vel.z, vz) < 1e-12, "translation: {} vs {vz}", c.vel.z);
    assert!(
        rel(c.ang_mom.y, ly) < 1e-9,
        "rotation: {} vs {ly}",
        c.ang_mom.y
    );
    assert!(c.ang_mom.x.abs() < 1e-12 * ly && c.ang_mom.z.abs() < 1e-12 * ly);
}

#[test]
fn damping_changed_at_run_time_settle_then_load_undamped() {
    let mut a = dropped_clump(0.7, 0.0);
    a.run(20_000).unwrap();
    let settled = a.save_state();
    a.set_damping(0.0, 0.0).unwrap();
    assert_eq!(a.params().local_damping, 0.0);
    a.run(5_000).unwrap();
    // the same as a simulation created undamped from the settled state
    let mut b = dropped_clump(0.0, 0.0);
    b.restore_state(&settled);
    b.run(5_000).unwrap();
    let (ca, cb) = (&a.state.clumps[0], &b.state.clumps[0]);
    assert_eq!(ca.pos, cb.pos);
    assert_eq!(ca.vel, cb.vel);
    assert_eq!(ca.ang_mom, cb.ang_mom);
    // and not the same as staying damped
    let mut d = dropped_clump(0.7, 0.0);
    d.restore_state(&settled);
    d.run(5_000).unwrap();
    assert_ne!(d.state.clumps[0].vel, ca.vel);
    // bad values are refused and change nothing
    assert!(a.set_damping(-0.1, 0.0).is_err());
    assert!(a.set_damping(1.5, 0.0).is_err());
    assert!(a.set_damping(0.5, f64::NAN).is_err());
    assert!(a.set_damping(0.5, -1.0).is_err());
    assert_eq!(a.params().local_damping, 0.0);
    let bad = Params {
        local_damping: f64::NAN,
        ..Params::default()
    };
    assert!(
        Simulation::new(
            HertzMindlin::material(1e7, 0.3, 0.5, 0.5),
            bad,
            Particles::default()
        )
        .is_err()
    );
}

#[test]
fn clump_member_stable_dt_uses_the_clump_point_mass() {
    let r = 1e-3;
    let rho = 2700.0;
    let ms = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let model = LinearSpringDashpot::linear(1e4, 4e3, 0.5, 0.5);
    // a free sphere and a one-sphere clump: the same stand-in mass and critical dt
    let mut p = Particles::default();
    p.add_sphere(Vector3::zeros(), r, rho);
    let free = Simulation::new(model.clone(), params(1e-7), p).unwrap();
    let mut one = Simulation::new(model.clone(), params(1e-7), Particles::default()).unwrap();
    one.add_clump(&[Vector3::zeros()], &[r], rho, 60).unwrap();
    assert!(rel(one.critical_mass(0), ms) < 1e-12);
    assert!(rel(one.critical_dt(), free.critical_dt()) < 1e-12);
    // two touching equal spheres: clump mass 2 m, but a normal force on one member meets
    // 1/M + r²/J⊥ = (1/2 + 1/2.8)/m, i.e. a point mass of 7/6 m (tangential: larger)
    let mut two = Simulation::new(model.clone(), params(1e-7), Particles::default()).unwrap();
    let c = [Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)];
    two.add_clump(&c, &[r, r], rho, 60).unwrap();
    assert!(rel(two.state.clumps[0].mass, 2.0 * ms) < 1e-12);
    let mp = 1.0 / (0.5 + 1.0 / 2.8) * ms;
    for g in 0..2 {
        assert!(
            rel(two.critical_mass(g), mp) < 1e-12,
            "{} vs {mp}",
            two.critical_mass(g)
        );
    }
    let expect = model.critical_dt(r, mp);
    println!(
        "two-sphere clump: stand-in mass {:.4} m_sphere, critical dt {:.4e} s (clump mass \
         would give {:.4e} s)",
        two.critical_mass(0) / ms,
        two.critical_dt(),
        model.critical_dt(r, 2.0 * ms)
    );
    assert!(rel(two.critical_dt(), expect) < 1e-12);
    // a given dt between the two limits is refused
    let between = 0.5 * (expect + model.critical_dt(r, 2.0 * ms));
    assert!(two.set_dt(Some(between)).is_err());
    // a rod of three: the end members are the lightest points
    let mut rod = Simulation::new(model.clone(), params(1e-7), Particles::default()).unwrap();
    let c3 = [
        Vector3::new(-2.0 * r, 0.0, 0.0),
        Vector3::zeros(),
        Vector3::new(2.0 * r, 0.0, 0.0),
    ];
    rod.add_clump(&c3, &[r, r, r], rho, 60).unwrap();
    let jp = 3.0 * 0.4 + 2.0 * 4.0; // J⊥ / (m R²)
    let end = 1.0 / (1.0 / 3.0 + 4.0 / jp) * ms;
    assert!(rel(rod.critical_mass(0), end) < 1e-12);
    assert!(rel(rod.critical_mass(1), 3.0 * ms) < 1e-12);
    assert!(rel(rod.critical_dt(), model.critical_dt(r, end)) < 1e-12);
}

#[test]
fn clump_on_a_burgers_floor_settles_at_the_point_mass_dt() {
    // Burgers contacts of clump members: the law uses no mass in its force, the stable dt
    // uses the member's point mass; a damped two-sphere clump resting on a Burgers floor at
    // the default dt carries its weight
    use dem_engine::contact::{Burgers, BurgersElement};
    let (r, rho) = (2e-3, 2700.0);
    let ms = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let model = Burgers::new(BurgersElement::SEED_000, 0.35);
    let prm = Params {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        local_damping: 0.7,
        dt: Some(1e-7), // no particle yet; the default dt is set below
        ..Params::default()
    };
    let mut sim = Simulation::new(model.clone(), prm, Particles::default()).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    let c = [Vector3::new(0.0, 0.0, r), Vector3::new(2.0 * r, 0.0, r)];
    sim.add_clump(&c, &[r, r], rho, 60).unwrap();
    sim.set_dt(None).unwrap();
    let mp = ms / (0.5 + 1.0 / 2.8);
    assert!(rel(sim.critical_dt(), model.critical_dt(r, mp)) < 1e-12);
    sim.advance(0.05).unwrap();
    let weight = sim.state.clumps[0].mass * 9.81;
    let floor = -sim.state.walls[0].force.z;
    let v = sim.state.clumps[0].vel.norm();
    println!(
        "Burgers floor: dt {:.3e} s (point mass {:.4} m_sphere), floor/weight {:.6}, |v| {v:.2e} m/s",
        sim.dt(),
        mp / ms,
        floor / weight
    );
    assert!(
        (floor / weight - 1.0).abs() < 1e-3,
        "floor carries the weight"
    );
    assert!(v < 1e-4, "at rest but for the creep");
}

#[test]
fn a_member_of_a_clump_that_does_not_exist_is_refused_not_indexed() {
    // A state edited by hand (members marked before their clump is pushed, or a clump
    // removed) used to panic with an index out of bounds in the time-step update.
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::new(0.0, 0.0, 0.002), 0.002, 2700.0);
    p.add_sphere(Vector3::new(0.01, 0.0, 0.002), 0.002, 2700.0);
    let model = HertzMindlin::material(5e7, 0.3, 0.5, 0.5);
    let mut sim = Simulation::new(model, Params::default(), p).unwrap();
    let i = sim.state.particles.idx(a);
    sim.state.particles.body[i] = 0;
    let err = sim.update_dt().unwrap_err().to_string();
    assert!(
        err.contains(&format!("particle {a}")) && err.contains("clump 0"),
        "{err}"
    );
}

/// `n` clumps of one to four spheres (radius 1 mm, some overlapping, density 2700) on a
/// grid, lifted 2 mm above a floor, as (centres, radii).
fn clump_set(n: usize) -> Vec<(Vec<Vector3<f64>>, Vec<f64>)> {
    let r = 1e-3;
    (0..n)
        .map(|k| {
            let base = Vector3::new(
                (k % 10) as f64 * 6e-3,
                ((k / 10) % 10) as f64 * 6e-3,
                2e-3 + (k / 100) as f64 * 6e-3,
            );
            let m = 1 + k % 4;
            let c: Vec<Vector3<f64>> = (0..m)
                .map(|j| base + Vector3::new(j as f64 * 1.5e-3, (j % 2) as f64 * 0.7e-3, 0.0))
                .collect();
            (c, vec![r; m])
        })
        .collect()
}

fn clump_sim() -> Simulation<HertzMindlin> {
    let mut p = Particles::default();
    p.add_sphere(Vector3::new(0.03, 0.03, 0.02), 1e-3, 2700.0);
    let prm = Params {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        ..Params::default()
    };
    let mut sim = Simulation::new(HertzMindlin::material(5e7, 0.3, 0.5, 0.5), prm, p).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    sim
}

#[test]
fn add_clumps_in_one_batch_is_bitwise_adding_them_one_by_one() {
    let set = clump_set(60);
    let mut one = clump_sim();
    for (c, r) in &set {
        one.add_clump(c, r, 2700.0, 40).unwrap();
    }
    let mut batch = clump_sim();
    let range = batch
        .add_clumps(set.iter().map(|(c, r)| (&c[..], &r[..])), 2700.0, 40)
        .unwrap();
    assert_eq!(range, 0..60);
    assert_eq!(
        batch.state.particles.len(),
        1 + set.iter().map(|s| s.1.len()).sum::<usize>()
    );
    let json = |s: &Simulation<HertzMindlin>| serde_json::to_string(&s.state).unwrap();
    assert_eq!(json(&one), json(&batch));
    assert_eq!(one.dt().to_bits(), batch.dt().to_bits());
    assert_eq!(one.critical_dt().to_bits(), batch.critical_dt().to_bits());
    // and they fall onto the floor identically
    one.advance(2e-3).unwrap();
    batch.advance(2e-3).unwrap();
    assert!(
        one.state.clumps.iter().any(|c| c.vel.norm() > 1e-3),
        "nothing moved"
    );
    assert_eq!(json(&one), json(&batch));
    // a later batch appends after the existing clumps
    let more = batch
        .add_clumps([(&set[0].0[..], &set[0].1[..])], 2700.0, 40)
        .unwrap();
    assert_eq!(more, 60..61);
}

#[test]
fn add_clumps_refuses_a_clump_without_spheres_or_radii_and_adds_nothing() {
    let mut sim = clump_sim();
    let c = [Vector3::new(0.0, 0.0, 2e-3), Vector3::new(2e-3, 0.0, 2e-3)];
    let before = serde_json::to_string(&sim.state).unwrap();
    for (clumps, why) in [
        (
            vec![(&c[..], &[1e-3, 1e-3][..]), (&c[..], &[1e-3][..])],
            "fewer radii",
        ),
        (vec![(&c[..1], &[1e-3, 1e-3][..])], "more radii"),
        (
            vec![(&c[..], &[1e-3, 1e-3][..]), (&c[..0], &[][..])],
            "none given",
        ),
    ] {
        let k = clumps.len() - 1;
        let e = sim.add_clumps(clumps, 2700.0, 40).unwrap_err().to_string();
        assert!(e.contains("clump") && e.contains(why), "{e}");
        assert!(
            e.contains(&format!("{:e}", k as f64)),
            "names clump {k}: {e}"
        );
        assert_eq!(serde_json::to_string(&sim.state).unwrap(), before);
    }
    assert!(sim.add_clump(&c, &[1e-3], 2700.0, 40).is_err());
}

#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn add_clumps_cost_against_add_clump_one_by_one() {
    // thread CPU time (/proc/thread-self/schedstat, ns)
    let cpu = || {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
            .map_or(f64::NAN, |ns| ns * 1e-9)
    };
    for n in [100, 200, 400] {
        let set = clump_set(n);
        let balls: usize = set.iter().map(|s| s.1.len()).sum();
        let mut one = clump_sim();
        let t0 = cpu();
        for (c, r) in &set {
            one.add_clump(c, r, 2700.0, 40).unwrap();
        }
        let t_one = cpu() - t0;
        let mut batch = clump_sim();
        let t0 = cpu();
        batch
            .add_clumps(set.iter().map(|(c, r)| (&c[..], &r[..])), 2700.0, 40)
            .unwrap();
        let t_batch = cpu() - t0;
        // of which the one time-step update (stand-in masses of every member)
        let t0 = cpu();
        batch.set_dt(None).unwrap();
        let t_dt = cpu() - t0;
        println!(
            "{n} clumps ({balls} balls): add_clump one by one {t_one:.3} s CPU, add_clumps {t_batch:.4} s (one step update {t_dt:.4} s)"
        );
    }
}
