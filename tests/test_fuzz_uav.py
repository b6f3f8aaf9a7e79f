"""Fuzzing the aircraft's boundary: parameter files, trim and linearisation, wind, states and
commands. Every case ends in a finite result or in a ValueError / TypeError whose message names
the key or argument at fault; never another exception, never a silently non-finite result."""

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from aimc.uav import (
    Aircraft,
    TrimPoint,
    Wind,
    linearize,
    load_params,
    pitch_limits,
    stall_speed,
    trim,
)
from aimc.uav.dynamics import N_CMD, N_STATE, X_PD, X_Q0, X_THROTTLE, X_U, derivatives
from aimc.uav.faults import (
    KINDS,
    CGShift,
    ElevatorEffectiveness,
    EngineThrust,
    Fault,
    Icing,
    MassChange,
    parse_fault,
    parse_faults,
)
from aimc.uav.params import OPTIONAL, POINTS, RANGES
from aimc.uav.pitch_gain import pitch_rate_gain

SHIPPED_TEXT = (resources.files("aimc.data") / "uav200.toml").read_text()
SHIPPED = tomllib.loads(SHIPPED_TEXT)
#: Every key: those of the shipped file, then the optional ones it leaves out.
KEYS = ([(section, key) for section, keys in SHIPPED.items() for key in keys]
        + [(section, key) for section, keys in OPTIONAL.items() for key in keys])
