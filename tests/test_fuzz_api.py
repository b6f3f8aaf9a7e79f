"""Fuzzing the cheap paths of the public API: constructors, single steps, design functions,
discretisation and short simulations, fed numbers that are NaN, ±inf, huge, tiny, negative,
zero, or not numbers at all.

Every call must end in one of two ways: a finite result, or a ``ValueError``/``TypeError`` whose
message names the argument that was fuzzed (as a word). Any other exception, and any result
holding a non-finite number, is a failure.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aimc import (
    AIMC,
    ARX,
    FOPTD,
    IMC,
    MRAC,
    PID,
    SOPTD,
    AdaptiveFilterLaw,
    ARXEstimator,
    DelayedTF,
    DiscreteIMCDesign,
    IMCDesign,
    InstrumentalVariableARX,
    PIDGains,
    RecursiveLeastSquares,
    SimulationError,
    SimulationResult,
    design_imc,
    design_imc_discrete,
    imc_pid,
    robust_lambda,
    simc_pi,
    simulate,
    ziegler_nichols,
)
from aimc.autoland.flare import Flare
from aimc.autoland.runway import Runway
from aimc.campaigns.statistics import wilson_interval
from aimc.controllers import ChangeDetector, EstimatorOptions, ModelStructure, SupervisorOptions
from aimc.controllers.aimc import data_filter
from aimc.experiments.flare_study import rice_touchdown_sink
from aimc.experiments.identifiability import least_squares_gain
from aimc.jsbsim.model import SurfaceMap, geometric_height
from aimc.uav.airframe import Airframe
from aimc.uav.atmosphere import R_EARTH
from aimc.uav.faults import KINDS, check_faults

SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -1e-300, 0.0, -0.0, -1.0, 1.0,
           0.5, 2.0, 1e10, -1e10, 0, -3, 7, 1]
NOT_NUMBERS = ["1", "abc", None, True, False, [1.0], [], (1.0, 2.0, 3.0), {"a": 1}, b"x", 1j,
               object(), np.array([1.0, 2.0])]
#: Any number, with the special values often.
NUMBERS = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(-10**6, 10**6))
#: Anything a caller might pass by mistake.
VALUES = st.one_of(NUMBERS, st.sampled_from(NOT_NUMBERS),
                   st.lists(st.sampled_from(SPECIAL), min_size=0, max_size=4))

#: Examples per test: capped so the module runs in well under a minute on two busy cores;
#: AIMC_FUZZ_SCALE=10 (for example) fuzzes ten times longer.
SCALE = float(os.environ.get("AIMC_FUZZ_SCALE", "1"))
FUZZ = settings(max_examples=int(80 * SCALE), deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
FEW = settings(max_examples=int(25 * SCALE), deadline=None,
               suppress_health_check=[HealthCheck.too_slow])

DT = 0.5
NOMINAL = FOPTD(1.0, 10.0, 2.0)


# -- the oracle -------------------------------------------------------------------------------

def assert_finite(x, where="result"):
    """Every number in ``x`` is finite (PIDGains.ti may be inf: no integral action)."""
    if x is None or isinstance(x, str | bool):
        return
    if isinstance(x, PIDGains):
        for f in ("kp", "td", "tau_f", "lag"):
            assert_finite(getattr(x, f), f"{where}.{f}")
        assert x.ti > 0.0, f"{where}.ti = {x.ti}"
        return
    if isinstance(x, IMCDesign):
        assert_finite([x.lam, x.q.num_array[0, 0], x.q.den_array[0, 0]], where)
        return
    if isinstance(x, DiscreteIMCDesign):
        assert_finite([x.lam, x.alpha, x.q_num, x.q_den, x.g_plus_num], where)
        return
    if isinstance(x, ARX):
        assert_finite([x.a, x.b, x.dt], where)
        return
    if isinstance(x, SimulationResult):
        assert_finite([x.y, x.u, x.y_meas], where)
        return
    if isinstance(x, control.TransferFunction):
        assert_finite([x.num_array[0, 0], x.den_array[0, 0]], where)
        return
    if dataclasses.is_dataclass(x):
        for f in dataclasses.fields(x):
            assert_finite(getattr(x, f.name), f"{where}.{f.name}")
        return
    if isinstance(x, list | tuple):
        for i, v in enumerate(x):
            assert_finite(v, f"{where}[{i}]")
        return
    if isinstance(x, np.ndarray | float | int | np.number):
        arr = np.asarray(x)
        if arr.dtype.kind in "fc":
            assert np.all(np.isfinite(arr)), f"{where} is not finite: {x!r}"


def names_one_of(exc: BaseException, names) -> bool:
    msg = str(exc)
    return any(re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", msg)
               for n in names)


def outcome(call, names, then=None):
    """Run ``call()``: a finite result, or a ValueError/TypeError naming one of ``names``. With
    ``then``, ``then(result)`` must end the same way (the fuzzed value may show only there)."""
    try:
        result = call()
        assert_finite(result)
        if then is not None:
            then(result)
    except (ValueError, TypeError) as exc:
        assert names_one_of(exc, names), (
            f"{type(exc).__name__} does not name {sorted(names)}: {exc}")
        return None
    return result


def fuzz_one(data, valid: dict, names=None):
    """``valid`` with one argument (drawn from ``names``, default all) replaced by a fuzzed
    value; returns (kwargs, the fuzzed name)."""
    name = data.draw(st.sampled_from(sorted(names or valid)), label="argument")
    value = data.draw(VALUES, label=name)
    return {**valid, name: value}, name


# -- constructors, then one checked step ------------------------------------------------------

def step_once(ctrl):
    """A controller just built takes one ordinary step, with a finite output."""
    u = ctrl.step(1.0, 0.5) if ctrl.batch is None else ctrl.step(np.ones(ctrl.batch),
                                                                  np.full(ctrl.batch, 0.5))
    assert_finite(u, "u")


CONSTRUCTORS = {
    "PID": (PID, dict(gains=PIDGains(2.0, 5.0, 0.5, 0.05), dt=DT, batch=None, limits=(-3, 3),
                      anti_windup="back-calculation", tt=None, b=1.0, c=0.0)),
    "PIDGains": (PIDGains, dict(kp=2.0, ti=5.0, td=0.5, tau_f=0.05, lag=0.0)),
    "IMC": (IMC, dict(nominal=NOMINAL, lam=2.0, dt=DT, n=1, batch=None, delay=0.0,
                      limits=None, rate_limit=None, zero_radius=1.0, ringing_distance=0.5)),
    "AIMC": (AIMC, dict(nominal=NOMINAL, lam=2.0, dt=DT, n=1, batch=2, delay=0.0,
                        forgetting=0.99, prefilter=None, adaptive_lambda=False, mrac=False,
                        limits=None, rate_limit=None, structure=None, estimator=None,
                        supervisor=None, change=None, zero_radius=1.0,
                        ringing_distance=0.5)),
    "MRAC": (MRAC, dict(reference_model=(2.0, 2.0), dt=DT, gamma=1.0, sign=1.0,
                        terms=("uc", "y"), bounds=None, theta0=None, batch=None)),
    "EstimatorOptions": (EstimatorOptions, dict(f0=10.0, forgetting_rate=None, trace_min=None,
                                                trace_max=None, reset_threshold=None,
                                                dead_zone=0.0)),
    "SupervisorOptions": (SupervisorOptions, dict(margin=0.0, gain_range=(0.2, 5.0),
                                                  pole_limit=0.999, outlier_limit=None,
                                                  criterion="prediction")),
    "ChangeDetector": (ChangeDetector, dict(ratio=9.0, short=0.2, long=5.0, holdoff=3.0,
                                            reset=100.0, amplitude=0.1, period=1.0,
                                            delay=0.5)),
}


@FUZZ
@given(data=st.data(), which=st.sampled_from(sorted(CONSTRUCTORS)))
def test_controller_constructors_and_a_first_step(data, which):
    make, valid = CONSTRUCTORS[which]
    kwargs, name = fuzz_one(data, valid)
    then = step_once if which in ("PID", "IMC", "AIMC", "MRAC") else None
    outcome(lambda: make(**kwargs), {name}, then)


@FEW
@given(data=st.data(), option=st.sampled_from(["adaptive_lambda", "mrac", "estimator",
                                               "structure", "change"]))
def test_aimc_option_objects_and_dicts(data, option):
    value = data.draw(VALUES, label="value")
    wrapped = {
        "adaptive_lambda": lambda v: {"lam_max": v},
        "mrac": lambda v: {"gamma": v},
        "estimator": lambda v: EstimatorOptions(f0=v),
        "structure": lambda v: ModelStructure(na=v),
        "change": lambda v: ChangeDetector(reset=v),
    }[option]

    def build():
        return AIMC(NOMINAL, 2.0, DT, **{option: wrapped(value)})

    names = {option, {"adaptive_lambda": "lam_max", "mrac": "gamma", "estimator": "f0",
                      "structure": "structure.na", "change": "reset"}[option]}
    outcome(build, names, step_once)


ESTIMATORS = {
    "RecursiveLeastSquares": (RecursiveLeastSquares, dict(
        n_params=2, theta0=None, f0=1000.0, forgetting=1.0, forgetting_rate=None, trace_min=None,
        trace_max=None, reset_threshold=None, reset_covariance=None, bounds=None, dead_zone=0.0,
        batch=None, on_nonfinite="raise")),
    "ARXEstimator": (ARXEstimator, dict(na=1, nb=1, nk=1, dt=1.0, batch=None, f0=1000.0,
                                        forgetting=1.0)),
    "InstrumentalVariableARX": (InstrumentalVariableARX, dict(
        na=1, nb=1, nk=1, dt=1.0, f0=1000.0, forgetting=1.0, n_init=None, theta0=None)),
    "AdaptiveFilterLaw": (AdaptiveFilterLaw, dict(
        lam0=1.0, dt=0.1, batch=None, lam_min=None, lam_max=None, settle_band=0.02,
        settle_time=0.0, ym_floor=None, kappa=1.0, memory="episode", step_threshold=1e-9)),
}


def first_update(est):
    if isinstance(est, RecursiveLeastSquares):
        shape = (est.n_params,) if est.batch is None else (est.batch, est.n_params)
        out = est.update(np.ones(shape), np.ones(shape[:-1]))
    elif isinstance(est, AdaptiveFilterLaw):
        out = est.step(1.0, 0.5, 0.4) if est.batch is None else est.step(
            np.ones(est.batch), np.full(est.batch, 0.5), np.full(est.batch, 0.4))
    elif getattr(est, "batch", None) is not None:
        out = est.update(np.ones(est.batch), np.ones(est.batch))
    else:
        out = est.update(1.0, 1.0)
    assert_finite(out, "first update")


@FUZZ
@given(data=st.data(), which=st.sampled_from(sorted(ESTIMATORS)))
def test_estimator_constructors_and_a_first_update(data, which):
    make, valid = ESTIMATORS[which]
    kwargs, name = fuzz_one(data, valid)
    outcome(lambda: make(**kwargs), {name}, first_update)


# -- single steps with fuzzed signals ----------------------------------------------------------

CONTROLLERS = {
    "PID": lambda: PID(PIDGains(2.0, 5.0, 0.5, 0.05), DT, limits=(-3, 3)),
    "IMC": lambda: IMC(NOMINAL, 2.0, DT),
    "AIMC": lambda: AIMC(NOMINAL, 2.0, DT, adaptive_lambda=True, mrac=True),
    "MRAC": lambda: MRAC((2.0, 2.0), DT),
}


@FUZZ
@given(which=st.sampled_from(sorted(CONTROLLERS)), r=VALUES, y=VALUES,
       fuzz=st.sampled_from(["r", "y", "both"]))
def test_controller_steps(which, r, y, fuzz):
    ctrl = CONTROLLERS[which]()
    r = 1.0 if fuzz == "y" else r
    y = 0.5 if fuzz == "r" else y
    names = {"r", "y"} if fuzz == "both" else {fuzz}
    for _ in range(3):  # a bad sample may show only once it is in the history
        if outcome(lambda: ctrl.step(r, y), names) is None:
            break


@FUZZ
@given(which=st.sampled_from(["IMC", "AIMC"]), data=st.data(),
       fuzz=st.sampled_from(["a", "b", "w"]))
def test_model_gain_of_fuzzed_coefficients_or_frequency(which, data, fuzz):
    """The internal model's gain of given coefficients: finite, or an error naming the
    argument fuzzed."""
    ctrl = CONTROLLERS[which]()
    a, b = ctrl.model_coefficients()
    kwargs = {"a": a, "b": b, "w": 0.3}
    kwargs[fuzz] = data.draw(VALUES, label=fuzz)
    outcome(lambda: ctrl.model_gain_of(**kwargs), {fuzz})
    outcome(lambda: ctrl.model_gain(kwargs["w"]), {"w"})


_RECORD = np.random.default_rng(0).normal(size=(2, 60))


@FUZZ
@given(data=st.data())
def test_least_squares_gain_fuzzed(data):
    """The least-squares bound's fit: finite, or an error naming the argument fuzzed."""
    valid = {"y": _RECORD[0], "u": _RECORD[1], "start": 4, "stop": 60, "na": 2, "nb": 2,
             "nk": 3, "omega": 5.0, "dt": 0.02, "offset": False}
    kwargs, name = fuzz_one(data, valid)
    names = {name, "u", "y"} if name in ("u", "y") else {name}
    outcome(lambda: least_squares_gain(**kwargs), names)


