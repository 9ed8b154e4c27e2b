//! Two-way coupling without the DEM: the tire rolls on a compliant Winkler road whose
//! surface displacement per grid node is computed from the tire's own contact-force
//! field of the previous macro step (Jacobi exchange every 1e-4 s, as the master does
//! with the DEM pavement), and on rough / noisy surface-displacement fields.
//!
//! Winkler road (pavement-fixed, spring + dashpot per grid node):
//! k_w u_z + c_w u̇_z = F_z,node (F_z ≤ 0 on the pavement, so u_z ≤ 0). The road state
//! lives on the pavement, the grid moves with the wheel: every step the stored u_z is
//! advected by v·dt through the grid (linear interpolation along x, undisturbed road
//! entering at the front) before the implicit update
//! u_z = (F_z + (c_w/dt) u_z,old)/(k_w + c_w/dt).
use tire_fem::{ContactGrid, DriveMode, Inputs, Params, Tire};

const DT: f64 = 1e-4;

/// splitmix64 → uniform in [−1, 1].
fn noise(mut x: u64) -> f64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// Moves a pavement-fixed nodal field by `shift` metres backwards through the grid
/// (the pavement point now at x was at x + shift); new road entering at the front is 0.
fn advect(g: ContactGrid, f: &[f64], shift: f64, out: &mut [f64]) {
    let s = shift / g.dx;
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let gx = ix as f64 + s;
            let i0 = gx.floor() as usize;
            let t = gx - i0 as f64;
            let at = |i: usize| if i < g.nx { f[g.index(i, iy)] } else { 0.0 };
            out[g.index(ix, iy)] = (1.0 - t) * at(i0) + t * at(i0 + 1);
        }
    }
}

#[derive(Clone, Copy)]
enum Surface {
    /// Winkler road fed back from the tire's field.
    Winkler,
    /// Winkler road plus pavement-fixed random roughness ±0.5 mm per node.
    WinklerRough,
    /// Fresh random u_z ±0.5 mm per node at every macro step (DEM-like jitter).
    Jitter,
}

struct Run {
    fz_min: f64,
    fz_max: f64,
    fx_end: f64,
    fz_end: f64,
    field_fz_end: f64,
    uz_min: f64,
    window: f64,
    messages: usize,
}

fn run(speed: f64, slip: Option<f64>, surface: Surface, duration: f64) -> Run {
    let p = Params::default();
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let g = tire.grid();
    let (drive_mode, k) = match slip {
        None => (DriveMode::Torque, 0.0),
        Some(k) => (DriveMode::Slip, k),
    };
    let base = Inputs {
        hub_z: r0 - 0.0319,
        speed,
        drive_mode,
        slip: k,
        ..Inputs::default()
    };
    let fz0 = tire.initialize(&base).unwrap().hub_fz;
    assert!((fz0 - 5000.0).abs() < 150.0, "static Fz {fz0}");
    // Winkler bed: peak node load ≈ 500 kPa · 25 mm² ≈ 12 N → 0.2 mm
    let k_w = 7e4; // N/m per node
    let c_w = 2e-4 * k_w; // N·s/m per node (relaxation time 2 macro steps)
    let mut road = vec![0.0; g.len()]; // Winkler displacement (pavement-fixed, in grid)
    let mut adv = vec![0.0; g.len()];
    let mut uz = vec![0.0; g.len()]; // what the tire sees
    let mut fz_field = vec![0.0; g.len()];
    let n = (duration / DT).round() as usize;
    let mut r = Run {
        fz_min: f64::MAX,
        fz_max: f64::MIN,
        fx_end: 0.0,
        fz_end: 0.0,
        field_fz_end: 0.0,
        uz_min: 0.0,
        window: 0.0,
        messages: 0,
    };
    for step in 0..n {
        // pavement: advance the road state with the field of the last exchange
        if !matches!(surface, Surface::Jitter) {
            advect(g, &road, speed * DT, &mut adv);
            let a = c_w / DT;
            for i in 0..g.len() {
                road[i] = (fz_field[i] + a * adv[i]) / (k_w + a);
            }
        }
        let x_w = tire.outputs().x_w;
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let i = g.index(ix, iy);
                uz[i] = match surface {
                    Surface::Winkler => road[i],
                    Surface::WinklerRough => {
                        let (x, _) = g.node_offset(ix, iy);
                        let ixp = ((x_w + x) / g.dx).round() as i64;
                        road[i] + 5e-4 * noise(((ixp as u64) << 20) ^ iy as u64)
                    }
                    Surface::Jitter => 5e-4 * noise(((step as u64) << 32) ^ i as u64),
                };
                r.uz_min = r.uz_min.min(uz[i]);
            }
        }
        let inp = Inputs {
            surface_uz: Some(&uz),
            ..base
        };
        let o = tire
            .advance(DT, &inp)
            .unwrap_or_else(|e| panic!("step {step} (t = {:.4} s): {e}", step as f64 * DT));
        assert!(
            o.hub_fz.is_finite() && o.hub_fx.is_finite() && o.hub_my.is_finite(),
            "non-finite hub forces at step {step}"
        );
        assert!(o.field.fz.iter().all(|v| v.is_finite()));
        fz_field.copy_from_slice(&o.field.fz);
        r.fz_min = r.fz_min.min(o.hub_fz);
        r.fz_max = r.fz_max.max(o.hub_fz);
        r.fx_end = o.hub_fx;
        r.fz_end = o.hub_fz;
        r.field_fz_end = -o.field.fz.iter().sum::<f64>();
        r.messages += tire.take_messages().len();
    }
    r.window = tire.contact_window();
    println!(
        "v {speed} slip {slip:?}: Fz {:.0}..{:.0} N (static {fz0:.0}), end Fx {:.0} Fz {:.0} \
         field Fz {:.0}, min u_z {:.3} mm, window {:.3} rad, {} window messages, {:?}",
        r.fz_min,
        r.fz_max,
        r.fx_end,
        r.fz_end,
        r.field_fz_end,
        r.uz_min * 1e3,
        r.window,
        r.messages,
        tire.counters()
    );
    r
}

