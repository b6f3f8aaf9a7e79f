"""The internal model's gain: ``model_gain``, ``model_coefficients`` and ``model_gain_of`` of the
IMC and AIMC controllers, against python-control's frequency response of the same ARX model,
and the recorded ``model_gain`` series of a landing against the gain at each sample."""

from __future__ import annotations

import control
import numpy as np
import pytest

from aimc import AIMC, ARX, IMC
from aimc.autoland import design_autopilot, fly
from aimc.autoland.autopilot import Autopilot
from aimc.autoland.landing import OwnModel, _initial_states
from aimc.autoland.track import StandardTrack
from aimc.uav import Aircraft, Wind, load_params

DT = 0.1
NOMINAL = ARX([-1.2, 0.4], [0.3, 0.1], nk=2, dt=DT)
W = 2.0


def python_control_gain(a, b, nk: int, dt: float, w: float) -> float:
    """|G(e^{jω dt})| of the ARX model by python-control's transfer function in z."""
    na, nb = len(a), len(b)
    n = max(na, nb - 1 + nk)  # both polynomials in z of degree n
    num = np.zeros(n + 1)
    num[nk: nk + nb] = b
    den = np.zeros(n + 1)
    den[0] = 1.0
    den[1: na + 1] = a
    g = control.tf(num, den, dt)
    return float(abs(g(np.exp(1j * w * dt))))


def test_fixed_model_gain_is_python_controls_for_every_member():
    ctrl = IMC(NOMINAL, lam=1.0, dt=DT, batch=3)
    truth = python_control_gain(NOMINAL.a, NOMINAL.b, NOMINAL.nk, DT, W)
    g = ctrl.model_gain(W)
    assert g.shape == (3,)
    np.testing.assert_allclose(g, truth, rtol=1e-12)
    a, b = ctrl.model_coefficients()
    assert a.shape == (3, 2) and b.shape == (3, 2)
    a[:] = 99.0  # copies: the controller's model is untouched
    np.testing.assert_allclose(ctrl.model_gain(W), truth, rtol=1e-12)


@pytest.mark.parametrize("batch", [None, 1, 3])
def test_an_adaptive_models_coefficients_are_copies(batch):
    ctrl = AIMC(NOMINAL, lam=1.0, dt=DT, batch=batch)
    before = ctrl.model_gain(W)
    a, b = ctrl.model_coefficients()
    assert a.shape == (1 if batch is None else batch, 2) and b.shape == a.shape
    a[:] = 99.0
    b[:] = -7.0
    assert np.array_equal(ctrl.model_gain(W), before)


def test_model_gain_of_stacked_coefficients_is_each_models_gain():
    ctrl = AIMC(NOMINAL, lam=1.0, dt=DT, batch=2)
    rng = np.random.default_rng(3)
    a = np.array([-1.2, 0.4]) + 0.1 * rng.standard_normal((5, 2, 2))  # 5 samples × 2 members
    b = np.array([0.3, 0.1]) + 0.05 * rng.standard_normal((5, 2, 2))
    g = ctrl.model_gain_of(a, b, W)
    assert g.shape == (5, 2)
    for k in range(5):
        for i in range(2):
            assert g[k, i] == pytest.approx(python_control_gain(a[k, i], b[k, i], 2, DT, W),
                                            rel=1e-12)


@pytest.mark.parametrize("a, b, match", [
    (np.zeros((4, 3)), np.zeros((4, 2)), "na = 2"),
    (np.zeros((4, 2)), np.zeros((3, 2)), "stacked alike"),
    (np.full((4, 2), np.nan), np.zeros((4, 2)), "a must contain only finite"),
    (np.zeros((4, 2)), "x", "b must be an array"),
    (np.zeros(()), np.zeros(2), "na = 2"),
])
def test_model_gain_of_refuses_coefficients_of_another_shape(a, b, match):
    ctrl = IMC(NOMINAL, lam=1.0, dt=DT, batch=4)
    with pytest.raises((ValueError, TypeError), match=match):
        ctrl.model_gain_of(a, b, W)


def test_model_gain_of_refuses_a_frequency_not_positive():
    ctrl = IMC(NOMINAL, lam=1.0, dt=DT)
    a, b = ctrl.model_coefficients()
    with pytest.raises(ValueError, match="w must be > 0"):
        ctrl.model_gain_of(a, b, 0.0)


@pytest.fixture(scope="module")
def design():
    return design_autopilot()


def test_a_landing_shorter_than_a_control_period_records_empty_series(design):
    for controller in ("imc", "aimc", "pid"):
        res = fly(controller, (0.0, 0.0, 0.0), design=design, t_max=0.005)
        assert res.t.size == 0 and res.series["model_gain"].shape == (0, 1)


def test_a_batched_imc_landing_records_the_fixed_models_gain_for_every_member(design):
    res = fly("imc", (0.0, 0.0, 0.0), seed=[4, 9], batch=2, design=design, t_max=3.0)
    m = design.arx_nominal
    truth = python_control_gain(m.a, m.b, m.nk, m.dt, 1.0 / design.lam_q)
    g = res.series["model_gain"]
    assert g.shape == (res.t.size, 2)
    np.testing.assert_allclose(g, truth, rtol=1e-12)


def test_an_aimc_landing_records_the_gain_of_the_model_then_in_use(design):
    """Stepping the same landing by hand: the series' sample k is the gain of the model the
    controller used after period k."""
    res = fly("aimc", (6.0, 10.0, 0.0), seed=2, design=design, t_max=4.0)
    params, wind = load_params(), np.array([6.0, 10.0, 0.0])
    ap = Autopilot(design, "aimc", batch=1, flare=True)
    ac = Aircraft(params, batch=1, dt=0.01, wind=Wind(wind, seed=2, batch=1), seed=2)
    ac.reset(_initial_states(OwnModel(params), wind, StandardTrack(), ap.shift))
    gains = []
    for _ in range(res.t.size):
        cmd = ap.step(ac.measure(), ac.weight_on_wheels)
        for _ in range(2):
            ac.step(cmd)
        gains.append(ap.inner.model_gain(1.0 / design.lam_q)[0])
    np.testing.assert_array_equal(res.series["model_gain"][:, 0], gains)
    assert np.ptp(gains) > 0.0  # the model moved: the series follows it, not a constant
