"""The analysis helpers of the coupled-scene scripts (scenelib), on synthetic records
with known answers."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenelib as sl  # noqa: E402


def recovery_record(a=-0.0137e-3, b=-0.02e-3, tau=10.5e-3, ring=0.01e-3, t_off=0.02, dt=1e-4):
    """A pass, then a Kelvin recovery to `a` with a 3 kHz ringing of amplitude `ring`."""
    t = np.arange(0.0, t_off + 0.03, dt)
    u = np.where(t < t_off, -0.2e-3, a + b * np.exp(-(t - t_off) / tau))
    u = u + np.where(t >= t_off, ring * np.sin(2 * np.pi * 3000 * t), 0.0)
    return t, u


def test_recovery_fit_finds_the_asymptote_and_the_time_constant():
    t, u = recovery_record(ring=0.0)
    a, tau, rms = sl.recovery_fit(t, u, 0.02)
    assert abs(a - (-0.0137e-3)) < 1e-6 * 0.0137e-3
    assert abs(tau - 10.5e-3) < 1e-5 * 10.5e-3
    assert rms < 1e-12


def test_recovery_fit_through_ringing():
    t, u = recovery_record()
    a, tau, _ = sl.recovery_fit(t, u, 0.02)
    assert abs(a - (-0.0137e-3)) < 0.05 * 0.0137e-3
    assert abs(tau - 10.5e-3) < 0.15 * 10.5e-3


def test_recovery_fit_refuses_too_short_a_record():
    t, u = recovery_record()
    assert sl.recovery_fit(t, u, t[-1] - 5e-4) is None


def test_end_mean_averages_the_ringing_out():
    t, u = recovery_record(b=0.0)
    # one sample can be off by the ringing's amplitude; the 5 ms mean is not
    assert abs(sl.end_mean(t, u) - (-0.0137e-3)) < 0.02 * 0.0137e-3
    assert abs(sl.end_mean(t, u, window=0.0) - u[-1]) == 0.0


def test_recovery_stop_time_gives_every_speed_the_same_recovery():
    for v in (10.0, 20.0, 30.0):
        assert abs(sl.seed000_recovery_stop_time(v) * v - sl.SEED000_PATCH_OFF - sl.SEED000_RECOVERY * v) < 1e-12
