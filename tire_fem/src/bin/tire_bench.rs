//! Speed benchmark of the tire kernel (issue 6): free rolling (and the locked wheel)
//! at 30 m/s on a rigid flat road at 5 kN, macro step 1e-4 s, one core. Prints time per macro step, per belt
//! node, the real-time factor and the stage breakdown, for the default mesh and two
//! coarser meshes side by side.
//!
//! `cargo run --release -p tire_fem --bin tire_bench [-- steps [row]]` (row: one label,
//! e.g. `100x7` or `100x7L`, to run only that row). The step runs with AVX2 where the
//! CPU has it; `TIRE_ISA=baseline` forces the SSE2 baseline build of the step.
use std::time::Instant;

use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1000);
    // optional filter: only the rows whose label contains this string
    let only: Option<String> = std::env::args().nth(2);
    let dt = 1e-4;
    let speed = 30.0;
    // (N_c, N_w, max_iterations, envelope solver, locked wheel k = −1)
    let meshes = [
        (100usize, 7usize, 40usize, false, false),
        (100, 7, 40, true, false),
        (80, 5, 40, false, false),
        (50, 5, 40, false, false),
        (100, 7, 1, false, false),
        (50, 5, 1, false, false),
        (100, 7, 40, false, true),
        (100, 7, 1, false, true),
    ];
    let avx2 = use_avx2();
    println!(
        "tire_fem benchmark: free rolling (L: locked wheel) {speed} m/s, 5 kN, rigid road, macro step {dt:e} s, {steps} steps after 100 warm-up, step built for {}",
        if avx2 { "AVX2" } else { "the baseline (SSE2)" }
    );
    println!(
        "{:>10} {:>6} {:>9} {:>11} {:>11} {:>12} {:>10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "mesh",
        "DOFs",
        "nnz_solve",
        "us/step",
        "cpu_us/st",
        "ns/step/node",
        "RT factor",
        "it/sub",
        "contact%",
        "solve%",
        "frame%",
        "map%",
        "other%"
    );
    for (nc, nw, max_iterations, envelope, locked) in meshes {
        let label = format!(
            "{nc}x{nw}{}{}{}",
            if max_iterations == 1 { "f" } else { "" },
            if envelope { "e" } else { "" },
            if locked { "L" } else { "" }
        );
        if only.as_deref().is_some_and(|o| label != o) {
            continue;
        }
        let p = Params {
            n_circ: nc,
            n_lat: nw,
            max_iterations,
            ..Params::default()
        };
        let r0 = p.radius;
        let mut tire = Tire::new(p)?;
        tire.use_envelope_solver(envelope);
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed,
            drive_mode: if locked {
                tire_fem::DriveMode::Slip
            } else {
                tire_fem::DriveMode::Torque
            },
            slip: if locked { -1.0 } else { 0.0 },
            ..Inputs::default()
        };
        tire.initialize(&inp)?;
        for _ in 0..100 {
            advance(&mut tire, avx2, dt, &inp)?;
        }
        let c0 = *tire.counters();
        let cpu0 = thread_cpu_seconds();
        let t = Instant::now();
        let mut fz = 0.0;
        for _ in 0..steps {
            fz = advance(&mut tire, avx2, dt, &inp)?.hub_fz;
        }
        let el = t.elapsed().as_secs_f64();
        let cpu = thread_cpu_seconds().map(|c1| c1 - cpu0.unwrap_or(c1));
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
            "{:>10} {:>6} {:>9} {:>11.1} {:>11.1} {:>12.1} {:>10.3} {:>8.2} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            format!(
                "{nc}x{nw}{}{}{}",
                if max_iterations == 1 { "f" } else { "" },
                if tire.uses_circulant_solver() {
                    ""
                } else {
                    "e"
                },
                if locked { "L" } else { "" }
            ),
            tire.model().ndof,
            tire.solve_entries(),
            per_step * 1e6,
            cpu.map_or(f64::NAN, |c| c / steps as f64 * 1e6),
            per_step * 1e9 / nodes as f64,
            dt / cpu.map_or(per_step, |c| c / steps as f64),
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
        "RT factor = simulated time / CPU time of the thread (> 1: faster than real time); \
         suffix f = fast mode (max_iterations = 1), e = envelope (skyline) solver instead of \
         the block-circulant DFT solve, L = locked wheel (k = -1) instead of free rolling; \
         stage shares are of wall time"
    );
    Ok(())
}

#[path = "../../dev/isa_dispatch.rs"]
mod isa_dispatch;
use isa_dispatch::{advance, use_avx2};

/// CPU time of the calling thread [s] from /proc/thread-self/schedstat (Linux), so the
/// figures do not depend on how many other processes share the cores.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}
