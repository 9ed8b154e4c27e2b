//! Writes the contact-force field (force on the pavement per grid node) for free
//! rolling and full braking at 5 kN / 10 m/s as CSV (x, y, Fx, Fy, Fz; x relative to
//! the wheel centre) — the counterpart of seed 000 Figs 3–4.
//! `cargo run --release -p tire_fem --example field_csv -- [out_dir]`
use std::io::Write;

use tire_fem::{DriveMode, Inputs, Params, Tire};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| ".".into());
    let p = Params::default();
    let r0 = p.radius;
    for (name, mode, slip) in [
        ("free_rolling", DriveMode::Torque, 0.0),
        ("braking_k-1", DriveMode::Slip, -1.0),
    ] {
        let mut tire = Tire::new(p.clone())?;
        let inp = Inputs {
            hub_z: r0 - 0.0319,
            speed: 10.0,
            drive_mode: mode,
            slip,
            ..Inputs::default()
        };
        tire.initialize(&inp)?;
        for _ in 0..1000 {
            tire.advance(1e-4, &inp)?;
        }
        let o = tire.outputs();
        let g = o.field.grid;
        let path = format!("{dir}/tire_field_{name}.csv");
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(f, "x_m,y_m,fx_N,fy_N,fz_N")?;
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let k = g.index(ix, iy);
                let (x, y) = g.node_offset(ix, iy);
                writeln!(
                    f,
                    "{x},{y},{},{},{}",
                    o.field.fx[k], o.field.fy[k], o.field.fz[k]
                )?;
            }
        }
        println!(
            "{path}: Fz {:.1} N, Fx {:.1} N, patch {:.1} x {:.1} mm",
            o.hub_fz,
            o.hub_fx,
            o.patch_length * 1e3,
            o.patch_width * 1e3
        );
    }
    Ok(())
}
