"""Closed loops: the engine against python-control, IMC identities, AIMC adaptation, MRAC."""

import math

import control
import numpy as np
import pytest

from aimc import AIMC, ARX, FOPTD, IMC, MRAC, PID, DelayedTF, PIDGains, imc_pid, simulate
from aimc.controllers import EstimatorOptions, SupervisorOptions
from aimc.controllers.aimc import STATUS
from aimc.sim.engine import Disturbance, SimulationError, step_at
from aimc.sim.plants import NonlinearPlant

DT = 0.5
NOMINAL = FOPTD(1.0, 10.0, 2.0)


def discrete_pid_tf(g: PIDGains, dt: float) -> control.TransferFunction:
    """The PID of aimc.PID (b = c = 1, no limits) as a discrete transfer function in z:
    I = kp dt/ti · z⁻¹/(1 − z⁻¹), D = kp td/(τf + dt) · (1 − z⁻¹)/(1 − ad z⁻¹)."""
    ad = g.tau_f / (g.tau_f + dt)
    bd = g.kp * g.td / (g.tau_f + dt)
    z = control.tf([1.0, 0.0], [1.0], dt)
    return g.kp + g.kp * dt / g.ti / (z - 1) + bd * (z - 1) / (z - ad)


def test_pid_loop_equals_python_control_forced_response():
    g = imc_pid(1.0, 10.0, 2.0, 2.0).with_derivative_filter(10.0)
    res = simulate(NOMINAL, PID(g, DT, c=1.0), 100.0, DT, reference=1.0)
    plant = NOMINAL.discretize(DT).to_tf()
    loop = control.feedback(discrete_pid_tf(g, DT) * plant, 1)
    ref = control.forced_response(loop, T=res.t, U=res.r).outputs
    np.testing.assert_allclose(res.y, ref, atol=1e-6)


def test_imc_loop_equals_python_control_forced_response():
    plant = FOPTD(1.3, 8.0, 2.3)  # mismatched, fractional delay
    ctrl = IMC(NOMINAL, 3.0, DT)
    res = simulate(plant, ctrl, 100.0, DT, reference=step_at(5.0))
    C = ctrl.design.feedback_controller()
    loop = control.feedback(C * plant.discretize(DT).to_tf(), 1)
    ref = control.forced_response(loop, T=res.t, U=res.r).outputs
    np.testing.assert_allclose(res.y, ref, atol=1e-6)


def test_perfect_model_imc_feedback_is_zero_and_output_follows_gplus_f():
    ctrl = IMC(NOMINAL, 3.0, DT)
    def r(t):
        return np.where(np.asarray(t) >= 10, 1.0, 0.0) - np.where(np.asarray(t) >= 60, 2.0, 0.0)

    res = simulate(NOMINAL, ctrl, 100.0, DT, reference=r)
    np.testing.assert_allclose(res.dhat, 0.0, atol=1e-12)
    np.testing.assert_allclose(res.y, ctrl.closed_loop_reference(res.r), atol=1e-12)


def test_imc_drives_its_model_with_the_saturated_input():
    ctrl = IMC(NOMINAL, 1.0, DT, limits=(-1.5, 1.5))
    res = simulate(NOMINAL, ctrl, 200.0, DT, reference=1.0)
    assert res.u.max() <= 1.5 and res.u.max() == pytest.approx(1.5)
    np.testing.assert_allclose(res.dhat, 0.0, atol=1e-12)  # model sees what the plant sees
    assert res.y[-1] == pytest.approx(1.0, abs=1e-6)
    # With the engine's actuator doing the limiting, applied() tells the model the same.
    res2 = simulate(NOMINAL, IMC(NOMINAL, 1.0, DT), 200.0, DT, reference=1.0, limits=(-1.5, 1.5))
    np.testing.assert_allclose(res2.y, res.y, atol=1e-12)


def test_pid_anti_windup_limits_overshoot_after_saturation():
    g = imc_pid(1.0, 10.0, 2.0, 2.0)
    plain = simulate(NOMINAL, PID(g, DT, limits=(-1.2, 1.2), tt=1e9), 150, DT)
    back = simulate(NOMINAL, PID(g, DT, limits=(-1.2, 1.2)), 150, DT)
    clamp = simulate(NOMINAL, PID(g, DT, limits=(-1.2, 1.2), anti_windup="clamping"), 150, DT)
    assert back.metrics["overshoot"] < 0.5 * plain.metrics["overshoot"]
    assert clamp.metrics["overshoot"] < 0.5 * plain.metrics["overshoot"]


