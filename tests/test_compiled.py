"""The compiled landing loop (``fly(..., compiled=True)``, :mod:`aimc.autoland.compiled`)
against the object path it mirrors: bit for bit the same touchdown metrics, recorded series,
fault triggers and supervisor counts for the same seeds.

Both paths call the same kernels in the same order, and no kernel takes fast-math licences
(:mod:`aimc._jit`), so numba's code rounds alike whether a kernel is inlined into the loop,
called on its own or loaded from the on-disk cache another process wrote: equality is exact.
"""

import math

import numpy as np
import pytest

from aimc.autoland import design_autopilot, fly
from aimc.autoland.autopilot import REIDENTIFY
from aimc.uav.faults import parse_faults


@pytest.fixture(scope="module")
def design():
    return design_autopilot()


def _same_landings(a, b):
    assert len(a.metrics) == len(b.metrics)
    for ma, mb in zip(a.metrics, b.metrics, strict=True):
        assert ma.keys() == mb.keys()
        for k, x in ma.items():
            y = mb[k]
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), k
            else:
                assert type(y) is type(x) and y == x, k
    np.testing.assert_array_equal(a.fault_times, b.fault_times)
    assert a.duration == b.duration
    np.testing.assert_array_equal(b.final_state, a.final_state)


CASES = {
    "aimc, windward, light": ("aimc", (6.0, 10.0, 0.0), "light", "none", {}),
    "imc, calm, light": ("imc", (0.0, 0.0, 0.0), "light", "none", {}),
    "pid, headwind, still": ("pid", (-6.0, -10.0, 0.0), "none", "none", {}),
    "aimc, weak elevator and sensor faults": (
        "aimc", (0.0, 0.0, 0.0), "light",
        "elevator=0.5@h=30+gyro-dropout=1@h=5+altimeter-bias=0.5@t=0", {}),
    "imc, cg and mass": ("imc", (6.0, 10.0, 0.0), "light", "cg=0.1@t=20+mass=-40@t=20", {}),
    "aimc re-identifying a strong elevator": (
        "aimc", (0.0, 0.0, 0.0), "light", "elevator=1.8@h=30", {"aimc_options": REIDENTIFY}),
    "aimc without flare, adaptive parts off": (
        "aimc", (0.0, 0.0, 0.0), "light", "gyro-bias=0.02@h=30",
        {"flare": False, "aimc_options": {"mrac": False, "adaptive_lambda": False}}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_compiled_loop_flies_the_object_paths_landings(case, design):
    controller, wind, turbulence, faults, kw = CASES[case]
    args = dict(seed=3, batch=3, design=design, faults=parse_faults(faults), **kw)
    a = fly(controller, wind, turbulence, **args)
    b = fly(controller, wind, turbulence, compiled=True, **args)
    _same_landings(a, b)
    assert a.series.keys() == b.series.keys()
    for k, x in a.series.items():
        if k == "supervisor":
            assert b.series[k] == x
        else:
            assert b.series[k].dtype == x.dtype, k
            np.testing.assert_array_equal(b.series[k], x, err_msg=k)  # NaN equal to NaN


def test_an_unrecorded_batch_matches_and_does_not_depend_on_its_batch(design):
    args = dict(design=design, record=False, faults=parse_faults("elevator=1.8@h=30"))
    batch = fly("aimc", (0.0, 0.0, 0.0), "light", seed=[11, 12, 13, 14], batch=4,
                compiled=True, **args)
    _same_landings(fly("aimc", (0.0, 0.0, 0.0), "light", seed=[11, 12, 13, 14], batch=4,
                       **args), batch)
    alone = fly("aimc", (0.0, 0.0, 0.0), "light", seed=[13], batch=1, compiled=True, **args)
    assert alone.metrics[0] == batch.metrics[2]  # bit for bit


def test_a_run_that_ends_before_every_stop_matches(design):
    # t_max cuts the run in the air for some and on the ground for others
    args = dict(seed=5, batch=2, design=design, t_max=79.0)
    a = fly("aimc", (0.0, 0.0, 0.0), "light", **args)
    b = fly("aimc", (0.0, 0.0, 0.0), "light", compiled=True, **args)
    _same_landings(a, b)
    assert len(b.t) == len(a.t) == round(79.0 / design.dt)


@pytest.fixture
def threads():
    """numba's thread count, set for the test and restored after it."""
    import numba

    before = numba.get_num_threads()
    yield numba.set_num_threads
    numba.set_num_threads(before)


@pytest.mark.skipif(__import__("numba").config.NUMBA_NUM_THREADS < 2,
                    reason="needs two numba threads")
def test_a_batch_split_over_threads_is_the_whole_batch(design, threads):
    from aimc.autoland.landing import SPLIT_BATCH, _groups

    N = SPLIT_BATCH + 6
    winds = np.zeros((N, 3))
    winds[N // 2:] = (-6.0, -10.0, 0.0)  # the second group lands into a headwind
    args = dict(seed=list(range(100, 100 + N)), batch=N, design=design, record=False,
                compiled=True, faults=parse_faults("elevator=0.5@h=30"))
    threads(1)
    assert _groups(N) == 1
    whole = fly("aimc", winds, "light", **args)
    threads(2)
    assert _groups(N) == 2 and _groups(SPLIT_BATCH - 1) == 1
    assert _groups(4096) == 4  # no group reaches the threaded kernels' 2,048 members
    split = fly("aimc", winds, "light", **args)
    _same_landings(whole, split)  # metrics, fault times, the duration and the final states
    # the two groups alone stop at different times: the earlier one flew on in the split run
    halves = [fly("aimc", winds[k], "light", **{**args, "seed": args["seed"][k],
                                                 "batch": len(args["seed"][k])})
              for k in (slice(0, N // 2), slice(N // 2, N))]
    assert halves[0].duration != halves[1].duration
    assert split.duration == max(h.duration for h in halves)


@pytest.mark.skipif(__import__("numba").config.NUMBA_NUM_THREADS < 2,
                    reason="needs two numba threads")
def test_an_error_in_a_group_is_raised_as_the_whole_batch_raises_it(design, threads,
                                                                    monkeypatch):
    import aimc.autoland.landing as landing

    N = landing.SPLIT_BATCH
    args = dict(seed=1, batch=N, design=design, record=False, compiled=True, t_max=2.0)
    threads(2)
    calls = []

    def failing(flight, compiled, until=None):
        calls.append(flight.ac.batch)
        if flight.ac.batch < N:  # a group: its message would number the group's members
            raise FloatingPointError("batch member 3 of a group")
        return run(flight, compiled, until)

    run = landing._Flight.run
    monkeypatch.setattr(landing._Flight, "run", failing)
    flown = fly("aimc", (0.0, 0.0, 0.0), "light", **args)
    assert calls[-1] == N  # flown again whole, in one thread
    monkeypatch.setattr(landing._Flight, "run", run)
    _same_landings(fly("aimc", (0.0, 0.0, 0.0), "light", **args), flown)

    def broken(flight, compiled, until=None):  # every flight fails: the whole batch's error
        raise FloatingPointError(f"batch member {flight.ac.batch - 1}")

    monkeypatch.setattr(landing._Flight, "run", broken)
    with pytest.raises(FloatingPointError, match=f"batch member {N - 1}$"):
        fly("aimc", (0.0, 0.0, 0.0), "light", **args)


def test_compiled_must_be_a_bool():
    with pytest.raises(TypeError, match="compiled"):
        fly(compiled="yes", t_max=0.1)


def test_the_object_paths_exp_and_atan2_are_the_compiled_codes():
    # numpy's own float64 exp and arctan2 may take SIMD implementations that round differently
    # from the C library's; the object path calls aimc._jit's ufuncs, which must give the
    # compiled loop's values and the C library's (Python's math module calls it too)
    from numba import njit

    from aimc import _jit

    @njit
    def compiled(x, y):
        e, a = np.empty_like(x), np.empty_like(x)
        for i in range(x.size):
            e[i] = math.exp(x[i])
            a[i] = math.atan2(y[i], x[i])
        return e, a

    rng = np.random.default_rng(5)
    x = np.concatenate([rng.normal(0.0, 3.0, 4000), -rng.exponential(0.02, 1000),
                        [0.0, -0.0, np.inf, -np.inf, np.nan, 709.0, -745.0]])
    y = np.concatenate([rng.normal(0.0, 3.0, x.size - 7), [-0.0, 0.0, 1.0, -1.0, 2.0, np.nan, 0.0]])
    e, a = compiled(x, y)
    np.testing.assert_array_equal(_jit.exp(x), e)  # NaN equal to NaN
    np.testing.assert_array_equal(_jit.atan2(y, x), a)
    finite = slice(0, x.size - 7)
    assert _jit.exp(x[finite]).tolist() == [math.exp(v) for v in x[finite]]
    assert _jit.atan2(y[finite], x[finite]).tolist() == [
        math.atan2(v, u) for u, v in zip(x[finite], y[finite], strict=True)]
    out = np.zeros(3)
    _jit.exp(np.array([0.0, 1.0, -1.0]), out=out)  # the in-place form AIMC uses
    assert out.tolist() == [1.0, math.e, math.exp(-1.0)]
