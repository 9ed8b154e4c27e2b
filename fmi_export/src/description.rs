//! `modelDescription.xml` for FMI 3.0 and FMI 2.0, and the documentation table,
//! all generated from the one variable table.

use std::fmt::Write;

use crate::instance::LOG_CATEGORIES;
use crate::model::ModelInfo;
use crate::values::fmi2_element_vr;
use crate::variables::{Causality, Dim, Start, VarType, Variable};

/// Escapes text for an XML attribute value.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Formats an `f64` so that it parses back to the same value (XML `xs:double`).
pub fn fmt_f64(x: f64) -> String {
    if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of a unit symbol such as
/// `N.s/m`, `m/s2`, `kg.m2`, `Pa.s`; `None` if a factor is unknown.
pub fn base_units(unit: &str) -> Option<[i32; 8]> {
    fn symbol(s: &str) -> Option<[i32; 8]> {
        // [kg, m, s, A, K, mol, cd, rad]
        Some(match s {
            "1" | "" => [0; 8],
            "kg" => [1, 0, 0, 0, 0, 0, 0, 0],
            "m" => [0, 1, 0, 0, 0, 0, 0, 0],
            "s" => [0, 0, 1, 0, 0, 0, 0, 0],
            "A" => [0, 0, 0, 1, 0, 0, 0, 0],
            "K" => [0, 0, 0, 0, 1, 0, 0, 0],
            "mol" => [0, 0, 0, 0, 0, 1, 0, 0],
            "cd" => [0, 0, 0, 0, 0, 0, 1, 0],
            "rad" => [0, 0, 0, 0, 0, 0, 0, 1],
            "Hz" => [0, 0, -1, 0, 0, 0, 0, 0],
            "N" => [1, 1, -2, 0, 0, 0, 0, 0],
            "Pa" => [1, -1, -2, 0, 0, 0, 0, 0],
            "J" => [1, 2, -2, 0, 0, 0, 0, 0],
            "W" => [1, 2, -3, 0, 0, 0, 0, 0],
            _ => return None,
        })
    }
    let mut total = [0i32; 8];
    let (num, den) = match unit.split_once('/') {
        Some((n, d)) => (n, Some(d)),
        None => (unit, None),
    };
    for (part, sign) in [(num, 1), (den.unwrap_or(""), -1)] {
        for factor in part.split('.').filter(|f| !f.is_empty()) {
            let split = factor
                .find(|c: char| c.is_ascii_digit() || c == '-')
                .unwrap_or(factor.len());
            let (sym, power) = factor.split_at(split);
            let power: i32 = if power.is_empty() {
                1
            } else {
                power.parse().ok()?
            };
            let exps = symbol(sym)?;
            for (t, e) in total.iter_mut().zip(exps) {
                *t += sign * power * e;
            }
        }
    }
    Some(total)
}

fn unit_definitions(vars: &[Variable]) -> String {
    let mut units: Vec<&str> = vars.iter().filter_map(|v| v.unit).collect();
    units.sort_unstable();
    units.dedup();
    if units.is_empty() {
        return String::new();
    }
    let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    let mut s = String::from("  <UnitDefinitions>\n");
    for u in units {
        let _ = write!(s, "    <Unit name=\"{}\">", xml_escape(u));
        if let Some(exps) = base_units(u) {
            s.push_str("<BaseUnit");
            for (n, e) in names.iter().zip(exps) {
                if e != 0 {
                    let _ = write!(s, " {n}=\"{e}\"");
                }
            }
            s.push_str("/>");
        }
        s.push_str("</Unit>\n");
    }
    s.push_str("  </UnitDefinitions>\n");
    s
}

fn start_attr(v: &Variable) -> String {
    if !v.writes_start() {
        return String::new();
    }
    let one = match v.start {
        Start::Float(x) => fmt_f64(x),
        Start::Int(i) => i.to_string(),
        Start::Bool(b) => b.to_string(),
        Start::Str(s) => xml_escape(s),
    };
    format!(" start=\"{one}\"")
}

fn common_attrs(v: &Variable) -> String {
    let mut s = String::new();
    if let Some(u) = v.unit {
        let _ = write!(s, " unit=\"{}\"", xml_escape(u));
    }
    // Integer types need integer bounds in the XML schema.
    let bound = |x: f64| match v.ty {
        VarType::Float64 => fmt_f64(x),
        _ => format!("{}", x.round() as i64),
    };
    if let Some(m) = v.min {
        let _ = write!(s, " min=\"{}\"", bound(m));
    }
    if let Some(m) = v.max {
        let _ = write!(s, " max=\"{}\"", bound(m));
    }
    s
}

/// Length of an array at its default configuration (structural parameters at start).
pub fn default_len(vars: &[Variable], v: &Variable) -> usize {
    v.dim.len_with(|svr| {
        vars.iter()
            .find(|w| w.vr == svr)
            .map(|w| match w.start {
                Start::Int(n) => n.max(0) as usize,
                _ => 0,
            })
            .unwrap_or(0)
    })
}

/// The elements both versions share, in schema order after the interface element:
/// unit definitions, log categories, default experiment.
fn units_logs_experiment(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut s = unit_definitions(vars);
    s.push_str("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(
            s,
            "    <Category name=\"{n}\" description=\"{}\"/>",
            xml_escape(d)
        );
    }
    s.push_str("  </LogCategories>\n");
    let (t0, t1, h) = info.default_experiment;
    let _ = writeln!(
        s,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        fmt_f64(t0),
        fmt_f64(t1),
        fmt_f64(h)
    );
    s
}