@FUZZ
@given(prefilter=st.one_of(VALUES, st.tuples(NUMBERS, NUMBERS)), dt=st.one_of(NUMBERS,
                                                                              st.just(0.02)))
def test_data_filter_fuzzed(prefilter, dt):
    """The estimator's data filter as coefficients: finite, or an error naming prefilter or dt."""
    outcome(lambda: data_filter(prefilter, dt), {"prefilter", "dt"})


@FUZZ
@given(which=st.sampled_from(["rls", "rls-skip", "arx", "iv", "law"]), a=VALUES, b=VALUES,
       fuzz=st.sampled_from(["first", "second", "both"]))
def test_estimator_updates(which, a, b, fuzz):
    est = {
        "rls": lambda: RecursiveLeastSquares(2),
        "rls-skip": lambda: RecursiveLeastSquares(2, on_nonfinite="skip"),
        "arx": lambda: ARXEstimator(1, 1, 1),
        "iv": lambda: InstrumentalVariableARX(1, 1, 1),
        "law": lambda: AdaptiveFilterLaw(1.0, 0.1),
    }[which]()
    first, second = {"rls": ("phi", "y"), "rls-skip": ("phi", "y"), "arx": ("u", "y"),
                     "iv": ("u", "y"), "law": ("r", "y")}[which]
    ordinary = ([1.0, 0.5] if first == "phi" else 1.0), 0.5
    x = a if fuzz != "second" else ordinary[0]
    z = b if fuzz != "first" else ordinary[1]
    if first == "phi" and fuzz != "second" and isinstance(a, float | int):
        x = [a, 1.0]  # a bad entry in a regressor of the right length
    names = {"first": {first}, "second": {second}, "both": {first, second}}[fuzz]
    for _ in range(3):
        call = (lambda: est.step(x, z, 0.4)) if which == "law" else (lambda: est.update(x, z))
        if outcome(call, names) is None:
            break


