//! The settled-state cache (`Pavement::settle_cached`, `pavement::settled`): a second
//! instantiation loads the settled state and is bitwise the freshly settled one (and stays
//! so under load); a corrupt, truncated, mismatched or older file is detected and rebuilt;
//! every parameter of the settling changes the key, the grid does not; a folder that
//! cannot be written is reported and the settled state still used.

use std::path::PathBuf;

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::settled::{SETTLED_FORMAT, SettleSource};
use pavement::specimen::{AggregateModel, Kind, Specimen, SpecimenSpec};

/// Seed 002's three layers at a quarter thickness with rigid clumps, 0.04 × 0.04 × 0.045 m
/// (10 × 10 × 11 balls of 2 mm): bonds, clumps and walls are all in the settled state.
fn spec() -> SpecimenSpec {
    SpecimenSpec {
        kind: Kind::Seed002,
        length: 0.04,
        width: 0.04,
        thickness: 0.045,
        r_min: 0.002,
        r_max: 0.002,
        seed: 3,
        aggregate_model: AggregateModel::RigidClump,
        ..SpecimenSpec::default()
    }
}

fn grid(n: usize) -> Grid {
    Grid {
        nx: n,
        ny: n,
        dx: 0.004,
        dy: 0.004,
        y_centre: 0.02,
    }
}

/// The FMU's cohesive default: undamped, bonded, gravity on.
fn params() -> PavementParams {
    PavementParams {
        local_damping: 0.0,
        cohesion: Some(Cohesion::for_r_min(0.002)),
        ..PavementParams::default()
    }
}

fn build(s: &SpecimenSpec, p: PavementParams, g: Grid) -> Pavement {
    // the main specimen generated once per test binary
    static MAIN: std::sync::OnceLock<Specimen> = std::sync::OnceLock::new();
    if *s == spec() {
        let sp = MAIN.get_or_init(|| Specimen::generate(s).unwrap());
        return Pavement::new(sp, p, g).unwrap();
    }
    Pavement::new(&Specimen::generate(s).unwrap(), p, g).unwrap()
}

