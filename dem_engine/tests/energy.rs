//! Energy conservation of an undamped elastic packing.

mod common;
use common::*;
use dem_engine::contact::HertzMindlin;
use dem_engine::{Particles, Simulation, Vector3, Wall};
use rand::{RngExt, SeedableRng};

#[test]
fn undamped_elastic_packing_conserves_energy_over_1e5_steps() {
    let r = 1e-3;
    let n = 5;
    let a = 2.2 * r;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut p = Particles::default();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a;
                let id = p.add_sphere(x, r * rng.random_range(0.9..1.0), 2500.0);
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                p.set_velocity(id, v * 0.5, Vector3::zeros());
            }
        }
    }
    let model = HertzMindlin::material(1e8, 0.3, 1.0, 0.0);
    let mut prm = params(1.0);
    prm.dt = None;
    prm.dt_safety = 0.02;
    let mut sim = Simulation::new(model, prm, p).unwrap();
    for w in Wall::box_walls(Vector3::zeros(), Vector3::repeat(n as f64 * a)) {
        sim.add_wall(w);
    }
    sim.step().unwrap();
    let e0 = sim.energy().total();
    let mut worst = 0.0f64;
    let mut collisions = 0usize;
    for _ in 0..100 {
        sim.run(1000).unwrap();
        let e = sim.energy();
        worst = worst.max(((e.total() - e0) / e0).abs());
        collisions += sim.counters.contacts;
    }
    println!(
        "dt = {:.3e} s, max |ΔE|/E0 = {worst:.3e} over 1e5 steps, {} contacts sampled, {} rebuilds",
        sim.dt(),
        collisions,
        sim.counters.rebuilds
    );
    assert!(collisions > 0, "no contacts: the test would be trivial");
    assert!(
        sim.counters.rebuilds > 3,
        "particles must have moved through the lists"
    );
    assert!(worst < 1e-4, "energy drift {worst}");
}
