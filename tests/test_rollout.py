"""The roll-out's steering and brakes: the nose-wheel law and the brakes' timing by hand, and a
crabbed touchdown in gusts that ground-looped without the nose wheel's yaw-rate damping staying
on the centreline."""

import math

import numpy as np
import pytest

from aimc.autoland import Autopilot, design_autopilot, fly
from aimc.autoland.autopilot import (
    BRAKE_DELAY,
    BRAKE_STRAIGHT,
    NOSE_STEER_DAMPING,
    NOSE_STEER_GAIN,
)
from aimc.uav.dynamics import C_BRAKE, C_NOSE_STEER
from aimc.uav.sensors import SIGNALS


@pytest.fixture(scope="module")
def design():
    return design_autopilot()


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@pytest.mark.parametrize("psi_deg, r, east", [
    (-14.0, 0.0, 0.0),     # a crabbed touchdown, not yet turning
    (-14.0, 0.3, 0.0),     # turning toward the runway: the damping takes some steering back
    (5.0, -0.2, 0.0),
    (0.0, 0.0, 3.0),       # 3 m right of the centreline: heading command 0.06 rad left
    (2.0, 0.1, -20.0),     # far left: the heading command's 0.1 rad bound
    (-40.0, -1.0, 0.0),    # beyond the wheel's limit
])
def test_nose_wheel_steering_by_hand(design, psi_deg, r, east):
    """On the ground δn = k·wrap(clip(−0.02·east, ±0.1) − ψ) − k_r·r, bounded by the wheel's
    limit (k = 1, k_r = 0.25 s), written out here from the documented law."""
    assert (NOSE_STEER_GAIN, NOSE_STEER_DAMPING) == (1.0, 0.25)
    ap = Autopilot(design, "aimc", batch=1)
    m = {k: np.zeros(1) for k in SIGNALS}
    m["airspeed"][:] = m["ground_speed"][:] = m["vn"][:] = 40.0
    m["height"][:] = m["agl"][:] = 0.5
    m["psi"][:] = math.radians(psi_deg)
    m["r"][:] = r
    m["east"][:] = east
    cmd = ap.step(m, np.ones(1, dtype=bool))
    psi_cmd = min(max(-0.02 * east, -0.1), 0.1)
    limit = ap.steer_limit
    expected = min(max(1.0 * _wrap(psi_cmd - math.radians(psi_deg)) - 0.25 * r, -limit), limit)
    assert cmd[0, C_NOSE_STEER] == pytest.approx(expected, abs=1e-12)
    # in the air the nose wheel is straight
    ap = Autopilot(design, "aimc", batch=1)
    m["height"][:] = m["agl"][:] = 30.0
    assert ap.step(m, np.zeros(1, dtype=bool))[0, C_NOSE_STEER] == 0.0


def test_crabbed_touchdown_in_gusts_rolls_out_straight(design):
    """Moderate turbulence with the paper's crosswind, ten of the bench's seeds (296–305): the
    aircraft touch down 8–24° crabbed, the wheels sliding up to 18 m/s across the heading. With
    the nose wheel steered on the heading error alone two of them spun round (97° and 167° off the
    runway's heading after the first 1.5 s; seed 300 22 m off the centreline). With the yaw-rate
    damping all ten stay within 10 m of the centreline (the issue's bound) and, from 1.5 s after
    touchdown until they slow below 5 m/s, within 10° of the runway's heading (2° measured)."""
    res = fly("aimc", (6.0, 10.0, 0.0), "moderate", seed=np.arange(296, 306), batch=10,
              design=design, record=True)
    heading = res.series["heading"]
    for i, m in enumerate(res.metrics):
        assert m["touched_down"] and m["stopped"], i
        assert m["max_wheel_offset"] <= 10.0, (i, m["max_wheel_offset"])
        after = (res.t > m["time"] + 1.5) & (res.series["ground_speed"][:, i] > 5.0)
        assert after.any()
        assert np.max(np.abs(heading[after, i])) <= 10.0, (i, np.max(np.abs(heading[after, i])))
    assert abs(res.metrics[4]["crab_deg"]) > 10.0  # seed 300: the crabbed touchdown


def test_brakes_at_once_only_for_a_straight_touchdown(design):
    """The brakes are decided at the first contact: on at once for the members whose course
    (arctan2 of the measured ground velocity) is within 6° of the heading, else from 1 s after
    it; a crabbed member that straightens after the contact still waits, and nobody brakes in
    the air."""
    assert (BRAKE_DELAY, BRAKE_STRAIGHT) == (1.0, math.radians(6.0))
    slip = np.radians([2.0, -5.0, 10.0, -14.0])  # course minus heading at the first contact
    psi = np.radians([0.0, 3.0, -10.0, -14.0])
    n = len(slip)
    ap = Autopilot(design, "aimc", batch=n)
    m = {k: np.zeros(n) for k in SIGNALS}
    m["airspeed"][:] = 42.0
    m["psi"][:] = psi
    m["vn"][:], m["ve"][:] = 42.0 * np.cos(psi + slip), 42.0 * np.sin(psi + slip)
    m["ground_speed"][:] = 42.0
    m["height"][:] = m["agl"][:] = 0.3
    assert np.all(ap.step(m, np.zeros(n, dtype=bool))[:, C_BRAKE] == 0.0)
    m["height"][:] = m["agl"][:] = 0.0
    steps = round(BRAKE_DELAY / ap.dt)
    brakes = []
    for k in range(steps + 3):
        brakes.append(ap.step(m, np.ones(n, dtype=bool))[:, C_BRAKE].copy())
        if k == 0:  # the crabbed members straighten: too late, the decision is taken
            m["vn"][:], m["ve"][:] = 42.0 * np.cos(psi), 42.0 * np.sin(psi)
    brakes = np.array(brakes)
    np.testing.assert_array_equal(brakes[:, :2], 1.0)
    np.testing.assert_array_equal(brakes[: steps - 1, 2:], 0.0)
    np.testing.assert_array_equal(brakes[steps + 1:, 2:], 1.0)
