"""Is the main job's Fig. 12d answer converged? (issue 7, scene 1)

The seed 000 pass's permanent displacement of the tracked surface particle is about 2 % of
its peak and moved by up to 50 % between coupling settings (session 4). This reruns the
free-rolling passes at 10, 20 and 30 m/s with the scene's default coupling (Gauss-Seidel,
extrapolation order 1, h = 1e-4 s) and with a 4x finer macro step (h = 2.5e-5 s, the
run-time-vs-error reference setting), and tables per speed:

  peak bottom Fz, peak tracked u_z; u_z at x_w = 0.6 m (where the main job stopped until
  session 4, the quantity of its Fig. 12d statement then); u_z (mean of the last 5 ms)
  after the same recovery time at every speed
  (--recovery, default 30 ms after the patch has left the layer at x_w = 0.52 m: the main
  job's old end value mixed the permanent part with an unfinished Kelvin recovery, 15 ms
  at 10 m/s but 5 ms at 30 m/s, against a Kelvin time Ck/Kk = 10.5 ms in every contact;
  what the main job now reports); the
  u_z creep rate over the last 2 ms; and u_z extrapolated to t -> infinity by a fit
  u(t) = a + b exp(-t / tau) to the recovery;

and whether "slower -> larger permanent displacement" holds for each setting and for the
extrapolated values.

Usage: python validation/coupled/seed000_convergence.py --master target/release/master --out results
       [--speeds 10 20 30] [--fine-step 2.5e-5] [--reuse]
Writes <out>/seed000_convergence/{report.md, convergence.json}.
"""

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenelib as sl  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPECIMEN_END = 0.45  # road x of the layer's far edge (scenes/seed000_pass)
PATCH_OFF = sl.SEED000_PATCH_OFF
MAIN_JOB_END = 0.6  # x_w at which the main job (seed000.py) stops
RECORD = "tire.x_w tire.hub_fz pavement.bottom_fz pavement.tracked_uz"


def settings(fine_step):
    return {
        "default (GS-1, 1e-4 s)": ["--step", 1e-4, "--algorithm", "gauss-seidel", "--extrapolation", 1],
        f"fine (GS-1, {fine_step:g} s)": ["--step", fine_step, "--algorithm", "gauss-seidel", "--extrapolation", 1],
    }


def metrics(run, speed):
    t = run.col("time")
    uz = run.col("pavement.tracked_uz")
    fz = -run.col("pavement.bottom_fz")
    x_w = run.col("tire.x_w")
    # the wheel has left the layer: every later load on the tracked particle is the
    # specimen's own recovery
    off = t[np.argmax(x_w > PATCH_OFF)] if np.any(x_w > PATCH_OFF) else t[-1]
    main_end = float(np.interp(MAIN_JOB_END / speed, t, uz))
    tail = t >= t[-1] - 2e-3
    rate = float(np.polyfit(t[tail], uz[tail], 1)[0]) if tail.sum() > 2 else float("nan")
    fit = sl.recovery_fit(t, uz, off)
    return {
        "peak_bottom_fz": float(fz.max()),
        "peak_uz": float(uz.min()),
        "main_job_uz": main_end,
        "end_uz": sl.end_mean(t, uz),
        "end_rate": rate,
        "t_off": float(off),
        "t_end": float(t[-1]),
        "uz_inf": fit[0] if fit else float("nan"),
        "tau": fit[1] if fit else float("nan"),
        "fit_rms": fit[2] if fit else float("nan"),
    }


