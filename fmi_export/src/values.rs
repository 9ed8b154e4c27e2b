//! The value store: every variable of the table lives here, typed, arrays contiguous.
//!
//! Importers write parameters and inputs into the store through `fmi*Set*`; the model
//! reads them in `initialize`/`do_step` and writes its outputs back; `fmi*Get*` reads
//! the store. A get or set is therefore a bounds-checked copy, never a model call.

use serde::{Deserialize, Serialize};

use crate::variables::{Start, VarType, Variable};

/// Value references must stay below this so that FMI 2 element references fit in 32 bits.
pub const MAX_VR: u32 = 1 << 11;
/// Largest array length representable in the FMI 2 element encoding.
pub const MAX_ARRAY_LEN: usize = 1 << 20;
/// Marks an FMI 2 value reference that addresses one element of an array.
const FMI2_ELEMENT_FLAG: u32 = 1 << 31;

/// Where a variable's elements are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Slot {
    /// Offset into the store of the variable's type.
    pub offset: usize,
    /// Number of elements (1 for a scalar).
    pub len: usize,
}

/// Typed storage for all variables of one instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values {
    /// Row of the table for each value reference (`u32::MAX`: none).
    row_of_vr: Vec<u32>,
    /// Storage location per table row.
    slots: Vec<Slot>,
    floats: Vec<f64>,
    ints: Vec<i64>,
    bools: Vec<bool>,
    strings: Vec<String>,
}

impl Values {
    /// A store with every variable at its start value; arrays sized by the start
    /// values of their structural parameters.
    pub fn new(vars: &[Variable]) -> Self {
        let mut row_of_vr =
            vec![u32::MAX; vars.iter().map(|v| v.vr as usize + 1).max().unwrap_or(0)];
        for (row, v) in vars.iter().enumerate() {
            row_of_vr[v.vr as usize] = row as u32;
        }
        let mut values = Values {
            row_of_vr,
            slots: Vec::new(),
            floats: Vec::new(),
            ints: Vec::new(),
            bools: Vec::new(),
            strings: Vec::new(),
        };
        values.layout(vars, None);
        values
    }

    /// Recomputes array sizes from the current structural-parameter values; scalar values
    /// are kept, arrays whose size changed are reset to their start value.
    pub fn relayout(&mut self, vars: &[Variable]) {
        let old = self.clone();
        self.layout(vars, Some(&old));
    }

    fn layout(&mut self, vars: &[Variable], old: Option<&Values>) {
        let sizes: Vec<usize> = vars
            .iter()
            .map(|v| {
                v.dim.len_with(|svr| {
                    let source = old.unwrap_or(self);
                    match source.row(svr) {
                        Some(r) if !source.slots.is_empty() => {
                            source.ints[source.slots[r].offset].max(0) as usize
                        }
                        _ => vars
                            .iter()
                            .find(|w| w.vr == svr)
                            .map(|w| match w.start {
                                Start::Int(n) => n.max(0) as usize,
                                _ => 0,
                            })
                            .unwrap_or(0),
                    }
                })
            })
            .collect();
        self.slots.clear();
        self.floats.clear();
        self.ints.clear();
        self.bools.clear();
        self.strings.clear();
        for (row, (v, &len)) in vars.iter().zip(&sizes).enumerate() {
            let kept = old.and_then(|o| {
                let s = *o.slots.get(row)?;
                (s.len == len).then_some((o, s))
            });
            let offset = match v.ty {
                VarType::Float64 => {
                    let off = self.floats.len();
                    match (kept, v.start) {
                        (Some((o, s)), _) => self
                            .floats
                            .extend_from_slice(&o.floats[s.offset..s.offset + len]),
                        (None, Start::Float(x)) => self.floats.resize(off + len, x),
                        (None, _) => self.floats.resize(off + len, 0.0),
                    }
                    off
                }
                VarType::Int32 | VarType::UInt64 => {
                    let off = self.ints.len();
                    match (kept, v.start) {
                        (Some((o, s)), _) => self
                            .ints
                            .extend_from_slice(&o.ints[s.offset..s.offset + len]),
                        (None, Start::Int(x)) => self.ints.resize(off + len, x),
                        (None, _) => self.ints.resize(off + len, 0),
                    }
                    off
                }
                VarType::Boolean => {
                    let off = self.bools.len();
                    match (kept, v.start) {
                        (Some((o, s)), _) => self
                            .bools
                            .extend_from_slice(&o.bools[s.offset..s.offset + len]),
                        (None, Start::Bool(x)) => self.bools.resize(off + len, x),
                        (None, _) => self.bools.resize(off + len, false),
                    }
                    off
                }
                VarType::String => {
                    let off = self.strings.len();
                    match (kept, v.start) {
                        (Some((o, s)), _) => self
                            .strings
                            .extend_from_slice(&o.strings[s.offset..s.offset + len]),
                        (None, Start::Str(x)) => self.strings.resize(off + len, x.to_string()),
                        (None, _) => self.strings.resize(off + len, String::new()),
                    }
                    off
                }
            };
            self.slots.push(Slot { offset, len });
        }
    }

