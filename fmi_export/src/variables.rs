//! The variable table: one declaration per FMU from which the model descriptions
//! (FMI 3.0 and 2.0), get/set dispatch, range checks and the documentation table
//! are all generated.
//!
//! A model declares `const VARIABLES: &[Variable]` built with the `const fn`
//! builders below, usually indexed by a `#[repr(u32)]` value-reference enum.

/// Base type of a variable. FMI 3 names in brackets, FMI 2 after the slash.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `Float64` / `Real`.
    Float64,
    /// `Int32` / `Integer`.
    Int32,
    /// `UInt64` in FMI 3 (array sizes, structural parameters) / `Integer` in FMI 2.
    UInt64,
    /// `Boolean` / `Boolean`.
    Boolean,
    /// `String` / `String` (scalars only: file paths, names).
    String,
}

impl VarType {
    /// Element name in an FMI 3.0 model description.
    pub fn fmi3_name(self) -> &'static str {
        match self {
            VarType::Float64 => "Float64",
            VarType::Int32 => "Int32",
            VarType::UInt64 => "UInt64",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }

    /// Element name in an FMI 2.0 model description.
    pub fn fmi2_name(self) -> &'static str {
        match self {
            VarType::Float64 => "Real",
            VarType::Int32 | VarType::UInt64 => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization (or tunable during the run).
    Parameter,
    /// Sizes arrays (FMI 3 only; written as a constant in FMI 2, where sizes are fixed).
    StructuralParameter,
    /// Computed from parameters during initialization.
    CalculatedParameter,
    /// Set by the importer before each step.
    Input,
    /// Computed by the FMU.
    Output,
    /// Internal but visible.
    Local,
    /// The independent variable (time). Exactly one per FMU.
    Independent,
}

impl Causality {
    /// Attribute value in both FMI versions (FMI 2 has no structural parameters).
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::StructuralParameter => "structuralParameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// Changeable between steps (parameters only).
    Tunable,
    /// Changes only at communication points / events.
    Discrete,
    /// Continuous-time variable.
    Continuous,
}

impl Variability {
    /// Attribute value in both FMI versions.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// Start value of a variable (broadcast to every element of an array).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// For `Float64`.
    Float(f64),
    /// For `Int32` and `UInt64`.
    Int(i64),
    /// For `Boolean`.
    Bool(bool),
    /// For `String`.
    Str(&'static str),
}

/// Size of a one-dimensional array variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// A scalar (no `<Dimension>`).
    Scalar,
    /// An array of fixed length.
    Fixed(usize),
    /// An array whose length is the value of the structural parameter with this value reference.
    Param(u32),
    /// A two-dimensional array (rows, columns), each sized by a structural parameter;
    /// stored row-major (the column index runs fastest), flattened to `name[k]` in FMI 2.
    Grid(u32, u32),
}

impl Dim {
    /// Value references of the structural parameters this size depends on.
    pub fn structural_refs(&self) -> Vec<u32> {
        match *self {
            Dim::Param(a) => vec![a],
            Dim::Grid(a, b) => vec![a, b],
            Dim::Scalar | Dim::Fixed(_) => Vec::new(),
        }
    }

    /// Number of elements, given the value of each structural parameter.
    pub fn len_with(&self, structural_value: impl Fn(u32) -> usize) -> usize {
        match *self {
            Dim::Scalar => 1,
            Dim::Fixed(n) => n,
            Dim::Param(a) => structural_value(a),
            Dim::Grid(a, b) => structural_value(a) * structural_value(b),
        }
    }
}

/// One row of the variable table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    /// Value reference (unique per FMU; FMI 3 addresses a whole array by it).
    pub vr: u32,
    /// Variable name; FMI 2 element names are `name[k]`, k = 1..n.
    pub name: &'static str,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value (written for parameters and inputs; the value before the first computation for outputs).
    pub start: Start,
    /// Unit symbol (SI, `.` for product, `/` for quotient, digits for powers: `N.s/m`, `m/s2`).
    pub unit: Option<&'static str>,
    /// Inclusive lower bound, checked on every set.
    pub min: Option<f64>,
    /// Inclusive upper bound, checked on every set.
    pub max: Option<f64>,
    /// One-line description.
    pub description: &'static str,
    /// Array size.
    pub dim: Dim,
    /// Computed only when read (see [`crate::FmuModel::refresh_lazy`]).
    pub lazy: bool,
}

