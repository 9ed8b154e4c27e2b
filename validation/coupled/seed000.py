"""The main job: seed 000 reproduced by co-simulation (issue 7, scene 1).

A quarter car carrying 5 kN on the FEM tire rolls once over the DEM wearing layer
(scenes/seed000_pass), two-way coupled through the Rust master, at 10, 20 and 30 m/s,
free rolling and full braking (k = -1). Writes, under --out:

  <case>/results.csv, fields.bin, summary.json   the master's results per run
  vtk/pavement/*.vtk, *.pvd                     particles and contacts (30 m/s free rolling)
  vtk/tire/*.vtk, *.pvd                         tread points, belt, contact-force field (same run)
  fig10_bottom_force.png ... fig17_braking_displacement.png
  report.md, summary.json                        tables beside the paper's statements

Usage: python validation/coupled/seed000.py --master target/release/master --out results
Frames: ours x rolling, y lateral, z up; the paper's longitudinal axis is its y.
"""

import argparse
import json
import os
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
LMGC90_S_PER_PARTICLE_STEP = 3.2e-3  # seed 000, section 3 (its reported cost)
LMGC90_STEP = 5e-5  # seed 000's (implicit) time step [s]
SPECIMEN_X0, SPECIMEN_LENGTH = 0.15, 0.3  # road position of the layer (the scene)
VTK_INTERVAL = 0.002  # [s] ParaView frames of the VTK case (~24 frames at 30 m/s)


def case_name(speed, braking):
    return f"v{speed:g}_{'brake' if braking else 'free'}"


def run_cases(master, scene, out, speeds, modes, vtk_case, progress, dem_threads=1, reuse=False):
    runs = {}
    cases = [(v, b) for b in modes for v in speeds]
    for k, (v, braking) in enumerate(cases, 1):
        name = case_name(v, braking)
        extra = []
        # the pass, then the same recovery time at every speed (scenelib.SEED000_RECOVERY)
        stop = sl.seed000_recovery_stop_time(v)
        args = ["--stop-time", stop]
        if name == vtk_case:
            extra = [("pavement.vtk_dir", str((out / "vtk" / "pavement").resolve())),
                     ("pavement.vtk_interval", VTK_INTERVAL),
                     ("tire.vtk_dir", str((out / "vtk" / "tire").resolve())),
                     ("tire.vtk_interval", VTK_INTERVAL)]
        print(f"[{k}/{len(cases)}] {name}: {v:g} m/s, {'full braking' if braking else 'free rolling'}, "
              f"t = 0 .. {stop:.4g} s", flush=True)
        if dem_threads != 1:
            extra = extra + [("pavement.threads", dem_threads)]
        r = sl.run_master(master, scene, out / name, sl.seed000_sets(v, braking, extra), args,
                          quiet=not progress, reuse=reuse)
        status = "ok" if r.ok else "FAILED"
        print(f"      {status} in {r.wall:.1f} s" + ("" if r.ok else f": {r.message}"), flush=True)
        runs[name] = r
    return runs


def load_history_position(t, fz, x_w):
    """Where along the layer the bottom-force history peaks, as xi = (x_w - x0) / L: the
    maximum of its 1 ms moving average and its load-weighted centroid, over the time the
    wheel centre is above the layer."""
    dt = (t[-1] - t[0]) / max(len(t) - 1, 1)
    k = max(int(round(1e-3 / dt)), 1)
    mean = np.convolve(fz, np.ones(k) / k, mode="same")
    on = (x_w > SPECIMEN_X0) & (x_w < SPECIMEN_X0 + SPECIMEN_LENGTH)
    if not on.any():
        return {"xi_peak_1ms": float("nan"), "xi_centroid": float("nan"), "peak_bottom_fz_1ms": float("nan"),
                "xi_top_95": [float("nan")] * 2}
    xi = (x_w - SPECIMEN_X0) / SPECIMEN_LENGTH
    w = np.clip(mean, 0.0, None) * on
    k_peak = int(np.argmax(np.where(on, mean, -np.inf)))
    top = on & (mean >= 0.95 * mean[k_peak])
    return {"xi_peak_1ms": float(xi[k_peak]), "peak_bottom_fz_1ms": float(mean[k_peak]),
            # a flat top rather than a peak: where the 1 ms mean stays within 5 % of its maximum
            "xi_top_95": [float(xi[top].min()), float(xi[top].max())],
            "xi_centroid": float(np.sum(w * xi) / np.sum(w)) if w.sum() > 0 else float("nan")}


