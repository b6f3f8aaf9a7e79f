"""In-flight faults (:mod:`aimc.uav.faults`), the pitch-rate loop's true gain
(:mod:`aimc.uav.pitch_gain`) and ``fly(faults=...)``, each against ground truth of its own: the
parameter vector entry by entry from each fault's definition (and the published icing factors),
forces and moments worked by hand from the flight model's equations, the measurements of a
noise-free aircraft against its true state, the trigger rule step by step, the full
longitudinal linearisation through python-control."""

import inspect
import json
import math
import re

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aimc.autoland import design_autopilot, fly
from aimc.uav import Aircraft, linearize, load_params, trim
from aimc.uav.dynamics import (
    X_ELEVATOR,
    X_P,
    X_PD,
    X_Q,
    X_Q0,
    X_Q3,
    X_R,
    X_THROTTLE,
    X_U,
    X_V,
    X_W,
    derivatives,
    euler_to_quaternion,
)
from aimc.uav.faults import (
    ICING_FACTORS,
    KINDS,
    AltimeterBias,
    AltimeterDropout,
    CGShift,
    ElevatorEffectiveness,
    ElevatorRate,
    EngineThrust,
    Fault,
    GyroBias,
    GyroDropout,
    Icing,
    MassChange,
    check_faults,
    check_mass_changes,
    parse_fault,
    parse_faults,
)
from aimc.uav.params import (
    N_PARAMS,
    P_ASTALL,
    P_C,
    P_CD0,
    P_CDDE,
    P_CLA,
    P_CLDE,
    P_CMDE,
    P_GEAR,
    P_IINV,
    P_IXX,
    P_IXZ,
    P_IYY,
    P_IZZ,
    P_MASS,
    P_RATE,
    P_T0,
    P_XCG,
)
from aimc.uav.pitch_gain import pitch_rate_gain
from aimc.uav.sensors import SIGNALS

PARAMS = load_params()
P0 = PARAMS.vector()
AERO = PARAMS["aero"]
CHORD = PARAMS["geometry"]["chord"]
#: The published factors at icing severity 1, typed from the sources (not from the module):
#: CLα × 0.90, CD0 × 1.44 (Bragg et al., AIAA 2000-0360), Cmδe × 0.88 (Ratvasky & Ranaudo,
#: AIAA 93-0398), stall angle × 0.78 (CLmax −30 %, FAA AC 91-74B, with the slope × 0.90).
PUBLISHED_ICING = {"CLalpha": 0.90, "alpha_stall_deg": 0.78, "CD0": 1.44, "Cmde": 0.88}
#: Level flight at 30 m (inside the altimeter's 40 m range) and a descent from 31 m.
LEVEL = trim(PARAMS, 45.0, 0.0, 30.0)
DESCENT = trim(PARAMS, 45.0, -0.05, 31.0)


def applied(fault: Fault, P: np.ndarray = P0) -> np.ndarray:
    """The parameter vector ``P`` with ``fault`` applied (on a copy, as one row)."""
    rows = np.array(P, dtype=float)[None].copy()
    fault.apply(rows)
    return rows[0]


def changed(before: np.ndarray, after: np.ndarray) -> set[int]:
    return {int(i) for i in np.flatnonzero(before != after)}


# -- 1. each parameter fault changes exactly what it says ------------------------------------

def test_the_icing_factors_are_the_published_ones():
    assert ICING_FACTORS == PUBLISHED_ICING


def _icing(s):
    f = {k: 1.0 + s * (F - 1.0) for k, F in PUBLISHED_ICING.items()}  # 1 + s (F − 1)
    return {P_CLA: AERO["CLalpha"] * f["CLalpha"],
            P_ASTALL: math.radians(AERO["alpha_stall_deg"] * f["alpha_stall_deg"]),
            P_CD0: AERO["CD0"] * f["CD0"], P_CMDE: AERO["Cmde"] * f["Cmde"]}


_D = 0.2 * CHORD  # 0.2 chords
#: fault → {entry: its value afterwards}, by hand from the definitions and the shipped file.
EXPECTED = [
    (ElevatorEffectiveness(0.6, at_time=1.0),
     {P_CMDE: 0.6 * AERO["Cmde"], P_CLDE: 0.6 * AERO["CLde"], P_CDDE: 0.6 * AERO["CDde"]}),
    (ElevatorEffectiveness(2.5, at_height=10.0),
     {P_CMDE: 2.5 * AERO["Cmde"], P_CLDE: 2.5 * AERO["CLde"], P_CDDE: 2.5 * AERO["CDde"]}),
    # the elevator's rate limit only (aileron and rudder follow at P_RATE + 1, + 2)
    (ElevatorRate(0.3, at_time=1.0),
     {P_RATE: 0.3 * math.radians(PARAMS["surfaces"]["elevator_rate_deg_s"])}),
    (EngineThrust(0.25, at_time=1.0), {P_T0: 0.25 * PARAMS["propulsion"]["static_thrust"]}),
    (EngineThrust(0.0, at_time=1.0), {P_T0: 0.0}),
    (Icing(0.5, at_time=1.0), _icing(0.5)),
    (Icing(1.0, at_time=1.0), _icing(1.0)),
    # aft: the offset and the x of the four contact points (nose, mains, tail) + 0.2 c
    (CGShift(0.2, at_time=1.0),
     {P_XCG: _D, P_GEAR: 1.2 + _D, P_GEAR + 3: -0.25 + _D, P_GEAR + 6: -0.25 + _D,
      P_GEAR + 9: PARAMS["gear"]["tail"][0] + _D}),
    (CGShift(-0.5, at_time=1.0),
     {P_XCG: -0.5 * CHORD, P_GEAR: 1.2 - 0.5 * CHORD, P_GEAR + 3: -0.25 - 0.5 * CHORD,
      P_GEAR + 6: -0.25 - 0.5 * CHORD, P_GEAR + 9: PARAMS["gear"]["tail"][0] - 0.5 * CHORD}),
]


@pytest.mark.parametrize(("fault", "expected"), EXPECTED, ids=lambda x: getattr(x, "spec", ""))
def test_a_parameter_fault_changes_exactly_its_entries(fault, expected):
    after = applied(fault)
    assert changed(P0, after) == set(expected) - {i for i, v in expected.items() if v == P0[i]}
    for i, value in expected.items():
        assert after[i] == pytest.approx(value, rel=1e-12, abs=1e-15), i


@pytest.mark.parametrize("fault", [GyroBias(0.01, at_time=0.0), GyroDropout(1.0, at_time=0.0),
                                   AltimeterBias(-2.0, at_height=5.0),
                                   AltimeterDropout(3.0, at_height=5.0)])
def test_a_sensor_fault_changes_no_parameter(fault):
    np.testing.assert_array_equal(applied(fault), P0)


