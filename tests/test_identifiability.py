"""The least-squares bound on re-identification (aimc.experiments.identifiability) and the
estimator's data filter written as a transfer function (aimc.controllers.aimc.data_filter).

Ground truth: python-control's frequency response of the ARX model that generated the data,
scipy's lfilter on coefficients worked out by hand, and the estimator's own compiled filter
(regressor_kernel) against data_filter's coefficients.
"""

import math

import control
import numpy as np
import pytest
from scipy import signal

from aimc.controllers.aimc import data_filter, regressor_kernel
from aimc.experiments.identifiability import least_squares_gain

DT = 0.02
A = np.array([1.0, -1.5, 0.7])  # A(q⁻¹) = 1 − 1.5 q⁻¹ + 0.7 q⁻²
B = np.array([0.2, 0.1])  # B(q⁻¹) = 0.2 + 0.1 q⁻¹, after nk = 2 samples
NK = 2
W = 5.0


def _simulate(u, c=0.0):
    """y(k) = 1.5 y(k−1) − 0.7 y(k−2) + 0.2 u(k−2) + 0.1 u(k−3) + c, from rest."""
    y = np.zeros_like(u)
    for k in range(len(u)):
        y[k] = c + sum(-A[i] * y[k - i] for i in (1, 2) if k - i >= 0) \
            + sum(B[j] * u[k - NK - j] for j in (0, 1) if k - NK - j >= 0)
    return y


def _true_gain():
    # z⁻² (0.2 + 0.1 z⁻¹) / (1 − 1.5 z⁻¹ + 0.7 z⁻²) = (0.2 z + 0.1) / (z³ − 1.5 z² + 0.7 z)
    G = control.tf([0.2, 0.1], [1.0, -1.5, 0.7, 0.0], DT)
    return float(abs(G(np.exp(1j * W * DT))))


def test_least_squares_gain_recovers_the_generating_model():
    u = np.random.default_rng(3).normal(size=400)
    y = _simulate(u)
    g = least_squares_gain(y, u, 3, 400, 2, 2, NK, W, DT)
    assert g == pytest.approx(_true_gain(), rel=1e-9)
    # with noise on the output, a larger structure (the lag's ARX(3, 4, 1)) is determined and
    # close; noise-free, its regressors are rank-deficient (a common factor of A and B is free)
    # and the record is refused
    noisy = y + np.random.default_rng(6).normal(scale=1e-3, size=y.size)
    assert least_squares_gain(noisy, u, 4, 400, 3, 4, 1, W, DT) == pytest.approx(_true_gain(),
                                                                                 rel=0.02)
    with pytest.raises(ValueError, match="y and u do not determine"):
        least_squares_gain(y, u, 4, 400, 3, 4, 1, W, DT)


def test_least_squares_gain_with_a_constant_term():
    u = np.random.default_rng(4).normal(size=400)
    y = _simulate(u, c=0.3)
    assert least_squares_gain(y, u, 3, 400, 2, 2, NK, W, DT, offset=True) == pytest.approx(
        _true_gain(), rel=1e-9)
    # without the constant the fit is biased
    assert abs(least_squares_gain(y, u, 3, 400, 2, 2, NK, W, DT) / _true_gain() - 1) > 1e-3


def test_least_squares_gain_refuses_bad_windows_and_records():
    u = np.zeros(50)
    with pytest.raises(ValueError, match="start"):
        least_squares_gain(u, u, 2, 50, 2, 2, NK, W, DT)  # u(k − 3) before the record
    with pytest.raises(ValueError, match="stop"):
        least_squares_gain(u, u, 3, 6, 2, 2, NK, W, DT)  # fewer equations than parameters
    with pytest.raises(ValueError, match="stop"):
        least_squares_gain(u, u, 3, 51, 2, 2, NK, W, DT)
    with pytest.raises(ValueError, match="u must have the shape"):
        least_squares_gain(u, u[:-1], 3, 40, 2, 2, NK, W, DT)
    with pytest.raises(ValueError, match="y must contain only finite"):
        least_squares_gain(np.full(50, math.nan), u, 3, 40, 2, 2, NK, W, DT)


