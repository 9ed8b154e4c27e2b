//! Performance anchor: the scene of `../shared/bench/dem_anchor.liggghts` in this engine,
//! side by side with LIGGGHTS when `--liggghts` is given.
//!
//! ```text
//! cargo run --release -p dem_engine --bin dem_anchor_bench -- [--threads N[,M...]] [--steps N]
//!     [--near FRACTION]
//!     [--chunks K] [--rounds R] [--dump PATH | --lattice NSETTLE]
//!     [--liggghts] [--liggghts-np P] [--liggghts-steps N] [--liggghts-spec [--liggghts-settle N]]
//! ```
//!
//! Both codes time the *identical* state: the settled bed of
//! `../shared/bench/dem_anchor_settled.dump` (default path relative to the repository root).
//! LIGGGHTS gets it as a data file written from the dump, with the spec script's model, wall,
//! neighbour and integrator lines verbatim (`--liggghts-spec` instead runs the spec script
//! itself: lattice, 20 000 settling steps, then the timed phase). The timed runs are split
//! into `K` chunks and the whole comparison is repeated `R` times, alternating the codes, so
//! that the fastest and median chunks of both codes are compared under the same (shared,
//! fluctuating) machine load, besides the totals. `--threads 1,2` times our engine with each
//! thread count in every round (same state, alternating) and prints the speed-up of every
//! count over the first one. A count may carry variant letters: `h` hands every stage over
//! from the calling thread (`Params::pool_loop = false`; the default since session 5 runs
//! the step loop on a pool worker, `p` says so explicitly), `i` initialises the force
//! arrays in a pass of their own (`Params::init_in_kick = false`), `w` keeps a worker
//! polling between stages (`Params::spin_wait`, the default since session 5), `n` lets it
//! sleep between stages instead (`spin_wait = false`), `k` uses four chunks per thread
//! (`Params::chunks_per_thread = 4`), `s` splits the closed-contact kernel
//! (`Params::split_kernel`), e.g. `--threads 1,2,2w,2k,2h,2hi`.

use dem_engine::contact::HertzMindlin;
use dem_engine::scene::{ANCHOR_BOX, ANCHOR_DENSITY, anchor_lattice, read_liggghts_dump};
use dem_engine::{Params, Particles, Simulation, Vector3, Wall};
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

/// One configuration of our engine: thread count and variant flags.
#[derive(Clone, Copy)]
struct Variant {
    threads: usize,
    pool_loop: bool,
    split: bool,
    init_in_kick: bool,
    spin_wait: bool,
    chunks_per_thread: usize,
    /// the letters given after the count
    letters: [u8; 6],
}

#[derive(Clone)]
struct Args {
    /// every configuration to time
    threads: Vec<Variant>,
    steps: u64,
    chunks: u64,
    rounds: u64,
    dump: String,
    lattice: Option<u64>,
    liggghts: bool,
    lig_np: usize,
    lig_spec: bool,
    lig_settle: u64,
    lig_steps: u64,
    mu: f64,
    skin: f64,
    near: Option<f64>,
}

const USAGE: &str = "usage: dem_anchor_bench [--threads N[,M...]] [--steps N] [--chunks K] [--rounds R] [--dump PATH | --lattice NSETTLE] [--liggghts] [--liggghts-np P] [--liggghts-steps N] [--liggghts-spec] [--liggghts-settle N] [--mu MU] [--skin M] [--near FRACTION]";

