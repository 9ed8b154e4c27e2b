//! Kernel micro-benchmarks: envelope factorisation and solve of the effective Newmark
//! matrix, the block-circulant DFT solve of the same matrix, and one rolling macro step
//! (contact + frame forces + 2 solves).
//! `cargo bench -p tire_fem --bench kernels`
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tire_fem::circulant::Circulant;
use tire_fem::model::Model;
use tire_fem::{Inputs, Params, Tire};

fn effective_matrix(model: &Model) -> tire_fem::envelope::Envelope {
    let mut a = model.k.clone();
    a.add_scaled(4e8, &model.m);
    a.add_scaled(2e4, &model.c);
    a
}

fn bench(c: &mut Criterion) {
    let p = Params::default();
    let model = Model::new(&p);
    let a = effective_matrix(&model);
    c.bench_function("envelope_factorize_100x7", |b| {
        b.iter(|| {
            let mut f = a.clone();
            f.factorize().unwrap();
            black_box(f.nnz())
        })
    });
    let mut f = a.clone();
    f.factorize().unwrap();
    // deterministic right-hand side
    let rhs: Vec<f64> = (0..model.ndof)
        .map(|i| ((i * 2654435761) % 1000) as f64 * 1e-3)
        .collect();
    let mut x = rhs.clone();
    c.bench_function("envelope_solve_100x7", |b| {
        b.iter(|| {
            x.copy_from_slice(&rhs);
            f.solve_in_place(black_box(&mut x));
            black_box(x[0])
        })
    });
    let mut circ = Circulant::new(&model, &a, false, None).unwrap();
    c.bench_function("circulant_solve_100x7", |b| {
        b.iter(|| {
            x.copy_from_slice(&rhs);
            circ.solve_in_place(black_box(&mut x));
            black_box(x[0])
        })
    });
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed: 30.0,
        ..Inputs::default()
    };
    tire.initialize(&inp).unwrap();
    for _ in 0..50 {
        tire.advance(1e-4, &inp).unwrap();
    }
    c.bench_function("rolling_macro_step_30mps_1e-4s", |b| {
        b.iter(|| black_box(tire.advance(1e-4, &inp).unwrap().hub_fz))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
