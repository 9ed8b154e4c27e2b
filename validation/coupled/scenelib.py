"""Running coupled scenes through the Rust master and reading what it writes.

Shared by the main job (seed000.py), the run-time-vs-error benchmark and the stability
stress test. Every run is one `master run` process; a run that fails is reported with the
master's own message (the results it wrote up to the failure stay readable).
"""

import csv
import json
import resource
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "master"))
from read_fields import read_fields  # noqa: E402

# Hub height [m] at which the FEM tire (defaults: 185/65R15, 2.2 bar) carries 5 kN in
# steady free rolling on a rigid road, measured with the tire FMU alone (hub held, 0.03 s,
# mean hub_fz over the last 0.02 s, tire of 2026-12-14 04:30 UTC with the recalibrated
# foundation dampers): at 0.2794 m 4983 N (10 m/s), 4942 N (20), 4861 N (30); slope
# 1.94e5 N/m; at the heights below 5002 / 5000 / 4993 N.
# The quarter car starts at equilibrium at this height, so there is no drop transient.
HUB_HEIGHT_5KN = {10.0: 0.2793, 20.0: 0.2791, 30.0: 0.2787}


def hub_height(speed):
    """Interpolated 5 kN rolling hub height for a speed in 10..30 m/s (clamped outside)."""
    v = sorted(HUB_HEIGHT_5KN)
    return float(np.interp(speed, v, [HUB_HEIGHT_5KN[k] for k in v]))


@dataclass
class Run:
    """One finished (or failed) master run."""

    out: Path
    ok: bool
    wall: float
    message: str = ""
    cpu: float = float("nan")  # user + system CPU seconds of the master process
    summary: dict = field(default_factory=dict)
    _cols: dict = field(default_factory=dict)

    def col(self, name):
        """A recorded scalar series by `comp.var` name (without the unit)."""
        if not self._cols:
            self._cols = read_results(self.out / "results.csv")
        return self._cols[name]

    def has(self, name):
        if not self._cols:
            self._cols = read_results(self.out / "results.csv")
        return name in self._cols

    def fields(self):
        return read_fields(self.out / "fields.bin")


def last_line(message, default="failed without a message"):
    """The last line of a run's message (the master's `error: ...`)."""
    lines = [x for x in (message or "").splitlines() if x.strip()]
    return lines[-1] if lines else default


def md_cell(text):
    """Text for a Markdown table cell (|x| would end the cell)."""
    return text.replace("|", "\\|")


