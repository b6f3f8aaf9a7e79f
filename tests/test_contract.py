"""The contract every online element shares: batch and dt at construction, reset() without a
size, a checked step, and a batch of N equal to N single elements (property-based)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc import AIMC, FOPTD, IMC, MRAC, PID, AdaptiveFilterLaw, PIDGains
from aimc.sim.plants import as_plant

DT = 0.5
NOMINAL = FOPTD(1.0, 10.0, 2.0)
MAKERS = {
    "pid": lambda batch: PID(PIDGains(2.0, 5.0, 0.5, 0.05), DT, batch=batch, limits=(-3, 3)),
    "imc": lambda batch: IMC(NOMINAL, 2.0, DT, batch=batch, limits=(-3, 3)),
    "aimc": lambda batch: AIMC(NOMINAL, 2.0, DT, batch=batch, adaptive_lambda=True, mrac=True),
    "mrac": lambda batch: MRAC((2.0, 2.0), DT, batch=batch),
}
signals = st.lists(st.floats(-5.0, 5.0), min_size=6, max_size=6)


@settings(max_examples=15, deadline=None)
@given(st.sampled_from(sorted(MAKERS)), st.lists(signals, min_size=1, max_size=30))
def test_a_batch_equals_single_controllers(name, rows):
    data = np.array(rows)  # columns: r and y of three members
    batch = MAKERS[name](3)
    singles = [MAKERS[name](None) for _ in range(3)]
    for row in data:
        u = batch.step(row[:3], row[3:])
        for i, single in enumerate(singles):
            assert u[i] == single.step(float(row[i]), float(row[3 + i]))
    batch.reset()
    again = [batch.step(row[:3], row[3:]) for row in data]  # reset() is back to rest
    fresh = MAKERS[name](3)
    np.testing.assert_array_equal(again, [fresh.step(row[:3], row[3:]) for row in data])


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0), min_size=1, max_size=40))
def test_a_batch_of_plants_equals_single_plants(u):
    batch, single = as_plant(NOMINAL, DT, batch=2), as_plant(NOMINAL, DT)
    for uk in u:
        y = batch.output()
        assert y[0] == y[1] == single.output()
        batch.step(np.array([uk, uk]), 0.0)
        single.step(uk, 0.0)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 2.0)), min_size=1, max_size=30))
def test_a_batch_of_filter_laws_equals_single_ones(rows):
    batch = AdaptiveFilterLaw(1.0, DT, batch=2)
    single = AdaptiveFilterLaw(1.0, DT)
    for y, ym in rows:
        lam = batch.step(np.ones(2), np.array([y, y]), np.array([ym, ym]))
        assert lam[0] == lam[1] == single.step(1.0, y, ym)


@pytest.mark.parametrize("name", sorted(MAKERS))
@pytest.mark.parametrize(("batch", "error"), [(0, ValueError), (-2, ValueError),
                                              (1.5, TypeError), (True, TypeError)])
def test_bad_batch_is_refused_naming_it(name, batch, error):
    with pytest.raises(error, match="batch"):
        MAKERS[name](batch)


@pytest.mark.parametrize("limits", [(1.0, 0.0), (math.nan, 1.0), (2.0, 2.0)])
@pytest.mark.parametrize("cls", ["pid", "imc"])
def test_bad_limits_are_refused_naming_them(cls, limits):
    make = {"pid": lambda: PID(PIDGains(1.0, 1.0), DT, limits=limits),
            "imc": lambda: IMC(NOMINAL, 2.0, DT, limits=limits)}[cls]
    with pytest.raises(ValueError, match=r"limits must be \(low, high\) with low < high"):
        make()
    with pytest.raises(TypeError, match="limits must be a pair"):
        PID(PIDGains(1.0, 1.0), DT, limits="ab")


@pytest.mark.parametrize(("options", "error", "message"), [
    ({"gamma": -1.0}, ValueError, "mrac: gamma must be > 0; got -1.0"),
    ({"terms": ("uc", "zz")}, ValueError, "mrac: "),
    ({"colour": 1}, TypeError, "mrac got unknown option(s) colour"),
])
def test_an_aimc_option_that_mrac_refuses_is_named_as_mrac_s(options, error, message):
    with pytest.raises(error) as err:
        AIMC(NOMINAL, 2.0, DT, mrac=options)
    assert str(err.value).startswith(message), err.value