def monotonic_down(values):
    """Slower -> larger permanent displacement: |u| falls as the speed rises."""
    mags = [-v for v in values]
    return all(a > b for a, b in zip(mags, mags[1:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "seed000_pass"))
    ap.add_argument("--out", default="results")
    ap.add_argument("--speeds", type=float, nargs="+", default=[10.0, 20.0, 30.0])
    ap.add_argument("--fine-step", type=float, default=2.5e-5)
    ap.add_argument("--recovery", type=float, default=sl.SEED000_RECOVERY,
                    help="simulated time after the patch has left the layer [s]")
    ap.add_argument("--reuse", action="store_true", help="read completed runs of identical commands")
    a = ap.parse_args()
    out = Path(a.out) / "seed000_convergence"
    out.mkdir(parents=True, exist_ok=True)
    speeds = sorted(a.speeds)
    res = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.node(), "runs": {}}
    for label, args in settings(a.fine_step).items():
        res["runs"][label] = {}
        for v in speeds:
            d = out / f"{label.split()[0]}_v{v:g}"
            print(f"{label}, {v:g} m/s ...", flush=True)
            r = sl.run_master(a.master, a.scene, d, sl.seed000_sets(v, False),
                              ["--stop-time", PATCH_OFF / v + a.recovery, "--record", RECORD] + args,
                              reuse=a.reuse)
            if not r.ok:
                print(f"  FAILED: {sl.last_line(r.message)}", flush=True)
                res["runs"][label][f"{v:g}"] = {"error": sl.last_line(r.message)}
                continue
            m = metrics(r, v)
            m["cpu"] = r.cpu
            res["runs"][label][f"{v:g}"] = m
            print(f"  CPU {r.cpu:.1f} s, u_z at x_w = 0.6 m {m['main_job_uz'] * 1e3:.4f} mm, end u_z "
                  f"{m['end_uz'] * 1e3:.4f} mm, u_inf {m['uz_inf'] * 1e3:.4f} mm, "
                  f"tau {m['tau'] * 1e3:.2f} ms", flush=True)

    labels = list(res["runs"])
    md = [f"# Seed 000 pass: convergence of the permanent displacement ({res['date']}, {res['machine']})", "",
          f"Free rolling, 5 kN. The tracked particle's vertical displacement: `u_z(0.6 m)` at x_w = 0.6 m "
          f"(where the main job stopped until session 4: its Fig. 12d quantity then, one sample); `end u_z` its mean over the last {sl.END_MEAN_WINDOW * 1e3:g} ms "
          f"of a {a.recovery * 1e3:g} ms recovery after the patch has left the layer (x_w = 0.52 m), the same "
          "recovery time at every speed (the main job's permanent displacement); `rate`: its slope "
          "over the last 2 ms; `u_inf`: extrapolated by a fit a + b·exp(−t/τ) to the recovery.", "",
          "| setting | speed [m/s] | CPU [s] | peak bottom Fz [N] | peak u_z [mm] | u_z(0.6 m) [mm] | end u_z [mm] | rate [mm/s] | u_inf [mm] | τ [ms] | fit rms [mm] |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label in labels:
        for v in speeds:
            m = res["runs"][label].get(f"{v:g}", {})
            if "error" in m or not m:
                md.append(f"| {label} | {v:g} | failed: {sl.md_cell(m.get('error', 'not run'))} ||||||||")
                continue
            md.append(f"| {label} | {v:g} | {m['cpu']:.1f} | {m['peak_bottom_fz']:.0f} | {m['peak_uz'] * 1e3:.4f} | "
                      f"{m['main_job_uz'] * 1e3:.4f} | {m['end_uz'] * 1e3:.4f} | {m['end_rate'] * 1e3:.3f} | {m['uz_inf'] * 1e3:.4f} | "
                      f"{m['tau'] * 1e3:.2f} | {m['fit_rms'] * 1e3:.1e} |")
    md += [""]
    ok_all = all("error" not in res["runs"][lb].get(f"{v:g}", {"error": 1}) for lb in labels for v in speeds)
    if ok_all and len(labels) == 2:
        d, f = (res["runs"][lb] for lb in labels)
        md += ["| speed [m/s] | Δ u_z(0.6 m), default − fine [% of fine] | Δ end u_z [%] | Δ u_inf [%] | Δ peak bottom Fz [%] |",
               "|---|---|---|---|---|"]
        for v in speeds:
            k = f"{v:g}"
            md.append(f"| {v:g} | {100 * (d[k]['main_job_uz'] - f[k]['main_job_uz']) / abs(f[k]['main_job_uz']):+.1f} | "
                      f"{100 * (d[k]['end_uz'] - f[k]['end_uz']) / abs(f[k]['end_uz']):+.1f} | "
                      f"{100 * (d[k]['uz_inf'] - f[k]['uz_inf']) / abs(f[k]['uz_inf']):+.1f} | "
                      f"{100 * (d[k]['peak_bottom_fz'] - f[k]['peak_bottom_fz']) / f[k]['peak_bottom_fz']:+.2f} |")
        md += [""]
        for lb in labels:
            r = res["runs"][lb]
            main = [r[f"{v:g}"]["main_job_uz"] for v in speeds]
            end = [r[f"{v:g}"]["end_uz"] for v in speeds]
            inf = [r[f"{v:g}"]["uz_inf"] for v in speeds]
            res.setdefault("fig12d", {})[lb] = {"main_job_monotonic": monotonic_down(main),
                                                "end_monotonic": monotonic_down(end),
                                                "inf_monotonic": monotonic_down(inf)}
            yn = lambda x: "yes" if monotonic_down(x) else "no"  # noqa: E731
            md.append(f"- {lb}: slower → larger u_z(0.6 m): **{yn(main)}**; after equal recovery: "
                      f"**{yn(end)}**; extrapolated: **{yn(inf)}**")
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "convergence.json").write_text(json.dumps(res, indent=1))
    print("\n".join(md))
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