def test_a_mass_change_scales_the_mass_and_the_inertia_with_it():
    # an Ixz of its own so that the inverse inertia has off-diagonal entries
    p = PARAMS.with_values(mass={"Ixz": 3.0})
    before = p.vector()
    after = applied(MassChange(-40.0, at_time=1.0), before)
    f = 160.0 / 200.0
    # the same aircraft written with 160 kg (its Ixz given in kg m², scaled by hand)
    np.testing.assert_allclose(after, p.with_values(mass={"mass": 160.0, "Ixz": 3.0 * f}).vector(),
                               rtol=1e-12, atol=1e-15)
    assert after[P_MASS] == pytest.approx(160.0, rel=1e-15)
    for i in (P_IXX, P_IYY, P_IZZ, P_IXZ):
        assert after[i] == pytest.approx(f * before[i], rel=1e-12)
    np.testing.assert_allclose(after[P_IINV: P_IINV + 9].reshape(3, 3),
                               np.linalg.inv(f * p.inertia), rtol=1e-12)
    nonzero_inverse = {P_IINV + j for j in range(9) if before[P_IINV + j] != 0.0}
    assert nonzero_inverse == {P_IINV + j for j in (0, 2, 4, 6, 8)}
    assert changed(before, after) == {P_MASS, P_IXX, P_IYY, P_IZZ, P_IXZ} | nonzero_inverse


def test_an_added_mass_scales_the_inertia_up():
    after = applied(MassChange(50.0, at_height=20.0))
    assert after[P_MASS] == 250.0
    assert after[P_IYY] == pytest.approx(1.25 * P0[P_IYY], rel=1e-12)
    assert after[P_IINV + 4] == pytest.approx(1.0 / (1.25 * PARAMS.inertia[1, 1]), rel=1e-12)


def test_apply_changes_each_row_by_its_own_chord():
    rows = np.tile(P0, (2, 1))
    rows[1, P_C] = 2.0 * CHORD
    CGShift(0.1, at_time=0.0).apply(rows)
    assert rows[:, P_XCG] == pytest.approx([0.1 * CHORD, 0.2 * CHORD], rel=1e-12)


# -- 1. ... and the forces and moments it changes, worked by hand ------------------------------

def _isa_density(h):
    """ISA troposphere (ICAO Doc 7488): ρ = p/(R T), T = T0 − L h, p = p0 (T/T0)^(g/(R L))."""
    T0, L, p0, R, g = 288.15, 0.0065, 101325.0, 287.05287, 9.80665
    T = T0 - L * h
    return p0 * (T / T0) ** (g / (R * L)) / (R * T)


H = 100.0
UVW = np.array([44.0, 2.0, 3.0])
PQR = np.array([0.05, 0.1, -0.03])
VA = float(np.linalg.norm(UVW))
QBAR = 0.5 * _isa_density(H) * VA ** 2
S, M = PARAMS["geometry"]["wing_area"], PARAMS.mass
IYY, IZZ = PARAMS.inertia[1, 1], PARAMS.inertia[2, 2]
NO_GEAR = PARAMS.with_switches(gear=False).vector()


def _state(elevator=0.0, throttle=0.6):
    """A flight state away from trim: sideslip, all three rates, banked, pitched, yawed."""
    X = np.zeros(17)
    X[X_PD] = -H
    X[X_U: X_W + 1] = UVW
    X[X_Q0: X_Q3 + 1] = euler_to_quaternion(0.1, 0.05, 0.3)
    X[X_P: X_R + 1] = PQR
    X[X_ELEVATOR], X[X_THROTTLE] = elevator, throttle
    return X


def _xdot(P, X):
    C = np.array([[X[X_ELEVATOR], 0.0, 0.0, X[X_THROTTLE], 0.0, 0.0]])
    return derivatives(X[None], C, np.zeros((1, 3)), np.zeros((1, 3)), P)[0]


def _elevator_difference(P, col):
    return _xdot(P, _state(elevator=0.05))[col] - _xdot(P, _state(elevator=-0.05))[col]


def test_the_elevator_fault_scales_the_elevators_pitch_and_axial_contributions():
    k = 0.4
    P = applied(ElevatorEffectiveness(k, at_time=0.0), NO_GEAR)
    # by hand: Δq̇ = q̄ S c Cmδe Δδe / Iyy (Ixz = 0), Δu̇ = q̄ S (−CDδe cos α + CLδe sin α) Δδe / m
    dq = QBAR * S * CHORD * AERO["Cmde"] * 0.1 / IYY
    ca, sa = UVW[0] / math.hypot(UVW[0], UVW[2]), UVW[2] / math.hypot(UVW[0], UVW[2])
    du = QBAR * S * (-AERO["CDde"] * ca + AERO["CLde"] * sa) * 0.1 / M
    assert _elevator_difference(NO_GEAR, X_Q) == pytest.approx(dq, rel=1e-6)
    assert _elevator_difference(P, X_Q) == pytest.approx(k * dq, rel=1e-6)
    assert _elevator_difference(NO_GEAR, X_U) == pytest.approx(du, rel=1e-6)
    assert _elevator_difference(P, X_U) == pytest.approx(k * du, rel=1e-6)
    # with the elevator at 0 the fault changes nothing at all
    np.testing.assert_array_equal(_xdot(P, _state()), _xdot(NO_GEAR, _state()))


def test_the_elevator_rate_fault_scales_the_rate_limit():
    X = _state(elevator=0.0)
    C = np.array([[0.4, 0.0, 0.0, 0.6, 0.0, 0.0]])  # far away: 0.4/τe = 8 rad/s > the limit
    for k in (1.0, 0.25):
        P = applied(ElevatorRate(k, at_time=0.0), NO_GEAR)
        rate = derivatives(X[None], C, np.zeros((1, 3)), np.zeros((1, 3)), P)[0, X_ELEVATOR]
        assert rate == pytest.approx(k * math.radians(60.0), rel=1e-12)


def _thrust_difference(P):
    return _xdot(P, _state(throttle=1.0))[X_U] - _xdot(P, _state(throttle=0.0))[X_U]


def test_the_engine_fault_scales_the_thrusts_acceleration():
    # by hand: T0 (ρ/ρ0) (1 − u/V0) / m along body x, ρ0 = p0/(R T0)
    rho0 = 101325.0 / (287.05287 * 288.15)
    thrust = (PARAMS["propulsion"]["static_thrust"] * _isa_density(H) / rho0
              * (1.0 - UVW[0] / PARAMS["propulsion"]["zero_thrust_speed"]))
    assert _thrust_difference(NO_GEAR) == pytest.approx(thrust / M, rel=1e-6)
    for k in (0.3, 0.0):
        P = applied(EngineThrust(k, at_time=0.0), NO_GEAR)
        assert _thrust_difference(P) == pytest.approx(k * thrust / M, rel=1e-6, abs=1e-12)
        # thrust acts along x through the centre of gravity: nothing but u̇ changes
        a, b = _xdot(P, _state()), _xdot(NO_GEAR, _state())
        others = [j for j in range(17) if j != X_U]
        np.testing.assert_array_equal(a[others], b[others])


