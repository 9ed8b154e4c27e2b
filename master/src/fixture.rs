//! Test fixtures: packages the C oscillator-mass binary (csrc/fixture_fmu.c, built by
//! build.rs) as FMI 3.0 / 2.0 `.fmu` archives, and writes SSP scenes around them. Used by
//! the master's tests and by `cargo run -p master --example make_fixtures`.
#![doc(hidden)]

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::md::FmiVersion;

/// Path of the fixture binary compiled by build.rs.
pub fn fixture_so(with_do_step: bool) -> PathBuf {
    let p = if with_do_step {
        env!("MASTER_FIXTURE_SO")
    } else {
        env!("MASTER_FIXTURE_NOSTEP_SO")
    };
    assert!(
        !p.is_empty(),
        "the C fixture FMU was not built (is a C compiler installed?)"
    );
    PathBuf::from(p)
}

const VARS: &[(&str, u32, &str, &str, &str, &str)] = &[
    // name, vr, causality, variability, start, unit
    ("m", 1, "parameter", "fixed", "1", "kg"),
    ("k", 2, "parameter", "fixed", "0", "N/m"),
    ("kc", 3, "parameter", "fixed", "0", "N/m"),
    ("x0", 4, "parameter", "fixed", "0", "m"),
    ("v0", 5, "parameter", "fixed", "0", "m/s"),
    ("F_in", 6, "input", "continuous", "0", "N"),
    ("x_in", 7, "input", "continuous", "0", "m"),
    ("x", 8, "output", "continuous", "", "m"),
    ("v", 9, "output", "continuous", "", "m/s"),
    ("Fc", 10, "output", "continuous", "", "N"),
    ("fail_time", 11, "parameter", "fixed", "1e300", "s"),
    ("discard_h", 12, "parameter", "fixed", "1e300", "s"),
];

const UNITS: &str = r#"  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
  </UnitDefinitions>
"#;

/// modelDescription.xml of the fixture. `interpolate`: FMI 2 canInterpolateInputs.
pub fn model_description(version: FmiVersion, id: &str, interpolate: bool) -> String {
    let mut s = String::new();
    match version {
        FmiVersion::V3 => {
            s.push_str(&format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"3.0\" modelName=\"fixture_mass\" instantiationToken=\"{{8c4e810f-3df3-4a00-8276-176fa3c9f000}}\">\n  <CoSimulation modelIdentifier=\"{id}\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" canHandleVariableCommunicationStepSize=\"true\"/>\n{UNITS}  <DefaultExperiment startTime=\"0\" stopTime=\"1\" stepSize=\"0.001\"/>\n  <ModelVariables>\n    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\"/>\n"
            ));
            for (n, vr, c, v, st, u) in VARS {
                let start = if st.is_empty() {
                    String::new()
                } else {
                    format!(" start=\"{st}\"")
                };
                s.push_str(&format!("    <Float64 name=\"{n}\" valueReference=\"{vr}\" causality=\"{c}\" variability=\"{v}\"{start} unit=\"{u}\"/>\n"));
            }
            s.push_str("    <Float64 name=\"field\" valueReference=\"14\" causality=\"output\" variability=\"continuous\" unit=\"N\"><Dimension start=\"3\"/></Float64>\n");
            s.push_str("    <Float64 name=\"f_in\" valueReference=\"17\" causality=\"input\" variability=\"continuous\" start=\"0 0 0\" unit=\"N\"><Dimension start=\"3\"/></Float64>\n");
            s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
            for vr in [8, 9, 10, 14] {
                s.push_str(&format!("    <Output valueReference=\"{vr}\"/>\n"));
            }
            s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        }
        FmiVersion::V2 => {
            let interp = if interpolate {
                " canInterpolateInputs=\"true\""
            } else {
                ""
            };
            s.push_str(&format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"fixture_mass\" guid=\"{{8c4e810f-3df3-4a00-8276-176fa3c9f002}}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n  <CoSimulation modelIdentifier=\"{id}\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" canHandleVariableCommunicationStepSize=\"true\"{interp}/>\n{UNITS}  <DefaultExperiment startTime=\"0\" stopTime=\"1\" stepSize=\"0.001\"/>\n  <ModelVariables>\n"
            ));
            let mut all: Vec<(String, u32, &str, &str, String, &str)> = VARS
                .iter()
                .map(|(n, vr, c, v, st, u)| (n.to_string(), *vr, *c, *v, st.to_string(), *u))
                .collect();
            for i in 0..3u32 {
                all.push((
                    format!("field[{}]", i + 1),
                    14 + i,
                    "output",
                    "continuous",
                    String::new(),
                    "N",
                ));
            }
            for i in 0..3u32 {
                all.push((
                    format!("f_in[{}]", i + 1),
                    17 + i,
                    "input",
                    "continuous",
                    "0".into(),
                    "N",
                ));
            }
            let mut outputs = Vec::new();
            for (idx, (n, vr, c, v, st, u)) in all.iter().enumerate() {
                let start = if st.is_empty() {
                    String::new()
                } else {
                    format!(" start=\"{st}\"")
                };
                let initial = if *c == "output" {
                    " initial=\"calculated\""
                } else {
                    ""
                };
                s.push_str(&format!(
                    "    <ScalarVariable name=\"{n}\" valueReference=\"{vr}\" causality=\"{c}\" variability=\"{v}\"{initial}><Real{start} unit=\"{u}\"/></ScalarVariable>\n"
                ));
                if *c == "output" {
                    outputs.push(idx + 1);
                }
            }
            s.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
            for i in &outputs {
                s.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
            }
            s.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            for i in &outputs {
                s.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
            }
            s.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
        }
    }
    s
}