/// A fresh temporary folder.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pavement-settled-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every bit of the DEM state and of the initial (settled) centres.
fn bits(p: &Pavement) -> Vec<u8> {
    let mut b = postcard::to_stdvec(&p.save()).unwrap();
    for c in p.initial_positions() {
        for x in [c.x, c.y, c.z] {
            b.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }
    b
}

/// Loads the top for 0.3 ms (a plate of 0.1 MPa over the grid) and returns the state.
fn loaded_run(p: &mut Pavement) -> Vec<u8> {
    let n = p.grid().len();
    let fz = vec![-1e5 * 0.004 * 0.004; n];
    let zero = vec![0.0; n];
    p.set_field(0.02, &zero, &zero, &fz);
    p.advance(3e-4).unwrap();
    bits(p)
}

const SETTLE: f64 = 1e-3;
const ALPHA: f64 = 0.7;

#[test]
fn a_cached_settled_state_is_bitwise_the_fresh_one_and_stays_so_under_load() {
    let d = dir("identity");
    let (s, p, g) = (spec(), params(), grid(10));
    // reference: settled without any cache
    let mut plain = build(&s, p, g);
    let (v0, b0) = plain.settle(SETTLE, ALPHA).unwrap();
    let mut fresh = build(&s, p, g);
    let first = fresh.settle_cached(SETTLE, ALPHA, &d).unwrap();
    assert_eq!(first.source, SettleSource::Settled, "{}", first.message());
    assert!(first.write_error.is_none(), "{}", first.message());
    assert!(
        first.path.exists() && first.bytes > 0,
        "{}",
        first.message()
    );
    let mut cached = build(&s, p, g);
    let second = cached.settle_cached(SETTLE, ALPHA, &d).unwrap();
    assert_eq!(second.source, SettleSource::Loaded, "{}", second.message());
    assert_eq!(second.bytes, first.bytes);
    println!(
        "{} particles, {} clumps: {}",
        fresh.len(),
        fresh.clumps(),
        first.message()
    );
    // the settling did something: the centres moved
    let raw = build(&s, p, g);
    assert_ne!(raw.initial_positions(), cached.initial_positions());
    let reference = bits(&plain);
    assert!(
        bits(&fresh) == reference,
        "settle_cached (miss) differs from settle"
    );
    assert!(
        bits(&cached) == reference,
        "the loaded state differs from the fresh one"
    );
    assert_eq!(second.vmax.to_bits(), v0.to_bits());
    assert_eq!(second.bottom, b0);
    assert_eq!(cached.simulation().state.time, 0.0);
    assert_eq!(cached.simulation().params().local_damping, 0.0);
    // under load the three runs stay bitwise equal
    let (a, b, c) = (
        loaded_run(&mut plain),
        loaded_run(&mut fresh),
        loaded_run(&mut cached),
    );
    assert!(a != reference, "the load moved nothing");
    assert!(b == a && c == a, "the loaded runs differ");
    // one file in the folder, no temporary left behind
    let files: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_corrupt_truncated_mismatched_or_older_file_is_detected_and_rebuilt() {
    // a short settling (the file is what is tested here)
    const SHORT: f64 = 2e-4;
    let d = dir("corrupt");
    let (s, p, g) = (spec(), params(), grid(2));
    let mut fresh = build(&s, p, g);
    let report = fresh.settle_cached(SHORT, ALPHA, &d).unwrap();
    let good = std::fs::read(&report.path).unwrap();
    let reference = bits(&fresh);
    let header = pavement::settled::HEADER;
    let flip = |at: usize| {
        let mut b = good.clone();
        b[at] ^= 0x01;
        b
    };
    let mut other_format = good.clone();
    other_format[8..12].copy_from_slice(&(SETTLED_FORMAT + 1).to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "a flipped bit in the payload",
            flip(header + good.len() / 2),
            "checksum",
        ),
        ("a flipped bit in the key", flip(12), "key"),
        ("truncated", good[..good.len() - 100].to_vec(), "truncated"),
        ("cut inside the header", good[..20].to_vec(), "header"),
        ("another format", other_format, "format"),
        ("not ours", b"hello".repeat(20), "magic"),
        ("empty", Vec::new(), "header"),
    ];
    for (what, bytes, reason) in cases {
        std::fs::write(&report.path, &bytes).unwrap();
        let mut again = build(&s, p, g);
        let r = again.settle_cached(SHORT, ALPHA, &d).unwrap();
        match &r.source {
            SettleSource::Rebuilt(why) => {
                assert!(why.contains(reason), "{what}: {why}");
                assert!(r.is_warning() && r.message().contains(why.as_str()));
            }
            other => panic!("{what}: {other:?}"),
        }
        assert!(bits(&again) == reference, "{what}: rebuilt state differs");
        // and rewritten: the next one loads
        assert_eq!(std::fs::read(&report.path).unwrap(), good, "{what}");
        let mut next = build(&s, p, g);
        let r = next.settle_cached(SHORT, ALPHA, &d).unwrap();
        assert_eq!(r.source, SettleSource::Loaded, "{what}");
    }
    // a valid file of other parameters under this key's name: the key in the file says so
    let mut longer = build(&s, p, g);
    let other = longer.settle_cached(2.0 * SHORT, ALPHA, &d).unwrap();
    std::fs::copy(&other.path, &report.path).unwrap();
    let mut again = build(&s, p, g);
    let r = again.settle_cached(SHORT, ALPHA, &d).unwrap();
    assert!(
        matches!(&r.source, SettleSource::Rebuilt(why) if why.contains("key")),
        "{r:?}"
    );
    assert!(bits(&again) == reference);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn every_parameter_of_the_settling_changes_the_key_and_the_grid_does_not() {
    let (s, p) = (spec(), params());
    let key =
        |s: &SpecimenSpec, p: PavementParams, d: f64, a: f64| build(s, p, grid(2)).settle_key(d, a);
    let base = key(&s, p, SETTLE, ALPHA);
    // neither the grid nor what only acts after the settling splits the cache
    assert_eq!(build(&s, p, grid(7)).settle_key(SETTLE, ALPHA), base);
    let after = PavementParams {
        local_damping: 0.3,
        idle_skip: true,
        ..p
    };
    assert_eq!(key(&s, after, SETTLE, ALPHA), base);
    let mut b = p.burgers;
    b.km *= 1.01;
    let gap = Cohesion {
        gap: 0.05 * s.r_min,
        ..p.cohesion.unwrap()
    };
    let variants: Vec<(&str, SpecimenSpec, PavementParams, f64, f64)> = vec![
        ("duration", s.clone(), p, 2.0 * SETTLE, ALPHA),
        ("alpha", s.clone(), p, SETTLE, 0.6),
        (
            "threads",
            s.clone(),
            PavementParams { threads: 2, ..p },
            SETTLE,
            ALPHA,
        ),
        (
            "gravity",
            s.clone(),
            PavementParams {
                gravity: false,
                ..p
            },
            SETTLE,
            ALPHA,
        ),
        (
            "friction",
            s.clone(),
            PavementParams { friction: 0.4, ..p },
            SETTLE,
            ALPHA,
        ),
        (
            "dt_safety",
            s.clone(),
            PavementParams {
                dt_safety: 0.1,
                ..p
            },
            SETTLE,
            ALPHA,
        ),
        (
            "nu",
            s.clone(),
            PavementParams { nu: 0.3, ..p },
            SETTLE,
            ALPHA,
        ),
        (
            "bond gap",
            s.clone(),
            PavementParams {
                cohesion: Some(gap),
                ..p
            },
            SETTLE,
            ALPHA,
        ),
        (
            "cohesionless",
            s.clone(),
            PavementParams {
                cohesion: None,
                ..p
            },
            SETTLE,
            ALPHA,
        ),
        (
            "aggregate_ratio",
            s.clone(),
            PavementParams {
                aggregate_ratio: 20.0,
                ..p
            },
            SETTLE,
            ALPHA,
        ),
        (
            "seed",
            SpecimenSpec {
                seed: 4,
                ..s.clone()
            },
            p,
            SETTLE,
            ALPHA,
        ),
        (
            "aggregate model",
            SpecimenSpec {
                aggregate_model: AggregateModel::BondedCluster,
                ..s.clone()
            },
            p,
            SETTLE,
            ALPHA,
        ),
        (
            "density",
            SpecimenSpec {
                density: 2300.0,
                ..s.clone()
            },
            p,
            SETTLE,
            ALPHA,
        ),
    ];
    // the Burgers constants act on the seed-000 layer (the layered kinds take their
    // layers' bond materials instead: there they are rightly not in the key)
    let wearing = SpecimenSpec {
        length: 0.04,
        width: 0.04,
        thickness: 0.02,
        r_min: 0.002,
        r_max: 0.003,
        ..SpecimenSpec::default()
    };
    let layer = key(&wearing, p, SETTLE, ALPHA);
    let burgers = key(&wearing, PavementParams { burgers: b, ..p }, SETTLE, ALPHA);
    assert_ne!(
        burgers, layer,
        "the Burgers constants do not change the key"
    );
    assert_eq!(
        key(&s, PavementParams { burgers: b, ..p }, SETTLE, ALPHA),
        base
    );
    let mut keys = vec![base, layer, burgers];
    for (what, s, p, d, a) in variants {
        let k = key(&s, p, d, a);
        assert_ne!(k, base, "{what} does not change the key");
        keys.push(k);
    }
    let n = keys.len();
    assert_eq!(n, 16);
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), n, "two variants share a key");
}