def test_a_mass_change_scales_accelerations_from_a_given_force_and_moment():
    P = applied(MassChange(-40.0, at_time=0.0), NO_GEAR)
    assert _thrust_difference(P) == pytest.approx(200.0 / 160.0 * _thrust_difference(NO_GEAR),
                                                  rel=1e-12)
    # the inertia falls with the mass: the elevator's pitch acceleration rises by the same ratio
    assert _elevator_difference(P, X_Q) == pytest.approx(
        200.0 / 160.0 * _elevator_difference(NO_GEAR, X_Q), rel=1e-12)
    # gravity alone accelerates every mass alike, and ω̇ = I⁻¹(−ω × Iω) does not depend on it
    grav = PARAMS.with_switches(gear=False, aero=False, thrust=False).vector()
    np.testing.assert_allclose(_xdot(applied(MassChange(-40.0, at_time=0.0), grav), _state()),
                               _xdot(grav, _state()), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("shift", [0.1, -0.3])
def test_a_cg_shift_adds_the_moment_of_the_aerodynamic_force(shift):
    X = _state(elevator=0.02)
    u, v, w = UVW
    p, q, r = PQR
    # the aerodynamic force alone, from the rigid-body equation m(v̇ + ω × v) = F
    aero = _xdot(PARAMS.with_switches(gear=False, gravity=False, thrust=False).vector(), X)
    Fy = M * (aero[X_V] + r * u - p * w)
    Fz = M * (aero[X_W] + p * v - q * u)
    assert Fz < 0.0 and Fy != 0.0  # lift upward, a side force from the sideslip
    d = shift * CHORD
    a, b = _xdot(applied(CGShift(shift, at_time=0.0), NO_GEAR), X), _xdot(NO_GEAR, X)
    # the force, about the reference point d ahead of the c.g.: r × F with r = (d, 0, 0)
    assert a[X_Q] - b[X_Q] == pytest.approx(-d * Fz / IYY, rel=1e-9)
    assert a[X_R] - b[X_R] == pytest.approx(d * Fy / IZZ, rel=1e-9)
    assert a[X_P] == pytest.approx(b[X_P], abs=1e-12)  # no rolling moment, Ixz = 0
    np.testing.assert_array_equal(a[X_U: X_W + 1], b[X_U: X_W + 1])  # the forces unchanged


@pytest.mark.parametrize("shift", [0.1, -0.2])
def test_a_cg_shift_moves_the_contact_points_forward_of_it(shift):
    d = shift * CHORD
    ac = Aircraft(PARAMS, faults=[CGShift(shift, at_time=0.0)])
    ac.reset(LEVEL.state)
    gear = PARAMS["gear"]
    points = np.array([gear[k] for k in ("nose", "left_main", "right_main", "tail")])
    np.testing.assert_allclose(ac.contact_points[0], points + np.array([d, 0.0, 0.0]),
                               rtol=0, atol=1e-15)
    # the lowest wheel's height at pitch θ (no bank): h − max(−x sin θ + z cos θ)
    th = LEVEL.theta
    depth = -points[:3, 0] * math.sin(th) - d * math.sin(th) + points[:3, 2] * math.cos(th)
    assert ac.wheel_height[0] == pytest.approx(LEVEL.altitude - depth.max(), abs=1e-12)
    untouched = Aircraft(PARAMS)
    untouched.reset(LEVEL.state)
    np.testing.assert_array_equal(untouched.contact_points[0], points)


# -- 2. sensor faults on a noise-free aircraft ------------------------------------------------

def _measured(faults, steps=100, start=LEVEL, elevator=0.03):
    """(times, measured, true) of a noise-free aircraft, one sample after reset and after each
    step, with the elevator held ``elevator`` rad off trim (so that q and the height move)."""
    ac = Aircraft(PARAMS, sensors=False, faults=faults)
    ac.reset(start.state)
    cmd = np.array([start.elevator + elevator, 0.0, 0.0, start.throttle, 0.0, 0.0])
    times, meas, true = [], [], []
    for k in range(steps + 1):
        m = ac.measure()
        times.append(ac.time)
        meas.append([m[name][0] for name in SIGNALS])
        true.append(ac.signals[0].copy())
        if k < steps:
            ac.step(cmd)
    return np.array(times), np.array(meas), np.array(true), ac


@pytest.mark.parametrize(("fault", "signal"), [(GyroBias(0.01, at_time=0.5), "q"),
                                               (GyroBias(-0.2, at_time=0.5), "q"),
                                               (AltimeterBias(-1.5, at_time=0.5), "agl")])
def test_a_bias_is_added_from_the_trigger_on(fault, signal):
    _t, meas, true, _ = _measured([fault])
    j = SIGNALS.index(signal)
    before, after = np.arange(50), np.arange(50, 101)  # the trigger: after step 50, t = 0.5
    np.testing.assert_array_equal(meas[before, j], true[before, j])
    np.testing.assert_allclose(meas[after, j], true[after, j] + fault.value, rtol=0, atol=1e-12)
    others = [i for i in range(len(SIGNALS)) if i != j]
    np.testing.assert_array_equal(meas[:, others], true[:, others])


@pytest.mark.parametrize(("fault", "signal"), [(GyroDropout(0.2, at_time=0.5), "q"),
                                               (AltimeterDropout(0.2, at_time=0.5), "agl")])
def test_a_dropout_holds_the_previous_sample_for_its_duration(fault, signal):
    _t, meas, true, _ = _measured([fault])
    j = SIGNALS.index(signal)
    held = np.arange(50, 70)  # t = 0.50 … 0.69 s: the sample of t = 0.49 s
    assert true[69, j] != true[49, j]  # the signal moves meanwhile
    np.testing.assert_array_equal(meas[:50, j], true[:50, j])
    np.testing.assert_array_equal(meas[held, j], np.full(held.size, true[49, j]))
    np.testing.assert_array_equal(meas[70:, j], true[70:, j])  # from t = 0.70 s it follows
    others = [i for i in range(len(SIGNALS)) if i != j]
    np.testing.assert_array_equal(meas[:, others], true[:, others])


def test_an_altimeter_bias_by_height_acts_once_the_centre_of_gravity_is_at_it():
    t, meas, true, ac = _measured([AltimeterBias(2.0, at_height=30.8)], start=DESCENT,
                                  elevator=0.0)
    j = SIGNALS.index("agl")
    below = true[:, SIGNALS.index("height")] <= 30.8
    first = int(np.argmax(below))
    assert 0 < first < 100 and below[first:].all()
    assert ac.faults.triggered_at[0, 0] == pytest.approx(t[first], abs=1e-12)
    np.testing.assert_array_equal(meas[:first, j], true[:first, j])
    np.testing.assert_allclose(meas[first:, j], true[first:, j] + 2.0, atol=1e-12)


def test_a_dropout_from_the_first_sample_on_holds_it():
    _t, meas, true, _ = _measured([GyroDropout(0.5, at_time=0.0)], steps=20)
    j = SIGNALS.index("q")
    assert true[20, j] != true[0, j]
    np.testing.assert_array_equal(meas[:, j], np.full(21, true[0, j]))


def test_an_altimeter_dropout_out_of_range_gives_no_reading_for_its_duration():
    start = trim(PARAMS, 45.0, -0.08, 40.5)  # above the 40 m range, descending 3.6 m/s
    _t, meas, true, _ = _measured([AltimeterDropout(2.0, at_height=40.4)], steps=50, start=start,
                                 elevator=0.0)
    j = SIGNALS.index("agl")
    assert true[-1, SIGNALS.index("height")] < 40.0  # in range before the dropout ends
    assert np.isnan(meas[:, j]).all()


# -- 3. triggers -------------------------------------------------------------------------------

def _fly_recording(ac, cmd, steps):
    """P[:, P_CMDE] and the height of every member after reset and after each step."""
    cmde, height, times = [ac.P[:, P_CMDE].copy()], [ac.height.copy()], [ac.time]
    for _ in range(steps):
        ac.step(cmd)
        cmde.append(ac.P[:, P_CMDE].copy())
        height.append(ac.height.copy())
        times.append(ac.time)
    return np.array(times), np.array(cmde), np.array(height)


@pytest.mark.parametrize(("at_time", "step"), [(0.5, 50), (0.505, 51), (0.01, 1)])
def test_a_time_trigger_acts_at_the_first_step_at_or_after_it_once(at_time, step):
    ac = Aircraft(PARAMS, batch=2, faults=[ElevatorEffectiveness(0.5, at_time=at_time)])
    ac.reset(LEVEL.state)
    cmd = np.array([LEVEL.elevator, 0, 0, LEVEL.throttle, 0, 0])
    t, cmde, _ = _fly_recording(ac, cmd, 80)
    assert (cmde[:step] == AERO["Cmde"]).all()
    # once: k Cmδe from the trigger on, not k^n after n more steps that meet the condition
    np.testing.assert_allclose(cmde[step:], 0.5 * AERO["Cmde"], rtol=1e-15)
    np.testing.assert_allclose(ac.faults.triggered_at, [[t[step], t[step]]], rtol=1e-15)
    assert t[step] == pytest.approx(0.01 * step, abs=1e-12)


def test_a_height_trigger_acts_per_member_once():
    starts = np.array([DESCENT.state, DESCENT.state])
    starts[1, X_PD] = -30.6  # member 1 starts 0.4 m lower: it crosses 30 m earlier
    ac = Aircraft(PARAMS, batch=2, faults=[ElevatorEffectiveness(0.5, at_height=30.0)])
    ac.reset(starts)
    cmd = np.array([DESCENT.elevator, 0, 0, DESCENT.throttle, 0, 0])
    t, cmde, height = _fly_recording(ac, cmd, 80)
    first = [int(np.argmax(height[:, i] <= 30.0)) for i in range(2)]
    assert 0 < first[1] < first[0] < 80  # each member its own step, at the recorded heights
    for i in range(2):
        assert height[first[i] - 1, i] > 30.0
        assert ac.faults.triggered_at[0, i] == t[first[i]]
        assert (cmde[: first[i], i] == AERO["Cmde"]).all()
        np.testing.assert_allclose(cmde[first[i]:, i], 0.5 * AERO["Cmde"], rtol=1e-15)
    # a second crossing: up above 30 m and down again does not trigger again
    times = ac.faults.triggered_at.copy()
    ac.X[:, X_PD] = -32.0
    ac.step(cmd)
    assert (ac.height > 30.0).all()
    ac.X[:, X_PD] = -29.0
    ac.step(cmd)
    np.testing.assert_array_equal(ac.faults.triggered_at, times)
    np.testing.assert_allclose(ac.P[:, P_CMDE], 0.5 * AERO["Cmde"], rtol=1e-15)
    # reset forgets the triggers: a member starting below triggers there, at t = 0
    starts[0, X_PD], starts[1, X_PD] = -31.0, -29.5
    ac.reset(starts)
    assert math.isnan(ac.faults.triggered_at[0, 0]) and ac.faults.triggered_at[0, 1] == 0.0
    assert ac.P[0, P_CMDE] == AERO["Cmde"]
    assert ac.P[1, P_CMDE] == pytest.approx(0.5 * AERO["Cmde"], rel=1e-15)
    np.testing.assert_array_equal(ac.P[0], P0)


def test_reset_forgets_every_trigger():
    ac = Aircraft(PARAMS, faults=[EngineThrust(0.5, at_time=0.02), GyroBias(0.1, at_time=0.02)])
    ac.reset(LEVEL.state)
    cmd = np.array([LEVEL.elevator, 0, 0, LEVEL.throttle, 0, 0])
    for _ in range(5):
        ac.step(cmd)
    assert not np.isnan(ac.faults.triggered_at).any()
    ac.reset(LEVEL.state)
    assert np.isnan(ac.faults.triggered_at).all() and ac.faults.triggered_at.shape == (2, 1)
    np.testing.assert_array_equal(ac.P[0], P0)


def test_a_fault_at_time_zero_acts_from_the_first_step():
    k = 0.5
    faulted = Aircraft(PARAMS, sensors=False, faults=[ElevatorEffectiveness(k, at_time=0.0)])
    by_hand = Aircraft(PARAMS.with_values(aero={key: k * AERO[key]
                                                for key in ("Cmde", "CLde", "CDde")}),
                       sensors=False)
    nominal = Aircraft(PARAMS, sensors=False)
    cmd = np.array([LEVEL.elevator + 0.05, 0, 0, LEVEL.throttle, 0, 0])
    for ac in (faulted, by_hand, nominal):
        ac.reset(LEVEL.state)
    assert faulted.faults.triggered_at[0, 0] == 0.0
    for ac in (faulted, by_hand, nominal):
        ac.step(cmd)
    np.testing.assert_allclose(faulted.X, by_hand.X, rtol=1e-14, atol=1e-14)
    assert not np.allclose(faulted.X, nominal.X, rtol=1e-9, atol=0)


# -- 4. composition ----------------------------------------------------------------------------

def test_faults_on_one_quantity_compose():
    ac = Aircraft(PARAMS, faults=[ElevatorEffectiveness(0.5, at_time=0.0),
                                  ElevatorEffectiveness(0.8, at_time=0.02),
                                  CGShift(0.1, at_time=0.0), CGShift(-0.04, at_time=0.02)])
    ac.reset(LEVEL.state)
    assert ac.P[0, P_CMDE] == pytest.approx(0.5 * AERO["Cmde"], rel=1e-15)
    cmd = np.array([LEVEL.elevator, 0, 0, LEVEL.throttle, 0, 0])
    ac.step(cmd)
    ac.step(cmd)
    for col, key in ((P_CMDE, "Cmde"), (P_CLDE, "CLde"), (P_CDDE, "CDde")):
        assert ac.P[0, col] == pytest.approx(0.4 * AERO[key], rel=1e-14)
    assert ac.P[0, P_XCG] == pytest.approx(0.06 * CHORD, rel=1e-12)


def test_icing_and_an_elevator_fault_both_scale_cmde():
    ac = Aircraft(PARAMS, faults=[Icing(1.0, at_time=0.0),
                                  ElevatorEffectiveness(0.5, at_time=0.0)])
    ac.reset(LEVEL.state)
    assert ac.P[0, P_CMDE] == pytest.approx(0.88 * 0.5 * AERO["Cmde"], rel=1e-14)
    assert ac.P[0, P_CLDE] == pytest.approx(0.5 * AERO["CLde"], rel=1e-14)  # icing: not CLδe
    assert ac.P[0, P_CLA] == pytest.approx(0.90 * AERO["CLalpha"], rel=1e-14)


def test_two_mass_changes_add():
    after = applied(MassChange(-20.0, at_time=0.0), applied(MassChange(-20.0, at_time=0.0)))
    assert after[P_MASS] == pytest.approx(160.0, rel=1e-14)
    assert after[P_IYY] == pytest.approx(0.8 * P0[P_IYY], rel=1e-12)


# -- 5. the command-line grammar ---------------------------------------------------------------

GOOD = [
    ("elevator=0.5@h=30", ElevatorEffectiveness(0.5, at_height=30.0)),
    ("mass=-40@t=20", MassChange(-40.0, at_time=20.0)),
    ("cg=0.1@t=20", CGShift(0.1, at_time=20.0)),
    ("gyro-bias=2e-2@h=30", GyroBias(0.02, at_height=30.0)),
    ("elevator-rate=0.25@t=0", ElevatorRate(0.25, at_time=0.0)),
    ("icing=1@h=50", Icing(1.0, at_height=50.0)),
    ("engine=0@t=10", EngineThrust(0.0, at_time=10.0)),
    ("gyro-dropout=3@t=5", GyroDropout(3.0, at_time=5.0)),
    ("altimeter-bias=-2.5@h=20", AltimeterBias(-2.5, at_height=20.0)),
    ("altimeter-dropout=1.5@t=7.5", AltimeterDropout(1.5, at_time=7.5)),
    ("  elevator=.5@t=1e1 ", ElevatorEffectiveness(0.5, at_time=10.0)),
    ("mass=+40@t=1.", MassChange(40.0, at_time=1.0)),
]


@pytest.mark.parametrize(("spec", "fault"), GOOD, ids=[s for s, _ in GOOD])
def test_parse_fault_reads_the_grammar(spec, fault):
    got = parse_fault(spec)
    assert got == fault and type(got) is type(fault)


def test_the_kinds_cover_the_ten_classes():
    assert set(KINDS) == {"elevator", "elevator-rate", "cg", "mass", "icing", "engine",
                          "gyro-bias", "gyro-dropout", "altimeter-bias", "altimeter-dropout"}
    assert len({cls for cls in KINDS.values()}) == 10


def test_parse_faults_joins_with_plus():
    assert parse_faults("elevator=0.5@h=30+gyro-bias=0.01@t=40") == [
        ElevatorEffectiveness(0.5, at_height=30.0), GyroBias(0.01, at_time=40.0)]
    # a sign or an exponent's + inside a number does not split
    assert parse_faults("mass=+40@t=1e+1+engine=0.5@t=2") == [
        MassChange(40.0, at_time=10.0), EngineThrust(0.5, at_time=2.0)]
    assert parse_faults("none") == [] and parse_faults("") == [] and parse_faults(" none ") == []


BAD = [
    ("flaps=0.5@t=1", ["unknown kind", "'flaps'", "elevator-rate", "altimeter-dropout"]),
    ("elevator=abc@t=1", ["'abc'", "elevator", "not a number", "(0, 100]"]),
    ("elevator=nan@t=1", ["'elevator=nan@t=1'", "must be finite"]),
    ("elevator=1e999@t=1", ["elevator", "finite"]),
    ("elevator=0@t=1", ["elevator", "(0, 100]", "got 0"]),
    ("elevator-rate=101@t=1", ["elevator-rate", "(0, 100]"]),
    ("engine=1.5@t=1", ["engine", "[0, 1]"]),
    ("icing=2@h=10", ["icing", "[0, 1]"]),
    ("cg=0.7@t=1", ["cg", "[-0.5, 0.5]"]),
    ("gyro-bias=2@t=1", ["gyro-bias", "[-1, 1]"]),
    ("gyro-dropout=0@t=1", ["gyro-dropout", "(0, 1000]"]),
    ("altimeter-bias=-150@t=1", ["altimeter-bias", "[-100, 100]"]),
    ("elevator=0.5", ["'elevator=0.5'", "KIND=VALUE@t=SECONDS", "KIND=VALUE@h=METRES"]),
    ("elevator=0.5@x=3", ["'elevator=0.5@x=3'", "'x=3'", "t=SECONDS", "h=METRES"]),
    ("elevator=0.5@t=soon", ["trigger", "time t (s)", "'soon'"]),
    ("elevator=0.5@h=high", ["trigger", "height h (m)", "'high'"]),
    ("elevator=0.5@t=-1", ["at_time", "[0.0, 100000.0]", "-1"]),
    ("elevator=0.5@h=-1", ["at_height", "[0.0, 20000.0]"]),
    ("elevator=0.5@t=", ["trigger", "''"]),
]


@pytest.mark.parametrize(("spec", "words"), BAD, ids=[s for s, _ in BAD])
def test_parse_fault_refuses_naming_the_bad_part(spec, words):
    with pytest.raises(ValueError) as err:
        parse_fault(spec)
    for word in words:
        assert word in str(err.value), (word, str(err.value))
    with pytest.raises(ValueError) as err:  # the same inside a list
        parse_faults(f"engine=0.5@t=1+{spec.strip()}")
    assert words[0] in str(err.value)


def test_parse_refuses_what_is_not_a_string():
    for call in (parse_fault, parse_faults):
        for bad in (None, 3, ["elevator=0.5@t=1"], b"elevator=0.5@t=1"):
            with pytest.raises(TypeError, match="must be a string"):
                call(bad)


ROUND = [ElevatorEffectiveness(0.5, at_height=30.0), ElevatorRate(0.125, at_time=2.5),
         CGShift(-0.25, at_time=20.0), MassChange(-40.0, at_time=20.0),
         MassChange(12.5, at_height=1e4), Icing(0.3, at_height=100.0),
         EngineThrust(0.0, at_time=0.0), GyroBias(-0.02, at_height=30.0),
         GyroDropout(1000.0, at_time=1e5), AltimeterBias(100.0, at_height=2e4),
         AltimeterDropout(0.75, at_time=3.0)]


@pytest.mark.parametrize("fault", ROUND, ids=lambda f: f.spec)
def test_spec_round_trips(fault):
    assert parse_fault(fault.spec) == fault
    assert fault.spec.startswith(f"{fault.kind}=")
    assert parse_faults("+".join(f.spec for f in ROUND)) == ROUND


def test_spec_round_trips_a_value_of_full_precision():
    fault = ElevatorEffectiveness(0.123456789, at_time=1234.56789)
    assert parse_fault(fault.spec) == fault


# -- 6. construction errors --------------------------------------------------------------------

@pytest.mark.parametrize("triggers", [{}, {"at_time": 1.0, "at_height": 2.0}])
def test_a_fault_needs_exactly_one_trigger(triggers):
    with pytest.raises(ValueError, match="ElevatorEffectiveness needs exactly one trigger"):
        ElevatorEffectiveness(0.5, **triggers)


RANGE_CASES = [  # class, refused values, accepted values at the ends, words of the message
    (ElevatorEffectiveness, [0.0, -1.0, 100.5], [1e-9, 100.0], "(0, 100]"),
    (ElevatorRate, [0.0, -0.5, 101.0], [1e-9, 100.0], "(0, 100]"),
    (CGShift, [0.51, -0.51, 3.0], [0.5, -0.5, 0.0], "[-0.5, 0.5]"),
    (Icing, [-0.01, 1.01], [0.0, 1.0], "[0, 1]"),
    (EngineThrust, [-0.01, 1.01], [0.0, 1.0], "[0, 1]"),
    (GyroBias, [1.01, -1.01], [1.0, -1.0, 0.0], "[-1, 1]"),
    (GyroDropout, [0.0, -1.0, 1000.5], [1e-6, 1000.0], "(0, 1000]"),
    (AltimeterBias, [100.5, -100.5], [100.0, -100.0], "[-100, 100]"),
    (AltimeterDropout, [0.0, 1001.0], [1000.0], "(0, 1000]"),
    (MassChange, [], [-1e6, 1e6, 0.0], ""),
]


@pytest.mark.parametrize(("cls", "bad", "good", "allowed"), RANGE_CASES,
                         ids=[c[0].__name__ for c in RANGE_CASES])
def test_values_out_of_range_are_refused_per_class(cls, bad, good, allowed):
    for x in bad:
        with pytest.raises(ValueError) as err:
            cls(x, at_time=1.0)
        assert f"{cls.__name__}.value ({cls.kind})" in str(err.value) and allowed in str(err.value)
    for x in good:
        assert cls(x, at_height=5.0).value == x
    for x in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match=f"{cls.__name__}.value must be finite"):
            cls(x, at_time=1.0)
    for x in ("0.5", True, None):
        with pytest.raises(TypeError, match=f"{cls.__name__}.value must be a real number"):
            cls(x, at_time=1.0)