# -- design functions -----------------------------------------------------------------------

def _ziegler(**k):
    return ziegler_nichols(**k)


DESIGNS = {
    "design_imc": (design_imc, dict(G=NOMINAL, lam=2.0, delay=0.0, n=None)),
    "design_imc_discrete": (design_imc_discrete, dict(
        model=NOMINAL.discretize(DT), lam=2.0, n=1, zero_radius=1.0, ringing_distance=0.5)),
    "imc_pid": (imc_pid, dict(K=1.0, T=10.0, theta=2.0, lam=2.0, variant="paper")),
    "simc_pi": (simc_pi, dict(K=1.0, T=10.0, theta=2.0, tau_c=None)),
    "ziegler_nichols": (_ziegler, dict(G=NOMINAL, delay=0.0, kind="pid")),
}


@FUZZ
@given(data=st.data(), which=st.sampled_from(sorted(DESIGNS)))
def test_design_functions_one_argument(data, which):
    fn, valid = DESIGNS[which]
    kwargs, name = fuzz_one(data, valid)
    outcome(lambda: fn(**kwargs), {name})


@FUZZ
@given(K=NUMBERS, T=NUMBERS, theta=NUMBERS, lam=NUMBERS,
       rule=st.sampled_from(["imc_pid", "allpass", "simc_pi", "design_imc"]))
def test_foptd_rules_with_every_argument_extreme(K, T, theta, lam, rule):
    call = {
        "imc_pid": lambda: imc_pid(K, T, theta, lam),
        "allpass": lambda: imc_pid(K, T, theta, lam, variant="allpass"),
        "simc_pi": lambda: simc_pi(K, T, theta, tau_c=lam),
        "design_imc": lambda: design_imc(FOPTD(K, T, theta), lam),
    }[rule]
    outcome(call, {"K", "T", "theta", "lam", "tau_c", "G"})  # G: the model design_imc is given