fn parse() -> Result<Args, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut a = Args {
        threads: vec![variant(1, "").unwrap_or_else(|e| fail(e))],
        steps: 2000,
        chunks: 10,
        rounds: 1,
        dump: root
            .join("../shared/bench/dem_anchor_settled.dump")
            .to_string_lossy()
            .into_owned(),
        lattice: None,
        liggghts: false,
        lig_np: 1,
        lig_spec: false,
        lig_settle: 20000,
        lig_steps: 2000,
        mu: 0.8,
        skin: 0.0004,
        near: None,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let val = |i: usize| -> Result<&String, String> {
            v.get(i + 1).ok_or(format!("{} needs a value", v[i]))
        };
        let num = |i: usize| -> Result<u64, String> {
            val(i)?.parse().map_err(|e| format!("{}: {e}", v[i]))
        };
        let flt = |i: usize| -> Result<f64, String> {
            val(i)?.parse().map_err(|e| format!("{}: {e}", v[i]))
        };
        let mut flag = false;
        match v[i].as_str() {
            "--threads" => {
                a.threads = val(i)?
                    .split(',')
                    .map(|t| {
                        let t = t.trim();
                        // variant letters after the count (see the module docs)
                        let digits = t.trim_end_matches(|c: char| c.is_ascii_alphabetic());
                        let flags = &t[digits.len()..];
                        digits
                            .parse::<usize>()
                            .map_err(|e| format!("--threads {t}: {e}"))
                            .and_then(|n| {
                                variant(n, flags).map_err(|e| format!("--threads {t}: {e}"))
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
            }
            "--steps" => a.steps = num(i)?,
            "--chunks" => a.chunks = num(i)?.max(1),
            "--rounds" => a.rounds = num(i)?.max(1),
            "--dump" => a.dump = val(i)?.clone(),
            "--lattice" => a.lattice = Some(num(i)?),
            "--liggghts" => {
                a.liggghts = true;
                flag = true;
            }
            "--liggghts-spec" => {
                a.lig_spec = true;
                flag = true;
            }
            "--liggghts-np" => a.lig_np = num(i)?.max(1) as usize,
            "--liggghts-settle" => a.lig_settle = num(i)?,
            "--liggghts-steps" => a.lig_steps = num(i)?,
            "--mu" => a.mu = flt(i)?,
            "--skin" => a.skin = flt(i)?,
            "--near" => a.near = Some(flt(i)?),
            "-h" | "--help" => return Err(USAGE.into()),
            o => return Err(format!("unknown argument {o}\n{USAGE}")),
        }
        i += if flag { 1 } else { 2 };
    }
    Ok(a)
}

/// LAMMPS/LIGGGHTS data file (atom_style granular) of the particle set.
fn write_data_file(p: &Particles, path: &std::path::Path) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut s = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        s,
        "dem_anchor_settled.dump as a LIGGGHTS data file (written by dem_anchor_bench)\n"
    )?;
    writeln!(s, "{} atoms\n1 atom types\n", p.len())?;
    writeln!(
        s,
        "0 {} xlo xhi\n0 {} ylo yhi\n0 {} zlo zhi\n",
        ANCHOR_BOX[0], ANCHOR_BOX[1], ANCHOR_BOX[2]
    )?;
    writeln!(s, "Atoms\n")?;
    for g in 0..p.len() as u32 {
        let i = p.idx(g);
        let x = p.pos[i];
        writeln!(
            s,
            "{} 1 {:e} {} {:e} {:e} {:e}",
            g + 1,
            2.0 * p.radius[i],
            ANCHOR_DENSITY,
            x.x,
            x.y,
            x.z
        )?;
    }
    writeln!(s, "\nVelocities\n")?;
    for g in 0..p.len() as u32 {
        let i = p.idx(g);
        let (v, w) = (p.vel[i], p.omega[i]);
        writeln!(
            s,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            g + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        )?;
    }
    s.flush()
}

/// The LIGGGHTS input: the spec script with its timed `run` split into `chunks` runs; in
/// dump mode the lattice/settling lines are replaced by `read_data` of the settled bed.
fn liggghts_script(a: &Args, data: &std::path::Path) -> Result<String, String> {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/bench/dem_anchor.liggghts");
    let text =
        std::fs::read_to_string(&script).map_err(|e| format!("{}: {e}", script.display()))?;
    let per = (a.lig_steps / a.chunks).max(1);
    let runs: Vec<String> = (0..a.chunks).map(|_| format!("run {per}")).collect();
    let mut out = Vec::new();
    if a.lig_spec {
        let lines: Vec<&str> = text.lines().collect();
        let last = lines
            .iter()
            .rposition(|l| l.trim_start().starts_with("run"))
            .ok_or("no run command in the script")?;
        for (k, l) in lines.iter().enumerate() {
            if k == last {
                out.extend(runs.iter().cloned());
            } else {
                out.push(l.to_string());
            }
        }
    } else {
        // keep the model lines verbatim, drop box/lattice creation and the settling phase
        let keep = |l: &str| {
            let w = l.split_whitespace().next().unwrap_or("");
            matches!(
                w,
                "variable"
                    | "atom_style"
                    | "atom_modify"
                    | "boundary"
                    | "newton"
                    | "communicate"
                    | "processors"
                    | "units"
            )
        };
        let model = |l: &str| {
            let w: Vec<&str> = l.split_whitespace().collect();
            match w.first().copied() {
                Some("neighbor" | "neigh_modify" | "pair_style" | "pair_coeff" | "timestep") => {
                    true
                }
                Some("fix") => !matches!(w.get(1).copied(), Some("ts")),
                _ => false,
            }
        };
        for l in text.lines().filter(|l| keep(l)) {
            out.push(l.to_string());
        }
        out.push(format!("read_data {}", data.display()));
        for l in text.lines().filter(|l| model(l)) {
            out.push(l.to_string());
        }
        out.push("thermo_style custom step atoms ke cpu".into());
        out.push(format!("thermo {per}"));
        out.push("thermo_modify lost ignore norm no".into());
        out.extend(runs);
    }
    Ok(out.join("\n") + "\n")
}

/// Run LIGGGHTS; returns (chunk seconds per particle-step, memory per particle from its
/// 'Memory usage' line, peak RSS per particle and user+system CPU seconds of the whole run
/// from /usr/bin/time if available).
fn lig_dir() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("dem_anchor_lig_{}", std::process::id()))
}

