//! SSP 1.0 scenes: `SystemStructure.ssd` (in a folder or an `.ssp` archive), `.ssv`
//! parameter sets, connections with `ssc:LinearTransformation`, units, the master's own
//! settings annotation, and SSP 2.0-style array connectors (`<ssc:Dimension size=".."/>`).
//!
//! Every error names the file, the line, the element and what was expected.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use crate::archive::{self, TempDir};
use crate::coupling::{Algorithm, Connection, ErrorEstimate, IterMethod, Settings, Signal, System};
use crate::error::{Error, Result};
use crate::fmu::{Fmu, ParamValue, set_parameter};
use crate::md::{Causality, UnitDef, VarType, parse_units};
use crate::unit::Unit;
use crate::xml::{Document, Element};

/// The annotation `type` the master reads its settings from.
pub const ANNOTATION_TYPE: &str = "org.tirepave.master";

/// What the scene records.
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    /// Every output variable of every component (default).
    AllOutputs,
    /// Only outputs that feed connections.
    Connected,
    /// The listed `component.variable` names.
    List(Vec<String>),
}

/// Settings from the annotation; `None` = default / CLI.
#[derive(Debug, Clone, Default)]
pub struct SceneSettings {
    /// `algorithm` = jacobi | gauss-seidel.
    pub algorithm: Option<Algorithm>,
    /// `step` (s).
    pub step: Option<f64>,
    /// `extrapolation` 0..2.
    pub extrapolation: Option<usize>,
    /// `iteration` = none | fixed-point | aitken | iqn-ils.
    pub iteration: Option<IterMethod>,
    /// `iterTolAbs`.
    pub iter_abs: Option<f64>,
    /// `iterTolRel`.
    pub iter_rel: Option<f64>,
    /// `maxIterations`.
    pub max_iterations: Option<usize>,
    /// `relaxation`.
    pub relaxation: Option<f64>,
    /// `adaptive` = true | false.
    pub adaptive: Option<bool>,
    /// `errTolAbs`.
    pub err_abs: Option<f64>,
    /// `errTolRel`.
    pub err_rel: Option<f64>,
    /// `minStep`.
    pub h_min: Option<f64>,
    /// `maxStep`.
    pub h_max: Option<f64>,
    /// `retryDiscard`.
    pub retry_discard: Option<bool>,
    /// `consistentStart`.
    pub consistent_start: Option<bool>,
    /// `gsOrder` (component names, comma-separated).
    pub gs_order: Option<Vec<String>>,
    /// `record` = all-outputs | connected | space-separated names.
    pub record: Option<Record>,
    /// `recordEvery`.
    pub record_every: Option<usize>,
    /// `refreshOutputs`.
    pub refresh_outputs: Option<bool>,
    /// `threads`.
    pub threads: Option<usize>,
    /// `<PowerBond force=".." velocity=".."/>` children: (force, velocity, line).
    pub power_bonds: Vec<(String, String, usize)>,
    /// `powerTolAbs` (W).
    pub power_abs: Option<f64>,
    /// `powerTolRel`.
    pub power_rel: Option<f64>,
    /// `errorEstimate` = extrapolation | energy | both.
    pub error_estimate: Option<ErrorEstimate>,
    /// `divergenceLimit`: largest magnitude a coupling signal may reach.
    pub divergence_limit: Option<f64>,
    /// `errorSignals`: the coupling signals (`comp.var`, space-separated) whose
    /// extrapolation error controls adaptive steps (default: all).
    pub error_signals: Option<Vec<String>>,
}

impl SceneSettings {
    /// Settings given as `key=value` pairs with the annotation's attribute names
    /// (`master run --setting errTolRel=1e-3`), checked as the annotation is.
    pub fn from_pairs(pairs: &[(String, String)]) -> Result<Self> {
        let el = Element {
            name: "Settings".into(),
            attrs: pairs.to_vec(),
            children: Vec::new(),
            line: 0,
            text: String::new(),
        };
        parse_settings(Path::new("<command line --setting>"), &el)
    }

    /// Replaces every setting `other` gives (power bonds are added).
    pub fn overlay(&mut self, other: SceneSettings) {
        if other.algorithm.is_some() {
            self.algorithm = other.algorithm;
        }
        if other.step.is_some() {
            self.step = other.step;
        }
        if other.extrapolation.is_some() {
            self.extrapolation = other.extrapolation;
        }
        if other.iteration.is_some() {
            self.iteration = other.iteration;
        }
        if other.iter_abs.is_some() {
            self.iter_abs = other.iter_abs;
        }
        if other.iter_rel.is_some() {
            self.iter_rel = other.iter_rel;
        }
        if other.max_iterations.is_some() {
            self.max_iterations = other.max_iterations;
        }
        if other.relaxation.is_some() {
            self.relaxation = other.relaxation;
        }
        if other.adaptive.is_some() {
            self.adaptive = other.adaptive;
        }
        if other.err_abs.is_some() {
            self.err_abs = other.err_abs;
        }
        if other.err_rel.is_some() {
            self.err_rel = other.err_rel;
        }
        if other.h_min.is_some() {
            self.h_min = other.h_min;
        }
        if other.h_max.is_some() {
            self.h_max = other.h_max;
        }
        if other.retry_discard.is_some() {
            self.retry_discard = other.retry_discard;
        }
        if other.consistent_start.is_some() {
            self.consistent_start = other.consistent_start;
        }
        if other.gs_order.is_some() {
            self.gs_order = other.gs_order;
        }
        if other.record.is_some() {
            self.record = other.record;
        }
        if other.record_every.is_some() {
            self.record_every = other.record_every;
        }
        if other.refresh_outputs.is_some() {
            self.refresh_outputs = other.refresh_outputs;
        }
        if other.threads.is_some() {
            self.threads = other.threads;
        }
        if other.power_abs.is_some() {
            self.power_abs = other.power_abs;
        }
        if other.power_rel.is_some() {
            self.power_rel = other.power_rel;
        }
        if other.error_estimate.is_some() {
            self.error_estimate = other.error_estimate;
        }
        if other.divergence_limit.is_some() {
            self.divergence_limit = other.divergence_limit;
        }
        if other.error_signals.is_some() {
            self.error_signals = other.error_signals;
        }
        self.power_bonds.extend(other.power_bonds);
    }
}

