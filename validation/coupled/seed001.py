"""Seed 001 reproduced by co-simulation: quarter car on a class-B road, FEM tire, layered
DEM pavement (issue 7, scene 2).

scenes/seed001_pass: the quarter car (5 kN static) drives 30 m on an ISO 8608 class-B road
at 20 m/s, then its FEM tire rolls over seed 001's four-layer pavement (AC-13 / HMAC-20 /
ATB-25 / cement-stabilised base, bonds per layer). The specimen is skipped (not stepped)
until the tire's load reaches it. Seed 001 reads the velocities and rotation rates of "the
particles at the midpoint of each layer": ours are the observation particles `probe_*`
(one per layer at mid-depth below the specimen's centre line, 3 cm beside the wheel's
centre plane). Writes, under --out/seed001:

  results.csv, fields.bin, summary.json   the master's results
  fig02_dynamic_load.png                   F = Mg + Fd over the 30 m approach (seed 001 Fig. 2)
  fig13_15_velocities.png                  lateral / longitudinal / vertical velocity per layer
  fig16_18_rotations.png                   rotation rates about x / y / z per layer
  report.md, metrics.json                  tables beside the paper's statements

Axes: ours x rolling (longitudinal), y lateral, z up.

Usage: python validation/coupled/seed001.py --master target/release/master --out results
"""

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
LAYERS = ["upper (AC-13)", "middle (HMAC-20)", "lower (ATB-25)", "base"]
SPEED = 20.0
SPECIMEN_X0, SPECIMEN_LENGTH = 30.0, 0.4  # road position of the specimen (the scene)
PROBE_X = SPECIMEN_X0 + 0.4 * SPECIMEN_LENGTH  # the observation particles (probe_x_fraction 0.4)
# Seed 001 §4.2: vertical velocity ranges per layer [mm/s] (upper, middle, lower).
PAPER_VZ = [(-87.63, 60.7), (-12.2, 8.34), (-4.35, 3.85)]


def peak(a):
    """Largest magnitude over time, per column."""
    return np.max(np.abs(a), axis=0)


def metrics(run):
    t, f = run.fields()
    x_w = run.col("tire.x_w")
    t_csv = run.col("time")
    # the pass: from the first load on the specimen to the end
    applied = run.col("pavement.applied_fz")
    on = np.nonzero(applied != 0)[0]
    t_on = float(t_csv[on[0]]) if len(on) else float("nan")
    sel = t >= t_on - 1e-12
    v = {c: f[f"pavement.probe_v{c}"][sel] for c in "xyz"}
    w = {c: f[f"pavement.probe_w{c}"][sel] for c in "xyz"}
    pv = {c: peak(v[c]) for c in "xyz"}
    pw = {c: peak(w[c]) for c in "xyz"}
    load = run.col("car.F")
    fd = run.col("car.Fd")
    hub = run.col("tire.hub_fz")
    approach = t_csv < t_on if len(on) else np.ones_like(t_csv, bool)
    settled = approach & (t_csv > 0.5)  # after the start transient of the random road
    with np.errstate(invalid="ignore", divide="ignore"):
        m = {
            "t_on": t_on, "t_end": float(t_csv[-1]), "x_w_end": float(x_w[-1]),
            "particles": int(run.col("pavement.particles")[-1]),
            "bonds_end": int(run.col("pavement.bonds")[-1]),
            "bonds_start": int(run.col("pavement.bonds")[0]),
            "dt": float(run.col("pavement.dt")[-1]),
            "dem_steps": int(run.col("pavement.dem_steps")[-1]),
            "skipped_steps": int(run.col("pavement.skipped_steps")[-1]),
            "peak_v": {c: pv[c].tolist() for c in "xyz"},
            "peak_w": {c: pw[c].tolist() for c in "xyz"},
            "range_vz": [[float(v["z"][:, l].min()), float(v["z"][:, l].max())] for l in range(4)],
            "vz_over_vx": (pv["z"] / pv["x"]).tolist(),
            "vz_over_vy": (pv["z"] / pv["y"]).tolist(),
            "layer_ratio_v": (np.linalg.norm([pv[c] for c in "xyz"], axis=0)),
            "load_mean": float(load[settled].mean()), "load_std": float(load[settled].std()),
            "load_min": float(load[settled].min()), "load_max": float(load[settled].max()),
            "fd_rms": float(np.sqrt(np.mean(fd[settled] ** 2))),
            "hub_fz_on_specimen": float(hub[~approach].mean()) if np.any(~approach) else float("nan"),
            "peak_bottom_fz": float(np.max(np.abs(run.col("pavement.bottom_fz")))),
            "wall_s": run.wall, "cpu_s": run.cpu,
        }
    speed = m.pop("layer_ratio_v")
    m["peak_speed"] = speed.tolist()
    m["layer_ratios"] = (speed[:-1] / speed[1:]).tolist()
    st = run.summary.get("units", {}) if run.summary else {}
    m["unit_wall_s"] = {k: u.get("wall_s") for k, u in st.items()} if isinstance(st, dict) else {}
    return m


