//! Sleeping particles: a settled bed with a local load — the far spheres sleep, the loaded
//! region stays awake, and the answer agrees with the all-awake run.

use dem_engine::contact::HertzMindlin;
use dem_engine::{Params, Particles, Simulation, SleepParams, Vector3, Wall};
use rand::{RngExt, SeedableRng};

const R: f64 = 1e-3;
const NX: usize = 16;
const NZ: usize = 4;
/// duration of the unloaded phase before the load (s)
const QUIET: f64 = 0.02;

fn settled_bed() -> Simulation<HertzMindlin> {
    // square layers, every other layer in the pockets of the one below (stable stacking)
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut p = Particles::default();
    let a = 2.1 * R;
    let h = (4.0 * R * R - 0.5 * a * a).sqrt() + 0.02 * R;
    for k in 0..NZ {
        let (off, m) = if k % 2 == 0 { (0.5, NX) } else { (1.0, NX - 1) };
        for j in 0..m {
            for i in 0..m {
                let x = Vector3::new(
                    (i as f64 + off) * a,
                    (j as f64 + off) * a,
                    R * 1.01 + k as f64 * h,
                ) + Vector3::new(
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.02..0.02),
                    0.0,
                ) * R;
                p.add_sphere(x, R * rng.random_range(0.97..1.0), 2500.0);
            }
        }
    }
    let prm = Params {
        local_damping: 0.7,
        viscous_damping: 50.0,
        ..Params::default()
    };
    let mut sim = Simulation::new(HertzMindlin::material(1e7, 0.3, 0.5, 0.5), prm, p).unwrap();
    let l = NX as f64 * a;
    for w in Wall::box_walls(Vector3::zeros(), Vector3::new(l, l, 1.0)) {
        sim.add_wall(w);
    }
    sim.advance(0.3).unwrap();
    sim
}

/// Spheres of the top layer within 3 spacings of the corner (x, y small).
fn loaded(sim: &Simulation<HertzMindlin>) -> Vec<u32> {
    let p = &sim.state.particles;
    let a = 2.1 * R;
    let ztop = (0..p.len() as u32)
        .map(|g| p.position(g).z)
        .fold(0.0, f64::max);
    (0..p.len() as u32)
        .filter(|&g| {
            let x = p.position(g);
            x.x < 3.0 * a && x.y < 3.0 * a && x.z > ztop - 0.5 * R
        })
        .collect()
}

fn run(sim: &mut Simulation<HertzMindlin>, load: &[u32], f: f64) -> (Vec<Vector3<f64>>, f64) {
    // a quiet phase (sleepers fall asleep), then the load
    sim.advance(QUIET).unwrap();
    for &g in load {
        let i = sim.state.particles.idx(g);
        sim.state.particles.ext_force[i] = Vector3::new(0.0, 0.0, -f);
    }
    sim.advance(0.1).unwrap();
    let p = &sim.state.particles;
    let x = (0..p.len() as u32).map(|g| p.position(g)).collect();
    (x, sim.state.walls[4].force.z)
}

#[test]
fn far_spheres_sleep_loaded_region_stays_awake_result_matches_all_awake() {
    let bed = settled_bed();
    let n = bed.state.particles.len();
    let load = loaded(&bed);
    assert!(load.len() >= 4, "a loaded patch: {} spheres", load.len());
    let m = bed.state.particles.mass[0];
    let f = 5.0 * m * 9.81; // 5 × weight on each loaded sphere
    let x0: Vec<Vector3<f64>> = (0..n as u32)
        .map(|g| bed.state.particles.position(g))
        .collect();
    let snap = bed.save_state();

    let mut awake = bed;
    let (xa, fa) = run(&mut awake, &load, f);

    let mut sleepy = Simulation::new(
        awake.model.clone(),
        awake.params().clone(),
        awake.state.particles.clone(),
    )
    .unwrap();
    sleepy.restore_state(&snap);
    sleepy.set_sleep(Some(SleepParams::default())).unwrap();
    let quiet_phase_awake = {
        let mut s2 = Simulation::new(
            sleepy.model.clone(),
            sleepy.params().clone(),
            sleepy.state.particles.clone(),
        )
        .unwrap();
        s2.restore_state(&snap);
        s2.set_sleep(sleepy.params().sleep).unwrap();
        s2.advance(QUIET).unwrap();
        s2.state.particles.len() - s2.asleep_count()
    };
    let (xs, fs) = run(&mut sleepy, &load, f);
    let asleep = sleepy.asleep_count();
    let p = &sleepy.state.particles;
    let loaded_awake = load.iter().filter(|&&g| !p.is_asleep(g)).count();
    // displacement of the loaded spheres, both runs
    let dz = |x: &[Vector3<f64>]| -> f64 {
        load.iter()
            .map(|&g| x[g as usize].z - x0[g as usize].z)
            .sum::<f64>()
            / load.len() as f64
    };
    let (da, ds) = (dz(&xa), dz(&xs));
    let dmax = (0..n).map(|g| (xs[g] - xa[g]).norm()).fold(0.0, f64::max);
    let weight: f64 = awake.state.particles.mass.iter().sum::<f64>() * 9.81 + f * load.len() as f64;
    println!(
        "{n} spheres, {} loaded; awake after the quiet phase {quiet_phase_awake}, asleep at the end {asleep} ({} woken, {} fell asleep)",
        load.len(),
        sleepy.counters.woken,
        sleepy.counters.slept
    );
    println!(
        "loaded spheres: mean settlement {da:.4e} m (all awake) vs {ds:.4e} m (sleeping), rel. diff {:.2e}; max position difference {dmax:.2e} m ({:.2e} R)",
        (ds - da).abs() / da.abs(),
        dmax / R
    );
    println!(
        "floor reaction {fa:.5e} N (all awake) vs {fs:.5e} N (sleeping), weight + load {weight:.5e} N"
    );
    assert!(
        quiet_phase_awake < n / 10,
        "the settled bed falls asleep: {quiet_phase_awake} of {n} awake"
    );
    assert!(
        asleep > n / 2,
        "far spheres stay asleep under the local load: {asleep} of {n}"
    );
    assert_eq!(loaded_awake, load.len(), "the loaded spheres are awake");
    assert!(da < -1e-7, "the load settles the loaded spheres: {da:e}");
    assert!(
        (ds - da).abs() < 0.01 * da.abs(),
        "settlement under the load within 1 % of the all-awake run"
    );
    assert!(
        dmax < 0.01 * R,
        "every sphere within 0.01 R of the all-awake run"
    );
    assert!(
        (fs - fa).abs() < 1e-3 * fa.abs(),
        "floor reaction within 0.1 % of the all-awake run"
    );
}