/// One parameter assignment.
#[derive(Debug, Clone)]
pub struct ParamAssign {
    /// Variable name in the FMU.
    pub name: String,
    /// Value.
    pub value: ParamValue,
    /// File and line it came from.
    pub file: PathBuf,
    /// Line.
    pub line: usize,
}

/// A declared connector.
#[derive(Debug, Clone)]
pub struct ConnectorDecl {
    /// Name.
    pub name: String,
    /// `kind`.
    pub kind: String,
    /// Type element local name (`Real`, `Integer` …), if given.
    pub ty: Option<String>,
    /// `unit`, if given.
    pub unit: Option<String>,
    /// Array size from `<ssc:Dimension size>` (product), if given.
    pub size: Option<usize>,
    /// Line.
    pub line: usize,
}

/// A component of the scene.
#[derive(Debug, Clone)]
pub struct ComponentDecl {
    /// Instance name.
    pub name: String,
    /// Resolved FMU path.
    pub source: PathBuf,
    /// Declared connectors.
    pub connectors: Vec<ConnectorDecl>,
    /// Parameters in binding order.
    pub params: Vec<ParamAssign>,
    /// Line.
    pub line: usize,
}

/// A connection as written.
#[derive(Debug, Clone)]
pub struct ConnectionDecl {
    /// Start (source) component.
    pub from: (String, String),
    /// End (destination) component.
    pub to: (String, String),
    /// LinearTransformation factor.
    pub factor: f64,
    /// LinearTransformation offset.
    pub offset: f64,
    /// Line.
    pub line: usize,
}

/// A parsed scene.
#[derive(Debug)]
pub struct Scene {
    /// The `.ssd` file.
    pub file: PathBuf,
    /// Components.
    pub components: Vec<ComponentDecl>,
    /// Connections.
    pub connections: Vec<ConnectionDecl>,
    /// Units declared in the SSD.
    pub units: Vec<UnitDef>,
    /// DefaultExperiment start.
    pub start: Option<f64>,
    /// DefaultExperiment stop.
    pub stop: Option<f64>,
    /// Master settings from the annotation.
    pub settings: SceneSettings,
    /// Warnings found while checking.
    pub warnings: Vec<String>,
    _dir: Option<TempDir>,
}

fn elname(el: &Element) -> String {
    match el.attr("name") {
        Some(n) => format!("{} name=\"{n}\"", el.name),
        None => el.name.clone(),
    }
}

fn serr(file: &Path, el: &Element, msg: impl Into<String>) -> Error {
    Error::Scene {
        file: file.to_path_buf(),
        line: el.line,
        element: elname(el),
        message: msg.into(),
    }
}

fn f64_attr(file: &Path, el: &Element, k: &str) -> Result<Option<f64>> {
    el.attr(k)
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                serr(
                    file,
                    el,
                    format!("attribute {k}=\"{v}\": expected a number"),
                )
            })
        })
        .transpose()
}

fn bool_attr(file: &Path, el: &Element, k: &str) -> Result<Option<bool>> {
    el.attr(k)
        .map(|v| match v.trim() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(serr(
                file,
                el,
                format!("attribute {k}=\"{v}\": expected true or false"),
            )),
        })
        .transpose()
}

fn usize_attr(file: &Path, el: &Element, k: &str) -> Result<Option<usize>> {
    el.attr(k)
        .map(|v| {
            v.trim().parse::<usize>().map_err(|_| {
                serr(
                    file,
                    el,
                    format!("attribute {k}=\"{v}\": expected a non-negative integer"),
                )
            })
        })
        .transpose()
}

/// Parses the master's `<Settings>` element.
pub fn parse_settings(file: &Path, el: &Element) -> Result<SceneSettings> {
    let known = [
        "algorithm",
        "step",
        "extrapolation",
        "iteration",
        "iterTolAbs",
        "iterTolRel",
        "maxIterations",
        "relaxation",
        "adaptive",
        "errTolAbs",
        "errTolRel",
        "minStep",
        "maxStep",
        "retryDiscard",
        "consistentStart",
        "gsOrder",
        "record",
        "recordEvery",
        "refreshOutputs",
        "threads",
        "powerTolAbs",
        "powerTolRel",
        "errorEstimate",
        "divergenceLimit",
        "errorSignals",
    ];
    for (k, _) in &el.attrs {
        if !known.contains(&k.as_str()) {
            return Err(serr(
                file,
                el,
                format!("unknown setting '{k}' (known: {})", known.join(", ")),
            ));
        }
    }
    let algorithm = el
        .attr("algorithm")
        .map(|a| match a {
            "jacobi" => Ok(Algorithm::Jacobi),
            "gauss-seidel" => Ok(Algorithm::GaussSeidel),
            _ => Err(serr(
                file,
                el,
                format!("algorithm=\"{a}\": expected jacobi or gauss-seidel"),
            )),
        })
        .transpose()?;
    let iteration = el
        .attr("iteration")
        .map(|a| parse_iteration(a).map_err(|m| serr(file, el, m)))
        .transpose()?;
    let extrapolation = usize_attr(file, el, "extrapolation")?;
    if let Some(p) = extrapolation
        && p > 2
    {
        return Err(serr(
            file,
            el,
            format!("extrapolation=\"{p}\": expected 0, 1 or 2"),
        ));
    }
    let error_estimate = el
        .attr("errorEstimate")
        .map(|a| match a {
            "extrapolation" => Ok(ErrorEstimate::Extrapolation),
            "energy" => Ok(ErrorEstimate::Energy),
            "both" => Ok(ErrorEstimate::Both),
            _ => Err(serr(
                file,
                el,
                format!("errorEstimate=\"{a}\": expected extrapolation, energy or both"),
            )),
        })
        .transpose()?;
    let mut power_bonds = Vec::new();
    for c in &el.children {
        if c.name != "PowerBond" {
            return Err(serr(
                file,
                c,
                "unexpected element inside <Settings> (only <PowerBond force=\"comp.var\" velocity=\"comp.var\"/>)",
            ));
        }
        let f = c
            .attr("force")
            .ok_or_else(|| serr(file, c, "missing attribute 'force'"))?;
        let v = c
            .attr("velocity")
            .ok_or_else(|| serr(file, c, "missing attribute 'velocity'"))?;
        power_bonds.push((f.to_string(), v.to_string(), c.line));
    }
    let record = el.attr("record").map(|r| match r.trim() {
        "all-outputs" => Record::AllOutputs,
        "connected" => Record::Connected,
        list => Record::List(list.split_whitespace().map(str::to_string).collect()),
    });
    Ok(SceneSettings {
        algorithm,
        step: f64_attr(file, el, "step")?,
        extrapolation,
        iteration,
        iter_abs: f64_attr(file, el, "iterTolAbs")?,
        iter_rel: f64_attr(file, el, "iterTolRel")?,
        max_iterations: usize_attr(file, el, "maxIterations")?,
        relaxation: f64_attr(file, el, "relaxation")?,
        adaptive: bool_attr(file, el, "adaptive")?,
        err_abs: f64_attr(file, el, "errTolAbs")?,
        err_rel: f64_attr(file, el, "errTolRel")?,
        h_min: f64_attr(file, el, "minStep")?,
        h_max: f64_attr(file, el, "maxStep")?,
        retry_discard: bool_attr(file, el, "retryDiscard")?,
        consistent_start: bool_attr(file, el, "consistentStart")?,
        gs_order: el
            .attr("gsOrder")
            .map(|s| s.split(',').map(|x| x.trim().to_string()).collect()),
        record,
        record_every: usize_attr(file, el, "recordEvery")?,
        refresh_outputs: bool_attr(file, el, "refreshOutputs")?,
        threads: usize_attr(file, el, "threads")?,
        power_bonds,
        power_abs: f64_attr(file, el, "powerTolAbs")?,
        power_rel: f64_attr(file, el, "powerTolRel")?,
        error_estimate,
        divergence_limit: f64_attr(file, el, "divergenceLimit")?,
        error_signals: el
            .attr("errorSignals")
            .map(|l| l.split_whitespace().map(str::to_string).collect()),
    })
}