def statements(m):
    pv = {c: np.array(m["peak_v"][c]) for c in "xyz"}
    pw = {c: np.array(m["peak_w"][c]) for c in "xyz"}
    r = np.array(m["layer_ratios"])
    zx = np.array(m["vz_over_vx"])
    zy = np.array(m["vz_over_vy"])
    # Agreement: ratios within 20-25 % of the paper's range, magnitudes within a factor 2.
    rows = []

    def add(paper, ours, ok):
        rows.append((paper, ours, bool(ok)))

    add("the vertical velocity is the largest, the lateral the smallest (§5 (2))",
        "peak |v| upper layer: vertical " + f"{1e3 * pv['z'][0]:.3g}, longitudinal {1e3 * pv['x'][0]:.3g}, "
        f"lateral {1e3 * pv['y'][0]:.3g} mm/s", pv["z"][0] > pv["x"][0] > pv["y"][0])
    add("vertical velocity 2.3-2.8x the longitudinal (§5 (2))",
        " / ".join(f"{x:.2g}" for x in zx) + " (upper..base)", np.all((zx[:3] > 2.3 * 0.8) & (zx[:3] < 2.8 * 1.25)))
    add("vertical velocity 5-6x the lateral (§5 (2))",
        " / ".join(f"{x:.2g}" for x in zy) + " (upper..base)", np.all((zy[:3] > 5 * 0.8) & (zy[:3] < 6 * 1.25)))
    add("translational velocity: upper >> middle > lower > base (§5 (3), Figs. 13-15)",
        "peak speed ratios upper/middle, middle/lower, lower/base: " + " / ".join(f"{x:.2g}" for x in r),
        r[0] > 2 and r[1] > 1 and r[2] > 1)
    add("upper-layer vertical velocity -87.6 .. 60.7 mm/s, middle -12.2 .. 8.3, lower -4.35 .. 3.85 (§4.2)",
        "; ".join(f"{1e3 * lo:.3g} .. {1e3 * hi:.3g}" for lo, hi in m["range_vz"][:3]) + " mm/s",
        all(0.5 < 1e3 * lo / p[0] < 2 for (lo, _), p in zip(m["range_vz"][:3], PAPER_VZ)))
    add("lateral velocity of the upper layer 10-15x the middle layer's (§4.2, Fig. 13)",
        f"{pv['y'][0] / pv['y'][1]:.2g}x", 10 * 0.8 < pv["y"][0] / pv["y"][1] < 15 * 1.25)
    # Seed 001 does not say which horizontal axis is its X; seed 000 (same field) calls the
    # longitudinal axis y. Read here: the paper's Y = our x (longitudinal), X = our y.
    add("rotation fastest about the Y axis, slowest about Z (§5 (3); Y read as longitudinal)",
        "upper layer peak |w| about x (longitudinal) / y (lateral) / z: "
        f"{pw['x'][0]:.3g} / {pw['y'][0]:.3g} / {pw['z'][0]:.3g} rad/s",
        pw["x"][0] > pw["y"][0] > pw["z"][0])
    add("upper-layer rotation rates up to 0.3 rad/s about X, 0.87 about Y, 0.12 about Z (§4.3)",
        f"about lateral / longitudinal / z: {pw['y'][0]:.2g} / {pw['x'][0]:.2g} / {pw['z'][0]:.2g} rad/s",
        all(0.5 < a / b < 2 for a, b in [(pw["y"][0], 0.3), (pw["x"][0], 0.87), (pw["z"][0], 0.12)]))
    add("rotation rates of the upper layer much greater than the middle layer's (§5 (3))",
        f"{np.linalg.norm([pw[c][0] for c in 'xyz']) / np.linalg.norm([pw[c][1] for c in 'xyz']):.2g}x",
        np.linalg.norm([pw[c][0] for c in "xyz"]) > 2 * np.linalg.norm([pw[c][1] for c in "xyz"]))
    return rows


