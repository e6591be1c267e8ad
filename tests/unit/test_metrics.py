"""Tests of linmotor.metrics on hand-built signals and results (no simulation needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from linmotor import metrics as M
from linmotor.reference import PointToPoint, Sinusoid
from linmotor.sim import Result, RunInfo


def make_result(t, x, ref, u_cmd, u_max=math.inf, period=None, windows=None, final_window=None):
    n = t.size
    u = np.clip(u_cmd, -u_max, u_max)
    return Result(
        t=t, ref=ref, state=np.column_stack((x, np.zeros(n))), y=x.copy(), v_meas=np.zeros(n),
        u_cmd=u_cmd, u=u, signals={},
        info=RunInfo(controller="", Ts=float(t[1] - t[0]), substeps=1, delay=0, u_max=u_max, resolution=0.0, kf=1.0,
                     duration=n * (t[1] - t[0]), backend="compiled"),
        windows=windows or {}, final_window=final_window or (0.0, float(t[-1])), period=period,
    )


def test_l2_emax_rms():
    e = np.array([3.0, -4.0, 0.0, 0.0])
    assert M.l2(e) == pytest.approx(2.5)
    assert M.rms(e) == M.l2(e)
    assert M.e_max(e) == 4.0
    assert M.l2(np.full(10, -2e-6)) == pytest.approx(2e-6)


def test_saturated_fraction():
    u = np.array([0.5, 1.0, 1.5, -2.0, -1.0, 0.0, 3.0, -0.2])
    assert M.saturated_fraction(u, 1.0) == pytest.approx(3 / 8)  # |u| > 1 strictly
    assert M.saturated_fraction(u, math.inf) == 0.0
    assert M.saturated_fraction(u, 10.0) == 0.0


def test_chattering_index():
    Ts, w = 2e-4, 5.0
    t = np.arange(round(10 * 2 * np.pi / (w * Ts))) * Ts  # ten periods
    assert M.chattering_index(np.sin(w * t)) == pytest.approx(w * Ts, rel=1e-3)
    assert M.chattering_index(np.tile([1.0, -1.0], 100)) == pytest.approx(2.0)
    assert M.chattering_index(np.zeros(10)) == 0.0
    assert M.chattering_index(np.ones(1)) == 0.0


def test_per_period_max():
    t = np.arange(0, 3.0, 0.01)
    e = np.sin(2 * np.pi * t) * (1 + np.floor(t))  # amplitude 1, 2, 3 in periods 0, 1, 2
    out = M.per_period_max(t, e, 1.0, 2.999)
    assert len(out) == 2  # the third period is not complete
    assert out == pytest.approx([1.0, 2.0], rel=1e-3)


def test_window_metrics_and_bad_window():
    t = np.arange(100) * 0.01
    e = np.where(t >= 0.5, 2e-6, 1e-6)
    w = M.window_metrics(t, e, np.ones(100), 0.5, 0.99)
    assert w["e_max_um"] == pytest.approx(2.0) and w["e_rms_um"] == pytest.approx(2.0)
    assert w["u_rms"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"^window = "):
        M.window_metrics(t, e, np.ones(100), 5.0, 6.0)


def test_summary_of_sinusoid_result():
    ref_obj = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)
    Ts = 2e-4
    t = np.arange(int(3 * ref_obj.period / Ts) + 2) * Ts  # a little over three periods
    ref = ref_obj.evaluate(t)
    e = 3e-6 * np.sin(40 * t) * np.exp(-t)  # decaying error
    u_cmd = 12.0 * np.cos(5 * t)
    res = make_result(t, ref[:, 0] + e, ref, u_cmd, u_max=10.0, period=ref_obj.period,
                      final_window=ref_obj.final_window(t[-1] + Ts))
    s = res.metrics()
    assert s["e_max_um"] == pytest.approx(np.max(np.abs(e)) * 1e6, rel=1e-9)
    assert s["e_rms_um"] == pytest.approx(np.sqrt(np.mean(e**2)) * 1e6, rel=1e-9)
    f0, f1 = res.final_window
    mf = (t >= f0 - 1e-12) & (t <= f1 + 1e-12)
    assert s["e_final_um"] == pytest.approx(np.max(np.abs(e[mf])) * 1e6, rel=1e-9)
    assert s["e_final_um"] < s["e_max_um"]
    assert s["u_peak"] == pytest.approx(12.0, rel=1e-6)
    assert s["saturated_fraction"] == pytest.approx(np.mean(np.abs(u_cmd) > 10.0))
    assert s["u_rms"] == pytest.approx(M.rms(np.clip(u_cmd, -10, 10)))
    assert len(s["e_max_per_period_um"]) == 3
    assert s["e_max_per_period_um"] == sorted(s["e_max_per_period_um"], reverse=True)


def test_summary_windowed_keys():
    ref_obj = PointToPoint(0.01, 0.1, 2.0, dwell=0.1)
    Ts = 1e-3
    t = np.arange(int(ref_obj.duration_total / Ts) + 1) * Ts
    ref = ref_obj.evaluate(t)
    e = np.where(np.abs(ref[:, 2]) > 0, 5e-6, 1e-6)  # large while accelerating
    wins = {"constant_speed": [(w.t0, w.t1) for w in ref_obj.windows(t[-1])]}
    res = make_result(t, ref[:, 0] + e, ref, np.zeros(t.size), windows=wins)
    s = res.metrics()
    m = np.zeros(t.size, bool)
    for t0, t1 in wins["constant_speed"]:
        m |= (t >= t0) & (t <= t1)
    assert len(wins["constant_speed"]) == 2 and m.sum() > 80
    assert s["constant_speed_e_max_um"] == pytest.approx(np.max(np.abs(e[m])) * 1e6)
    assert s["constant_speed_e_rms_um"] == pytest.approx(M.l2(e[m]) * 1e6)
    assert np.median(np.abs(e[m])) == 1e-6  # (a boundary sample may fall in a ramp)
    assert s["e_max_um"] == pytest.approx(5.0)
    assert "e_max_per_period_um" not in s
    assert s["saturated_fraction"] == 0.0
