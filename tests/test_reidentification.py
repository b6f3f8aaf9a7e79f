"""Re-identification after a change of the plant, and the supervisor's protection against bad
data: AIMC on a short-period-like plant with a first-order actuator lag (written out by hand
here, discretised by python-control), simulated sample by sample in the test.

Ground truth: the plant's own coefficients and python-control's frequency response of the
plant; nothing is taken from the code under test.
"""

import math

import control
import numpy as np
import pytest

from aimc import AIMC
from aimc.controllers import EstimatorOptions, SupervisorOptions

DT = 0.02
LAM = 0.2
W = 1.0 / LAM  # the design bandwidth, where the model's gain matters most
# q/δe of a short period (ωn ≈ 7.6 rad/s, ζ ≈ 0.36) times a 0.05 s actuator lag
PLANT = control.tf([17.8, 40.1], [0.05, 1.33, 9.43, 58.0])
PLANT_D = control.c2d(PLANT, DT, "zoh")
_NUM = np.asarray(PLANT_D.num[0][0], dtype=float)
_DEN = np.asarray(PLANT_D.den[0][0], dtype=float)
A_TRUE = _DEN[1:] / _DEN[0]  # y(k) = −A_TRUE·[y(k−1), y(k−2), y(k−3)] + B_TRUE·[u(k−1) …]
B_TRUE = _NUM / _DEN[0]
PREFILTER = (1.0, 25.0)
#: a faster estimator than the autopilot's default: a large-but-bounded covariance, a 10 %
#: margin, the outlier limit and simulation errors (docs/faults.md: re-identification)
ESTIMATOR = EstimatorOptions(f0=1e3, trace_max=1e5)
SUPERVISOR = SupervisorOptions(margin=0.1, outlier_limit=4.0, criterion="simulation")
PREDICTION = SupervisorOptions(margin=0.1, outlier_limit=4.0)


def true_gain(k: float) -> float:
    """|G(e^{jω dt})| of the discretised plant at the design bandwidth, times the gain k."""
    return k * float(abs(PLANT_D(np.exp(1j * W * DT))))


def run(supervisor, *, k_after=1.0, t_change=20.0, t_end=40.0, burst=None, seed=0,
        noise=0.002, amplitude=0.05, period=2.0):
    """Run the loop: a square-wave reference (±``amplitude``, ``period`` s), white measurement
    noise,
    the plant's gain × ``k_after`` from ``t_change``, and optionally a burst (t0, t1) of wild
    measurements (unit normal, some twenty times the signal). Returns (t, model gain at W)."""
    rng = np.random.default_rng(seed)
    ctrl = AIMC(PLANT, LAM, DT, forgetting=0.995, prefilter=PREFILTER, estimator=ESTIMATOR,
                supervisor=supervisor)
    yh, uh = np.zeros(3), np.zeros(3)
    t_out, g_out = [], []
    for i in range(round(t_end / DT)):
        t = i * DT
        k = k_after if t >= t_change else 1.0
        y = -A_TRUE @ yh + k * (B_TRUE @ uh)
        yh = np.roll(yh, 1)
        yh[0] = y
        y_meas = y + noise * rng.standard_normal()
        if burst is not None and burst[0] <= t < burst[1]:
            y_meas = rng.standard_normal()
        r = amplitude * math.copysign(1.0, math.sin(2.0 * math.pi * t / period))
        u = ctrl.step(r, y_meas)
        uh = np.roll(uh, 1)
        uh[0] = u
        t_out.append(t)
        g_out.append(ctrl.model_gain(W))
    return np.array(t_out), np.array(g_out)


def test_plant_discretisation_by_hand():
    # the test's own plant: steady-state gain of the ZOH model equals the continuous one
    assert B_TRUE.sum() / (1.0 + A_TRUE.sum()) == pytest.approx(40.1 / 58.0, rel=1e-9)