def metrics(run, speed):
    """The numbers the paper's statements are about, from one run."""
    t = run.col("time")
    fz = -run.col("pavement.bottom_fz")  # load carried by the bottom boundary, > 0
    fx = run.col("pavement.bottom_fx")
    x_w = run.col("tire.x_w")
    on = (x_w > SPECIMEN_X0) & (x_w < SPECIMEN_X0 + SPECIMEN_LENGTH)
    kpk = int(np.argmax(fz))
    uz = run.col("pavement.tracked_uz")
    ux = run.col("pavement.tracked_ux")
    # after the patch has left the layer the tracked particle only recovers (Kelvin parts);
    # its end value after the same recovery time at every speed is the permanent
    # displacement compared across speeds, and a fit extrapolates it to t -> infinity
    t_off = t[np.argmax(x_w > sl.SEED000_PATCH_OFF)] if np.any(x_w > sl.SEED000_PATCH_OFF) else t[-1]
    fit = sl.recovery_fit(t, uz, t_off)
    m = {
        "speed": speed,
        "peak_bottom_fz": float(fz[kpk]),
        "t_peak_bottom_fz": float(t[kpk]),
        "x_w_at_peak": float(x_w[kpk]),
        # the layer rings at 2-4 kHz by about +-200 N around the load it carries, so the raw
        # maximum is a ringing spike; the 1 ms mean and the load-weighted centroid of the
        # history over the layer say where the load history peaks
        **load_history_position(t, fz, x_w),
        "peak_abs_bottom_fx": float(np.max(np.abs(fx))),
        "mean_hub_fz_on_layer": float(np.mean(run.col("tire.hub_fz")[on])) if on.any() else float("nan"),
        "peak_tracked_uz": float(np.min(uz)),
        "permanent_uz": sl.end_mean(t, uz),
        "recovery_s": float(t[-1] - t_off),
        "permanent_uz_inf": fit[0] if fit else float("nan"),
        "recovery_tau_s": fit[1] if fit else float("nan"),
        "peak_abs_tracked_ux": float(np.max(np.abs(ux))),
        "permanent_ux": sl.end_mean(t, ux),
        "peak_strong_contact_share": float(np.max(run.col("pavement.strong_contact_share"))),
        "peak_top_v_max": float(np.max(run.col("pavement.top_v_max"))),
        "wall_s": run.wall,
        "wall_pavement_s": run.summary.get("wall_time_s", {}).get("units", {}).get("pavement", float("nan")),
        "wall_tire_s": run.summary.get("wall_time_s", {}).get("units", {}).get("tire", float("nan")),
        "wall_master_s": run.summary.get("wall_time_s", {}).get("master", float("nan")),
    }
    if run.has("pavement.particles") and run.has("pavement.dt"):
        n = float(run.col("pavement.particles")[-1])
        dem_steps = t[-1] / float(run.col("pavement.dt")[-1])
        m["particles"] = int(n)
        m["dem_steps"] = int(round(dem_steps))
        m["s_per_particle_step"] = m["wall_pavement_s"] / (n * dem_steps)
        m["dem_dt"] = float(run.col("pavement.dt")[-1])
    if run.has("pavement.time_forces"):
        # the pavement's time by DEM stage; the rest is load mapping, surface
        # interpolation, statistics and state copies
        stages = {k: float(run.col(f"pavement.time_{k}")[-1])
                  for k in ("forces", "integration", "neighbor_search", "contact_detection")}
        stages["other"] = m["wall_pavement_s"] - sum(stages.values())
        m["pavement_stages_s"] = stages
        m["detached"] = int(run.col("pavement.detached")[-1])
    return m


