"""The same scene (two-mass oscillator, FMI 2.0 FMUs, Jacobi with zero-order hold)
timed in this master, libcosimpy and fmpy.ssp, printed side by side as ratios.

    python validation/master/bench_peers.py [FIXTURE_DIR] [STEPS]"""
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import build

STEP = 1e-4


def time_master(exe, scene, out, stop):
    t0 = time.perf_counter()
    subprocess.run([str(exe), "run", "--quiet", "--stop-time", str(stop), "--step", str(STEP),
                    "--record", "mass1.x mass2.x mass2.Fc", "--out", str(out), str(scene)],
                   check=True, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    s = json.loads((out / "summary.json").read_text())
    return wall, s["wall_time_s"]["total"], s["wall_time_s"]["master"]


def time_libcosim(scene, stop):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    t0 = time.perf_counter()
    ex = CosimExecution.from_ssp_file(str(scene), step_size=int(round(STEP * 1e9)))
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    for inst, vr in [("mass1", 8), ("mass2", 8), ("mass2", 10)]:
        obs.start_time_series(ex.slave_index_from_instance_name(inst), value_reference=vr,
                              variable_type=CosimVariableType.REAL)
    t1 = time.perf_counter()
    ex.simulate_until(target_time=int(round(stop * 1e9)))
    t2 = time.perf_counter()
    return t2 - t0, t2 - t1


def time_fmpy_ssp(ssp, stop):
    from fmpy.ssp.simulation import simulate_ssp
    t0 = time.perf_counter()
    simulate_ssp(str(ssp), stop_time=stop, step_size=STEP)
    return time.perf_counter() - t0


def main():
    fx = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="master-bench-"))
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 100_000
    stop = steps * STEP
    exe = build(fx)
    rows = []
    wall, inproc, master = time_master(exe, fx / "osc", fx / "bench_out", stop)
    rows.append(("this master (CLI, incl. start-up)", wall))
    rows.append(("this master (run loop)", inproc))
    try:
        lw, lrun = time_libcosim(fx / "osc", stop)
        rows.append(("libcosimpy 0.0.6 (incl. setup)", lw))
        rows.append(("libcosimpy 0.0.6 (simulate_until)", lrun))
    except Exception as e:  # noqa: BLE001
        rows.append((f"libcosimpy: failed ({e})", float("nan")))
    try:
        rows.append(("fmpy 0.3.32 fmpy.ssp.simulate_ssp", time_fmpy_ssp(fx / "osc.ssp", stop)))
    except Exception as e:  # noqa: BLE001
        rows.append((f"fmpy.ssp: cannot run this scene ({type(e).__name__}: {e})", float("nan")))
    ref = inproc
    print(f"two-mass oscillator, {steps} macro steps of {STEP} s, 2 FMI 2.0 FMUs, 3 recorded signals")
    print(f"{'tool':<60} {'wall [s]':>10} {'ratio to master run loop':>26}")
    for name, t in rows:
        print(f"{name:<60} {t:>10.4f} {t / ref:>26.1f}")
    print(f"(master's own share of its run loop: {master:.4f} s = {master / steps * 1e6:.2f} µs per step)")


if __name__ == "__main__":
    main()