    /// Table row of a value reference, if it exists.
    #[inline]
    pub fn row(&self, vr: u32) -> Option<usize> {
        match self.row_of_vr.get(vr as usize) {
            Some(&r) if r != u32::MAX => Some(r as usize),
            _ => None,
        }
    }

    /// Storage slot of a table row.
    #[inline]
    pub fn slot(&self, row: usize) -> Slot {
        self.slots[row]
    }

    /// True if the store was laid out for a table with this many rows and these slots
    /// (used to reject a deserialized state of another FMU build).
    pub fn matches_table(&self, vars: &[Variable]) -> bool {
        self.slots.len() == vars.len()
            && vars
                .iter()
                .enumerate()
                .all(|(row, v)| self.row(v.vr) == Some(row))
    }

    fn slot_of(&self, vr: u32) -> Slot {
        match self.row(vr) {
            Some(r) => self.slots[r],
            None => panic!("value reference {vr} is not in the variable table"),
        }
    }

    /// Scalar `Float64` value.
    #[inline]
    pub fn f64(&self, vr: impl Into<u32>) -> f64 {
        self.floats[self.slot_of(vr.into()).offset]
    }

    /// Sets a scalar `Float64` value.
    #[inline]
    pub fn set_f64(&mut self, vr: impl Into<u32>, x: f64) {
        let off = self.slot_of(vr.into()).offset;
        self.floats[off] = x;
    }

    /// Elements of a `Float64` variable.
    #[inline]
    pub fn f64s(&self, vr: impl Into<u32>) -> &[f64] {
        let s = self.slot_of(vr.into());
        &self.floats[s.offset..s.offset + s.len]
    }

    /// Mutable elements of a `Float64` variable.
    #[inline]
    pub fn f64s_mut(&mut self, vr: impl Into<u32>) -> &mut [f64] {
        let s = self.slot_of(vr.into());
        &mut self.floats[s.offset..s.offset + s.len]
    }

    /// An input and an output `Float64` variable at once (for models that map one
    /// field onto another without copying): (elements of `input`, mutable elements
    /// of `output`). Panics if both are the same variable.
    pub fn f64s_in_out(
        &mut self,
        input: impl Into<u32>,
        output: impl Into<u32>,
    ) -> (&[f64], &mut [f64]) {
        let (a, b) = (self.slot_of(input.into()), self.slot_of(output.into()));
        assert!(
            a.offset != b.offset,
            "f64s_in_out needs two different variables"
        );
        if a.offset < b.offset {
            let (lo, hi) = self.floats.split_at_mut(b.offset);
            (&lo[a.offset..a.offset + a.len], &mut hi[..b.len])
        } else {
            let (lo, hi) = self.floats.split_at_mut(a.offset);
            (&hi[..a.len], &mut lo[b.offset..b.offset + b.len])
        }
    }

    /// Scalar integer value (`Int32` or `UInt64`).
    #[inline]
    pub fn int(&self, vr: impl Into<u32>) -> i64 {
        self.ints[self.slot_of(vr.into()).offset]
    }