def test_bumpless_gain_change():
    pid = PID(PIDGains(2.0, 5.0), DT)
    u1 = pid.step(1.0, 0.2)
    pid.set_gains(PIDGains(4.0, 5.0))
    u2 = pid.step(1.0, 0.2)  # same r, y: no jump from kp; only the integral's increment
    assert u2 - u1 == pytest.approx(4.0 * DT / 5.0 * 0.8)  # with the new gain


def jump_plant(K_after):
    return FOPTD(K=lambda t: 1.0 if t < 210.0 else K_after, T=10.0, theta=2.0)


def square(t):
    return np.where((np.asarray(t) // 60) % 2 == 0, 1.0, -1.0)


def test_aimc_reconverges_and_beats_imc_after_gain_jumps():
    from aimc.sim.metrics import setpoint_transients

    out = {}
    for K_after in (0.4, 2.5):
        for name, ctrl in (("imc", IMC(NOMINAL, 2.0, DT)), ("aimc", AIMC(NOMINAL, 2.0, DT))):
            res = simulate(jump_plant(K_after), ctrl, 720.0, DT, reference=square)
            late = setpoint_transients(res.t, res.r, res.y, after=300.0)
            out[K_after, name] = (res.metrics["iae"], late["overshoot"][0], res)
    # the estimate re-converges to the new plant (gain K_after, same pole)
    for K_after in (0.4, 2.5):
        theta = out[K_after, "aimc"][2].theta[-1]
        est = ARX.from_theta(theta, 1, 1, 5, DT)  # θ = 2 s = 4 samples: nb = 1, nk = 5
        assert est.dcgain() == pytest.approx(K_after, rel=0.05)
        assert est.poles()[0].real == pytest.approx(math.exp(-DT / 10.0), abs=0.01)
    assert out[0.4, "aimc"][0] / out[0.4, "imc"][0] < 0.7  # gain drop: IAE
    assert out[2.5, "aimc"][1] / out[2.5, "imc"][1] < 0.2  # gain rise: overshoot


def test_aimc_supervisor_refuses_an_unstable_estimate():
    # An unstable estimate (a1 pushed beyond -1 by bounds on the estimator) must not be used.
    with pytest.raises(ValueError, match="theta0 must lie within bounds"):
        AIMC(NOMINAL, 2.0, DT, estimator=EstimatorOptions(bounds=([-1.2, 0], [-1.05, 1])))
    # every estimate has its pole at 0.95
    ctrl = AIMC(NOMINAL, 2.0, DT, supervisor=SupervisorOptions(pole_limit=0.9))
    res = simulate(jump_plant(2.0), ctrl, 400.0, DT, reference=square)
    assert res.metrics["supervisor"]["updated"] == 0
    assert res.metrics["supervisor"]["unstable"] > 0
    np.testing.assert_allclose(ctrl.current_model().theta, ctrl.model.theta)


def test_mrac_reproduces_astrom_wittenmark_example():
    # Plant dy/dt = -y + 0.5u, model am = bm = 2; continuous optimum θ1 = bm/b = 4,
    # θ2 = (am - a)/b = 2. With ZOH at dt the exact matching values are 2(1 + e^-dt), 2 e^-dt.
    dt = 0.01
    res = simulate(FOPTD(0.5, 1.0, 0.0), MRAC((2.0, 2.0), dt=dt, gamma=2.0), 800.0, dt,
                   reference=lambda t: np.where((np.asarray(t) // 10) % 2 == 0, 1.0, -1.0))
    theta = res.theta[-1]
    assert theta[0] == pytest.approx(2 * (1 + math.exp(-dt)), rel=1e-3)
    assert theta[1] == pytest.approx(2 * math.exp(-dt), rel=1e-3)
    assert theta[0] == pytest.approx(4.0, rel=0.01) and theta[1] == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("make", [
    lambda batch=None: PID(imc_pid(1.0, 10.0, 2.0, 2.0).with_derivative_filter(), DT,
                           batch=batch),
    lambda batch=None: IMC(NOMINAL, 2.0, DT, batch=batch),
    lambda batch=None: AIMC(NOMINAL, 2.0, DT, adaptive_lambda=True, mrac=True, batch=batch),
])
def test_batch_of_runs_equals_single_runs(make):
    kwargs = dict(reference=square, noise=0.01,
                  disturbance=Disturbance(input=step_at(100.0, 0.3)))
    batch = simulate(jump_plant(1.5), make(3), 300.0, DT, seed=[3, 4, 5], **kwargs)
    for i, s in enumerate((3, 4, 5)):
        single = simulate(jump_plant(1.5), make(), 300.0, DT, seed=s, **kwargs)
        np.testing.assert_allclose(batch.y[:, i], single.y, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.u[:, i], single.u, rtol=1e-12, atol=1e-12)
        assert batch.metrics["iae"][i] == pytest.approx(single.metrics["iae"], rel=1e-12)


def test_big_batch_threaded_kernels_equal_small_batch(monkeypatch):
    """A batch at or above the threaded builds' threshold (lowered here from
    PARALLEL_BATCH = 2048 to 8, so that a batch of 12 takes them) flies as a small serial one."""
    import aimc._jit

    monkeypatch.setattr(aimc._jit, "PARALLEL_BATCH", 8)
    big_ctrl = AIMC(NOMINAL, 2.0, DT, batch=12)
    assert big_ctrl._supervise is not aimc.controllers.aimc.supervise_kernel.serial
    big = simulate(jump_plant(2.0), big_ctrl, 100.0, DT, reference=square, noise=0.01, seed=0)
    small = simulate(jump_plant(2.0), AIMC(NOMINAL, 2.0, DT, batch=3), 100.0, DT,
                     reference=square, noise=0.01, seed=9)
    np.testing.assert_allclose(big.y[:, 9:12], small.y, rtol=1e-12, atol=1e-12)


def test_nonfinite_measurement_is_reported_with_step_and_member():
    def f(x, u, t):  # member 1's sensor fails at t = 5 s
        dx = -x + u[:, None]
        if t > 4.6:  # the RK4 stages of the step from 4.5 s to 5 s
            dx[1] = np.nan
        return dx

    plant = NonlinearPlant(f, x0=[0.0], dt=DT, batch=3)
    with pytest.raises(SimulationError, match=r"sample 10 \(t = 5 s\) for batch members \[1\]"):
        simulate(plant, IMC(NOMINAL, 2.0, DT, batch=3), 20.0, DT)
    with pytest.raises(ValueError, match=r"disturbance\.output must be finite"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 20.0, DT, disturbance={"output": np.nan})


def test_bad_arguments():
    with pytest.raises(ValueError, match="dt must be > 0"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 10.0, 0.0)
    with pytest.raises(ValueError, match="differs from the simulation"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 10.0, 0.1)
    with pytest.raises(ValueError, match="batch=2 but 3 seeds"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT, batch=2), 10.0, DT, seed=[1, 2, 3], batch=2)
    with pytest.raises(ValueError, match="controller was built with batch=None, the run has "
                                         "batch=3"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 10.0, DT, seed=[1, 2, 3])
    with pytest.raises(ValueError, match="plant was built with batch=2, the run has batch=3"):
        simulate(NonlinearPlant(lambda x, u, t: -x, [0.0], DT, batch=2),
                 IMC(NOMINAL, 2.0, DT, batch=3), 10.0, DT)
    with pytest.raises(ValueError, match="reference must give one value per sample"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 10.0, DT, reference=np.ones(5))
    with pytest.raises(ValueError, match="disturbance keys"):
        simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 10.0, DT, disturbance={"load": 1.0})
    with pytest.raises(ValueError, match="stable"):
        IMC(FOPTD(1.0, 10.0, 2.0).discretize(DT).__class__(a=[-1.2], b=[1.0], dt=DT), 2.0, DT)
    ctrl = IMC(NOMINAL, 2.0, DT, batch=2)
    ctrl.step(np.ones(2), np.zeros(2))
    with pytest.raises(ValueError, match=r"built with batch=2: y must have shape \(2,\)"):
        ctrl.step(np.ones(3), np.zeros(3))
    with pytest.raises(ValueError, match="built with batch=None: r and y must be numbers"):
        IMC(NOMINAL, 2.0, DT).step(np.ones(2), np.zeros(2))
    with pytest.raises(ValueError, match="r and y must be finite"):
        IMC(NOMINAL, 2.0, DT).step(1.0, np.nan)


def test_high_pass_prefilter_removes_a_constant_input_disturbance_from_the_estimate():
    # A constant load on the plant input is an input the estimator does not see: least squares
    # on raw data fits it into a wrong gain; high-passed data carry no constant.
    plant = FOPTD(2.0, 10.0, 2.0)
    est = {}
    for pf in (None, 0.05):
        ctrl = AIMC(NOMINAL, 2.0, DT, prefilter=pf)
        res = simulate(plant, ctrl, 1200.0, DT, reference=square,
                       disturbance=Disturbance(input=0.5))
        m = ctrl.model
        est[pf] = ARX.from_theta(res.theta[-1], m.na, m.nb, m.nk, DT)
    assert abs(est[None].dcgain() - 2.0) > 0.3
    assert est[0.05].dcgain() == pytest.approx(2.0, rel=1e-6)
    assert est[0.05].poles()[0].real == pytest.approx(math.exp(-DT / 10.0), rel=1e-6)


def test_band_pass_prefilter_keeps_measurement_noise_out_of_a_fast_sampled_estimate():
    # A short-period-like loop (ωn 7.6 rad/s) sampled at 50 Hz: white noise on y in the
    # regressor biases least squares (errors in variables) far below the true gain at the
    # loop bandwidth 1/λ; band-passed data (1–25 rad/s) keep the estimate near it.
    dt, lam = 0.02, 0.2
    G = control.tf([17.8, 40.3], [1.0, 6.54, 58.2])
    true = DelayedTF(G, 0.06)
    nominal = DelayedTF(control.tf([14.7, 24.9], [1.0, 4.87, 45.7]), 0.06)
    w = 1.0 / lam
    truth = abs(control.sample_system(G, dt, "zoh")(np.exp(1j * w * dt)))  # the delay: |·| = 1

    def ref(t):
        return 0.05 * np.where((np.asarray(t) // 2) % 2 == 0, 1.0, -1.0)

    for noise in (0.002, 0.005):
        gains = {}
        for pf in (None, (1.0, 25.0)):
            ctrl = AIMC(nominal, lam, dt, forgetting=0.995, prefilter=pf)
            res = simulate(true, ctrl, 60.0, dt, reference=ref, noise=noise, seed=1)
            m = ctrl.model
            est = ARX.from_theta(res.theta[-1], m.na, m.nb, m.nk, dt)
            gains[pf] = abs(est.frequency_response([w])[0])
        assert gains[None] < 0.6 * truth, noise
        assert gains[1.0, 25.0] == pytest.approx(truth, rel=0.1), noise


@pytest.mark.parametrize("bad", [0.0, -1.0, (5.0, 1.0), (1.0, 2.0, 3.0), (1.0, math.nan)])
def test_prefilter_rejects_bad_corners(bad):
    with pytest.raises(ValueError, match="prefilter must be"):
        AIMC(NOMINAL, 2.0, DT, prefilter=bad)


@pytest.mark.parametrize("cls", [IMC, AIMC])
def test_controllers_take_a_transfer_function_with_a_delay(cls):
    # K e^{-θs}/(Ts+1) as a python-control TransferFunction plus delay= is the FOPTD itself.
    tf = cls(control.tf([1.0], [10.0, 1.0]), 2.0, DT, delay=2.0)
    fo = cls(NOMINAL, 2.0, DT)
    np.testing.assert_allclose(tf.model.theta, fo.model.theta, rtol=1e-12)
    a = simulate(NOMINAL, tf, 60.0, DT, reference=square)
    b = simulate(NOMINAL, fo, 60.0, DT, reference=square)
    np.testing.assert_allclose(a.u, b.u, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="already carries its delay"):
        cls(NOMINAL, 2.0, DT, delay=1.0)
    with pytest.raises(TypeError, match="TransferFunction"):
        cls("tank", 2.0, DT)


def test_result_signals_are_explicit_fields():
    res = simulate(NOMINAL, AIMC(NOMINAL, 2.0, DT), 20.0, DT)
    assert res.ym.shape == res.y.shape and res.theta.shape == (res.t.size, 2)
    np.testing.assert_array_equal(res.dhat, res.signals["dhat"])
    assert simulate(NOMINAL, PID(PIDGains(1.0, 10.0), DT), 5.0, DT).ym is None
    with pytest.raises(AttributeError):
        res.not_a_signal  # noqa: B018


def test_aimc_survives_an_estimator_overflow_keeping_its_last_good_model():
    # A measurement of 1e160 is finite, but its estimator update would overflow (φᵀFφ beyond
    # the float range): the controller must not raise in flight; it keeps the model in use and
    # counts the refusal.
    ctrl = AIMC(NOMINAL, 2.0, DT, batch=2)
    for k in range(40):
        ctrl.step(np.ones(2), np.full(2, 0.02 * k))
    model = ctrl.current_model(1).theta
    ctrl.step(np.ones(2), np.array([0.8, 1e160]))
    ctrl.step(np.ones(2), np.array([0.8, 1e160]))  # −y(k−1) = −1e160 is in φ now
    assert ctrl.rls.skipped.tolist() == [0, 1]
    assert ctrl.log["status"][1] == STATUS.index("refused")
    np.testing.assert_array_equal(ctrl.current_model(1).theta, model)
    assert np.all(np.isfinite(ctrl.rls.theta)) and np.all(np.isfinite(ctrl.rls.covariance))
    assert ctrl.summary()["supervisor"]["refused"] == 1
    for _ in range(3):  # once the sample has left the regressor, the loop runs on
        assert np.all(np.isfinite(ctrl.step(np.ones(2), np.array([0.8, 0.9]))))
    assert ctrl.log["status"][1] != STATUS.index("refused")


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"forgetting": 2}, ValueError, r"forgetting must lie in \(0.0, 1.0\]; got 2"),
    ({"forgetting": "0.9"}, TypeError, "forgetting must be a real number"),
    ({"estimator": {"f0": 1.0}}, TypeError, "estimator must be an EstimatorOptions"),
    ({"supervisor": 3}, TypeError, "supervisor must be a SupervisorOptions"),
    ({"structure": (1, 2, 3)}, TypeError, "structure must be a ModelStructure"),
    ({"adaptive_lambda": {"lam_mx": 3.0}}, TypeError, "adaptive_lambda got unknown option"),
    ({"adaptive_lambda": "yes"}, TypeError, "adaptive_lambda must be True, False or a dict"),
    ({"mrac": {"sign": -1}}, TypeError, "mrac got unknown option"),
    ({"prefilter": "fast"}, TypeError, "prefilter must be a high-pass corner"),
])
def test_aimc_refuses_bad_options_at_construction(kwargs, error, match):
    with pytest.raises(error, match=match):
        AIMC(NOMINAL, 2.0, DT, **kwargs)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"f0": -1.0}, "f0 must be > 0"), ({"forgetting_rate": 1.0}, "forgetting_rate must lie"),
    ({"trace_max": 0.0}, "trace_max must be > 0"), ({"dead_zone": -1.0}, "dead_zone must be"),
])
def test_estimator_options_are_checked_when_made(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EstimatorOptions(**kwargs)


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"controller": None}, TypeError, r"controller must be a controller with reset\(\) and "
                                      r"step\(r, y\).*lacks reset\(\), step\(\)"),
    ({"controller": object()}, TypeError, "controller must be a controller"),
    ({"plant": None}, TypeError, "plant must be an FOPTD"),
    ({"seed": "seven"}, TypeError, "seed must be an int, a sequence of ints or None"),
    ({"seed": 1.5}, TypeError, "seed must be an int"),
    ({"disturbance": 3.0}, TypeError, "disturbance must be a Disturbance"),
    ({"t_final": 1e300}, ValueError, r"t_final / dt = 2e\+300 samples"),
])
def test_simulate_refuses_bad_arguments_naming_them(kwargs, error, match):
    args = {"plant": NOMINAL, "controller": IMC(NOMINAL, 2.0, DT), "t_final": 5.0, "dt": DT}
    with pytest.raises(error, match=match):
        simulate(**{**args, **kwargs})


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"reference_model": "ab"}, TypeError, "reference_model must be a pair"),
    ({"reference_model": None}, TypeError, "reference_model must be a pair"),
    ({"reference_model": (math.nan, 1.0)}, ValueError, "reference_model am must be finite"),
    ({"terms": 3}, TypeError, "terms must be a tuple"),
    ({"bounds": [1.0]}, TypeError, r"bounds must be a pair \(lower, upper\)"),
    ({"bounds": ([1.0, 1.0, 1.0], [0.0, 0.0])}, ValueError, "bounds upper must be a number"),
    ({"gamma": 1e300, "dt": 1e10}, ValueError, "gamma·dt must be a positive finite step"),
])
def test_mrac_refuses_bad_options_naming_them(kwargs, error, match):
    args = {"reference_model": (2.0, 2.0), "dt": DT}
    with pytest.raises(error, match=match):
        MRAC(**{**args, **kwargs})


def test_step_at_checks_its_arguments_when_made():
    with pytest.raises(TypeError, match="t0 must be a real number"):
        step_at("soon")


def test_mrac_takes_a_single_term_as_a_string():
    assert MRAC((2.0, 2.0), DT, terms="uc").terms == ("uc",)


def test_a_checked_step_refuses_a_nonfinite_output():
    pid = PID(PIDGains(1e300, 1.0), DT)
    with pytest.raises(ValueError, match=r"controller output became non-finite .*r and y up to"):
        pid.step(1e300, -1e300)
