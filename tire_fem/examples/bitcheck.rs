//! Bit-level fingerprint (FNV hash of hub forces, ω, peak pressure and the whole
//! contact field at every step) of four runs: free rolling and k = −1, −0.05 at 30 m/s
//! on the rigid road, free rolling at 10 m/s on a displaced surface field, all with a
//! small hub oscillation. Two builds that print the same hashes compute bit-identical
//! results (used to verify exact refactorings of the sub-step).
//! `cargo run --release -p tire_fem --example bitcheck -- [steps] [dump_dir]
//! [compare_dir]` (`TIRE_PARAMS` JSON overrides the parameters). With `dump_dir` the
//! hub forces of every step and the whole field of every 10th step are written there
//! (`<run>.bin`, f64 little-endian); with `compare_dir` too, they are compared with the
//! dump of another build in `compare_dir` (round-off agreement of a refactoring that is
//! not bit-identical): max |ΔF| of the hub forces over the run relative to 5 kN, and
//! the largest relative L2 difference of the F_z field per node and on 4 × 4-node
//! (20 mm) blocks over the sampled steps. The step runs with AVX2 where the CPU has it
//! (`TIRE_ISA=baseline`: the SSE2 baseline build), as in the FMU.
use tire_fem::{ContactGrid, DriveMode, Inputs, Params, Tire};
fn h(acc: &mut u64, v: f64) {
    *acc = (*acc ^ v.to_bits()).wrapping_mul(0x100000001b3);
}

/// Relative L2 difference of two F_z fields, per node (b = 1) or on b × b blocks.
fn field_diff(g: ContactGrid, a: &[f64], r: &[f64], b: usize) -> f64 {
    let (bx, by) = (g.nx.div_ceil(b), g.ny.div_ceil(b));
    let (mut sa, mut sr) = (vec![0.0; bx * by], vec![0.0; bx * by]);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let k = (iy / b) * bx + ix / b;
            sa[k] += a[g.index(ix, iy)];
            sr[k] += r[g.index(ix, iy)];
        }
    }
    let num: f64 = sa.iter().zip(&sr).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = sr.iter().map(|y| y * y).sum();
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

#[path = "../dev/isa_dispatch.rs"]
mod isa_dispatch;
use isa_dispatch::{advance, use_avx2};

fn read_f64s(path: &std::path::Path) -> Vec<f64> {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn main() {
    let avx2 = use_avx2();
    println!(
        "step built for {} (TIRE_ISA=baseline forces the baseline)",
        if avx2 { "AVX2" } else { "the baseline (SSE2)" }
    );
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let dump = args.get(2).map(std::path::PathBuf::from);
    let compare = args.get(3).map(std::path::PathBuf::from);
    if let Some(d) = &dump {
        std::fs::create_dir_all(d).unwrap();
    }
    for (name, mode, k, field, speed) in [
        ("free30", DriveMode::Torque, 0.0, false, 30.0),
        ("locked30", DriveMode::Slip, -1.0, false, 30.0),
        ("slip-0.05", DriveMode::Slip, -0.05, false, 30.0),
        ("free10field", DriveMode::Torque, 0.0, true, 10.0),
    ] {
        // parameter overrides as JSON in TIRE_PARAMS (e.g. older defaults, to compare
        // with an older build)
        let mut pv = serde_json::to_value(Params::default()).unwrap();
        if let Ok(s) = std::env::var("TIRE_PARAMS") {
            let o: serde_json::Value = serde_json::from_str(&s).unwrap();
            for (k, x) in o.as_object().unwrap() {
                pv[k] = x.clone();
            }
        }
        let p: Params = serde_json::from_value(pv).unwrap();
        let r0 = p.radius;
        let n = p.grid_nx * p.grid_ny;
        let uz: Vec<f64> = (0..n).map(|i| 4e-4 * ((i as f64 * 0.37).sin())).collect();
        let mut tire = Tire::new(p).unwrap();
        let mut inp = Inputs {
            hub_z: r0 - 0.0319,
            speed,
            drive_mode: mode,
            slip: k,
            ..Inputs::default()
        };
        if field {
            inp.surface_uz = Some(&uz);
        }
        tire.initialize(&inp).unwrap();
        let mut acc = 0xcbf29ce484222325u64;
        let (mut fz, mut fx) = (0.0, 0.0);
        let (mut hub, mut fields) = (Vec::new(), Vec::new());
        for s in 0..steps {
            inp.hub_z = r0 - 0.0319 + 2e-4 * (s as f64 * 0.05).sin();
            inp.hub_vz = 2e-4 * 0.05 / 1e-4 * (s as f64 * 0.05).cos();
            let o = advance(&mut tire, avx2, 1e-4, &inp).unwrap();
            fz = o.hub_fz;
            fx = o.hub_fx;
            for v in [o.hub_fz, o.hub_fx, o.hub_my, o.omega, o.peak_pressure] {
                h(&mut acc, v);
            }
            for v in o.field.fz.iter().chain(&o.field.fx).chain(&o.field.fy) {
                h(&mut acc, *v);
            }
            if dump.is_some() {
                hub.extend([o.hub_fz, o.hub_fx, o.hub_my]);
                if s % 10 == 9 {
                    fields.extend_from_slice(&o.field.fz);
                }
            }
        }
        if let Some(d) = &dump {
            let mut all = vec![hub.len() as f64];
            all.extend(&hub);
            all.extend(&fields);
            let bytes: Vec<u8> = all.iter().flat_map(|v| v.to_le_bytes()).collect();
            std::fs::write(d.join(format!("{name}.bin")), bytes).unwrap();
            if let Some(cdir) = &compare {
                let other = read_f64s(&cdir.join(format!("{name}.bin")));
                let nh = other[0] as usize;
                let (oh, of) = other[1..].split_at(nh);
                let dh = hub
                    .iter()
                    .zip(oh)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / 5000.0;
                let g = tire.grid();
                let (mut e1, mut e4) = (0.0f64, 0.0f64);
                for (a, b) in fields.chunks_exact(g.len()).zip(of.chunks_exact(g.len())) {
                    e1 = e1.max(field_diff(g, a, b, 1));
                    e4 = e4.max(field_diff(g, a, b, 4));
                }
                println!(
                    "{name:12} vs {}: max |dF_hub|/5 kN {dh:.2e}, field L2 per node {e1:.2e}, 20 mm {e4:.2e}",
                    cdir.display()
                );
            }
        }
        let c = tire.counters();
        println!(
            "{name:12} fz {fz:.15e} fx {fx:.15e} hash {acc:016x} evals/iter {:.1}",
            c.tread_evaluations as f64 / c.iterations as f64
        );
    }
}