@pytest.mark.parametrize(("trigger", "value", "error"), [
    ("at_time", -0.1, ValueError), ("at_time", 1e5 + 1, ValueError),
    ("at_time", math.nan, ValueError), ("at_time", "1", TypeError),
    ("at_height", -1.0, ValueError), ("at_height", 2e4 + 1, ValueError),
    ("at_height", math.inf, ValueError), ("at_height", [30.0], TypeError)])
def test_a_trigger_out_of_range_is_refused_naming_it(trigger, value, error):
    with pytest.raises(error, match=trigger):
        GyroBias(0.01, **{trigger: value})


def test_the_aircraft_refuses_mass_changes_leaving_less_than_a_tenth():
    with pytest.raises(ValueError, match=r"leave 19 kg of the 200 kg aircraft.*at least 0.1"):
        Aircraft(PARAMS, faults=[MassChange(-181.0, at_time=1.0)])
    with pytest.raises(ValueError, match=r"leave 10 kg of the 200 kg"):  # together
        Aircraft(PARAMS, faults=[MassChange(-100.0, at_time=1.0),
                                 MassChange(-90.0, at_height=10.0)])
    # a tenth exactly is allowed (with a step short enough for the light aircraft's gear)
    ac = Aircraft(PARAMS, dt=0.002, faults=[MassChange(-180.0, at_time=0.0)])
    ac.reset(LEVEL.state)
    assert ac.P[0, P_MASS] == pytest.approx(20.0, rel=1e-14)
    # additions: up to ten times the mass, however many
    Aircraft(PARAMS, faults=[MassChange(1800.0, at_time=1.0)])
    with pytest.raises(ValueError, match=r"make the 200 kg aircraft 2001 kg.*at most 10 times"):
        Aircraft(PARAMS, faults=[MassChange(1000.0, at_time=1.0),
                                 MassChange(801.0, at_height=10.0)])


