//! `modelDescription.xml` for FMI 3.0 and FMI 2.0 co-simulation, parsed with quick-xml
//! into one version-neutral description. (Choice: quick-xml over `fmi-schema`, so that
//! every error carries the line of the offending element and FMI 2/3 share one type.)

use std::collections::HashMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::xml::{Document, Element};

/// FMI standard version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    V2,
    /// FMI 3.0.
    V3,
}

/// Base type of a variable as far as the master exchanges it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// FMI 2 Real, FMI 3 Float64.
    Real,
    /// FMI 2 Integer, FMI 3 Int32.
    Integer,
    /// FMI 3 UInt64 (used for structural parameters / array sizes).
    UInt64,
    /// Boolean.
    Boolean,
    /// String (parameters only).
    String,
    /// Any other type (Float32, Int8 … clocks, binaries): listed, not exchanged.
    Other,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `structuralParameter` (FMI 3).
    StructuralParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
    /// `independent`.
    Independent,
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous`.
    Continuous,
}

/// One array dimension (FMI 3 `<Dimension>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// A fixed size.
    Fixed(u64),
    /// Sized by the (structural parameter) variable with this value reference.
    Vr(u32),
}

/// One model variable.
#[derive(Debug, Clone)]
pub struct Variable {
    /// Name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Base type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value as written (space-separated for arrays).
    pub start: Option<String>,
    /// Unit name (direct or through the declared type).
    pub unit: Option<String>,
    /// Description.
    pub description: String,
    /// Array dimensions (empty = scalar).
    pub dims: Vec<Dim>,
    /// Line in modelDescription.xml.
    pub line: usize,
}

/// A unit definition: SI base exponents (kg, m, s, A, K, mol, cd, rad), factor, offset.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitDef {
    /// Unit name.
    pub name: String,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    /// value_SI = factor * value + offset.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
}

/// `<DefaultExperiment>`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DefaultExperiment {
    /// Start time (s).
    pub start_time: Option<f64>,
    /// Stop time (s).
    pub stop_time: Option<f64>,
    /// Tolerance.
    pub tolerance: Option<f64>,
    /// Step size (s).
    pub step_size: Option<f64>,
}

/// A parsed model description.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    /// FMI version.
    pub version: FmiVersion,
    /// `modelName`.
    pub model_name: String,
    /// Co-simulation `modelIdentifier` (library stem).
    pub model_identifier: String,
    /// FMI 3 `instantiationToken` / FMI 2 `guid`.
    pub token: String,
    /// `canGetAndSetFMUstate` / `canGetAndSetFMUState`.
    pub can_get_set_state: bool,
    /// `canSerializeFMUstate` / `canSerializeFMUState`.
    pub can_serialize_state: bool,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_step: bool,
    /// FMI 2 `canInterpolateInputs` (inputs given with derivatives).
    pub can_interpolate_inputs: bool,
    /// Variables in document order.
    pub variables: Vec<Variable>,
    /// Unit definitions.
    pub units: Vec<UnitDef>,
    /// Default experiment.
    pub default_experiment: DefaultExperiment,
    by_name: HashMap<String, usize>,
}

fn md_err(file: &Path, el: &Element, message: impl Into<String>) -> Error {
    Error::ModelDescription {
        file: file.to_path_buf(),
        line: el.line,
        element: match el.attr("name") {
            Some(n) => format!("{} name=\"{n}\"", el.name),
            None => el.name.clone(),
        },
        message: message.into(),
    }
}

fn parse_bool(file: &Path, el: &Element, key: &str) -> Result<bool> {
    match el.attr(key) {
        None | Some("false") | Some("0") => Ok(false),
        Some("true") | Some("1") => Ok(true),
        Some(v) => Err(md_err(
            file,
            el,
            format!("attribute {key}=\"{v}\": expected true or false"),
        )),
    }
}

fn parse_f64_attr(file: &Path, el: &Element, key: &str) -> Result<Option<f64>> {
    el.attr(key)
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                md_err(
                    file,
                    el,
                    format!("attribute {key}=\"{v}\": expected a number"),
                )
            })
        })
        .transpose()
}

/// Parses SI unit definitions (`<UnitDefinitions>`; same schema in FMI 2 and 3, and in SSP).
pub fn parse_units(file: &Path, defs: &Element) -> Result<Vec<UnitDef>> {
    let mut units = Vec::new();
    for u in defs.children_named("Unit") {
        let name = u
            .attr("name")
            .ok_or_else(|| md_err(file, u, "missing attribute 'name'"))?
            .to_string();
        let mut exponents = [0i32; 8];
        let mut factor = 1.0;
        let mut offset = 0.0;
        if let Some(b) = u.child("BaseUnit") {
            for (i, k) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                .iter()
                .enumerate()
            {
                if let Some(v) = b.attr(k) {
                    exponents[i] = v.trim().parse().map_err(|_| {
                        md_err(
                            file,
                            b,
                            format!("attribute {k}=\"{v}\": expected an integer"),
                        )
                    })?;
                }
            }
            factor = parse_f64_attr(file, b, "factor")?.unwrap_or(1.0);
            offset = parse_f64_attr(file, b, "offset")?.unwrap_or(0.0);
        }
        units.push(UnitDef {
            name,
            exponents,
            factor,
            offset,
        });
    }
    Ok(units)
}