@pytest.mark.parametrize("k_after", [1.8, 0.5])
@pytest.mark.parametrize("seed", [0, 1])
def test_reidentification_moves_the_model_toward_the_plant(k_after, seed):
    # five seconds after the gain changes the model's gain at 1/λ is closer to the plant's
    # than 0.6 times the old model's error, and stays so (measured: 0.3–0.5 at k = 0.5; the
    # issue's 15 % five seconds after the change is not reached here: 12–33 % over seeds)
    t, g = run(SUPERVISOR, k_after=k_after, seed=seed)
    late = t >= 20.0 + 5.0
    err = np.abs(g[late] / true_gain(k_after) - 1.0)
    err_old = abs(1.0 / k_after - 1.0)
    assert err.max() <= 0.6 * err_old
    # before the change the model stayed near the plant (the nominal is the plant)
    early = (t > 10.0) & (t < 20.0)
    assert np.abs(g[early] / true_gain(1.0) - 1.0).max() <= 0.05


@pytest.mark.parametrize("supervisor", [SUPERVISOR, PREDICTION], ids=["simulation", "prediction"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_burst_of_wild_measurements_not_adopted(seed, supervisor):
    t, g = run(supervisor, burst=(20.0, 20.4), seed=seed)
    after = t > 10.0
    assert np.abs(g[after] / true_gain(1.0) - 1.0).max() <= 0.05


def test_burst_adopted_without_outlier_limit():
    # the same burst decides the plain prediction-error comparison for the estimator's whole
    # memory: without the limit a corrupted estimate becomes the internal model
    t, g = run(SupervisorOptions(margin=0.1), burst=(20.0, 20.4), seed=0)
    assert np.abs(g[t > 10.0] / true_gain(1.0) - 1.0).max() > 0.2


def test_outlier_limit_checked():
    with pytest.raises(ValueError, match="outlier_limit"):
        SupervisorOptions(outlier_limit=0.0)
    assert SupervisorOptions().outlier_limit is None  # off by default


def test_outlier_limit_bounds_the_comparison_by_hand():
    # the supervisor's kernel on one sample: a quiet history (J = 1e-6 for both models), then
    # y = 1 with every regressor zero, so that both a-priori errors are 1. Without the limit
    # J moves to w·1e-6 + (1 − w)·1; with limit 4 to w·1e-6 + (1 − w)·16e-6 (by hand)
    from aimc.adaptation.rls import UPDATED
    from aimc.controllers.aimc import STATUS, supervise_kernel

    w = 0.995

    def comparison(clip):
        theta = np.array([[0.5, 1.0]])  # ARX(1, 1): the estimate, equal to the model in use
        a, b = theta[:, :1].copy(), theta[:, 1:].copy()
        J = np.full((1, 2), 1e-6)
        status = np.zeros(1, dtype=np.int64)
        counts = np.zeros(len(STATUS), dtype=np.int64)
        supervise_kernel.pick(1)(theta, np.array([1.0]), np.zeros((1, 2)), np.array([1.0]), J,
                                 w, 0.0, 1, 0.999, 2.0, 0.2, 5.0, 1.0, 0.0, 2.0, clip, False,
                                 np.zeros((1, 2, 1)), a, b, np.array([UPDATED]), status, counts)
        return J[0]

    assert comparison(0.0) == pytest.approx([w * 1e-6 + (1 - w) * 1.0] * 2, rel=1e-12)
    assert comparison(4.0) == pytest.approx([w * 1e-6 + (1 - w) * 16e-6] * 2, rel=1e-12)


def test_simulation_errors_by_hand():
    # ARX(1, 1): estimate y = 0.5 y(k−1) + 1.0 u(k−1), model in use 0.5 y(k−1) + 2.0 u(k−1), no
    # simulated history, u(k−1) = 0.1, y = 0.1: the estimate simulates 0.1 (error 0), the model
    # in use 0.2 (error 0.1); J = 1e-3 for both and w = 0.9 give J0 = 0.9e-3 and
    # J1 = 0.9e-3 + 0.1·0.01; the estimate passes every check (pole 0.5, gains as the nominal's
    # given) and is adopted with its simulated history
    from aimc.adaptation.rls import UPDATED
    from aimc.controllers.aimc import STATUS, supervise_kernel

    theta = np.array([[-0.5, 1.0]])
    a, b = np.array([[-0.5]]), np.array([[2.0]])
    J = np.full((1, 2), 1e-3)
    X = np.zeros((1, 2, 1))
    status = np.zeros(1, dtype=np.int64)
    counts = np.zeros(len(STATUS), dtype=np.int64)
    phi = np.array([[-0.3, 0.1]])  # −y(k−1) is not used by the simulation
    supervise_kernel.pick(1)(theta, np.array([0.0]), phi, np.array([0.1]), J, 0.9, 0.0, 1,
                             0.999, 2.0, 0.2, 5.0, 1.0, 0.0, 2.0, 0.0, True, X, a, b,
                             np.array([UPDATED]), status, counts)
    assert J[0] == pytest.approx([0.9e-3, 0.9e-3 + 0.1 * 0.01], rel=1e-12)
    assert status[0] == STATUS.index("updated")
    assert a[0, 0] == -0.5 and b[0, 0] == 1.0
    assert X[0, 0, 0] == pytest.approx(0.1) and X[0, 1, 0] == pytest.approx(0.1)


@pytest.mark.parametrize("seed", [0, 1])
def test_simulation_criterion_keeps_the_true_model_in_a_quiet_loop(seed):
    # no change of the plant and the nominal is the plant: one-step prediction errors let the
    # noise-biased least-squares estimate in (its gain at 1/λ drifts over 10 % low); the
    # simulation errors keep the true model
    kw = dict(t_end=60.0, t_change=math.inf, seed=seed, period=4.0)
    t, g = run(PREDICTION, **kw)
    assert np.abs(g[t > 10.0] / true_gain(1.0) - 1.0).max() > 0.1
    t, g = run(SUPERVISOR, **kw)
    assert np.abs(g[t > 10.0] / true_gain(1.0) - 1.0).max() <= 0.02


def test_criterion_checked():
    with pytest.raises(ValueError, match="criterion"):
        SupervisorOptions(criterion="output-error")
    assert SupervisorOptions().criterion == "prediction"


# -- the change detector: covariance resetting and a probing doublet ----------------------------

def _detector_state(cd, n=1, params=4):
    from aimc.controllers.aimc import _CH_COUNT, _CH_SINCE

    S = np.zeros((n, 4))
    S[:, _CH_SINCE] = -cd.long
    S[:, _CH_COUNT] = -1.0
    cfg = np.array([DT / cd.short, DT / cd.long, cd.ratio, cd.reset, cd.holdoff, DT,
                    cd.amplitude, cd.delay, cd.period])
    U = np.tile(np.triu(np.full((params, params), 0.3)), (n, 1, 1))
    D = np.full((n, params), 0.5)
    return S, cfg, U, D


def test_change_kernel_by_hand():
    """A steady error, then a jump: the two exponential means by hand, the detection only
    after long + holdoff and only where armed, the covariance reset to reset·I, the doublet
    delay later (+amplitude for half its period, −amplitude for the rest), then nothing."""
    from aimc.controllers import ChangeDetector
    from aimc.controllers.aimc import change_kernel

    cd = ChangeDetector(ratio=9.0, short=0.2, long=5.0, holdoff=3.0, reset=100.0,
                        amplitude=0.1, period=1.0, delay=0.5)
    S, cfg, U, D = _detector_state(cd, n=2)
    armed = np.array([True, False])
    probe, counts = np.zeros(2), np.zeros(2, dtype=np.int64)
    short = long_ = 0.0
    steps = round(9.0 / DT)  # quiet error for 9 s (> long + holdoff = 8 s), then a jump
    history, fired = [], None
    for k in range(steps + 200):
        e = 0.01 if k < steps else 0.1
        short += DT / 0.2 * (e * e - short)
        long_ += DT / 5.0 * (e * e - long_)
        change_kernel(np.array([e, e]), S, cfg, armed, U, D, probe, counts)
        assert S[0, 0] == pytest.approx(short, rel=1e-12)
        assert S[0, 1] == pytest.approx(long_, rel=1e-12)
        settled = (k + 1) * DT >= cd.long + cd.holdoff  # the first detection's earliest
        if fired is None and settled and short > 9.0 * long_:
            fired = k  # the first sample whose short mean exceeds 9 times the long one
        history.append(probe[0])
    assert steps < fired < steps + 5  # the jump, within a few samples
    assert counts.tolist() == [1, 0]  # once (the holdoff), only where armed
    np.testing.assert_array_equal(U[0], np.eye(4))
    np.testing.assert_array_equal(D[0], np.full(4, 100.0))
    np.testing.assert_array_equal(D[1], np.full(4, 0.5))  # not armed: untouched
    np.testing.assert_array_equal(U[1], np.triu(np.full((4, 4), 0.3)))
    p = np.array(history)
    assert np.all(p[: fired + 1] == 0.0)
    delay, half = round(0.5 / DT), round(0.5 / DT)
    start = fired + delay  # the sample delay after the detection
    assert np.all(p[fired + 1: start] == 0.0)
    assert np.all(p[start: start + half] == 0.1)
    assert np.all(p[start + half: start + 2 * half] == -0.1)
    assert np.all(p[start + 2 * half:] == 0.0)


def test_no_change_before_long_plus_holdoff():
    """A jump 2 s after the start (the means not yet settled) is not a detection."""
    from aimc.controllers import ChangeDetector
    from aimc.controllers.aimc import change_kernel

    cd = ChangeDetector()
    S, cfg, U, D = _detector_state(cd)
    probe, counts = np.zeros(1), np.zeros(1, dtype=np.int64)
    for k in range(round(7.9 / DT)):
        e = 0.01 if k < round(2.0 / DT) else 1.0
        change_kernel(np.array([e]), S, cfg, np.ones(1, bool), U, D, probe, counts)
    assert counts[0] == 0


def test_change_detector_options_checked():
    from aimc.controllers import ChangeDetector

    for kwargs, name in (({"ratio": 1.0}, "ratio"), ({"short": 0.0}, "short"),
                         ({"short": 5.0, "long": 5.0}, "short"), ({"holdoff": -1.0}, "holdoff"),
                         ({"reset": 0.0}, "reset"), ({"amplitude": -0.1}, "amplitude"),
                         ({"period": 0.0}, "period"), ({"delay": float("nan")}, "delay")):
        with pytest.raises(ValueError, match=name):
            ChangeDetector(**kwargs)
    with pytest.raises(TypeError, match="change must be a ChangeDetector"):
        AIMC(control.tf([1.0], [1.0, 1.0]), 1.0, 0.1, change={"ratio": 9.0})


@pytest.mark.parametrize("fault", ["elevator=0.5@h=30", "elevator=1.8@h=30"])
def test_reidentify_preset_follows_an_elevator_fault_in_still_air(fault):
    """The issue's bound on a short flight: with REIDENTIFY the model's gain at 1/λ0 is within
    15 % of the aircraft's (pitch_rate_gain, the short period's derivatives) from 5 s after the
    fault to touchdown, the detector firing once, at the fault; without a fault it never fires."""
    from aimc.autoland import design_autopilot, fly
    from aimc.autoland.autopilot import REIDENTIFY
    from aimc.experiments.fault_study import _gains
    from aimc.uav.faults import parse_faults

    design = design_autopilot()
    res = fly("aimc", seed=1, batch=3, design=design, faults=parse_faults(fault),
              aimc_options=REIDENTIFY, compiled=True)
    worst = [_gains(res, i, 1.0 / design.lam_q)["worst error"] for i in range(3)]
    assert max(worst) <= 0.15, worst
    assert res.series["supervisor"]["changes_detected"] == [1, 1, 1]
    calm = fly("aimc", seed=1, batch=3, design=design, aimc_options=REIDENTIFY, compiled=True)
    assert calm.series["supervisor"]["changes_detected"] == [0, 0, 0]