/// FMI 3.0 `modelDescription.xml`.
pub fn fmi3_model_description(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" instantiationToken=\"{}\" description=\"{}\" version=\"{}\" generationTool=\"tirepave fmi_export {}\" variableNamingConvention=\"structured\">",
        xml_escape(info.model_name),
        xml_escape(info.instantiation_token),
        xml_escape(info.description),
        xml_escape(info.version),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" canHandleVariableCommunicationStepSize=\"true\" hasEventMode=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\"/>",
        xml_escape(info.model_identifier)
    );
    s.push_str(&units_logs_experiment(info, vars));
    s.push_str("  <ModelVariables>\n");
    for v in vars {
        let ty = v.ty.fmi3_name();
        let mut attrs = format!(
            "name=\"{}\" valueReference=\"{}\" causality=\"{}\" variability=\"{}\"",
            xml_escape(v.name),
            v.vr,
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(i) = v.initial() {
            let _ = write!(attrs, " initial=\"{i}\"");
        }
        let _ = write!(attrs, " description=\"{}\"", xml_escape(v.description));
        attrs.push_str(&common_attrs(v));
        let string_start = match v.start {
            Start::Str(x) if v.writes_start() => Some(xml_escape(x)),
            _ => None,
        };
        if string_start.is_some() {
            // FMI 3 writes a String's start as a child element.
        } else if v.writes_start() && v.is_array() {
            // FMI 3 arrays need one start value per element.
            let one = start_attr(v);
            let one = one
                .trim_start_matches(" start=\"")
                .trim_end_matches('"')
                .to_string();
            let n = default_len(vars, v);
            let list = vec![one; n].join(" ");
            let _ = write!(attrs, " start=\"{list}\"");
        } else {
            attrs.push_str(&start_attr(v));
        }
        match v.dim {
            Dim::Scalar if string_start.is_some() => {
                let start = string_start.unwrap_or_default();
                let _ = writeln!(
                    s,
                    "    <{ty} {attrs}>\n      <Start value=\"{start}\"/>\n    </{ty}>"
                );
            }
            Dim::Scalar => {
                let _ = writeln!(s, "    <{ty} {attrs}/>");
            }
            Dim::Fixed(n) => {
                let _ = writeln!(
                    s,
                    "    <{ty} {attrs}>\n      <Dimension start=\"{n}\"/>\n    </{ty}>"
                );
            }
            Dim::Param(_) | Dim::Grid(..) => {
                let _ = writeln!(s, "    <{ty} {attrs}>");
                for svr in v.dim.structural_refs() {
                    let _ = writeln!(s, "      <Dimension valueReference=\"{svr}\"/>");
                }
                let _ = writeln!(s, "    </{ty}>");
            }
        }
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(s, "    <Output valueReference=\"{}\"/>", v.vr);
    }
    for v in vars.iter().filter(|v| {
        matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) && v.initial() == Some("calculated")
    }) {
        let _ = writeln!(s, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

/// One FMI 2 scalar: (name, value reference, element index or None).
fn fmi2_scalars<'a>(
    vars: &'a [Variable],
) -> impl Iterator<Item = (&'a Variable, String, u32)> + 'a {
    vars.iter().flat_map(move |v| {
        let n = default_len(vars, v);
        let items: Vec<(&Variable, String, u32)> = if v.is_array() {
            (0..n)
                .map(|k| {
                    (
                        v,
                        format!("{}[{}]", v.name, k + 1),
                        fmi2_element_vr(v.vr, k),
                    )
                })
                .collect()
        } else {
            vec![(v, v.name.to_string(), v.vr)]
        };
        items
    })
}

/// FMI 2.0 `modelDescription.xml` (arrays flattened to `name[k]` scalars, k = 1..n;
/// structural parameters become constants because FMI 2 sizes are fixed).
pub fn fmi2_model_description(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" version=\"{}\" generationTool=\"tirepave fmi_export {}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        xml_escape(info.model_name),
        xml_escape(info.instantiation_token),
        xml_escape(info.description),
        xml_escape(info.version),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" canHandleVariableCommunicationStepSize=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\"/>",
        xml_escape(info.model_identifier)
    );
    s.push_str(&units_logs_experiment(info, vars));
    s.push_str("  <ModelVariables>\n");
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for (index, (v, name, vr)) in fmi2_scalars(vars).enumerate() {
        let index = index + 1;
        let (causality, variability, initial) = if v.causality == Causality::StructuralParameter {
            ("local", "constant", Some("exact"))
        } else {
            (v.causality.as_str(), v.variability.as_str(), v.initial())
        };
        let mut attrs = format!(
            "name=\"{}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"{variability}\"",
            xml_escape(&name)
        );
        // FMI 2 forbids `initial` on inputs and the independent variable; `exact` is the
        // default for parameters, so it is written only where it is not implied.
        if let Some(i) = initial
            && !matches!(v.causality, Causality::Parameter)
        {
            let _ = write!(attrs, " initial=\"{i}\"");
        }
        let _ = write!(attrs, " description=\"{}\"", xml_escape(v.description));
        let type_attrs = format!(
            "{}{}",
            common_attrs(v),
            if v.causality == Causality::StructuralParameter {
                match v.start {
                    Start::Int(n) => format!(" start=\"{n}\""),
                    _ => String::new(),
                }
            } else {
                start_attr(v)
            }
        );
        let _ = writeln!(
            s,
            "    <ScalarVariable {attrs}>\n      <{} {}/>\n    </ScalarVariable>",
            v.ty.fmi2_name(),
            type_attrs.trim_start()
        );
        if v.causality == Causality::Output {
            outputs.push(index);
        }
        if matches!(
            v.causality,
            Causality::Output | Causality::CalculatedParameter
        ) && initial == Some("calculated")
        {
            initial_unknowns.push(index);
        }
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    if !outputs.is_empty() {
        s.push_str("    <Outputs>\n");
        for i in &outputs {
            let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
        }
        s.push_str("    </Outputs>\n");
    }
    if !initial_unknowns.is_empty() {
        s.push_str("    <InitialUnknowns>\n");
        for i in &initial_unknowns {
            let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
        }
        s.push_str("    </InitialUnknowns>\n");
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

/// The variable table as Markdown (README sections and `documentation/`).
pub fn markdown_table(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut s = format!("# {}\n\n{}\n\n", info.model_name, info.description);
    s.push_str(
        "| name | causality | variability | type | start | unit | range | size | description |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for v in vars {
        let start = match v.start {
            Start::Float(x) => fmt_f64(x),
            Start::Int(i) => i.to_string(),
            Start::Bool(b) => b.to_string(),
            Start::Str(s) => format!("\"{s}\""),
        };
        let range = match (v.min, v.max) {
            (None, None) => String::new(),
            (a, b) => format!(
                "[{}, {}]",
                a.map_or("-inf".into(), fmt_f64),
                b.map_or("inf".into(), fmt_f64)
            ),
        };
        let size = match v.dim {
            Dim::Scalar => String::new(),
            Dim::Fixed(n) => n.to_string(),
            Dim::Param(_) | Dim::Grid(..) => {
                let names: Vec<String> = v
                    .dim
                    .structural_refs()
                    .iter()
                    .filter_map(|svr| vars.iter().find(|w| w.vr == *svr))
                    .map(|w| format!("`{}`", w.name))
                    .collect();
                format!("{} ({})", names.join(" × "), default_len(vars, v))
            }
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} |",
            v.name,
            v.causality.as_str(),
            v.variability.as_str(),
            v.ty.fmi3_name(),
            if v.writes_start() {
                start
            } else {
                String::new()
            },
            v.unit.unwrap_or(""),
            range,
            size,
            v.description.replace('|', "\\|")
        );
    }
    s
}

/// The variable table as a standalone HTML page (`documentation/index.html`).
pub fn html_page(info: &ModelInfo, vars: &[Variable]) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0}</title></head><body>\n<h1>{0}</h1>\n<p>{1}</p>\n<table border=\"1\">\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>start</th><th>unit</th><th>min</th><th>max</th><th>size</th><th>description</th></tr>\n",
        xml_escape(info.model_name),
        xml_escape(info.description)
    );
    for v in vars {
        let start = match v.start {
            Start::Float(x) => fmt_f64(x),
            Start::Int(i) => i.to_string(),
            Start::Bool(b) => b.to_string(),
            Start::Str(s) => format!("\"{s}\""),
        };
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            xml_escape(v.name),
            v.causality.as_str(),
            v.variability.as_str(),
            v.ty.fmi3_name(),
            if v.writes_start() {
                start
            } else {
                String::new()
            },
            xml_escape(v.unit.unwrap_or("")),
            v.min.map_or(String::new(), fmt_f64),
            v.max.map_or(String::new(), fmt_f64),
            if v.is_array() {
                default_len(vars, v).to_string()
            } else {
                String::new()
            },
            xml_escape(v.description)
        );
    }
    s.push_str("</table>\n</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_units_of_compound_symbols() {
        assert_eq!(base_units("N.s/m"), Some([1, 0, -1, 0, 0, 0, 0, 0]));
        assert_eq!(base_units("m/s2"), Some([0, 1, -2, 0, 0, 0, 0, 0]));
        assert_eq!(base_units("kg.m2"), Some([1, 2, 0, 0, 0, 0, 0, 0]));
        assert_eq!(base_units("m3"), Some([0, 3, 0, 0, 0, 0, 0, 0]));
        assert_eq!(base_units("furlong"), None);
    }

    #[test]
    fn floats_round_trip_through_text() {
        for x in [0.1, 1.0 / 3.0, 1e-300, -2.5e17, 17.0] {
            assert_eq!(fmt_f64(x).parse::<f64>().ok(), Some(x));
        }
    }
}
