"""fmu_tire on its own through fmpy's low-level FMI 3 API: rolling at 20 m/s on a
rigid road, free rolling (drive_mode 0, no torque) and full braking (drive_mode 1,
slip k = -1). Prints the hub forces and writes the contact-pressure field at the end
of each run as results/tire_rolling_<case>.png (compare seed 000 Figs. 3-4).

Usage: python validation/examples/tire_rolling.py [--fmu dist/fmi3/fmu_tire.fmu] [--out results]
"""

import argparse
import pathlib
import shutil

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402


def run(fmu, md, unzipdir, case, drive_mode, slip, speed=20.0, hub_z=0.28, stop=0.03, h=1e-4):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=case)
    s.instantiate()
    s.setInt32([vr["drive_mode"]], [drive_mode])
    s.setFloat64([vr["speed"], vr["hub_z"], vr["slip"]], [speed, hub_z, slip])
    s.enterInitializationMode()
    s.exitInitializationMode()
    t = 0.0
    hist = []
    names = ["hub_fx", "hub_fz", "omega", "slip_out", "patch_length"]
    while t < stop - 1e-12:
        s.doStep(t, h)
        t += h
        hist.append([t] + s.getFloat64([vr[n] for n in names]))
    nx = s.getUInt64([vr["grid_nx"]])[0]
    ny = s.getUInt64([vr["grid_ny"]])[0]
    fz = np.array(s.getFloat64([vr["Fz"]], nValues=nx * ny)).reshape(ny, nx)
    fx = np.array(s.getFloat64([vr["Fx"]], nValues=nx * ny)).reshape(ny, nx)
    s.terminate()
    s.freeInstance()
    last = hist[-1]
    print(f"{case:12s}: hub Fx = {last[1]:8.1f} N, Fz = {last[2]:7.1f} N, Fx/Fz = {last[1] / last[2]:+.3f}, "
          f"omega = {last[3]:.2f} rad/s, slip = {last[4]:+.3f}")
    return np.array(hist), fz, fx


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fmu", default="dist/fmi3/fmu_tire.fmu")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    md = read_model_description(args.fmu)
    unzipdir = extract(args.fmu)
    try:
        for case, mode, slip in [("free_rolling", 0, 0.0), ("braking", 1, -1.0)]:
            _, fz, fx = run(args.fmu, md, unzipdir, case, mode, slip)
            fig, ax = plt.subplots(1, 2, figsize=(10, 4))
            area = 0.005 * 0.005
            for a, f, title in [(ax[0], -fz / area / 1e3, "vertical stress [kPa]"),
                                (ax[1], fx / area / 1e3, "longitudinal stress [kPa]")]:
                im = a.imshow(f, origin="lower", extent=[-0.2, 0.2, -0.1, 0.1], aspect="equal")
                a.set_title(f"{case}: {title}")
                a.set_xlabel("x [m]")
                a.set_ylabel("y [m]")
                fig.colorbar(im, ax=a, shrink=0.8)
            fig.tight_layout()
            fig.savefig(out / f"tire_rolling_{case}.png", dpi=110)
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    main()
