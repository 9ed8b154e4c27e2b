//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dem_engine::contact::ContactModel;
use dem_engine::{Params, Particles, Simulation, Vector3};

/// Parameters without gravity and with an explicit time step.
pub fn params(dt: f64) -> Params {
    Params {
        gravity: Vector3::zeros(),
        dt: Some(dt),
        ..Params::default()
    }
}

/// 2 · ∫₀¹ (1 − x^{5/2})^{−1/2} dx = (4/5) B(2/5, 1/2): Hertz contact time = this · δmax / v.
pub const HERTZ_TIME_FACTOR: f64 = 2.943_275_184_324_704_7;

/// Hertz maximum overlap for impact speed `v`, effective mass `m`, radius `r`, modulus `es`.
pub fn hertz_dmax(m: f64, r: f64, es: f64, v: f64) -> f64 {
    (15.0 * m * v * v / (16.0 * es * r.sqrt())).powf(0.4)
}

/// Result of an impact run.
#[derive(Debug, Clone, Copy)]
pub struct Impact {
    pub dmax: f64,
    pub fmax: f64,
    pub tc: f64,
    pub v_out: Vector3<f64>,
    pub w_out: Vector3<f64>,
}

/// Run until particle `gid` has been in contact and separated again; the overlap is given
/// by `overlap(sim)`; returns extrema and the final velocity of `gid`.
pub fn run_impact<M: ContactModel>(
    sim: &mut Simulation<M>,
    gid: u32,
    max_steps: usize,
    overlap: impl Fn(&Simulation<M>) -> f64,
) -> Impact {
    let mut dmax = 0.0f64;
    let mut fmax = 0.0f64;
    let mut n_in = 0usize;
    let mut touched = false;
    for _ in 0..max_steps {
        sim.step().expect("step");
        let d = overlap(sim);
        if d > 0.0 {
            touched = true;
            n_in += 1;
            dmax = dmax.max(d);
            let p = &sim.state.particles;
            fmax = fmax.max(p.force[p.idx(gid)].norm());
        } else if touched {
            break;
        }
    }
    assert!(touched, "no contact happened");
    let p = &sim.state.particles;
    Impact {
        dmax,
        fmax,
        tc: n_in as f64 * sim.dt(),
        v_out: p.velocity(gid),
        w_out: p.omega[p.idx(gid)],
    }
}

/// Two equal spheres on the x axis, separated by `gap`, approaching at ±v.
pub fn pair(r: f64, rho: f64, gap: f64, v: f64) -> Particles {
    let mut p = Particles::default();
    let a = p.add_sphere(Vector3::new(-r - 0.5 * gap, 0.0, 0.0), r, rho);
    let b = p.add_sphere(Vector3::new(r + 0.5 * gap, 0.0, 0.0), r, rho);
    p.set_velocity(a, Vector3::new(v, 0.0, 0.0), Vector3::zeros());
    p.set_velocity(b, Vector3::new(-v, 0.0, 0.0), Vector3::zeros());
    p
}

/// Relative error.
pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}
