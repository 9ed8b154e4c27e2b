//! Cost of the ParaView output (issue 7): free rolling at 30 m/s, 5 kN, steps of 1e-4 s,
//! a frame every `every` steps into a temporary folder, against the same run without
//! frames. Prints the thread CPU time (/proc/thread-self/schedstat) of both loops, the
//! difference per frame and the file sizes.
//!
//! `cargo run --release -p tire_fem --example vtk_cost [-- steps every]`
use tire_fem::{Inputs, Params, Tire, VtkSeries};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let steps: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1000);
    let every: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(10);
    let p = Params::default();
    let inp = Inputs {
        hub_z: p.radius - 0.0319,
        speed: 30.0,
        ..Inputs::default()
    };
    let dir = std::env::temp_dir().join(format!("tire-vtk-cost-{}", std::process::id()));
    // the same run without and with frames; CPU of the whole loop (no timer inside)
    let mut cpu_of = [0.0; 2];
    let mut frames = 0;
    for (pass, with) in [false, true].into_iter().enumerate() {
        let mut tire = Tire::new(p.clone())?;
        tire.initialize(&inp)?;
        let mut series = with.then(|| VtkSeries::new(&dir)).transpose()?;
        let c0 = cpu();
        for k in 0..steps {
            tire.advance(1e-4, &inp)?;
            if let Some(s) = series.as_mut().filter(|_| (k + 1) % every == 0) {
                s.write((k + 1) as f64 * 1e-4, &tire)?;
            }
        }
        if let Some(s) = series.as_mut() {
            s.flush()?;
            frames = s.len();
        }
        cpu_of[pass] = cpu() - c0;
    }
    let size = |name: &str| std::fs::metadata(dir.join(name)).map_or(0, |m| m.len());
    println!(
        "{steps} steps: {:.1} us CPU per step without frames, {:.1} with {frames} frames \
         (one per {every} steps): {:.1} us CPU per frame, +{:.1} % of the stepping",
        cpu_of[0] / steps as f64 * 1e6,
        cpu_of[1] / steps as f64 * 1e6,
        (cpu_of[1] - cpu_of[0]) / frames.max(1) as f64 * 1e6,
        100.0 * (cpu_of[1] - cpu_of[0]) / cpu_of[0]
    );
    println!(
        "frame size: tread {} B, belt {} B, field {} B",
        size("tread_00000.vtk"),
        size("belt_00000.vtk"),
        size("field_00000.vtk")
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

fn cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}
