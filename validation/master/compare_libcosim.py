"""The same SSP scene (FMI 2.0 FMUs, an .ssv parameter file, a LinearTransformation) run
by this master and by libcosim (libcosimpy): Jacobi with zero-order hold must agree to
1e-12. Single-FMU runs must agree with fmpy.simulate_fmu.

    python validation/master/compare_libcosim.py [FIXTURE_DIR]
Exit code 0 when every comparison passes."""
import sys
import tempfile
from pathlib import Path

import numpy as np
from common import build, run_master

TOL = 1e-12


def libcosim_run(scene: Path, step: float, stop: float, signals):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_ssp_file(str(scene), step_size=int(round(step * 1e9)))  # ns
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    idx = {}
    for inst, vr in signals:
        s = ex.slave_index_from_instance_name(inst)
        idx[(inst, vr)] = s
        obs.start_time_series(s, value_reference=vr, variable_type=CosimVariableType.REAL)
    n = int(round(stop / step))
    ex.simulate_until(target_time=int(round(stop * 1e9)))
    out = {}
    for (inst, vr), s in idx.items():
        # libcosimpy 0.0.6 returns (times in ns, step numbers, values)
        times_ns, _steps, vals = obs.time_series_real_samples(s, vr, from_step=0, sample_count=n + 1)
        out[(inst, vr)] = (np.array(times_ns, dtype=float) * 1e-9, np.array(vals, dtype=float))
    return out


def main() -> int:
    fx = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="master-val-"))
    exe = build(fx)
    ok = True
    # --- two-mass scene: master vs libcosim --------------------------------------
    m = run_master(exe, fx / "osc", fx / "out_osc")
    t = np.array(m["time"])
    sigs = {("mass1", 8): "mass1.x", ("mass2", 8): "mass2.x", ("mass2", 10): "mass2.Fc"}
    lc = libcosim_run(fx / "osc", 1e-3, 1.0, list(sigs))
    print(f"{'signal':<10} {'samples':>8} {'max |master - libcosim|':>24}   (pass: <= 1e-12 max(1, max|y|))")
    for key, name in sigs.items():
        lt, lv = lc[key]
        mv = np.array(m[name])
        # align on time (libcosim's series starts at its first recorded step)
        common = [i for i, tt in enumerate(t) if np.any(np.abs(lt - tt) < 1e-9)]
        li = [int(np.argmin(np.abs(lt - t[i]))) for i in common]
        d = np.max(np.abs(mv[common] - lv[li])) if common else np.inf
        scale = max(1.0, np.max(np.abs(lv)))
        print(f"{name:<10} {len(common):>8} {d:>24.3e}   (relative to max |y| = {scale:.3g}: {d / scale:.2e})")
        ok &= len(common) >= 999 and d <= TOL * scale
    # --- single FMU: master vs fmpy.simulate_fmu ------------------------------------
    from fmpy import simulate_fmu
    ms = run_master(exe, fx / "single", fx / "out_single")
    k1 = 4 * np.pi ** 2
    r = simulate_fmu(str(fx / "mass.fmu"), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                     start_values={"k": k1, "x0": 1.0}, output=["x", "v"], fmi_type="CoSimulation")
    for name in ["x", "v"]:
        mv = np.array(ms[f"mass1.{name}"])
        n = min(len(mv), len(r[name]))
        d = np.max(np.abs(mv[:n] - r[name][:n]))
        print(f"single mass1.{name}: {n} samples, max |master - fmpy| = {d:.3e}")
        ok &= n >= 1000 and d <= TOL
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