/// Parses an iteration method name.
pub fn parse_iteration(a: &str) -> std::result::Result<IterMethod, String> {
    match a {
        "none" => Ok(IterMethod::None),
        "fixed-point" => Ok(IterMethod::FixedPoint),
        "aitken" => Ok(IterMethod::Aitken),
        "iqn-ils" => Ok(IterMethod::IqnIls),
        _ => Err(format!(
            "iteration=\"{a}\": expected none, fixed-point, aitken or iqn-ils"
        )),
    }
}

fn parse_param_value(file: &Path, p: &Element) -> Result<ParamValue> {
    let t = p
        .children
        .first()
        .ok_or_else(|| serr(file, p, "expected a type element (<ssv:Real value=..>, <ssv:Integer>, <ssv:Boolean>, <ssv:String>)"))?;
    let v = t
        .attr("value")
        .ok_or_else(|| serr(file, t, "missing attribute 'value'"))?;
    Ok(match t.name.as_str() {
        "Real" => ParamValue::Real(
            v.trim()
                .parse()
                .map_err(|_| serr(file, t, format!("value=\"{v}\": expected a number")))?,
        ),
        "Integer" | "Enumeration" => ParamValue::Integer(
            v.trim()
                .parse()
                .map_err(|_| serr(file, t, format!("value=\"{v}\": expected an integer")))?,
        ),
        "Boolean" => ParamValue::Boolean(match v.trim() {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => {
                return Err(serr(
                    file,
                    t,
                    format!("value=\"{v}\": expected true or false"),
                ));
            }
        }),
        "String" => ParamValue::String(v.to_string()),
        other => {
            return Err(serr(
                file,
                t,
                format!("unsupported parameter type <{other}>"),
            ));
        }
    })
}

/// Reads the parameters of a `<ssv:ParameterSet>` element.
fn parse_parameter_set(file: &Path, set: &Element, prefix: &str) -> Result<Vec<ParamAssign>> {
    if set.name != "ParameterSet" {
        return Err(serr(file, set, "expected <ssv:ParameterSet>"));
    }
    let mut out = Vec::new();
    if let Some(ps) = set.child("Parameters") {
        for p in ps.children_named("Parameter") {
            let name = p
                .attr("name")
                .ok_or_else(|| serr(file, p, "missing attribute 'name'"))?;
            let Some(stripped) = name.strip_prefix(prefix) else {
                continue;
            };
            out.push(ParamAssign {
                name: stripped.to_string(),
                value: parse_param_value(file, p)?,
                file: file.to_path_buf(),
                line: p.line,
            });
        }
    }
    Ok(out)
}

fn parse_bindings(
    file: &Path,
    base: &Path,
    el: &Element,
    warnings: &mut Vec<String>,
) -> Result<Vec<ParamAssign>> {
    let mut out = Vec::new();
    let Some(pbs) = el.child("ParameterBindings") else {
        return Ok(out);
    };
    for b in pbs.children_named("ParameterBinding") {
        let prefix = b.attr("prefix").unwrap_or("");
        if b.child("ParameterMapping").is_some() {
            warnings.push(format!(
                "{}:{}: ParameterMapping is not supported and was ignored",
                file.display(),
                b.line
            ));
        }
        if let Some(src) = b.attr("source") {
            let path = base.join(src);
            if !path.is_file() {
                return Err(serr(
                    file,
                    b,
                    format!("parameter file '{}' not found", path.display()),
                ));
            }
            let doc = Document::read(&path)?;
            out.extend(parse_parameter_set(&path, &doc.root, prefix)?);
        } else if let Some(vals) = b.child("ParameterValues") {
            for set in &vals.children {
                out.extend(parse_parameter_set(file, set, prefix)?);
            }
        } else {
            return Err(serr(
                file,
                b,
                "expected attribute 'source' or a <ssd:ParameterValues> child",
            ));
        }
    }
    Ok(out)
}

fn parse_connectors(file: &Path, el: &Element) -> Result<Vec<ConnectorDecl>> {
    let mut out = Vec::new();
    if let Some(cs) = el.child("Connectors") {
        for c in cs.children_named("Connector") {
            let name = c
                .attr("name")
                .ok_or_else(|| serr(file, c, "missing attribute 'name'"))?
                .to_string();
            let kind = c
                .attr("kind")
                .ok_or_else(|| serr(file, c, "missing attribute 'kind'"))?
                .to_string();
            if ![
                "input",
                "output",
                "parameter",
                "calculatedParameter",
                "inout",
            ]
            .contains(&kind.as_str())
            {
                return Err(serr(
                    file,
                    c,
                    format!(
                        "kind=\"{kind}\": expected input, output, parameter, calculatedParameter or inout"
                    ),
                ));
            }
            let tel = c.children.iter().find(|t| {
                matches!(
                    t.name.as_str(),
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
                )
            });
            let mut size = None;
            if let Some(t) = tel {
                for d in t.children_named("Dimension") {
                    let s = usize_attr(file, d, "size")?
                        .ok_or_else(|| serr(file, d, "expected attribute 'size'"))?;
                    size = Some(size.unwrap_or(1) * s);
                }
            }
            out.push(ConnectorDecl {
                name,
                kind,
                ty: tel.map(|t| t.name.clone()),
                unit: tel.and_then(|t| t.attr("unit")).map(str::to_string),
                size,
                line: c.line,
            });
        }
    }
    Ok(out)
}

