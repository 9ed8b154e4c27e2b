//! Engine behaviour: rollback/serialisation, determinism, blow-up and time-step guards,
//! history across rebuilds and reorderings, periodic boundaries, interval sub-stepping.

mod common;
use common::*;
use dem_engine::contact::HertzMindlin;
use dem_engine::neighbor::Domain;
use dem_engine::{DemError, Params, Particles, Simulation, Vector3, Wall};
use rand::{RngExt, SeedableRng};

const R: f64 = 1e-3;

fn packing(threads: usize) -> Simulation<HertzMindlin> {
    packing_with(Params {
        threads,
        ..Params::default()
    })
}

fn packing_with(prm: Params) -> Simulation<HertzMindlin> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(42);
    let mut p = Particles::default();
    let a = 2.1 * R;
    for k in 0..6 {
        for j in 0..8 {
            for i in 0..8 {
                let x = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a
                    + Vector3::new(
                        rng.random_range(-0.04..0.04),
                        rng.random_range(-0.04..0.04),
                        0.0,
                    ) * R;
                p.add_sphere(x, R * rng.random_range(0.85..1.0), 2500.0);
            }
        }
    }
    let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap();
    for w in Wall::box_walls(Vector3::zeros(), Vector3::new(8.0 * a, 8.0 * a, 1.0)) {
        sim.add_wall(w);
    }
    sim
}

fn positions(sim: &Simulation<HertzMindlin>) -> Vec<Vector3<f64>> {
    let p = &sim.state.particles;
    (0..p.len() as u32).map(|g| p.position(g)).collect()
}

#[test]
fn save_restore_and_json_round_trip_are_bitwise_exact() {
    let mut sim = packing(1);
    sim.run(3000).unwrap();
    let snap = sim.save_state();
    let json = sim.state_to_json().unwrap();
    sim.run(500).unwrap();
    let a = positions(&sim);
    assert!(
        sim.counters.contacts > 100,
        "the packing must be in contact"
    );
    sim.restore_state(&snap);
    sim.run(500).unwrap();
    assert!(
        a == positions(&sim),
        "rollback must reproduce the run bitwise"
    );
    sim.state_from_json(&json).unwrap();
    sim.run(500).unwrap();
    assert!(
        a == positions(&sim),
        "JSON round trip must reproduce the run bitwise"
    );
}

#[test]
fn two_threads_are_deterministic_and_agree_with_one() {
    let mut s1 = packing(1);
    let mut s2a = packing(2);
    let mut s2b = packing(2);
    for s in [&mut s1, &mut s2a, &mut s2b] {
        s.run(3000).unwrap();
    }
    assert!(s1.counters.contacts > 100);
    let (p1, p2a, p2b) = (positions(&s1), positions(&s2a), positions(&s2b));
    assert!(
        p2a == p2b,
        "fixed thread count must be bitwise reproducible"
    );
    let dmax = p1
        .iter()
        .zip(&p2a)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    println!("1 vs 2 threads after 3000 steps: max |Δx| = {dmax:.2e} m");
    assert!(
        dmax < 1e-9 * R * 1e3,
        "1 and 2 threads differ only by summation order"
    );
}

/// Positions, velocities, angular velocities and contact histories, by permanent id.
fn full_state(sim: &Simulation<HertzMindlin>) -> (Vec<Vector3<f64>>, Vec<[f64; 9]>) {
    let p = &sim.state.particles;
    let v = (0..p.len() as u32)
        .map(|g| {
            let i = p.idx(g);
            let (a, b, c) = (p.vel[i], p.omega[i], p.force[i]);
            [a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z]
        })
        .collect();
    // the lists are built identically, so the histories compare pair by pair
    let nl = &sim.state.neighbors;
    let mut h: Vec<Vector3<f64>> = nl.hist.clone();
    h.extend(nl.walls.iter().map(|w| w.h));
    h.extend(positions(sim));
    (h, v)
}