def plots(runs, speeds, out):
    def get(v, b):
        return runs.get(case_name(v, b))

    figs = []
    # Fig. 10: bottom boundary force (a) components at the top speed, (b) Fz per speed
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    r = get(max(speeds), False)
    if r and r.ok:
        for c, lab in (("bottom_fx", "Fx (rolling)"), ("bottom_fy", "Fy (lateral)"), ("bottom_fz", "Fz")):
            ax[0].plot(r.col("time") * 1e3, -r.col("pavement." + c), label=lab)
        ax[0].set(title=f"(a) bottom boundary force, {max(speeds):g} m/s free rolling",
                  xlabel="t [ms]", ylabel="force on the layer's bottom [N]")
        ax[0].legend()
    for v in speeds:
        r = get(v, False)
        if r and r.ok:
            xw, t, fz = r.col("tire.x_w"), r.col("time"), -r.col("pavement.bottom_fz")
            keep = xw <= sl.SEED000_PATCH_OFF
            line, = ax[1].plot((xw[keep] - SPECIMEN_X0) / SPECIMEN_LENGTH, fz[keep], lw=0.5, alpha=0.5)
            k = max(int(round(1e-3 / ((t[-1] - t[0]) / max(len(t) - 1, 1)))), 1)
            mean = np.convolve(fz, np.ones(k) / k, mode="same")
            ax[1].plot((xw[keep] - SPECIMEN_X0) / SPECIMEN_LENGTH, mean[keep], color=line.get_color(),
                       label=f"{v:g} m/s (1 ms mean)")
    ax[1].set(title="(b) bottom Fz vs wheel position", xlabel="(x_w - x_0) / L [-]", ylabel="Fz [N]")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / "fig10_bottom_force.png", dpi=120)
    figs.append("fig10_bottom_force.png")
    plt.close(fig)

    # Fig. 11: strong network share over time
    fig, ax = plt.subplots(figsize=(6, 4))
    for v in speeds:
        r = get(v, False)
        if r and r.ok:
            ax.plot(r.col("time") * 1e3, r.col("pavement.strong_contact_share"), label=f"contacts, {v:g} m/s")
            ax.plot(r.col("time") * 1e3, r.col("pavement.strong_force_share"), "--", label=f"force, {v:g} m/s")
    ax.set(title="strong network (f_n > <f_n>) share", xlabel="t [ms]", ylabel="share [-]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig11_strong_network.png", dpi=120)
    figs.append("fig11_strong_network.png")
    plt.close(fig)

    # Fig. 12: tracked particle displacement per speed, its recovery after the pass,
    # permanent displacement vs speed
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    perm = []
    for v in speeds:
        r = get(v, False)
        if r and r.ok:
            xw, t, uz = r.col("tire.x_w"), r.col("time"), r.col("pavement.tracked_uz")
            during = xw <= sl.SEED000_PATCH_OFF
            ax[0].plot((xw[during] - SPECIMEN_X0) / SPECIMEN_LENGTH, uz[during] * 1e3, label=f"{v:g} m/s")
            t_off = t[np.argmax(~during)] if (~during).any() else t[-1]
            ax[1].plot((t[~during] - t_off) * 1e3, uz[~during] * 1e3, label=f"{v:g} m/s")
            perm.append((v, -sl.end_mean(t, uz) * 1e3))
    ax[0].set(title="(a) tracked surface particle during the pass", xlabel="(x_w - x_0) / L [-]", ylabel="u_z [mm]")
    ax[0].legend()
    ax[1].set(title="(b) recovery after the patch left the layer", xlabel="t - t_off [ms]", ylabel="u_z [mm]")
    ax[1].legend()
    if perm:
        ax[2].plot(*zip(*perm), "o-")
    ax[2].set(title=f"(c) permanent displacement, {sl.SEED000_RECOVERY * 1e3:g} ms after the pass",
              xlabel="speed [m/s]", ylabel=f"-u_z, mean of the last {sl.END_MEAN_WINDOW * 1e3:g} ms [mm]")
    fig.tight_layout()
    fig.savefig(out / "fig12_tracked_displacement.png", dpi=120)
    figs.append("fig12_tracked_displacement.png")
    plt.close(fig)

    # Fig. 13 / 17: free rolling vs full braking at the top speed
    v = max(speeds)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for b, ls in ((False, "-"), (True, "--")):
        r = get(v, b)
        if r and r.ok:
            lab = "braking" if b else "free"
            ax[0].plot(r.col("time") * 1e3, -r.col("pavement.bottom_fx"), ls, label=f"Fx, {lab}")
            ax[0].plot(r.col("time") * 1e3, -r.col("pavement.bottom_fz"), ls, label=f"Fz, {lab}")
            ax[1].plot(r.col("time") * 1e3, r.col("pavement.tracked_ux") * 1e3, ls, label=f"u_x, {lab}")
            ax[1].plot(r.col("time") * 1e3, r.col("pavement.tracked_uz") * 1e3, ls, label=f"u_z, {lab}")
    ax[0].set(title=f"bottom boundary force, {v:g} m/s (Fig. 13)", xlabel="t [ms]", ylabel="[N]")
    ax[1].set(title=f"tracked particle, {v:g} m/s (Fig. 17)", xlabel="t [ms]", ylabel="[mm]")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig13_17_braking.png", dpi=120)
    figs.append("fig13_17_braking.png")
    plt.close(fig)
    return figs


