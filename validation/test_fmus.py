"""fmpy validation of every packaged FMU, in both FMI versions.

Run by `cargo xtask ci` after `cargo xtask package` (dist/fmi3, dist/fmi2). Checks:
- fmpy.validation.validate_fmu reports no problem;
- fmpy.simulate_fmu runs each FMU as co-simulation with finite outputs;
- the quarter car through fmpy equals the Rust kernel's exact trajectory (1e-9);
- an FMI 2.0 importer (fmpy's variadic logger proxy) gets Error status and a message
  naming the bad variable or call.
"""

import ctypes
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
DIST = ROOT / "dist"
FMUS = sorted(DIST.glob("fmi*/*.fmu"))


def test_fmus_were_packaged():
    names = {p.stem for p in FMUS}
    assert "fmu_quartercar" in names, f"run `cargo xtask package` first (found {FMUS})"


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_validate_fmu_reports_no_problems(fmu):
    assert validate_fmu(str(fmu)) == []


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_simulate_as_co_simulation(fmu):
    md = read_model_description(str(fmu))
    assert md.coSimulation is not None
    exp = md.defaultExperiment
    step = float(exp.stepSize) if exp and exp.stepSize else 1e-3
    stop = 50 * step  # a short run: this checks the co-simulation calls, not the physics
    outputs = [v.name for v in md.modelVariables
               if v.causality == "output" and "[" not in v.name and not v.dimensions][:20]
    result = simulate_fmu(str(fmu), stop_time=stop, output_interval=step, output=outputs, fmi_type="CoSimulation")
    assert len(result) >= 2
    for name in outputs:
        assert np.all(np.isfinite(result[name])), name


def rust_reference(step, stop):
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "-p", "quartercar", "--bin", "quartercar_reference", "--",
         "2", "20", "1", repr(step), repr(stop)],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return np.genfromtxt(out.splitlines(), delimiter=",", names=True)


@pytest.mark.parametrize("version", ["fmi3", "fmi2"])
@pytest.mark.parametrize("step", [1e-3, 4e-3])
def test_quartercar_through_fmpy_equals_rust_exact_solution(version, step):
    stop = 2.0
    ref = rust_reference(step, stop)
    names = ["z1", "z2", "z1_dot", "z2_dot", "z2_ddot", "F", "q"]
    # In co-simulation fmpy's communication step is `output_interval`.
    res = simulate_fmu(str(DIST / version / "fmu_quartercar.fmu"), stop_time=stop, output_interval=step,
                       output=names, fmi_type="CoSimulation")
    assert len(res) == len(ref)
    np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-9)
    for name in names:
        scale = np.max(np.abs(ref[name]))
        err = np.max(np.abs(res[name] - ref[name])) / scale
        assert err <= 1e-9, f"{version} {name}: relative error {err:.3e}"


def test_fmi2_bad_input_gets_error_and_a_named_message():
    from fmpy import extract
    from fmpy.logging import addLoggerProxy

    fmu = DIST / "fmi2" / "fmu_quartercar.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []

    def log(env, name, status, category, message):
        messages.append((status, message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    addLoggerProxy(ctypes.byref(callbacks))

    unzipdir = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="fmu_quartercar", instanceName="bad")
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    with pytest.raises(FMICallException):
        slave.setReal([vr["m1"]], [-1.0])
    assert any("'m1'" in m and "outside its range" in m for _, m in messages), messages
    slave.freeInstance()

    messages.clear()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="fmu_quartercar", instanceName="early")
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e-3)
    assert any("DoStep is not allowed" in m for _, m in messages), messages
    slave.freeInstance()

    # A '%' in a message must come through verbatim (the FMU logs with "%s").
    messages.clear()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="fmu_quartercar", instanceName="100%s%n")
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e-3)
    assert any("100%s%n" in m for _, m in messages), messages
    slave.freeInstance()