#[test]
fn a_folder_that_cannot_be_written_is_reported_and_the_settled_state_used() {
    let d = dir("readonly");
    std::fs::create_dir_all(&d).unwrap();
    // a folder below a regular file cannot be created (whoever runs the test)
    let blocker = d.join("a-file");
    std::fs::write(&blocker, b"x").unwrap();
    let bad = blocker.join("cache");
    let (s, p, g) = (spec(), params(), grid(2));
    let mut plain = build(&s, p, g);
    plain.settle(SETTLE, ALPHA).unwrap();
    let mut pave = build(&s, p, g);
    let r = pave.settle_cached(SETTLE, ALPHA, &bad).unwrap();
    assert_eq!(r.source, SettleSource::Settled);
    let e = r.write_error.clone().expect("the write must fail");
    assert!(e.contains(&bad.display().to_string()), "{e}");
    assert!(
        r.is_warning() && r.message().contains(&e),
        "{}",
        r.message()
    );
    assert!(bits(&pave) == bits(&plain));
    // bad arguments are refused by name before anything is read or written
    let mut q = build(&s, p, g);
    let err = q.settle_cached(-1.0, ALPHA, &d).unwrap_err().to_string();
    assert!(err.contains("settle duration"), "{err}");
    let err = q.settle_cached(SETTLE, 1.5, &d).unwrap_err().to_string();
    assert!(err.contains("settle local damping"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