impl Scene {
    /// Loads a scene from an `.ssp` archive, a folder with `SystemStructure.ssd`, or an
    /// `.ssd` file. Parses everything that needs no FMU; see [`Scene::check`].
    pub fn load(path: &Path) -> Result<Self> {
        let (dir, ssd) = if path.is_dir() {
            (None, path.join("SystemStructure.ssd"))
        } else if path.extension().is_some_and(|e| e == "ssd") {
            (None, path.to_path_buf())
        } else {
            let d = archive::extract(path)?;
            let s = d.path().join("SystemStructure.ssd");
            (Some(d), s)
        };
        if !ssd.is_file() {
            return Err(Error::Usage(format!(
                "{}: no SystemStructure.ssd found",
                path.display()
            )));
        }
        let doc = Document::read(&ssd)?;
        let mut s = Self::from_document(&doc)?;
        s._dir = dir;
        Ok(s)
    }

    fn from_document(doc: &Document) -> Result<Self> {
        let file = doc.file.as_path();
        let base = file.parent().unwrap_or(Path::new("."));
        let root = &doc.root;
        if root.name != "SystemStructureDescription" {
            return Err(serr(
                file,
                root,
                "expected root element <ssd:SystemStructureDescription>",
            ));
        }
        let sys = root
            .child("System")
            .ok_or_else(|| serr(file, root, "missing <ssd:System>"))?;
        let mut warnings = Vec::new();
        let mut components = Vec::new();
        let mut names = HashSet::new();
        if let Some(els) = sys.child("Elements") {
            for c in &els.children {
                match c.name.as_str() {
                    "Component" => {}
                    "System" => {
                        return Err(serr(
                            file,
                            c,
                            "nested systems are not supported; flatten the scene",
                        ));
                    }
                    _ => continue,
                }
                let name = c
                    .attr("name")
                    .ok_or_else(|| serr(file, c, "missing attribute 'name'"))?
                    .to_string();
                if !names.insert(name.clone()) {
                    return Err(serr(file, c, format!("duplicate component name '{name}'")));
                }
                if let Some(t) = c.attr("type")
                    && t != "application/x-fmu-sharedlibrary"
                {
                    return Err(serr(
                        file,
                        c,
                        format!("type=\"{t}\": only application/x-fmu-sharedlibrary is supported"),
                    ));
                }
                let src = c
                    .attr("source")
                    .ok_or_else(|| serr(file, c, "missing attribute 'source'"))?;
                let source = base.join(src.strip_prefix("file:").unwrap_or(src));
                let connectors = parse_connectors(file, c)?;
                let params = parse_bindings(file, base, c, &mut warnings)?;
                components.push(ComponentDecl {
                    name,
                    source,
                    connectors,
                    params,
                    line: c.line,
                });
            }
        }
        // system-level bindings: names are "component.variable"
        for p in parse_bindings(file, base, sys, &mut warnings)? {
            let Some((comp, var)) = p.name.split_once('.') else {
                return Err(Error::Scene {
                    file: p.file.clone(),
                    line: p.line,
                    element: format!("Parameter name=\"{}\"", p.name),
                    message: "a system-level parameter must be named <component>.<variable>".into(),
                });
            };
            let c = components
                .iter_mut()
                .find(|c| c.name == comp)
                .ok_or_else(|| Error::Scene {
                    file: p.file.clone(),
                    line: p.line,
                    element: format!("Parameter name=\"{}\"", p.name),
                    message: format!("unknown component '{comp}'"),
                })?;
            c.params.push(ParamAssign {
                name: var.to_string(),
                ..p
            });
        }
        let mut connections = Vec::new();
        if let Some(cs) = sys.child("Connections") {
            for c in cs.children_named("Connection") {
                let get = |k: &str| {
                    c.attr(k).map(str::to_string).ok_or_else(|| serr(file, c, format!("missing attribute '{k}' (connections to system connectors are not supported)")))
                };
                let from = (get("startElement")?, get("startConnector")?);
                let to = (get("endElement")?, get("endConnector")?);
                let (mut factor, mut offset) = (1.0, 0.0);
                if let Some(lt) = c.child("LinearTransformation") {
                    factor = f64_attr(file, lt, "factor")?.unwrap_or(1.0);
                    offset = f64_attr(file, lt, "offset")?.unwrap_or(0.0);
                }
                if c.child("BooleanMappingTransformation").is_some()
                    || c.child("IntegerMappingTransformation").is_some()
                    || c.child("EnumerationMappingTransformation").is_some()
                {
                    return Err(serr(file, c, "only ssc:LinearTransformation is supported"));
                }
                connections.push(ConnectionDecl {
                    from,
                    to,
                    factor,
                    offset,
                    line: c.line,
                });
            }
        }
        let units = match root.child("Units") {
            Some(u) => parse_units(file, u)?,
            None => Vec::new(),
        };
        let (mut start, mut stop) = (None, None);
        if let Some(de) = root.child("DefaultExperiment") {
            start = f64_attr(file, de, "startTime")?;
            stop = f64_attr(file, de, "stopTime")?;
        }
        let mut settings = SceneSettings::default();
        for holder in [root, sys] {
            if let Some(anns) = holder.child("Annotations") {
                for a in anns.children_named("Annotation") {
                    if a.attr("type") == Some(ANNOTATION_TYPE) {
                        let s = a
                            .child("Settings")
                            .ok_or_else(|| serr(file, a, "expected a <Settings> child"))?;
                        settings = parse_settings(file, s)?;
                    }
                }
            }
        }
        Ok(Self {
            file: file.to_path_buf(),
            components,
            connections,
            units,
            start,
            stop,
            settings,
            warnings,
            _dir: None,
        })
    }

