"""Run time against error for the coupled seed 000 scene (issue 7 benchmark).

Sweeps the co-simulation settings (macro step, Jacobi / Gauss-Seidel, extrapolation
order, iteration with rollback, adaptive steps) and the model resolution (tire mesh, DEM
particle size, sleeping when the pavement offers it) for the 30 m/s pass, free rolling
and full braking. Each run's error is measured against a reference run with the finest
settings (itself checked against a second, half-as-fine reference):

  e_bottom  relative L2 error of the bottom-boundary force history (Fx, Fy, Fz); also after
            a 1 ms moving average (the undamped layer rings at ~1 kHz with a perturbation-
            sensitive phase); runs are ranked by max(e_bottom 1 ms mean, e_hub)
  e_hub     relative L2 error of the hub force history (tire.hub_fz, tire.hub_fx)
  e_field   relative L2 error of the surface displacement field at the reference's peak load

Writes <out>/bench_error.md (table, Pareto front, the default's speed-up over fixed-step
Jacobi at 1 % error), bench_error.json and bench_error.png (error vs wall time, log-log).

Usage: python validation/coupled/bench_error.py --master target/release/master --out results
       [--modes free brake] [--quick]
"""

import argparse
import json
import platform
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
SPEED = 30.0
DEM_STAGES = ("pavement.time_neighbor_search", "pavement.time_contact_detection", "pavement.time_forces",
              "pavement.time_integration")
RECORD = ("tire.hub_fx tire.hub_fz tire.x_w pavement.bottom_fx pavement.bottom_fy pavement.bottom_fz "
          "pavement.surface_uz " + " ".join(DEM_STAGES))


def cases(quick):
    """(name, family, extra --set pairs, master args). Family groups runs for the plot."""
    c = []
    steps = [4e-4, 2e-4, 1e-4, 5e-5] if not quick else [4e-4, 2e-4, 1e-4]
    for h in steps:
        c.append((f"jacobi h={h:g}", "Jacobi, order 0", [], ["--step", h, "--algorithm", "jacobi", "--extrapolation", 0]))
    for h in steps[:3]:
        c.append((f"jacobi+extrap1 h={h:g}", "Jacobi, order 1", [], ["--step", h, "--algorithm", "jacobi", "--extrapolation", 1]))
        c.append((f"gauss-seidel+extrap1 h={h:g}", "Gauss-Seidel, order 1", [],
                  ["--step", h, "--algorithm", "gauss-seidel", "--extrapolation", 1]))
    if not quick:
        for h in steps[:2]:
            c.append((f"jacobi+extrap2 h={h:g}", "Jacobi, order 2", [], ["--step", h, "--algorithm", "jacobi", "--extrapolation", 2]))
        c.append(("iqn-ils h=4e-4", "iterative (IQN-ILS)", [],
                  ["--step", 4e-4, "--algorithm", "jacobi", "--iteration", "iqn-ils", "--extrapolation", 1]))
    # adaptive: the step follows the extrapolation error of the hub signals (and of the
    # contact-force field); the pavement's surface field is left out (its nodes off the
    # patch carry only noise of ~1e-8 m)
    for tol, signals in ([(1e-2, "tire.hub_fz car.hub_z"), (1e-3, "tire.hub_fz car.hub_z"),
                          (1e-2, "tire.hub_fz car.hub_z tire.Fz")] if not quick else [(1e-2, "tire.hub_fz car.hub_z")]):
        c.append((f"adaptive tol={tol:g} on {signals.replace('tire.', '').replace('car.', '')}", "adaptive", [],
                  ["--step", 1e-4, "--algorithm", "jacobi", "--adaptive", "--extrapolation", 1, "--setting", f"errTolRel={tol:g}",
                   "--setting", "errTolAbs=1e-6", "--setting", "minStep=1e-5", "--setting", "maxStep=1e-3",
                   "--setting", f"errorSignals={signals}"]))
    # model resolution at the default coupling settings (Jacobi, order 1, 1e-4 s)
    c.append(("tire mesh 80x5", "model resolution", [("tire.n_circ", 80), ("tire.n_lat", 5)],
              ["--step", 1e-4, "--algorithm", "jacobi", "--extrapolation", 1]))
    c.append(("DEM r 4.5-7.5 mm", "model resolution", [("pavement.r_min", 0.0045), ("pavement.r_max", 0.0075)],
              ["--step", 1e-4, "--algorithm", "jacobi", "--extrapolation", 1]))
    # sleeping: particles at rest and unloaded are not integrated (the pass wakes the whole
    # 0.3 m layer within a millisecond, pavement/README.md "Sleeping particles")
    c.append(("sleeping on", "model resolution", [("pavement.sleep", "true")],
              ["--step", 1e-4, "--algorithm", "jacobi", "--extrapolation", 1]))
    return c


