//! The internal simulation-unit trait the algorithms are written against, implemented
//! by FMU instances ([`FmuUnit`]) and by in-process Rust models ([`OscillatorMass`]).

use crate::error::Result;
use crate::ffi::{Instance, StepOutcome};

/// A co-simulation unit: a model that advances in macro steps and exchanges `f64` values
/// through references (FMI value references; arrays as one FMI 3 reference with many
/// values or as FMI 2 scalar references).
pub trait Unit: Send {
    /// Instance name.
    fn name(&self) -> &str;
    /// Enter initialization (FMI: SetupExperiment + EnterInitializationMode).
    fn enter_initialization(&mut self, t0: f64, stop: Option<f64>, tol: Option<f64>) -> Result<()>;
    /// Exit initialization.
    fn exit_initialization(&mut self) -> Result<()>;
    /// Sets real values (`vals.len()` = total element count).
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()>;
    /// Gets real values.
    fn get_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()>;
    /// Reads Integer outputs converted to f64 (for recording counts).
    fn get_integer_as_real(&mut self, refs: &[u32], _out: &mut [f64]) -> Result<()> {
        Err(crate::error::Error::Usage(format!(
            "unit '{}' has no Integer outputs (references {refs:?})",
            self.name()
        )))
    }
    /// Whether inputs may vary within a step as a polynomial given by derivatives.
    fn can_interpolate_inputs(&self) -> bool {
        false
    }
    /// Sets the `order`-th time derivative (1 or 2) of inputs at the step start.
    fn set_input_derivatives(&mut self, refs: &[u32], order: i32, vals: &[f64]) -> Result<()>;
    /// Advances from `t` by `h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome>;
    /// Whether [`Unit::save_state`] / [`Unit::restore_state`] work.
    fn can_save_state(&self) -> bool;
    /// Saves the state in slot `slot`.
    fn save_state(&mut self, slot: usize) -> Result<()>;
    /// Restores the state of slot `slot`.
    fn restore_state(&mut self, slot: usize) -> Result<()>;
    /// Terminates (results final).
    fn terminate(&mut self) -> Result<()>;
    /// Problems the unit logged.
    fn logged_problems(&self) -> Vec<String> {
        Vec::new()
    }
}

/// An FMU instance as a [`Unit`].
#[derive(Debug)]
pub struct FmuUnit {
    /// The instance.
    pub inst: Instance,
    /// Input derivatives available (FMI 2 `canInterpolateInputs`).
    pub interpolate: bool,
    /// State save/restore available.
    pub state: bool,
}

