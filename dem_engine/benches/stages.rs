//! Per-stage criterion benchmarks on the settled anchor bed (`../shared/bench/
//! dem_anchor_settled.dump`, 40 401 spheres, Hertz–Mindlin as in `dem_anchor.liggghts`, six
//! walls, 200 warm-up steps so the tangential springs are loaded). A single `step()` is a
//! whole `run(1)` call (two unfused half kicks, the near-pair list rebuilt); the `run_100`
//! benchmarks show the steady state of a run.

use criterion::{Criterion, criterion_group, criterion_main};
use dem_engine::contact::HertzMindlin;
use dem_engine::scene::{ANCHOR_DENSITY, read_liggghts_dump};
use dem_engine::{Params, Simulation, Vector3, Wall};
use std::hint::black_box;

fn bed(threads: usize) -> Simulation<HertzMindlin> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/bench/dem_anchor_settled.dump"
    );
    let p = read_liggghts_dump(path, ANCHOR_DENSITY).expect("settled anchor dump");
    let prm = Params {
        dt: Some(1e-5),
        skin: Some(0.0004),
        threads,
        ..Params::default()
    };
    let mut sim =
        Simulation::new(HertzMindlin::material(5e7, 0.3, 0.5, 0.8), prm, p).expect("valid scene");
    for w in Wall::box_walls(Vector3::zeros(), Vector3::new(0.3, 0.3, 0.1)) {
        sim.add_wall(w);
    }
    sim.run(200).expect("runs");
    sim
}

fn stages(c: &mut Criterion) {
    let mut sim = bed(1);
    let dt = black_box(sim.dt());
    let mut g = c.benchmark_group("dem_anchor_40401_spheres");
    g.sample_size(20);
    g.bench_function("neighbour_search_rebuild", |b| {
        b.iter(|| sim.rebuild_neighbors().expect("rebuild"))
    });
    g.bench_function("contact_forces", |b| {
        b.iter(|| sim.compute_forces(black_box(dt)))
    });
    g.bench_function("full_step_1_thread", |b| {
        b.iter(|| sim.step().expect("step"))
    });
    let mut sim2 = bed(2);
    g.bench_function("full_step_2_threads", |b| {
        b.iter(|| sim2.step().expect("step"))
    });
    g.finish();
    // steady state of a run (fused half kicks, near-pair list kept between steps): 100 steps
    // per iteration
    let mut g = c.benchmark_group("dem_anchor_40401_spheres_run");
    g.sample_size(10);
    g.bench_function("run_100_steps_1_thread", |b| {
        b.iter(|| sim.run(100).expect("run"))
    });
    g.bench_function("run_100_steps_2_threads", |b| {
        b.iter(|| sim2.run(100).expect("run"))
    });
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