impl Variable {
    const fn base(
        vr: u32,
        name: &'static str,
        ty: VarType,
        causality: Causality,
        variability: Variability,
        start: Start,
        description: &'static str,
    ) -> Self {
        Variable {
            vr,
            name,
            ty,
            causality,
            variability,
            start,
            unit: None,
            min: None,
            max: None,
            description,
            dim: Dim::Scalar,
            lazy: false,
        }
    }

    /// The independent variable `time` in seconds.
    pub const fn time(vr: u32) -> Self {
        Self::base(
            vr,
            "time",
            VarType::Float64,
            Causality::Independent,
            Variability::Continuous,
            Start::Float(0.0),
            "Simulation time",
        )
        .unit("s")
    }

    /// A fixed `Float64` parameter.
    pub const fn parameter(
        vr: u32,
        name: &'static str,
        start: f64,
        description: &'static str,
    ) -> Self {
        Self::base(
            vr,
            name,
            VarType::Float64,
            Causality::Parameter,
            Variability::Fixed,
            Start::Float(start),
            description,
        )
    }

    /// A fixed `Int32` parameter (enumerated modes, seeds, counts).
    pub const fn int_parameter(
        vr: u32,
        name: &'static str,
        start: i64,
        description: &'static str,
    ) -> Self {
        Self::base(
            vr,
            name,
            VarType::Int32,
            Causality::Parameter,
            Variability::Fixed,
            Start::Int(start),
            description,
        )
    }

    /// A fixed `Boolean` parameter.
    pub const fn bool_parameter(
        vr: u32,
        name: &'static str,
        start: bool,
        description: &'static str,
    ) -> Self {
        Self::base(
            vr,
            name,
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
            Start::Bool(start),
            description,
        )
    }

    /// A fixed `String` parameter (a file or folder path, a name).
    pub const fn string_parameter(
        vr: u32,
        name: &'static str,
        start: &'static str,
        description: &'static str,
    ) -> Self {
        Self::base(
            vr,
            name,
            VarType::String,
            Causality::Parameter,
            Variability::Fixed,
            Start::Str(start),
            description,
        )
    }

    /// A structural parameter sizing arrays (FMI 3: settable in Configuration Mode).
    pub const fn structural(
        vr: u32,
        name: &'static str,
        start: u64,
        description: &'static str,
    ) -> Self {
        Self::base(
            vr,
            name,
            VarType::UInt64,
            Causality::StructuralParameter,
            Variability::Fixed,
            Start::Int(start as i64),
            description,
        )
    }

    /// A continuous `Float64` input.
    pub const fn input(vr: u32, name: &'static str, start: f64, description: &'static str) -> Self {
        Self::base(
            vr,
            name,
            VarType::Float64,
            Causality::Input,
            Variability::Continuous,
            Start::Float(start),
            description,
        )
    }

    /// A continuous `Float64` output.
    pub const fn output(vr: u32, name: &'static str, description: &'static str) -> Self {
        Self::base(
            vr,
            name,
            VarType::Float64,
            Causality::Output,
            Variability::Continuous,
            Start::Float(0.0),
            description,
        )
    }

    /// A discrete `Int32` output (counters, flags).
    pub const fn int_output(vr: u32, name: &'static str, description: &'static str) -> Self {
        Self::base(
            vr,
            name,
            VarType::Int32,
            Causality::Output,
            Variability::Discrete,
            Start::Int(0),
            description,
        )
    }

    /// Sets the unit.
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    /// Sets the inclusive range.
    pub const fn range(mut self, min: f64, max: f64) -> Self {
        self.min = Some(min);
        self.max = Some(max);
        self
    }

    /// Sets only the inclusive lower bound.
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Makes a parameter tunable (changeable between steps).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Makes the variable a discrete-time variable.
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// Makes the variable an array of fixed length.
    pub const fn array(mut self, len: usize) -> Self {
        self.dim = Dim::Fixed(len);
        self
    }

