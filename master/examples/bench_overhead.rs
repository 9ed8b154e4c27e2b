//! Master overhead per macro step, with in-process null units whose calls cost almost
//! nothing (each call is still timed, so the figures are an upper bound):
//! `cargo run --release -p master --example bench_overhead`.

use std::time::Instant;

use master::Result;
use master::coupling::{Algorithm, Connection, Master, Observer, Settings, Signal, System};
use master::ffi::StepOutcome;
use master::unit::Unit;

/// Outputs `n_out` values (ref 1..), takes inputs into a buffer.
struct Null {
    name: String,
    buf: Vec<f64>,
    t: f64,
}

impl Unit for Null {
    fn name(&self) -> &str {
        &self.name
    }
    fn enter_initialization(&mut self, _: f64, _: Option<f64>, _: Option<f64>) -> Result<()> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<()> {
        Ok(())
    }
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()> {
        let r = refs[0] as usize;
        let end = (r + vals.len()).min(self.buf.len());
        self.buf[r..end].copy_from_slice(&vals[..end - r]);
        Ok(())
    }
    fn get_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()> {
        let r = refs[0] as usize;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.t + (r + i) as f64 * 1e-3;
        }
        Ok(())
    }
    fn can_interpolate_inputs(&self) -> bool {
        true
    }
    fn set_input_derivatives(&mut self, _: &[u32], _: i32, _: &[f64]) -> Result<()> {
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        self.t = t + h;
        Ok(StepOutcome::Done)
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self, _: usize) -> Result<()> {
        Ok(())
    }
    fn restore_state(&mut self, _: usize) -> Result<()> {
        Ok(())
    }
    fn terminate(&mut self) -> Result<()> {
        Ok(())
    }
}

struct Sink;
impl Observer for Sink {
    fn record(&mut self, _: f64, _: &[Vec<f64>]) -> Result<()> {
        Ok(())
    }
}

/// Two units exchanging `n` connections of `len` values in each direction.
fn system(n: usize, len: usize) -> System {
    let units: Vec<Box<dyn Unit>> = (0..2)
        .map(|i| {
            Box::new(Null {
                name: format!("u{i}"),
                buf: vec![0.0; n * len + 1],
                t: 0.0,
            }) as Box<dyn Unit>
        })
        .collect();
    let mut signals = Vec::new();
    let mut connections = Vec::new();
    for u in 0..2 {
        for k in 0..n {
            signals.push(Signal {
                name: format!("u{u}.y{k}"),
                unit: u,
                refs: vec![(k * len) as u32],
                len,
                unit_name: String::new(),
                integer: false,
            });
            connections.push(Connection {
                signal: signals.len() - 1,
                unit: 1 - u,
                refs: vec![(k * len) as u32],
                factor: 1.0,
                offset: 0.0,
            });
        }
    }
    System {
        units,
        signals,
        connections,
    }
}

fn per_step(n: usize, len: usize, p: usize, refresh: bool, alg: Algorithm) -> (f64, f64) {
    let steps = if len > 1 { 20_000 } else { 200_000 / n.max(1) };
    let set = Settings {
        stop: steps as f64 * 1e-3,
        step: 1e-3,
        extrapolation: p,
        algorithm: alg,
        refresh_outputs: refresh,
        retry_discard: false,
        ..Default::default()
    };
    // best of 5 (the machine is shared)
    let conns = (2 * n) as f64;
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        let mut m = Master::new(system(n, len), set.clone()).expect("settings");
        let t0 = Instant::now();
        let st = m.run(&mut Sink).expect("run");
        let total = t0.elapsed().as_secs_f64();
        let r = (
            total / st.steps as f64 / conns * 1e6,
            st.master_wall / st.steps as f64 / conns * 1e6,
        );
        if r.0 < best.0 {
            best = r;
        }
    }
    best
}

fn main() {
    println!("master overhead per macro step and connection (2 null units, release build)");
    println!(
        "{:<34} {:>6} {:>9} {:>5} {:>8} {:>16} {:>16}",
        "case", "conns", "values", "order", "refresh", "total µs/conn", "master µs/conn"
    );
    for (label, n, len) in [
        ("scalar connections", 500usize, 1usize),
        ("3000-value field connections", 1, 3000),
    ] {
        for p in [0, 1, 2] {
            for refresh in [false, true] {
                let (tot, mas) = per_step(n, len, p, refresh, Algorithm::Jacobi);
                println!(
                    "{label:<34} {:>6} {len:>9} {p:>5} {refresh:>8} {tot:>16.3} {mas:>16.3}",
                    2 * n
                );
            }
        }
    }
    let (tot, mas) = per_step(500, 1, 2, true, Algorithm::GaussSeidel);
    println!(
        "{:<34} {:>6} {:>9} {:>5} {:>8} {tot:>16.3} {mas:>16.3}",
        "scalar, Gauss-Seidel", 1000, 1, 2, true
    );
}