def verdict(ok):
    """'yes' / 'no' for a statement's check, or its own word ('partly')."""
    return ok if isinstance(ok, str) else ("yes" if ok else "no")


def statements(m, speeds):
    """The paper's statements, each with our numbers and whether they agree."""
    rows = []
    free = [m[case_name(v, False)] for v in speeds if case_name(v, False) in m]
    if len(free) >= 2:
        pk = [x["peak_bottom_fz"] for x in free]
        spread = (max(pk) - min(pk)) / np.mean(pk)
        pk1 = [x["peak_bottom_fz_1ms"] for x in free]
        spread1 = (max(pk1) - min(pk1)) / np.mean(pk1)
        rows.append(("Fig. 10b: peak bottom Fz about independent of speed",
                     ", ".join(f"{x['speed']:g} m/s: {x['peak_bottom_fz']:.0f} N" for x in free)
                     + f" (spread {spread * 100:.1f} %); 1 ms mean "
                     + ", ".join(f"{p:.0f}" for p in pk1) + f" N (spread {spread1 * 100:.1f} %)",
                     spread < 0.10 and spread1 < 0.10))
        perm = [-x["permanent_uz"] for x in free]
        mono = all(perm[i] > perm[i + 1] for i in range(len(perm) - 1))
        rows.append(("Fig. 12d: slower speed -> larger permanent displacement",
                     ", ".join(f"{x['speed']:g} m/s: {-x['permanent_uz'] * 1e3:.4f} mm" for x in free)
                     + f" (mean of the last {sl.END_MEAN_WINDOW * 1e3:g} ms of a {sl.SEED000_RECOVERY * 1e3:g} ms "
                     "recovery after the patch left the layer; extrapolated "
                     + ", ".join(f"{-x['permanent_uz_inf'] * 1e3:.4f}" for x in free) + " mm)", mono))
        centred = all(abs(x["xi_peak_1ms"] - 0.5) < 0.2 and abs(x["xi_centroid"] - 0.5) < 0.1 for x in free)
        # a peak, not a plateau: the top 5 % spans less than half the loading time
        peaked = all(x["xi_top_95"][1] - x["xi_top_95"][0] < 0.5 for x in free)
        peak_mid = (centred and peaked) or ("partly" if centred else False)
        rows.append(("Fig. 10a: bottom force peaks in the middle of the loading time",
                     "1 ms mean peaks at (x_w-x0)/L = " + ", ".join(f"{x['xi_peak_1ms']:.2f}" for x in free)
                     + ", load centroid at " + ", ".join(f"{x['xi_centroid']:.2f}" for x in free)
                     + " (10 / 20 / 30 m/s; the raw maximum, a ringing spike, at "
                     + ", ".join(f"{(x['x_w_at_peak'] - SPECIMEN_X0) / SPECIMEN_LENGTH:.2f}" for x in free)
                     + ("); a peak" if peaked else "); a flat top rather than a peak")
                     + ": within 5 % of its maximum over "
                     + ", ".join(f"{x['xi_top_95'][0]:.2f}-{x['xi_top_95'][1]:.2f}" for x in free)
                     + " of the loading time",
                     peak_mid))
    v = max(speeds)
    f, b = m.get(case_name(v, False)), m.get(case_name(v, True))
    if f and b:
        rows.append(("Fig. 13: braking adds a large longitudinal bottom force",
                     f"max |Fx| free {f['peak_abs_bottom_fx']:.0f} N, braking {b['peak_abs_bottom_fx']:.0f} N",
                     b["peak_abs_bottom_fx"] > 2 * f["peak_abs_bottom_fx"]))
        rows.append(("Fig. 17: braking -> longitudinal displacement and permanent longitudinal component",
                     f"max |u_x| free {f['peak_abs_tracked_ux'] * 1e3:.4f} mm, braking {b['peak_abs_tracked_ux'] * 1e3:.4f} mm; "
                     f"end u_x free {f['permanent_ux'] * 1e3:.4f}, braking {b['permanent_ux'] * 1e3:.4f} mm",
                     abs(b["permanent_ux"]) > abs(f["permanent_ux"]) and b["peak_abs_tracked_ux"] > f["peak_abs_tracked_ux"]))
    return rows