    /// Sets a scalar integer value.
    #[inline]
    pub fn set_int(&mut self, vr: impl Into<u32>, x: i64) {
        let off = self.slot_of(vr.into()).offset;
        self.ints[off] = x;
    }

    /// Scalar boolean value.
    #[inline]
    pub fn bool(&self, vr: impl Into<u32>) -> bool {
        self.bools[self.slot_of(vr.into()).offset]
    }

    /// Sets a scalar boolean value.
    #[inline]
    pub fn set_bool(&mut self, vr: impl Into<u32>, x: bool) {
        let off = self.slot_of(vr.into()).offset;
        self.bools[off] = x;
    }

    /// Scalar string value.
    pub fn str(&self, vr: impl Into<u32>) -> &str {
        &self.strings[self.slot_of(vr.into()).offset]
    }

    /// Sets a scalar string value.
    pub fn set_str(&mut self, vr: impl Into<u32>, x: &str) {
        let off = self.slot_of(vr.into()).offset;
        self.strings[off] = x.to_string();
    }

    /// Number of elements of a variable.
    #[inline]
    pub fn len(&self, vr: impl Into<u32>) -> usize {
        self.slot_of(vr.into()).len
    }

    /// True if the table has no variables.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Raw float storage (layer use).
    pub(crate) fn floats_mut(&mut self) -> &mut [f64] {
        &mut self.floats
    }
    pub(crate) fn floats(&self) -> &[f64] {
        &self.floats
    }
    pub(crate) fn ints_mut(&mut self) -> &mut [i64] {
        &mut self.ints
    }
    pub(crate) fn ints(&self) -> &[i64] {
        &self.ints
    }
    pub(crate) fn bools_mut(&mut self) -> &mut [bool] {
        &mut self.bools
    }
    pub(crate) fn bools(&self) -> &[bool] {
        &self.bools
    }
    pub(crate) fn strings_mut(&mut self) -> &mut [String] {
        &mut self.strings
    }
    pub(crate) fn strings(&self) -> &[String] {
        &self.strings
    }
}

/// FMI 2 value reference of element `k` (0-based) of an array with value reference `vr`.
/// Scalars keep their own value reference.
pub fn fmi2_element_vr(vr: u32, k: usize) -> u32 {
    FMI2_ELEMENT_FLAG | (vr << 20) | k as u32
}

/// Splits an FMI 2 value reference into (variable value reference, element index).
pub fn fmi2_split_vr(vr2: u32) -> (u32, Option<usize>) {
    if vr2 & FMI2_ELEMENT_FLAG != 0 {
        (
            (vr2 & !FMI2_ELEMENT_FLAG) >> 20,
            Some((vr2 & (MAX_ARRAY_LEN as u32 - 1)) as usize),
        )
    } else {
        (vr2, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variables::Variable;

    const VARS: &[Variable] = &[
        Variable::time(0),
        Variable::structural(1, "n", 4, "size"),
        Variable::input(2, "u", 1.5, "input").array_sized_by(1),
        Variable::parameter(3, "k", 2.0, "gain"),
        Variable::output(4, "y", "output").array(3),
    ];

    #[test]
    fn layout_and_relayout_keep_scalars_and_resize_arrays() {
        let mut v = Values::new(VARS);
        assert_eq!(v.f64s(2u32), &[1.5; 4]);
        assert_eq!(v.len(4u32), 3);
        v.set_f64(3u32, 7.0);
        v.set_int(1u32, 6);
        v.relayout(VARS);
        assert_eq!(v.f64s(2u32), &[1.5; 6]);
        assert_eq!(v.f64(3u32), 7.0);
        assert!(v.matches_table(VARS));
    }

    #[test]
    fn fmi2_element_encoding_round_trips() {
        for (vr, k) in [(0u32, 0usize), (5, 2999), (MAX_VR - 1, MAX_ARRAY_LEN - 1)] {
            assert_eq!(fmi2_split_vr(fmi2_element_vr(vr, k)), (vr, Some(k)));
        }
        assert_eq!(fmi2_split_vr(17), (17, None));
    }
}