@pytest.mark.parametrize(("specs", "message"), [
    # the factors multiply, the shifts and biases add, whichever have triggered: the extremes
    # are the factors below 1 (or above) together, the negative values (or positive) together
    (["elevator=100@t=0", "elevator=2@h=10"], "together they can make elevator 200 (the product"),
    (["elevator=50@t=0", "elevator=50@t=1", "elevator=0.01@t=2"],
     "together they can make elevator 2500"),  # ×2 500 between t = 1 and 2, ×25 after
    (["elevator-rate=20@t=0", "elevator-rate=20@t=1"], "together they can make elevator-rate 400"),
    (["cg=0.3@t=0", "cg=0.25@h=20"], "together they can make cg 0.55 (the sum"),
    (["cg=0.4@t=0", "cg=0.4@t=1", "cg=-0.4@t=2"], "together they can make cg 0.8"),
    (["gyro-bias=0.6@t=0", "gyro-bias=0.5@t=5"], "together they can make gyro-bias 1.1"),
    (["altimeter-bias=-60@t=0", "altimeter-bias=-50@t=5"],
     "together they can make altimeter-bias -110"),
    # icing's factors 1 + s (F − 1) multiply: two halves scale CD0 by 1.22² = 1.4884 > 1.44
    (["icing=0.5@t=0", "icing=0.5@t=5"], "together they scale CD0 by 1.4884, beyond the 1.44"),
])
def test_faults_of_one_kind_are_refused_when_together_they_leave_its_range(specs, message):
    faults = [parse_fault(s) for s in specs]
    with pytest.raises(ValueError, match=re.escape(message)):
        check_faults(faults)
    with pytest.raises(ValueError, match="together they"):
        Aircraft(PARAMS, faults=faults)
    # each alone, and together ones that stay in range whichever have triggered, are flown
    for f in faults:
        assert check_faults([f]) == (f,)
    ok = [parse_fault("elevator=100@t=0"), parse_fault("elevator=0.01@h=10"),
          parse_fault("cg=0.5@t=0"), parse_fault("cg=-0.5@t=1"),
          parse_fault("icing=0.4@t=0"), parse_fault("icing=0.4@t=1"),
          parse_fault("engine=0.5@t=0"), parse_fault("engine=0@t=1"),
          parse_fault("gyro-dropout=900@t=0"), parse_fault("gyro-dropout=900@t=1")]
    assert check_faults(ok) == tuple(ok)


