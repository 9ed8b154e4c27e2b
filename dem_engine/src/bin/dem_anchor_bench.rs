//! Performance anchor: the scene of `../shared/bench/dem_anchor.liggghts` in this engine,
//! optionally side by side with LIGGGHTS.
//!
//! ```text
//! cargo run --release -p dem_engine --bin dem_anchor_bench -- [--threads N] [--steps N]
//!     [--dump PATH | --lattice NSETTLE] [--liggghts] [--liggghts-np P]
//!     [--liggghts-settle N] [--liggghts-steps N]
//! ```
//! Prints seconds per particle-step of both codes, their ratio, peak memory per particle and
//! the per-stage timers of this engine.

use dem_engine::contact::HertzMindlin;
use dem_engine::scene::{ANCHOR_BOX, ANCHOR_DENSITY, anchor_lattice, read_liggghts_dump};
use dem_engine::{Params, Simulation, Vector3, Wall};
use std::process::Command;
use std::time::Instant;

/// User + system CPU time of this process (s), from /proc/self/stat (clock ticks of 10 ms).
fn cpu_time() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let tick = |k: usize| f.get(k).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

fn peak_rss_kb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

struct Args {
    threads: usize,
    steps: u64,
    dump: String,
    lattice: Option<u64>,
    liggghts: bool,
    lig_np: usize,
    lig_settle: u64,
    lig_steps: u64,
    mu: f64,
    chunks: u64,
    skin: f64,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        threads: 1,
        steps: 2000,
        dump: String::new(),
        lattice: None,
        liggghts: false,
        lig_np: 1,
        lig_settle: 20000,
        lig_steps: 5000,
        mu: 0.8,
        chunks: 10,
        skin: 0.0004,
    };
    // default dump path: ../shared relative to the repository root (this crate's parent)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    a.dump = root
        .join("../shared/bench/dem_anchor_settled.dump")
        .to_string_lossy()
        .into_owned();
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let num = |i: usize| -> Result<u64, String> {
        v.get(i + 1)
            .ok_or(format!("{} needs a value", v[i]))?
            .parse()
            .map_err(|e| format!("{}: {e}", v[i]))
    };
    while i < v.len() {
        match v[i].as_str() {
            "--threads" => a.threads = num(i)? as usize,
            "--steps" => a.steps = num(i)?,
            "--dump" => a.dump = v.get(i + 1).ok_or("--dump needs a path")?.clone(),
            "--lattice" => a.lattice = Some(num(i)?),
            "--liggghts" => {
                a.liggghts = true;
                i += 1;
                continue;
            }
            "--liggghts-np" => a.lig_np = num(i)? as usize,
            "--liggghts-settle" => a.lig_settle = num(i)?,
            "--liggghts-steps" => a.lig_steps = num(i)?,
            "--chunks" => a.chunks = num(i)?.max(1),
            "--skin" => a.skin = v.get(i + 1).ok_or("--skin needs a value")?.parse().map_err(|e| format!("--skin: {e}"))?,
            "--mu" => a.mu = v.get(i + 1).ok_or("--mu needs a value")?.parse().map_err(|e| format!("--mu: {e}"))?,
            "-h" | "--help" => return Err("usage: dem_anchor_bench [--threads N] [--steps N] [--dump PATH | --lattice NSETTLE] [--liggghts] [--liggghts-np P] [--liggghts-settle N] [--liggghts-steps N] [--chunks K] [--mu MU] [--skin M]".into()),
            o => return Err(format!("unknown argument {o}")),
        }
        i += 2;
    }
    Ok(a)
}

