"""IMC design (paper eqs. 1–12) against hand-worked results and python-control."""

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc import FOPTD, SOPTD, DelayedTF, design_imc, design_imc_discrete, factorize, imc_pid

W = np.logspace(-3, 2, 300)


def evaluate(G, w):
    return np.asarray(G(1j * w)).ravel()


def rhp_process():
    # (1 - 2s)(s + 3) / ((5s + 1)(s + 1)(0.5s + 1)) e^{-0.8 s}: RHP zero at 0.5, LHP zero at -3.
    num = np.polymul([-2.0, 1.0], [1.0, 3.0])
    den = np.polymul(np.polymul([5.0, 1.0], [1.0, 1.0]), [0.5, 1.0])
    return DelayedTF(control.tf(num, den), delay=0.8)


def test_foptd_controller_is_the_hand_worked_inverse():
    d = design_imc(FOPTD(K=2.0, T=10.0, theta=1.0), lam=3.0)
    # Gm- = 2/(10s + 1), f = 1/(3s + 1): Q = (10s + 1)/(2(3s + 1)).
    assert d.filter_order == 1
    np.testing.assert_allclose(evaluate(d.q, W), (10j * W + 1) / (2 * (3j * W + 1)), rtol=1e-12)


def test_factorization_of_rhp_zero_and_delay():
    m = rhp_process()
    fac = factorize(m)
    gp = fac.g_plus_response(W)
    np.testing.assert_allclose(np.abs(gp), 1.0, rtol=1e-12)  # all-pass
    assert evaluate(fac.g_plus, np.zeros(1))[0] == pytest.approx(1.0)  # Gm+(0) = 1
    assert np.all(fac.g_minus.zeros().real < 0)  # minimum phase
    assert np.all(fac.g_minus.poles().real < 0)
    np.testing.assert_allclose(evaluate(fac.g_minus, W) * gp, m.frequency_response(W), rtol=1e-10)
    # the mirrored zero of 1 - 2s is at -0.5
    assert np.min(np.abs(fac.g_minus.zeros() + 0.5)) < 1e-9


def test_rhp_zero_design_is_stable_proper_and_follows_gplus_f():
    m = rhp_process()
    d = design_imc(m, lam=1.5)
    assert d.filter_order == 1  # Gm- = (2s + 1)(s + 3)/(...) has relative degree 1
    q_num, q_den = d.q.num_array[0, 0], d.q.den_array[0, 0]
    assert np.trim_zeros(q_num, "f").size <= np.trim_zeros(q_den, "f").size  # proper
    assert np.all(d.q.poles().real < 0)  # stable
    np.testing.assert_allclose(
        d.q_response(W) * m.frequency_response(W), d.complementary_sensitivity(W), rtol=1e-10
    )
    f = 1.0 / (1.5j * W + 1)
    np.testing.assert_allclose(d.complementary_sensitivity(W), factorize(m).g_plus_response(W) * f)
    np.testing.assert_allclose(d.sensitivity(W) + d.complementary_sensitivity(W), 1.0)
    # The feedback controller with a Padé delay closes a stable loop with the Padé model.
    for order in (1, 3):
        C = d.feedback_controller(pade_order=order)
        loop = control.feedback(C * m.pade(order), 1)
        assert np.all(loop.poles().real < 0)
        np.testing.assert_allclose(
            evaluate(loop, W), evaluate(d.complementary_sensitivity_tf(order), W), rtol=1e-6,
            atol=1e-9,
        )


def test_imc_pid_closed_loop_matches_python_control_q_over_one_minus_q_gm():
    K, T, theta, lam = 1.5, 8.0, 2.0, 1.5
    s = control.tf("s")
    gm = control.tf([K], [T, 1]) * control.tf(*control.pade(theta, 1))
    # The paper's factorisation (eq. 15): Gm- = K/((Ts+1)(1+θs/2)), Gm+ = 1 - θs/2, f = 1/(λs+1).
    q = (T * s + 1) * (1 + theta * s / 2) / (K * (lam * s + 1))
    c_ref = control.minreal(q / (1 - q * gm), verbose=False)
    c = imc_pid(K, T, theta, lam).to_tf()
    np.testing.assert_allclose(evaluate(c, W), evaluate(c_ref, W), rtol=1e-6)
    cl = control.feedback(c * gm, 1)
    cl_ref = control.feedback(c_ref * gm, 1)
    np.testing.assert_allclose(evaluate(cl, W), evaluate(cl_ref, W), rtol=1e-6, atol=1e-9)
    # and that closed loop is the designed G+ f = (1 - θs/2)/(λs + 1) times the Padé all-pass
    # denominator cancellation: T = (1 - θs/2)/(λs+1)
    np.testing.assert_allclose(
        evaluate(cl, W), (1 - theta * 1j * W / 2) / (lam * 1j * W + 1), rtol=1e-8
    )


