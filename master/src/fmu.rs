//! A loaded FMU: extracted archive, model description, resolved binary.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::archive::{self, TempDir};
use crate::error::{Error, Result};
use crate::ffi::{Api, Instance};
use crate::md::{Causality, FmiVersion, ModelDescription, VarType, Variable};
use crate::unit::FmuUnit;

/// Platform folder of the binaries for this build.
pub fn platform_dir(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::V3 => "x86_64-linux",
        FmiVersion::V2 => "linux64",
    }
}

/// An FMU ready to instantiate (any number of instances).
#[derive(Debug)]
pub struct Fmu {
    /// The `.fmu` file (or folder) it was loaded from.
    pub path: PathBuf,
    /// The model description.
    pub md: ModelDescription,
    root: PathBuf,
    api: Option<Arc<Api>>,
    _dir: Option<TempDir>,
}

impl Fmu {
    /// Loads `path` (an `.fmu` archive or an extracted folder): reads the model
    /// description, opens the binary and resolves all required functions.
    pub fn load(path: &Path) -> Result<Self> {
        let mut f = Self::load_description(path)?;
        f.open_binary()?;
        Ok(f)
    }

    /// Reads only the model description (for `info` and `check`): no binary loaded.
    pub fn load_description(path: &Path) -> Result<Self> {
        let (dir, root) = if path.is_dir() {
            (None, path.to_path_buf())
        } else {
            let d = archive::extract(path)?;
            let r = d.path().to_path_buf();
            (Some(d), r)
        };
        let md_path = root.join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(Error::Archive {
                path: path.to_path_buf(),
                message: "no modelDescription.xml at the archive root".into(),
            });
        }
        let text = std::fs::read_to_string(&md_path).map_err(|e| Error::io(&md_path, e))?;
        let md = ModelDescription::parse(&path.join("modelDescription.xml"), &text)?;
        Ok(Self {
            path: path.to_path_buf(),
            md,
            root,
            api: None,
            _dir: dir,
        })
    }

    /// The platform binary inside the FMU.
    pub fn binary_path(&self) -> PathBuf {
        self.root
            .join("binaries")
            .join(platform_dir(self.md.version))
            .join(format!("{}.so", self.md.model_identifier))
    }

    fn open_binary(&mut self) -> Result<()> {
        let bin = self.binary_path();
        if !bin.is_file() {
            return Err(Error::Library {
                path: self.path.join(bin.strip_prefix(&self.root).unwrap_or(&bin)),
                message: format!(
                    "no binary for this platform (expected binaries/{}/{}.so)",
                    platform_dir(self.md.version),
                    self.md.model_identifier
                ),
            });
        }
        let api = Api::load(
            &bin,
            self.md.version,
            self.md.can_get_set_state,
            self.md.can_serialize_state,
            self.md.can_interpolate_inputs,
        )?;
        self.api = Some(Arc::new(api));
        Ok(())
    }

    /// Instantiates (binary must be loaded: [`Fmu::load`]).
    pub fn instantiate(&self, name: &str, echo_log: bool) -> Result<Instance> {
        let api = self
            .api
            .clone()
            .ok_or_else(|| Error::Usage(format!("{}: binary not loaded", self.path.display())))?;
        Instance::new(
            api,
            name,
            &self.md.token,
            &self.root.join("resources"),
            echo_log,
        )
    }

    /// Instantiates as a [`crate::unit::Unit`].
    pub fn unit(&self, name: &str, echo_log: bool) -> Result<FmuUnit> {
        Ok(FmuUnit {
            inst: self.instantiate(name, echo_log)?,
            interpolate: self.md.can_interpolate_inputs
                && self.api.as_ref().is_some_and(|a| a.has_input_derivatives()),
            state: self.md.can_get_set_state,
        })
    }

    /// Resolves a connector name to (references, element count, variable). FMI 3 arrays
    /// are one reference; FMI 2 arrays `name[1]..name[n]` (or `name[0]..`) one per element.
    pub fn resolve(&self, name: &str) -> Option<(Vec<u32>, usize, &Variable)> {
        self.resolve_with(name, &std::collections::HashMap::new())
    }

    /// As [`Fmu::resolve`], with structural parameters set by the scene.
    pub fn resolve_with(
        &self,
        name: &str,
        structural: &std::collections::HashMap<u32, usize>,
    ) -> Option<(Vec<u32>, usize, &Variable)> {
        if let Some(v) = self.md.variable(name) {
            return Some((vec![v.vr], self.md.len_of_with(v, structural), v));
        }
        // FMI 2 structured names
        let mut refs = Vec::new();
        let mut first: Option<&Variable> = None;
        for base in [1usize, 0] {
            let mut i = base;
            while let Some(v) = self.md.variable(&format!("{name}[{i}]")) {
                refs.push(v.vr);
                first.get_or_insert(v);
                i += 1;
            }
            if !refs.is_empty() {
                break;
            }
        }
        first.map(|v| {
            let n = refs.len();
            (refs, n, v)
        })
    }
}

/// Whether a scene may set the variable (parameters, structural parameters, inputs;
/// not constants, locals, outputs, calculated parameters or time).
pub fn is_settable(v: &Variable) -> bool {
    matches!(
        v.causality,
        Causality::Parameter | Causality::StructuralParameter | Causality::Input
    ) && v.variability != crate::md::Variability::Constant
}

/// A parameter value from a scene.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// Real.
    Real(f64),
    /// Integer.
    Integer(i64),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

/// Sets a parameter (or start value) on an instance, converting as the variable needs.
pub fn set_parameter(inst: &mut Instance, v: &Variable, val: &ParamValue) -> Result<()> {
    let mismatch = || {
        Error::Usage(format!(
            "instance '{}': parameter '{}' is {:?}, cannot take {val:?}",
            inst.name(),
            v.name,
            v.ty
        ))
    };
    if !is_settable(v) {
        return Err(Error::Usage(format!(
            "instance '{}': '{}' has causality {:?}, variability {:?} and cannot be set",
            inst.name(),
            v.name,
            v.causality,
            v.variability
        )));
    }
    match (v.ty, val) {
        (VarType::Real, ParamValue::Real(x)) => inst.set_real(&[v.vr], &[*x]),
        (VarType::Real, ParamValue::Integer(x)) => inst.set_real(&[v.vr], &[*x as f64]),
        (VarType::Integer, ParamValue::Integer(x)) => {
            inst.set_int(&[v.vr], &[i32::try_from(*x).map_err(|_| mismatch())?])
        }
        (VarType::UInt64, ParamValue::Integer(x)) => {
            inst.set_u64(&[v.vr], &[u64::try_from(*x).map_err(|_| mismatch())?])
        }
        (VarType::Boolean, ParamValue::Boolean(b)) => inst.set_bool(&[v.vr], &[*b]),
        (VarType::String, ParamValue::String(s)) => inst.set_string(v.vr, s),
        _ => Err(mismatch()),
    }
}