#[test]
fn near_list_pool_loop_and_split_kernel_change_nothing() {
    // the near-pair list (default on), the step loop on a pool worker (default on), the
    // force arrays initialised by the kick (default on) and the split closed-contact kernel
    // must give bitwise the same run as testing every listed pair with the fused kernel,
    // the loop on the calling thread and a separate initialisation pass; the packing
    // settles (rebuilds, contacts opening and closing) over several run calls, a few
    // spheres carry external forces and torques (the other initialisation branch)
    for threads in [1, 2] {
        let mk = |near: f64, pool_loop: bool, split_kernel: bool, init_in_kick: bool| {
            let mut s = packing_with(Params {
                threads,
                near_fraction: near,
                pool_loop,
                split_kernel,
                init_in_kick,
                // the polling worker with the pool loop (the `all` run)
                spin_wait: pool_loop && split_kernel && init_in_kick,
                ..Params::default()
            });
            let p = &mut s.state.particles;
            for g in [3u32, 77, 200] {
                let i = p.idx(g);
                p.ext_force[i] = Vector3::new(1e-5, -2e-5, -3e-5);
                p.ext_torque[i] = Vector3::new(0.0, 1e-9, -2e-9);
            }
            s
        };
        let near = Params::default().near_fraction;
        let mut off = mk(0.0, false, false, false);
        let mut on = mk(near, false, false, false);
        let mut pl = mk(near, threads > 1, true, false);
        let mut ik = mk(near, false, false, true);
        let mut all = mk(near, true, true, true);
        for s in [&mut off, &mut on, &mut pl, &mut ik, &mut all] {
            for _ in 0..6 {
                s.run(500).unwrap();
            }
        }
        assert!(
            off.counters.contacts > 100,
            "the packing must be in contact"
        );
        assert!(off.counters.rebuilds > 2, "the run must rebuild the list");
        assert_eq!(off.counters.near_builds, 0);
        assert!(
            on.counters.near_builds > 6 && on.counters.near_pairs < on.counters.pairs,
            "the near list must be used and smaller than the list ({} builds, {} of {} pairs)",
            on.counters.near_builds,
            on.counters.near_pairs,
            on.counters.pairs
        );
        println!(
            "{threads} thread(s): near list rebuilt {} times in 3000 steps ({} list rebuilds), {} of {} pairs",
            on.counters.near_builds,
            on.counters.rebuilds,
            on.counters.near_pairs,
            on.counters.pairs
        );
        let r = full_state(&off);
        assert!(r == full_state(&on), "near list: not bitwise identical");
        assert!(
            r == full_state(&pl),
            "pool loop / split kernel: not bitwise identical"
        );
        assert!(
            r == full_state(&ik),
            "initialisation in the kick: not bitwise identical"
        );
        assert!(r == full_state(&all), "all variants: not bitwise identical");
        // and the external loads do act (the comparison has teeth)
        let mut free = mk(near, false, false, false);
        let p = &mut free.state.particles;
        p.ext_force.iter_mut().for_each(|f| *f = Vector3::zeros());
        p.ext_torque.iter_mut().for_each(|t| *t = Vector3::zeros());
        free.run(3000).unwrap();
        assert!(r != full_state(&free), "the loads must change the run");
    }
}

#[test]
fn history_survives_rebuilds_and_reordering() {
    let mut a = packing(1);
    let mut b = packing(1);
    a.run(3000).unwrap();
    b.run(3000).unwrap();
    let tang = |s: &Simulation<HertzMindlin>| {
        s.state
            .neighbors
            .hist
            .iter()
            .filter(|h| h.norm() > 0.0)
            .count()
    };
    assert!(tang(&a) > 50, "tangential springs must be loaded");
    for _ in 0..50 {
        a.run(10).unwrap();
        b.run(10).unwrap();
        b.rebuild_neighbors().unwrap(); // extra rebuilds + reorders with history transfer
    }
    let dmax = positions(&a)
        .iter()
        .zip(&positions(&b))
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    println!("forced rebuilds: max |Δx| = {dmax:.2e} m");
    assert!(
        dmax < 1e-12,
        "lost history would show up as ~1e-6 m differences"
    );
    // control: wiping the history on purpose does change the run (so the check has teeth)
    let mut c = packing(1);
    c.run(3000).unwrap();
    for h in c.state.neighbors.hist.iter_mut() {
        *h = Vector3::zeros();
    }
    c.run(500).unwrap();
    let dc = positions(&a)
        .iter()
        .zip(&positions(&c))
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    println!("wiped history: max |Δx| = {dc:.2e} m");
    assert!(dc > 1e3 * dmax.max(1e-15));
}

