"""Stability stress test of the tire-car coupling (issue 7).

Sweeps macro step x tread stiffness x speed (10-30 m/s and 60 m/s as overload) x free
rolling / full braking for each coupling algorithm on the quarter car + FEM tire scene
(scenes/tire_quartercar_rigid: the stiff tire-wheel loop is where the split can go
unstable; --with-dem adds a few runs of the full seed 000 scene). Each run is classified:

  stable                 completed, hub-force oscillation not growing
  unstable (t = ...)     the master stopped it (a coupling signal beyond divergenceLimit =
                         1e5, an FMU error or a non-finite value; its message kept) or the
                         hub-force deviation from its static value grew above both 3x its
                         first-quarter amplitude and 50 % of the static load; t = first time
                         that happened (detected here from the recorded history)
  rejected-and-recovered adaptive runs that rejected steps and still completed (h_min given)
  unfinished (t = ...)   still running at the wall-time limit (--timeout): not an instability

Fixed-step limits are compared with the split quarter car's theoretical Jacobi limit
(master/README.md: ~31 / 25 / 22 ms for extrapolation 0 / 1 / 2 with the point tire).
Writes <out>/stability/stability.md, stability.json, stability.png.

Usage: python validation/coupled/stability.py --master target/release/master --out results [--quick] [--with-dem]
       [--speeds 60] [--tread 4]   (a part of the sweep)
"""

import argparse
import json
import platform
import re
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenelib as sl  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
STATIC_LOAD = 5000.0
DIVERGENCE_LIMIT = 1e5  # [N] the master stops a run when a coupling signal passes it (20x the load)
TREAD_DEFAULT = 2.5e8  # tire_fem default tread_normal_stiffness [N/m^3]
ALGORITHMS = {
    "jacobi-0": ["--algorithm", "jacobi", "--extrapolation", 0],
    "jacobi-1": ["--algorithm", "jacobi", "--extrapolation", 1],
    "gauss-seidel-1": ["--algorithm", "gauss-seidel", "--extrapolation", 1],
    # tolerances for signals of metres, m/s and newtons at once; minStep bounds the cost
    "adaptive": ["--algorithm", "jacobi", "--adaptive", "--extrapolation", 1, "--setting", "errTolRel=1e-3", "--setting", "errTolAbs=1e-4",
                 "--setting", "minStep=1e-5"],
}


