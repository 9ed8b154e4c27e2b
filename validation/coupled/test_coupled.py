"""Coupled scenes through the Rust master (issue 7): the scenes check, the seed 000 pass
conserves the load it exchanges, and full braking runs through.

Needs `cargo xtask package` and the master binary (CI builds both before pytest); the
binary is found in $CARGO_TARGET_DIR/release or target/release.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenelib as sl  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SCENES = ["seed000_pass", "seed001_pass", "seed002_plate", "tire_quartercar_rigid", "quartercar_road",
          "pavement_moving_patch"]


def master_binary():
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    exe = target / "release" / "master"
    if not exe.is_file():
        pytest.skip(f"{exe} not built (cargo build --release -p master)")
    return exe


@pytest.mark.parametrize("scene", SCENES)
def test_scene_checks_against_the_fmus(scene):
    p = subprocess.run([str(master_binary()), "check", str(ROOT / "scenes" / scene)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "OK (" in p.stdout


@pytest.fixture(scope="module")
def passes(tmp_path_factory):
    """The 30 m/s pass up to the wheel at x = 0.36 m (patch on the layer), both modes."""
    out = tmp_path_factory.mktemp("seed000")
    runs = {}
    for braking in (False, True):
        runs[braking] = sl.run_master(
            master_binary(), ROOT / "scenes" / "seed000_pass", out / ("brake" if braking else "free"),
            sl.seed000_sets(30.0, braking),
            # Jacobi, order 0 (the scene's default is Gauss-Seidel, order 1): the
            # conservation check below relies on the field of t_k reaching the pavement
            ["--stop-time", 0.012, "--algorithm", "jacobi", "--extrapolation", 0], timeout=600)
    return runs


@pytest.mark.parametrize("braking", [False, True])
def test_seed000_pass_runs_and_stays_finite(passes, braking):
    r = passes[braking]
    assert r.ok, r.message
    assert r.summary["status"] == "completed"
    for name in ("tire.hub_fz", "tire.hub_fx", "pavement.bottom_fz", "pavement.tracked_uz", "car.z1"):
        assert np.all(np.isfinite(r.col(name))), name
    # the car carries 5 kN: the hub force stays within 15 % of it on average
    assert abs(np.mean(r.col("tire.hub_fz")) - 5000.0) < 750.0


@pytest.mark.parametrize("braking", [False, True])
def test_the_pavement_receives_exactly_the_tire_field_while_the_patch_is_on_the_layer(passes, braking):
    """Jacobi, order 0: the pavement's step from t_k applies the field the tire output at
    t_k, so applied_f(t_k+1) = contact_f(t_k) to round-off once no node is off the layer."""
    r = passes[braking]
    x_w = r.col("tire.x_w")
    on = (x_w > 0.15 + 0.11) & (x_w < 0.45 - 0.11)  # the loaded nodes (|x - x_w| < 0.11 m) on the layer
    k = np.nonzero(on[:-1])[0]
    assert len(k) > 10
    for c in ("z", "x"):
        sent = r.col(f"tire.contact_f{c}")[k]
        got = r.col(f"pavement.applied_f{c}")[k + 1]
        scale = np.max(np.abs(r.col("tire.contact_fz")))
        assert np.max(np.abs(got - sent)) < 1e-9 * scale, (c, np.max(np.abs(got - sent)))


def test_braking_loads_the_layer_longitudinally(passes):
    """Full braking at mu = 0.8 pushes the layer forward (Fig. 13): the longitudinal load on
    the pavement is a large share of the vertical one, free rolling a small share."""
    def share(r):
        x_w = r.col("tire.x_w")
        on = (x_w > 0.24) & (x_w < 0.36)
        return np.mean(np.abs(r.col("pavement.applied_fx")[on])) / np.mean(np.abs(r.col("pavement.applied_fz")[on]))
    free, brake = share(passes[False]), share(passes[True])
    assert brake > 0.5, brake
    assert free < 0.1, free


def test_the_main_jobs_analysis_reads_the_pass(passes, tmp_path):
    """seed000.py's metrics, statements, plots and report on the short passes (the main job
    itself is `cargo xtask run`, too long for the suite): every number it tables is finite
    where the record covers it, and the braking statement of Fig. 13 holds."""
    import seed000
    m = {seed000.case_name(30.0, b): seed000.metrics(passes[b], 30.0) for b in (False, True)}
    for x in m.values():
        for k in ("peak_bottom_fz", "peak_bottom_fz_1ms", "xi_peak_1ms", "xi_centroid", "peak_tracked_uz",
                  "permanent_uz", "peak_abs_tracked_ux", "s_per_particle_step"):
            assert np.isfinite(x[k]), k
        # the record ends with the patch on the layer: no recovery to fit
        assert not np.isfinite(x["permanent_uz_inf"])
        assert 0.0 < x["xi_centroid"] < 1.0
    rows = seed000.statements(m, [30.0])
    fig13 = [ok for s, _, ok in rows if s.startswith("Fig. 13")]
    assert fig13 == [True]
    runs = {seed000.case_name(30.0, b): passes[b] for b in (False, True)}
    figs = seed000.plots(runs, [30.0], tmp_path)
    seed000.report(tmp_path, runs, m, rows, figs, [30.0], "v30_free", 1)
    text = (tmp_path / "report.md").read_text()
    assert "Fig. 13" in text and all((tmp_path / f).is_file() for f in figs)
