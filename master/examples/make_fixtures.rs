//! Writes the fixture FMUs and scenes used by validation/master (libcosimpy / fmpy
//! comparisons and timings): `cargo run --release -p master --example make_fixtures -- DIR`.
//!
//! DIR/osc/        two-mass oscillator scene, FMI 2.0 FMU, mass1 parameters from an
//!                 .ssv file, a LinearTransformation on mass1.x -> mass2.x_in, Jacobi
//!                 with zero-order hold and classic output reading (refreshOutputs=false)
//! DIR/osc.ssp     the same scene as an .ssp archive
//! DIR/single/     one mass alone (k = 4π², x0 = 1) for fmpy.simulate_fmu
//! DIR/mass.fmu    the FMI 2.0 fixture FMU; DIR/mass3.fmu the FMI 3.0 one

use std::path::PathBuf;

use master::fixture::{self, SceneOpts};
use master::md::FmiVersion;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).ok_or("usage: make_fixtures DIR")?);
    std::fs::create_dir_all(&dir)?;
    fixture::write_fmu(&dir, FmiVersion::V2, "mass", false, true, None)?;
    fixture::write_fmu(&dir, FmiVersion::V3, "mass3", false, true, None)?;
    let osc = dir.join("osc");
    std::fs::create_dir_all(&osc)?;
    fixture::write_fmu(&osc, FmiVersion::V2, "mass", false, true, None)?;
    let opts = SceneOpts {
        fmus: ("mass.fmu".into(), "mass.fmu".into()),
        field: false,
        settings: "algorithm=\"jacobi\" step=\"0.001\" extrapolation=\"0\" refreshOutputs=\"false\" retryDiscard=\"false\"".into(),
        mass1_ssv: Some("mass1.ssv".into()),
        transform: Some((1.5, 0.01)),
        stop: 1.0,
        declare_connectors: true,
    };
    let ssd = fixture::oscillator_ssd(&opts);
    let ssv = fixture::mass1_ssv("");
    std::fs::write(osc.join("SystemStructure.ssd"), &ssd)?;
    std::fs::write(osc.join("mass1.ssv"), &ssv)?;
    let fmu_bytes = std::fs::read(osc.join("mass.fmu"))?;
    fixture::write_zip(
        &dir.join("osc.ssp"),
        &[
            ("SystemStructure.ssd".into(), ssd.into_bytes()),
            ("mass1.ssv".into(), ssv.into_bytes()),
            ("mass.fmu".into(), fmu_bytes),
        ],
    )?;
    // single mass
    let single = dir.join("single");
    std::fs::create_dir_all(&single)?;
    fixture::write_fmu(&single, FmiVersion::V2, "mass", false, true, None)?;
    let k1 = 4.0 * std::f64::consts::PI.powi(2);
    std::fs::write(
        single.join("SystemStructure.ssd"),
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="single"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="mass1" type="application/x-fmu-sharedlibrary" source="mass.fmu">
      <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="k"><ssv:Real value="{k1:e}"/></ssv:Parameter>
        <ssv:Parameter name="x0"><ssv:Real value="1"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    </ssd:Component>
  </ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
  <ssd:Annotations><ssc:Annotation type="org.tirepave.master"><Settings step="0.001"/></ssc:Annotation></ssd:Annotations>
</ssd:SystemStructureDescription>
"#
        ),
    )?;
    println!("fixtures written to {}", dir.display());
    Ok(())
}
