#![allow(clippy::needless_range_loop)]
//! Calibration targets of issue 6: 185/65R15 at 2.2 bar and 5 kN.
//! Vertical stiffness 192 kN/m ± 10 % (seed 001), patch length between the membrane
//! bound Fz/(p·b) and the rigid chord 2√(2R0δ), contact stresses as seed 000 Figs 3–4.
use tire_fem::{DriveMode, Inputs, Params, Tire};

fn fz_at(tire: &mut Tire, d: f64) -> f64 {
    let r0 = tire.params().radius;
    tire.initialize(&Inputs {
        hub_z: r0 - d,
        ..Inputs::default()
    })
    .unwrap()
    .hub_fz
}

#[test]
fn vertical_stiffness_and_patch_length_at_5_kn() {
    let p = Params::default();
    let (r0, press, b) = (p.radius, p.pressure, p.tread_width);
    let mut tire = Tire::new(p).unwrap();
    // deflection at 5 kN by secant iterations
    let (mut d0, mut f0) = (0.02, fz_at(&mut tire, 0.02));
    let mut d = d0 * 5000.0 / f0;
    for _ in 0..8 {
        let f = fz_at(&mut tire, d);
        if (f - 5000.0).abs() < 2.0 {
            break;
        }
        let dn = d + (5000.0 - f) * (d - d0) / (f - f0);
        (d0, f0, d) = (d, f, dn);
    }
    let o = tire
        .initialize(&Inputs {
            hub_z: r0 - d,
            ..Inputs::default()
        })
        .unwrap()
        .clone();
    let h = 5e-4;
    let k_tan = (fz_at(&mut tire, d + h) - fz_at(&mut tire, d - h)) / (2.0 * h);
    let k_sec = o.hub_fz / d;
    let l_membrane = o.hub_fz / (press * b);
    let l_chord = 2.0 * (2.0 * r0 * d).sqrt();
    println!(
        "Fz {:.1} N at δ = {:.2} mm: K_tan = {:.1} kN/m, K_sec = {:.1} kN/m; patch {:.1} × {:.1} mm (membrane bound {:.1}, rigid chord {:.1}); p_max {:.0} kPa, p_mean {:.0} kPa",
        o.hub_fz,
        d * 1e3,
        k_tan / 1e3,
        k_sec / 1e3,
        o.patch_length * 1e3,
        o.patch_width * 1e3,
        l_membrane * 1e3,
        l_chord * 1e3,
        o.peak_pressure / 1e3,
        o.mean_pressure / 1e3
    );
    assert!((k_tan / 192e3 - 1.0).abs() < 0.10, "K_tan = {k_tan}");
    assert!(o.patch_length > l_membrane && o.patch_length < l_chord);
}

/// Per-rib sums of |F| components over the patch.
fn rib_sums(tire: &Tire) -> Vec<[f64; 3]> {
    let p = tire.params();
    let cpr = p.tread_cols_per_rib;
    let mut s = vec![[0.0; 3]; p.ribs];
    for c in tire.contact_points() {
        let r = c.column / cpr;
        s[r][0] += c.force[0];
        s[r][1] += c.force[1].abs();
        s[r][2] += c.force[2] / (p.ribs as f64);
    }
    s
}

#[test]
fn contact_stresses_follow_seed_000_figures_3_and_4() {
    let p = Params::default();
    let r0 = p.radius;
    let ribs = p.ribs;
    let mut out = Vec::new();
    for (mode, slip) in [(DriveMode::Torque, 0.0), (DriveMode::Slip, -1.0)] {
        let mut tire = Tire::new(p.clone()).unwrap();
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed: 10.0,
            drive_mode: mode,
            slip,
            ..Inputs::default()
        };
        tire.initialize(&inp).unwrap();
        for _ in 0..400 {
            tire.advance(1e-4, &inp).unwrap();
        }
        let ribsum = rib_sums(&tire);
        // peak normal stress by rib, and the front/rear split of the longitudinal force
        let mut pmax = vec![0.0f64; ribs];
        let mut fx_front = 0.0;
        let mut fx_rear = 0.0;
        let xw = tire.outputs().x_w;
        for c in tire.contact_points() {
            let r = c.column / p.tread_cols_per_rib;
            pmax[r] = pmax[r].max(c.force[2] / c.area);
            if c.position[0] > xw {
                fx_front += c.force[0]
            } else {
                fx_rear += c.force[0]
            }
        }
        println!(
            "{mode:?} k={slip}: rib peak pressure {:?} kPa",
            pmax.iter().map(|v| (v / 1e3).round()).collect::<Vec<_>>()
        );
        println!(
            "  rib Σ|Fy| {:?} N; Fx front {fx_front:.0} N, rear {fx_rear:.0} N",
            ribsum.iter().map(|v| v[1].round()).collect::<Vec<_>>()
        );
        out.push((pmax, ribsum, fx_front, fx_rear));
    }
    for (pmax, ribsum, _, _) in &out {
        // Fig. 4(a,b): normal stress peaks on the centre ribs
        let centre = pmax[ribs / 2];
        assert!(centre >= pmax[0] && centre >= pmax[ribs - 1]);
        // Fig. 4(c,d): lateral stress largest at the edge ribs, symmetric
        let edge = ribsum[0][1].min(ribsum[ribs - 1][1]);
        assert!(edge > ribsum[ribs / 2][1]);
        assert!((ribsum[0][1] - ribsum[ribs - 1][1]).abs() < 0.1 * edge);
    }
    // Fig. 4(c): in free rolling the shoulder ribs carry the largest lateral stress
    let free = &out[0].1;
    for r in 1..ribs - 1 {
        assert!(
            free[0][1] > free[r][1] && free[ribs - 1][1] > free[r][1],
            "rib {r}"
        );
    }
    // Fig. 4(f): full braking makes the longitudinal stress large and one-signed (backward
    // on the tire) over the whole patch, unlike free rolling where it changes sign
    let (_, _, ff, fr) = out[0];
    let (_, _, bf, br) = out[1];
    assert!(bf < 0.0 && br < 0.0);
    // and concentrated towards the rear of the patch (the sliding zone)
    assert!(br < bf);
    assert!((bf + br).abs() > 20.0 * (ff + fr).abs());
}