/// LIGGGHTS timings: (loop time per particle-step over the whole timed phase, fastest
/// chunk, median chunk, memory per particle, atoms). The timed phase of the spec script is
/// run as `chunks` consecutive `run` commands (a temporary copy of the script differing
/// only in that last line), so both codes are also compared on their least-disturbed chunk.
fn run_liggghts(a: &Args) -> Result<(f64, f64, f64, f64, usize), String> {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/bench/dem_anchor.liggghts");
    let text =
        std::fs::read_to_string(&script).map_err(|e| format!("{}: {e}", script.display()))?;
    let per = (a.lig_steps / a.chunks).max(1);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let last = lines
        .iter()
        .rposition(|l| l.trim_start().starts_with("run"))
        .ok_or("no run command in the script")?;
    lines[last] = (0..a.chunks)
        .map(|_| format!("run {per}"))
        .collect::<Vec<_>>()
        .join("\n");
    let dir = std::env::temp_dir().join(format!("dem_anchor_lig_{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let tmp = dir.join("bench.liggghts");
    std::fs::write(&tmp, lines.join("\n") + "\n").map_err(|e| e.to_string())?;
    let mut cmd = if a.lig_np > 1 {
        let mut c = Command::new("mpirun");
        c.args([
            "--allow-run-as-root",
            "-np",
            &a.lig_np.to_string(),
            "liggghts",
        ]);
        c
    } else {
        Command::new("liggghts")
    };
    cmd.current_dir(&dir)
        .args(["-echo", "screen", "-in"])
        .arg(&tmp)
        .args([
            "-var",
            "nsettle",
            &a.lig_settle.to_string(),
            "-var",
            "px",
            &a.lig_np.to_string(),
        ]);
    eprintln!(
        "running LIGGGHTS ({} settle + {} x {per} timed steps, {} process(es)) ...",
        a.lig_settle, a.chunks, a.lig_np
    );
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start liggghts: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    // "Loop time of T on P procs for S steps with N atoms"
    let loops: Vec<(f64, f64, usize)> = text
        .lines()
        .filter(|l| l.starts_with("Loop time of"))
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            Some((
                w.get(3)?.parse().ok()?,
                w.get(8)?.parse().ok()?,
                w.get(11)?.parse().ok()?,
            ))
        })
        .collect();
    if loops.len() < 2 {
        return Err(format!(
            "LIGGGHTS printed {} 'Loop time' lines; stderr: {}",
            loops.len(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let timed = &loops[1..];
    let atoms = timed[0].2;
    let mut per_ps: Vec<f64> = timed.iter().map(|(t, s, n)| t / (s * *n as f64)).collect();
    let total = timed.iter().map(|x| x.0).sum::<f64>()
        / (timed.iter().map(|x| x.1).sum::<f64>() * atoms as f64);
    per_ps.sort_by(f64::total_cmp);
    let mem = text
        .lines()
        .rfind(|l| l.starts_with("Memory usage per processor"))
        .and_then(|l| {
            l.split_whitespace()
                .nth(5)
                .and_then(|x| x.parse::<f64>().ok())
        })
        .unwrap_or(f64::NAN);
    let _ = std::fs::remove_dir_all(&dir);
    Ok((
        total,
        per_ps[0],
        per_ps[per_ps.len() / 2],
        mem * 1e6 * a.lig_np as f64 / atoms as f64,
        atoms,
    ))
}

fn main() {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "dem_anchor_bench: threads {}, steps {}, load average {}",
        a.threads,
        a.steps,
        load.trim()
    );
    let rss0 = peak_rss_kb().unwrap_or(0.0);
    let particles = match a.lattice {
        Some(_) => anchor_lattice(9, 15485863),
        None => match read_liggghts_dump(&a.dump, ANCHOR_DENSITY) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        },
    };
    let n = particles.len();
    let params = Params {
        gravity: Vector3::new(0.0, 0.0, -9.81),
        dt: Some(1e-5),
        skin: Some(a.skin),
        threads: a.threads,
        ..Params::default()
    };
    let model = HertzMindlin::material(5e7, 0.3, 0.5, a.mu);
    let mut sim = match Simulation::new(model, params, particles) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    for w in Wall::box_walls(Vector3::zeros(), Vector3::from(ANCHOR_BOX)) {
        sim.add_wall(w);
    }
    if let Some(ns) = a.lattice {
        println!("settling the lattice for {ns} steps ...");
        if let Err(e) = sim.run(ns) {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
    // warm-up (first force evaluation and list build) outside the timed loop
    if let Err(e) = sim.run(10) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    sim.counters = Default::default();
    let c0 = cpu_time();
    let t0 = Instant::now();
    let per = (a.steps / a.chunks).max(1);
    let mut chunk_ps = Vec::new();
    for _ in 0..a.chunks {
        let tc = Instant::now();
        if let Err(e) = sim.run(per) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        chunk_ps.push(tc.elapsed().as_secs_f64() / (per as f64 * n as f64));
    }
    let wall = t0.elapsed().as_secs_f64();
    let steps = per * a.chunks;
    let ours = wall / (steps as f64 * n as f64);
    let ours_cpu = (cpu_time() - c0) / (steps as f64 * n as f64);
    chunk_ps.sort_by(f64::total_cmp);
    let (ours_min, ours_med) = (chunk_ps[0], chunk_ps[chunk_ps.len() / 2]);
    let rss = peak_rss_kb().unwrap_or(f64::NAN);
    let e = sim.energy();
    println!(
        "particles {n}, dt {:e} s, kinetic energy {:.4e} J, contacts {}",
        sim.dt(),
        e.translational + e.rotational,
        sim.counters.contacts
    );
    println!("{}", sim.counters);
    println!(
        "dem_engine : {ours:.3e} s per particle-step over {steps} steps (fastest chunk {ours_min:.3e}, median {ours_med:.3e}); CPU time {ours_cpu:.3e}; {} thread(s); peak RSS {:.0} B/particle (process; {:.0} B/particle above start)",
        a.threads,
        rss * 1024.0 / n as f64,
        (rss - rss0) * 1024.0 / n as f64
    );
    if a.liggghts {
        match run_liggghts(&a) {
            Ok((lig, lmin, lmed, mem, atoms)) => {
                println!(
                    "LIGGGHTS   : {lig:.3e} s per particle-step over {} steps (fastest chunk {lmin:.3e}, median {lmed:.3e}); {} process(es), {atoms} atoms; memory {mem:.0} B/particle ('Memory usage' line)",
                    (a.lig_steps / a.chunks).max(1) * a.chunks,
                    a.lig_np
                );
                println!(
                    "ratio LIGGGHTS / dem_engine: total {:.2}, fastest chunks {:.2}, median chunks {:.2}",
                    lig / ours,
                    lmin / ours_min,
                    lmed / ours_med
                );
            }
            Err(e) => println!("LIGGGHTS not run: {e}"),
        }
    }
}
