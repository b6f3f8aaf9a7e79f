"""The gear's geometry and the tail skid: the optional tail point and its default, the pitch
limits worked by hand, the skid's force and moment against hand formulas, a nose-high drop onto
the tail, and a landing that never strikes its tail computing what it did before the skid."""

import math
from importlib import resources

import numpy as np
import pytest

from aimc.uav import Aircraft, contact_points, load_params, pitch_limits
from aimc.uav.dynamics import (
    N_STATE,
    X_PD,
    X_Q,
    X_U,
    X_W,
    derivatives,
    euler_to_quaternion,
    rotation_matrices,
)

PARAMS = load_params()
SHIPPED = (resources.files("aimc.data") / "uav200.toml").read_text()
G = 9.80665
#: A made-up gear: the nose wheel lower than the mains, the tail higher than the shipped one.
ODD_GEAR = {"nose": [1.0, 0.0, 0.65], "left_main": [-0.3, -0.7, 0.55],
            "right_main": [-0.3, 0.7, 0.55], "tail": [-2.0, 0.0, 0.25]}


def _load(tmp_path, text):
    path = tmp_path / "aircraft.toml"
    path.write_text(text)
    return load_params(path)


def _resting(params, theta, sink=0.0):
    """A state at rest, wings level, pitch theta, its main wheels ``sink`` m into the runway."""
    g = params["gear"]
    x_m = 0.5 * (g["left_main"][0] + g["right_main"][0])
    z_m = 0.5 * (g["left_main"][2] + g["right_main"][2])
    X = np.zeros(N_STATE)
    X[6:10] = euler_to_quaternion(0.0, theta, 0.0)
    X[X_PD] = -(z_m * math.cos(theta) - x_m * math.sin(theta) - sink)  # x sinθ − z cosθ + h = 0
    return X


# -- the tail point in the parameter file -------------------------------------------------------
def test_the_shipped_file_has_no_tail_and_gets_the_default_rule():
    assert "\ntail = " not in SHIPPED and "\n# tail = [-2.4, 0.0, 0.11]" in SHIPPED
    L = PARAMS["mass"]["fuselage_length"]
    assert L == 4.0
    np.testing.assert_allclose(PARAMS["gear"]["tail"], [-0.6 * L, 0.0, 0.2 * 0.55], rtol=1e-15)
    np.testing.assert_allclose(PARAMS["gear"]["tail"], [-2.4, 0.0, 0.11], rtol=1e-12)
    assert all(isinstance(v, float) for v in PARAMS["gear"]["tail"])
    np.testing.assert_allclose(contact_points()["tail"], [-2.4, 0.0, 0.11], rtol=1e-12)


def test_a_tail_in_the_file_or_in_with_values_is_used(tmp_path):
    text = SHIPPED.replace("# tail = [-2.4, 0.0, 0.11]", "tail = [-1.5, 0.1, 0.3]")
    p = _load(tmp_path, text)
    assert p["gear"]["tail"] == [-1.5, 0.1, 0.3]
    assert ("gear", "tail") not in p.defaulted
    q = PARAMS.with_values(gear={"tail": [-1.5, 0.1, 0.3]})
    assert q["gear"]["tail"] == [-1.5, 0.1, 0.3] and "gear.tail" in q.source
    np.testing.assert_array_equal(p.vector(), q.vector())
    # the same tail written explicitly as the default: the same aircraft
    same = _load(tmp_path, SHIPPED.replace("# tail = [-2.4, 0.0, 0.11]",
                                           f"tail = {PARAMS['gear']['tail']!r}"))
    np.testing.assert_array_equal(same.vector(), PARAMS.vector())