impl ModelDescription {
    /// Reads `modelDescription.xml` from a file.
    pub fn read(path: &Path) -> Result<Self> {
        let doc = Document::read(path)?;
        Self::from_document(&doc)
    }

    /// Parses from text (`file` used in messages).
    pub fn parse(file: &Path, text: &str) -> Result<Self> {
        let doc = Document::parse(file, text)?;
        Self::from_document(&doc)
    }

    fn from_document(doc: &Document) -> Result<Self> {
        let file = doc.file.as_path();
        let root = &doc.root;
        if root.name != "fmiModelDescription" {
            return Err(md_err(
                file,
                root,
                "expected root element <fmiModelDescription>",
            ));
        }
        let ver = root.attr("fmiVersion").unwrap_or("");
        let version = if ver.starts_with("3.") {
            FmiVersion::V3
        } else if ver.starts_with("2.") {
            FmiVersion::V2
        } else {
            return Err(md_err(
                file,
                root,
                format!("fmiVersion=\"{ver}\": expected 2.0 or 3.x"),
            ));
        };
        let token_key = if version == FmiVersion::V3 {
            "instantiationToken"
        } else {
            "guid"
        };
        let token = root
            .attr(token_key)
            .ok_or_else(|| md_err(file, root, format!("missing attribute '{token_key}'")))?
            .to_string();
        let model_name = root.attr("modelName").unwrap_or("").to_string();
        let cs = root.child("CoSimulation").ok_or_else(|| {
            md_err(
                file,
                root,
                "no <CoSimulation> element: the FMU does not support co-simulation",
            )
        })?;
        let model_identifier = cs
            .attr("modelIdentifier")
            .ok_or_else(|| md_err(file, cs, "missing attribute 'modelIdentifier'"))?
            .to_string();
        let (k_state, k_ser) = match version {
            FmiVersion::V3 => ("canGetAndSetFMUState", "canSerializeFMUState"),
            FmiVersion::V2 => ("canGetAndSetFMUstate", "canSerializeFMUstate"),
        };
        let can_get_set_state = parse_bool(file, cs, k_state)?;
        let can_serialize_state = parse_bool(file, cs, k_ser)?;
        let can_handle_variable_step =
            parse_bool(file, cs, "canHandleVariableCommunicationStepSize")?;
        let can_interpolate_inputs =
            version == FmiVersion::V2 && parse_bool(file, cs, "canInterpolateInputs")?;

        let units = match root.child("UnitDefinitions") {
            Some(d) => parse_units(file, d)?,
            None => Vec::new(),
        };
        // declared types → unit
        let mut type_units: HashMap<String, String> = HashMap::new();
        if let Some(td) = root.child("TypeDefinitions") {
            for t in &td.children {
                let (name, unit) = match version {
                    FmiVersion::V2 => (
                        t.attr("name"),
                        t.children.first().and_then(|c| c.attr("unit")),
                    ),
                    FmiVersion::V3 => (t.attr("name"), t.attr("unit")),
                };
                if let (Some(n), Some(u)) = (name, unit) {
                    type_units.insert(n.to_string(), u.to_string());
                }
            }
        }
        let default_experiment = match root.child("DefaultExperiment") {
            Some(d) => DefaultExperiment {
                start_time: parse_f64_attr(file, d, "startTime")?,
                stop_time: parse_f64_attr(file, d, "stopTime")?,
                tolerance: parse_f64_attr(file, d, "tolerance")?,
                step_size: parse_f64_attr(file, d, "stepSize")?,
            },
            None => DefaultExperiment::default(),
        };
        let mv = root
            .child("ModelVariables")
            .ok_or_else(|| md_err(file, root, "missing <ModelVariables>"))?;
        let mut variables = Vec::new();
        for el in &mv.children {
            let v = match version {
                FmiVersion::V2 => parse_var2(file, el, &type_units)?,
                FmiVersion::V3 => parse_var3(file, el, &type_units)?,
            };
            variables.push(v);
        }
        // value-reference uniqueness
        let mut seen: HashMap<(u32, u8), usize> = HashMap::new();
        for (i, v) in variables.iter().enumerate() {
            // FMI 3: unique over all variables; FMI 2: unique per base type, aliases allowed
            // only between variables the master never sets.
            let key = match version {
                FmiVersion::V3 => (v.vr, 0),
                FmiVersion::V2 => (v.vr, v.ty as u8 + 1),
            };
            if let Some(&j) = seen.get(&key) {
                let settable = |x: &Variable| {
                    matches!(
                        x.causality,
                        Causality::Input | Causality::Parameter | Causality::StructuralParameter
                    )
                };
                if version == FmiVersion::V3 || settable(v) || settable(&variables[j]) {
                    let el = &mv.children[i];
                    return Err(md_err(
                        file,
                        el,
                        format!(
                            "duplicate valueReference {} (already used by '{}' on line {})",
                            v.vr, variables[j].name, variables[j].line
                        ),
                    ));
                }
            } else {
                seen.insert(key, i);
            }
        }
        let mut by_name = HashMap::new();
        for (i, v) in variables.iter().enumerate() {
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(md_err(
                    file,
                    &mv.children[i],
                    format!("duplicate variable name '{}'", v.name),
                ));
            }
        }
        Ok(Self {
            version,
            model_name,
            model_identifier,
            token,
            can_get_set_state,
            can_serialize_state,
            can_handle_variable_step,
            can_interpolate_inputs,
            variables,
            units,
            default_experiment,
            by_name,
        })
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// The variable with this value reference and type.
    pub fn variable_by_vr(&self, vr: u32, ty: VarType) -> Option<&Variable> {
        self.variables.iter().find(|v| v.vr == vr && v.ty == ty)
    }