def read_results(path):
    """results.csv -> {name: np.array}; the header is `time [s],comp.var [unit],...`."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = [h.rsplit(" [", 1)[0] for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:]]) if len(rows) > 1 else np.zeros((0, len(names)))
    return {n: data[:, k] for k, n in enumerate(names)}


def run_master(master, scene, out, sets=(), args=(), quiet=True, timeout=3600, reuse=False):
    """Runs `master run scene --out out --set k=v ... args`; returns a Run. With `reuse`,
    a completed earlier run of the identical command in `out` is read instead of rerun."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = [str(master), "run", str(scene), "--out", str(out)]
    for k, v in sets:
        cmd += ["--set", f"{k}={v}"]
    cmd += [str(a) for a in args]
    stamp = out / "command.json"
    if reuse and stamp.is_file() and (out / "summary.json").is_file():
        old = json.loads(stamp.read_text())
        summary = json.loads((out / "summary.json").read_text())
        if old.get("cmd") == cmd and summary.get("status") == "completed":
            return Run(out=out, ok=True, wall=old.get("wall", float("nan")), summary=summary,
                       cpu=old.get("cpu", float("nan")))
    if quiet:
        cmd.append("--quiet")
    t0 = time.perf_counter()
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    # not quiet: the master's own progress bar and messages go to the terminal
    pipe = subprocess.PIPE if quiet else None
    try:
        p = subprocess.run(cmd, stdout=pipe, stderr=pipe, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return Run(out=out, ok=False, wall=time.perf_counter() - t0,
                   message=f"no result within the {timeout:g} s time limit (killed)")
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    summary = {}
    if (out / "summary.json").is_file() and (out / "summary.json").stat().st_mtime >= time.time() - wall - 1:
        summary = json.loads((out / "summary.json").read_text())
    if p.stderr is not None:
        msg = "\n".join(line for line in p.stderr.splitlines() if not line.startswith("warning: input"))
    else:
        msg = f"error: {summary['error']}" if summary.get("error") else ""
    if p.returncode != 0 and not msg:
        msg = f"master exited with status {p.returncode}"
    stamp.write_text(json.dumps({"cmd": [c for c in cmd if c != "--quiet"], "wall": wall, "cpu": cpu}))
    return Run(out=out, ok=p.returncode == 0, wall=wall, message=msg.strip(), summary=summary, cpu=cpu)


def seed000_sets(speed, braking, extra=()):
    """--set pairs for the seed 000 pass at `speed` [m/s], free rolling or full braking."""
    h = hub_height(speed)
    s = [
        ("car.v", speed),
        ("tire.speed", speed),
        ("car.hub_height_static", h),
        ("tire.hub_z", h),
    ]
    if braking:
        s += [("tire.drive_mode", 1), ("tire.slip", -1.0)]
    return s + list(extra)


def seed000_stop_time(speed):
    """The wheel starts at x = 0, the specimen spans 0.15..0.45 m; stop at x = 0.6 m
    (the run-time-vs-error benchmark and the stability test: the pass itself)."""
    return 0.6 / speed


# x_w at which the ~0.14 m contact patch has left the layer (far edge at 0.45 m)
SEED000_PATCH_OFF = 0.52
# Recovery time simulated after that, the same at every speed (the main job): the end
# displacement then compares the permanent parts, not a Kelvin recovery of 10.5 ms time
# constant cut off after 15 ms at 10 m/s but 5 ms at 30 m/s (as a stop at x_w = 0.6 m would).
SEED000_RECOVERY = 0.03


def seed000_recovery_stop_time(speed, recovery=SEED000_RECOVERY):
    """Stop time of a pass followed by `recovery` seconds with the patch off the layer."""
    return SEED000_PATCH_OFF / speed + recovery


# Window [s] of the end mean: the undamped layer rings at ~2-4 kHz with an amplitude of
# ~0.01 mm around its recovery, so one end sample can be off by a third of the value.
END_MEAN_WINDOW = 0.005


def end_mean(t, u, window=END_MEAN_WINDOW):
    """Mean of u over the last `window` seconds of the record (the ringing averaged out)."""
    m = t >= t[-1] - window
    return float(np.mean(u[m]))


def recovery_fit(t, u, t0):
    """Fits u(t) = a + b exp(-(t - t0) / tau) to the samples at t >= t0 (grid search over
    tau in 0.2 ms .. 0.2 s refined by golden section, linear least squares for a and b).
    Returns (a, tau, rms of the residual), a being u extrapolated to t -> infinity, or
    None for too short a record."""
    m = t >= t0
    tt, uu = t[m] - t0, u[m]
    if len(tt) < 20 or tt[-1] <= 0:
        return None

    def fit(tau):
        a_mat = np.column_stack([np.ones_like(tt), np.exp(-tt / tau)])
        coef, *_ = np.linalg.lstsq(a_mat, uu, rcond=None)
        return float(coef[0]), float(tau), float(np.sqrt(np.mean((a_mat @ coef - uu) ** 2)))

    grid = np.geomspace(2e-4, 0.2, 300)
    k = min(range(len(grid)), key=lambda i: fit(grid[i])[2])
    # golden-section refinement of log(tau) between the grid neighbours of the best point
    lo, hi = np.log(grid[max(k - 1, 0)]), np.log(grid[min(k + 1, len(grid) - 1)])
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if fit(np.exp(x1))[2] < fit(np.exp(x2))[2]:
            hi = x2
        else:
            lo = x1
    return fit(np.exp(0.5 * (lo + hi)))


def rel_l2(a, b):
    """Relative L2 difference |a - b| / |b| of two equally sampled histories."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = min(len(a), len(b))
    den = np.linalg.norm(b[:n])
    return float(np.linalg.norm(a[:n] - b[:n]) / den) if den > 0 else float("nan")


def resample(t, y, t_ref):
    """y(t) linearly interpolated at t_ref (runs with different macro steps)."""
    return np.interp(t_ref, t, y)


def write_report(out, lines, figs):
    """Writes <out>/report.md: `lines`, then a Figures section embedding `figs`."""
    lines = list(lines) + ["", "## Figures", ""] + [f"![{f}]({f})" for f in figs]
    (Path(out) / "report.md").write_text("\n".join(lines) + "\n")


def reproduce(name, title, scene, metrics, statements, plots, report, doc):
    """The command line of a seed reproduction script: runs `scene` once through the
    master into <out>/<name>, then metrics(run) -> statements(m) -> plots(run, m, out) ->
    report(out, m, rows, figs); writes metrics.json and prints the statements."""
    import argparse

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True, help="the master binary")
    ap.add_argument("--scene", default=str(scene))
    ap.add_argument("--out", default="results")
    ap.add_argument("--progress", action="store_true", help="show the master's progress bar")
    ap.add_argument("--reuse", action="store_true", help="read an earlier identical run instead of rerunning")
    a = ap.parse_args()
    out = Path(a.out) / name
    out.mkdir(parents=True, exist_ok=True)
    print(f"{name}: {title}", flush=True)
    run = run_master(Path(a.master), Path(a.scene), out, quiet=not a.progress, reuse=a.reuse)
    if not run.ok:
        print(f"{name} run failed: {last_line(run.message)}", file=sys.stderr)
        sys.exit(1)
    m = metrics(run)
    rows = statements(m)
    figs = plots(run, m, out)
    report(out, m, rows, figs)
    (out / "metrics.json").write_text(json.dumps(
        {"metrics": m, "statements": [{"statement": s, "ours": o, "agrees": k} for s, o, k in rows]}, indent=2))
    print(f"report: {out / 'report.md'}  (run {run.wall:.0f} s)")
    for s, o, k in rows:
        print(f"  [{'agrees' if k else 'differs'}] {s}: {o}")