    fn conn_err(&self, c: &ConnectionDecl, msg: String) -> Error {
        Error::Scene {
            file: self.file.clone(),
            line: c.line,
            element: format!(
                "Connection {}.{} -> {}.{}",
                c.from.0, c.from.1, c.to.0, c.to.1
            ),
            message: msg,
        }
    }

    fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// Validates against the FMUs' model descriptions (no binary loaded). Returns the
    /// checked plan used by [`Scene::build`].
    pub fn check(&mut self) -> Result<Plan> {
        let mut fmus: Vec<Fmu> = Vec::new();
        let mut by_source: HashMap<PathBuf, usize> = HashMap::new();
        let mut comp_fmu = Vec::new();
        for c in &self.components {
            let k = match by_source.get(&c.source) {
                Some(&k) => k,
                None => {
                    if !c.source.exists() {
                        return Err(Error::Scene {
                            file: self.file.clone(),
                            line: c.line,
                            element: format!("Component name=\"{}\"", c.name),
                            message: format!("source '{}' not found", c.source.display()),
                        });
                    }
                    fmus.push(Fmu::load_description(&c.source)?);
                    by_source.insert(c.source.clone(), fmus.len() - 1);
                    fmus.len() - 1
                }
            };
            comp_fmu.push(k);
        }
        // structural parameters set by the scene size arrays
        let structural: Vec<HashMap<u32, usize>> = self
            .components
            .iter()
            .enumerate()
            .map(|(ci, c)| {
                let md = &fmus[comp_fmu[ci]].md;
                c.params
                    .iter()
                    .filter_map(|p| {
                        let v = md.variable(&p.name)?;
                        match (&p.value, v.causality) {
                            (ParamValue::Integer(n), Causality::StructuralParameter) if *n >= 0 => {
                                Some((v.vr, *n as usize))
                            }
                            _ => None,
                        }
                    })
                    .collect()
            })
            .collect();
        // parameters
        for (ci, c) in self.components.iter().enumerate() {
            let md = &fmus[comp_fmu[ci]].md;
            for p in &c.params {
                let v = md.variable(&p.name).ok_or_else(|| Error::Scene {
                    file: p.file.clone(),
                    line: p.line,
                    element: format!("Parameter name=\"{}\"", p.name),
                    message: format!(
                        "component '{}' ({}) has no variable '{}'",
                        c.name, md.model_name, p.name
                    ),
                })?;
                let ok = matches!(
                    (v.ty, &p.value),
                    (VarType::Real, ParamValue::Real(_) | ParamValue::Integer(_))
                        | (VarType::Integer | VarType::UInt64, ParamValue::Integer(_))
                        | (VarType::Boolean, ParamValue::Boolean(_))
                        | (VarType::String, ParamValue::String(_))
                );
                if !ok {
                    return Err(Error::Scene {
                        file: p.file.clone(),
                        line: p.line,
                        element: format!("Parameter name=\"{}\"", p.name),
                        message: format!(
                            "type mismatch: variable '{}' is {:?}, the value is {:?}",
                            p.name, v.ty, p.value
                        ),
                    });
                }
                if !crate::fmu::is_settable(v) {
                    return Err(Error::Scene {
                        file: p.file.clone(),
                        line: p.line,
                        element: format!("Parameter name=\"{}\"", p.name),
                        message: format!(
                            "variable '{}' has causality {:?}, variability {:?} and cannot be set",
                            p.name, v.causality, v.variability
                        ),
                    });
                }
            }
            // declared connectors must exist and agree
            for d in &c.connectors {
                let fmu = &fmus[comp_fmu[ci]];
                let derr = |m: String| Error::Scene {
                    file: self.file.clone(),
                    line: d.line,
                    element: format!("Connector name=\"{}\"", d.name),
                    message: m,
                };
                let Some((_, len, v)) = fmu.resolve_with(&d.name, &structural[ci]) else {
                    return Err(derr(format!(
                        "component '{}': the FMU has no variable '{}'",
                        c.name, d.name
                    )));
                };
                if let Some(t) = &d.ty {
                    let want = match v.ty {
                        VarType::Real => "Real",
                        VarType::Integer | VarType::UInt64 => "Integer",
                        VarType::Boolean => "Boolean",
                        VarType::String => "String",
                        VarType::Other => "",
                    };
                    if t != want && !(t == "Enumeration" && want == "Integer") {
                        return Err(derr(format!(
                            "type mismatch: connector is {t}, FMU variable '{}' is {want}",
                            v.name
                        )));
                    }
                }
                if let Some(n) = d.size
                    && n != len
                {
                    return Err(derr(format!(
                        "dimension mismatch: connector has {n} elements, FMU variable has {len}"
                    )));
                }
            }
        }
        // connections
        let mut plan_conns = Vec::new();
        let mut sources: HashMap<(usize, String), usize> = HashMap::new();
        for (k, c) in self.connections.iter().enumerate() {
            let mut ends = Vec::new();
            for (end, want_out) in [(&c.from, true), (&c.to, false)] {
                let ci = self
                    .component_index(&end.0)
                    .ok_or_else(|| self.conn_err(c, format!("unknown component '{}'", end.0)))?;
                let comp = &self.components[ci];
                if !comp.connectors.is_empty() && !comp.connectors.iter().any(|d| d.name == end.1) {
                    return Err(self.conn_err(
                        c,
                        format!(
                            "component '{}' has no connector '{}' (declared: {})",
                            end.0,
                            end.1,
                            comp.connectors
                                .iter()
                                .map(|d| d.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
                let fmu = &fmus[comp_fmu[ci]];
                let (refs, len, v) = fmu.resolve(&end.1).ok_or_else(|| {
                    self.conn_err(
                        c,
                        format!("component '{}' has no connector '{}'", end.0, end.1),
                    )
                })?;
                if v.ty != VarType::Real {
                    return Err(self.conn_err(
                        c,
                        format!(
                            "type mismatch: '{}.{}' is {:?}; only Real connections are supported",
                            end.0, end.1, v.ty
                        ),
                    ));
                }
                let is_out = matches!(v.causality, Causality::Output);
                let is_in = matches!(v.causality, Causality::Input);
                if want_out && !is_out {
                    let what = if is_in { "an input" } else { "not an output" };
                    return Err(self.conn_err(c, format!("start connector '{}.{}' is {what}; a connection must start at an output", end.0, end.1)));
                }
                if !want_out && !is_in {
                    let what = if is_out {
                        "an output (output connected to an output)"
                    } else {
                        "not an input"
                    };
                    return Err(self.conn_err(
                        c,
                        format!(
                            "end connector '{}.{}' is {what}; a connection must end at an input",
                            end.0, end.1
                        ),
                    ));
                }
                let decl_unit = comp
                    .connectors
                    .iter()
                    .find(|d| d.name == end.1)
                    .and_then(|d| d.unit.clone());
                let unit = decl_unit.or_else(|| v.unit.clone());
                let udef = unit.as_ref().and_then(|u| {
                    self.units
                        .iter()
                        .find(|d| &d.name == u)
                        .or_else(|| fmu.md.unit_def(u))
                        .cloned()
                });
                ends.push((ci, refs, len, unit, udef));
            }
            let (fi, frefs, flen, funit, fdef) = ends.remove(0);
            let (ti, trefs, tlen, tunit, tdef) = ends.remove(0);
            if flen != tlen {
                return Err(self.conn_err(c, format!("dimension mismatch: {flen} values from '{}.{}', {tlen} expected by '{}.{}'", c.from.0, c.from.1, c.to.0, c.to.1)));
            }
            if let Some(&prev) = sources.get(&(ti, c.to.1.clone())) {
                return Err(self.conn_err(
                    c,
                    format!(
                        "input '{}.{}' has two sources (also connected on line {})",
                        c.to.0, c.to.1, self.connections[prev].line
                    ),
                ));
            }
            sources.insert((ti, c.to.1.clone()), k);
            // linear transformation, then unit conversion
            let (mut factor, mut offset) = (c.factor, c.offset);
            if let (Some(fu), Some(tu)) = (&funit, &tunit)
                && fu != tu
            {
                match (fdef, tdef) {
                    (Some(a), Some(b)) if a.exponents == b.exponents => {
                        // SI = a.f * v + a.o ; v_to = (SI - b.o) / b.f
                        let s = a.factor / b.factor;
                        let o = (a.offset - b.offset) / b.factor;
                        offset = s * offset + o;
                        factor *= s;
                    }
                    (Some(_), Some(_)) => {
                        return Err(self.conn_err(c, format!("unit mismatch: '{fu}' cannot be converted to '{tu}' (different base units)")));
                    }
                    _ => {
                        return Err(self.conn_err(c, format!("unit mismatch: '{fu}' vs '{tu}' and no <Unit> definition to convert between them")));
                    }
                }
            }
            plan_conns.push(PlanConnection {
                from: fi,
                from_name: c.from.1.clone(),
                from_refs: frefs,
                len: flen,
                from_unit: funit.unwrap_or_default(),
                to: ti,
                to_refs: trefs,
                factor,
                offset,
            });
        }
        // unconnected inputs
        for (ci, c) in self.components.iter().enumerate() {
            let md = &fmus[comp_fmu[ci]].md;
            let mut seen = HashSet::new();
            for v in md
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input)
            {
                let base = v.name.split('[').next().unwrap_or(&v.name).to_string();
                if !seen.insert(base.clone()) {
                    continue;
                }
                // an input the scene gives a value to is deliberately unconnected
                let bound = c.params.iter().any(|p| p.name == base);
                if !bound
                    && !sources.contains_key(&(ci, base.clone()))
                    && !sources.contains_key(&(ci, v.name.clone()))
                {
                    self.warnings.push(format!(
                        "input '{}.{}' is not connected (keeps its start value)",
                        c.name, base
                    ));
                }
            }
        }
        let gs_order = match &self.settings.gs_order {
            Some(names) => Some(
                names
                    .iter()
                    .map(|n| {
                        self.component_index(n).ok_or_else(|| {
                            Error::Usage(format!(
                                "{}: gsOrder names unknown component '{n}'",
                                self.file.display()
                            ))
                        })
                    })
                    .collect::<Result<Vec<_>>>()?,
            ),
            None => None,
        };
        Ok(Plan {
            fmus,
            comp_fmu,
            connections: plan_conns,
            gs_order,
            structural,
        })
    }

    /// Replaces (or adds) component parameters from `--set comp.var=value` pairs.
    fn apply_param_overrides(
        &mut self,
        loaded: &[Fmu],
        comp_fmu: &[usize],
        params: &[(String, String)],
    ) -> Result<()> {
        for (key, text) in params {
            let usage = |m: String| Error::Usage(format!("--set {key}={text}: {m}"));
            let (comp, var) = key
                .split_once('.')
                .ok_or_else(|| usage("expected component.variable=value".into()))?;
            let ci = self
                .component_index(comp)
                .ok_or_else(|| usage(format!("no component '{comp}' in the scene")))?;
            let md = &loaded[comp_fmu[ci]].md;
            let v = md
                .variable(var)
                .ok_or_else(|| usage(format!("'{comp}' has no variable '{var}'")))?;
            if !crate::fmu::is_settable(v) {
                return Err(usage(format!(
                    "'{var}' has causality {:?} and cannot be set",
                    v.causality
                )));
            }
            let value = param_from_text(v.ty, text).map_err(usage)?;
            let assign = ParamAssign {
                name: var.to_string(),
                value,
                file: PathBuf::from("<command line --set>"),
                line: 0,
            };
            let c = &mut self.components[ci];
            c.params.retain(|p| p.name != var);
            c.params.push(assign);
        }
        Ok(())
    }

    /// Checks, loads the referenced FMUs' binaries, instantiates every component, sets
    /// parameters and returns the [`System`] plus merged settings.
    pub fn build(&mut self, overrides: &Overrides) -> Result<(System, Settings)> {
        let plan = self.check()?;
        let Plan {
            fmus,
            comp_fmu,
            connections,
            gs_order,
            structural,
        } = plan;
        // binaries: only FMUs that components reference (all in plan)
        let mut loaded = Vec::with_capacity(fmus.len());
        for f in fmus {
            loaded.push(Fmu::load(&f.path)?);
        }
        self.apply_param_overrides(&loaded, &comp_fmu, &overrides.params)?;
        let mut units: Vec<Box<dyn Unit>> = Vec::new();
        for (ci, c) in self.components.iter().enumerate() {
            let fmu = &loaded[comp_fmu[ci]];
            let mut u = fmu.unit(&c.name, overrides.fmu_log)?;
            let set_one = |u: &mut crate::unit::FmuUnit, p: &ParamAssign| -> Result<()> {
                let v = fmu
                    .md
                    .variable(&p.name)
                    .ok_or_else(|| Error::Usage(format!("no variable {}", p.name)))?;
                set_parameter(&mut u.inst, v, &p.value).map_err(|e| Error::Scene {
                    file: p.file.clone(),
                    line: p.line,
                    element: format!("Parameter name=\"{}\"", p.name),
                    message: e.to_string(),
                })
            };
            let is_structural = |p: &ParamAssign| {
                fmu.md
                    .variable(&p.name)
                    .is_some_and(|v| v.causality == Causality::StructuralParameter)
            };
            // FMI 3 structural parameters are set in Configuration Mode, before the others
            if c.params.iter().any(is_structural) {
                u.inst.enter_configuration_mode()?;
                for p in c.params.iter().filter(|p| is_structural(p)) {
                    set_one(&mut u, p)?;
                }
                u.inst.exit_configuration_mode()?;
            }
            for p in c.params.iter().filter(|p| !is_structural(p)) {
                set_one(&mut u, p)?;
            }
            units.push(Box::new(u));
        }
        // signals: connected outputs + recorded outputs
        let mut signals: Vec<Signal> = Vec::new();
        let mut sig_index: HashMap<(usize, String), usize> = HashMap::new();
        let mut add_signal = |ci: usize,
                              name: &str,
                              refs: Vec<u32>,
                              len: usize,
                              unit: String,
                              integer: bool,
                              signals: &mut Vec<Signal>|
         -> usize {
            *sig_index.entry((ci, name.to_string())).or_insert_with(|| {
                signals.push(Signal {
                    name: format!("{}.{}", self.components[ci].name, name),
                    unit: ci,
                    refs,
                    len,
                    unit_name: unit,
                    integer,
                });
                signals.len() - 1
            })
        };
        let mut conns = Vec::new();
        for pc in &connections {
            let s = add_signal(
                pc.from,
                &pc.from_name,
                pc.from_refs.clone(),
                pc.len,
                pc.from_unit.clone(),
                false,
                &mut signals,
            );
            conns.push(Connection {
                signal: s,
                unit: pc.to,
                refs: pc.to_refs.clone(),
                factor: pc.factor,
                offset: pc.offset,
            });
        }
        let record = overrides
            .record
            .clone()
            .or_else(|| self.settings.record.clone())
            .unwrap_or(Record::AllOutputs);
        match &record {
            Record::Connected => {}
            Record::AllOutputs => {
                for (ci, _) in self.components.iter().enumerate() {
                    let fmu = &loaded[comp_fmu[ci]];
                    let mut seen = HashSet::new();
                    for v in fmu.md.variables.iter().filter(|v| {
                        v.causality == Causality::Output
                            && matches!(v.ty, VarType::Real | VarType::Integer)
                    }) {
                        let base = v.name.split('[').next().unwrap_or(&v.name).to_string();
                        if !seen.insert(base.clone()) {
                            continue;
                        }
                        if let Some((refs, len, _)) = fmu.resolve_with(&base, &structural[ci]) {
                            add_signal(
                                ci,
                                &base,
                                refs,
                                len,
                                v.unit.clone().unwrap_or_default(),
                                v.ty == VarType::Integer,
                                &mut signals,
                            );
                        }
                    }
                }
            }
            Record::List(names) => {
                for n in names {
                    let (comp, var) = n.split_once('.').ok_or_else(|| {
                        Error::Usage(format!("record: '{n}' is not <component>.<variable>"))
                    })?;
                    let ci = self.component_index(comp).ok_or_else(|| {
                        Error::Usage(format!("record: unknown component '{comp}'"))
                    })?;
                    let fmu = &loaded[comp_fmu[ci]];
                    let (refs, len, v) =
                        fmu.resolve_with(var, &structural[ci]).ok_or_else(|| {
                            Error::Usage(format!(
                                "record: component '{comp}' has no variable '{var}'"
                            ))
                        })?;
                    if !matches!(v.ty, VarType::Real | VarType::Integer) {
                        return Err(Error::Usage(format!(
                            "record: '{n}' is not a Real or Integer variable"
                        )));
                    }
                    add_signal(
                        ci,
                        var,
                        refs,
                        len,
                        v.unit.clone().unwrap_or_default(),
                        v.ty == VarType::Integer,
                        &mut signals,
                    );
                }
            }
        }
        let mut bonds = Vec::new();
        for (f, v, line) in &self.settings.power_bonds {
            let find = |n: &str| {
                let i = signals.iter().position(|s| s.name == n);
                i.filter(|&i| conns.iter().any(|c: &Connection| c.signal == i))
                    .ok_or_else(|| Error::Scene {
                        file: self.file.clone(),
                        line: *line,
                        element: "PowerBond".into(),
                        message: format!("'{n}' is not a connected output"),
                    })
            };
            bonds.push((find(f)?, find(v)?));
        }
        let mut settings = self.merged_settings(overrides, gs_order, &loaded, &comp_fmu)?;
        if !bonds.is_empty() {
            settings.error_estimate = self.settings.error_estimate.unwrap_or(ErrorEstimate::Both);
        }
        settings.power_bonds = bonds;
        if let Some(names) = &self.settings.error_signals {
            let mut idx = Vec::new();
            for n in names {
                let i = signals
                    .iter()
                    .position(|s| &s.name == n)
                    .filter(|&i| conns.iter().any(|c: &Connection| c.signal == i))
                    .ok_or_else(|| {
                        Error::Usage(format!(
                            "errorSignals: '{n}' is not a connected output of the scene"
                        ))
                    })?;
                idx.push(i);
            }
            settings.error_signals = Some(idx);
        }
        Ok((
            System {
                units,
                signals,
                connections: conns,
            },
            settings,
        ))
    }

    fn merged_settings(
        &self,
        o: &Overrides,
        gs_order: Option<Vec<usize>>,
        fmus: &[Fmu],
        comp_fmu: &[usize],
    ) -> Result<Settings> {
        let d = Settings::default();
        let s = &self.settings;
        let de_step = comp_fmu
            .iter()
            .filter_map(|&k| fmus[k].md.default_experiment.step_size)
            .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))));
        let stop = o.stop.or(self.stop).unwrap_or(d.stop);
        Ok(Settings {
            start: self.start.unwrap_or(d.start),
            stop,
            step: o.step.or(s.step).or(de_step).unwrap_or(d.step),
            algorithm: o.algorithm.or(s.algorithm).unwrap_or(d.algorithm),
            extrapolation: o
                .extrapolation
                .or(s.extrapolation)
                .unwrap_or(d.extrapolation),
            iteration: o.iteration.or(s.iteration).unwrap_or(d.iteration),
            iter_abs: s.iter_abs.unwrap_or(d.iter_abs),
            iter_rel: s.iter_rel.unwrap_or(d.iter_rel),
            max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
            relaxation: s.relaxation.unwrap_or(d.relaxation),
            adaptive: o.adaptive.or(s.adaptive).unwrap_or(d.adaptive),
            err_abs: s.err_abs.unwrap_or(d.err_abs),
            err_rel: s.err_rel.unwrap_or(d.err_rel),
            h_min: s.h_min.unwrap_or(d.h_min),
            h_max: s.h_max.unwrap_or(d.h_max),
            fmu_tolerance: None,
            retry_discard: s.retry_discard.unwrap_or(d.retry_discard),
            consistent_start: s.consistent_start.unwrap_or(d.consistent_start),
            gs_order,
            record_every: s.record_every.unwrap_or(d.record_every),
            refresh_outputs: s.refresh_outputs.unwrap_or(d.refresh_outputs),
            threads: o.threads.or(s.threads).unwrap_or(d.threads).max(1),
            power_bonds: Vec::new(),
            power_abs: s.power_abs.unwrap_or(d.power_abs),
            power_rel: s.power_rel.unwrap_or(d.power_rel),
            error_estimate: s.error_estimate.unwrap_or(d.error_estimate),
            divergence_limit: s.divergence_limit.unwrap_or(d.divergence_limit),
            error_signals: None,
        })
    }
}

