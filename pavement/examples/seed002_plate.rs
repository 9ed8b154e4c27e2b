//! Seed 002's contact statistics (Table 4, Figs. 6–7) on a scaled specimen under the
//! static plate: the coupled scene `scenes/seed002_plate` at half its footprint.
//!
//! `cargo run --release -p pavement --example seed002_plate -- [packing] [seed] [length]
//! [width] [thickness] [plate] [time] [aggregate_ratio] [model] [dt_safety]` — packing `settled` (default: the aggregate skeleton)
//! or `random` (the generator before 2026-12-20); defaults seed 1, 0.10 × 0.08 × 0.18 m,
//! the plate's quarter 0.048 m square in the corner x, y = 0 (the scene's 0.096 m quarter of
//! the 19 cm square, halved with the footprint), 4 ms simulated as the scene, aggregate bonds
//! 10× the mastic (the model's default; seed 002 Table 3: 110), model `bonded` (default:
//! aggregates as bonded ball clusters) or `clump` (rigid clumps). Parameters as
//! the scene: 0.7 MPa = 11.2 N on each 4 mm ball under the plate, PFC local damping 0.7,
//! frictionless side walls (symmetry planes), gravity, the seed's bonds (Table 3 mastic,
//! 1.2 MPa), one thread. Prints per layer the contacts and force sums by phase pair, with
//! the bonds inside one aggregate apart and (the paper's reading, where an aggregate is a
//! bonded ball cluster whose bonds are contacts "in coarse aggregates") included.

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{
    AggregateModel, Kind, Packing, Phase, Specimen, SpecimenSpec, layer_of, phase_of,
};
use pavement::stats::LayerContactStats;