#[test]
fn blow_up_names_particle_and_time() {
    let mut sim = packing(1);
    sim.run(10).unwrap();
    let i = sim.state.particles.idx(17);
    sim.state.particles.vel[i] = Vector3::new(f64::NAN, 0.0, 0.0);
    match sim.step() {
        Err(DemError::BlowUp { particle, time, .. }) => {
            assert_eq!(particle, 17);
            assert!(time > 0.0);
            println!("{}", sim.step().unwrap_err());
        }
        other => panic!("expected blow-up, got {other:?}"),
    }
    let mut sim = packing(1);
    let i = sim.state.particles.idx(3);
    sim.state.particles.vel[i] = Vector3::new(5e3, 0.0, 0.0);
    let e = sim.step().unwrap_err();
    assert!(
        matches!(
            e,
            DemError::BlowUp {
                particle: 3,
                what: "speed",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn unstable_dt_is_refused_and_default_dt_is_safe() {
    let sim = packing(1);
    let crit = sim.critical_dt();
    assert!(rel(sim.dt(), 0.15 * crit) < 1e-12);
    let p = sim.state.particles.clone();
    let prm = Params {
        dt: Some(crit),
        ..Params::default()
    };
    let e = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap_err();
    println!("{e}");
    assert!(matches!(e, DemError::UnstableTimeStep { .. }));
}

#[test]
fn advance_lands_exactly_on_the_interval() {
    let mut sim = packing(1);
    let dt = sim.dt();
    sim.advance(7.3 * dt).unwrap();
    assert_eq!(sim.state.steps, 8);
    assert!((sim.state.time - 7.3 * dt).abs() < 1e-18);
    sim.advance(1e-3).unwrap();
    assert!((sim.state.time - (7.3 * dt + 1e-3)).abs() < 1e-15);
}

#[test]
fn periodic_collision_through_the_boundary_conserves_momentum() {
    let l = 10.0 * R;
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::new(0.5 * R, 5.0 * R, 5.0 * R), R, 2500.0);
    let b = p.add_sphere(Vector3::new(l - 2.0 * R, 5.0 * R, 5.0 * R), R, 2500.0);
    p.set_velocity(a, Vector3::new(-0.5, 0.0, 0.0), Vector3::zeros());
    p.set_velocity(b, Vector3::new(0.3, 0.0, 0.0), Vector3::zeros());
    let dom = Domain {
        lo: Vector3::zeros(),
        hi: Vector3::repeat(l),
        periodic: [true, true, true],
    };
    let prm = Params {
        gravity: Vector3::zeros(),
        domain: Some(dom),
        ..Params::default()
    };
    let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 1.0, 0.0), prm, p).unwrap();
    let mut touched = false;
    for _ in 0..200_000 {
        sim.step().unwrap();
        touched |= sim.counters.contacts > 0;
        if touched && sim.counters.contacts == 0 {
            break;
        }
    }
    assert!(
        touched,
        "the spheres must meet through the periodic boundary"
    );
    let (va, vb) = (
        sim.state.particles.velocity(a),
        sim.state.particles.velocity(b),
    );
    println!("after: va {:.6} vb {:.6}", va.x, vb.x);
    // equal masses, elastic: velocities exchange
    assert!((va.x - 0.3).abs() < 1e-3 && (vb.x + 0.5).abs() < 1e-3);
    assert!((va.x + vb.x + 0.2).abs() < 1e-12, "momentum");
    // positions are wrapped into the box at rebuilds
    sim.rebuild_neighbors().unwrap();
    for x in &sim.state.particles.pos {
        assert!((0.0..l).contains(&x.x));
    }
}

#[test]
fn bed_settles_under_gravity_with_local_damping_and_walls_feel_its_weight() {
    let mut sim = packing(1);
    let mut prm = sim.params().clone();
    prm.local_damping = 0.7;
    let mut s = Simulation::new(sim.model.clone(), prm, sim.state.particles.clone()).unwrap();
    for w in sim.state.walls.drain(..) {
        s.add_wall(w);
    }
    s.advance(0.6).unwrap();
    let weight: f64 = s.state.particles.mass.iter().sum::<f64>() * 9.81;
    let fz: f64 = s.state.walls.iter().map(|w| w.force.z).sum(); // floor + friction on the sides
    let e = s.energy();
    let fnet: f64 = s.state.particles.force.iter().map(|f| f.z).sum();
    let vmax = s
        .state
        .particles
        .vel
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    println!(
        "net particle force {fnet:.3e} N, max speed {vmax:.3e} m/s, contacts {}",
        s.counters.contacts
    );
    println!(
        "vertical wall reaction {fz:.5e} N, weight {weight:.5e} N, kinetic {:.2e} J",
        e.translational
    );
    assert!(
        rel(-fz, weight) < 0.02,
        "the floor carries the weight once settled"
    );
}

#[test]
fn moving_wall_squeezes_a_sphere_quasi_statically() {
    // sphere between a floor and a lid moving down slowly: both reactions equal the Hertz
    // force of the (equal) overlaps
    let mut p = Particles::default();
    let id = p.add_sphere(Vector3::new(0.0, 0.0, R), R, 2500.0);
    let _ = id;
    let prm = Params {
        gravity: Vector3::zeros(),
        viscous_damping: 2e3,
        ..Params::default()
    };
    let e = 1e7;
    let nu = 0.3;
    let mut sim = Simulation::new(HertzMindlin::material(e, nu, 0.5, 0.5), prm, p).unwrap();
    sim.add_wall(Wall::new(Vector3::zeros(), Vector3::z()));
    sim.add_wall(
        Wall::new(Vector3::new(0.0, 0.0, 2.0 * R), -Vector3::z())
            .moving(Vector3::new(0.0, 0.0, -1e-3)),
    );
    sim.advance(0.02).unwrap(); // lid moved by 20 µm
    let gap = sim.state.walls[1].point.z;
    assert!((gap - (2.0 * R - 2e-5)).abs() < 1e-12, "lid position {gap}");
    let (f0, f1) = (sim.state.walls[0].force.z, sim.state.walls[1].force.z);
    let d = (2.0 * R - gap) / 2.0;
    let fh = 4.0 / 3.0 * e / (2.0 * (1.0 - nu * nu)) * R.sqrt() * d.powf(1.5);
    println!("floor {f0:.5e} N, lid {f1:.5e} N, Hertz {fh:.5e} N");
    assert!(rel(-f0, fh) < 0.01 && rel(f1, fh) < 0.01);
}

#[test]
fn velocity_jump_is_a_blow_up_and_orientation_is_tracked() {
    let mut sim = packing(1);
    let i = sim.state.particles.idx(5);
    sim.state.particles.ext_force[i] = Vector3::new(0.0, 0.0, 1e6); // absurd load
    sim.invalidate();
    let e = sim.step().unwrap_err();
    println!("{e}");
    assert!(
        matches!(
            e,
            DemError::BlowUp {
                particle: 5,
                what: "velocity jump",
                ..
            }
        ),
        "{e}"
    );

    // a free sphere spinning about z for 10 000 steps turns by ω t
    let mut p = Particles::default();
    let id = p.add_sphere(Vector3::zeros(), R, 2500.0);
    p.set_velocity(id, Vector3::zeros(), Vector3::new(0.0, 0.0, 3.0));
    let prm = Params {
        gravity: Vector3::zeros(),
        dt: Some(1e-5),
        track_orientation: true,
        ..Params::default()
    };
    let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap();
    sim.run(10_000).unwrap();
    let q = sim.state.particles.orient[sim.state.particles.idx(id)];
    let ang = q.angle() * q.axis().map(|a| a.z.signum()).unwrap_or(1.0);
    assert!((ang - 0.3).abs() < 1e-10, "angle {ang}");
}

/// The parallel list build (pair search and history transfer in row ranges on a pool) gives
/// the same list and histories as the serial one, after a reordering rebuild of a moved bed.
#[test]
fn parallel_list_build_equals_serial() {
    use dem_engine::neighbor::{BuildScratch, NeighborList, rebuild, rebuild_with_pool};
    let base = packing(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let skin = 0.3 * R;
    let mut lists = Vec::new();
    for par in [false, true] {
        let mut p = base.state.particles.clone();
        let walls = base.state.walls.clone();
        let mut nl: NeighborList<Vector3<f64>> = NeighborList::default();
        let mut sc = BuildScratch::default();
        let pl = par.then_some(&pool);
        rebuild_with_pool(&mut p, &walls, &mut nl, &mut sc, skin, None, true, 2, pl).unwrap();
        // mark every pair's history with its pair of ids, move the spheres, rebuild
        for i in 0..p.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                let j = nl.partner[k] as usize;
                nl.hist[k] = Vector3::new(p.gid[i] as f64, p.gid[j] as f64, 1.0);
            }
        }
        for (k, x) in p.pos.iter_mut().enumerate() {
            x.x += 0.05 * R * ((k % 7) as f64 - 3.0) / 3.0;
        }
        if par {
            rebuild_with_pool(&mut p, &walls, &mut nl, &mut sc, skin, None, true, 2, pl).unwrap();
        } else {
            rebuild(&mut p, &walls, &mut nl, &mut sc, skin, None, true, 2).unwrap();
        }
        let kept = nl.hist.iter().filter(|h| h.z == 1.0).count();
        assert!(kept > nl.hist.len() / 2, "{kept} of {} kept", nl.hist.len());
        for i in 0..p.len() {
            for k in nl.row_start[i] as usize..nl.row_start[i + 1] as usize {
                let h = nl.hist[k];
                if h.z == 1.0 {
                    let gj = p.gid[nl.partner[k] as usize] as f64;
                    assert_eq!(
                        (h.x, h.y),
                        (p.gid[i] as f64, gj),
                        "history moved to pair {k}"
                    );
                }
            }
        }
        lists.push((
            nl.row_start.clone(),
            nl.partner.clone(),
            nl.hist.clone(),
            p.gid.clone(),
        ));
    }
    assert_eq!(lists[0], lists[1]);
}