def test_the_mass_range_of_the_mass_changes_by_hand():
    changes = [MassChange(-50.0, at_time=1.0), MassChange(30.0, at_height=20.0),
               MassChange(-20.0, at_time=5.0), MassChange(100.0, at_time=9.0)]
    # every release and no addition: 200 - 70; every addition and no release: 200 + 130
    assert check_mass_changes(changes, 200.0) == (130.0 / 200.0, 330.0 / 200.0)
    assert check_mass_changes([GyroBias(0.01, at_time=1.0)], 200.0) == (1.0, 1.0)


def test_check_faults_refuses_what_is_not_a_list_of_faults():
    f = GyroBias(0.01, at_time=1.0)
    assert check_faults(None) == () and check_faults([]) == ()
    assert check_faults(f) == (f,) and check_faults([f, f]) == (f, f)
    assert check_faults(x for x in [f]) == (f,)
    with pytest.raises(TypeError, match=r"faults\[1\] must be a Fault"):
        check_faults([f, 1.0])
    with pytest.raises(TypeError, match=r"faults\[0\] must be a Fault"):
        check_faults(["gyro-bias=0.01@t=1"])
    with pytest.raises(TypeError, match="parse_faults"):
        check_faults("gyro-bias=0.01@t=1")
    with pytest.raises(TypeError, match="parse_faults"):
        Aircraft(PARAMS, faults="gyro-bias=0.01@t=1")


# -- 7. pitch_rate_gain against the full linearisation -----------------------------------------

def _by_hand(fault):
    """The parameter file a fault turns the aircraft into, written with with_values."""
    if fault is None:
        return PARAMS
    if isinstance(fault, ElevatorEffectiveness):
        return PARAMS.with_values(aero={k: fault.value * AERO[k] for k in ("Cmde", "CLde",
                                                                            "CDde")})
    if isinstance(fault, Icing):
        return PARAMS.with_values(aero={k: AERO[k] * (1.0 + fault.value * (F - 1.0))
                                        for k, F in PUBLISHED_ICING.items()})
    if isinstance(fault, MassChange):  # Ixx, Iyy, Izz ∝ mass (radii of gyration); Ixz in kg m²
        f = (M + fault.value) / M
        return PARAMS.with_values(mass={"mass": M + fault.value,
                                        "Ixz": PARAMS["mass"]["Ixz"] * f})
    raise AssertionError(fault)


W = 5.0