def test_a_defaulted_tail_follows_the_keys_it_comes_from(tmp_path):
    longer = PARAMS.with_values(mass={"fuselage_length": 5.0})
    np.testing.assert_allclose(longer["gear"]["tail"], [-3.0, 0.0, 0.11], rtol=1e-12)
    from_file = _load(tmp_path, SHIPPED.replace("fuselage_length = 4.0", "fuselage_length = 5.0"))
    assert from_file.values == longer.values
    taller = PARAMS.with_values(gear={"left_main": [-0.25, -0.8, 0.65],
                                      "right_main": [-0.25, 0.8, 0.75]})
    np.testing.assert_allclose(taller["gear"]["tail"], [-2.4, 0.0, 0.14], rtol=1e-12)
    given = PARAMS.with_values(gear={"tail": [-2.0, 0.0, 0.2]})
    assert given.with_values(mass={"fuselage_length": 5.0})["gear"]["tail"] == [-2.0, 0.0, 0.2]


@pytest.mark.parametrize(("tail", "match"), [
    ("[-0.1, 0.0, 0.2]", r"\[gear\] tail must lie behind the main wheels \(x below -0.25 m, "
                         r"the smaller x of \[gear\] left_main and right_main\); got "
                         r"\[-0.1, 0, 0.2\]$"),
    ("[-2.0, 0.0, 0.0]", r"\[gear\] tail: z must lie in \(0, 20\] m \(below the centre of "
                         r"gravity\)"),
    ("[-200.0, 0.0, 0.1]", r"\[gear\] tail: x must lie in \[-100, 100\] m"),
    ("[-2.0, 0.0]", r"\[gear\] tail must be a list of three numbers"),
    ('"aft"', r"\[gear\] tail must be a list of three numbers"),
])
def test_a_bad_tail_is_refused_naming_it(tmp_path, tail, match):
    with pytest.raises(ValueError, match=match):
        _load(tmp_path, SHIPPED.replace("# tail = [-2.4, 0.0, 0.11]", f"tail = {tail}"))


def test_a_default_tail_that_does_not_fit_names_the_keys_it_comes_from(tmp_path):
    # mains moved back to x = -2.5 m: behind the default tail at -0.6 × 4 m
    mains = {"left_main": [-2.5, -0.8, 0.55], "right_main": [-2.5, 0.8, 0.55]}
    with pytest.raises(ValueError, match=r"\[gear\] tail must lie behind the main wheels .* "
                                         r"\(\[gear\] tail is not given, and its default "
                                         r"\[-0.6 × \[mass\] fuselage_length, 0, 0.2 × mean z "
                                         r"of \[gear\] left_main, right_main\] gives this point; "
                                         r"give \[gear\] tail\)"):
        PARAMS.with_values(gear=mains)
    text = SHIPPED.replace("left_main = [-0.25, -0.8, 0.55]", "left_main = [-2.5, -0.8, 0.55]")
    text = text.replace("right_main = [-0.25, 0.8, 0.55]", "right_main = [-2.5, 0.8, 0.55]")
    with pytest.raises(ValueError, match=r"x below -2.5 m.*; got \[-2.4, 0, 0.11\] .* its "
                                         r"default .*fuselage_length"):
        _load(tmp_path, text)
    ok = text.replace("# tail = [-2.4, 0.0, 0.11]", "tail = [-2.7, 0.0, 0.1]")
    assert _load(tmp_path, ok)["gear"]["tail"] == [-2.7, 0.0, 0.1]
    assert PARAMS.with_values(gear={**mains, "tail": [-2.7, 0.0, 0.1]})["gear"]["tail"][0] == -2.7


# -- pitch limits by hand ---------------------------------------------------------------------
def test_pitch_limits_of_the_shipped_gear():
    nose_first, tail_strike = pitch_limits()
    assert nose_first == 0.0  # nose and mains at the same z
    assert tail_strike == pytest.approx(math.atan(0.44 / 2.15), rel=1e-12)
    assert math.degrees(tail_strike) == pytest.approx(11.566, abs=1e-3)
    assert pitch_limits(PARAMS) == (nose_first, tail_strike)


