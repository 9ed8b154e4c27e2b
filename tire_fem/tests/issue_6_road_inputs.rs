//! Rolling over a road profile (base height q(t) from the quarter car) and a
//! time-varying pavement displacement field: stable, finite, conserving.
use tire_fem::{DriveMode, Inputs, Params, Tire};

#[test]
fn rolling_over_profile_and_moving_displacement_field() {
    let p = Params::default();
    let r0 = p.radius;
    let mut tire = Tire::new(p).unwrap();
    let g = tire.grid();
    let base = Inputs {
        hub_z: r0 - 0.0319,
        speed: 20.0,
        drive_mode: DriveMode::Slip,
        slip: -0.05,
        ..Inputs::default()
    };
    tire.initialize(&base).unwrap();
    let mut uz = vec![0.0; g.len()];
    let dt = 2e-4; // two sub-steps per macro step
    let (mut fz_min, mut fz_max) = (f64::MAX, f64::MIN);
    for s in 1..=400 {
        let t = s as f64 * dt;
        // road profile: 4 mm at 12 Hz, hub follows with 30 % amplitude and a phase lag
        let w = std::f64::consts::TAU * 12.0;
        let q = 0.004 * (w * t).sin();
        let hub_z = base.hub_z + 0.3 * 0.004 * (w * t - 0.5).sin();
        let hub_vz = 0.3 * 0.004 * w * (w * t - 0.5).cos();
        // a settlement bowl of 1 mm moving backwards through the tire frame
        let xc = 0.1 - 40.0 * (t % 0.005);
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let (x, y) = g.node_offset(ix, iy);
                uz[g.index(ix, iy)] =
                    -0.001 * (-((x - xc).powi(2) + y * y) / (2.0 * 0.03f64.powi(2))).exp();
            }
        }
        let inp = Inputs {
            hub_z: hub_z + q,
            hub_vz,
            road_height: q,
            surface_uz: Some(&uz),
            ..base
        };
        let o = tire.advance(dt, &inp).unwrap();
        assert!(o.hub_fz.is_finite() && o.hub_fx.is_finite());
        let (f, m) = o.field.totals(q, [0.0, 0.0, inp.hub_z]);
        // mapping conserves the tread-point force and moment to round-off even with Δz ≠ 0
        for c in 0..3 {
            assert!((f[c] - o.contact_force[c]).abs() < 1e-9 * o.hub_fz.abs().max(1.0));
            assert!((m[c] - o.contact_moment[c]).abs() < 1e-9 * o.hub_fz.abs().max(1.0));
        }
        fz_min = fz_min.min(o.hub_fz);
        fz_max = fz_max.max(o.hub_fz);
    }
    println!(
        "Fz range over the profile: {fz_min:.0} … {fz_max:.0} N; counters {:?}",
        tire.counters()
    );
    // relative hub–road motion 0.7·4 mm → ΔFz ≈ ±0.7·4e-3·192e3 ≈ ±540 N
    assert!(fz_min > 3500.0 && fz_max < 6500.0 && fz_max - fz_min > 500.0);
}
