//! Prints the quarter car's exact trajectory as CSV, straight from the kernel (no
//! FMI): the reference the fmpy validation compares the FMUs against.
//!
//! Usage: `quartercar_reference [class 0..8] [speed m/s] [seed] [step s] [stop s]`
//! (class 0 = flat, 1..8 = ISO 8608 A..H; defaults 2 20 1 0.001 2).

use quartercar::{Params, QuarterCar, RoadSpec, TireMode};

fn arg<T: std::str::FromStr>(args: &[String], i: usize, default: T) -> T {
    match args.get(i) {
        None => default,
        Some(s) => s.parse().unwrap_or_else(|_| {
            eprintln!("argument {i} ('{s}') is not a valid number");
            std::process::exit(2)
        }),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let class: usize = arg(&args, 0, 2);
    let speed: f64 = arg(&args, 1, 20.0);
    let seed: u64 = arg(&args, 2, 1);
    let step: f64 = arg(&args, 3, 1e-3);
    let stop: f64 = arg(&args, 4, 2.0);
    let road = if class == 0 {
        RoadSpec::Flat
    } else {
        RoadSpec::iso(class - 1, seed)
    };
    let mut car = match QuarterCar::new(Params::default(), TireMode::Internal, speed, 0.0, road) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2)
        }
    };
    println!("time,z1,z2,z1_dot,z2_dot,z2_ddot,F,q");
    let n = (stop / step).round() as usize;
    for k in 0..=n {
        if k > 0 {
            car.step(step);
        }
        let o = car.outputs();
        println!(
            "{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
            k as f64 * step,
            o.z1,
            o.z2,
            o.z1_dot,
            o.z2_dot,
            o.z2_ddot,
            o.f,
            o.q
        );
    }
}