def _linearised_gain(params, point):
    tau = params["surfaces"]["elevator_tau"]
    g = linearize(point, params).q_over_de("longitudinal") * control.tf([1.0], [tau, 1.0])
    return float(abs(g(1j * W)))


@pytest.mark.parametrize("fault", [None, ElevatorEffectiveness(0.5, at_time=0.0),
                                   ElevatorEffectiveness(1.8, at_time=0.0),
                                   Icing(0.5, at_time=0.0), Icing(1.0, at_time=0.0),
                                   MassChange(-40.0, at_time=0.0), MassChange(60.0, at_time=0.0)],
                         ids=lambda f: "none" if f is None else f.spec)
@pytest.mark.parametrize(("V", "gamma", "h"), [(45.0, 0.0, 100.0), (40.0, -0.05, 30.0),
                                               (52.0, -0.03, 800.0)])
def test_pitch_rate_gain_matches_the_full_linearisation(fault, V, gamma, h):
    params = _by_hand(fault)
    point = trim(params, V, gamma, h)
    P = P0 if fault is None else applied(fault)
    gain = pitch_rate_gain(P, [V], [point.alpha], [h], W)
    assert gain.shape == (1,)
    assert gain[0] == pytest.approx(_linearised_gain(params, point), rel=0.02)


def test_pitch_rate_gain_is_linear_in_the_elevators_effectiveness():
    # q/δe's numerator is M_δ s + M_α Z_δ − Z_α M_δ, its denominator free of δe: all × k
    alpha = [0.03, 0.08]
    nominal = pitch_rate_gain(P0, [45.0, 35.0], alpha, [50.0, 500.0], W)
    for k in (0.3, 2.0):
        faulted = pitch_rate_gain(applied(ElevatorEffectiveness(k, at_time=0.0)), [45.0, 35.0],
                                  alpha, [50.0, 500.0], W)
        np.testing.assert_allclose(faulted, k * nominal, rtol=1e-6)


def test_pitch_rate_gain_per_member_rows():
    rows = np.array([P0, applied(ElevatorEffectiveness(0.5, at_time=0.0)),
                     applied(MassChange(-40.0, at_time=0.0))])
    V, a, h = [45.0, 40.0, 50.0], [0.02, 0.05, 0.01], [30.0, 300.0, 1000.0]
    together = pitch_rate_gain(rows, V, a, h, W)
    alone = [pitch_rate_gain(rows[i], [V[i]], [a[i]], [h[i]], W)[0] for i in range(3)]
    np.testing.assert_allclose(together, alone, rtol=1e-14)
    shared = pitch_rate_gain(P0, V, a, h, W)  # one vector for all
    assert shared[0] == together[0] and shared[1] != together[1]


def test_pitch_rate_gain_is_nan_without_airspeed():
    gain = pitch_rate_gain(P0, [0.4, 0.0, 45.0], [0.0, 0.0, 0.03], [10.0, 10.0, 10.0], W)
    assert np.isnan(gain[:2]).all() and np.isfinite(gain[2]) and gain[2] > 0


@pytest.mark.parametrize(("args", "error", "match"), [
    ((P0, [45.0, 40.0], [0.03], [30.0, 30.0], W), ValueError, "one length"),
    ((P0, [[45.0]], [[0.03]], [[30.0]], W), ValueError, r"\(N,\) arrays"),
    ((np.tile(P0, (3, 1)), [45.0, 40.0], [0.03, 0.03], [30.0, 30.0], W), ValueError,
     "one per aircraft"),
    ((P0, [45.0], [0.03], [30.0], 0.0), ValueError, "w must be > 0"),
    ((P0, [45.0], [0.03], [30.0], -5.0), ValueError, "w must be > 0"),
    ((P0, [45.0], [0.03], [4e4], W), ValueError, "height"),
    ((P0, [45.0], [0.03], [-6000.0], W), ValueError, "height"),
    ((P0, [math.nan], [0.03], [30.0], W), ValueError, "airspeed"),
    ((P0, [45.0], [math.inf], [30.0], W), ValueError, "alpha"),
])
def test_pitch_rate_gain_refuses_bad_arguments(args, error, match):
    with pytest.raises(error, match=match):
        pitch_rate_gain(*args)


def test_pitch_rate_gain_refuses_a_short_parameter_vector():
    with pytest.raises(ValueError, match="P"):
        pitch_rate_gain(P0[: N_PARAMS - 1], [45.0], [0.03], [30.0], W)


# -- 8. a landing with a fault -----------------------------------------------------------------

@pytest.fixture(scope="module")
def faulted_landing():
    return fly("aimc", faults=[ElevatorEffectiveness(0.5, at_height=30.0)], batch=2,
               record=True, t_max=85.0)


def test_fly_triggers_the_fault_where_the_centre_of_gravity_reaches_30_m(faulted_landing):
    res = faulted_landing
    assert res.faults == (ElevatorEffectiveness(0.5, at_height=30.0),)
    ft = res.fault_times
    assert ft.shape == (1, 2) and np.isfinite(ft).all()
    # the c.g. height from the recorded wheel height, pitch and bank: the lowest wheel at body
    # (x, y, z) lies −x sin θ + y sin φ cos θ + z cos φ cos θ below the c.g.
    th, ph = np.radians(res.series["pitch"]), np.radians(res.series["bank"])
    gear = PARAMS["gear"]
    below = np.max([-x * np.sin(th) + y * np.sin(ph) * np.cos(th) + z * np.cos(ph) * np.cos(th)
                    for x, y, z in (gear[k] for k in ("nose", "left_main", "right_main"))],
                   axis=0)
    cg = res.series["height"] + below
    dt = design_autopilot(PARAMS).dt
    for i in range(2):
        assert ft[0, i] == pytest.approx(0.01 * round(ft[0, i] / 0.01), abs=1e-9)  # a step
        before = res.t < ft[0, i] - 1e-9
        assert (cg[before, i] > 30.0).all()  # above 30 m at every sample before
        k = int(np.flatnonzero(~before)[0])  # the first sample at or after the trigger
        assert res.t[k] - ft[0, i] < dt
        assert cg[k, i] <= 30.0 + 1e-9 and cg[k - 1, i] > 30.0


def test_fly_with_a_halved_elevator_halves_the_true_gain(faulted_landing):
    res = faulted_landing
    s = res.series
    assert s["true_gain"].shape == s["model_gain"].shape == (res.t.size, 2)
    for i in range(2):
        k = int(np.flatnonzero(res.t >= res.fault_times[0, i] - 1e-9)[0])
        assert s["airspeed"][k, i] == pytest.approx(s["airspeed"][k - 1, i], rel=0.005)
        assert s["true_gain"][k, i] / s["true_gain"][k - 1, i] == pytest.approx(0.5, rel=0.05)
        assert np.isfinite(s["model_gain"][:, i]).all()


def test_fly_with_a_fault_reports_the_gains_at_touchdown(faulted_landing):
    design = design_autopilot(PARAMS)
    half = _by_hand(ElevatorEffectiveness(0.5, at_time=0.0))
    for m in faulted_landing.metrics:
        assert m["touched_down"]
        assert math.isfinite(m["model_gain"]) and m["model_gain"] > 0
        # the aircraft's own gain there: half an elevator at the touchdown airspeed, by the
        # full linearisation at that speed on the shallow path near the ground
        point = trim(half, m["airspeed"], -math.asin(m["sink_rate"] / m["airspeed"]), 1.0)
        lin = linearize(point, half).q_over_de("longitudinal")
        tau = half["surfaces"]["elevator_tau"]
        w = 1.0 / design.lam_q
        ref = abs((lin * control.tf([1.0], [tau, 1.0]))(1j * w))
        assert m["true_gain"] == pytest.approx(ref, rel=0.05)


