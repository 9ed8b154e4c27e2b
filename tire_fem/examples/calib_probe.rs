//! Calibration probe: Fz, secant and tangent stiffness at a target load for parameter
//! overrides given as JSON in `TIRE_PARAMS` (merged over the defaults).
//! `TIRE_PARAMS='{"found_radial":2e5}' cargo run --release -p tire_fem --example calib_probe`
use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut v = serde_json::to_value(Params::default())?;
    if let Ok(s) = std::env::var("TIRE_PARAMS") {
        let o: serde_json::Value = serde_json::from_str(&s)?;
        for (k, x) in o.as_object().ok_or("object expected")? {
            v[k] = x.clone();
        }
    }
    let p: Params = serde_json::from_value(v)?;
    let r0 = p.radius;
    let mut tire = Tire::new(p)?;
    let target = 5000.0;
    let mut d = 0.026;
    let fz = |d: f64, tire: &mut Tire| -> Result<f64, tire_fem::TireError> {
        Ok(tire
            .initialize(&Inputs {
                hub_z: r0 - d,
                ..Inputs::default()
            })?
            .hub_fz)
    };
    // secant iterations on the deflection
    let (mut d0, mut f0) = (d, fz(d, &mut tire)?);
    d = d0 * target / f0;
    for _ in 0..6 {
        let f1 = fz(d, &mut tire)?;
        if (f1 - target).abs() < 1.0 {
            break;
        }
        let dn = d + (target - f1) * (d - d0) / (f1 - f0);
        d0 = d;
        f0 = f1;
        d = dn;
    }
    let o = tire
        .initialize(&Inputs {
            hub_z: r0 - d,
            ..Inputs::default()
        })?
        .clone();
    let h = 0.5e-3;
    let fp = fz(d + h, &mut tire)?;
    let fm = fz(d - h, &mut tire)?;
    println!(
        "Fz {:.1} N  defl {:.2} mm  Ksec {:.1} kN/m  Ktan {:.1} kN/m  len {:.1} mm  wid {:.1} mm  pmax {:.0} kPa  pmean {:.0} kPa  membrane {:.1} mm  chord {:.1} mm",
        o.hub_fz,
        d * 1e3,
        o.hub_fz / d / 1e3,
        (fp - fm) / (2.0 * h) / 1e3,
        o.patch_length * 1e3,
        o.patch_width * 1e3,
        o.peak_pressure / 1e3,
        o.mean_pressure / 1e3,
        o.hub_fz / tire.params().pressure / o.patch_width * 1e3,
        2.0 * (2.0 * r0 * d).sqrt() * 1e3
    );
    Ok(())
}