@FEW
@given(data=st.data())
def test_robust_lambda_one_argument(data):
    valid = dict(G=NOMINAL, delay=0.0, uncertainty=lambda w: 0.2 + 0.0 * np.asarray(w), n=None,
                 omega=None, rtol=1e-9)
    kwargs, name = fuzz_one(data, valid, names=["G", "delay", "n", "omega", "rtol",
                                                "uncertainty"])
    outcome(lambda: robust_lambda(**kwargs), {name})


@FEW
@given(level=NUMBERS, slope=st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0]), n=st.integers(1, 3))
def test_robust_lambda_bounds_of_every_size(level, slope, n):
    def lm(w):
        return level + 0.0 * np.asarray(w) + np.asarray(w) ** slope * 1e-3

    outcome(lambda: robust_lambda(NOMINAL, uncertainty=lm, n=n), {"uncertainty", "l_m", "n"})


# -- models and discretisation -----------------------------------------------------------------

@FUZZ
@given(K=NUMBERS, T=NUMBERS, T2=NUMBERS, theta=NUMBERS, dt=NUMBERS,
       kind=st.sampled_from(["FOPTD", "SOPTD"]))
def test_process_models_and_their_discretisation(K, T, T2, theta, dt, kind):
    def make():
        return FOPTD(K, T, theta) if kind == "FOPTD" else SOPTD(K, T, T2, theta)

    names = {"K", "T", "theta"} | ({"T1", "T2"} if kind == "SOPTD" else set())
    model = outcome(make, names)
    if model is not None:
        outcome(lambda: model.frequency_response([0.0, 1.0]), {"omega", "num", "den"})
        outcome(lambda: model.discretize(dt), {"dt"})


@FUZZ
@given(data=st.data(), which=st.sampled_from(["ARX", "DelayedTF"]))
def test_model_constructors_one_argument(data, which):
    if which == "ARX":
        kwargs, name = fuzz_one(data, dict(a=[-0.5], b=[1.0, 0.5], nk=1, dt=1.0))
        model = outcome(lambda: ARX(**kwargs), {name})
        if model is not None:  # (at ω = 0 a pole at z = 1, a = [-1], is a true infinity)
            outcome(lambda: model.frequency_response([1.0]), {"omega", "a", "b"})
            outcome(lambda: model.simulate(np.ones(20)), {"u", name})
    else:
        kwargs, name = fuzz_one(data, dict(tf=control.tf([1.0], [10.0, 1.0]), delay=2.0))
        model = outcome(lambda: DelayedTF(**kwargs), {name})
        if model is not None:
            outcome(lambda: model.discretize(0.5), {"dt", "delay"})


@FEW
@given(a=st.lists(NUMBERS, min_size=0, max_size=3), b=st.lists(NUMBERS, min_size=0, max_size=3),
       u=st.lists(NUMBERS, min_size=1, max_size=5))
def test_arx_models_with_extreme_coefficients_simulate_or_say_why(a, b, u):
    model = outcome(lambda: ARX(a, b), {"a", "b"})
    if model is not None:
        outcome(lambda: model.simulate(u), {"u", "ARX.simulate"})


# -- a short simulation ------------------------------------------------------------------------

@FUZZ
@given(data=st.data(), controller=st.sampled_from(sorted(CONTROLLERS)))
def test_simulate_a_few_samples(data, controller):
    valid = dict(plant=NOMINAL, controller=CONTROLLERS[controller](), t_final=2 * DT, dt=DT,
                 reference=1.0, disturbance=None, noise=None, seed=None, batch=None,
                 limits=None, rate_limit=None)
    kwargs, name = fuzz_one(data, valid)
    names = {name} | ({"disturbance.input", "disturbance.output"} if name == "disturbance"
                      else set())
    try:
        outcome(lambda: simulate(**kwargs), names)
    except AssertionError:
        # A long run may diverge: the Lyapunov MRAC on a plant with dead time is unstable (its
        # docstring says so), and the engine stops it with a SimulationError naming the sample.
        if not (name == "t_final" and controller == "MRAC"):
            raise
        with pytest.raises(SimulationError, match=r"became non-finite at sample \d+"):
            simulate(**kwargs)


# -- what the fuzzer found, kept as fixed examples ---------------------------------------------