def classify(run, algorithm):
    if not run.ok:
        last = sl.last_line(run.message)
        if "time limit" in last:
            # not an instability: the run was still going (e.g. adaptive at a tiny step)
            t = run.col("time") if (run.out / "results.csv").is_file() and run.has("time") else []
            return "unfinished", float(t[-1]) if len(t) else float("nan"), last
        m = re.search(r"stopped at t = ([0-9.eE+-]+)", last)
        if m:
            t_fail = float(m.group(1))
        else:
            t = run.col("time") if (run.out / "results.csv").is_file() and run.has("time") else []
            t_fail = t[-1] if len(t) else float("nan")  # failed before its first record
        return "unstable", float(t_fail), last
    t, fz = run.col("time"), run.col("tire.hub_fz")
    if not np.all(np.isfinite(fz)):
        return "unstable", float(t[np.argmax(~np.isfinite(fz))]), "non-finite hub force"
    dev = np.abs(fz - STATIC_LOAD)
    q = max(len(fz) // 4, 1)
    first = max(np.max(dev[:q]), 1.0)
    bad = (dev > 3 * first) & (dev > 0.5 * STATIC_LOAD)
    if bad.any():
        return "unstable", float(t[np.argmax(bad)]), f"hub-force deviation {np.max(dev):.3g} N"
    if algorithm == "adaptive" and run.summary.get("rejected_steps", 0) > 0:
        return "rejected-and-recovered", float("nan"), (
            f"{run.summary['rejected_steps']} rejected, h_min {run.summary['h_min_used']:.3g} s")
    return "stable", float("nan"), ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True)
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--with-dem", action="store_true", help="also a few runs of the seed 000 scene")
    ap.add_argument("--stop", type=float, default=0.3, help="simulated time per run [s]")
    ap.add_argument("--timeout", type=float, default=300, help="wall-time limit per run [s]")
    ap.add_argument("--speeds", type=float, nargs="+", help="only these speeds [m/s] (default: the sweep's)")
    ap.add_argument("--tread", type=float, nargs="+", help="only these tread-stiffness factors (default: 1 and 4)")
    a = ap.parse_args()
    out = Path(a.out) / "stability"
    out.mkdir(parents=True, exist_ok=True)
    master = Path(a.master)
    rigid = ROOT / "scenes" / "tire_quartercar_rigid"
    steps = [1e-3, 1e-2, 3e-2] if a.quick else [1e-4, 1e-3, 5e-3, 1e-2, 2e-2, 3e-2, 4e-2]
    speeds = a.speeds or ([30.0, 60.0] if a.quick else [10.0, 20.0, 30.0, 60.0])
    stiff = a.tread or ([1.0] if a.quick else [1.0, 4.0])
    rows = []
    t0 = time.perf_counter()
    for f_t in stiff:
        for v in speeds:
            for braking in (False, True):
                for alg, args in ALGORITHMS.items():
                    for h in steps:
                        if alg == "adaptive" and h != steps[-1]:
                            continue  # adaptive starts from the largest step and finds its own
                        name = f"k{f_t:g}_v{v:g}_{'brake' if braking else 'free'}_{alg}_h{h:g}"
                        sets = sl.seed000_sets(v, braking, [("tire.tread_normal_stiffness", TREAD_DEFAULT * f_t)])
                        extra = ["--step", h, "--stop-time", a.stop, "--record", "tire.hub_fz tire.hub_fx car.z1",
                                 "--setting", f"divergenceLimit={DIVERGENCE_LIMIT:g}"]
                        r = sl.run_master(master, rigid, out / "runs" / name, sets, list(args) + extra,
                                          timeout=a.timeout)
                        cls, t_det, why = classify(r, alg)
                        rows.append({"tread_factor": f_t, "speed": v, "braking": braking, "algorithm": alg,
                                     "step": h, "class": cls, "t_detected": t_det, "detail": why,
                                     "wall": r.wall, "h_min": r.summary.get("h_min_used"),
                                     "rejected": r.summary.get("rejected_steps")})
                        print(f"{name}: {cls} {'' if np.isnan(t_det) else f't={t_det:.4g} s '}{why}", flush=True)
    dem_rows = []
    if a.with_dem:
        scene = ROOT / "scenes" / "seed000_pass"
        for alg in ("jacobi-0", "adaptive"):
            for h in ([1e-4, 4e-4] if alg != "adaptive" else [4e-4]):
                for braking in (False, True):
                    name = f"dem_v30_{'brake' if braking else 'free'}_{alg}_h{h:g}"
                    r = sl.run_master(master, scene, out / "runs" / name, sl.seed000_sets(30.0, braking),
                                      ALGORITHMS[alg] + ["--step", h, "--stop-time", sl.seed000_stop_time(30.0)])
                    cls, t_det, why = classify(r, alg)
                    dem_rows.append({"speed": 30.0, "braking": braking, "algorithm": alg, "step": h,
                                     "class": cls, "t_detected": t_det, "detail": why, "wall": r.wall})
                    print(f"{name}: {cls} {why}", flush=True)
    # limits: the largest stable fixed step per (algorithm, speed, mode, stiffness)
    md = [f"# Stability stress test ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.node()}, "
          f"{time.perf_counter() - t0:.0f} s)", "",
          f"Scene `scenes/tire_quartercar_rigid` (quarter car 5 kN + FEM tire, rigid road), {a.stop:g} s per run; "
          f"macro steps {', '.join(f'{h:g}' for h in steps)} s.", "",
          "| tread k | speed | mode | algorithm | largest stable step [s] | first unstable step [s] (t detected, why) |",
          "|---|---|---|---|---|---|"]
    for f_t in stiff:
        for v in speeds:
            for braking in (False, True):
                for alg in ALGORITHMS:
                    sel = [x for x in rows if x["tread_factor"] == f_t and x["speed"] == v
                           and x["braking"] == braking and x["algorithm"] == alg]
                    if alg == "adaptive":
                        x = sel[0]
                        md.append(f"| {f_t:g}x | {v:g} | {'brake' if braking else 'free'} | adaptive | "
                                  f"{x['class']} ({x['detail'] or 'no rejections'}) | |")
                        continue
                    st = [x["step"] for x in sel if x["class"] == "stable"]
                    un = sorted((x for x in sel if x["class"] != "stable"), key=lambda x: x["step"])
                    first = (f"{un[0]['step']:g} (t = {un[0]['t_detected']:.3g} s, {un[0]['detail']})" if un else "none")
                    md.append(f"| {f_t:g}x | {v:g} | {'brake' if braking else 'free'} | {alg} | "
                              f"{max(st) if st else 'none':} | {first} |")
    md += ["", "Theory for the split quarter car (point tire kt = 192 kN/m, m1 = 40.5 kg; master/README.md): "
           "Jacobi limits about 31 / 25 / 22 ms for extrapolation 0 / 1 / 2 (measured there 30.8 / 29.8 / 21.6 ms).", ""]
    if dem_rows:
        md += ["## With the DEM pavement (seed 000 pass, 30 m/s)", "", "| mode | algorithm | step | class | detail |",
               "|---|---|---|---|---|"]
        md += [f"| {'brake' if x['braking'] else 'free'} | {x['algorithm']} | {x['step']:g} | {x['class']} | {x['detail']} |"
               for x in dem_rows]
    (out / "stability.md").write_text("\n".join(md) + "\n")
    (out / "stability.json").write_text(json.dumps({"rigid": rows, "dem": dem_rows}, indent=2))
    # map: step vs speed, one panel per algorithm (free rolling, default tread)
    fig, axes = plt.subplots(1, len(ALGORITHMS), figsize=(4 * len(ALGORITHMS), 3.5), squeeze=False)
    colour = {"stable": "tab:green", "unstable": "tab:red", "rejected-and-recovered": "tab:orange",
              "unfinished": "tab:gray"}
    for ax, alg in zip(axes[0], ALGORITHMS):
        for x in rows:
            if x["algorithm"] == alg and x["tread_factor"] == stiff[0]:
                ax.scatter(x["step"], x["speed"] + (1.5 if x["braking"] else -1.5), c=colour[x["class"]],
                           marker="s" if x["braking"] else "o")
        ax.set(xscale="log", title=alg, xlabel="macro step [s]", ylabel="speed [m/s] (o free, s brake)")
    fig.tight_layout()
    fig.savefig(out / "stability.png", dpi=120)
    print(f"wrote {out / 'stability.md'}")


if __name__ == "__main__":
    main()