/// CLI overrides of scene settings.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--stop-time`.
    pub stop: Option<f64>,
    /// `--step`.
    pub step: Option<f64>,
    /// `--algorithm`.
    pub algorithm: Option<Algorithm>,
    /// `--extrapolation`.
    pub extrapolation: Option<usize>,
    /// `--iteration`.
    pub iteration: Option<IterMethod>,
    /// `--adaptive`.
    pub adaptive: Option<bool>,
    /// `--record`.
    pub record: Option<Record>,
    /// Echo FMU log messages.
    pub fmu_log: bool,
    /// `--threads`.
    pub threads: Option<usize>,
    /// `--set comp.var=value`: parameter (or input start) values that replace the
    /// scene's, applied after its bindings; the text is parsed as the variable's type.
    pub params: Vec<(String, String)>,
}

/// Parses `text` as a value for a variable of type `ty` (`--set`).
fn param_from_text(ty: VarType, text: &str) -> std::result::Result<ParamValue, String> {
    let t = text.trim();
    match ty {
        VarType::Real => t
            .parse::<f64>()
            .map(ParamValue::Real)
            .map_err(|_| format!("'{t}' is not a number")),
        VarType::Integer | VarType::UInt64 => t
            .parse::<i64>()
            .map(ParamValue::Integer)
            .map_err(|_| format!("'{t}' is not an integer")),
        VarType::Boolean => match t {
            "true" | "1" => Ok(ParamValue::Boolean(true)),
            "false" | "0" => Ok(ParamValue::Boolean(false)),
            _ => Err(format!("'{t}' is not true or false")),
        },
        VarType::String => Ok(ParamValue::String(text.to_string())),
        VarType::Other => Err("the variable's type cannot be set".into()),
    }
}