def test_data_filter_by_hand():
    rho, beta = math.exp(-1.0 * DT), math.exp(-25.0 * DT)
    num, den = data_filter((1.0, 25.0), DT)
    np.testing.assert_allclose(num, [(1 - beta) ** 2, -(1 - beta) ** 2], rtol=1e-15)
    np.testing.assert_allclose(
        den, [1.0, -(rho + 2 * beta), 2 * rho * beta + beta ** 2, -rho * beta ** 2], rtol=1e-14)
    num, den = data_filter(2.0, DT)  # the high-pass alone
    np.testing.assert_allclose(num, [1.0, -1.0])
    np.testing.assert_allclose(den, [1.0, -math.exp(-2.0 * DT)])
    with pytest.raises(ValueError, match="prefilter"):
        data_filter(None, DT)
    with pytest.raises(ValueError, match="prefilter"):
        data_filter((25.0, 1.0), DT)
    with pytest.raises(TypeError, match="prefilter"):
        data_filter(True, DT)
    with pytest.raises(ValueError, match="strictly inside"):
        data_filter((1.0, 25.0), 1e-300)  # both poles round to 1


def test_since_fault_shares_the_fault_studys_samples():
    """One still-air landing: AIMC's column is the fault study's worst error of the same
    landing, and the least-squares columns are finite and evaluated on those samples."""
    from aimc.autoland import design_autopilot, fly
    from aimc.experiments.fault_study import _gains
    from aimc.experiments.identifiability import STRUCTURES, since_fault, summarise
    from aimc.uav.faults import parse_faults

    design = design_autopilot()
    rows = since_fault("elevator=0.5@h=30", n=1, seed=3, design=design, every=2.0)
    res = fly("aimc", seed=3, batch=1, design=design, faults=parse_faults("elevator=0.5@h=30"))
    expected = _gains(res, 0, 1.0 / design.lam_q)["worst error"]
    row = rows[0]
    assert row["seed"] == 3
    assert row["AIMC (the autopilot's estimator)"] == pytest.approx(expected, rel=1e-12)
    for label in STRUCTURES:
        assert 0.0 <= row[label + " at the end"] <= row[label] < 10.0
    med, top = summarise(rows)["AIMC (the autopilot's estimator)"]
    assert med == top == pytest.approx(expected, rel=1e-12)


def test_data_filter_is_the_estimators_filter():
    """The compiled regressor's filtered output, sample by sample, is lfilter with
    data_filter's coefficients (both from rest)."""
    rng = np.random.default_rng(5)
    u, y = rng.normal(size=300), rng.normal(size=300)
    num, den = data_filter((1.0, 25.0), DT)
    rho, beta = math.exp(-1.0 * DT), math.exp(-25.0 * DT)
    na, nb, nk = 2, 2, 3
    u_hist, hp, lp, last = np.zeros((1, nk + nb - 1)), np.zeros((2, 1)), np.zeros((2, 2, 1)), \
        np.zeros((2, 1))
    uf_hist, y_hist = np.zeros((1, nk + nb - 1)), np.zeros((1, na))
    phi, y_data = np.zeros((1, na + nb)), np.zeros(1)
    got_y, got_u = [], []
    for k in range(300):
        u_hist[0, 0] = u[k]  # the input u(k−1) of this sample is u[k] here
        regressor_kernel(u_hist, y[k:k + 1], True, nk, rho, beta, hp, lp, last, uf_hist,
                         y_hist, phi, y_data)
        got_y.append(y_data[0])
        got_u.append(uf_hist[0, 0])
    np.testing.assert_allclose(got_y, signal.lfilter(num, den, y), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(got_u, signal.lfilter(num, den, u), rtol=1e-10, atol=1e-13)
