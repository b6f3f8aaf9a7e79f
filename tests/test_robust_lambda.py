"""Robust λ (condition after eq. 12) against the closed form and a perturbed-plant check."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc import FOPTD, SOPTD, design_imc, robust_lambda


def delay_error_bound(dtheta):
    return lambda w: np.abs(np.exp(-1j * np.asarray(w) * dtheta) - 1.0)


def closed_form(lm, w, n):
    """Smallest λ with (1 + λ²ω²)^(-n/2) l < 1 at every ω: max over ω of √(l^(2/n) − 1)/ω."""
    need = np.where(lm > 1, np.sqrt(np.maximum(lm, 1) ** (2.0 / n) - 1) / w, 0.0)
    return float(np.max(need))


def test_bisection_equals_closed_form_and_is_tight():
    m = FOPTD(1.0, 5.0, 2.0)
    w = np.logspace(-3, 3, 20000)
    lm = delay_error_bound(0.6)
    lam = robust_lambda(m, uncertainty=lm, omega=w)
    assert lam == pytest.approx(closed_form(lm(w), w, 1), rel=1e-7)
    d_ok = design_imc(m, lam)
    d_bad = design_imc(m, lam * (1 - 1e-4))
    assert np.max(np.abs(d_ok.complementary_sensitivity(w)) * lm(w)) < 1.0
    assert np.max(np.abs(d_bad.complementary_sensitivity(w)) * lm(w)) >= 1.0


def test_second_order_filter_closed_form():
    m = SOPTD(2.0, 4.0, 1.0, 0.5)
    w = np.logspace(-3, 3, 20000)
    lm = delay_error_bound(0.4)
    assert robust_lambda(m, uncertainty=lm, omega=w) == pytest.approx(
        closed_form(lm(w), w, 2), rel=1e-7
    )


def test_unmodelled_lag_needs_no_filter_bound():
    # Gp = Gm/(τs + 1): error -τs/(τs + 1), |l_m| < 1 at every ω, so every λ > 0 is robust.
    tau = 2.0
    assert robust_lambda(FOPTD(1.0, 3.0, 1.0), uncertainty=control.tf([tau, 0.0], [tau, 1.0])) == 0


def test_unmodelled_resonance_as_transfer_function_gives_a_stable_perturbed_loop():
    # Gp = Gm·ωn²/(s² + 2ζωn s + ωn²): e_m = -(s² + 2ζωn s)/(s² + 2ζωn s + ωn²), peak ~1/(2ζ).
    wn, zeta = 2.0, 0.1
    m = FOPTD(1.0, 3.0, 1.0)
    bound = control.tf([1.0, 2 * zeta * wn, 0.0], [1.0, 2 * zeta * wn, wn**2])
    w = np.logspace(-3, 3, 20000)
    lam = robust_lambda(m, uncertainty=bound, omega=w)
    lm = np.abs(np.asarray(bound(1j * w)).ravel())
    assert lam == pytest.approx(closed_form(lm, w, 1), rel=1e-7)
    # The condition is sufficient: at 1.01 λ the true plant's loop (high-order Padé) is stable.
    C = design_imc(m, lam * 1.01).feedback_controller(pade_order=8)
    plant = m.pade(8) * control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    assert np.all(control.feedback(C * plant, 1).poles().real < 0)


def test_no_lambda_when_steady_state_gain_uncertainty_is_total():
    with pytest.raises(ValueError, match=r"l_m\(0\)"):
        robust_lambda(FOPTD(1.0, 1.0, 1.0), uncertainty=lambda w: 1.0 + 0 * np.asarray(w))


def test_uncertainty_must_be_given_and_well_formed():
    with pytest.raises(TypeError, match="uncertainty"):
        robust_lambda(FOPTD(1.0, 1.0, 1.0))
    with pytest.raises(TypeError, match="callable"):
        robust_lambda(FOPTD(1.0, 1.0, 1.0), uncertainty=0.5)


@settings(max_examples=30, deadline=None)
@given(T=st.floats(0.1, 20), theta=st.floats(0.05, 10), frac=st.floats(0.05, 0.9))
def test_property_bisection_matches_closed_form(T, theta, frac):
    m = FOPTD(1.0, T, theta)
    w = np.logspace(-3, 3, 5000) / theta
    lm = delay_error_bound(frac * theta)
    lam = robust_lambda(m, uncertainty=lm, omega=w)
    assert lam == pytest.approx(closed_form(lm(w), w, 1), rel=1e-6)


def test_a_bound_growing_faster_than_the_filter_rolls_off_is_refused():
    # l_m = 0.5 + ω² grows like ω², |f|⁻¹ = |1 + jωλ| only like ω: no λ works with n = 1
    # (this used to return the grid's edge, λ ≈ 1/ω_max)
    m = FOPTD(1.0, 10.0, 2.0)

    def lm(w):
        return 0.5 + np.asarray(w) ** 2

    with pytest.raises(ValueError, match=r"filter order n=1: \|Gm\+ f\|·l_m does not fall below 1 "
                                         r"at high frequency.*n >= 2"):
        robust_lambda(m, uncertainty=lm, n=1)
    # with n = 2, (0.5 + ω²) < 1 + ω²λ² at every ω exactly when λ >= 1 (by hand)
    assert robust_lambda(m, uncertainty=lm, n=2) == pytest.approx(1.0, rel=1e-6)


def test_the_condition_binding_above_the_grid_extends_it():
    # l_m = 0.5 + ω with n = 1: λ² >= ((0.5 + ω)² − 1)/ω², largest at ω = 1.5: λ = 2/√3; a grid
    # that stops at 1 rad/s misses that frequency
    m = FOPTD(1.0, 10.0, 2.0)
    lam = robust_lambda(m, uncertainty=lambda w: 0.5 + np.asarray(w), n=1,
                        omega=np.logspace(-3, 0, 2000))
    assert lam == pytest.approx(2.0 / np.sqrt(3.0), rel=1e-4)


def test_the_answer_is_robust_beyond_the_grid():
    m = FOPTD(1.0, 5.0, 2.0)
    lm = delay_error_bound(0.6)
    lam = robust_lambda(m, uncertainty=lm)
    w = np.logspace(-6, 12, 200000)
    assert np.max(np.abs(design_imc(m, lam * (1 + 1e-6)).complementary_sensitivity(w)) * lm(w)) \
        < 1.0