impl Unit for FmuUnit {
    fn name(&self) -> &str {
        self.inst.name()
    }
    fn enter_initialization(&mut self, t0: f64, stop: Option<f64>, tol: Option<f64>) -> Result<()> {
        self.inst.enter_initialization(tol, t0, stop)
    }
    fn exit_initialization(&mut self) -> Result<()> {
        self.inst.exit_initialization()
    }
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()> {
        self.inst.set_real(refs, vals)
    }
    fn get_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()> {
        self.inst.get_real(refs, out)
    }
    fn get_integer_as_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()> {
        let mut ints = vec![0i32; out.len()];
        self.inst.get_int(refs, &mut ints)?;
        for (o, i) in out.iter_mut().zip(&ints) {
            *o = f64::from(*i);
        }
        Ok(())
    }
    fn can_interpolate_inputs(&self) -> bool {
        self.interpolate
    }
    fn set_input_derivatives(&mut self, refs: &[u32], order: i32, vals: &[f64]) -> Result<()> {
        self.inst.set_input_derivatives(refs, order, vals)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome> {
        self.inst.do_step(t, h)
    }
    fn can_save_state(&self) -> bool {
        self.state
    }
    fn save_state(&mut self, slot: usize) -> Result<()> {
        self.inst.save_state(slot)
    }
    fn restore_state(&mut self, slot: usize) -> Result<()> {
        self.inst.restore_state(slot)
    }
    fn terminate(&mut self) -> Result<()> {
        self.inst.terminate()
    }
    fn logged_problems(&self) -> Vec<String> {
        self.inst.logged_problems()
    }
}

/// In-process point-contact tire spring (an algebraic unit, for split quarter-car
/// tests): inputs 1 = wheel displacement z1, 2 = wheel velocity ż1 (from static
/// equilibrium, up); output 3 = hub force Fz = M g − kt (z1 − q) − ct ż1 on a road at
/// height q.
#[derive(Debug, Clone)]
pub struct TireSpring {
    /// Static load M g [N].
    pub static_load: f64,
    /// Tire stiffness kt [N/m].
    pub kt: f64,
    /// Tire damping ct [N·s/m].
    pub ct: f64,
    /// Road height q [m].
    pub road: f64,
    /// Current inputs (z1, ż1).
    pub z: [f64; 2],
}

impl Unit for TireSpring {
    fn name(&self) -> &str {
        "tire"
    }
    fn enter_initialization(&mut self, _: f64, _: Option<f64>, _: Option<f64>) -> Result<()> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<()> {
        Ok(())
    }
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()> {
        for (r, v) in refs.iter().zip(vals) {
            match r {
                1 | 2 => self.z[(*r - 1) as usize] = *v,
                _ => return Err(crate::Error::Usage(format!("tire spring has no input {r}"))),
            }
        }
        Ok(())
    }
    fn get_real(&mut self, _: &[u32], out: &mut [f64]) -> Result<()> {
        out[0] = self.static_load - self.kt * (self.z[0] - self.road) - self.ct * self.z[1];
        Ok(())
    }
    fn set_input_derivatives(&mut self, _: &[u32], _: i32, _: &[f64]) -> Result<()> {
        Err(crate::Error::Usage("no interpolation".into()))
    }
    fn do_step(&mut self, _: f64, _: f64) -> Result<StepOutcome> {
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

/// In-process oscillator mass (same equations and references as the C test fixture):
/// `m x'' = -k x - kc (x - x_in) + F_in`, integrated exactly for inputs that are
/// polynomials of degree ≤ 2 within a step.
///
/// References: 1 m, 2 k, 3 kc, 4 x0, 5 v0 (parameters); 6 F_in, 7 x_in (inputs);
/// 8 x, 9 v, 10 Fc = kc (x - x_in) (outputs).
#[derive(Debug, Clone)]
pub struct OscillatorMass {
    name: String,
    p: OscState,
    saved: Vec<OscState>,
    /// Reject (Discard) steps larger than this.
    pub discard_h: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct OscState {
    m: f64,
    k: f64,
    kc: f64,
    x: f64,
    v: f64,
    f: [f64; 3],
    xi: [f64; 3],
}

impl OscillatorMass {
    /// A mass with parameters (m, k, kc) and initial (x0, v0).
    pub fn new(name: &str, m: f64, k: f64, kc: f64, x0: f64, v0: f64) -> Self {
        Self {
            name: name.to_string(),
            p: OscState {
                m,
                k,
                kc,
                x: x0,
                v: v0,
                ..Default::default()
            },
            saved: Vec::new(),
            discard_h: f64::INFINITY,
        }
    }

    fn value(&self, r: u32) -> f64 {
        let p = &self.p;
        match r {
            1 => p.m,
            2 => p.k,
            3 => p.kc,
            6 => p.f[0],
            7 => p.xi[0],
            8 => p.x,
            9 => p.v,
            10 => p.kc * (p.x - p.xi[0]),
            _ => f64::NAN,
        }
    }
}

fn bad_ref(unit: &str, r: u32) -> crate::error::Error {
    crate::error::Error::Usage(format!("unit '{unit}': unknown reference {r}"))
}

/// Exact step of `x'' + w2 x = a0 + a1 s + a2 s²` over `h`; returns (x, v).
pub fn exact_poly_step(x: f64, v: f64, w2: f64, a: [f64; 3], h: f64) -> (f64, f64) {
    let [a0, a1, a2] = a;
    if w2 > 0.0 {
        let w = w2.sqrt();
        let c2 = a2 / w2;
        let b = a1 / w2;
        let a_ = (a0 - 2.0 * c2) / w2;
        let (y0, y1) = (x - a_, v - b);
        let (c, s) = ((w * h).cos(), (w * h).sin());
        (
            y0 * c + y1 / w * s + a_ + b * h + c2 * h * h,
            -y0 * w * s + y1 * c + b + 2.0 * c2 * h,
        )
    } else {
        (
            x + v * h + a0 * h * h / 2.0 + a1 * h.powi(3) / 6.0 + a2 * h.powi(4) / 12.0,
            v + a0 * h + a1 * h * h / 2.0 + a2 * h.powi(3) / 3.0,
        )
    }
}

impl Unit for OscillatorMass {
    fn name(&self) -> &str {
        &self.name
    }
    fn enter_initialization(
        &mut self,
        _t0: f64,
        _stop: Option<f64>,
        _tol: Option<f64>,
    ) -> Result<()> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<()> {
        Ok(())
    }
    fn set_real(&mut self, refs: &[u32], vals: &[f64]) -> Result<()> {
        for (&r, &v) in refs.iter().zip(vals) {
            let p = &mut self.p;
            match r {
                1 => p.m = v,
                2 => p.k = v,
                3 => p.kc = v,
                4 => p.x = v,
                5 => p.v = v,
                6 => p.f[0] = v,
                7 => p.xi[0] = v,
                _ => return Err(bad_ref(&self.name, r)),
            }
        }
        Ok(())
    }
    fn get_real(&mut self, refs: &[u32], out: &mut [f64]) -> Result<()> {
        for (&r, o) in refs.iter().zip(out.iter_mut()) {
            if !matches!(r, 1 | 2 | 3 | 6 | 7 | 8 | 9 | 10) {
                return Err(bad_ref(&self.name, r));
            }
            *o = self.value(r);
        }
        Ok(())
    }
    fn can_interpolate_inputs(&self) -> bool {
        true
    }
    fn set_input_derivatives(&mut self, refs: &[u32], order: i32, vals: &[f64]) -> Result<()> {
        let o = order as usize;
        for (&r, &v) in refs.iter().zip(vals) {
            match (r, o) {
                (6, 1 | 2) => self.p.f[o] = v,
                (7, 1 | 2) => self.p.xi[o] = v,
                _ => return Err(bad_ref(&self.name, r)),
            }
        }
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepOutcome> {
        if h > self.discard_h {
            return Ok(StepOutcome::Discard);
        }
        let p = &mut self.p;
        let a = [
            (p.kc * p.xi[0] + p.f[0]) / p.m,
            (p.kc * p.xi[1] + p.f[1]) / p.m,
            (p.kc * p.xi[2] + p.f[2]) / (2.0 * p.m),
        ];
        let (x, v) = exact_poly_step(p.x, p.v, (p.k + p.kc) / p.m, a, h);
        p.x = x;
        p.v = v;
        for q in [&mut p.f, &mut p.xi] {
            q[0] += q[1] * h + 0.5 * q[2] * h * h;
            q[1] += q[2] * h;
        }
        Ok(StepOutcome::Done)
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self, slot: usize) -> Result<()> {
        if self.saved.len() <= slot {
            self.saved.resize(slot + 1, self.p);
        }
        self.saved[slot] = self.p;
        Ok(())
    }
    fn restore_state(&mut self, slot: usize) -> Result<()> {
        self.p = *self.saved.get(slot).ok_or_else(|| {
            crate::error::Error::Usage(format!("unit '{}': no state in slot {slot}", self.name))
        })?;
        Ok(())
    }
    fn terminate(&mut self) -> Result<()> {
        Ok(())
    }
}