def test_pitch_limits_of_a_made_up_gear():
    p = PARAMS.with_values(gear=ODD_GEAR)
    nose_first, tail_strike = pitch_limits(p)
    # mains' mean point (-0.3, z 0.55); the nose 0.10 m lower over 1.3 m: nose up to touch
    assert nose_first == pytest.approx(math.atan(0.10 / 1.3), rel=1e-12)
    assert math.degrees(nose_first) == pytest.approx(4.399, abs=1e-3)
    # the tail 0.30 m above the mains' line, 1.7 m behind them
    assert tail_strike == pytest.approx(math.atan(0.30 / 1.7), rel=1e-12)
    # mains at different heights: their mean point counts (z 0.5 and 0.7: 0.6)
    uneven = p.with_values(gear={"left_main": [-0.3, -0.7, 0.5], "right_main": [-0.3, 0.7, 0.7]})
    assert pitch_limits(uneven) == pytest.approx((math.atan(0.05 / 1.3), math.atan(0.35 / 1.7)),
                                                 rel=1e-12)
    # a tail below the mains' line (a tail-dragger's skid): strikes at a nose-down attitude
    low = PARAMS.with_values(gear={"tail": [-2.0, 0.0, 0.7]})
    assert pitch_limits(low)[1] == pytest.approx(-math.atan(0.15 / 1.75), rel=1e-12)
    with pytest.raises(TypeError, match="params must be an AircraftParams"):
        pitch_limits({"gear": ODD_GEAR})


@pytest.mark.parametrize("gear", [None, ODD_GEAR])
def test_at_the_pitch_limits_the_points_touch_together(gear):
    p = PARAMS if gear is None else PARAMS.with_values(gear=gear)
    nose_first, tail_strike = pitch_limits(p)
    points = contact_points(p)

    def heights(X):  # of each point, from numpy's rotation matrix
        R = rotation_matrices(X[6:10])
        return {k: -(X[X_PD] + R[2] @ r) for k, r in points.items()}

    ac = Aircraft(p)
    ac.reset(_resting(p, tail_strike))
    assert ac.wheel_height[0] == pytest.approx(0.0, abs=1e-12)
    assert ac.tail_height[0] == pytest.approx(0.0, abs=1e-12)
    h = heights(ac.X[0])
    assert h["nose"] > 0.1 and h["tail"] == pytest.approx(0.0, abs=1e-12)
    assert 0.5 * (h["left_main"] + h["right_main"]) == pytest.approx(0.0, abs=1e-12)
    ac.reset(_resting(p, nose_first))
    h = heights(ac.X[0])
    assert h["nose"] == pytest.approx(0.0, abs=1e-12)
    assert ac.wheel_height[0] == pytest.approx(0.0, abs=1e-12)
    assert ac.tail_height[0] > 0.1


# -- the skid's force and moment, by hand --------------------------------------------------------
def test_the_skid_pushes_with_the_main_struts_spring_by_hand():
    # at rest at the tail-strike attitude, 1 cm into the runway: mains and tail each carry
    # k·1 cm, the nose wheel is in the air; no speed, so no damping and no friction
    p = PARAMS.with_switches(aero=False, thrust=False)
    theta = pitch_limits(p)[1]
    X = _resting(p, theta, sink=0.01)
    zero = np.zeros((1, 3))
    xdot = derivatives(X[None], np.zeros((1, 6)), zero, zero, p.vector())[0]
    k, m = p["gear"]["main_stiffness"], p.mass
    R = rotation_matrices(X[6:10])
    a_ned = R @ xdot[X_U: X_W + 1]
    assert a_ned[2] == pytest.approx(G - 3 * k * 0.01 / m, rel=1e-9)
    assert abs(a_ned[0]) < 1e-9 and abs(a_ned[1]) < 1e-9
    # pitching moment of the three upward forces F = k·1 cm: M = Σ F (z sinθ + x cosθ)
    moment = sum(k * 0.01 * (r[2] * math.sin(theta) + r[0] * math.cos(theta))
                 for name, r in contact_points(p).items() if name != "nose")
    assert xdot[X_Q] == pytest.approx(moment / p.inertia[1, 1], rel=1e-9)