/// A connection resolved against the FMUs.
#[derive(Debug, Clone)]
pub struct PlanConnection {
    /// Source component index.
    pub from: usize,
    /// Source connector name.
    pub from_name: String,
    /// Source references.
    pub from_refs: Vec<u32>,
    /// Element count.
    pub len: usize,
    /// Source unit.
    pub from_unit: String,
    /// Destination component.
    pub to: usize,
    /// Destination references.
    pub to_refs: Vec<u32>,
    /// Combined factor (transformation and units).
    pub factor: f64,
    /// Combined offset.
    pub offset: f64,
}

/// The result of [`Scene::check`].
#[derive(Debug)]
pub struct Plan {
    /// Distinct FMUs (descriptions only).
    pub fmus: Vec<Fmu>,
    /// FMU index of each component.
    pub comp_fmu: Vec<usize>,
    /// Resolved connections.
    pub connections: Vec<PlanConnection>,
    /// Gauss-Seidel order, if declared.
    pub gs_order: Option<Vec<usize>>,
    /// Structural parameters each component sets (value reference → value).
    pub structural: Vec<HashMap<u32, usize>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(xml: &str) -> Result<SceneSettings> {
        let doc = Document::parse(Path::new("s.ssd"), xml)?;
        parse_settings(Path::new("s.ssd"), &doc.root)
    }