def report(out, runs, m, rows, figs, speeds, vtk_case, dem_threads):
    lines = ["# Seed 000 reproduced by co-simulation", "",
             f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node()} "
             f"({platform.processor() or platform.machine()}); the pavement's DEM on {dem_threads} thread(s).", "",
             "Scene `scenes/seed000_pass`: quarter car (5 kN static wheel load) + FEM tire (185/65R15, 2.2 bar, "
             "mu = 0.8) + DEM wearing layer 0.3 x 0.3 x 0.04 m (Burgers contacts, seed 000 Table 1), two-way "
             "coupled by the master (Gauss-Seidel, extrapolation order 1, macro step 1e-4 s: the setting the run-time-vs-error "
             "benchmark chose). Before t = 0 the layer settles under its own weight (the scene's pavement `settle_time`, "
             "PFC local damping 0.7; the settled state is cached beside the specimen). Our x is the rolling direction (the paper's y). Each run continues "
             f"{sl.SEED000_RECOVERY * 1e3:g} ms after the contact patch has left the layer (x_w = "
             f"{sl.SEED000_PATCH_OFF:g} m), at every speed, so that the permanent displacements compare the same "
             "recovery time (the contacts' Kelvin time is Ck/Kk = 10.5 ms); the permanent displacement is the mean "
             f"over the last {sl.END_MEAN_WINDOW * 1e3:g} ms (the undamped layer rings around it by ~0.01 mm), "
             "'extrapolated' the asymptote of a fit a + b exp(-t/tau) to that recovery.", "",
             "## The paper's statements beside ours", "", "| statement (seed 000) | ours | agrees |", "|---|---|---|"]
    for s, ours, ok in rows:
        cell = ours.replace("|", "\\|")  # |Fx| inside a Markdown table cell
        lines.append(f"| {s} | {cell} | {verdict(ok)} |")
    lines += ["", "## Runs", "",
              "| case | status | wall [s] | pavement [s] | tire [s] | master [s] | peak bottom Fz [N] | "
              "mean hub Fz on layer [N] | peak u_z [mm] | permanent u_z [mm] | max particle speed [m/s] | s per particle-step | vs LMGC90 |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in runs.items():
        if name in m:
            x = m[name]
            sps = x.get("s_per_particle_step")
            lines.append(
                f"| {name} | ok | {x['wall_s']:.1f} | {x['wall_pavement_s']:.1f} | {x['wall_tire_s']:.1f} | "
                f"{x['wall_master_s']:.3f} | {x['peak_bottom_fz']:.0f} | {x['mean_hub_fz_on_layer']:.0f} | "
                f"{x['peak_tracked_uz'] * 1e3:.4f} | {x['permanent_uz'] * 1e3:.4f} | {x['peak_top_v_max']:.3g} | "
                + (f"{sps:.3g} | {LMGC90_S_PER_PARTICLE_STEP / sps:.0f}x per step, "
                   f"{LMGC90_S_PER_PARTICLE_STEP / LMGC90_STEP / (sps / x['dem_dt']):.0f}x per simulated s |"
                   if sps else "- | - |"))
        else:
            lines.append(f"| {name} | failed: {sl.last_line(r.message) if r.message else '?'} |"
                         + " |" * 11)
    staged = [(n, m[n]["pavement_stages_s"]) for n in runs if n in m and "pavement_stages_s" in m[n]]
    if staged:
        lines += ["", "Where the pavement's time went (s; 'other' = load mapping, surface interpolation, "
                  "statistics, state copies), and surface particles torn out:", "",
                  "| case | forces | integration | neighbour search | rebuild test | other | torn-out chips |",
                  "|---|---|---|---|---|---|---|"]
        for n, st in staged:
            lines.append(f"| {n} | {st['forces']:.1f} | {st['integration']:.1f} | {st['neighbor_search']:.2f} | "
                         f"{st['contact_detection']:.2f} | {st['other']:.1f} | {m[n]['detached']} |")
    lines += ["", "LMGC90's cost in seed 000: 3.2e-3 s per particle per step (implicit contact dynamics, "
              "5e-5 s step); ours is an explicit step of a few microseconds, so the table gives the ratio per "
              "particle-step and per particle and simulated second.", "", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in figs]
    lines += ["", f"ParaView series of the `{vtk_case}` run, one frame per {VTK_INTERVAL * 1e3:g} ms: `vtk/pavement/*.pvd` "
              "(particles with velocity, displacement, phase, layer; contacts as lines with their force) and "
              "`vtk/tire/*.pvd` (tread points with pressure, shear force and stick/slip state; belt surface; "
              "the contact-force field on the grid with the surface displacement the tire saw).", ""]
    (out / "report.md").write_text("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True, help="the master binary")
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "seed000_pass"))
    ap.add_argument("--out", default="results")
    ap.add_argument("--speeds", type=float, nargs="+", default=[10.0, 20.0, 30.0])
    ap.add_argument("--modes", nargs="+", default=["free", "brake"], choices=["free", "brake"])
    ap.add_argument("--progress", action="store_true", help="show the master's progress bar")
    ap.add_argument("--reuse", action="store_true",
                    help="read completed runs of identical commands (rewrite the report and plots only)")
    ap.add_argument("--dem-threads", type=int, default=min(2, os.cpu_count() or 1),
                    help="DEM worker threads of the pavement (results are deterministic per count; "
                         "default: 2 where the machine has two cores — the car and the tire run in turn "
                         "with the pavement, so the second core is otherwise idle)")
    a = ap.parse_args()
    out = Path(a.out) / "seed000"
    out.mkdir(parents=True, exist_ok=True)
    modes = [m == "brake" for m in a.modes]
    vtk_case = case_name(max(a.speeds), False)
    t0 = time.perf_counter()
    runs = run_cases(Path(a.master), Path(a.scene), out, a.speeds, modes, vtk_case, a.progress, a.dem_threads,
                     a.reuse)
    m = {n: metrics(r, float(n.split("_")[0][1:])) for n, r in runs.items() if r.ok}
    figs = plots(runs, a.speeds, out)
    rows = statements(m, a.speeds)
    report(out, runs, m, rows, figs, a.speeds, vtk_case, a.dem_threads)
    (out / "summary.json").write_text(json.dumps(
        {"cases": m, "failed": {n: r.message for n, r in runs.items() if not r.ok},
         "statements": [{"statement": s, "ours": o, "agrees": verdict(k)} for s, o, k in rows],
         "wall_s": time.perf_counter() - t0}, indent=2))
    print(f"report: {out / 'report.md'}  ({time.perf_counter() - t0:.0f} s)")
    for s, o, k in rows:
        print(f"  [{ {'yes': 'agrees', 'no': 'differs'}.get(verdict(k), verdict(k))}] {s}: {o}")
    failed = [n for n, r in runs.items() if not r.ok]
    if failed:
        print(f"failed runs: {', '.join(failed)} (messages in report.md)", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