#[test]
fn wake_rollback_and_invalid_sleep_parameters() {
    let mut sim = settled_bed();
    sim.set_sleep(Some(SleepParams::default())).unwrap();
    sim.advance(0.01).unwrap();
    assert!(sim.asleep_count() > 0, "the settled bed sleeps");
    // rollback and JSON round trip are exact with sleepers, frozen contacts and a load
    // that wakes some of them
    let i = sim.state.particles.idx(0);
    sim.state.particles.ext_force[i] = Vector3::new(0.0, 0.0, -1e-3);
    let snap = sim.save_state();
    let json = sim.state_to_json().unwrap();
    let pos = |s: &Simulation<HertzMindlin>| -> Vec<Vector3<f64>> {
        (0..s.state.particles.len() as u32)
            .map(|g| s.state.particles.position(g))
            .collect()
    };
    sim.advance(0.005).unwrap();
    let (a, na) = (pos(&sim), sim.asleep_count());
    sim.restore_state(&snap);
    sim.advance(0.005).unwrap();
    assert_eq!(pos(&sim), a, "restore: bitwise identical");
    assert_eq!(sim.asleep_count(), na);
    sim.state_from_json(&json).unwrap();
    sim.advance(0.005).unwrap();
    assert_eq!(pos(&sim), a, "JSON: bitwise identical");
    assert!(!sim.state.particles.is_asleep(0), "the loaded sphere woke");
    // two threads: sleeping works there too and is bitwise reproducible
    let two = |snap: &dem_engine::State<_>| {
        let prm = Params {
            threads: 2,
            ..sim.params().clone()
        };
        let mut s2 = Simulation::new(sim.model.clone(), prm, sim.state.particles.clone()).unwrap();
        s2.restore_state(snap);
        s2.advance(0.005).unwrap();
        (pos(&s2), s2.asleep_count())
    };
    let (p1, n1) = two(&snap);
    let (p2, n2) = two(&snap);
    assert_eq!(p1, p2, "two threads: bitwise reproducible");
    assert_eq!(n1, n2);
    assert!(n1 > 0, "sleepers with two threads");
    let dmax = p1
        .iter()
        .zip(&a)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    println!("two threads vs one: {n1} vs {na} asleep, max position difference {dmax:.1e} m");
    assert!(dmax < 1e-3 * R, "two threads agree with one");
    let g = (0..sim.state.particles.len() as u32)
        .find(|&g| sim.state.particles.is_asleep(g))
        .unwrap();
    sim.wake(g);
    assert!(!sim.state.particles.is_asleep(g));
    let before = sim.asleep_count();
    sim.wake_all();
    assert_eq!(sim.asleep_count(), 0);
    assert!(before > 0);
    for bad in [
        SleepParams {
            speed: -1.0,
            ..SleepParams::default()
        },
        SleepParams {
            accel: f64::NAN,
            ..SleepParams::default()
        },
        SleepParams {
            steps: 0,
            ..SleepParams::default()
        },
    ] {
        assert!(sim.set_sleep(Some(bad)).is_err(), "{bad:?} refused");
    }
}