/// Writes a zip with the given (name, bytes) entries.
pub fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<()> {
    let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let zerr = |e: zip::result::ZipError| Error::Archive {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    for (name, bytes) in entries {
        z.start_file(name.as_str(), opts).map_err(zerr)?;
        z.write_all(bytes).map_err(|e| Error::io(path, e))?;
    }
    z.finish().map_err(zerr)?;
    Ok(())
}

/// Writes the fixture FMU `dir/<id>.fmu`; `md` overrides the model description.
pub fn write_fmu(
    dir: &Path,
    version: FmiVersion,
    id: &str,
    interpolate: bool,
    with_do_step: bool,
    md: Option<String>,
) -> Result<PathBuf> {
    let so = std::fs::read(fixture_so(with_do_step))
        .map_err(|e| Error::io(fixture_so(with_do_step), e))?;
    let md = md.unwrap_or_else(|| model_description(version, id, interpolate));
    let plat = crate::fmu::platform_dir(version);
    let path = dir.join(format!("{id}.fmu"));
    write_zip(
        &path,
        &[
            ("modelDescription.xml".into(), md.into_bytes()),
            (format!("binaries/{plat}/{id}.so"), so),
            ("resources/readme.txt".into(), b"fixture".to_vec()),
        ],
    )?;
    Ok(path)
}

/// Options for [`oscillator_ssd`].
#[derive(Debug, Clone)]
pub struct SceneOpts {
    /// FMU file names relative to the scene folder (mass1, mass2).
    pub fmus: (String, String),
    /// Couple through the field array instead of the scalar Fc.
    pub field: bool,
    /// Extra `<Settings>` attributes.
    pub settings: String,
    /// Parameters of mass1 from an .ssv file with this name (written by the caller).
    pub mass1_ssv: Option<String>,
    /// LinearTransformation (factor, offset) on mass1.x -> mass2.x_in.
    pub transform: Option<(f64, f64)>,
    /// Stop time.
    pub stop: f64,
    /// Declare every connector in the SSD (as SSP requires and libcosim insists on).
    pub declare_connectors: bool,
}

fn connectors(field: bool) -> String {
    let mut s = String::from("<ssd:Connectors>\n");
    for (n, k, u) in [
        ("F_in", "input", "N"),
        ("x_in", "input", "m"),
        ("x", "output", "m"),
        ("v", "output", "m/s"),
        ("Fc", "output", "N"),
    ] {
        s.push_str(&format!("          <ssd:Connector name=\"{n}\" kind=\"{k}\"><ssc:Real unit=\"{u}\"/></ssd:Connector>\n"));
    }
    if field {
        for (n, k) in [("f_in", "input"), ("field", "output")] {
            s.push_str(&format!("          <ssd:Connector name=\"{n}\" kind=\"{k}\"><ssc:Real unit=\"N\"><ssc:Dimension size=\"3\"/></ssc:Real></ssd:Connector>\n"));
        }
    }
    s.push_str("        </ssd:Connectors>");
    s
}

/// A two-mass oscillator scene (m1 = m2 = 1, k1 = k3 = 4π², k12 = 16π², u1(0) = 1).
pub fn oscillator_ssd(o: &SceneOpts) -> String {
    let pi2 = std::f64::consts::PI * std::f64::consts::PI;
    let (k1, k12) = (4.0 * pi2, 16.0 * pi2);
    let m1_params = match &o.mass1_ssv {
        Some(f) => format!(
            "<ssd:ParameterBindings><ssd:ParameterBinding source=\"{f}\"/></ssd:ParameterBindings>"
        ),
        None => format!(
            "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"m1\"><ssv:Parameters>\n          <ssv:Parameter name=\"k\"><ssv:Real value=\"{k1:e}\"/></ssv:Parameter>\n          <ssv:Parameter name=\"x0\"><ssv:Real value=\"1\"/></ssv:Parameter>\n        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"
        ),
    };
    let coupling = if o.field {
        "<ssd:Connection startElement=\"mass2\" startConnector=\"field\" endElement=\"mass1\" endConnector=\"f_in\"/>"
    } else {
        "<ssd:Connection startElement=\"mass2\" startConnector=\"Fc\" endElement=\"mass1\" endConnector=\"F_in\"/>"
    };
    let conns = if o.declare_connectors {
        connectors(o.field)
    } else {
        String::new()
    };
    let lt = match o.transform {
        Some((f, off)) => {
            format!("<ssc:LinearTransformation factor=\"{f:e}\" offset=\"{off:e}\"/>")
        }
        None => String::new(),
    };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="oscillator"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="mass1" type="application/x-fmu-sharedlibrary" source="{f1}">
        {conns}
        {m1_params}
      </ssd:Component>
      <ssd:Component name="mass2" type="application/x-fmu-sharedlibrary" source="{f2}">
        {conns}
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="m2"><ssv:Parameters>
          <ssv:Parameter name="k"><ssv:Real value="{k1:e}"/></ssv:Parameter>
          <ssv:Parameter name="kc"><ssv:Real value="{k12:e}"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      {coupling}
      <ssd:Connection startElement="mass1" startConnector="x" endElement="mass2" endConnector="x_in">{lt}</ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}"/>
  <ssd:Annotations>
    <ssc:Annotation type="org.tirepave.master"><Settings {settings}/></ssc:Annotation>
  </ssd:Annotations>
</ssd:SystemStructureDescription>
"#,
        f1 = o.fmus.0,
        f2 = o.fmus.1,
        stop = o.stop,
        settings = o.settings,
    )
}

/// The `.ssv` with mass1's parameters (k = k1, x0 = 1) plus `extra` parameter lines.
pub fn mass1_ssv(extra: &str) -> String {
    let k1 = 4.0 * std::f64::consts::PI * std::f64::consts::PI;
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="mass1" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="{k1:e}"/></ssv:Parameter>
    <ssv:Parameter name="x0"><ssv:Real value="1"/></ssv:Parameter>
{extra}  </ssv:Parameters>
</ssv:ParameterSet>
"#
    )
}