    /// Makes the variable a (rows × columns) array, row-major, each dimension sized by
    /// a structural parameter.
    pub const fn array_grid(mut self, rows_vr: u32, cols_vr: u32) -> Self {
        self.dim = Dim::Grid(rows_vr, cols_vr);
        self
    }

    /// Makes the variable an array sized by a structural parameter.
    pub const fn array_sized_by(mut self, structural_vr: u32) -> Self {
        self.dim = Dim::Param(structural_vr);
        self
    }

    /// Marks an output as computed only when an importer reads it.
    pub const fn lazy(mut self) -> Self {
        self.lazy = true;
        self
    }

    /// Is this an array?
    pub fn is_array(&self) -> bool {
        !matches!(self.dim, Dim::Scalar)
    }

    /// Can the importer set this variable at all?
    pub fn is_settable(&self) -> bool {
        matches!(
            self.causality,
            Causality::Parameter | Causality::StructuralParameter | Causality::Input
        ) && self.variability != Variability::Constant
    }

    /// FMI `initial` attribute this layer uses (None: the attribute is not written).
    pub fn initial(&self) -> Option<&'static str> {
        match self.causality {
            Causality::Parameter | Causality::StructuralParameter => Some("exact"),
            Causality::CalculatedParameter | Causality::Output | Causality::Local => {
                if self.variability == Variability::Constant {
                    Some("exact")
                } else {
                    Some("calculated")
                }
            }
            Causality::Input | Causality::Independent => None,
        }
    }

    /// Is a `start` attribute written in the model description?
    pub fn writes_start(&self) -> bool {
        match self.causality {
            Causality::Independent => false,
            Causality::Input => true,
            _ => self.initial() == Some("exact"),
        }
    }
}

/// A defect in a variable table (found by [`check_table`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Two rows share a value reference.
    #[error("value reference {vr} is used by both '{first}' and '{second}'")]
    DuplicateValueReference {
        /// The value reference.
        vr: u32,
        /// First variable.
        first: &'static str,
        /// Second variable.
        second: &'static str,
    },
    /// Two rows share a name.
    #[error("variable name '{0}' is declared twice")]
    DuplicateName(&'static str),
    /// A start value does not match the type.
    #[error("variable '{0}': start value does not match its type")]
    StartType(&'static str),
    /// An array refers to something that is not a structural parameter.
    #[error(
        "array '{name}' is sized by value reference {vr}, which is not a UInt64 structural parameter"
    )]
    BadDimension {
        /// Array name.
        name: &'static str,
        /// Referenced value reference.
        vr: u32,
    },
    /// There must be exactly one independent variable.
    #[error("the table must declare exactly one independent variable (time), found {0}")]
    Independent(usize),
    /// Value references above 2^11 collide with the FMI 2 element encoding.
    #[error("variable '{0}': value references must be below 2048")]
    ValueReferenceTooLarge(&'static str),
}

/// Checks a table for the defects listed in [`TableError`].
pub fn check_table(vars: &[Variable]) -> Result<(), TableError> {
    let independents = vars
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independents != 1 {
        return Err(TableError::Independent(independents));
    }
    for (i, v) in vars.iter().enumerate() {
        if v.vr >= crate::values::MAX_VR {
            return Err(TableError::ValueReferenceTooLarge(v.name));
        }
        for w in &vars[..i] {
            if w.vr == v.vr {
                return Err(TableError::DuplicateValueReference {
                    vr: v.vr,
                    first: w.name,
                    second: v.name,
                });
            }
            if w.name == v.name {
                return Err(TableError::DuplicateName(v.name));
            }
        }
        let start_ok = matches!(
            (v.ty, v.start),
            (VarType::Float64, Start::Float(_))
                | (VarType::Int32, Start::Int(_))
                | (VarType::UInt64, Start::Int(_))
                | (VarType::Boolean, Start::Bool(_))
                | (VarType::String, Start::Str(_))
        );
        if !start_ok {
            return Err(TableError::StartType(v.name));
        }
        for svr in v.dim.structural_refs() {
            let ok = vars.iter().any(|w| {
                w.vr == svr
                    && w.causality == Causality::StructuralParameter
                    && w.ty == VarType::UInt64
            });
            if !ok {
                return Err(TableError::BadDimension {
                    name: v.name,
                    vr: svr,
                });
            }
        }
    }
    Ok(())
}