FOUND = [
    (lambda: imc_pid(1e-300, 1e300, 0.0, 1e-300), ValueError, r"imc_pid with K=1e-300.*kp = inf"),
    (lambda: imc_pid(1.0, 10.0, 2.0, 2.0, variant=np.array([1.0, 2.0])), ValueError,
     "variant must be one of"),
    (lambda: MRAC((2.0, 2.0), DT, sign=np.array([1.0, 2.0])), ValueError, "sign must be 1 or -1"),
    (lambda: design_imc(NOMINAL, 2.0, delay=np.array([1.0, 2.0])), TypeError,
     "delay must be a real number"),
    (lambda: design_imc(NOMINAL, 2.0, n=650), ValueError, r"\(λs \+ 1\)\^n with lam=2 and n=650"),
    (lambda: design_imc_discrete(NOMINAL.discretize(DT), 2.0, n=1245), ValueError,
     r"n must be a filter order from 1 to 100; got 1245"),  # once past the float range
    (lambda: design_imc(FOPTD(1e300, 7.0, 1e300), 1e300), ValueError,
     r"Q = Gm-\^-1 f with lam=1e\+300"),
    (lambda: FOPTD(8102432334.0, 4.5e-299, 1.0), ValueError,
     r"K=8\.10243e\+09, T=4\.5e-299 has coefficients beyond the float range"),
    (lambda: SOPTD(1e300, 1e-300, 1e-300, 1.0), ValueError, r"T1=1e-300, T2=1e-300"),
    (lambda: ARX([-0.99], [1.5e308]).frequency_response([0.01]), ValueError,
     "frequency response at omega=0.01 rad/s is beyond the float range"),
    (lambda: ARX("abc", [1.0]), TypeError, "a must be a real number or an array"),
    (lambda: AIMC(NOMINAL, 2.0, DT, structure=ModelStructure(na=304158)), ValueError,
     "structure.na"),
    (lambda: PID(PIDGains(2.0, 5.0), 8.98846567431158e307), ValueError,
     r"discrete PID coefficients .* at dt=8\.98847e\+307"),
    (lambda: simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 1.0, DT, noise=[]), ValueError,
     r"noise must be a number or have shape \(1,\)"),
    (lambda: simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 1.0, DT, seed=[]), ValueError,
     "seed must hold one seed per member"),
    (lambda: simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 1.0, DT, seed=b"x"), TypeError,
     "seed must be an int"),
    (lambda: simulate(NOMINAL, IMC(NOMINAL, 2.0, DT), 1.0, DT, reference="abc"), TypeError,
     "reference must be a real number"),
    (lambda: robust_lambda(NOMINAL, uncertainty=lambda w: 0.2 + 0 * w, omega=[1e300]), None,
     None),
    (lambda: simulate(NOMINAL, AIMC(NOMINAL, 2.0, DT), 2 * DT, DT, reference=3.96e307),
     ValueError, r"reference must lie within ±1e\+100"),
    (lambda: Flare().duration(2.2e-309), None, None),  # a subnormal sink: a bracket of 1e308 s
]


@pytest.mark.parametrize(("call", "error", "match"), FOUND)
def test_what_the_fuzzer_found(call, error, match):
    if error is None:
        assert_finite(call())
    else:
        with pytest.raises(error, match=match):
            call()


def test_metrics_of_a_diverging_run_are_inf_without_a_warning():
    from aimc.sim.metrics import step_metrics
    t = np.arange(3.0)
    m = step_metrics(t, np.ones(3), np.array([0.0, 1e200, 1e300]), np.zeros(3))
    assert m["ise"][0] == math.inf and not m["stable"][0]


# -- the flare, the runway and the campaign statistics ----------------------------------------

def _flare_then(flare):
    """A Flare just built gives a finite height, command and duration."""
    assert_finite([flare.height(0.5), flare.sink_command(1.0, 0.5), flare.duration(0.5)])


def _notch_numbers(pitch_loop, damping, above):
    """The coefficients of pitch_prefilter's notch (none: nothing to cancel)."""
    from aimc.autoland.loop_design import pitch_prefilter

    F = pitch_prefilter(pitch_loop, damping, above)
    return [] if F is None else np.concatenate([np.ravel(F.num[0][0]), np.ravel(F.den[0][0])])


LANDING_FUNCTIONS = {
    "Flare": (Flare, dict(min_height=1.0, max_height=3.0, time_constant=1.5, sink_target=0.25,
                          throttle_time=4.0, min_airspeed=1.2, sink_crossover=0.5,
                          sink_filter=0.1, derotation_time=0.15, law="time",
                          altimeter_blend=5.0, attitude_blend=1.0, sink_schedule=True,
                          pitch_prefilter=True),
              _flare_then),
    "Flare.duration": (lambda sink0: Flare().duration(sink0), dict(sink0=0.5), None),
    "pitch_prefilter": (lambda pitch_loop, damping, above: _notch_numbers(pitch_loop, damping,
                                                                            above),
                        dict(pitch_loop=control.tf([9.0], [1.0, 1.2, 9.0]), damping=0.7,
                             above=1.0), None),
    "Runway": (Runway, dict(threshold=-300.0, length=2000.0, width=30.0), None),
    "wilson_interval": (wilson_interval, dict(k=3, n=10, z=1.96), None),
    "rice_touchdown_sink": (rice_touchdown_sink, dict(mean=0.5, std=0.3), None),
}


@FUZZ
@given(h=NUMBERS, hf=st.floats(1e-3, 100.0), s0=st.floats(-340.0, 340.0),
       s_td=st.floats(1e-3, 10.0))
def test_height_law_command_stays_between_its_ends(h, hf, s0, s_td):
    """The height law's command (a ufunc the kernels call) for any height: between s_td and
    the start's sink, nan only for a nan height."""
    from aimc.autoland.flare import height_sink

    with np.errstate(invalid="ignore"):  # a nan height compares as invalid
        out = float(height_sink(h, hf, s0, s_td))
    if math.isnan(h):
        assert math.isnan(out)
    else:
        assert s_td - 1e-12 <= out <= max(s0, s_td) + 1e-9 * max(1.0, abs(s0))


def test_height_law_command_for_a_huge_height_does_not_overflow():
    """Found at 100 times the examples: h / h_f overflowed (with a warning) for h near the float
    range; the command is s₀ there, computed without a floating-point exception."""
    from aimc.autoland.flare import height_sink

    with np.errstate(all="raise"):
        assert float(height_sink(8.98846567431158e307, 0.5, 2.0, 1.0)) == 2.0


@FUZZ
@given(data=st.data(), which=st.sampled_from(sorted(LANDING_FUNCTIONS)))
def test_landing_functions_one_argument(data, which):
    fn, valid, then = LANDING_FUNCTIONS[which]
    kwargs, name = fuzz_one(data, valid)
    outcome(lambda: fn(**kwargs), {name}, then)


# -- in-flight faults ---------------------------------------------------------------------------

