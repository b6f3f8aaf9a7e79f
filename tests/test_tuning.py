"""Tuning rules against hand-worked numbers, textbook ultimate points and python-control."""

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc import (
    FOPTD,
    DelayedTF,
    PIDGains,
    amigo_pi,
    amigo_pid,
    design_imc,
    imc_pi,
    imc_pid,
    simc_pi,
    simc_pid,
    ultimate_point,
    ziegler_nichols,
)

W = np.logspace(-3, 2, 100)


def test_imc_pid_eq16_hand_worked():
    g = imc_pid(K=1.0, T=10.0, theta=2.0, lam=2.0)
    assert g.kp == pytest.approx(22.0 / 6.0)  # (2T+θ)/(K(2λ+θ)) = 22/6
    assert g.ti == pytest.approx(11.0)  # T + θ/2
    assert g.td == pytest.approx(20.0 / 22.0)  # Tθ/(2T+θ)
    assert g.lag == 0.0


def test_imc_pid_allpass_hand_worked():
    g = imc_pid(K=2.0, T=10.0, theta=2.0, lam=3.0, variant="allpass")
    assert g.kp == pytest.approx(22.0 / (2 * 2.0 * 5.0))
    assert g.ti == pytest.approx(11.0)
    assert g.td == pytest.approx(20.0 / 22.0)
    assert g.lag == pytest.approx(3.0 * 2.0 / (2 * 5.0))


def test_imc_pi_and_simc_pi_hand_worked():
    assert imc_pi(2.0, 10.0, 1.0, 4.0) == PIDGains(kp=10.0 / (2.0 * 5.0), ti=10.0)
    g = simc_pi(1.0, 10.0, 1.0)  # τc = θ
    assert (g.kp, g.ti) == (pytest.approx(5.0), pytest.approx(8.0))
    g = simc_pi(1.0, 3.0, 1.0, tau_c=2.0)
    assert (g.kp, g.ti) == (pytest.approx(1.0), pytest.approx(3.0))


def test_simc_pid_series_form_converted_exactly():
    K, T1, T2, theta = 2.0, 10.0, 3.0, 1.0
    kc, tau_i, tau_d = T1 / (K * 2 * theta), min(T1, 8 * theta), T2
    s = control.tf("s")
    series = kc * (1 + 1 / (tau_i * s)) * (1 + tau_d * s)
    g = simc_pid(K, T1, T2, theta)
    np.testing.assert_allclose(np.asarray(g.to_tf()(1j * W)).ravel(),
                               np.asarray(series(1j * W)).ravel(), rtol=1e-12)


def test_amigo_hand_worked():
    g = amigo_pi(1.0, 10.0, 1.0)
    assert g.kp == pytest.approx(0.15 + (0.35 - 10 / 121) * 10)
    assert g.ti == pytest.approx(0.35 + 1300 / 227)
    g = amigo_pid(1.0, 10.0, 1.0)
    assert (g.kp, g.ti, g.td) == (pytest.approx(4.7), pytest.approx(4.2),
                                  pytest.approx(5 / 10.3))
    with pytest.raises(ValueError, match="theta must be > 0"):
        amigo_pid(1.0, 10.0, 0.0)


def test_ultimate_point_third_order_lag_textbook():
    # 1/(s+1)^3: phase -3 atan ω = -π at ω = √3, |G| = 1/8, so Ku = 8.
    up = ultimate_point(control.tf([1.0], [1.0, 3.0, 3.0, 1.0]))
    assert up.frequency == pytest.approx(math.sqrt(3.0), rel=1e-10)
    assert up.gain == pytest.approx(8.0, rel=1e-10)


def test_ultimate_point_integrator_plus_delay_textbook():
    # K e^{-θs}/s: phase -π/2 - ωθ = -π at ω = π/(2θ), Ku = ωu/K.
    K, theta = 0.5, 2.0
    up = ultimate_point(control.tf([K], [1.0, 0.0]), delay=theta)
    assert up.frequency == pytest.approx(math.pi / (2 * theta), rel=1e-10)
    assert up.gain == pytest.approx(math.pi / (2 * theta) / K, rel=1e-10)


@pytest.mark.parametrize(("K", "T", "theta"), [(1.0, 10.0, 1.0), (2.0, 1.0, 5.0), (0.3, 4.0, 4.0)])
def test_ultimate_point_foptd_matches_python_control_margin_on_high_order_pade(K, T, theta):
    # python-control lists every phase crossover; Ku belongs to the lowest-frequency one.
    m = FOPTD(K, T, theta)
    gm, _, _, wpc, _, _ = control.stability_margins(m.pade(10), returnall=True)
    first = int(np.argmin(wpc))
    up = ultimate_point(m)
    assert up.gain == pytest.approx(gm[first], rel=1e-6)
    assert up.frequency == pytest.approx(wpc[first], rel=1e-6)


