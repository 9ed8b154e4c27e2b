//! Compiles the FMI 2.0 variadic-logger shim, and the C test-fixture FMU binary used by
//! the master's own tests (an oscillator mass exporting both fmi2* and fmi3* symbols).
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_logger.c");
    println!("cargo:rerun-if-changed=csrc/fixture_fmu.c");
    cc::Build::new()
        .file("csrc/fmi2_logger.c")
        .warnings(true)
        .compile("master_fmi2_logger");

    // Test fixture: a shared library built with the same C compiler.
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR set by cargo"));
    let compiler = cc::Build::new().get_compiler();
    for (env, file, extra) in [
        ("MASTER_FIXTURE_SO", "libfixture_fmu.so", None),
        (
            "MASTER_FIXTURE_NOSTEP_SO",
            "libfixture_nostep.so",
            Some("-DOMIT_DOSTEP"),
        ),
    ] {
        let so = out.join(file);
        let mut cmd = compiler.to_command();
        cmd.args(["-shared", "-fPIC", "-O2", "-o"])
            .arg(&so)
            .arg("csrc/fixture_fmu.c")
            .arg("-lm");
        if let Some(e) = extra {
            cmd.arg(e);
        }
        match cmd.status() {
            Ok(s) if s.success() => println!("cargo:rustc-env={env}={}", so.display()),
            _ => {
                // Tests that need the fixture fail with a clear message when it is empty.
                println!("cargo:warning=could not build the C fixture FMU {file}");
                println!("cargo:rustc-env={env}=");
            }
        }
    }
}