PARAMS = load_params()
LANDING = trim(PARAMS, 45.0, -math.asin(2.0 / 45.0), 30.0)
FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# -- what a TOML value can be ------------------------------------------------------------------
words = st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=5)
odd_floats = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 1e30, 1e-300,
                     5e-324, -1e-300, 1e6, 1e9, -1.0]),
    st.floats(allow_nan=True, allow_infinity=True),
)
odd_values = st.one_of(
    odd_floats,
    st.integers(min_value=-(10**30), max_value=10**30),
    st.booleans(),
    words,
    st.lists(st.floats(-10, 10), max_size=4),
    st.just([[1.0, 2.0], [3.0]]),
    st.just([1.0, "0", 0.5]),
    st.dictionaries(st.sampled_from(["a", "value"]), st.floats(-1, 1), min_size=1, max_size=2),
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise AssertionError(v)


def _toml(doc: dict) -> str:
    """A TOML text of ``doc``: top-level non-tables first, then one table per section."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for section, keys in doc.items():
        if isinstance(keys, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


def _names(message: str, *names: str) -> bool:
    return all(n in message for n in names)


def _finite_params(p) -> None:
    assert np.all(np.isfinite(p.vector())) and np.all(np.isfinite(p.inertia))
    assert np.min(np.linalg.eigvalsh(p.inertia)) > 0
    nose_first, tail_strike = pitch_limits(p)
    assert math.isfinite(nose_first) and abs(tail_strike) < math.pi / 2


def _check_downstream(p) -> None:
    """An accepted aircraft: its stall speed, a trim and a short flight are finite (or refused
    with a message that names what is at fault)."""
    _finite_params(p)
    try:
        vs, clmax, alpha = stall_speed(p)
    except ValueError as exc:
        assert "no stall" in str(exc) and "[aero]" in str(exc)
        return
    assert all(math.isfinite(x) for x in (vs, clmax, alpha)) and vs > 0 and clmax > 0
    try:
        point = trim(p, 1.3 * vs if 1.3 * vs <= 340 else 340.0, -0.03, 30.0)
    except ValueError as exc:
        assert "no trim at" in str(exc) or "airspeed" in str(exc), exc
        return
    _finite_trim(point)
    try:
        ac = Aircraft(p)
    except ValueError as exc:
        assert "dt = 0.01 s is too long for" in str(exc), exc
        return
    ac.reset(point.state)
    cmd = np.array([point.elevator, 0.0, 0.0, point.throttle, 0.0, 0.0])
    for _ in range(20):
        ac.step(cmd)
    assert np.all(np.isfinite(ac.X))


def _finite_trim(point: TrimPoint) -> None:
    assert all(math.isfinite(x) for x in (point.alpha, point.theta, point.elevator,
                                          point.throttle, point.residual))
    assert np.all(np.isfinite(point.state)) and 0.0 <= point.throttle <= 1.0


@FAST
@given(st.sampled_from(KEYS), odd_values)
def test_a_perturbed_parameter_file_is_refused_naming_the_key_or_works(tmp_path_factory, where,
                                                                        value):
    section, key = where
    doc = {s: dict(k) for s, k in SHIPPED.items()}
    doc[section][key] = value
    path = tmp_path_factory.getbasetemp() / "fuzz.toml"
    path.write_text(_toml(doc))
    try:
        p = load_params(path)
    except ValueError as exc:
        assert _names(str(exc), f"[{section}]", key), (where, value, str(exc))
        return
    _check_downstream(p)


@FAST
@given(st.sampled_from(KEYS), odd_values)
def test_with_values_refuses_naming_the_key_or_works(where, value):
    section, key = where
    try:
        p = PARAMS.with_values(**{section: {key: value}})
    except ValueError as exc:
        assert _names(str(exc), f"[{section}]", key), (where, value, str(exc))
        return
    _check_downstream(p)


@FAST
@given(st.sampled_from(sorted(SHIPPED)), st.one_of(odd_floats, words,
                                                     st.lists(st.integers(), max_size=3)))
def test_a_section_that_is_not_a_table_is_named(tmp_path_factory, section, value):
    doc = {s: dict(k) for s, k in SHIPPED.items()}
    doc[section] = value
    path = tmp_path_factory.getbasetemp() / "fuzz.toml"
    path.write_text(_toml(doc))
    with pytest.raises(ValueError, match=rf"\[{section}\] in .* must be a table of keys"):
        load_params(path)


@FAST
@given(st.sampled_from(sorted(RANGES)), st.floats(0.0, 1.0))
def test_values_across_the_allowed_ranges_load_and_fly(key, fraction):
    # anywhere inside a key's range (within two decades of the shipped value for the wide ones)
    section = next(s for s, keys in PARAMS.values.items() if key in keys)
    r, v0 = RANGES[key], PARAMS[section][key]
    lo, hi = max(r.low, -1e3), min(r.high, 1e3)
    if v0 > 0 and hi / max(lo, 1e-12) > 1e3:
        lo, hi = max(lo, v0 / 100), min(hi, v0 * 100)
    value = lo + fraction * (hi - lo)
    assume(value in r)
    try:
        p = PARAMS.with_values(**{section: {key: value}})
    except ValueError as exc:  # a derived check; it names the key
        assert key in str(exc), str(exc)
        return
    _check_downstream(p)


points = st.one_of(st.lists(odd_floats, min_size=3, max_size=3),
                   st.lists(st.floats(-120, 120), min_size=3, max_size=3),
                   st.lists(st.floats(-3, 3), min_size=0, max_size=4), odd_values)


@FAST
@given(points)
def test_a_tail_point_is_refused_naming_it_or_works(tmp_path_factory, tail):
    doc = {s: dict(k) for s, k in SHIPPED.items()}
    doc["gear"]["tail"] = tail
    path = tmp_path_factory.getbasetemp() / "fuzz.toml"
    path.write_text(_toml(doc))
    for load in (lambda: load_params(path), lambda: PARAMS.with_values(gear={"tail": tail})):
        try:
            p = load()
        except ValueError as exc:
            assert "[gear] tail" in str(exc), (tail, str(exc))
            continue
        x, y, z = p["gear"]["tail"]
        assert x < -0.25 and -100 <= y <= 100 and 0 < z <= 20  # behind the mains, below the c.g.
        _check_downstream(p)


@FAST
@given(st.floats(-0.25, 100.0), st.floats(-1.0, 1.0), st.floats(0.01, 2.0))
def test_a_tail_ahead_of_the_mains_is_refused(x, y, z):
    with pytest.raises(ValueError, match=r"\[gear\] tail must lie behind the main wheels"):
        PARAMS.with_values(gear={"tail": [x, y, z]})


@FAST
@given(st.sampled_from(sorted(OPTIONAL["sensors"])), st.one_of(odd_values, st.floats(-2e4, 2e4)))
def test_altimeter_keys_are_refused_naming_the_key_or_measure(key, value):
    try:
        p = PARAMS.with_values(sensors={key: value})
    except ValueError as exc:
        assert "[sensors]" in str(exc) and key in str(exc), (key, value, str(exc))
        return
    assert p["sensors"][key] in RANGES[key]
    ac = Aircraft(p)
    ac.reset(LANDING.state)  # 30 m up
    agl = ac.measure()["agl"][0]
    assert math.isnan(agl) == (30.0 > p["sensors"]["altimeter_range"])


@settings(max_examples=40, deadline=None)
@given(st.one_of(odd_values, st.sampled_from([PARAMS["gear"], "uav200.toml", 1])))
def test_pitch_limits_refuse_what_is_not_params(params):
    with pytest.raises(TypeError, match="params must be an AircraftParams"):
        pitch_limits(params)


# -- trim, stall speed, linearisation ---------------------------------------------------------
odd_numbers = st.one_of(odd_floats, st.integers(-(10**6), 10**6), st.floats(-100, 400),
                        st.sampled_from([None, "45", [45.0], True]))


@settings(max_examples=80, deadline=None)
@given(odd_numbers, odd_numbers, odd_numbers)
def test_trim_and_linearize_with_odd_conditions(airspeed, gamma, altitude):
    try:
        point = trim(PARAMS, airspeed, gamma, altitude)
    except (ValueError, TypeError) as exc:
        assert any(n in str(exc) for n in ("airspeed", "gamma", "altitude", "no trim at")), exc
        return
    _finite_trim(point)
    lin = linearize(point, PARAMS)
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))


@settings(max_examples=60, deadline=None)
@given(st.floats(1.0, 340.0), st.floats(-math.pi / 4, math.pi / 4), st.floats(-5000, 32000))
def test_trim_inside_the_ranges_is_finite_or_explained(airspeed, gamma, altitude):
    try:
        point = trim(PARAMS, airspeed, gamma, altitude)
    except ValueError as exc:
        assert str(exc).startswith(f"no trim at {airspeed:g} m/s"), exc
        return
    _finite_trim(point)
    assert point.residual < 1e-6


@settings(max_examples=60, deadline=None)
@given(odd_numbers)
def test_stall_speed_with_odd_altitudes(altitude):
    try:
        vs, clmax, _ = stall_speed(PARAMS, altitude)
    except (ValueError, TypeError) as exc:
        assert "altitude" in str(exc), exc
        return
    assert math.isfinite(vs) and vs > 0 and clmax == pytest.approx(1.2273, rel=1e-4)


# -- wind --------------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(st.one_of(st.lists(odd_floats, min_size=0, max_size=4),
                 st.lists(st.floats(-200, 200), min_size=3, max_size=3),
                 st.sampled_from(["6,10,0", None, 5.0])),
       st.one_of(st.sampled_from(["none", "light", "moderate", "severe"]),
                 st.sampled_from(["hurricane", 3, None, ("light",)])),
       st.one_of(st.integers(-5, 2**64 + 5), st.sampled_from([1.5, "0", None]),
                 st.lists(st.integers(-5, 2**64 + 5), min_size=0, max_size=5),
                 st.lists(st.sampled_from([1.5, True, "7", None]), min_size=1, max_size=3)),
       st.one_of(st.floats(1e-3, 1e5), odd_floats),
       st.one_of(st.none(), st.integers(-1, 4)),
       st.lists(st.tuples(odd_floats, odd_floats), max_size=5))
def test_wind_with_odd_means_turbulence_and_seeds(mean, turbulence, seed, rate, batch, samples):
    names = ("mean", "turbulence", "seed", "rate", "batch")
    try:
        w = Wind(mean, turbulence, seed=seed, rate=rate, batch=batch)
    except (ValueError, TypeError) as exc:
        assert any(n in str(exc) for n in names), exc
        return
    n = 1 if batch is None else batch
    for height, airspeed in samples:
        h = height if batch is None else np.full(n, height)
        v = airspeed if batch is None else np.full(n, airspeed)
        try:
            w.step(h, v)
        except ValueError as exc:
            assert "height" in str(exc) or "airspeed" in str(exc), exc
            continue
        assert np.all(np.isfinite(w.gust)) and np.all(np.isfinite(w.ned))


# -- states and commands -----------------------------------------------------------------------
@st.composite
def envelope_states(draw):
    """A state anywhere inside the envelope Aircraft.reset accepts."""
    X = np.zeros(N_STATE)
    X[0:2] = draw(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=2))
    X[X_PD] = -draw(st.floats(0.0, 32000.0))
    speed = draw(st.floats(0.0, 340.0))
    direction = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    norm = np.linalg.norm(direction)
    X[X_U: X_U + 3] = speed * direction / norm if norm > 1e-3 else 0.0
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    assume(np.linalg.norm(q) > 1e-3)
    X[X_Q0: X_Q0 + 4] = q / np.linalg.norm(q)
    X[10:13] = draw(st.lists(st.floats(-50, 50), min_size=3, max_size=3))
    lim = math.radians(25.0)
    X[13:16] = draw(st.lists(st.floats(-lim, lim), min_size=3, max_size=3))
    X[X_THROTTLE] = draw(st.floats(0.0, 1.0))
    return X


commands = st.lists(st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, 1.0, -1.0, 1e300])),
                    min_size=N_CMD, max_size=N_CMD)


@settings(max_examples=80, deadline=None)
@given(envelope_states(), commands, st.sampled_from([None, (6.0, 10.0, 0.0), (-40, 30, 5)]))
def test_a_state_inside_the_envelope_flies_finitely_under_any_finite_commands(X, cmd, wind):
    ac = Aircraft(PARAMS, batch=1, wind=Wind(wind or (0, 0, 0), "severe", seed=1))
    ac.reset(X)
    for _ in range(10):
        ac.step(np.array(cmd))
    assert np.all(np.isfinite(ac.X))
    for values in (ac.airspeed, ac.alpha, ac.beta, ac.euler, ac.velocity_ned, ac.wheel_height,
                   ac.tail_height):
        assert np.all(np.isfinite(values))
    m = ac.measure()
    assert all(np.all(np.isfinite(v)) for k, v in m.items() if k != "agl")
    in_range = ac.height <= PARAMS["sensors"]["altimeter_range"]  # else no reading: nan
    assert np.all(np.isfinite(m["agl"][in_range])) and np.all(np.isnan(m["agl"][~in_range]))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, N_STATE - 1), odd_floats)
def test_a_state_with_one_odd_entry_is_refused_naming_state_or_flies(column, value):
    X = LANDING.state.copy()
    X[column] = value
    ac = Aircraft(PARAMS)
    try:
        ac.reset(X)
    except ValueError as exc:
        assert "state" in str(exc), exc
        return
    for _ in range(10):
        ac.step(np.array([LANDING.elevator, 0.0, 0.0, LANDING.throttle, 0.0, 0.0]))
    assert np.all(np.isfinite(ac.X))


@settings(max_examples=60, deadline=None)
@given(st.one_of(st.lists(odd_floats, min_size=0, max_size=7),
                 st.lists(st.lists(odd_floats, min_size=6, max_size=6), min_size=1, max_size=3),
                 st.sampled_from(["up", None, [["a"] * 6]])))
def test_odd_commands_are_refused_naming_commands_or_fly(cmd):
    ac = Aircraft(PARAMS, batch=2)
    ac.reset(LANDING.state)
    try:
        ac.step(cmd)
    except (ValueError, TypeError) as exc:
        assert "commands" in str(exc), exc
        return
    assert np.all(np.isfinite(ac.X))


@settings(max_examples=60, deadline=None)
@given(st.lists(odd_floats, min_size=N_STATE, max_size=N_STATE),
       st.lists(odd_floats, min_size=N_CMD, max_size=N_CMD))
def test_derivatives_refuse_naming_the_argument_or_are_finite(state, cmd):
    X = np.array([state])
    zero = np.zeros((1, 3))
    try:
        xdot = derivatives(X, np.array([cmd]), zero, zero, PARAMS.vector())
    except ValueError as exc:
        assert "X (state)" in str(exc) or "C (commands)" in str(exc) or "state X" in str(exc)
        return
    assert np.all(np.isfinite(xdot))


def test_every_key_at_the_ends_of_its_range_loads_and_flies():
    # each key alone at the smallest and the largest value it may take
    for section, key in KEYS:
        if key in POINTS:
            continue
        r = RANGES[key]
        for end in (r.low, r.high):
            if math.isinf(end):
                continue
            value = end
            if end in (r.low, r.high) and end not in r:  # an open end: just inside it
                value = math.nextafter(end, r.high if end == r.low else r.low)
                if end == 0.0:
                    value = 1e-9 if end == r.low else -1e-9
            try:
                p = PARAMS.with_values(**{section: {key: value}})
            except ValueError as exc:  # a derived check, naming the key
                assert key in str(exc), (key, value, str(exc))
                continue
            _check_downstream(p)


# -- faults: the command-line grammar and the pitch-rate loop's true gain ----------------------
#: Text that looks like the grammar: kinds (real, misspelt), numbers (odd ones too), triggers.
_kinds = st.one_of(st.sampled_from(sorted(KINDS)), st.sampled_from(["Elevator", "flaps", "", "-"]),
                   st.text(st.sampled_from("abcegilmnortvy-"), max_size=12))
_numbers = st.one_of(st.floats(-1.5, 1.5).map("{:g}".format), st.integers(0, 200).map(str),
                     st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.integers(-(10**30), 10**30).map(str),
                     st.sampled_from(["", ".", "1e", "1e999", "1" + "0" * 400, "-0", "+.5", "nan",
                                      "inf", "٣", "1_0", "0x10", " 1", "1.5.2", "--1", "1e+2"]))
_specs = st.builds(lambda k, v, w, a, sep: f"{k}{sep[0]}{v}{sep[1]}{w}{sep[2]}{a}",
                   _kinds, _numbers, st.sampled_from(["t", "h", "x", "T", ""]), _numbers,
                   st.sampled_from([("=", "@", "=")] * 3 + [("=", "", "="), ("@", "=", "="),
                                                             ("=", "@", ""), (" = ", " @ ", " = "),
                                                             ("=", "@@", "=")]))
#: ... and text that mostly is the grammar, with values in and out of each kind's range.
_plausible = st.builds("{}={}@{}={}".format, st.sampled_from(sorted(KINDS)),
                       st.one_of(st.floats(-1.5, 1.5).map("{:g}".format),
                                 st.integers(-200, 200).map(str)),
                       st.sampled_from("th"), st.floats(-10.0, 3e4).map("{:g}".format))
_fault_text = st.one_of(_plausible, _specs, st.text(max_size=40),
                        st.lists(st.one_of(_plausible, _specs), min_size=0, max_size=3).map(
                            "+".join))


@settings(max_examples=150, deadline=None)
@given(_fault_text)
def test_fault_specs_parse_or_are_refused_naming_the_spec(spec):
    try:
        fault = parse_fault(spec)
    except ValueError as exc:
        assert str(exc).startswith(f"fault {spec!r}: "), exc
    else:
        assert isinstance(fault, Fault) and type(fault) is KINDS[fault.kind]
        assert math.isfinite(fault.value)
        assert (fault.at_time is None) != (fault.at_height is None)
        assert type(parse_fault(fault.spec)) is type(fault)
    try:
        faults = parse_faults(spec)
    except ValueError as exc:
        assert str(exc).startswith("fault "), exc
    else:
        assert all(isinstance(f, Fault) for f in faults)
        if spec.strip() in ("", "none"):
            assert faults == []
        else:
            assert 1 <= len(faults) <= spec.count("+") + 1


@FAST
@given(st.one_of(st.integers(), st.floats(), st.none(), st.binary(max_size=8),
                 st.lists(st.text(max_size=5), max_size=2)))
def test_fault_specs_that_are_not_strings_are_a_type_error(spec):
    for parse in (parse_fault, parse_faults):
        with pytest.raises(TypeError, match="fault spec must be a string"):
            parse(spec)


_trigger_values = st.one_of(st.none(), odd_floats, st.floats(-10.0, 3e4),
                            st.sampled_from(["1", True, [1.0]]))


@FAST
@given(st.sampled_from(sorted(KINDS)), st.one_of(odd_floats, st.floats(-2.0, 2.0),
                                                 st.sampled_from(["0.5", True, None])),
       _trigger_values, _trigger_values)
def test_fault_constructors_accept_their_range_or_name_what_is_wrong(kind, value, at_time,
                                                                     at_height):
    cls = KINDS[kind]
    try:
        fault = cls(value, at_time=at_time, at_height=at_height)
    except (ValueError, TypeError) as exc:
        assert any(n in str(exc) for n in (f"{cls.__name__}.value", "at_time", "at_height")), exc
        return
    assert math.isfinite(fault.value) and (fault.at_time is None) != (fault.at_height is None)
    at = fault.at_time if fault.at_height is None else fault.at_height
    assert math.isfinite(at) and at >= 0.0
    rows = PARAMS.vector()[None].copy()
    if not isinstance(fault, MassChange) or fault.value > -PARAMS.mass:
        fault.apply(rows)
        assert np.all(np.isfinite(rows))


def _faulted_vector(fault):
    rows = PARAMS.vector()[None].copy()
    if fault is not None:
        fault.apply(rows)
    return rows[0]


_VECTORS = [_faulted_vector(f) for f in (
    None, ElevatorEffectiveness(0.5, at_time=0.0), ElevatorEffectiveness(100.0, at_time=0.0),
    Icing(1.0, at_time=0.0), CGShift(-0.5, at_time=0.0), CGShift(0.5, at_time=0.0),
    MassChange(-180.0, at_time=0.0), MassChange(1e5, at_time=0.0),
    EngineThrust(0.0, at_time=0.0))]
_finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(range(len(_VECTORS))),
       st.lists(st.tuples(st.one_of(_finite, st.floats(-5.0, 400.0)),
                          st.one_of(_finite, st.floats(-math.pi, math.pi)),
                          st.one_of(_finite, st.floats(-6000.0, 33000.0))),
                min_size=1, max_size=4),
       st.one_of(_finite, st.floats(1e-3, 100.0)))
def test_pitch_rate_gain_is_finite_or_nan_or_refused(which, members, w):
    V, alpha, h = (list(c) for c in zip(*members, strict=True))
    try:
        gain = pitch_rate_gain(_VECTORS[which], V, alpha, h, w)
    except ValueError as exc:
        assert any(n in str(exc) for n in ("w must be", "height", "airspeed must be",
                                           "alpha must be")), exc
        assert (w <= 0.0 or any(not -5000.0 <= x <= 32000.0 for x in h)
                or any(v > 340.0 for v in V) or any(abs(x) > math.pi for x in alpha)), exc
        return
    assert gain.shape == (len(V),)
    V = np.array(V)
    assert (gain[~np.isnan(gain)] >= 0.0).all()
    assert np.isnan(gain[V < 0.5]).all()  # no aerodynamics: no gain
    # inside the flight model's envelope (up to 340 m/s) a finite gain; beyond it, see
    # test_faults.py::test_pitch_rate_gain_beyond_the_envelope_is_not_inf
    assert np.isfinite(gain[(V >= 0.5) & (V <= 340.0)]).all(), gain


_MEASURE_INPUTS = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=0, max_size=20),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=15, max_size=15), min_size=1, max_size=3),
    st.text(max_size=5), st.none(), st.integers(-5, 5),
    st.lists(st.one_of(st.floats(-1e3, 1e3), st.text(max_size=2)), min_size=15, max_size=15),
)


@settings(max_examples=60, deadline=None)
@given(value=_MEASURE_INPUTS)
def test_sensors_measure_refuses_bad_input_naming_it_and_keeps_its_stream(value):
    """A refused sample names ``true`` and leaves the noise stream where it was: the next good
    sample is the one a sensor that never saw the bad input gives."""
    from aimc.uav.sensors import N_SIGNALS, Sensors

    fuzzed, clean = Sensors(PARAMS, seed=3, batch=2), Sensors(PARAMS, seed=3, batch=2)
    good = np.full((2, N_SIGNALS), 10.0)
    try:
        fuzzed.measure(value)
        refused = False
    except (TypeError, ValueError) as exc:
        assert "true" in str(exc)
        refused = True
    if not refused:
        clean.measure(value)
    a, b = fuzzed.measure(good), clean.measure(good)
    assert all(np.array_equal(a[k], b[k]) for k in a)