fn cpu_seconds() -> f64 {
    // utime + stime of this process from /proc (clock ticks of 1/100 s)
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            let u: f64 = f.get(11)?.parse().ok()?;
            let k: f64 = f.get(12)?.parse().ok()?;
            Some((u + k) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn report(t: f64, layers: &[LayerContactStats]) {
    let names = ["AC-13", "AC-20", "AC-25"];
    println!("t = {:.1} ms", t * 1e3);
    println!(
        "  layer  | contacts MM/MC/CC (CC incl. internal)       | normal-force share of coarse CC (incl. internal) | CC mean, max fn | max fn MM / MC / internal | max ft MM / MC / CC"
    );
    for (l, s) in layers.iter().enumerate().take(3) {
        let (mm, mc, cc) = (s.normal[0], s.normal[1], s.normal[2]);
        let n = (mm.count + mc.count + cc.count) as f64;
        let ni = n + s.internal.count as f64;
        let f = mm.sum + mc.sum + cc.sum;
        let fi = f + s.internal.sum;
        println!(
            "  {:6} | {:.1} / {:.1} / {:.1} % ({:.1} / {:.1} / {:.1} %) [{} contacts, {} internal] | {:.1} % ({:.1} %) | {:.2} N, {:.1} N | {:.1} / {:.1} / {:.1} N | {:.2} / {:.2} / {:.1} N",
            names[l],
            100.0 * mm.count as f64 / n,
            100.0 * mc.count as f64 / n,
            100.0 * cc.count as f64 / n,
            100.0 * mm.count as f64 / ni,
            100.0 * mc.count as f64 / ni,
            100.0 * (cc.count + s.internal.count) as f64 / ni,
            n as usize,
            s.internal.count,
            100.0 * cc.sum / f,
            100.0 * (cc.sum + s.internal.sum) / fi,
            cc.mean(),
            cc.max,
            mm.max,
            mc.max,
            s.internal.max,
            s.tangential[0].max,
            s.tangential[1].max,
            s.tangential[2].max,
        );
        // seed 002 Fig. 5: share of the normal forces per decade and above 10 N (the
        // histograms leave the bonds inside one aggregate out, as the FMU's)
        let total: usize = s.normal_histogram.iter().sum();
        let share = |k: usize| 100.0 * s.normal_histogram[k] as f64 / total.max(1) as f64;
        let above = |h: &[usize; pavement::stats::HISTOGRAM_DECADES]| {
            100.0 * h[5..].iter().sum::<usize>() as f64 / h.iter().sum::<usize>().max(1) as f64
        };
        println!(
            "         | fn per decade from 1e-4 N [%]: {} | (0.01, 1] N {:.1} %, fn > 10 N {:.2} %, ft > 10 N {:.2} %",
            (0..pavement::stats::HISTOGRAM_DECADES)
                .map(|k| format!("{:.1}", share(k)))
                .collect::<Vec<_>>()
                .join(" "),
            share(2) + share(3),
            above(&s.normal_histogram),
            above(&s.tangential_histogram),
        );
        let (tm, tc, tcc) = (s.tangential[0], s.tangential[1], s.tangential[2]);
        println!(
            "         | coarse share of the tangential-force sum {:.1} % ({:.1} % incl. internal)",
            100.0 * tcc.sum / (tm.sum + tc.sum + tcc.sum),
            100.0 * (tcc.sum + s.internal_tangential.sum)
                / (tm.sum + tc.sum + tcc.sum + s.internal_tangential.sum)
        );
        println!(
            "         | mean fn MM / MC / CC / internal: {:.3} / {:.3} / {:.2} / {:.2} N; mean ft MM / MC / CC {:.3} / {:.3} / {:.2} N",
            mm.mean(),
            mc.mean(),
            cc.mean(),
            s.internal.mean(),
            s.tangential[0].mean(),
            s.tangential[1].mean(),
            s.tangential[2].mean(),
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let packing = match args.first().map(String::as_str) {
        Some("random") => Packing::Random,
        _ => Packing::Settled,
    };
    let num = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let seed = num(1, 1.0) as u64;
    let (l, w, t, plate, time) = (
        num(2, 0.10),
        num(3, 0.08),
        num(4, 0.18),
        num(5, 0.048),
        num(6, 4e-3),
    );
    let ratio = num(7, pavement::model::AGGREGATE_RATIO);
    let aggregate_model = match args.get(8).map(String::as_str) {
        Some("clump") => AggregateModel::RigidClump,
        None | Some("bonded") => AggregateModel::BondedCluster,
        Some(other) => panic!("model '{other}': expected bonded or clump"),
    };
    let spec = SpecimenSpec {
        kind: Kind::Seed002,
        length: l,
        width: w,
        thickness: t,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed,
        packing,
        aggregate_model,
        layers: None,
    };
    let t0 = std::time::Instant::now();
    let sp = Specimen::generate(&spec).expect("specimen");
    println!(
        "{packing:?} seed {seed}: {l} x {w} x {t} m, {} balls, generated in {:.2} s",
        sp.pos.len(),
        t0.elapsed().as_secs_f64()
    );
    // composition per layer: coarse share of the layer's lattice sites
    let a = 2.0 * spec.r_max;
    let sites_per_plane = ((l / a).floor() * (w / a).floor()) as usize;
    for (li, ld) in Kind::Seed002.layers().iter().enumerate() {
        let count = |ph: Phase| {
            sp.tag
                .iter()
                .filter(|&&g| layer_of(g) as usize == li && phase_of(g) == ph as u32)
                .count()
        };
        let planes = (0..(t / a).floor() as usize)
            .filter(|&k| {
                let z = (k as f64 + 0.5) * a;
                let top: f64 = Kind::Seed002.layers()[..li]
                    .iter()
                    .map(|d| d.share * t)
                    .sum();
                z >= top && (z < top + ld.share * t || li == 2)
            })
            .count();
        let sites = sites_per_plane * planes;
        let target =
            (1.0 - ld.passing.unwrap()[6] / 100.0) * (1.0 - ld.asphalt / 100.0) * 2.4 / 2.8 * 100.0;
        println!(
            "  {}: coarse {:.1} % of the sites (target {:.1} %), voids {:.2} % (target {} %)",
            ld.name,
            100.0 * count(Phase::Coarse) as f64 / sites as f64,
            target,
            100.0 * (1.0 - (count(Phase::Coarse) + count(Phase::Mastic)) as f64 / sites as f64),
            ld.air_voids
        );
    }
    // coarse share per lattice plane (depth profile: the settling piles the aggregates up
    // from each layer's lowest plane)
    let nz = (t / a).floor() as usize;
    let mut per_plane = vec![[0usize; 2]; nz];
    for (c, g) in sp.pos.iter().zip(&sp.tag) {
        let k = ((-c.z / a) as usize).min(nz - 1);
        per_plane[k][0] += 1;
        if phase_of(*g) == Phase::Coarse as u32 {
            per_plane[k][1] += 1;
        }
    }
    let profile: Vec<String> = per_plane
        .iter()
        .map(|[_, c]| format!("{:.0}", 100.0 * *c as f64 / sites_per_plane.max(1) as f64))
        .collect();
    println!(
        "  coarse % of the sites by plane, top down: {}",
        profile.join(" ")
    );
    let n = (plate / a).round() as usize;
    let grid = Grid {
        nx: n,
        ny: n,
        dx: a,
        dy: a,
        y_centre: 0.5 * plate,
    };
    let params = PavementParams {
        gravity: true,
        local_damping: 0.7,
        friction: 0.0,
        cohesion: Some(Cohesion::for_r_min(spec.r_min)),
        aggregate_ratio: ratio,
        dt_safety: num(9, 0.15),
        ..PavementParams::default()
    };
    let (c_build, w_build) = (cpu_seconds(), std::time::Instant::now());
    let mut pave = Pavement::new(&sp, params, grid).expect("model");
    println!(
        "model {aggregate_model:?}: {} balls ({} loose pruned), {} clumps, {} bonds, aggregate/mastic modulus {ratio}, dt = {:.3e} s, mass {:.4} kg (built in {:.1} s CPU, {:.1} s wall)",
        pave.len(),
        pave.pruned(),
        pave.clumps(),
        pave.bonds(),
        pave.dt(),
        pave.mass(),
        cpu_seconds() - c_build,
        w_build.elapsed().as_secs_f64()
    );
    if pave.clumps() > 0 {
        let (free, stone, members) = pave.step_limits();
        let sizes: Vec<usize> = pave
            .simulation()
            .state
            .clumps
            .iter()
            .map(|c| c.members.len())
            .collect();
        let ones = sizes.iter().filter(|&&n| n == 1).count();
        println!(
            "  critical steps: spheres vs mastic {free:.3e} s, stone-on-stone members {stone:.3e} s (a clump of {members} balls); clumps of 1 ball {ones}, largest {} balls",
            sizes.iter().max().unwrap_or(&0)
        );
        // the step the clumps would allow if the smaller ones had no stone-on-stone bond
        let crit = pave.clump_critical_dt();
        for min in [1, 2, 3, 7, 20] {
            let (mut c, mut k) = (f64::INFINITY, 0);
            for (n, x) in sizes.iter().zip(crit) {
                if *n >= min && x.is_finite() {
                    c = c.min(*x);
                    k += 1;
                }
            }
            println!(
                "  clumps of >= {min:2} balls: {k} bonded stone on stone, smallest critical step {c:.3e} s"
            );
        }
    }
    let f = -0.7e6 * a * a;
    let fz = vec![f; n * n];
    let zero = vec![0.0; n * n];
    pave.set_field(0.5 * plate, &zero, &zero, &fz);
    let (c0, w0) = (cpu_seconds(), std::time::Instant::now());
    let steps = 10;
    for k in 1..=steps {
        if let Err(e) = pave.advance(time / steps as f64) {
            println!(
                "advance failed at t = {:.3} ms after {:.1} s CPU: {e}",
                pave.simulation().state.time * 1e3,
                cpu_seconds() - c0
            );
            std::process::exit(2);
        }
        if k == steps / 2 || k == steps {
            let (_, layers) = pave.all_contact_stats(3);
            report(k as f64 * time / steps as f64, &layers);
            println!(
                "  applied Fz {:.1} N, bottom Fz {:.1} N (weight {:.1} N), tracked uz {:.4e} m, intact bonds {}",
                pave.applied_force().z,
                pave.bottom_force().z,
                pave.weight(),
                pave.tracked_displacement().z,
                pave.bonds()
            );
        }
    }
    println!(
        "run: {:.1} s CPU, {:.1} s wall",
        cpu_seconds() - c0,
        w0.elapsed().as_secs_f64()
    );
}