#: Each fault class (by its command-line kind) with a valid value, triggered by time or height.
FAULT_VALUES = {"elevator": 0.5, "elevator-rate": 0.5, "cg": 0.1, "mass": -40.0, "icing": 0.5,
                "engine": 0.5, "gyro-bias": 0.01, "gyro-dropout": 2.0, "altimeter-bias": -1.0,
                "altimeter-dropout": 2.0}


def _fault_then(fault):
    """A fault just built spells itself in the grammar and passes check_faults."""
    assert fault.spec.startswith(f"{fault.kind}=")
    assert check_faults([fault]) == (fault,)


@FUZZ
@given(data=st.data(), kind=st.sampled_from(sorted(FAULT_VALUES)),
       trigger=st.sampled_from(["at_time", "at_height"]))
def test_fault_constructors_one_argument(data, kind, trigger):
    valid = {"value": FAULT_VALUES[kind], "at_time": None, "at_height": None, trigger: 30.0}
    kwargs, name = fuzz_one(data, valid)
    outcome(lambda: KINDS[kind](**kwargs), {name}, _fault_then)


@FEW
@given(faults=st.one_of(VALUES, st.lists(VALUES, min_size=1, max_size=3)))
def test_check_faults_refuses_what_is_not_a_fault(faults):
    if faults is None or (isinstance(faults, list) and not faults):
        assert check_faults(faults) == ()
        return
    with pytest.raises(TypeError) as err:
        check_faults(faults)
    if isinstance(faults, list | tuple | str | bytes | np.ndarray | dict):
        assert "faults" in str(err.value), err.value


def test_check_faults_names_faults_for_a_number():
    with pytest.raises(TypeError, match="faults"):
        check_faults(1.0)


#: How a kind's values compose (docs/faults.md): the most extreme moment is whichever of them
#: push one way having triggered, the others not (the factors below 1 or above 1 together, the
#: negative or positive values together).
COMPOSED = {"elevator": (math.prod, 1.0), "elevator-rate": (math.prod, 1.0),
            "cg": (math.fsum, 0.0), "gyro-bias": (math.fsum, 0.0),
            "altimeter-bias": (math.fsum, 0.0)}


@FUZZ
@given(kind=st.sampled_from(sorted(COMPOSED)), data=st.data())
def test_faults_of_one_kind_compose_within_its_range_or_are_refused(kind, data):
    cls = KINDS[kind]
    one = cls(FAULT_VALUES[kind], at_time=0.0)  # the kind's range, as its own check says
    values = data.draw(st.lists(st.floats(-100.0, 100.0).filter(one._valid), min_size=1,
                                max_size=4), label="values")
    faults = [cls(v, at_time=float(i)) for i, v in enumerate(values)]
    combine, neutral = COMPOSED[kind]
    extremes = (combine([v for v in values if v < neutral]),
                combine([v for v in values if v > neutral]))
    fits = all(one._valid(x) for x in extremes)
    try:
        assert check_faults(faults) == tuple(faults)
    except ValueError as exc:
        assert len(values) > 1 and not fits, exc
        assert "together they can make" in str(exc) and kind in str(exc)
    else:
        assert len(values) == 1 or fits


@FUZZ
@given(severities=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=4))
def test_icing_faults_compose_within_the_worst_ice_or_are_refused(severities):
    from aimc.uav.faults import ICING_FACTORS, Icing

    faults = [Icing(s, at_time=float(i)) for i, s in enumerate(severities)]
    fits = all(min(1.0, F) - 1e-12 <= math.prod(1 + s * (F - 1) for s in severities)
               <= max(1.0, F) + 1e-12 for F in ICING_FACTORS.values())
    try:
        assert check_faults(faults) == tuple(faults)
    except ValueError as exc:
        assert not fits and "beyond the" in str(exc), exc
    else:
        assert fits


@FUZZ
@given(changes=st.lists(st.one_of(NUMBERS, st.floats(-1e4, 1e4)), max_size=4),
       mass=st.one_of(st.floats(1e-3, 1e6), st.sampled_from([200.0, 1.0])))
def test_check_mass_changes_fuzzed(changes, mass):
    from aimc.uav.faults import MassChange, check_mass_changes

    try:
        faults = [MassChange(v, at_time=1.0) for v in changes]
    except (TypeError, ValueError):
        return  # not a mass change (a non-finite number, say): its constructor's to refuse
    lo = (mass + math.fsum(min(v, 0.0) for v in changes)) / mass
    hi = (mass + math.fsum(max(v, 0.0) for v in changes)) / mass
    try:
        assert check_mass_changes(faults, mass) == pytest.approx((lo, hi), rel=1e-12)
    except ValueError as exc:
        assert lo < 0.1 or hi > 10.0, exc
        assert "mass changes" in str(exc)
    else:
        assert 0.1 <= lo and hi <= 10.0


# -- campaigns -------------------------------------------------------------------------------

SPEC_VALUES = st.one_of(VALUES, st.text(max_size=8), st.dictionaries(st.text(max_size=4),
                                                                     VALUES, max_size=2),
                        st.lists(st.lists(NUMBERS, max_size=4), max_size=3),
                        st.lists(st.text(max_size=20), max_size=3))


def _base_spec() -> dict:
    return {"campaign": {"name": "f", "landings": 3, "seed": 1, "aircraft": "uav200",
                         "flare": True},
            "grid": {"controller": ["aimc"], "wind": [[0, 0, 0]], "turbulence": ["light"],
                     "fault": ["none"], "engine": ["aimc"]}}


