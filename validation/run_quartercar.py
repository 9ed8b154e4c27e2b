"""Main job until the coupled scene lands: the quarter-car FMU on an ISO 8608
class-B road at 20 m/s, run through fmpy. Writes a CSV (with units in the header),
a PNG plot and a short summary with the measured RMS body acceleration beside the
frequency-response prediction sqrt(int |H(n)|^2 Gd(n) dn), computed here in numpy
independently of the Rust code (the ratio is statistical: ~10 % over 9 s of road).

Usage: python validation/run_quartercar.py --fmu dist/fmi3/fmu_quartercar.fmu --out results
"""

import argparse
import json
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402


def predicted_body_rms(v, road_class, n_min=0.011, n_max=2.83, m1=40.5, m2=345.0, ks=17e3, cs=1.5e3,
                       kt=192e3, ct=850.0):
    """sqrt(int |omega^2 Z2/Q|^2 Gd(n) dn) for the 2-DOF quarter car (seed 001 defaults)."""
    n = np.linspace(n_min, n_max, 20001)
    w = 2 * np.pi * n * v
    s, t = ks + 1j * w * cs, kt + 1j * w * ct
    a11, a12, a22 = -w ** 2 * m1 + s + t, -s, -w ** 2 * m2 + s
    z2 = -a12 * t / (a11 * a22 - a12 ** 2)
    gd = 16e-6 * 4.0 ** (road_class - 1) * (n / 0.1) ** -2.0
    return float(np.sqrt(np.trapezoid(np.abs(w ** 2 * z2) ** 2 * gd, n)))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fmu", required=True)
    ap.add_argument("--out", default="results")
    ap.add_argument("--stop", type=float, default=10.0, help="stop time [s]")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step [s]")
    ap.add_argument("--speed", type=float, default=20.0, help="vehicle speed [m/s]")
    ap.add_argument("--road-class", type=int, default=2, help="1..8 = ISO 8608 A..H (2 = B)")
    args = ap.parse_args()

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    md = read_model_description(args.fmu)
    units = {v.name: (v.unit or (v.declaredType.unit if v.declaredType else "") or "") for v in md.modelVariables}
    names = ["x", "q", "z1", "z2", "z1_dot", "z2_dot", "z1_ddot", "z2_ddot", "Fd", "F"]
    t0 = time.perf_counter()
    res = simulate_fmu(args.fmu, stop_time=args.stop, output_interval=args.step, output=names,
                       fmi_type="CoSimulation", start_values={"v": args.speed, "road_class": args.road_class})
    wall = time.perf_counter() - t0

    csv = out / "quartercar_classB_20ms.csv"
    header = ",".join(["time [s]"] + [f"{n} [{units.get(n, '')}]" for n in names])
    np.savetxt(csv, np.column_stack([res["time"]] + [res[n] for n in names]), delimiter=",", header=header,
               comments="", fmt="%.10e")

    settle = res["time"] >= 1.0  # skip the start transient
    summary = {
        "fmu": str(args.fmu),
        "road_class": args.road_class,
        "speed_m_s": args.speed,
        "stop_time_s": args.stop,
        "step_s": args.step,
        "wall_time_s": wall,
        "rms_body_acceleration_m_s2": float(np.sqrt(np.mean(res["z2_ddot"][settle] ** 2))),
        "predicted_rms_body_acceleration_m_s2": predicted_body_rms(args.speed, args.road_class),
        "rms_dynamic_load_N": float(np.sqrt(np.mean(res["Fd"][settle] ** 2))),
        "max_load_N": float(np.max(res["F"])),
        "min_load_N": float(np.min(res["F"])),
    }
    (out / "quartercar_summary.json").write_text(json.dumps(summary, indent=2))

    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(res["time"], res["q"] * 1e3, lw=0.7)
    ax[0].set_ylabel("road q [mm]")
    ax[1].plot(res["time"], res["z2_ddot"], lw=0.7, label="body")
    ax[1].plot(res["time"], res["z1_ddot"], lw=0.4, alpha=0.6, label="wheel")
    ax[1].set_ylabel("acceleration [m/s²]")
    ax[1].legend(loc="upper right")
    ax[2].plot(res["time"], res["F"] / 1e3, lw=0.7)
    ax[2].set_ylabel("tire load F = Mg + Fd [kN]")
    ax[2].set_xlabel("time [s]")
    fig.suptitle(f"Quarter car on ISO 8608 class {'ABCDEFGH'[args.road_class - 1]} road at {args.speed:g} m/s (fmpy, FMI 3)")
    fig.tight_layout()
    fig.savefig(out / "quartercar_classB_20ms.png", dpi=120)
    print(json.dumps(summary, indent=2))
    print(f"wrote {csv}, {out / 'quartercar_classB_20ms.png'}, {out / 'quartercar_summary.json'}")


if __name__ == "__main__":
    main()