/// A force evaluation after a step that failed between its drift and its forces (blow-up)
/// sees the positions as they are then, not the ones the failed drift wrote to the engine's
/// packed copy.
#[test]
fn forces_after_a_failed_step_use_current_positions() {
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::zeros(), R, 2500.0);
    let b = p.add_sphere(Vector3::new(1.999 * R, 0.0, 0.0), R, 2500.0);
    let prm = Params {
        max_speed: 0.5,
        ..params(1e-7)
    };
    let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap();
    sim.state
        .particles
        .set_velocity(b, Vector3::new(-1.0, 0.0, 0.0), Vector3::zeros());
    let e = sim.run(1).unwrap_err();
    assert!(matches!(e, DemError::BlowUp { .. }), "{e}");
    // the spheres are in contact where the failed step left them ...
    let ib = sim.state.particles.idx(b);
    let ia = sim.state.particles.idx(a);
    assert!(sim.state.particles.pos[ib].x - sim.state.particles.pos[ia].x < 2.0 * R);
    // ... but are pulled apart before the next evaluation: no contact force
    sim.state.particles.pos[ib].x += 10.0 * R;
    sim.compute_forces(1e-7);
    assert_eq!(sim.state.particles.force[ib], Vector3::zeros());
    assert_eq!(sim.state.particles.force[ia], Vector3::zeros());
}

