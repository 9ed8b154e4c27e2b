//! Time to settle against time to load the cached settled state (`Pavement::settle_cached`).
//!
//! `cargo run --release -p pavement --example settle_cache -- [settle_s=0.01] [big_n=0]`
//!
//! The seed-000 wearing layer (default spec, ~6 700 balls) with the FMU's defaults
//! (cohesive bonds, undamped, one thread) is settled `settle_s` under gravity with local
//! damping 0.7 into a fresh cache folder, then a second model loads it; both are checked
//! bitwise equal. With `big_n` > 0, a lattice of about `big_n` balls (2 mm) is settled for
//! 0.05 ms only, for the file size and the load time of a large specimen. Times are CPU
//! times of the calling thread (/proc/thread-self/schedstat); the steal time of the whole
//! machine over each stage is printed beside them.

use std::path::PathBuf;
use std::time::Instant;

use pavement::cohesive::BondStrength;
use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{Kind, Specimen, SpecimenSpec};

/// CPU time of the calling thread [s].
fn cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Steal time of the machine so far [s] (/proc/stat, 100 ticks per second).
fn steal() -> f64 {
    std::fs::read_to_string("/proc/stat")
        .ok()
        .and_then(|s| {
            let l = s.lines().next()?.to_string();
            l.split_whitespace().nth(8)?.parse::<f64>().ok()
        })
        .map_or(f64::NAN, |t| t / 100.0)
}

/// Runs `f`, printing its CPU time, wall time and the steal over it; returns its value
/// and the CPU time.
fn timed<T>(what: &str, f: impl FnOnce() -> T) -> (T, f64) {
    let (c0, s0, w0) = (cpu(), steal(), Instant::now());
    let v = f();
    let (c, s, w) = (cpu() - c0, steal() - s0, w0.elapsed().as_secs_f64());
    println!("{what:<44} CPU {c:>9.4} s   wall {w:>9.4} s   steal (machine) {s:.2} s");
    (v, c)
}

fn params() -> PavementParams {
    PavementParams {
        local_damping: 0.0,
        cohesion: Some(Cohesion {
            gap: 0.1 * 0.003,
            strength: Some(BondStrength {
                sigma_c: 5e6,
                tau_c: 6e6,
                radius_mult: 1.0,
            }),
            min_bonds: 3,
            bond_bottom: true,
        }),
        ..PavementParams::default()
    }
}

fn bits(p: &Pavement) -> Vec<u8> {
    postcard::to_stdvec(&p.save()).expect("state serialises")
}

fn bench(
    name: &str,
    specimen: &Specimen,
    params: PavementParams,
    settle: f64,
    dir: &std::path::Path,
) {
    let grid = Grid {
        nx: 81,
        ny: 41,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.5 * specimen.spec.width,
    };
    println!("== {name}: {} balls, settle {settle} s", specimen.pos.len());
    let (mut fresh, _) = timed("model built (Pavement::new)", || {
        Pavement::new(specimen, params, grid).expect("model")
    });
    println!(
        "   {} particles in the model, dt {:.3e} s, {} steps",
        fresh.len(),
        fresh.dt(),
        (settle / fresh.dt()).ceil()
    );
    timed("key (settle_key)", || fresh.settle_key(settle, 0.7));
    let (r, t_settle) = timed("settled + file written (cache miss)", || {
        fresh.settle_cached(settle, 0.7, dir).expect("settle")
    });
    println!("   {}", r.message());
    if let Ok(file) = std::fs::read(&r.path)
        && file.len() >= pavement::settled::HEADER
    {
        // the state's serialised size before its zero runs were packed (header word 36)
        let mut w = [0u8; 8];
        w.copy_from_slice(&file[36..44]);
        let raw = u64::from_le_bytes(w) as f64;
        println!(
            "   state serialised {:.2} MB, zero runs packed to {:.2} MB ({:.0} %)",
            raw / 1e6,
            file.len() as f64 / 1e6,
            100.0 * file.len() as f64 / raw
        );
    }
    let mut cached = Pavement::new(specimen, params, grid).expect("model");
    let (r2, t_load) = timed("loaded (cache hit, key included)", || {
        cached.settle_cached(settle, 0.7, dir).expect("load")
    });
    println!("   {}", r2.message());
    let same =
        bits(&fresh) == bits(&cached) && fresh.initial_positions() == cached.initial_positions();
    println!(
        "   file {:.2} MB ({:.0} bytes per particle); settle / load CPU = {:.1}; bitwise equal: {same}",
        r.bytes as f64 / 1e6,
        r.bytes as f64 / fresh.len() as f64,
        t_settle / t_load
    );
    assert!(same, "the loaded state differs from the fresh one");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let settle: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.01);
    let big: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("pavement-settle-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let specimens = std::env::var_os("TIREPAVE_SPECIMEN_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("tirepave-specimens"));
    let spec = SpecimenSpec::default();
    let ((specimen, how), _) = timed("seed-000 specimen (load_or_generate)", || {
        Specimen::load_or_generate(&spec, &specimens).expect("specimen")
    });
    println!("   {how:?}");
    bench("seed-000 wearing layer", &specimen, params(), settle, &dir);
    // does the settled state depend on the thread count? (it is part of the key)
    let grid = Grid {
        nx: 2,
        ny: 2,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.15,
    };
    let settled = |threads: usize| {
        let mut p = Pavement::new(
            &specimen,
            PavementParams {
                threads,
                ..params()
            },
            grid,
        )
        .expect("model");
        p.settle(2e-3, 0.7).expect("settle");
        (bits(&p), p.initial_positions().to_vec())
    };
    let ((one, x1), (two, x2)) = (settled(1), settled(2));
    let moved = x1.iter().zip(&x2).filter(|(a, b)| a != b).count();
    println!(
        "settled centres that differ between 1 and 2 threads: {moved} of {}",
        x1.len()
    );
    let differ = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    println!(
        "settled 2 ms on 1 and 2 DEM threads: {} ({differ} of {} state bytes differ)",
        if one == two {
            "bitwise equal"
        } else {
            "different"
        },
        one.len()
    );
    if big > 0 {
        let side = ((big as f64 / 10.0).sqrt().round() * 0.004).max(0.02);
        let lattice = Specimen::generate(&SpecimenSpec {
            kind: Kind::Lattice,
            length: side,
            width: side,
            thickness: 0.04,
            r_min: 0.002,
            r_max: 0.002,
            ..SpecimenSpec::default()
        })
        .expect("lattice");
        let p = PavementParams {
            cohesion: Some(Cohesion {
                gap: 0.1 * 0.002,
                ..params().cohesion.expect("cohesion")
            }),
            ..params()
        };
        bench("lattice", &lattice, p, 5e-5, &dir);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
