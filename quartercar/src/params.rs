//! Quarter-car parameters (seed 001, Table 1, per corner).

use serde::{Deserialize, Serialize};

/// A parameter outside its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter '{name}' = {value} {unit}: {expected}")]
pub struct ParamsError {
    /// Parameter name (as in the FMU's variable table).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// Its unit.
    pub unit: &'static str,
    /// What was expected.
    pub expected: &'static str,
}

/// Mechanical parameters of one corner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Unsprung (wheel) mass m1 [kg]. Default 40.5 (seed 001 Table 1).
    pub m1: f64,
    /// Sprung (body) mass per corner m2 [kg]. Default 345: Table 1's 1380 kg is the
    /// whole vehicle, a quarter of it is 345 kg.
    pub m2: f64,
    /// Suspension stiffness ks [N/m]. Default 17 000.
    pub ks: f64,
    /// Suspension damping cs [N·s/m]. Default 1 500.
    pub cs: f64,
    /// Tire vertical stiffness kt [N/m] (internal point-contact tire). Default 192 000.
    pub kt: f64,
    /// Tire vertical damping ct [N·s/m]. Default 850.
    pub ct: f64,
    /// Gravitational acceleration g [m/s²]. Default 9.81.
    pub g: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            m1: 40.5,
            m2: 345.0,
            ks: 17_000.0,
            cs: 1_500.0,
            kt: 192_000.0,
            ct: 850.0,
            g: 9.81,
        }
    }
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    unit: &'static str,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamsError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamsError {
            name,
            value,
            unit,
            expected,
        })
    }
}

impl Params {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamsError> {
        check("m1", self.m1, "kg", self.m1 > 0.0, "must be positive")?;
        check("m2", self.m2, "kg", self.m2 > 0.0, "must be positive")?;
        check("ks", self.ks, "N/m", self.ks > 0.0, "must be positive")?;
        check(
            "cs",
            self.cs,
            "N.s/m",
            self.cs >= 0.0,
            "must not be negative",
        )?;
        check("kt", self.kt, "N/m", self.kt > 0.0, "must be positive")?;
        check(
            "ct",
            self.ct,
            "N.s/m",
            self.ct >= 0.0,
            "must not be negative",
        )?;
        check("g", self.g, "m/s2", self.g >= 0.0, "must not be negative")?;
        Ok(())
    }

    /// Static tire load M g = (m1 + m2) g [N].
    pub fn static_load(&self) -> f64 {
        (self.m1 + self.m2) * self.g
    }
}