    /// Number of values of a variable, resolving FMI 3 dimensions through structural
    /// parameters' start values.
    pub fn len_of(&self, v: &Variable) -> usize {
        self.len_of_with(v, &HashMap::new())
    }

    /// As [`ModelDescription::len_of`], with structural parameters set by the scene
    /// (value reference → value) taking precedence over their start values.
    pub fn len_of_with(&self, v: &Variable, structural: &HashMap<u32, usize>) -> usize {
        let mut n = 1usize;
        for d in &v.dims {
            n *= match *d {
                Dim::Fixed(k) => k as usize,
                Dim::Vr(vr) if structural.contains_key(&vr) => structural[&vr],
                Dim::Vr(vr) => self
                    .variables
                    .iter()
                    .find(|s| s.vr == vr)
                    .and_then(|s| s.start.as_deref())
                    .and_then(|s| s.trim().parse::<usize>().ok())
                    .unwrap_or(0),
            };
        }
        n
    }

    /// The unit definition for `name`.
    pub fn unit_def(&self, name: &str) -> Option<&UnitDef> {
        self.units.iter().find(|u| u.name == name)
    }
}

fn parse_causality(file: &Path, el: &Element) -> Result<Causality> {
    Ok(match el.attr("causality").unwrap_or("local") {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "structuralParameter" => Causality::StructuralParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        c => {
            return Err(md_err(
                file,
                el,
                format!("causality=\"{c}\": unknown causality"),
            ));
        }
    })
}

fn parse_variability(file: &Path, el: &Element, default: Variability) -> Result<Variability> {
    Ok(match el.attr("variability") {
        None => default,
        Some("constant") => Variability::Constant,
        Some("fixed") => Variability::Fixed,
        Some("tunable") => Variability::Tunable,
        Some("discrete") => Variability::Discrete,
        Some("continuous") => Variability::Continuous,
        Some(c) => {
            return Err(md_err(
                file,
                el,
                format!("variability=\"{c}\": unknown variability"),
            ));
        }
    })
}

fn parse_vr(file: &Path, el: &Element) -> Result<u32> {
    let s = el
        .attr("valueReference")
        .ok_or_else(|| md_err(file, el, "missing attribute 'valueReference'"))?;
    s.trim().parse().map_err(|_| {
        md_err(
            file,
            el,
            format!("valueReference=\"{s}\": expected an unsigned 32-bit integer"),
        )
    })
}

fn parse_var2(file: &Path, el: &Element, type_units: &HashMap<String, String>) -> Result<Variable> {
    if el.name != "ScalarVariable" {
        return Err(md_err(
            file,
            el,
            "expected <ScalarVariable> in FMI 2.0 <ModelVariables>",
        ));
    }
    let name = el
        .attr("name")
        .ok_or_else(|| md_err(file, el, "missing attribute 'name'"))?
        .to_string();
    let vr = parse_vr(file, el)?;
    let causality = parse_causality(file, el)?;
    let variability = parse_variability(file, el, Variability::Continuous)?;
    let tel = el
        .children
        .iter()
        .find(|c| {
            matches!(
                c.name.as_str(),
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
            )
        })
        .ok_or_else(|| {
            md_err(
                file,
                el,
                "missing type element (<Real>, <Integer>, <Boolean>, <String>)",
            )
        })?;
    let ty = match tel.name.as_str() {
        "Real" => VarType::Real,
        "Integer" | "Enumeration" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        _ => VarType::String,
    };
    let unit = tel.attr("unit").map(str::to_string).or_else(|| {
        tel.attr("declaredType")
            .and_then(|d| type_units.get(d).cloned())
    });
    Ok(Variable {
        name,
        vr,
        ty,
        causality,
        variability,
        start: tel.attr("start").map(str::to_string),
        unit,
        description: el.attr("description").unwrap_or("").to_string(),
        dims: Vec::new(),
        line: el.line,
    })
}