def plots(run, m, out):
    figs = []
    t_csv = run.col("time")
    fig, ax = plt.subplots(figsize=(10, 3.5))
    ax.plot(t_csv, run.col("car.F") / 1e3, lw=0.7, label="F = Mg + Fd (quarter car)")
    ax.plot(t_csv, run.col("tire.hub_fz") / 1e3, lw=0.7, alpha=0.7, label="FEM tire hub Fz")
    ax.axvline(m["t_on"], color="k", ls="--", lw=0.8, label="load reaches the specimen")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("kN")
    ax.set_title("Seed 001 Fig. 2 analogue: dynamic wheel load on the class-B road at 20 m/s")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig02_dynamic_load.png", dpi=120)
    plt.close(fig)
    figs.append("fig02_dynamic_load.png")

    t, f = run.fields()
    sel = t >= m["t_on"] - 1e-12
    x_rel = (SPEED * t[sel] - PROBE_X) * 1e3  # wheel centre past the probes [mm] (x_w = v t)
    for name, kind, comps, unit, scale in [
        ("fig13_15_velocities.png", "v", [("y", "lateral (Fig. 13)"), ("x", "longitudinal (Fig. 14)"),
                                          ("z", "vertical (Fig. 15)")], "mm/s", 1e3),
        ("fig16_18_rotations.png", "w", [("x", "about x, longitudinal (Fig. 16)"), ("y", "about y, lateral (Fig. 17)"),
                                         ("z", "about z (Fig. 18)")], "rad/s", 1.0)]:
        fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
        for ax, (c, title) in zip(axes, comps):
            a = f[f"pavement.probe_{kind}{c}"][sel]
            for l, lname in enumerate(LAYERS):
                ax.plot(x_rel, scale * a[:, l], lw=0.8, label=lname)
            ax.set_title(title, fontsize=10)
            ax.set_ylabel(unit)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, ncol=4)
        axes[-1].set_xlabel("wheel centre past the observation particles [mm]")
        fig.suptitle("Seed 001 analogue: observation particles at each layer's mid-depth")
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        figs.append(name)
    return figs


def report(out, m, rows, figs):
    lines = ["# Seed 001 reproduced by co-simulation", "",
             f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node()}.", "",
             "Scene `scenes/seed001_pass`: quarter car (5 kN static wheel load) on an ISO 8608 class-B road at "
             "20 m/s + FEM tire (185/65R15, 2.2 bar) + seed 001's layered DEM pavement 0.40 x 0.30 x 0.36 m "
             "(AC-13 4 cm / HMAC-20 6 cm / ATB-25 8 cm / base 18 cm, bonds per layer, balls of r = 5 mm: "
             "coarse-grained, seed 001's own balls are 1.18-15.75 mm), two-way coupled (Jacobi, 1e-4 s).", "",
             f"Dynamic load over the approach (t > 0.5 s): mean {m['load_mean']:.0f} N, std {m['load_std']:.0f} N, "
             f"range {m['load_min']:.0f} .. {m['load_max']:.0f} N (Fd rms {m['fd_rms']:.0f} N); mean hub Fz while "
             f"on the specimen {m['hub_fz_on_specimen']:.0f} N. The load reaches the specimen at t = "
             f"{m['t_on']:.4f} s; before that {m['skipped_steps']} DEM steps were skipped (specimen unloaded and "
             f"at rest), {m['dem_steps']} were taken (dt {m['dt']:.3g} s, {m['particles']} balls, bonds "
             f"{m['bonds_start']} -> {m['bonds_end']}). Wall {m['wall_s']:.0f} s, CPU {m['cpu_s']:.0f} s.", "",
             "## The paper's statements beside ours", "", "| statement (seed 001) | ours | agrees |", "|---|---|---|"]
    lines += [f"| {s} | {sl.md_cell(o)} | {'yes' if k else 'no'} |" for s, o, k in rows]
    lines += ["", "## Peak velocities and rotation rates of the observation particles", "",
              "| layer | lateral vy [mm/s] | longitudinal vx [mm/s] | vertical vz [mm/s] | wx [rad/s] | wy [rad/s] | "
              "wz [rad/s] |", "|---|---|---|---|---|---|---|"]
    for l, name in enumerate(LAYERS):
        lines.append(f"| {name} | {1e3 * m['peak_v']['y'][l]:.3g} | {1e3 * m['peak_v']['x'][l]:.3g} | "
                     f"{1e3 * m['peak_v']['z'][l]:.3g} | {m['peak_w']['x'][l]:.3g} | {m['peak_w']['y'][l]:.3g} | "
                     f"{m['peak_w']['z'][l]:.3g} |")
    lines += ["", "Seed 001 moved a rectangle of uniform pressure in steps (0.25 MPa, its Fig. 9); here the FEM "
              "tire rolls continuously with its own pressure distribution, and the layers' balls are larger "
              "(one r = 5 mm lattice for all layers), so the AC-13 layer is four balls thick."]
    sl.write_report(out, lines, figs)


def main():
    sl.reproduce("seed001", "quarter car on a class-B road at 20 m/s, FEM tire, layered DEM pavement",
                 ROOT / "scenes" / "seed001_pass", metrics, statements, plots, report, __doc__)


if __name__ == "__main__":
    main()
