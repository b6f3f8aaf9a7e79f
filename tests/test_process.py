"""Process models: exact frequency response, Padé, ZOH discretisation with dead time."""

import math

import control
import numpy as np
import pytest

from aimc import ARX, FOPTD, SOPTD, DelayedTF

W = np.logspace(-3, 2, 200)


def test_foptd_frequency_response_matches_hand_formula():
    m = FOPTD(K=2.5, T=7.0, theta=1.3)
    expected = 2.5 / (1j * W * 7.0 + 1.0) * np.exp(-1j * W * 1.3)
    np.testing.assert_allclose(m.frequency_response(W), expected, rtol=1e-13)


def test_soptd_frequency_response_matches_hand_formula():
    m = SOPTD(K=-1.5, T1=4.0, T2=0.5, theta=2.0)
    s = 1j * W
    expected = -1.5 / ((4.0 * s + 1) * (0.5 * s + 1)) * np.exp(-2.0 * s)
    np.testing.assert_allclose(m.frequency_response(W), expected, rtol=1e-13)


def test_pade_first_order_phase_is_minus_two_atan():
    m = DelayedTF(control.tf([1.0], [1.0]), delay=0.8)
    g = m.pade(1)
    resp = np.asarray(g(1j * W)).ravel()
    np.testing.assert_allclose(np.abs(resp), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.angle(resp), -2 * np.arctan(W * 0.8 / 2), atol=1e-12)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_pade_error_shrinks_with_order_at_low_frequency(order):
    m = FOPTD(1.0, 5.0, 2.0)
    w = np.array([0.3, 0.6, 1.0])
    err = np.abs(np.asarray(m.pade(order)(1j * w)).ravel() - m.frequency_response(w))
    err1 = np.abs(np.asarray(m.pade(order + 1)(1j * w)).ravel() - m.frequency_response(w))
    assert np.all(err1 < err)


def test_zoh_integer_delay_matches_python_control_sample_system():
    m = SOPTD(K=2.0, T1=3.0, T2=1.0, theta=0.6)
    dt = 0.2
    ours = m.discretize(dt)
    ref = ARX.from_tf(control.sample_system(m.tf, dt, method="zoh"))
    assert ours.nk == ref.nk + 3
    np.testing.assert_allclose(ours.a, ref.a, rtol=1e-10)
    np.testing.assert_allclose(ours.b, ref.b, rtol=1e-10)


@pytest.mark.parametrize("theta", [0.0, 0.37, 1.0, 1.9999])
def test_zoh_exact_fractional_delay_step_equals_continuous_step(theta):
    K, T, dt = 1.7, 2.0, 0.25
    arx = FOPTD(K, T, theta).discretize(dt)
    t = np.arange(80) * dt
    y = arx.simulate(np.ones(t.size))
    expected = np.where(t > theta, K * (1 - np.exp(-np.clip(t - theta, 0, None) / T)), 0.0)
    np.testing.assert_allclose(y, expected, atol=1e-12)


def test_zoh_exact_fractional_delay_soptd_step():
    K, T1, T2, theta, dt = 1.0, 3.0, 0.7, 0.55, 0.2
    arx = SOPTD(K, T1, T2, theta).discretize(dt)
    t = np.arange(120) * dt
    tau = np.clip(t - theta, 0, None)
    expected = K * (1 - (T1 * np.exp(-tau / T1) - T2 * np.exp(-tau / T2)) / (T1 - T2))
    np.testing.assert_allclose(arx.simulate(np.ones(t.size)), expected, atol=1e-12)


def test_zoh_fractional_delay_with_direct_feedthrough():
    # (2s + 1)/(s + 1) = 2 - 1/(s + 1): step response 1 + e^{-(t - 0.3)} for t > 0.3.
    m = DelayedTF(control.tf([2.0, 1.0], [1.0, 1.0]), 0.3)
    dt = 0.2
    t = np.arange(40) * dt
    expected = np.where(t > 0.3, 1.0 + np.exp(-np.clip(t - 0.3, 0, None)), 0.0)
    np.testing.assert_allclose(m.discretize(dt).simulate(np.ones(t.size)), expected, atol=1e-12)


def test_fractional_modes():
    m = FOPTD(1.0, 1.0, 0.33)
    with pytest.raises(ValueError, match="not a whole number"):
        m.discretize(0.1, fractional="error")
    assert m.discretize(0.1, fractional="round").nk == 1 + 3
    assert m.discretize(0.11, fractional="error").nk == 1 + 3  # 0.33 = 3 × 0.11
    with pytest.raises(ValueError, match="fractional"):
        m.discretize(0.1, fractional="nearest")


def test_time_varying_foptd_uses_t0_for_design_and_evaluates_later():
    m = FOPTD(K=lambda t: 1.0 + 0.1 * t, T=5.0, theta=lambda t: 1.0)
    assert m.time_varying and m.K == 1.0 and m.theta == 1.0
    later = m.at(10.0)
    assert later.K == 2.0 and not later.time_varying
    assert FOPTD(1.0, 2.0).at(3.0).K == 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"K": 0.0, "T": 1.0}, "K must be non-zero"),
        ({"K": 1.0, "T": 0.0}, "T must be > 0"),
        ({"K": 1.0, "T": -2.0}, "T must be > 0"),
        ({"K": 1.0, "T": 1.0, "theta": -0.1}, "theta must be >= 0"),
        ({"K": math.nan, "T": 1.0}, "K must be finite"),
        ({"K": 1.0, "T": math.inf}, "T must be finite"),
        ({"K": 1.0, "T": lambda t: -1.0}, r"T\(0\) must be > 0"),
    ],
)
def test_foptd_bad_input_names_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FOPTD(**kwargs)


def test_delayed_tf_refuses_improper_discrete_and_nonfinite():
    with pytest.raises(ValueError, match="proper"):
        DelayedTF(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="continuous"):
        DelayedTF(control.tf([1.0], [1.0, 0.5], 0.1))
    with pytest.raises(ValueError, match="finite"):
        DelayedTF(control.tf([np.nan], [1.0, 1.0]))
    with pytest.raises(TypeError, match="TransferFunction"):
        DelayedTF([1.0, 2.0])
    with pytest.raises(ValueError, match="delay must be >= 0"):
        DelayedTF(control.tf([1.0], [1.0, 1.0]), -1.0)


def test_discretisation_refuses_steps_the_floats_cannot_carry_naming_dt():
    m = FOPTD(1.0, 10.0, 2.0)
    with pytest.raises(ValueError, match=r"dead time 2 s is 2e\+300 samples of dt=1e-300 s"):
        m.discretize(1e-300)  # used to return nk ≈ 2e300
    with pytest.raises(ValueError, match=r"discretisation at dt=1e\+300 s is not finite"):
        m.discretize(1e300)  # used to say "num_q must contain only finite values"
    assert m.discretize(0.1).nk == 21  # a sensible step is unaffected


def test_as_model_names_the_argument():
    from aimc.models.process import as_model
    with pytest.raises(TypeError, match="plant must be a process model"):
        as_model(None, 0.0, "plant")