def test_ziegler_nichols_table_and_negative_gain():
    zn = ziegler_nichols(FOPTD(1.0, 10.0, 1.0))
    assert zn.kp == pytest.approx(0.6 * zn.ku) and zn.ti == pytest.approx(zn.pu / 2)
    assert zn.td == pytest.approx(zn.pu / 8)
    neg = ziegler_nichols(FOPTD(-1.0, 10.0, 1.0), kind="pi")
    assert neg.ku == pytest.approx(-zn.ku) and neg.kp == pytest.approx(-0.45 * zn.ku)
    assert neg.ti == pytest.approx(zn.pu / 1.2)
    p = ziegler_nichols(FOPTD(1.0, 10.0, 1.0), kind="p")
    assert p.ti == math.inf and p.kp == pytest.approx(0.5 * zn.ku)


def test_ziegler_nichols_undefined_without_phase_crossover():
    with pytest.raises(ValueError, match="never reaches -180"):
        ziegler_nichols(FOPTD(1.0, 5.0, 0.0))


def test_pid_gains_forms_agree():
    g = PIDGains(kp=2.0, ti=4.0, td=0.5, tau_f=0.05, lag=0.2)
    assert g.parallel() == (2.0, 0.5, 1.0)
    np.testing.assert_allclose(np.asarray(g.to_tf()(1j * W)).ravel(), g.response(W), rtol=1e-10)
    s = 1j * W
    hand = 2.0 * (1 + 1 / (4.0 * s) + 0.5 * s / (0.05 * s + 1)) / (0.2 * s + 1)
    np.testing.assert_allclose(g.response(W), hand, rtol=1e-12)
    assert g.with_derivative_filter(10).tau_f == pytest.approx(0.05)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kp": 1.0, "ti": 0.0}, "ti must be > 0"),
        ({"kp": 1.0, "ti": -1.0}, "ti must be > 0"),
        ({"kp": math.nan, "ti": 1.0}, "kp must be finite"),
        ({"kp": 1.0, "ti": 1.0, "td": -0.1}, "td must be >= 0"),
    ],
)
def test_pid_gains_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PIDGains(**kwargs)


@pytest.mark.parametrize(
    ("args", "match"),
    [((0.0, 1.0, 1.0, 1.0), "K must be non-zero"), ((1.0, -1.0, 1.0, 1.0), "T must be > 0"),
     ((1.0, 1.0, -1.0, 1.0), "theta must be >= 0"), ((1.0, 1.0, 1.0, 0.0), "lam must be > 0")],
)
def test_imc_pid_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        imc_pid(*args)


@settings(max_examples=40, deadline=None)
@given(K=st.floats(0.05, 20), T=st.floats(0.05, 50), theta=st.floats(0.02, 20))
def test_property_zn_ultimate_point_satisfies_phase_condition(K, T, theta):
    # atan(ωu T) + ωu θ = π and Ku |G(jωu)| = 1, solved independently here.
    up = ultimate_point(FOPTD(K, T, theta))
    w = up.frequency
    assert math.atan(w * T) + w * theta == pytest.approx(math.pi, abs=1e-9)
    assert up.gain * K / math.hypot(1.0, w * T) == pytest.approx(1.0, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(K=st.floats(0.05, 20), T=st.floats(0.05, 50), theta=st.floats(0.02, 20),
       lam=st.floats(0.02, 50))
def test_property_imc_pid_nominal_closed_loop_is_gplus_f(K, T, theta, lam):
    # With the first-order Padé model, eq. 16 gives T(s) = (1 - θs/2)/(λs + 1) exactly.
    gains = imc_pid(K, T, theta, lam)
    model = DelayedTF(control.tf([K], [T, 1.0]), theta)
    w = np.logspace(-2, 1, 30) / max(theta, lam)
    loop = gains.response(w) * np.asarray(model.pade(1)(1j * w)).ravel()
    np.testing.assert_allclose(loop / (1 + loop), (1 - theta * 1j * w / 2) / (lam * 1j * w + 1),
                               rtol=1e-8)


@pytest.mark.parametrize("rule", [imc_pid, lambda K, T, theta, lam: design_imc(
    FOPTD(K, T, theta), lam)])
def test_lambda_equal_to_a_zero_dead_time_names_the_cause(rule):
    # the "tight" λ = θ of a process without dead time is 0: the message says so
    with pytest.raises(ValueError, match=r"lam must be > 0; got 0.0; the process has no dead "
                                         r"time \(theta = 0\)"):
        rule(2.0, 10.0, 0.0, 0.0)
    rule(2.0, 10.0, 0.0, 1.0)  # θ = 0 itself is fine wherever λ > 0 is given


def test_tight_simc_and_amigo_without_dead_time_name_theta():
    with pytest.raises(ValueError, match="tau_c = theta = 0"):
        simc_pi(2.0, 10.0, 0.0)
    with pytest.raises(ValueError, match=r"theta must be > 0 for the AMIGO rules.*got theta = 0"):
        amigo_pi(2.0, 10.0, 0.0)
    assert simc_pi(2.0, 10.0, 0.0, tau_c=2.0).kp == pytest.approx(10.0 / (2.0 * 2.0))


def test_pid_gains_refuse_a_non_number_ti_naming_it():
    with pytest.raises(TypeError, match="ti must be a real number"):
        PIDGains(1.0, "5")
