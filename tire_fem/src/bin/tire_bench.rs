//! Speed benchmark of the tire kernel (issue 6): free rolling at 30 m/s on a rigid
//! flat road at 5 kN, macro step 1e-4 s, one core. Prints time per macro step, per belt
//! node, the real-time factor and the stage breakdown, for the default mesh and two
//! coarser meshes side by side.
//!
//! `cargo run --release -p tire_fem --bin tire_bench [-- steps]`
use std::time::Instant;

use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1000);
    let dt = 1e-4;
    let speed = 30.0;
    let meshes = [
        (100usize, 7usize, 40usize),
        (80, 5, 40),
        (50, 5, 40),
        (100, 7, 1),
        (50, 5, 1),
    ];
    println!(
        "tire_fem benchmark: free rolling {speed} m/s, 5 kN, rigid road, macro step {dt:e} s, {steps} steps after 100 warm-up"
    );
    println!(
        "{:>9} {:>6} {:>9} {:>11} {:>12} {:>10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "mesh",
        "DOFs",
        "nnz_solve",
        "us/step",
        "ns/step/node",
        "RT factor",
        "it/sub",
        "contact%",
        "solve%",
        "frame%",
        "map%",
        "other%"
    );
    for (nc, nw, max_iterations) in meshes {
        let p = Params {
            n_circ: nc,
            n_lat: nw,
            max_iterations,
            ..Params::default()
        };
        let r0 = p.radius;
        let mut tire = Tire::new(p)?;
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed,
            ..Inputs::default()
        };
        tire.initialize(&inp)?;
        for _ in 0..100 {
            tire.advance(dt, &inp)?;
        }
        let c0 = *tire.counters();
        let t = Instant::now();
        let mut fz = 0.0;
        for _ in 0..steps {
            fz = tire.advance(dt, &inp)?.hub_fz;
        }
        let el = t.elapsed().as_secs_f64();
        let c = *tire.counters();
        let nodes = nc * nw;
        let per_step = el / steps as f64;
        let contact = c.t_contact - c0.t_contact;
        let solve = c.t_solve - c0.t_solve;
        let frame = c.t_inertia - c0.t_inertia;
        let map = c.t_mapping - c0.t_mapping;
        let other = el - contact - solve - frame - map;
        let its = (c.iterations - c0.iterations) as f64 / (c.substeps - c0.substeps) as f64;
        println!(
            "{:>9} {:>6} {:>9} {:>11.1} {:>12.1} {:>10.3} {:>8.2} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            if max_iterations == 1 {
                format!("{nc}x{nw}f")
            } else {
                format!("{nc}x{nw}")
            },
            tire.model().ndof,
            tire.solve_entries(),
            per_step * 1e6,
            per_step * 1e9 / nodes as f64,
            dt / per_step,
            its,
            100.0 * contact / el,
            100.0 * solve / el,
            100.0 * frame / el,
            100.0 * map / el,
            100.0 * other / el
        );
        let _ = fz;
    }
    println!(
        "RT factor = simulated time / wall time (> 1: faster than real time); suffix f = fast mode (max_iterations = 1)"
    );
    Ok(())
}
