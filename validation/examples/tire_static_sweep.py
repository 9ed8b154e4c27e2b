"""fmu_tire on its own through fmpy: a static load sweep on a rigid flat road.

For each hub height the FMU's initialization computes the static equilibrium; the
hub force over the deflection gives the vertical stiffness, compared with seed 001's
192 kN/m. Writes results/tire_static_sweep.csv and .png.

Usage: python validation/examples/tire_static_sweep.py [--fmu dist/fmi3/fmu_tire.fmu] [--out results]
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fmu", default="dist/fmi3/fmu_tire.fmu")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    radius = 0.311
    rows = []
    for hub_z in np.linspace(0.300, 0.276, 7):
        r = simulate_fmu(args.fmu, stop_time=1e-4, output_interval=1e-4, fmi_type="CoSimulation",
                         start_values={"hub_z": hub_z, "speed": 0.0},
                         output=["hub_fz", "patch_length", "patch_width", "peak_pressure", "mean_pressure"])
        first = r[0]
        rows.append((radius - hub_z, first["hub_fz"], first["patch_length"], first["patch_width"],
                     first["peak_pressure"], first["mean_pressure"]))
        print(f"deflection {1e3 * (radius - hub_z):5.1f} mm: Fz = {first['hub_fz']:7.1f} N, "
              f"patch {1e3 * first['patch_length']:.0f} x {1e3 * first['patch_width']:.0f} mm")
    a = np.array(rows)
    np.savetxt(out / "tire_static_sweep.csv", a, delimiter=",", comments="",
               header="deflection [m],hub_fz [N],patch_length [m],patch_width [m],peak_pressure [Pa],mean_pressure [Pa]")
    # Secant stiffness around 5 kN.
    k = np.gradient(a[:, 1], a[:, 0])
    i5 = int(np.argmin(np.abs(a[:, 1] - 5000.0)))
    print(f"vertical stiffness near {a[i5, 1]:.0f} N: {k[i5] / 1e3:.1f} kN/m (seed 001: 192 kN/m)")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(a[:, 0] * 1e3, a[:, 1] / 1e3, "o-", label="fmu_tire")
    ax.plot(a[:, 0] * 1e3, 192.0 * a[:, 0], "--", label="192 kN/m (seed 001)")
    ax.set_xlabel("deflection [mm]")
    ax.set_ylabel("hub force Fz [kN]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "tire_static_sweep.png", dpi=120)


if __name__ == "__main__":
    main()
