"""pytest: the master against fmpy (always) and libcosim (when libcosimpy is installed,
see validation/master/requirements.txt)."""
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from common import build, run_master  # noqa: E402


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    d = tmp_path_factory.mktemp("master-fixtures")
    return d, build(d)


def test_single_mass_equals_fmpy_simulate_fmu(fixtures):
    from fmpy import simulate_fmu
    d, exe = fixtures
    m = run_master(exe, d / "single", d / "out_single")
    r = simulate_fmu(str(d / "mass.fmu"), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                     start_values={"k": 4 * np.pi ** 2, "x0": 1.0}, output=["x", "v"], fmi_type="CoSimulation")
    for name in ["x", "v"]:
        mv = np.array(m[f"mass1.{name}"])
        assert len(mv) == 1001 and len(r[name]) >= 1001
        assert np.max(np.abs(mv - r[name][:1001])) <= 1e-12


def test_ssp_archive_and_folder_give_identical_results(fixtures):
    d, exe = fixtures
    a = run_master(exe, d / "osc", d / "out_a")
    b = run_master(exe, d / "osc.ssp", d / "out_b")
    assert a == b and len(a["time"]) == 1001


def test_jacobi_zoh_equals_libcosim(fixtures):
    pytest.importorskip("libcosimpy")
    from compare_libcosim import libcosim_run
    d, exe = fixtures
    m = run_master(exe, d / "osc", d / "out_lc")
    lc = libcosim_run(d / "osc", 1e-3, 1.0, [("mass1", 8), ("mass2", 10)])
    for key, name in [(("mass1", 8), "mass1.x"), (("mass2", 10), "mass2.Fc")]:
        lt, lv = lc[key]
        n = len(lv)
        assert n >= 999
        assert np.allclose(lt, m["time"][:n], atol=1e-12)
        assert np.max(np.abs(np.array(m[name][:n]) - lv)) <= 1e-12 * max(1.0, np.max(np.abs(lv)))
