//! Lateral contact force per rib in free rolling for parameter overrides in
//! `TIRE_PARAMS` (JSON). `cargo run --release -p tire_fem --example lateral_probe`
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
    let (ribs, cpr) = (p.ribs, p.tread_cols_per_rib);
    let mut tire = Tire::new(p)?;
    let inp = Inputs {
        hub_z: r0 - 0.0319,
        speed: 10.0,
        ..Inputs::default()
    };
    tire.initialize(&inp)?;
    for _ in 0..400 {
        tire.advance(1e-4, &inp)?;
    }
    let mut fy = vec![0.0; ribs];
    let mut fyabs = vec![0.0; ribs];
    let mut fz = vec![0.0; ribs];
    for c in tire.contact_points() {
        let r = c.column / cpr;
        fy[r] += c.force[1];
        fyabs[r] += c.force[1].abs();
        fz[r] += c.force[2];
    }
    println!(
        "Fz {:.0} N; per rib: Fz {:?}",
        tire.outputs().hub_fz,
        fz.iter().map(|v| v.round()).collect::<Vec<_>>()
    );
    println!(
        "  ΣFy {:?}  Σ|Fy| {:?}",
        fy.iter().map(|v| v.round()).collect::<Vec<_>>(),
        fyabs.iter().map(|v| v.round()).collect::<Vec<_>>()
    );
    Ok(())
}