def test_pitch_rate_gain_beyond_the_envelope_is_not_inf():
    try:
        gain = pitch_rate_gain(P0, [7.25371930533457e103], [0.0], [0.0], 1.0)
    except ValueError:
        return
    assert not np.isinf(gain).any()


# -- fly's fault and anti-windup arguments, fuzzed (refused before any flight) ---------------

_DESIGN = design_autopilot()
_ODD = st.one_of(st.none(), st.integers(), st.floats(), st.text(max_size=8),
                 st.lists(st.integers(), min_size=1, max_size=3), st.booleans())


@settings(max_examples=40, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(faults=_ODD)
def test_fly_refuses_anything_but_faults_before_flying(faults):
    if faults is None:
        return  # no faults: a valid call (flown elsewhere)
    with pytest.raises(TypeError, match="faults"):
        fly("aimc", design=_DESIGN, faults=faults, t_max=0.02, record=False)


@settings(max_examples=40, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(value=_ODD)
def test_fly_refuses_a_non_boolean_anti_windup(value):
    if isinstance(value, bool):
        res = fly("aimc", design=_DESIGN, anti_windup=value, t_max=0.02, record=False)
        assert not res.metrics[0]["touched_down"]  # 0.02 s of flight at 100 m
        return
    with pytest.raises(TypeError, match="anti_windup must be True or False"):
        fly("aimc", design=_DESIGN, anti_windup=value, t_max=0.02, record=False)


def _saturating_measurements(design):
    """One aircraft in the air on the steep segment, pitched 10° below the command, not rotating:
    the pitch loop asks for nose-up pitch rate that a still gyro never shows, so the inner loop
    drives the elevator to its stop and holds it there."""
    from aimc.uav.sensors import SIGNALS as names

    m = {k: np.zeros(1) for k in names}
    m["theta"][:] = design.landing.theta - math.radians(10.0)
    m["airspeed"][:] = m["ground_speed"][:] = m["vn"][:] = 45.0
    m["height"][:] = 50.0
    m["agl"][:] = np.nan
    m["north"][:] = -2000.0
    return m


@pytest.mark.parametrize("inner", ["imc", "aimc"])
def test_cascade_anti_windup_settles_the_pitch_integral_at_zero(inner):
    """With the elevator held on its stop and q = 0 measured, the pitch PI's back-calculation
    toward the applied output (1 + k) q = 0 settles its integral where dI = (kp dt/ti) e +
    (dt/tt)(0 − kp e − I) vanishes: I = 0 for tt = ti (by hand), so q_cmd is the proportional
    part kp e alone; without the anti-windup the integral winds the command to its limit."""
    from aimc.autoland import Autopilot
    from aimc.autoland.autopilot import Q_MAX

    design = _DESIGN
    m = _saturating_measurements(design)
    wow = np.zeros(1, dtype=bool)
    q_cmd = {}
    for anti_windup in (False, True):
        ap = Autopilot(design, inner, batch=1, anti_windup=anti_windup)
        for _ in range(round(20.0 / design.dt)):
            ap.step(m, wow)
        q_cmd[anti_windup] = float(ap.q_cmd[0])
        elevator = float(ap.commands[0, 0])
        assert abs(elevator) == pytest.approx(math.radians(25.0), rel=1e-6)  # on its stop
    e = float(ap.theta_cmd[0] - m["theta"][0])  # the height loop's pitch command tracks too
    assert abs(q_cmd[False]) == pytest.approx(Q_MAX, rel=1e-9)  # wound to a limit
    assert q_cmd[True] == pytest.approx(design.pitch.kp * e, rel=0.02)
    # the autopilot flies it by default, and so does fly
    ap = Autopilot(design, inner, batch=1)
    for _ in range(round(20.0 / design.dt)):
        ap.step(m, wow)
    assert float(ap.q_cmd[0]) == q_cmd[True]
    assert inspect.signature(fly).parameters["anti_windup"].default is True


def test_cascade_anti_windup_back_calculates_the_height_loop_on_the_flares_signals():
    """With the flare the height loop flies the fused pitch and the filtered blended sink, and
    its back-calculation takes the same signals: an altimeter reading a steady 30 m (fresh
    readings, ±1 µm) against a vertical velocity of 1 m/s down blends to a sink near 0, and the
    height PI's applied output is the fused pitch less the segment's feed-forward and the rate
    term on that sink, not on the 1 m/s."""
    from aimc.autoland import Autopilot
    from aimc.autoland.autopilot import _RATE_F, _SEG_FF, _THETA_EST
    from aimc.controllers.pid import _UA

    design = _DESIGN
    m = _saturating_measurements(design)
    m["vd"][:] = 1.0
    wow = np.zeros(1, dtype=bool)
    ap = Autopilot(design, "imc", batch=1, flare=True, anti_windup=True)
    for i in range(round(5.0 / design.dt)):
        m["agl"][:] = 30.0 + (1e-6 if i % 2 else -1e-6)
        ap.step(m, wow)
    st = ap._state
    assert abs(st[_RATE_F, 0]) < 0.05  # the altimeter's derivative, not the 1 m/s
    expected = st[_THETA_EST, 0] - st[_SEG_FF, 0] - ap.k_sink * st[_RATE_F, 0]
    applied = ap.height._S[0, _UA]
    assert applied == pytest.approx(expected, abs=1e-12)
    assert abs(applied - (expected - ap.k_sink * (1.0 - st[_RATE_F, 0]))) > 0.5 * abs(ap.k_sink)


def test_landing_cli_flies_the_anti_windup_unless_told_not_to(capsys):
    """``aimc landing`` passes ``--anti-windup`` (the default) and ``--no-anti-windup`` to
    ``fly``: with the weak elevator fixed IMC's elevator sits on its stops, so the two fly
    differently, each as ``fly`` does with the same setting, and ``fly`` unasked as with it on;
    the two flags exclude each other."""
    from aimc.cli import main
    from aimc.uav.faults import parse_faults

    faults = parse_faults("elevator=0.5@h=30")
    sinks = {}
    for flag, on in (([], True), (["--no-anti-windup"], False), (["--anti-windup"], True)):
        assert main(["landing", "--controller", "imc", "--fault", "elevator=0.5@h=30",
                     "--json", *flag]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["anti_windup"] is on
        direct = fly("imc", faults=faults, anti_windup=on, record=False).metrics[0]
        assert out["sink_rate"] == pytest.approx(direct["sink_rate"], rel=1e-12)
        sinks[on] = out["sink_rate"]
    assert sinks[True] != sinks[False]
    # and fly's own default is the anti-windup: unasked, it flies as with anti_windup=True
    assert fly("imc", faults=faults, record=False).metrics[0]["sink_rate"] == pytest.approx(
        sinks[True], rel=1e-12)
    assert main(["landing", "--anti-windup", "--no-anti-windup"]) == 2
    assert "not allowed with" in capsys.readouterr().err