fn parse_var3(file: &Path, el: &Element, type_units: &HashMap<String, String>) -> Result<Variable> {
    let ty = match el.name.as_str() {
        "Float64" => VarType::Real,
        "Int32" => VarType::Integer,
        "UInt64" => VarType::UInt64,
        "Boolean" => VarType::Boolean,
        "String" => VarType::String,
        _ => VarType::Other,
    };
    let name = el
        .attr("name")
        .ok_or_else(|| md_err(file, el, "missing attribute 'name'"))?
        .to_string();
    let vr = parse_vr(file, el)?;
    let causality = parse_causality(file, el)?;
    let default_var = if matches!(el.name.as_str(), "Float64" | "Float32") {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    let variability = parse_variability(file, el, default_var)?;
    let mut dims = Vec::new();
    for d in el.children_named("Dimension") {
        if let Some(s) = d.attr("start") {
            dims.push(Dim::Fixed(s.trim().parse().map_err(|_| {
                md_err(
                    file,
                    d,
                    format!("start=\"{s}\": expected an unsigned integer"),
                )
            })?));
        } else if d.attr("valueReference").is_some() {
            dims.push(Dim::Vr(parse_vr(file, d)?));
        } else {
            return Err(md_err(
                file,
                d,
                "expected attribute 'start' or 'valueReference'",
            ));
        }
    }
    let start = el.attr("start").map(str::to_string).or_else(|| {
        el.child("Start")
            .and_then(|s| s.attr("value"))
            .map(str::to_string)
    });
    let unit = el.attr("unit").map(str::to_string).or_else(|| {
        el.attr("declaredType")
            .and_then(|d| type_units.get(d).cloned())
    });
    Ok(Variable {
        name,
        vr,
        ty,
        causality,
        variability,
        start,
        unit,
        description: el.attr("description").unwrap_or("").to_string(),
        dims,
        line: el.line,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MD3: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{abc}">
  <CoSimulation modelIdentifier="m" canGetAndSetFMUState="true" canSerializeFMUState="true"
     canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit></UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="F" valueReference="2" causality="output" unit="mm">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="G" valueReference="3" causality="input" start="1 2"><Dimension start="2"/></Float64>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn fmi3_arrays_and_units() {
        let md = ModelDescription::parse(Path::new("md.xml"), MD3).unwrap();
        assert_eq!(md.version, FmiVersion::V3);
        assert!(md.can_get_set_state && md.can_serialize_state);
        let f = md.variable("F").unwrap();
        assert_eq!(md.len_of(f), 3);
        assert_eq!(md.len_of(md.variable("G").unwrap()), 2);
        assert_eq!(f.unit.as_deref(), Some("mm"));
        assert_eq!(md.unit_def("mm").unwrap().factor, 0.001);
    }

    #[test]
    fn duplicate_and_missing_vr() {
        let dup = MD3.replace("valueReference=\"3\"", "valueReference=\"2\"");
        let e = ModelDescription::parse(Path::new("md.xml"), &dup)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duplicate valueReference 2"), "{e}");
        assert!(e.contains("md.xml:12"), "{e}");
        let miss = MD3.replace(" valueReference=\"3\"", "");
        let e = ModelDescription::parse(Path::new("md.xml"), &miss)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("missing attribute 'valueReference'") && e.contains("name=\"G\""),
            "{e}"
        );
    }

    #[test]
    fn fmi2_scalar() {
        let md2 = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m2" canGetAndSetFMUstate="true"/>
  <TypeDefinitions><SimpleType name="Force"><Real unit="N"/></SimpleType></TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real declaredType="Force"/></ScalarVariable>
    <ScalarVariable name="xa" valueReference="0" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Integer start="2"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let md = ModelDescription::parse(Path::new("md.xml"), md2).unwrap();
        assert_eq!(md.version, FmiVersion::V2);
        assert_eq!(md.model_identifier, "m2");
        assert_eq!(md.variable("x").unwrap().unit.as_deref(), Some("N"));
        assert_eq!(md.variable("k").unwrap().ty, VarType::Integer);
    }
}