/// (chunk s per particle-step, memory per particle, peak RSS per particle, CPU seconds)
type LigRun = (Vec<f64>, f64, Option<f64>, Option<f64>);

fn run_liggghts(a: &Args) -> Result<LigRun, String> {
    let dir = lig_dir();
    let data = dir.join("anchor_settled.data");
    let input = dir.join("bench.liggghts");
    std::fs::write(&input, liggghts_script(a, &data)?).map_err(|e| e.to_string())?;
    let gnu_time = std::path::Path::new("/usr/bin/time").exists();
    let np = a.lig_np.to_string();
    let nsettle = a.lig_settle.to_string();
    let mut argv: Vec<&str> = Vec::new();
    if gnu_time {
        argv.extend(["/usr/bin/time", "-f", "MAXRSS_KB %M CPU_S %U %S"]);
    }
    if a.lig_np > 1 {
        argv.extend(["mpirun", "--allow-run-as-root", "-np", &np]);
    }
    argv.extend([
        "liggghts", "-echo", "screen", "-var", "px", &np, "-var", "nsettle", &nsettle, "-in",
    ]);
    let mut cmd = Command::new(argv[0]);
    cmd.current_dir(&dir).args(&argv[1..]).arg(&input);
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start liggghts: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    // "Loop time of T on P procs for S steps with N atoms"
    let loops: Vec<(f64, f64, f64)> = text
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
    let skip = if a.lig_spec { 1 } else { 0 };
    if loops.len() <= skip {
        return Err(format!(
            "LIGGGHTS printed {} 'Loop time' lines; end of its output:\n{}\n{}",
            loops.len(),
            text.lines()
                .rev()
                .take(15)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join("\n"),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let atoms = loops[skip].2;
    let chunks: Vec<f64> = loops[skip..].iter().map(|(t, s, n)| t / (s * n)).collect();
    let mem = text
        .lines()
        .rfind(|l| l.starts_with("Memory usage per processor"))
        .and_then(|l| {
            l.split_whitespace()
                .nth(5)
                .and_then(|x| x.parse::<f64>().ok())
        })
        .unwrap_or(f64::NAN)
        * 1e6
        * a.lig_np as f64
        / atoms;
    let err = String::from_utf8_lossy(&out.stderr);
    let tl: Vec<&str> = err
        .lines()
        .rfind(|l| l.starts_with("MAXRSS_KB"))
        .map(|l| l.split_whitespace().collect())
        .unwrap_or_default();
    let rss = tl
        .get(1)
        .and_then(|x| x.parse::<f64>().ok())
        .map(|kb| kb * 1024.0 * a.lig_np as f64 / atoms);
    let cpu = match (
        tl.get(3).and_then(|x| x.parse::<f64>().ok()),
        tl.get(4).and_then(|x| x.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => Some(u + s),
        _ => None,
    };
    Ok((chunks, mem, rss, cpu))
}

fn stats(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    (s[0], s[s.len() / 2], v.iter().sum::<f64>() / v.len() as f64)
}

fn fail(e: impl std::fmt::Display) -> ! {
    eprintln!("{e}");
    std::process::exit(1)
}

/// Configuration of `threads` with variant letters `flags` (`p`, `h`, `i`, `w`, `n`, `k`, `s`).
fn variant(threads: usize, flags: &str) -> Result<Variant, String> {
    if threads == 0 {
        return Err("a thread count must be >= 1".into());
    }
    if let Some(c) = flags.chars().find(|c| !"phiwnks".contains(*c)) {
        return Err(format!("unknown variant letter {c}"));
    }
    if flags.len() > 6
        || (flags.contains('p') && flags.contains('h'))
        || (flags.contains('w') && flags.contains('n'))
    {
        return Err("at most one of p, h, one of w, n and each letter once".into());
    }
    let d = Params::default();
    let mut letters = [0u8; 6];
    letters[..flags.len()].copy_from_slice(flags.as_bytes());
    Ok(Variant {
        threads,
        pool_loop: if flags.contains('h') {
            false
        } else {
            flags.contains('p') || d.pool_loop
        },
        split: flags.contains('s') || d.split_kernel,
        init_in_kick: !flags.contains('i') && d.init_in_kick,
        spin_wait: if flags.contains('n') {
            false
        } else {
            flags.contains('w') || d.spin_wait
        },
        chunks_per_thread: if flags.contains('k') {
            4
        } else {
            d.chunks_per_thread
        },
        letters,
    })
}

/// Label of a configuration: the thread count and its variant letters.
fn label(c: &Variant) -> String {
    let l: String = c
        .letters
        .iter()
        .filter(|&&b| b != 0)
        .map(|&b| b as char)
        .collect();
    format!("{}{l}", c.threads)
}

/// One of our engine's configurations (a thread count) and what it measured.
struct Ours {
    threads: usize,
    label: String,
    sim: Simulation<HertzMindlin>,
    start: dem_engine::State<dem_engine::Vector3<f64>>,
    chunks: Vec<f64>,
    cpu: f64,
    /// peak RSS after this engine's warm-up and the growth it caused (kB)
    rss: f64,
    rss_own: f64,
}

/// Work of every thread chunk: rows (spheres), listed pairs, closed sphere–sphere contacts
/// (by the row that owns them), wall pairs and closed wall contacts.
fn print_balance(sim: &Simulation<HertzMindlin>) {
    let nl = &sim.state.neighbors;
    let p = &sim.state.particles;
    let cf = sim.contact_forces();
    for (k, c) in nl.chunks.iter().enumerate() {
        let mine = |i: usize| (c.row0..c.row1).contains(&i);
        let closed = cf
            .iter()
            .filter(|f| f.j.is_some() && mine(p.idx(f.i)))
            .count();
        let wall = cf
            .iter()
            .filter(|f| f.j.is_none() && mine(p.idx(f.i)))
            .count();
        println!(
            "chunk {k}: rows {}, pairs {}, closed contacts {closed}, wall pairs {}, wall contacts {wall}",
            c.row1 - c.row0,
            nl.row_start[c.row1] - nl.row_start[c.row0],
            c.w1 - c.w0
        );
    }
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let tl: Vec<String> = a.threads.iter().map(label).collect();
    println!(
        "dem_anchor_bench: threads {}, steps {} x {} rounds, load average {}",
        tl.join(","),
        a.steps,
        a.rounds,
        load.trim()
    );
    let rss0 = peak_rss_kb().unwrap_or(0.0);
    let particles = match a.lattice {
        Some(_) => anchor_lattice(9, 15485863),
        None => read_liggghts_dump(&a.dump, ANCHOR_DENSITY).unwrap_or_else(|e| fail(e)),
    };
    if a.liggghts && !a.lig_spec {
        let dir = lig_dir();
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| fail(e));
        write_data_file(&particles, &dir.join("anchor_settled.data")).unwrap_or_else(|e| fail(e));
    }
    let n = particles.len();
    let mut ours: Vec<Ours> = Vec::new();
    let mut particles = Some(particles);
    for (k, var) in a.threads.iter().enumerate() {
        let threads = var.threads;
        // the last engine takes the particle set, the others a copy
        let ps = if k + 1 == a.threads.len() {
            particles.take()
        } else {
            particles.clone()
        };
        let Some(ps) = ps else {
            break;
        };
        let rss_before = peak_rss_kb().unwrap_or(0.0);
        let params = Params {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            dt: Some(1e-5),
            skin: Some(a.skin),
            threads,
            near_fraction: a.near.unwrap_or(Params::default().near_fraction),
            pool_loop: var.pool_loop,
            split_kernel: var.split,
            init_in_kick: var.init_in_kick,
            spin_wait: var.spin_wait,
            chunks_per_thread: var.chunks_per_thread,
            ..Params::default()
        };
        let model = HertzMindlin::material(5e7, 0.3, 0.5, a.mu);
        let mut sim = Simulation::new(model, params, ps).unwrap_or_else(|e| fail(e));
        for w in Wall::box_walls(Vector3::zeros(), Vector3::from(ANCHOR_BOX)) {
            sim.add_wall(w);
        }
        if let Some(ns) = a.lattice {
            println!("settling the lattice for {ns} steps ({threads} thread(s)) ...");
            sim.run(ns).unwrap_or_else(|e| fail(e));
        }
        sim.run(10).unwrap_or_else(|e| fail(e)); // warm-up: first list build and forces
        if threads > 1 {
            print_balance(&sim);
        }
        // peak RSS before the rollback copy below (with several thread counts it includes
        // the engines set up before this one)
        let rss = peak_rss_kb().unwrap_or(f64::NAN);
        let start = sim.save_state();
        sim.counters = Default::default();
        ours.push(Ours {
            threads,
            label: label(var),
            sim,
            start,
            chunks: Vec::new(),
            cpu: 0.0,
            rss,
            rss_own: rss - rss_before,
        });
    }
    let per = (a.steps / a.chunks).max(1);
    let mut lig = Vec::new();
    let (mut lig_mem, mut lig_rss) = (f64::NAN, None);
    let (mut lig_cpu, mut lig_cpu_steps) = (0.0, 0.0);
    // LIGGGHTS setup CPU (start, read_data, first neighbour list): a run with 1-step chunks
    let lig_setup_cpu = if a.liggghts {
        let cal = Args {
            lig_steps: a.chunks,
            ..a.clone()
        };
        run_liggghts(&cal).ok().and_then(|r| r.3)
    } else {
        None
    };
    for round in 0..a.rounds {
        for o in ours.iter_mut() {
            o.sim.restore_state(&o.start); // every round times the same state
            let c0 = cpu_time();
            for _ in 0..a.chunks {
                let tc = Instant::now();
                o.sim.run(per).unwrap_or_else(|e| fail(e));
                o.chunks
                    .push(tc.elapsed().as_secs_f64() / (per as f64 * n as f64));
            }
            o.cpu += cpu_time() - c0;
        }
        if a.liggghts {
            eprintln!(
                "round {}: running LIGGGHTS ({} x {} steps, {} process(es)) ...",
                round + 1,
                a.chunks,
                (a.lig_steps / a.chunks).max(1),
                a.lig_np
            );
            match run_liggghts(&a) {
                Ok((c, m, r, cp)) => {
                    lig.extend(c);
                    lig_mem = m;
                    lig_rss = r.or(lig_rss);
                    if let (Some(cp), Some(c0)) = (cp, lig_setup_cpu) {
                        lig_cpu += cp - c0;
                        lig_cpu_steps += ((a.lig_steps / a.chunks).max(1) * a.chunks - a.chunks)
                            as f64
                            * n as f64;
                    }
                }
                Err(e) => {
                    println!("LIGGGHTS not run: {e}");
                    break;
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(lig_dir());
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at the end {}", load.trim());
    // (threads, mean, fastest, median, CPU) of every configuration
    let mut rows: Vec<(String, f64, f64, f64, f64)> = Vec::new();
    for o in ours.iter_mut() {
        let e = o.sim.energy();
        println!(
            "--- {} thread(s) [{}]: particles {n}, dt {:e} s, kinetic energy {:.4e} J, contacts {}",
            o.threads,
            o.label,
            o.sim.dt(),
            e.translational + e.rotational,
            o.sim.counters.contacts
        );
        o.sim.counters.pairs = o.sim.state.neighbors.partner.len();
        println!("{}", o.sim.counters);
        let (omin, omed, omean) = stats(&o.chunks);
        let ocpu = o.cpu / (o.chunks.len() as f64 * per as f64 * n as f64);
        println!(
            "dem_engine : {omean:.3e} s per particle-step (mean of {} chunks of {per} steps; fastest {omin:.3e}, median {omed:.3e}); CPU time {ocpu:.3e}; {} thread(s) [{}]; peak RSS {:.0} B/particle ({:.0} above the process start; this engine's own growth {:.0}; before the rollback snapshot the benchmark keeps)",
            o.chunks.len(),
            o.threads,
            o.label,
            o.rss * 1024.0 / n as f64,
            (o.rss - rss0) * 1024.0 / n as f64,
            o.rss_own * 1024.0 / n as f64
        );
        rows.push((o.label.clone(), omean, omin, omed, ocpu));
    }
    if rows.len() > 1 {
        let b = &rows[0];
        for r in &rows[1..] {
            println!(
                "speed-up [{}] / [{}]: wall-clock mean {:.2}, fastest {:.2}, median {:.2}; CPU time per particle-step {:.3e} vs {:.3e} (all threads)",
                r.0,
                b.0,
                b.1 / r.1,
                b.2 / r.2,
                b.3 / r.3,
                r.4,
                b.4
            );
        }
    }
    if !lig.is_empty() {
        let (lmin, lmed, lmean) = stats(&lig);
        println!(
            "LIGGGHTS   : {lmean:.3e} s per particle-step (mean of {} chunks; fastest {lmin:.3e}, median {lmed:.3e}); {} process(es); memory {lig_mem:.0} B/particle ('Memory usage'){}",
            lig.len(),
            a.lig_np,
            lig_rss
                .map(|r| format!(", peak RSS {r:.0} B/particle"))
                .unwrap_or_default()
        );
        let lc = (lig_cpu_steps > 0.0).then(|| lig_cpu / lig_cpu_steps);
        if let Some(lc) = lc {
            println!(
                "LIGGGHTS   : CPU time {lc:.3e} s per particle-step (whole-run CPU minus a setup-only calibration run)"
            );
        }
        for (t, omean, omin, omed, ocpu) in rows.iter().cloned() {
            let cpu = lc
                .map(|lc| format!("; CPU time {:.2}", lc / ocpu))
                .unwrap_or_default();
            println!(
                "ratio LIGGGHTS ({} process(es)) / dem_engine [{t}]: wall-clock mean {:.2}, fastest {:.2}, median {:.2}{cpu}",
                a.lig_np,
                lmean / omean,
                lmin / omin,
                lmed / omed
            );
        }
    }
}
