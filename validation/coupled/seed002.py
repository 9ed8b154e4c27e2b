"""Seed 002 reproduced: the standard axle load on three asphalt layers (issue 7, scene 3).

scenes/seed002_plate: 0.7 MPa on the quarter of a 19 cm square plate over seed 002's
AC-13 / AC-20 / AC-25 layers (2 mm balls, coarse aggregates as bonded clusters settled into a
skeleton, 110x the mastic's stiffness as seed 002's Table 3, air voids),
run to equilibrium through the Rust master (pavement FMU alone). From the final state the
contact forces are split as seed 002 splits them: per layer and phase pair (in mastic,
between coarse aggregate and mastic, in coarse aggregates), normal and tangential, with
maxima (Table 4), per-decade histograms (Fig. 5), count and force shares (Fig. 6) and
means (Fig. 7). Writes, under --out/seed002:

  results.csv, fields.bin, summary.json   the master's results
  fig05_histograms.png, fig06_shares.png, fig07_means.png
  report.md, metrics.json                 tables beside the paper's statements

Bonds inside one coarse aggregate (a rigid clump in seed 002's PFC model, so no contact
there) are left out of every statistic and counted apart.

Usage: python validation/coupled/seed002.py --master target/release/master --out results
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
LAYERS = ["upper (AC-13)", "middle (AC-20)", "lower (AC-25)"]
PAIRS = ["mastic", "coarse-mastic", "coarse"]  # phase pairs 0-0, 0-1, 1-1 of the FMU
N_PAIRS = 6  # the FMU's pair slots per layer
DECADES = 8  # the FMU's histogram decades per layer, [1e-4 * 10^k, 1e-4 * 10^(k+1)) N
# Seed 002 Table 4: maximum contact force per layer [N], normal then tangential, for
# mastic, coarse-mastic, coarse.
TABLE4_NORMAL = [[14.9, 32.6, 378.0], [10.8, 18.3, 282.0], [7.06, 17.0, 280.0]]
TABLE4_TANGENTIAL = [[3.34, 5.13, 121.0], [2.1, 4.99, 106.0], [1.87, 2.67, 113.0]]
# Seed 002 Fig. 6 (text): coarse aggregates' share of the normal / tangential force sums.
FIG6_COARSE_NORMAL_SHARE = [0.43, 0.64, 0.75]
FIG6_COARSE_TANGENTIAL_SHARE = [0.64, 0.78, 0.84]


def last(fields, name, shape):
    return fields[f"pavement.{name}"][-1].reshape(shape)


def metrics(run):
    t, f = run.fields()
    n = last(f, "layer_pair_contacts", (4, N_PAIRS))[:3, :3]
    fn_sum = last(f, "layer_pair_fn_sum", (4, N_PAIRS))[:3, :3]
    ft_sum = last(f, "layer_pair_ft_sum", (4, N_PAIRS))[:3, :3]
    fn_max = last(f, "layer_pair_fn_max", (4, N_PAIRS))[:3, :3]
    ft_max = last(f, "layer_pair_ft_max", (4, N_PAIRS))[:3, :3]
    hn = last(f, "layer_fn_histogram", (4, DECADES))[:3]
    ht = last(f, "layer_ft_histogram", (4, DECADES))[:3]
    internal = last(f, "layer_internal_bonds", (4,))[:3]
    # the other reading of "in coarse aggregates": seed 002's aggregates as bonded ball
    # clusters, whose inner bonds would count as contacts in coarse aggregates
    internal_fn = last(f, "layer_internal_fn_sum", (4,))[:3] if "pavement.layer_internal_fn_sum" in f else None
    total = n.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_n = np.where(n > 0, fn_sum / n, 0.0)
        mean_t = np.where(n > 0, ft_sum / n, 0.0)
    applied = run.col("pavement.applied_fz")
    bottom = run.col("pavement.bottom_fz")
    uz = run.col("pavement.tracked_uz")
    # equilibrium: the bottom force settles to load + weight; how much it still moved over
    # the last quarter of the run
    q = max(1, len(bottom) // 4)
    drift = float(np.ptp(bottom[-q:]) / abs(bottom[-1])) if bottom[-1] else float("nan")
    return {
        "t_end": float(t[-1]),
        "particles": int(run.col("pavement.particles")[-1]),
        "bonds": int(run.col("pavement.bonds")[-1]),
        "dt": float(run.col("pavement.dt")[-1]),
        "dem_steps": int(run.col("pavement.dem_steps")[-1]),
        "applied_fz": float(applied[-1]),
        "bottom_fz": float(bottom[-1]),
        "bottom_drift_last_quarter": drift,
        "tracked_uz": float(uz[-1]),
        "contacts": n.tolist(), "internal_bonds": internal.tolist(),
        "count_share": (n / total[:, None]).tolist(),
        "normal_share": (fn_sum / fn_sum.sum(axis=1)[:, None]).tolist(),
        "normal_share_with_internal": None if internal_fn is None else
        ((fn_sum[:, 2] + internal_fn) / (fn_sum.sum(axis=1) + internal_fn)).tolist(),
        "tangential_share": (ft_sum / ft_sum.sum(axis=1)[:, None]).tolist(),
        "mean_normal": mean_n.tolist(), "mean_tangential": mean_t.tolist(),
        "max_normal": fn_max.tolist(), "max_tangential": ft_max.tolist(),
        "normal_histogram": hn.tolist(), "tangential_histogram": ht.tolist(),
        "normal_above_10N": (hn[:, 5:].sum(axis=1) / total).tolist(),
        "tangential_above_10N": (ht[:, 5:].sum(axis=1) / total).tolist(),
        "normal_0p01_to_1N": (hn[:, 2:4].sum(axis=1) / total).tolist(),
        "wall_s": run.wall, "cpu_s": run.cpu,
    }


def rng(xs, fmt="{:.2g}"):
    return f"{fmt.format(min(xs))}-{fmt.format(max(xs))}"


def statements(m):
    cs = np.array(m["count_share"])
    ns = np.array(m["normal_share"])[:, 2]
    ts = np.array(m["tangential_share"])[:, 2]
    mn = np.array(m["mean_normal"])
    mt = np.array(m["mean_tangential"])
    xn = np.array(m["max_normal"])
    a10 = np.array(m["normal_above_10N"])
    t10 = np.array(m["tangential_above_10N"])
    mid = np.array(m["normal_0p01_to_1N"])
    # Agreement: shares within 10 (counts) or 15 (force sums) percentage points, magnitudes
    # within a factor 2 of the paper's value or range.
    rows = []

    def add(paper, ours, ok):
        rows.append((paper, ours, bool(ok)))

    add("contacts in mastic about 50 %, coarse-mastic about 40 %, coarse about 10 % (Fig. 6)",
        "mastic " + rng(100 * cs[:, 0], "{:.0f}") + " %, coarse-mastic " + rng(100 * cs[:, 1], "{:.0f}")
        + " %, coarse " + rng(100 * cs[:, 2], "{:.1f}") + " % (upper..lower)",
        np.all(abs(cs[:, 0] - 0.5) < 0.1) and np.all(abs(cs[:, 1] - 0.4) < 0.1)
        and np.all((cs[:, 2] > 0.05) & (cs[:, 2] < 0.2)))
    wi = m.get("normal_share_with_internal")
    add("coarse aggregates carry 43 / 64 / 75 % of the normal force sum (upper / middle / lower, Fig. 6)",
        " / ".join(f"{100 * x:.0f}" for x in ns) + " %" + ("" if wi is None else
        " (" + " / ".join(f"{100 * x:.0f}" for x in wi) + " % with the bonds inside aggregates counted)"),
        np.all(abs(ns - FIG6_COARSE_NORMAL_SHARE) < 0.15))
    add("coarse aggregates carry 64 / 78 / 84 % of the tangential force sum (Fig. 6)",
        " / ".join(f"{100 * x:.0f}" for x in ts) + " %",
        np.all(abs(ts - FIG6_COARSE_TANGENTIAL_SHARE) < 0.15))
    add("the coarse share of the normal force grows with depth (AC-13 suspended-dense, Fig. 6)",
        " < ".join(f"{100 * x:.0f} %" for x in ns), ns[0] < ns[1] < ns[2])
    add("mean normal force in coarse aggregates about 5 N in every layer (Fig. 7)",
        " / ".join(f"{x:.2g}" for x in mn[:, 2]) + " N", np.all((mn[:, 2] > 2.5) & (mn[:, 2] < 10)))
    add("mean normal force coarse-mastic 0.2-0.7 N, in mastic 0.1-0.5 N (Fig. 7)",
        f"coarse-mastic {rng(mn[:, 1])} N, mastic {rng(mn[:, 0])} N",
        np.all((mn[:, 1] > 0.1) & (mn[:, 1] < 1.4)) and np.all((mn[:, 0] > 0.05) & (mn[:, 0] < 1.0)))
    add("mean tangential force in coarse aggregates about 2 N, coarse-mastic 0.05-0.15 N, mastic 0.03-0.07 N (Fig. 7)",
        f"coarse {rng(mt[:, 2])} N, coarse-mastic {rng(mt[:, 1])} N, mastic {rng(mt[:, 0])} N",
        np.all((mt[:, 2] > 1) & (mt[:, 2] < 4)) and np.all((mt[:, 1] > 0.025) & (mt[:, 1] < 0.3))
        and np.all((mt[:, 0] > 0.015) & (mt[:, 0] < 0.14)))
    add("coarse aggregates bear most of the load: their mean forces are much larger than the others' (Fig. 7)",
        "coarse / mastic mean normal force " + " / ".join(f"{a / b:.1f}x" for a, b in zip(mn[:, 2], mn[:, 0])),
        np.all(mn[:, 2] > 3 * mn[:, 0]))
    add("maximum normal force in coarse aggregates 378 N upper, about 280 N middle and lower (Table 4)",
        " / ".join(f"{x:.0f}" for x in xn[:, 2]) + " N",
        np.all(abs(xn[:, 2] / np.array(TABLE4_NORMAL)[:, 2] - 1) < 0.5))
    add("maximum normal force in mastic and coarse-mastic an order of magnitude below that in coarse (Table 4)",
        "coarse / coarse-mastic " + " / ".join(f"{a / b:.1f}x" for a, b in zip(xn[:, 2], xn[:, 1])),
        np.all(xn[:, 2] > 5 * xn[:, 1]))
    add("1.0-1.4 % of the normal forces exceed 10 N (Fig. 5)", rng(100 * a10) + " %",
        np.all((a10 > 0.005) & (a10 < 0.03)))
    add("0.4-0.6 % of the tangential forces exceed 10 N (Fig. 5)", rng(100 * t10) + " %",
        np.all((t10 > 0.002) & (t10 < 0.012)))
    add("more than 75 % of the normal forces in (0.01 N, 1 N] in the middle and lower layers (Fig. 5)",
        " / ".join(f"{100 * x:.0f}" for x in mid) + " % (upper / middle / lower)", np.all(mid[1:] > 0.75))
    return rows


def plots(run, m, out):
    figs = []
    edges = [f"1e{k - 4}" for k in range(DECADES + 1)]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharey="row")
    for row, (key, label) in enumerate([("normal_histogram", "normal"), ("tangential_histogram", "tangential")]):
        for l, name in enumerate(LAYERS):
            h = np.array(m[key][l])
            ax = axes[row, l]
            ax.bar(range(DECADES), 100 * h / max(h.sum(), 1), color="tab:blue" if row == 0 else "tab:orange")
            ax.set_xticks(range(DECADES), [f"{edges[k]}-\n{edges[k + 1]}" for k in range(DECADES)], fontsize=7)
            ax.set_title(f"{name}: {label}")
            if l == 0:
                ax.set_ylabel("share of contacts [%]")
    fig.suptitle("Seed 002 Fig. 5 analogue: contact forces per decade [N] in each layer")
    fig.tight_layout()
    fig.savefig(out / "fig05_histograms.png", dpi=120)
    plt.close(fig)
    figs.append("fig05_histograms.png")

    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    x = np.arange(3)
    for ax, (key, title) in zip(axes, [("count_share", "number of contacts"), ("normal_share", "sum of normal forces"),
                                       ("tangential_share", "sum of tangential forces")]):
        s = np.array(m[key])
        bottom = np.zeros(3)
        for k, pair in enumerate(PAIRS):
            ax.bar(x, 100 * s[:, k], bottom=bottom, label=pair)
            bottom += 100 * s[:, k]
        ax.set_xticks(x, ["upper", "middle", "lower"])
        ax.set_title(title)
    axes[0].set_ylabel("share [%]")
    axes[1].plot(x, 100 * (1 - np.array(FIG6_COARSE_NORMAL_SHARE)), "k_", ms=30, mew=2, label="seed 002: coarse above")
    axes[2].plot(x, 100 * (1 - np.array(FIG6_COARSE_TANGENTIAL_SHARE)), "k_", ms=30, mew=2)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("Seed 002 Fig. 6 analogue: shares by phase pair")
    fig.tight_layout()
    fig.savefig(out / "fig06_shares.png", dpi=120)
    plt.close(fig)
    figs.append("fig06_shares.png")

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, (key, title) in zip(axes, [("mean_normal", "mean normal force"), ("mean_tangential", "mean tangential force")]):
        s = np.array(m[key])
        for k, pair in enumerate(PAIRS):
            ax.bar(x + 0.27 * (k - 1), s[:, k], width=0.27, label=pair)
        ax.set_xticks(x, ["upper", "middle", "lower"])
        ax.set_yscale("log")
        ax.set_ylabel("N")
        ax.set_title(title)
    axes[0].axhline(5.0, color="k", ls="--", lw=1, label="seed 002: coarse about 5 N")
    axes[1].axhline(2.0, color="k", ls="--", lw=1, label="seed 002: coarse about 2 N")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.suptitle("Seed 002 Fig. 7 analogue: mean contact forces")
    fig.tight_layout()
    fig.savefig(out / "fig07_means.png", dpi=120)
    plt.close(fig)
    figs.append("fig07_means.png")
    return figs


def report(out, m, rows, figs):
    lines = ["# Seed 002 reproduced: standard axle load on three asphalt layers", "",
             f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node()}.", "",
             "Scene `scenes/seed002_plate` (pavement FMU alone through the master): 0.7 MPa on the quarter "
             "0.096 x 0.096 m of the plate in the corner of a 0.20 x 0.16 x 0.18 m quarter model with frictionless "
             "walls (symmetry planes), AC-13 4 cm / AC-20 6 cm / AC-25 8 cm, r = 2 mm balls as in seed 002, "
             "11.2 N per loaded ball, PFC local damping 0.7, run to equilibrium.", "",
             f"{m['particles']} balls, {m['bonds']} bonds, dt {m['dt']:.3g} s, {m['dem_steps']} DEM steps to "
             f"t = {m['t_end'] * 1e3:.1f} ms; applied {m['applied_fz']:.0f} N, bottom force {m['bottom_fz']:.0f} N "
             f"(load + weight; it moved by {100 * m['bottom_drift_last_quarter']:.2f} % over the last quarter of "
             f"the run); wall {m['wall_s']:.0f} s, CPU {m['cpu_s']:.0f} s.", "",
             "## The paper's statements beside ours", "", "| statement (seed 002) | ours | agrees |", "|---|---|---|"]
    lines += [f"| {s} | {sl.md_cell(o)} | {'yes' if k else 'no'} |" for s, o, k in rows]
    lines += ["", "## Table 4: maximum contact force per layer [N] (ours / seed 002)", "",
              "| layer | normal, mastic | normal, coarse-mastic | normal, coarse | tangential, mastic | "
              "tangential, coarse-mastic | tangential, coarse |", "|---|---|---|---|---|---|---|"]
    for l, name in enumerate(LAYERS):
        cells = [f"{m['max_normal'][l][k]:.3g} / {TABLE4_NORMAL[l][k]:.3g}" for k in range(3)]
        cells += [f"{m['max_tangential'][l][k]:.3g} / {TABLE4_TANGENTIAL[l][k]:.3g}" for k in range(3)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "## Contacts per layer", "", "| layer | mastic | coarse-mastic | coarse | bonds inside aggregates "
              "(left out) | mean normal [N] mastic / c-m / coarse |", "|---|---|---|---|---|---|"]
    for l, name in enumerate(LAYERS):
        c = m["contacts"][l]
        mn = m["mean_normal"][l]
        lines.append(f"| {name} | {c[0]:.0f} | {c[1]:.0f} | {c[2]:.0f} | {m['internal_bonds'][l]:.0f} | "
                     f"{mn[0]:.3g} / {mn[1]:.3g} / {mn[2]:.3g} |")
    lines += ["", "Differences of the model from seed 002's, which bear on these numbers: the aggregates are "
              "clusters of lattice balls bonded stiffly (aggregate_ratio x the mastic: 110 in the scene, Table 3) and "
              "settled into a skeleton (each moved down until it rests on another or on its layer's floor) instead "
              "of rigid clumps of overlapping balls compacted in PFC, on a simple-cubic lattice (each ball has at most 6 bonded neighbours, so a coarse aggregate "
              "touches its neighbours through a few lattice faces); the loaded balls are free to move sideways "
              "(seed 002 fixes their x and y velocities); the quarter model is 0.20 x 0.16 m instead of "
              "seed 002's load-spread size (the 0.16 m wall mirrors the twin wheel at 0.32 m)."]
    sl.write_report(out, lines, figs)


def main():
    sl.reproduce("seed002", "static standard axle load on the three-layer specimen (pavement FMU alone)",
                 ROOT / "scenes" / "seed002_plate", metrics, statements, plots, report, __doc__)


if __name__ == "__main__":
    main()
