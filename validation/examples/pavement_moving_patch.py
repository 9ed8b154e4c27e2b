"""fmu_pavement_dem on its own through fmpy: seed 000's wearing layer under a moving
rectangular pressure patch (a tire-like load) for one pass, printing the bottom force
history (seed 000 Fig. 10), the tracked surface particle's displacement (Fig. 12), and
the cost per particle-step.

Usage: python validation/examples/pavement_moving_patch.py [--speed 30] [--out results]
"""

import argparse
import pathlib
import time

import numpy as np
from fmpy import simulate_fmu


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fmu", default="dist/fmi3/fmu_pavement_dem.fmu")
    ap.add_argument("--out", default="results")
    ap.add_argument("--speed", type=float, default=30.0)
    ap.add_argument("--pressure", type=float, default=0.7e6, help="patch pressure [Pa]")
    ap.add_argument("--step", type=float, default=2.5e-4, help="communication step [s]")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    length, patch = 0.3, 0.16
    x0 = -patch / 2
    stop = (length + patch) / args.speed
    names = ["bottom_fx", "bottom_fy", "bottom_fz", "applied_fz", "tracked_ux", "tracked_uz", "particles", "dt"]
    t0 = time.perf_counter()
    r = simulate_fmu(args.fmu, stop_time=stop, output_interval=args.step, fmi_type="CoSimulation",
                     start_values={"load_mode": 2, "load_pressure": args.pressure, "load_length": patch,
                                   "load_width": 0.13, "load_speed": args.speed, "load_x0": x0},
                     output=names)
    wall = time.perf_counter() - t0
    n, dt = int(r["particles"][-1]), float(r["dt"][-1])
    steps = stop / dt
    np.savetxt(out / f"pavement_moving_patch_{args.speed:g}ms.csv", np.column_stack([r["time"]] + [r[k] for k in names]),
               delimiter=",", comments="", header="time [s]," + ",".join(names))
    i = int(np.argmin(r["bottom_fz"]))
    print(f"{n} particles, dt = {dt:.3g} s, {steps:.0f} DEM steps for {stop * 1e3:.1f} ms: wall {wall:.1f} s "
          f"(including the specimen generation on a first run) = {wall / (steps * n):.3g} s per particle-step")
    print(f"peak bottom Fz = {r['bottom_fz'][i]:.0f} N at t = {r['time'][i] * 1e3:.2f} ms "
          f"(applied then {r['applied_fz'][i]:.0f} N); final tracked displacement "
          f"ux = {r['tracked_ux'][-1] * 1e3:.3f} mm, uz = {r['tracked_uz'][-1] * 1e3:.3f} mm")


if __name__ == "__main__":
    main()
