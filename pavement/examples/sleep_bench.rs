//! Sleeping particles against all awake: seed 000's wearing layer (cohesive default,
//! undamped) rests unloaded for `--rest` s, then a 0.7 MPa 0.16 × 0.13 m patch passes at
//! `--speed` m/s (gravity off). Both runs start from the identical state; printed: CPU time of the pass,
//! particles awake, and the differences in wheel-path deflection, bottom force and
//! particle positions.
//!
//! `cargo run --release -p pavement --example sleep_bench -- [--speed 30] [--rest 0.002]
//!  [--sleep-speed 1e-5] [--sleep-accel 0.1] [--sleep-steps 200]` (dem_engine's defaults)

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{Specimen, SpecimenSpec};

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// CPU time of this process (user + system) from /proc [s].
fn cpu() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit(')').next()?.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            // fields 14 and 15 of /proc/<pid>/stat (utime, stime, clock ticks); `rest`
            // starts at field 3
            let t = |k: usize| f.get(k).and_then(|w| w.parse::<f64>().ok());
            Some((t(11)? + t(12)?) / 100.0)
        })
        .unwrap_or(0.0)
}

struct Run {
    uz: Vec<f64>,
    fz: Vec<f64>,
    awake: Vec<usize>,
    cpu: f64,
    steps: u64,
    end: Vec<dem_engine::Vector3<f64>>,
}

fn run(specimen: &Specimen, sleep: bool, speed: f64, rest: f64) -> Run {
    let spec = &specimen.spec;
    // Gravity off: the bonded layer is then exactly at rest before the load (its weight is
    // 0.3 % of the patch load); with gravity its elastic sag rings for long, undamped.
    let params = PavementParams {
        gravity: false,
        local_damping: 0.0,
        cohesion: Some(Cohesion::for_r_min(spec.r_min)),
        sleep: sleep.then(|| dem_engine::SleepParams {
            speed: arg("--sleep-speed", 1e-5),
            accel: arg("--sleep-accel", 0.1),
            steps: arg("--sleep-steps", 200.0) as u32,
        }),
        ..PavementParams::default()
    };
    let grid = Grid {
        nx: 81,
        ny: 41,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.15,
    };
    let mut pave = Pavement::new(specimen, params, grid).expect("model");
    let n = grid.len();
    let (lx, ly) = (0.16, 0.13);
    let fz =
        pavement::loads::pressure_field(grid.nx, grid.ny, grid.dx, grid.dy, 0.7e6, 1, |x, y| {
            x.abs() < 0.5 * lx && y.abs() < 0.5 * ly
        });
    let zero = vec![0.0; n];
    let h = 2.5e-4;
    // rest (same for both runs; sleeping lets the quiet layer fall asleep)
    pave.set_field(-1.0, &zero, &zero, &zero);
    pave.advance(rest).expect("rest");
    let path: Vec<u32> = pave
        .surface_ids()
        .iter()
        .copied()
        .filter(|&g| {
            let c = pave.initial_positions()[g as usize];
            (c.y - 0.15).abs() < 0.05 && c.x > 0.05 && c.x < 0.25
        })
        .collect();
    let pass = (0.3 + lx) / speed;
    let steps = (pass / h).round() as usize;
    let (mut uz, mut fzs, mut awake) = (Vec::new(), Vec::new(), Vec::new());
    let s0 = pave.simulation().state.steps;
    let c0 = cpu();
    for k in 0..steps {
        pave.set_field(-0.5 * lx + speed * k as f64 * h, &zero, &zero, &fz);
        pave.advance(h).expect("advance");
        let p = &pave.simulation().state.particles;
        let init = pave.initial_positions();
        uz.push(
            path.iter()
                .map(|&g| p.position(g).z - init[g as usize].z)
                .sum::<f64>()
                / path.len() as f64,
        );
        fzs.push(pave.bottom_force().z);
        awake.push(pave.len() - pave.asleep());
    }
    let cpu = cpu() - c0;
    let p = &pave.simulation().state.particles;
    Run {
        uz,
        fz: fzs,
        awake,
        cpu,
        steps: pave.simulation().state.steps - s0,
        end: (0..pave.len() as u32).map(|g| p.position(g)).collect(),
    }
}

fn main() {
    let speed = arg("--speed", 30.0);
    let rest = arg("--rest", 0.01);
    let spec = SpecimenSpec::default();
    let dir = std::env::var_os("TIREPAVE_SPECIMEN_CACHE")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("tirepave-specimens"));
    let (specimen, _) = Specimen::load_or_generate(&spec, &dir).expect("specimen");
    let a = run(&specimen, false, speed, rest);
    let b = run(&specimen, true, speed, rest);
    let n = a.end.len();
    let peak_a = a.uz.iter().copied().fold(0.0, f64::min);
    let du =
        a.uz.iter()
            .zip(&b.uz)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    let fmax = a.fz.iter().map(|f| f.abs()).fold(0.0, f64::max);
    let dfz =
        a.fz.iter()
            .zip(&b.fz)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    let dx = a
        .end
        .iter()
        .zip(&b.end)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    let mean_awake = b.awake.iter().sum::<usize>() as f64 / b.awake.len() as f64;
    println!(
        "{n} particles, {} DEM steps in the pass at {speed} m/s after {:.1} ms rest",
        a.steps,
        rest * 1e3
    );
    println!(
        "all awake: CPU {:.2} s = {:.3e} s per particle-step",
        a.cpu,
        a.cpu / (n as f64 * a.steps as f64)
    );
    println!(
        "sleeping : CPU {:.2} s = {:.3e} s per particle-step; awake at the pass start {}, mean {:.0}, min {}, at the end {}",
        b.cpu,
        b.cpu / (n as f64 * b.steps as f64),
        b.awake.first().copied().unwrap_or(0),
        mean_awake,
        b.awake.iter().copied().min().unwrap_or(0),
        b.awake.last().copied().unwrap_or(0)
    );
    println!("speed-up {:.2}x", a.cpu / b.cpu.max(1e-9));
    println!(
        "error: wheel-path mean deflection max |diff| {:.3e} m (peak {:.3e} m, {:.2} %); bottom Fz max |diff| {:.1} N (peak {:.0} N, {:.2} %); particle positions at the end max |diff| {:.3e} m",
        du,
        peak_a,
        100.0 * du / peak_a.abs(),
        dfz,
        fmax,
        100.0 * dfz / fmax,
        dx
    );
}
