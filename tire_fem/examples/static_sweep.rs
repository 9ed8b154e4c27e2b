//! Static load sweep on a rigid flat road: hub lowered step by step, static
//! equilibrium at each height; prints Fz, secant and tangent stiffness, patch size and
//! pressures. `cargo run --release -p tire_fem --example static_sweep`
use tire_fem::{Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Params::default();
    let r0 = p.radius;
    let mut tire = Tire::new(p)?;
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>9} {:>9} {:>10} {:>10}",
        "defl_mm", "Fz_N", "Ksec_kN/m", "Ktan_kN/m", "len_mm", "wid_mm", "pmax_kPa", "pmean_kPa"
    );
    let mut prev: Option<(f64, f64)> = None;
    for i in 1..=16 {
        let d = 0.002 * i as f64;
        let inp = Inputs {
            hub_z: r0 - d,
            ..Inputs::default()
        };
        let t = std::time::Instant::now();
        let o = tire.initialize(&inp)?.clone();
        let el = t.elapsed().as_secs_f64();
        let ktan = prev
            .map(|(d0, f0)| (o.hub_fz - f0) / (d - d0) / 1e3)
            .unwrap_or(f64::NAN);
        println!(
            "{:8.2} {:10.1} {:10.1} {:10.1} {:9.1} {:9.1} {:10.1} {:10.1}  (grid Fz {:.1}, {:.2}s)",
            d * 1e3,
            o.hub_fz,
            o.hub_fz / d / 1e3,
            ktan,
            o.patch_length * 1e3,
            o.patch_width * 1e3,
            o.peak_pressure / 1e3,
            o.mean_pressure / 1e3,
            -o.contact_force[2],
            el
        );
        prev = Some((d, o.hub_fz));
    }
    Ok(())
}