def test_allpass_imc_pid_equals_design_imc_on_the_pade_model():
    K, T, theta, lam = 2.0, 5.0, 1.0, 0.7
    rational = FOPTD(K, T, theta).pade(1)
    c_design = design_imc(rational, lam).feedback_controller()
    c_rule = imc_pid(K, T, theta, lam, variant="allpass").to_tf()
    np.testing.assert_allclose(evaluate(c_design, W), evaluate(c_rule, W), rtol=1e-8)


def test_closed_loop_eq4_with_mismatched_plant_equals_eq2():
    d = design_imc(FOPTD(1.0, 5.0, 1.0), lam=2.0)
    plant = FOPTD(1.4, 4.0, 1.3)
    t_eq4, s_eq4 = d.closed_loop(W, plant)
    c = d.controller_response(W)
    gp = plant.frequency_response(W)
    np.testing.assert_allclose(t_eq4, c * gp / (1 + c * gp), rtol=1e-9)  # eq. 2
    np.testing.assert_allclose(s_eq4, 1 / (1 + c * gp), rtol=1e-9)  # eq. 3
    t_nom, _ = d.closed_loop(W)
    np.testing.assert_allclose(t_nom, d.complementary_sensitivity(W), rtol=1e-12)


def test_filter_order_choice():
    m = SOPTD(1.0, 3.0, 1.0, 0.5)
    assert design_imc(m, 1.0).filter_order == 2
    assert design_imc(m, 1.0, n=3).filter_order == 3
    with pytest.raises(ValueError, match="n must be >= 2"):
        design_imc(m, 1.0, n=1)


@pytest.mark.parametrize(
    ("G", "match"),
    [
        (control.tf([1.0], [1.0, -1.0]), "stable"),
        (control.tf([1.0], [1.0, 0.0]), "stable"),
        (control.tf([1.0, 0.0], [1.0, 2.0, 1.0]), "imaginary axis"),
        (control.tf([1.0, 0.0, 1.0], [1.0, 3.0, 3.0, 1.0]), "imaginary axis"),
    ],
)
def test_design_refuses_models_it_cannot_invert(G, match):
    with pytest.raises(ValueError, match=match):
        design_imc(G, 1.0)


def test_design_bad_arguments():
    m = FOPTD(1.0, 1.0, 1.0)
    for lam in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="lam"):
            design_imc(m, lam)
    with pytest.raises(ValueError, match="delay"):
        design_imc(m, 1.0, delay=2.0)  # the model already carries its delay
    with pytest.raises(ValueError, match="delay must be >= 0"):
        design_imc(control.tf([1.0], [1.0, 1.0]), 1.0, delay=-1.0)


@settings(max_examples=40, deadline=None)
@given(
    K=st.floats(-10, 10).filter(lambda k: abs(k) > 1e-2),
    T1=st.floats(0.05, 50),
    T2=st.floats(0.05, 50),
    theta=st.floats(0, 20),
    lam=st.floats(0.05, 50),
)
def test_property_imc_identities_hold_for_random_soptd(K, T1, T2, theta, lam):
    m = SOPTD(K, T1, T2, theta)
    d = design_imc(m, lam)
    w = np.logspace(-3, 1, 50) / max(T1, T2, lam)
    np.testing.assert_allclose(
        d.q_response(w) * m.frequency_response(w), d.complementary_sensitivity(w), rtol=1e-8
    )
    np.testing.assert_allclose(np.abs(d.complementary_sensitivity(w)),
                               np.abs(1 / (1 + 1j * w * lam) ** 2), rtol=1e-10)
    assert np.all(d.q.poles().real < 0)


@settings(max_examples=40, deadline=None)
@given(
    K=st.floats(-10, 10).filter(lambda k: abs(k) > 1e-2),
    T=st.floats(0.05, 50),
    theta=st.floats(0.01, 20),
    lam=st.floats(0.05, 50),
)
def test_property_allpass_rule_equals_design_on_pade_model(K, T, theta, lam):
    rational = FOPTD(K, T, theta).pade(1)
    w = np.logspace(-2, 1, 40) / min(T, theta, lam)
    c_design = design_imc(rational, lam).feedback_controller()
    c_rule = imc_pid(K, T, theta, lam, variant="allpass").to_tf()
    np.testing.assert_allclose(evaluate(c_design, w), evaluate(c_rule, w), rtol=1e-6)


@pytest.mark.parametrize(("T", "shown"), [(1e300, r"\[-1e-300\]"), (1e12, r"\[-1e-12\]")])
def test_a_time_constant_too_long_to_tell_from_an_integrator_is_shown_as_it_is(T, shown):
    # the pole -1/T used to be printed rounded to six decimals: "poles [-0.0]"
    with pytest.raises(ValueError, match=shown + r" on the imaginary axis.*integrator"):
        design_imc(FOPTD(1.0, T, 1.0), 1.0)


def test_a_sampled_pole_at_one_says_why():
    with pytest.raises(ValueError, match=r"pole\(s\) 1 with \|z\| = 1 >= 1 — a pole at z = 1"):
        design_imc_discrete(FOPTD(1.0, 1e300, 0.0).discretize(0.1), 1.0)