    #[test]
    fn settings_annotation_parses_and_rejects() {
        let s = settings(
            r#"<Settings algorithm="gauss-seidel" step="2e-3" extrapolation="2" iteration="iqn-ils" adaptive="true"
                 errorEstimate="both" powerTolAbs="0.5" gsOrder="a, b" record="a.x b.y" threads="2">
                 <PowerBond force="b.F" velocity="a.v"/></Settings>"#,
        )
        .unwrap();
        assert_eq!(s.algorithm, Some(Algorithm::GaussSeidel));
        assert_eq!(s.step, Some(2e-3));
        assert_eq!(s.extrapolation, Some(2));
        assert_eq!(s.iteration, Some(IterMethod::IqnIls));
        assert_eq!(s.error_estimate, Some(ErrorEstimate::Both));
        assert_eq!(s.gs_order, Some(vec!["a".to_string(), "b".to_string()]));
        assert_eq!(
            s.record,
            Some(Record::List(vec!["a.x".into(), "b.y".into()]))
        );
        assert_eq!(
            s.power_bonds,
            vec![("b.F".to_string(), "a.v".to_string(), 3)]
        );
        for (bad, want) in [
            (r#"<Settings stepp="1"/>"#, "unknown setting 'stepp'"),
            (r#"<Settings extrapolation="3"/>"#, "expected 0, 1 or 2"),
            (
                r#"<Settings algorithm="newton"/>"#,
                "expected jacobi or gauss-seidel",
            ),
            (r#"<Settings step="fast"/>"#, "expected a number"),
            (r#"<Settings><Bond/></Settings>"#, "unexpected element"),
        ] {
            let e = settings(bad).unwrap_err().to_string();
            assert!(e.contains("s.ssd:1") && e.contains(want), "{e}");
        }
    }
}
