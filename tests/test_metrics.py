"""Metrics against python-control's step_info and hand computation."""

import control
import numpy as np
import pytest

from aimc.sim.metrics import setpoint_transients, step_metrics


def test_step_metrics_agree_with_python_control_step_info():
    G = control.tf([4.0], [1.0, 1.2, 4.0])  # underdamped, overshoot ~ 39 %
    t = np.linspace(0, 30, 30001)
    y = control.step_response(G, T=t).outputs
    ours = step_metrics(t, np.ones_like(t), y, np.zeros_like(t))
    info = control.step_info(y, T=t, yfinal=1.0)
    assert ours["overshoot"][0] * 100 == pytest.approx(info["Overshoot"], rel=1e-3)
    assert ours["rise_time"][0] == pytest.approx(info["RiseTime"], abs=2e-3)
    assert ours["settling_time"][0] == pytest.approx(info["SettlingTime"], abs=2e-3)


def test_integral_criteria_by_hand():
    t = np.arange(5) * 0.5
    r = np.ones(5)
    y = np.array([0.0, 0.5, 1.0, 1.5, 1.0])
    m = step_metrics(t, r, y, np.array([1.0, 2.0, 0.0, 1.0, 1.0]))
    assert m["iae"][0] == pytest.approx((1 + 0.5 + 0 + 0.5 + 0) * 0.5)
    assert m["ise"][0] == pytest.approx((1 + 0.25 + 0 + 0.25) * 0.5)
    assert m["itae"][0] == pytest.approx((0.5 * 0.5 + 1.5 * 0.5) * 0.5)
    assert m["control_effort"][0] == pytest.approx(1 + 2 + 1 + 0)
    assert m["overshoot"][0] == pytest.approx(0.5)


def test_stability_flag():
    t = np.linspace(0, 100, 1001)
    settled = 1 - np.exp(-t)
    growing = np.exp(0.1 * t) * np.sin(t)
    m = step_metrics(t, np.ones_like(t), np.stack([settled, growing], axis=1),
                     np.zeros((t.size, 2)))
    assert m["stable"].tolist() == [True, False]


def test_setpoint_transients_worst_case():
    t = np.arange(0, 40, 1.0)
    r = np.where(t < 20, 1.0, -1.0)
    y = r.copy()
    y[21] = -1.4  # 20 % overshoot of the 2-unit step at t = 20, inside the band from t = 22
    y[0] = 0.0
    out = setpoint_transients(t, r, y, after=10.0)
    assert out["overshoot"][0] == pytest.approx(0.2)
    assert out["settling_time"][0] == pytest.approx(2.0)