@FUZZ
@given(data=st.data())
def test_campaign_spec_with_one_key_fuzzed(data):
    """A spec with one key (or table) replaced, added or removed: read, or refused naming the
    key as ``[table] key`` (or the table)."""
    from aimc.campaigns import CampaignSpec, parse_spec

    raw = _base_spec()
    table = data.draw(st.sampled_from(["campaign", "grid", "sample", "extra"]), label="table")
    keys = {"campaign": [*list(raw["campaign"]), "colour"],
            "grid": [*list(raw["grid"]), "speed"],
            "sample": ["wind_scale", "wind_shape", "wind_max", "gusts"], "extra": ["x"]}[table]
    key = data.draw(st.sampled_from(keys), label="key")
    action = data.draw(st.sampled_from(["replace", "remove", "table"]), label="action")
    if table == "sample" and action != "table":
        raw["grid"].pop("wind")
        raw["sample"] = {"wind_scale": 4.0}
    if action == "table":
        raw[table] = data.draw(SPEC_VALUES, label="table value")
    elif action == "remove":
        raw.get(table, {}).pop(key, None)
    else:
        raw.setdefault(table, {})[key] = data.draw(SPEC_VALUES, label="value")
    try:
        spec = parse_spec(raw, "spec.toml")
    except (ValueError, TypeError) as exc:
        text = str(exc)
        assert f"[{table}]" in text or (table == "sample" and "[grid] wind" in text), text
        return
    assert isinstance(spec, CampaignSpec) and spec.cells


@FEW
@given(seed=VALUES, landings=st.one_of(VALUES, st.lists(st.integers(-3, 2**64), max_size=3)))
def test_landing_seeds_and_sampled_winds_with_odd_arguments(seed, landings):
    from aimc.campaigns import parse_spec
    from aimc.campaigns.seeds import landing_seeds, sampled_winds
    from aimc.campaigns.spec import WindSample

    cell = parse_spec(_base_spec()).cells[0]
    try:
        seeds = landing_seeds(seed, cell, landings)
    except (ValueError, TypeError) as exc:
        assert names_one_of(exc, {"campaign_seed", "landings"}), exc
        return
    assert seeds.dtype == np.int64 and np.all(seeds >= 0)
    w = sampled_winds(WindSample(4.0), seeds)
    assert np.all(np.isfinite(w)) and np.all(np.hypot(w[:, 0], w[:, 1]) <= 12.0)


@FEW
@given(data=st.data())
def test_run_campaign_refuses_odd_arguments_before_any_work(data, tmp_path_factory):
    from aimc.campaigns import parse_spec, run_campaign

    valid = {"spec": parse_spec(_base_spec()), "chunk": 10, "workers": 1, "quiet": True}
    kwargs, name = fuzz_one(data, valid, names=["spec", "chunk", "workers", "quiet"])
    value = kwargs[name]
    integral = isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
    if {"spec": lambda v: v is valid["spec"], "chunk": lambda v: integral and 1 <= v <= 2047,
            "workers": lambda v: v is None or (integral and v >= 1),
            "quiet": lambda v: isinstance(v, bool)}[name](value):
        return  # accepted: it would run a campaign
    out = tmp_path_factory.mktemp("campaign")
    spec = kwargs.pop("spec")
    try:
        run_campaign(spec, out / "c", **kwargs)
    except (ValueError, TypeError) as exc:
        assert names_one_of(exc, {name}), exc
        assert not (out / "c").exists()
        return
    raise AssertionError(f"{name}={kwargs.get(name, spec)!r} was accepted")


# -- the JSBSim engine's pure helpers and the airframe ------------------------------------------

#: A command mapping built by hand, the c172x elevator's: 28° up, 23° down (rad per unit at
#: JSBSim's 0.01745 rad per degree), a bias of 0.002 rad and stops at ±0.34 rad.
ELEVATOR_MAP = SurfaceMap("fcs/elevator-cmd-norm", "fcs/elevator-pos-rad", bias=0.002,
                          slope_lo=28 * 0.01745, slope_hi=23 * 0.01745, lo=-0.34, hi=0.34,
                          hysteresis=0.05)
DEFLECTIONS = st.floats(allow_nan=False, allow_infinity=True)


@FUZZ
@given(deflections=st.lists(DEFLECTIONS, min_size=1, max_size=8))
def test_surface_map_to_norm_is_a_bounded_monotone_command(deflections):
    x = np.sort(np.array(deflections, dtype=float))
    norm = ELEVATOR_MAP.to_norm(x)
    assert norm.shape == x.shape
    assert np.all(np.isfinite(norm)) and np.all(np.abs(norm) <= 1.0)
    assert np.all(np.diff(norm) >= 0.0), (x, norm)
    # beyond a stop, the stop's command (by hand: 0.338/0.40135 and −0.342/0.4886)
    for d, n in zip(x, norm, strict=True):
        if d >= 0.34:
            assert n == pytest.approx(0.338 / (23 * 0.01745), rel=1e-12)
        elif d <= -0.34:
            assert n == pytest.approx(-0.342 / (28 * 0.01745), rel=1e-12)


@FUZZ
@given(a=DEFLECTIONS, b=DEFLECTIONS)
def test_surface_map_to_norm_scalars_keep_their_order(a, b):
    lo, hi = min(a, b), max(a, b)
    assert float(ELEVATOR_MAP.to_norm(lo)) <= float(ELEVATOR_MAP.to_norm(hi))
    assert ELEVATOR_MAP.slope_at(a) in (ELEVATOR_MAP.slope_lo, ELEVATOR_MAP.slope_hi)


@FUZZ
@given(h1=st.floats(-1e4, 1e5), h2=st.floats(-1e4, 1e5))
def test_geometric_height_is_monotone(h1, h2):
    lo, hi = min(h1, h2), max(h1, h2)
    assert geometric_height(lo) <= geometric_height(hi)
    # above the geopotential height by h²/(r0 − h) (by hand; 2.52 m at 4,000 m)
    assert geometric_height(hi) - hi == pytest.approx(hi * hi / (R_EARTH - hi), abs=1e-6)