#[test]
fn large_bed_on_two_threads_variants_are_bitwise_equal() {
    // above the kick's parallel threshold (4096 spheres): the kick runs in the force
    // chunks' halves, and with the pool loop each half adds the cross-chunk (spill)
    // contributions to its own spheres instead of a serial merge after the force stage
    let mk_k = |pool_loop: bool, init_in_kick: bool, chunks_per_thread: usize| {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut p = Particles::default();
        let a = 1.92 * R; // overlapping a little: in contact from the start
        for k in 0..13 {
            for j in 0..20 {
                for i in 0..20 {
                    let x = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a
                        + Vector3::new(
                            rng.random_range(-0.04..0.04),
                            rng.random_range(-0.04..0.04),
                            0.0,
                        ) * R;
                    p.add_sphere(x, R * rng.random_range(0.96..1.0), 2500.0);
                }
            }
        }
        let prm = Params {
            threads: 2,
            pool_loop,
            init_in_kick,
            chunks_per_thread,
            dt: Some(1e-5),
            ..Params::default()
        };
        let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap();
        for w in Wall::box_walls(Vector3::zeros(), Vector3::new(20.0 * a, 20.0 * a, 1.0)) {
            sim.add_wall(w);
        }
        for _ in 0..3 {
            sim.run(200).unwrap();
        }
        sim
    };
    let mk = |pool_loop: bool, init_in_kick: bool| mk_k(pool_loop, init_in_kick, 1);
    let base = mk(false, false);
    assert!(base.state.particles.len() > 4096);
    println!(
        "large bed: {} spheres, {} contacts, {} rebuilds",
        base.state.particles.len(),
        base.counters.contacts,
        base.counters.rebuilds
    );
    assert!(base.counters.contacts > 1000, "the bed must be in contact");
    let r = full_state(&base);
    assert!(
        r == full_state(&mk(true, false)),
        "pool loop: not bitwise identical"
    );
    assert!(
        r == full_state(&mk(true, true)),
        "pool loop + init in kick: not bitwise identical"
    );
    assert!(
        r == full_state(&mk(false, true)),
        "init in kick: not bitwise identical"
    );
    // four chunks per thread: reproducible, and equal to two chunks but for summation order
    let k4 = full_state(&mk_k(true, true, 4));
    assert!(
        k4 == full_state(&mk_k(true, true, 4)),
        "4 chunks per thread: not reproducible"
    );
    assert!(
        k4 == full_state(&mk_k(false, false, 4)),
        "4 chunks per thread: variants differ"
    );
    let dx =
        k4.0.iter()
            .zip(&r.0)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
    println!("4 vs 1 chunks per thread: max difference of positions and histories {dx:.2e}");
    // (round-off grows in this lively bed: 69 rebuilds in 600 steps)
    assert!(dx < 1e-6 * R, "summation order only: {dx:e}");
}