@pytest.mark.parametrize("direction", [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)])
def test_the_skid_slides_against_its_velocity_with_side_friction(direction):
    # sliding at 1 m/s over the runway on mains and tail: the tail's friction is μ_side F_n
    # against the motion whichever way it goes; the mains' μ_roll along, μ_side across
    p = PARAMS.with_switches(aero=False, thrust=False)
    g = p["gear"]
    theta = pitch_limits(p)[1]
    X = _resting(p, theta, sink=0.01)
    v_ned = np.array([*direction, 0.0])
    R = rotation_matrices(X[6:10])
    X[X_U: X_W + 1] = R.T @ v_ned
    zero = np.zeros((1, 3))
    xdot = derivatives(X[None], np.zeros((1, 6)), zero, zero, p.vector())[0]
    fn = g["main_stiffness"] * 0.01
    mu_mains = g["mu_roll"] if direction[1] == 0.0 else g["mu_side"]
    smooth = 1.0 / math.sqrt(1.0 + g["slip_speed"] ** 2)
    expected = -(2 * mu_mains + g["mu_side"]) * fn * smooth / p.mass * v_ned[:2]
    np.testing.assert_allclose((R @ xdot[X_U: X_W + 1])[:2], expected, rtol=1e-9, atol=1e-12)


def test_a_nose_high_drop_lands_on_the_tail_skid_first():
    # 14° nose up (beyond the 11.6° tail strike), the tail 10 cm above the runway, gravity
    # alone: the skid meets the runway first, holds, slows the fall and pitches the nose down
    # onto the mains; the aircraft ends at rest on its three wheels
    p = PARAMS.with_switches(aero=False, thrust=False)
    theta = math.radians(14.0)
    x_t, _, z_t = p["gear"]["tail"]
    X = np.zeros(N_STATE)
    X[6:10] = euler_to_quaternion(0.0, theta, 0.0)
    X[X_PD] = -(z_t * math.cos(theta) - x_t * math.sin(theta) + 0.1)
    ac = Aircraft(p, dt=0.002)
    ac.reset(X)
    assert ac.tail_height[0] == pytest.approx(0.1, abs=1e-12)
    assert ac.wheel_height[0] > ac.tail_height[0]
    t_tail = t_wheel = None
    tail_low = math.inf
    for _ in range(round(6.0 / ac.dt)):
        q_before = ac.X[0, X_Q]
        ac.step(np.zeros(6))
        tail_low = min(tail_low, ac.tail_height[0])
        if t_tail is None and ac.tail_height[0] <= 0.0:
            t_tail, sink_tail = ac.time, ac.velocity_ned[0, 2]
            assert not ac.weight_on_wheels[0]  # the skid is no wheel
            assert q_before == 0.0  # falling freely until then
        if t_wheel is None and ac.weight_on_wheels[0]:
            t_wheel, sink_wheel, q_wheel = ac.time, ac.velocity_ned[0, 2], ac.X[0, X_Q]
    assert t_tail is not None and t_wheel is not None and t_tail < t_wheel
    assert sink_tail == pytest.approx(math.sqrt(2 * G * 0.1), rel=0.02)
    assert sink_wheel < sink_tail + G * (t_wheel - t_tail) - 0.1  # the skid carried weight
    assert q_wheel < -0.3  # and pushed the nose down
    assert tail_low > -0.1  # it did not sink through the runway
    # at rest on three wheels, the nose about level, the tail well clear
    assert np.linalg.norm(ac.X[0, X_U: X_W + 1]) < 1e-3
    assert abs(math.degrees(ac.euler[0, 1])) < 1.0
    assert ac.tail_height[0] > 0.3


# -- a landing that never strikes its tail: the numbers from before the skid -----------------
def test_a_landing_without_a_tail_strike_is_unchanged(on_paper_track):
    from aimc.autoland import design_autopilot, fly

    m = fly("aimc", (0.0, 0.0, 0.0), design=design_autopilot(), seed=0, record=False,
            flare=False).metrics[0]
    # Table 3's AIMC landing in calm air: the tail and the altimeter do not move it (the
    # numbers are the pin of the paper's track, conftest.PAPER_TRACK)
    on_paper_track(m)