REUSE = False


def run_one(master, scene, out, name, braking, sets, args, stop=None):
    d = out / ("brake" if braking else "free") / name.replace(" ", "_").replace("=", "").replace("+", "_")
    stop = sl.seed000_stop_time(SPEED) if stop is None else stop
    r = sl.run_master(master, scene, d, sl.seed000_sets(SPEED, braking, sets),
                      ["--stop-time", stop, "--record", RECORD] + list(args),
                      reuse=REUSE)
    return r


def errors(run, ref):
    """(e_bottom, e_hub, e_field) of a run against the reference run."""
    t_ref = ref.col("time")
    t = run.col("time")

    def hist(r, names, tt):
        return np.concatenate([sl.resample(r.col("time"), r.col(n), tt) for n in names])

    bottom = ["pavement.bottom_fx", "pavement.bottom_fy", "pavement.bottom_fz"]
    hub = ["tire.hub_fz", "tire.hub_fx"]
    tt = t_ref[(t_ref >= t[0]) & (t_ref <= t[-1])]
    e_b = sl.rel_l2(hist(run, bottom, tt), hist(ref, bottom, tt))
    # the same after a 1 ms moving average: the layer rings at ~1 kHz undamped, and the
    # phase of that ringing is sensitive to any perturbation of the load history
    e_bs = sl.rel_l2(smooth(hist(run, bottom, tt), tt), smooth(hist(ref, bottom, tt), tt))
    e_h = sl.rel_l2(hist(run, hub, tt), hist(ref, hub, tt))
    k_pk = int(np.argmax(-ref.col("pavement.bottom_fz")))
    t_pk = t_ref[k_pk]
    tf_ref, f_ref = ref.fields()
    tf, f = run.fields()
    u_ref = f_ref["pavement.surface_uz"][int(np.argmin(np.abs(tf_ref - t_pk)))]
    j = int(np.searchsorted(tf, t_pk))
    j = min(max(j, 1), len(tf) - 1)
    w = (t_pk - tf[j - 1]) / (tf[j] - tf[j - 1])
    u = (1 - w) * f["pavement.surface_uz"][j - 1] + w * f["pavement.surface_uz"][j]
    e_f = sl.rel_l2(u, u_ref)
    return e_b, e_h, e_f, e_bs


def dem_stepping(run):
    """Wall time [s] the pavement spent in its DEM sub-steps (the engine's stage timers at
    the end of the run). The DEM sub-steps at its own stable dt whatever the coupling, so
    this part of a run's cost is the same for every coupling setting of one model."""
    if not all(run.has(n) for n in DEM_STAGES):
        return float("nan")
    return float(sum(run.col(n)[-1] for n in DEM_STAGES))