fn check(r: &Run, slip: Option<f64>) {
    // total vertical force within a few % of the static 5 kN
    assert!(
        r.fz_min > 0.95 * 5000.0 && r.fz_max < 1.05 * 5000.0,
        "hub Fz {:.0}..{:.0} N",
        r.fz_min,
        r.fz_max
    );
    // the field carries the hub load (inertial difference of the belt only)
    assert!(
        (r.field_fz_end - r.fz_end).abs() < 0.03 * r.fz_end,
        "field {:.0} vs hub {:.0}",
        r.field_fz_end,
        r.fz_end
    );
    match slip {
        Some(k) if k <= -1.0 => {
            let mu = -r.fx_end / r.fz_end;
            assert!((mu - 0.8).abs() < 0.03, "locked wheel Fx/Fz = {mu}");
        }
        _ => assert!(
            r.fx_end.abs() < 0.06 * r.fz_end,
            "free rolling Fx {}",
            r.fx_end
        ),
    }
}

#[test]
fn winkler_road_fed_back_from_the_field_free_rolling_and_braking() {
    for speed in [10.0, 30.0] {
        for slip in [None, Some(-1.0)] {
            let r = run(speed, slip, Surface::Winkler, 0.05);
            check(&r, slip);
            // the road really is compliant: 0.05–0.5 mm sinkage under the patch
            assert!(
                r.uz_min < -0.05e-3 && r.uz_min > -0.5e-3,
                "Winkler sinkage {} mm",
                r.uz_min * 1e3
            );
        }
    }
}

#[test]
fn rough_and_jittering_surface_fields_do_not_break_the_tire() {
    for (speed, slip, surface) in [
        (30.0, None, Surface::WinklerRough),
        (10.0, Some(-1.0), Surface::WinklerRough),
        (30.0, None, Surface::Jitter),
        (10.0, Some(-1.0), Surface::Jitter),
    ] {
        let r = run(speed, slip, surface, 0.02);
        check(&r, slip);
    }
}

/// A deep static deflection and a fast hub drop while rolling (the quarter car pushing
/// the wheel down) need a wider window than the 0.45 rad default: the window is sized
/// from the deflection, the run goes on, forces stay finite.
#[test]
fn deep_deflection_and_hub_drop_widen_the_window_instead_of_failing() {
    let p = Params::default();
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let base = Inputs {
        hub_z: r0 - 0.0319,
        speed: 30.0,
        ..Inputs::default()
    };
    tire.initialize(&base).unwrap();
    // drop the hub by 30 mm in 6 ms (5 m/s), hold for 4 ms
    let mut fz_max = 0.0f64;
    for s in 1..=100 {
        let t = s as f64 * DT;
        let (dz, vz) = if t <= 0.006 {
            (-5.0 * t, -5.0)
        } else {
            (-0.030, 0.0)
        };
        let o = tire
            .advance(
                DT,
                &Inputs {
                    hub_z: base.hub_z + dz,
                    hub_vz: vz,
                    ..base
                },
            )
            .unwrap_or_else(|e| panic!("t = {t:.4}: {e}"));
        assert!(o.hub_fz.is_finite() && o.hub_fx.is_finite());
        fz_max = fz_max.max(o.hub_fz);
    }
    let w = tire.contact_window();
    println!(
        "Fz max {fz_max:.0} N, window {w:.3} rad, {:?}",
        tire.take_messages()
    );
    // 62 mm deflection: about 2.3× the 5 kN load, and a patch beyond the old window
    assert!(fz_max > 10_000.0, "Fz {fz_max}");
    assert!(w > 0.55, "window {w}");
}
