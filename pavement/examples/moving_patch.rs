//! Seed 000's wearing layer under a moving uniform pressure patch (a tire-like load) for
//! one pass, with or without the mastic bonds: peak and permanent surface displacement,
//! fastest particle, energy, bonds, cost per particle-step.
//!
//! `cargo run --release -p pavement --example moving_patch -- [--speed 30] [--damping 0]
//!  [--cohesion 1] [--gap 0.1] [--sigma 1.2e6] [--pressure 0.7e6] [--settle 0.005]`
//! (`--gap`: bonding gap as a fraction of r_min; the cached specimen is read from
//! `$TIREPAVE_SPECIMEN_CACHE`, else the system temporary folder).

use std::time::Instant;

use pavement::cohesive::BondStrength;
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

fn main() {
    let speed = arg("--speed", 30.0);
    let damping = arg("--damping", 0.0);
    let cohesion = arg("--cohesion", 1.0) != 0.0;
    let gap = arg("--gap", 0.1);
    let sigma = arg("--sigma", 5e6);
    let tau = arg("--tau", 6e6);
    let pressure = arg("--pressure", 0.7e6);
    let settle = arg("--settle", 0.005);
    let spec = SpecimenSpec::default();
    let dir = std::env::var_os("TIREPAVE_SPECIMEN_CACHE")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("tirepave-specimens"));
    let t0 = Instant::now();
    let (specimen, how) = Specimen::load_or_generate(&spec, &dir).expect("specimen");
    println!(
        "specimen: {} particles, {how:?} in {:.2} s",
        specimen.pos.len(),
        t0.elapsed().as_secs_f64()
    );
    let params = PavementParams {
        local_damping: damping,
        cohesion: cohesion.then(|| Cohesion {
            gap: gap * spec.r_min,
            strength: (sigma > 0.0).then_some(BondStrength {
                sigma_c: sigma,
                tau_c: tau,
                radius_mult: 1.0,
            }),
            bond_bottom: arg("--bottom", 1.0) != 0.0,
            min_bonds: arg("--min-bonds", 3.0) as u32,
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
    let mut pave = Pavement::new(&specimen, params, grid).expect("model");
    let n = pave.len();
    let bonds0 = pave.bonds();
    let nb0 = pave.bonds_per_particle();
    let weak = |nb: &[u32], below: u32| nb.iter().filter(|&&b| b < below).count();
    println!(
        "pruned {} loose chips; particles with < 3 bonds: {} (surface {}), with 0: {}; bottom bonds {}",
        pave.pruned(),
        weak(&nb0, 3),
        pave.surface_ids()
            .iter()
            .filter(|&&g| nb0[g as usize] < 3)
            .count(),
        weak(&nb0, 1),
        pave.bottom_bonds()
    );
    println!(
        "dt = {:.3e} s, bonds {bonds0} (coordination {:.2}), damping {damping}, speed {speed} m/s",
        pave.dt(),
        2.0 * bonds0 as f64 / n as f64
    );
    let (lx, ly) = (0.16, 0.13);
    let (nx, ny) = (grid.nx, grid.ny);
    let mut fz = vec![0.0; nx * ny];
    let overlap =
        |c: f64, d: f64, half: f64| ((c + 0.5 * d).min(half) - (c - 0.5 * d).max(-half)).max(0.0);
    for iy in 0..ny {
        for ix in 0..nx {
            let x = (ix as f64 - (nx as f64 - 1.0) / 2.0) * grid.dx;
            let y = (iy as f64 - (ny as f64 - 1.0) / 2.0) * grid.dy;
            fz[iy * nx + ix] =
                -pressure * overlap(x, grid.dx, 0.5 * lx) * overlap(y, grid.dy, 0.5 * ly);
        }
    }
    let zero = vec![0.0; nx * ny];
    let h = arg("--h", 2.5e-4);
    let pass = (0.3 + lx) / speed;
    let steps = ((pass + settle) / h).round() as usize;
    let x0 = -0.5 * lx;
    // Wheel-path surface particles: |y − 0.15| < 0.05, 0.05 < x < 0.25.
    let path: Vec<u32> = pave
        .surface_ids()
        .iter()
        .copied()
        .filter(|&g| {
            let c = pave.initial_positions()[g as usize];
            (c.y - 0.15).abs() < 0.05 && c.x > 0.05 && c.x < 0.25
        })
        .collect();
    let (mut peak_mean, mut peak_min, mut vmax, mut kemax, mut bottom_peak) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut e_elastic_max, mut t_ke) = (0.0f64, 0.0);
    let mut couple_nodes = 0usize;
    let mut max_defect = 0.0f64;
    let cpu0 = Instant::now();
    let mut work = 0.0;
    let e0 = pave.simulation().energy();
    for k in 0..steps {
        let t = k as f64 * h;
        if t < pass {
            pave.set_field(x0 + speed * t, &zero, &zero, &fz);
        } else {
            pave.set_field(x0 + speed * t, &zero, &zero, &zero);
        }
        if k == (0.5 * pass / h) as usize {
            println!(
                "linear-precision (max-ent) nodes at mid-pass: {:.1} %",
                100.0 * pave.map().linear_share()
            );
        }
        couple_nodes += pave.couple_nodes();
        let md = pave.moment_defect().norm();
        max_defect = max_defect.max(md);
        let before: Vec<_> = {
            let p = &pave.simulation().state.particles;
            pave.surface_ids()
                .iter()
                .map(|&g| {
                    let i = p.idx(g);
                    (p.pos[i], p.ext_force[i], p.ext_torque[i], p.omega[i])
                })
                .collect()
        };
        if let Err(e) = pave.advance(h) {
            println!("blow-up at t = {:.3} ms: {e}", t * 1e3);
            return;
        }
        let p = &pave.simulation().state.particles;
        for (&g, (x0, f, tq, w0)) in pave.surface_ids().iter().zip(&before) {
            let i = p.idx(g);
            // force work exact (constant force over the interval); couple work with the
            // mean of the end angular velocities (an estimate)
            work += f.dot(&(p.pos[i] - x0)) + tq.dot(&((w0 + p.omega[i]) * 0.5 * h));
        }
        let init = pave.initial_positions();
        let uz: Vec<f64> = path
            .iter()
            .map(|&g| p.position(g).z - init[g as usize].z)
            .collect();
        let mean = uz.iter().sum::<f64>() / uz.len() as f64;
        peak_mean = peak_mean.min(mean);
        peak_min = peak_min.min(uz.iter().copied().fold(0.0, f64::min));
        vmax = vmax.max(p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max));
        let e = pave.simulation().energy();
        let ke = e.translational + e.rotational;
        if ke > kemax {
            kemax = ke;
            t_ke = t;
        }
        e_elastic_max = e_elastic_max.max(e.elastic);
        bottom_peak = bottom_peak.max(-pave.bottom_force().z);
        if (k + 1) % ((5e-3 / h).round() as usize).max(1) == 0 || k + 1 == steps {
            println!(
                "W {:.3e} J t {:6.2} ms  x_w {:6.3}  wheel-path uz mean {:8.4} mm min {:8.4} mm  vmax {:7.3} m/s  KE {:.3e} J  elastic {:.3e} J  bottom Fz {:8.1} N  bonds {}",
                work,
                (t + h) * 1e3,
                x0 + speed * t,
                mean * 1e3,
                uz.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
                p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max),
                ke,
                e.elastic,
                pave.bottom_force().z,
                pave.bonds()
            );
        }
    }
    let cpu = cpu0.elapsed().as_secs_f64();
    let p = &pave.simulation().state.particles;
    let init = pave.initial_positions();
    let fin: Vec<f64> = path
        .iter()
        .map(|&g| p.position(g).z - init[g as usize].z)
        .collect();
    let e = pave.simulation().energy();
    let dem_steps = pave.simulation().state.steps;
    println!(
        "--- summary (speed {speed} m/s, damping {damping}, cohesion {cohesion}, gap {gap} r_min, sigma_c {sigma:.3e} Pa)"
    );
    println!(
        "wheel-path surface uz: peak mean {:.4} mm, peak min {:.4} mm; after {:.1} ms: mean {:.4} mm, min {:.4} mm, max {:.4} mm",
        peak_mean * 1e3,
        peak_min * 1e3,
        settle * 1e3,
        fin.iter().sum::<f64>() / fin.len() as f64 * 1e3,
        fin.iter().copied().fold(f64::INFINITY, f64::min) * 1e3,
        fin.iter().copied().fold(f64::NEG_INFINITY, f64::max) * 1e3
    );
    println!(
        "fastest particle {vmax:.3} m/s; peak kinetic energy {kemax:.3e} J at {:.2} ms; peak elastic {e_elastic_max:.3e} J; final kinetic {:.3e} J elastic {:.3e} J",
        t_ke * 1e3,
        e.translational + e.rotational,
        e.elastic
    );
    println!(
        "work of the load {work:.3e} J; mechanical energy at start {:.3e} J (incl. gravity potential {:.3e} J), at end {:.3e} J",
        e0.translational + e0.rotational + e0.elastic,
        e0.potential,
        e.translational + e.rotational + e.elastic
    );
    println!(
        "loaded nodes without linear-precise weights, summed over the {steps} intervals: {couple_nodes}; largest moment defect {max_defect:.3e} N m (load {:.0} N x patch length {lx} m = {:.0} N m)",
        -fz.iter().sum::<f64>(),
        -fz.iter().sum::<f64>() * lx
    );
    println!(
        "bottom Fz peak {bottom_peak:.1} N; bonds {bonds0} -> {} ({} broken)",
        pave.bonds(),
        bonds0 - pave.bonds()
    );
    // The particles that moved most, with their bonds left.
    let nb = pave.bonds_per_particle();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| {
        let da = (p.position(a) - init[a as usize]).norm();
        let db = (p.position(b) - init[b as usize]).norm();
        db.total_cmp(&da)
    });
    let surf = pave.surface_ids();
    for &g in order.iter().take(8) {
        let c = init[g as usize];
        let d = p.position(g) - c;
        println!(
            "  particle {g}: at ({:.4}, {:.4}, {:.4}) moved ({:.3}, {:.3}, {:.3}) mm, bonds left {}, surface {}",
            c.x,
            c.y,
            c.z,
            d.x * 1e3,
            d.y * 1e3,
            d.z * 1e3,
            nb[g as usize],
            surf.contains(&g)
        );
    }
    println!(
        "{n} particles x {dem_steps} steps in {cpu:.1} s = {:.3e} s per particle-step",
        cpu / (n as f64 * dem_steps as f64)
    );
}