def smooth(y, t, width=1e-3):
    """Centred moving average over `width` seconds of a concatenation of equal-length
    histories sampled at t (each history smoothed on its own)."""
    n = len(t)
    dt = (t[-1] - t[0]) / max(n - 1, 1)
    k = max(int(round(width / dt)), 1)
    kern = np.ones(k) / k
    parts = [np.convolve(y[i * n:(i + 1) * n], kern, mode="same") for i in range(len(y) // n)]
    return np.concatenate(parts)


def err_of(x):
    """The error a run is ranked by: the larger of the smoothed bottom-force error and the
    hub-force error (the raw bottom-force error is tabled beside it)."""
    return max(x["e_bottom_1ms"], x["e_hub"])


def pareto(points):
    """Indices of the (wall, error) points no other point beats in both."""
    idx = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in idx:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "seed000_pass"))
    ap.add_argument("--out", default="results")
    ap.add_argument("--modes", nargs="+", default=["free", "brake"], choices=["free", "brake"])
    ap.add_argument("--quick", action="store_true", help="fewer steps and algorithms")
    ap.add_argument("--ref-step", type=float, default=2.5e-5)
    ap.add_argument("--reuse", action="store_true", help="read completed runs of identical commands")
    ap.add_argument("--only", nargs="+", metavar="NAME",
                    help="run only the cases whose names contain one of these strings (and the references)")
    a = ap.parse_args()
    global REUSE
    REUSE = a.reuse
    out = Path(a.out) / "bench_error"
    out.mkdir(parents=True, exist_ok=True)
    master, scene = Path(a.master), Path(a.scene)
    result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.node(),
              "speed": SPEED, "modes": {}}
    fig, axes = plt.subplots(1, len(a.modes), figsize=(6.5 * len(a.modes), 5), squeeze=False)
    md = [f"# Run time vs error, seed 000 pass at {SPEED:g} m/s ({result['date']}, {platform.node()})", ""]
    for mi, mode in enumerate(a.modes):
        braking = mode == "brake"
        ref_args = ["--step", a.ref_step, "--extrapolation", 1, "--algorithm", "gauss-seidel"]
        print(f"[{mode}] reference: Gauss-Seidel, order 1, h = {a.ref_step:g}", flush=True)
        ref = run_one(master, scene, out, "reference", braking, [], ref_args)
        ref2 = run_one(master, scene, out, "reference_check", braking, [],
                       ["--step", 2 * a.ref_step, "--extrapolation", 1, "--algorithm", "gauss-seidel"])
        if not (ref.ok and ref2.ok):
            print(f"  reference failed: {ref.message or ref2.message}", flush=True)
            result["modes"][mode] = {"error": ref.message or ref2.message}
            md += [f"## {mode}", "", f"reference failed: {ref.message or ref2.message}", ""]
            continue
        ref_self = errors(ref2, ref)
        rows = []
        for name, family, sets, args in cases(a.quick):
            if a.only and not any(o in name for o in a.only):
                continue
            if any(k.startswith("pavement.") for k, _ in sets):
                # a new specimen: generate and cache it first, so the timing is the run's
                run_one(master, scene, out, name + " warm-up", braking, sets, [], stop=1e-4)
            r = run_one(master, scene, out, name, braking, sets, args)
            if not r.ok:
                rows.append({"name": name, "family": family, "ok": False, "message": sl.last_line(r.message)})
                print(f"  {name}: FAILED {sl.last_line(r.message)}", flush=True)
                continue
            e = errors(r, ref)
            s = r.summary
            rows.append({"name": name, "family": family, "ok": True, "wall": s["wall_time_s"]["total"],
                         "cpu": r.cpu, "dem_stepping": dem_stepping(r),
                         "e_bottom": e[0], "e_hub": e[1], "e_field": e[2], "e_bottom_1ms": e[3],
                         "steps": s["steps"],
                         "rejected": s["rejected_steps"], "iterations": s["iterations"],
                         "h_min": s["h_min_used"], "h_max": s["h_max_used"]})
            print(f"  {name}: CPU {r.cpu:.1f} s, wall {rows[-1]['wall']:.1f} s, e_bottom {e[0]:.2e} (1 ms mean {e[3]:.2e}), "
                  f"e_hub {e[1]:.2e}, e_field {e[2]:.2e}", flush=True)
        ok = [x for x in rows if x["ok"]]
        pts = [(x["cpu"], err_of(x)) for x in ok]
        front = {ok[i]["name"] for i in pareto(pts)}
        # fixed-step Jacobi (order 0) vs the fastest run of any other setting, at 1 % error
        jac = [x for x in ok if x["family"] == "Jacobi, order 0" and err_of(x) <= 0.01]
        oth = [x for x in ok if x["family"] not in ("Jacobi, order 0", "model resolution")
               and err_of(x) <= 0.01]
        best_j = min(jac, key=lambda x: x["cpu"]) if jac else None
        best_o = min(oth, key=lambda x: x["cpu"]) if oth else None
        # coarser models are ranked apart: they change the answer (the surface field)
        res = [x for x in ok if x["family"] == "model resolution" and err_of(x) <= 0.01]
        best_m = min(res, key=lambda x: x["cpu"]) if res else None
        result["modes"][mode] = {"reference": {"wall": ref.summary["wall_time_s"]["total"],
                                               "self_error_vs_2h": ref_self}, "runs": rows,
                                 "pareto": sorted(front),
                                 "fastest_jacobi_1pct": best_j and best_j["name"],
                                 "fastest_other_1pct": best_o and best_o["name"],
                                 "fastest_model_resolution_1pct": best_m and best_m["name"]}
        md += [f"## {'full braking (k = -1)' if braking else 'free rolling'}", "",
               f"Reference: Gauss-Seidel, extrapolation 1, h = {a.ref_step:g} s, "
               f"{ref.summary['wall_time_s']['total']:.1f} s wall. Its own error (h = {2 * a.ref_step:g} s against it): "
               f"bottom {ref_self[0]:.2e} (1 ms mean {ref_self[3]:.2e}), hub {ref_self[1]:.2e}, "
               f"field {ref_self[2]:.2e}.", "",
               "| run | CPU [s] | wall [s] | DEM sub-steps [s] | e_bottom | e_bottom, 1 ms mean | e_hub | e_field | steps (rejected) | iterations | Pareto |",
               "|---|---|---|---|---|---|---|---|---|---|---|"]
        for x in rows:
            if x["ok"]:
                md.append(f"| {x['name']} | {x['cpu']:.1f} | {x['wall']:.1f} | {x['dem_stepping']:.1f} | {x['e_bottom']:.2e} | {x['e_bottom_1ms']:.2e} | "
                          f"{x['e_hub']:.2e} | "
                          f"{x['e_field']:.2e} | {x['steps']} ({x['rejected']}) | {x['iterations']} | "
                          f"{'*' if x['name'] in front else ''} |")
            else:
                md.append(f"| {x['name']} | failed: {x['message']} | | | | | | | | | |")
        if best_j and best_o:
            md += ["", f"At 1 % error (max of e_bottom 1 ms mean, e_hub): fastest fixed-step Jacobi `{best_j['name']}` "
                   f"{best_j['cpu']:.1f} CPU-s; fastest other `{best_o['name']}` {best_o['cpu']:.1f} CPU-s: "
                   f"speed-up {best_j['cpu'] / best_o['cpu']:.2f}x (goal 5x)."]
            share = best_j["dem_stepping"] / best_j["wall"]
            if share == share:
                # no coupling setting can make the DEM's own sub-steps cheaper: a setting's
                # cost is at least that part, so this bounds every coupling setting's speed-up
                md += ["", f"Of `{best_j['name']}`'s wall time, {100 * share:.0f} % is the DEM's own sub-stepping "
                       f"(stage timers), which every coupling setting of this model pays alike: no coupling setting "
                       f"can be more than {1 / share:.2f}x faster than it (goal 5x)."]
                result["modes"][mode]["coupling_speedup_bound"] = 1 / share
        else:
            md += ["", "At 1 % error: " + ("no fixed-step Jacobi run reached it" if not best_j else
                                           "no other setting reached it") + "."]
        if best_j and best_m:
            md += ["", f"Model resolution at 1 % (same ranking): `{best_m['name']}` {best_m['cpu']:.1f} CPU-s, "
                   f"{best_j['cpu'] / best_m['cpu']:.2f}x faster than `{best_j['name']}`, but its surface field at peak "
                   f"load differs from the reference by {best_m['e_field']:.2g} (a different model, not a coupling "
                   f"setting)."]
        md.append("")
        ax = axes[0][mi]
        for fam in dict.fromkeys(x["family"] for x in ok):
            xs = [x for x in ok if x["family"] == fam]
            ax.loglog([x["cpu"] for x in xs], [err_of(x) for x in xs], "o-", label=fam)
        fr = sorted((p for p, x in zip(pts, ok) if x["name"] in front))
        if fr:
            ax.loglog(*zip(*fr), "k--", lw=0.8, label="Pareto front")
        ax.axhline(0.01, color="grey", lw=0.5)
        ax.set(title=f"{mode}, {SPEED:g} m/s", xlabel="CPU time of the run [s]", ylabel="max(e_bottom 1 ms mean, e_hub)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "bench_error.png", dpi=120)
    (out / "bench_error.md").write_text("\n".join(md))
    (out / "bench_error.json").write_text(json.dumps(result, indent=2))
    print(f"wrote {out / 'bench_error.md'}")


if __name__ == "__main__":
    main()
