"""Sleeping particles on a long track: the speed-up and the error it costs (issues 5, 7).

The seed 000 layer (0.3 m) is woken whole by a pass within a millisecond, so sleeping
buys nothing there (pavement/README.md). It pays where most of a specimen is far from the
load: this runs the DEM layer alone (scenes/pavement_moving_patch: 0.7 MPa rectangle
0.12 x 0.06 m at 30 m/s, gravity on, settled specimen) on a track of --length metres,
with all particles active and with sleeping at the engine's default thresholds
(1e-5 m/s, 0.1 m/s^2) and at loose ones, and reports per run the pavement's time, the
mean number of particles awake, and the differences against the all-active run: bottom
force history (max |dFz| / peak Fz), tracked surface particle (max |du_z| / peak |u_z|).

Usage: python validation/coupled/sleep_track.py --master target/release/master --out results
       [--length 1.2] [--stop 0.03] [--reuse]
Writes <out>/sleep_track/{report.md, sleep_track.json}.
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
RECORD = ("pavement.bottom_fz pavement.tracked_uz pavement.asleep pavement.particles pavement.dt "
          "pavement.time_forces pavement.time_integration pavement.time_neighbor_search "
          "pavement.time_contact_detection")
CASES = {
    "all active": [("pavement.sleep", "false")],
    "sleeping, engine defaults": [("pavement.sleep", "true")],
    "sleeping, 1e-4 m/s": [("pavement.sleep", "true"), ("pavement.sleep_speed", 1e-4)],
    "sleeping, loose (1e-3 m/s, 30 m/s^2)": [("pavement.sleep", "true"), ("pavement.sleep_speed", 1e-3),
                                             ("pavement.sleep_accel", 30.0)],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--master", required=True)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "pavement_moving_patch"))
    ap.add_argument("--out", default="results")
    ap.add_argument("--length", type=float, default=1.2, help="track length [m] (seed 000: 0.3)")
    ap.add_argument("--stop", type=float, default=0.03, help="simulated time [s]")
    ap.add_argument("--reuse", action="store_true", help="read completed runs of identical commands")
    ap.add_argument("--settle", type=float, default=0.0,
                    help="settle the specimen under gravity with local damping for this long first "
                         "(pavement.settle_time) [s]; without it the bonded layer rings at mm/s unloaded")
    a = ap.parse_args()
    out = Path(a.out) / ("sleep_track" + (f"_settled{a.settle:g}" if a.settle > 0 else ""))
    out.mkdir(parents=True, exist_ok=True)
    common = [("pavement.length", a.length)] + ([("pavement.settle_time", a.settle)] if a.settle > 0 else [])
    # generate and cache the specimen first, so that no timed run pays for it
    sl.run_master(a.master, a.scene, out / "warm-up", common, ["--stop-time", 1e-4], reuse=a.reuse)
    runs = {}
    for name, sets in CASES.items():
        print(f"{name} ...", flush=True)
        slug = "".join(c if c.isalnum() or c in "-." else "_" for c in name)
        r = sl.run_master(a.master, a.scene, out / slug,
                          common + sets, ["--stop-time", a.stop, "--record", RECORD], reuse=a.reuse)
        if not r.ok:
            print(f"  FAILED: {sl.last_line(r.message)}", flush=True)
            return 1
        runs[name] = r
    base = runs["all active"]
    t0, fz0, uz0 = base.col("time"), -base.col("pavement.bottom_fz"), base.col("pavement.tracked_uz")
    res = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.node(),
           "length": a.length, "stop": a.stop, "runs": {}}
    md = [f"# Sleeping on a {a.length:g} m track ({res['date']}, {res['machine']})", "",
          f"DEM layer alone, moving 0.7 MPa patch at 30 m/s, {a.stop * 1e3:g} ms, "
          + (f"settled {a.settle * 1e3:g} ms under gravity with local damping first, " if a.settle > 0 else "") +
          f"{int(base.col('pavement.particles')[-1])} particles, dt {base.col('pavement.dt')[-1]:.3g} s.", "",
          "| run | pavement wall [s] | DEM sub-steps [s] | CPU [s] | awake (mean) | max ΔFz / peak Fz | max Δu_z / peak u_z |",
          "|---|---|---|---|---|---|---|"]
    for name, r in runs.items():
        n = r.col("pavement.particles")
        awake = float(np.mean(n - r.col("pavement.asleep")))
        stages = sum(r.col(f"pavement.time_{k}")[-1] for k in
                     ("forces", "integration", "neighbor_search", "contact_detection"))
        dfz = float(np.max(np.abs(sl.resample(r.col("time"), -r.col("pavement.bottom_fz"), t0) - fz0)) / np.max(fz0))
        duz = float(np.max(np.abs(sl.resample(r.col("time"), r.col("pavement.tracked_uz"), t0) - uz0))
                    / np.max(np.abs(uz0)))
        pave = r.summary["wall_time_s"]["units"]["pavement"]
        res["runs"][name] = {"pavement_wall": pave, "dem_stepping": float(stages), "cpu": r.cpu, "awake_mean": awake,
                             "d_fz_rel": dfz, "d_uz_rel": duz}
        md.append(f"| {name} | {pave:.1f} | {stages:.1f} | {r.cpu:.1f} | {awake:.0f} | {dfz:.2e} | {duz:.2e} |")
    b = res["runs"]["all active"]
    for name, x in res["runs"].items():
        if name != "all active":
            md.append(f"\n{name}: {b['dem_stepping'] / x['dem_stepping']:.2f}x faster DEM sub-stepping, "
                      f"{b['pavement_wall'] / x['pavement_wall']:.2f}x the pavement's time.")
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "sleep_track.json").write_text(json.dumps(res, indent=1))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