def test_geometric_height_by_hand():
    assert geometric_height(0.0) == 0.0
    assert geometric_height(4000.0) == pytest.approx(4002.5186, abs=1e-4)
    assert geometric_height(100.0) - 100.0 == pytest.approx(1.573e-3, rel=1e-3)


#: A valid airframe: the c172x's limits, gear and span, rounded.
AIRFRAME = dict(elevator_limits=(-0.34, 0.34), aileron_limit=0.30, rudder_limit=0.28,
                steer_limit=0.17, points=[[1.33, -0.11, 1.41], [-0.32, -1.38, 1.37],
                                          [-0.32, 1.17, 1.37], [-3.62, -0.11, 0.70]],
                span=10.97, stall_speed=21.0)


def _airframe_then(af):
    """An Airframe just built holds what it was given, as floats, its points read-only."""
    lo, hi = af.elevator_limits
    assert lo < 0.0 < hi
    assert af.points.shape == (4, 3) and not af.points.flags.writeable
    assert min(af.aileron_limit, af.rudder_limit, af.steer_limit, af.span, af.stall_speed) > 0


@FUZZ
@given(data=st.data())
def test_airframe_one_argument(data):
    kwargs, name = fuzz_one(data, AIRFRAME, names=[n for n in AIRFRAME
                                                   if n != "elevator_limits"])
    outcome(lambda: Airframe(name="fuzz", **kwargs), {name}, _airframe_then)


@FUZZ
@given(lo=st.floats(allow_infinity=False), hi=st.floats(allow_infinity=False))
def test_airframe_elevator_limits_of_two_numbers(lo, hi):
    outcome(lambda: Airframe(name="fuzz", **{**AIRFRAME, "elevator_limits": (lo, hi)}),
            {"elevator_limits"}, _airframe_then)



@FUZZ
@given(limits=st.one_of(VALUES, st.tuples(NUMBERS, NUMBERS)))
def test_airframe_elevator_limits_fuzzed(limits):
    outcome(lambda: Airframe(name="fuzz", **{**AIRFRAME, "elevator_limits": limits}),
            {"elevator_limits"}, _airframe_then)


@pytest.mark.parametrize("limits", [0.3, None, "ab", (-0.3,), (-0.3, 0.2, 0.1), ("a", 0.3),
                                    (-math.inf, 0.3), (-0.3, math.inf)],
                         ids=["number", "None", "string", "one", "three", "text", "-inf",
                              "inf"])
def test_airframe_refuses_elevator_limits_not_two_finite_reals(limits):
    with pytest.raises((ValueError, TypeError), match="elevator_limits"):
        Airframe(name="bad", **{**AIRFRAME, "elevator_limits": limits})


@FUZZ
@given(mass=st.floats(1.0, 1e4), cmq=st.floats(-500.0, 500.0, allow_subnormal=False),
       tail_x=st.floats(-3.0, -0.3))
def test_an_exported_parameter_file_reads_back_to_the_same_values(mass, cmq, tail_x):
    from aimc.jsbsim.export import params_toml
    from aimc.uav import load_params, parse_params

    try:
        params = load_params().with_values(mass={"mass": mass}, aero={"Cmq": cmq},
                                           gear={"tail": [tail_x, 0.0, 0.11]})
    except ValueError as exc:  # a combination the parameter file's checks refuse
        assert "[" in str(exc)
        return
    again = parse_params(params_toml(params), "round trip")
    assert again.values == params.values
    assert np.array_equal(again.vector(), params.vector())


@FUZZ
@given(text=st.one_of(st.text(max_size=40), st.integers(), st.none(), st.floats()))
def test_locate_names_an_aircraft_or_refuses_naming_it(text):
    from aimc.jsbsim.model import locate

    try:
        root, name = locate(text)
    except TypeError as exc:
        assert "aircraft must be" in str(exc)
        return
    except ValueError as exc:
        assert "aircraft" in str(exc)
        return
    assert (root / "aircraft" / name / f"{name}.xml").is_file()


@settings(max_examples=int(25 * SCALE), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.one_of(st.text(max_size=20), st.integers()))
def test_export_names_are_identifiers_or_refused(name, tmp_path):
    from aimc.jsbsim import export_jsbsim
    from aimc.uav import load_params

    try:
        path = export_jsbsim(load_params(), tmp_path, name=name)
    except TypeError as exc:
        assert "name must be a str" in str(exc)
        return
    except ValueError as exc:
        assert "name must be a simple identifier" in str(exc)
        return
    assert path == tmp_path / "aircraft" / name / f"{name}.xml" and path.is_file()


# -- touchdown metrics ------------------------------------------------------------------------

def _touchdown_state(data) -> np.ndarray:
    """A state (17,) of unit quaternion, one entry perhaps replaced by a special value."""
    X = np.zeros(17)
    X[6] = 1.0  # q0: level, heading north
    X[3] = 45.0
    if data.draw(st.booleans(), label="special entry"):
        X[data.draw(st.integers(0, 16), label="entry")] = data.draw(
            st.sampled_from(SPECIAL), label="value")
    return X


@FUZZ
@given(data=st.data())
def test_touchdown_metrics_fuzzed(data):
    """``touchdown_metrics``: finite numbers, or an error naming the argument fuzzed (a state
    with a special entry is X's)."""
    from aimc.autoland import touchdown_metrics
    from aimc.uav import load_params

    valid = {"X": _touchdown_state(data), "wind_ned": np.zeros(3), "gust": np.zeros(3),
             "t": 80.0, "params": load_params(), "contact_points": None}
    kwargs, name = fuzz_one(data, valid, names=["X", "wind_ned", "gust", "t", "contact_points"])
    names = {name, "X"}
    outcome(lambda: touchdown_metrics(**kwargs), names,
            then=lambda m: assert_finite(list(m.values()), "metrics"))
