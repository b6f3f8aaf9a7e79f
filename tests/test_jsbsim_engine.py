"""The JSBSim engine (aimc.jsbsim.model, aimc.jsbsim.fleet) on the c172x shipped with JSBSim,
checked against values worked by hand from its XML, JSBSim's own properties read directly,
physical invariants, and our own engine (aimc.uav.Aircraft) for the exported UAV.

The c172x's flight-control system (aircraft/c172x/c172x.xml): the elevator command goes through
an aerosurface_scale of −28° to +23° with gain 0.01745 (rad per degree), then an actuator with a
lag of 60 rad/s, a hysteresis of 0.05 rad, a bias of 0.002 rad and a clip of ±0.34 rad; each
aileron −20° to +15° clipped to [−0.35, 0.26] rad with a hysteresis of 0.005 rad, the effective
aileron 0.5 (left − right); the rudder ±16° with no actuator; the nose gear steers 10°.
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from aimc.autoland import fly  # noqa: E402
from aimc.autoland.landing import initial_state  # noqa: E402
from aimc.autoland.track import StandardTrack  # noqa: E402
from aimc.jsbsim import export_jsbsim, locate, open_model  # noqa: E402
from aimc.jsbsim.model import (  # noqa: E402
    COMMANDS,
    FT,
    INCH,
    _command_owner_copy,
    geometric_height,
    load_fdm,
    planet_radii,
    quiet,
)
from aimc.uav import Aircraft, load_params  # noqa: E402
from aimc.uav.dynamics import (  # noqa: E402
    C_AILERON,
    C_ELEVATOR,
    C_RUDDER,
    C_THROTTLE,
    N_CMD,
    N_STATE,
    X_AILERON,
    X_ELEVATOR,
    X_PD,
    X_PE,
    X_PN,
    X_Q,
    X_Q0,
    X_Q3,
    X_RUDDER,
    X_THROTTLE,
    X_U,
    X_W,
    rotation_matrices,
)
from aimc.uav.faults import ElevatorEffectiveness, GyroBias  # noqa: E402
from aimc.uav.gear import pitch_limits  # noqa: E402
from aimc.uav.wind import Wind  # noqa: E402

DEG = 0.01745  # the c172x's own gain, rad per degree (not π/180)
ELEVATOR_HI, ELEVATOR_LO = 23.0 * DEG, 28.0 * DEG  # rad per unit command, down and up
ELEVATOR_STOP, ELEVATOR_BIAS, ELEVATOR_HYSTERESIS = 0.34, 0.002, 0.05
RUDDER = 16.0 * DEG
#: effective aileron per unit command: half of left (15°) plus right (20°, the other side)
AILERON_SLOPE = 0.5 * (15.0 + 20.0) * DEG
#: at a full command each aileron reaches its range (15° up-going, 20° the other; the clips
#: 0.26 and 0.35 rad lie beyond them) less half its hysteresis of 0.005 rad, whose output lags
#: the input it follows
AILERON_STOP = 0.5 * (15.0 + 20.0) * DEG - 0.5 * 0.005
#: the c172x's contact points in its structural frame (in; x aft, y right, z up)
NOSE_IN, LEFT_IN, RIGHT_IN = (-6.8, 0.0, -20.0), (58.2, -50.25, -18.46), (58.2, 50.25, -18.46)
TAIL_IN = (188.0, 0.0, 8.0)
WGS84_A, WGS84_B = 6378137.0, 6356752.314245
#: WGS84's normal gravity at the equator (m/s², the earth's rotation included, as JSBSim's
#: default planet rotates) and its free-air decrease with height (m/s² per m)
G_EQUATOR, G_GRADIENT = 9.7803253359, 3.086e-6


@pytest.fixture(scope="module")
def c172x():
    """The c172x as a flight model, the same instance fly(aircraft="c172x") uses."""
    return open_model("c172x")


@pytest.fixture(scope="module")
def fresh_cg(c172x):
    """JSBSim's centre of gravity of the c172x as loaded (in, structural frame)."""
    fdm = c172x.new_fdm()
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 150.0
    with quiet():
        fdm.run_ic()
    return np.array([fdm["inertia/cg-x-in"], fdm["inertia/cg-y-in"], fdm["inertia/cg-z-in"]])


@pytest.fixture(scope="module")
def track(c172x):
    return c172x.default_track()


def state_at(model, track, *, height=None, wind=(0.0, 0.0, 0.0), east=0.0, heading=0.0):
    """A level start of ``model`` on ``track`` (aimc.autoland.landing.initial_state) moved to a
    centre-of-gravity height (m) and east position, and turned by ``heading`` (rad)."""
    X = initial_state(model, np.asarray(wind, dtype=float), track)
    if height is not None:
        X[X_PD] = -height
    X[X_PE] = east
    if heading:
        c, s = math.cos(heading / 2), math.sin(heading / 2)
        q0, q1, q2, q3 = X[X_Q0: X_Q3 + 1]
        X[X_Q0: X_Q3 + 1] = [c * q0 - s * q3, c * q1 - s * q2, c * q2 + s * q1, c * q3 + s * q0]
    return X


def hold(fleet, elevator, steps):
    """Step ``fleet`` ``steps`` times commanding the elevator (rad) and holding the aileron,
    rudder and throttle where they are; return JSBSim's own elevator deflection."""
    cmd = np.zeros(N_CMD)
    X0 = fleet.X[0]
    cmd[C_AILERON], cmd[C_RUDDER], cmd[C_THROTTLE] = X0[X_AILERON], X0[X_RUDDER], X0[X_THROTTLE]
    cmd[C_ELEVATOR] = elevator
    for _ in range(steps):
        fleet.step(cmd)
    return fleet._fdms[0]["fcs/elevator-pos-rad"]


@pytest.fixture(scope="module")
def high_fleet(c172x, track):
    """One c172x trimmed at 1,000 m, high enough for elevator swings."""
    fleet = c172x.fleet(sensors=False)
    fleet.reset(state_at(c172x, track, height=1000.0))
    return fleet


# -- 1. the command mapping -------------------------------------------------------------------

def test_surface_maps_have_the_xml_stops_bias_and_hysteresis(c172x):
    el, ail, rud = (c172x.surfaces[s] for s in ("elevator", "aileron", "rudder"))
    assert el.position == "fcs/elevator-pos-rad"
    assert (el.lo, el.hi) == pytest.approx((-ELEVATOR_STOP, ELEVATOR_STOP), abs=1e-9)
    assert el.bias == pytest.approx(ELEVATOR_BIAS, abs=1e-5)
    assert el.hysteresis == pytest.approx(ELEVATOR_HYSTERESIS, abs=1e-4)
    # the slopes (to 0.1 %: test_elevator_slopes_are_the_xml_gains)
    assert el.slope_hi == pytest.approx(ELEVATOR_HI, rel=0.02)
    assert el.slope_lo == pytest.approx(ELEVATOR_LO, rel=0.02)
    # the rudder: an aerosurface_scale straight to the deflection
    assert rud.position == "fcs/rudder-pos-rad"
    assert (rud.slope_lo, rud.slope_hi) == pytest.approx((RUDDER, RUDDER), rel=1e-9)
    assert (rud.lo, rud.hi) == pytest.approx((-RUDDER, RUDDER), rel=1e-9)
    assert rud.bias == 0.0 and rud.hysteresis == 0.0
    # the effective aileron, 0.5 (left − right)
    assert ail.position == "fcs/effective-aileron-pos"
    assert (ail.slope_lo, ail.slope_hi) == pytest.approx((AILERON_SLOPE, AILERON_SLOPE),
                                                         rel=1e-6)
    assert (ail.lo, ail.hi) == pytest.approx((-AILERON_STOP, AILERON_STOP), rel=1e-6)
    assert ail.hysteresis == pytest.approx(0.005, abs=1e-5)  # half of each side's twice
    # what the autopilot is told
    af = c172x.airframe
    assert af.elevator_limits == pytest.approx((-ELEVATOR_STOP, ELEVATOR_STOP), abs=1e-9)
    assert af.aileron_limit == pytest.approx(AILERON_STOP, rel=1e-6)
    assert af.rudder_limit == pytest.approx(RUDDER, rel=1e-9)
    assert af.steer_limit == pytest.approx(math.radians(10.0), rel=1e-12)
    assert c172x.steer_limit == af.steer_limit


@pytest.mark.parametrize("command", [1.0, -0.5])
def test_the_nose_wheel_takes_the_fleet_s_steering_command(c172x, command):
    """JSBSim's shared systems/Autopilot.xml writes fcs/steer-cmd-norm every frame (its
    roll channel's last switch, 0 with that autopilot off); in the copy the model loads it
    does not, so the wheel turns to the command times its 10° limit, on the ground at rest."""
    for aircraft_path, expected in ((c172x.aircraft_path, 10.0 * command), (None, 0.0)):
        fdm = load_fdm(c172x.root, c172x.model, aircraft_path=aircraft_path)
        fdm["ic/h-agl-ft"] = 0.0
        fdm["ic/vt-fps"] = 0.0
        fdm.run_ic()
        for _ in range(50):
            fdm["fcs/steer-cmd-norm"] = command
            fdm.run()
        assert fdm["fcs/steer-cmd-norm"] == (command if aircraft_path else 0.0)
        assert fdm["fcs/steer-pos-deg"] == pytest.approx(expected, abs=1e-9)


def test_the_command_owner_copy_removes_only_the_writing_outputs(c172x, tmp_path):
    shipped = Path(jsbsim.get_default_root_dir())
    copy = c172x.aircraft_path / "c172x"
    # the aircraft's own files come over unchanged
    for f in (shipped / "aircraft" / "c172x").iterdir():
        assert (copy / f.name).read_bytes() == f.read_bytes(), f.name
    # the shared Autopilot.xml lands in the copy's Systems/, one line shorter: that output
    original = (shipped / "systems" / "Autopilot.xml").read_text().splitlines()
    patched = (copy / "Systems" / "Autopilot.xml").read_text().splitlines()
    removed = [i for i, line in enumerate(original) if "<output>fcs/steer-cmd-norm" in line]
    assert len(removed) == 1
    assert patched == original[:removed[0]] + original[removed[0] + 1:]
    outputs = {(o.text or "").strip()
               for o in ET.parse(copy / "Systems" / "Autopilot.xml").getroot().iter("output")}
    assert not outputs & set(COMMANDS)
    # an aircraft none of whose systems writes a command is read where it is
    root = tmp_path / "export"
    export_jsbsim(load_params(), root)
    assert _command_owner_copy(root, "uav200", tmp_path / "copy") is None
    assert not (tmp_path / "copy").exists()


def test_the_command_owner_copy_by_hand(tmp_path):
    """A toy aircraft folder: its own Systems/steer.xml writes the wheel's command and the
    brake's (rewritten in the copy), a commented-out output and a non-command output stay, a
    shared system that writes a command lands in the copy's Systems/, a file that is not XML
    is left for JSBSim to refuse."""
    root = tmp_path / "root"
    own = root / "aircraft" / "toy"
    (own / "Systems").mkdir(parents=True)
    (root / "systems").mkdir()
    (own / "toy.xml").write_text(
        '<fdm_config name="toy">\n  <system file="steer"/>\n  <system file="shared"/>\n'
        '  <system file="broken"/>\n  <system file="missing"/>\n</fdm_config>\n')
    steer = ('<system name="steer">\n  <channel name="c">\n    <pure_gain name="g">\n'
             '      <output>fcs/steer-cmd-norm</output>\n'
             '      <output> fcs/left-brake-cmd-norm </output>\n'
             '      <!-- <output>fcs/rudder-cmd-norm</output> -->\n'
             '      <output>fcs/mine</output>\n    </pure_gain>\n  </channel>\n</system>\n')
    (own / "Systems" / "steer.xml").write_text(steer)
    (root / "systems" / "shared.xml").write_text(
        '<system name="shared">\n  <output>fcs/throttle-cmd-norm</output>\n</system>\n')
    (root / "systems" / "broken.xml").write_text("<system><output>fcs/steer-cmd-norm</output>")
    copy = _command_owner_copy(root, "toy", tmp_path / "copy")
    assert copy == tmp_path / "copy" / "aircraft"
    lines = steer.splitlines()
    assert (copy / "toy" / "Systems" / "steer.xml").read_text().splitlines() == (
        lines[:3] + lines[5:])
    assert (copy / "toy" / "Systems" / "shared.xml").read_text() == (
        '<system name="shared">\n</system>\n')
    assert (copy / "toy" / "toy.xml").read_bytes() == (own / "toy.xml").read_bytes()
    assert not (copy / "toy" / "Systems" / "broken.xml").exists()
    # JSBSim's own files are not touched
    assert (own / "Systems" / "steer.xml").read_text() == steer


def test_elevator_slopes_are_the_xml_gains(c172x):
    el = c172x.surfaces["elevator"]
    assert el.slope_hi == pytest.approx(ELEVATOR_HI, rel=1e-3)
    assert el.slope_lo == pytest.approx(ELEVATOR_LO, rel=1e-3)


def test_elevator_command_per_unit_in_jsbsim_is_the_xml_gain(c172x):
    # the ground truth the slopes are after, read from JSBSim's FCS with the trim status on
    # (the actuator then passes its input through: no lag, no hysteresis)
    fdm = c172x.new_fdm()
    c172x.trim(**c172x.nominal, fdm=fdm)
    fdm.suspend_integration()
    fdm.set_trim_status(True)
    reads = {}
    for x in (-0.5, -0.2, 0.2, 0.5):
        fdm["fcs/pitch-trim-cmd-norm"] = 0.0
        fdm["fcs/elevator-cmd-norm"] = x
        fdm.run()
        reads[x] = fdm["fcs/elevator-pos-rad"]
    fdm.set_trim_status(False)
    assert (reads[0.5] - reads[0.2]) / 0.3 == pytest.approx(ELEVATOR_HI, rel=1e-9)
    assert (reads[-0.2] - reads[-0.5]) / 0.3 == pytest.approx(ELEVATOR_LO, rel=1e-9)
    assert reads[0.2] == pytest.approx(0.2 * ELEVATOR_HI + ELEVATOR_BIAS, abs=1e-9)


def test_to_norm_saturates_at_the_stops_and_is_asymmetric(c172x):
    el, rud = c172x.surfaces["elevator"], c172x.surfaces["rudder"]
    top = (ELEVATOR_STOP - ELEVATOR_BIAS) / ELEVATOR_HI  # 0.842 of full travel down
    bottom = -(ELEVATOR_STOP + ELEVATOR_BIAS) / ELEVATOR_LO  # 0.700 of full travel up
    for beyond in (ELEVATOR_STOP, 0.35, 1.0, 1e6, math.inf):
        assert float(el.to_norm(beyond)) == float(el.to_norm(ELEVATOR_STOP))
        assert float(el.to_norm(-beyond)) == float(el.to_norm(-ELEVATOR_STOP))
    assert float(el.to_norm(ELEVATOR_STOP)) == pytest.approx(top, rel=0.01)
    assert float(el.to_norm(-ELEVATOR_STOP)) == pytest.approx(bottom, rel=0.02)
    assert float(el.to_norm(el.bias)) == 0.0
    # asymmetric: the same deflection takes a larger command down than up
    assert float(el.to_norm(0.1)) == pytest.approx((0.1 - ELEVATOR_BIAS) / ELEVATOR_HI, rel=0.01)
    assert float(el.to_norm(-0.1)) == pytest.approx((-0.1 - ELEVATOR_BIAS) / ELEVATOR_LO,
                                                    rel=0.02)
    assert el.to_norm(0.1) > -el.to_norm(-0.1) + 0.03  # 0.244 and 0.209
    assert el.slope_at(0.1) == el.slope_hi and el.slope_at(-0.1) == el.slope_lo
    # the rudder reaches ±1 exactly at its stops and stays there
    for d in (RUDDER, 0.5, 10.0, math.inf):
        assert float(rud.to_norm(d)) == pytest.approx(1.0, abs=1e-12)
        assert float(rud.to_norm(-d)) == pytest.approx(-1.0, abs=1e-12)
    norms = el.to_norm(np.linspace(-2.0, 2.0, 41).reshape(1, 41))
    assert norms.shape == (1, 41) and np.all(np.abs(norms) <= 1.0)
    assert np.all(np.diff(norms[0]) >= 0.0)


def test_to_norm_round_trip_in_jsbsim(c172x):
    fdm = c172x.new_fdm()
    c172x.set_condition(fdm, 45.0, 0.0, 1000.0)
    rud, el = c172x.surfaces["rudder"], c172x.surfaces["elevator"]
    # the rudder has no actuator: the deflection is the one asked, beyond a stop the stop
    for d, expected in ((-0.25, -0.25), (-0.05, -0.05), (0.1, 0.1), (RUDDER, RUDDER),
                        (0.6, RUDDER), (-0.6, -RUDDER)):
        fdm["fcs/rudder-cmd-norm"] = float(rud.to_norm(d))
        fdm.run()
        assert fdm["fcs/rudder-pos-rad"] == pytest.approx(expected, abs=1e-9), d

    def settle(deflection):
        fdm["fcs/elevator-cmd-norm"] = float(el.to_norm(deflection))
        for _ in range(40):  # 0.4 s, 24 of the actuator's time constants
            fdm.run()
        return fdm["fcs/elevator-pos-rad"]

    # the elevator from below lags the command by half the hysteresis, from above leads it;
    # their mean is the deflection asked (to the slope's 0.4 % on this side)
    for d in (0.05, 0.15):
        settle(d - 0.1)
        rising = settle(d)
        settle(d + 0.1)
        falling = settle(d)
        assert rising == pytest.approx(d - ELEVATOR_HYSTERESIS / 2, abs=1e-3)
        assert falling == pytest.approx(d + ELEVATOR_HYSTERESIS / 2, abs=1e-3)
        assert falling - rising == pytest.approx(ELEVATOR_HYSTERESIS, abs=1e-4)
        assert 0.5 * (rising + falling) == pytest.approx(d, abs=1e-3)


@pytest.mark.parametrize("d", [0.05, 0.1, 0.15])
def test_backlash_inverse_settles_on_the_commanded_deflection(high_fleet, d):
    # through JSBSimFleet.step the hysteresis is cancelled: the same deflection from below and
    # from above (they would differ by 0.05 rad without the inverse), and the one commanded
    from_below = (hold(high_fleet, d - 0.04, 30), hold(high_fleet, d, 30))[1]
    from_above = (hold(high_fleet, d + 0.04, 30), hold(high_fleet, d, 30))[1]
    assert abs(from_above - from_below) <= 1e-3
    assert from_below == pytest.approx(d, abs=1e-3)
    assert from_above == pytest.approx(d, abs=1e-3)
    # and on the up side the two directions agree just as well
    up_below = (hold(high_fleet, -d - 0.04, 30), hold(high_fleet, -d, 30))[1]
    up_above = (hold(high_fleet, -d + 0.04, 30), hold(high_fleet, -d, 30))[1]
    assert abs(up_above - up_below) <= 1e-3
    assert np.isfinite(high_fleet.X).all()


@pytest.mark.parametrize("d", [-0.15, -0.2])
def test_backlash_inverse_settles_on_up_elevator(high_fleet, d):
    from_below = (hold(high_fleet, d - 0.04, 30), hold(high_fleet, d, 30))[1]
    from_above = (hold(high_fleet, d + 0.04, 30), hold(high_fleet, d, 30))[1]
    assert from_below == pytest.approx(d, abs=1e-3)
    assert from_above == pytest.approx(d, abs=1e-3)


@pytest.mark.parametrize("stop", [ELEVATOR_STOP, -ELEVATOR_STOP])
def test_fleet_elevator_reaches_its_stops(high_fleet, stop):
    hold(high_fleet, 0.0, 30)
    assert hold(high_fleet, 1.2 * stop, 40) == pytest.approx(stop, abs=1e-3)
    assert hold(high_fleet, stop, 40) == pytest.approx(stop, abs=1e-3)


# -- 2. the airframe ----------------------------------------------------------------------------

def body(point_in, cg_in):
    """A structural-frame point (in; x aft, y right, z up) in body axes from the c.g. (m)."""
    x, y, z = point_in
    return np.array([cg_in[0] - x, y - cg_in[1], cg_in[2] - z]) * INCH


def test_contact_points_span_and_pitch_limits_from_the_xml(c172x, fresh_cg):
    af = c172x.airframe
    nose, left, right, tail = (body(p, fresh_cg) for p in (NOSE_IN, LEFT_IN, RIGHT_IN, TAIL_IN))
    expected = np.array([nose, left, right, tail])
    # the probes burn a little fuel before the points are taken: the c.g. moves < 0.1 mm
    np.testing.assert_allclose(af.points, expected, atol=1e-3)
    # spot values by hand: nose 52.3 in ahead of the c.g. and 55.4 in below it
    assert af.points[0, 0] == pytest.approx((fresh_cg[0] + 6.8) * 0.0254, abs=1e-3)
    assert af.points[3, 0] == pytest.approx(-(188.0 - fresh_cg[0]) * 0.0254, abs=1e-3)
    assert af.points[1, 1] < 0.0 < af.points[2, 1]  # left main on the left
    assert af.points[0, 2] > af.points[3, 2] > 0.0  # wheels below the tail, all below the c.g.
    assert af.span == pytest.approx(36.0 * 0.3048, rel=1e-12)
    main = 0.5 * (left + right)
    nose_first, tail_strike = pitch_limits(af)
    assert nose_first == pytest.approx(math.atan2(nose[2] - main[2], nose[0] - main[0]),
                                       abs=2e-4)
    assert tail_strike == pytest.approx(math.atan2(main[2] - tail[2], main[0] - tail[0]),
                                        abs=2e-4)
    assert math.degrees(nose_first) == pytest.approx(1.36, abs=0.02)
    assert math.degrees(tail_strike) == pytest.approx(11.52, abs=0.02)
    assert 15.0 < af.stall_speed < 30.0  # a light aircraft's 30-60 kt


# -- 3. trim and linearisation --------------------------------------------------------------

@pytest.mark.parametrize("condition", [(100.0 * 0.5144444, 0.0, 1524.0),
                                       (27.3, math.radians(-3.0), 50.0)],
                         ids=["nominal", "approach"])
def test_trim_residual_and_attitude(c172x, condition):
    v, gamma, h = condition
    fdm = c172x.new_fdm()
    point = c172x.trim(v, gamma, h, fdm=fdm)
    assert point.residual < 1e-3
    # wings level (the c172x's c.g. 0.1 m right trims with a small bank), no sideslip
    assert abs(fdm["attitude/phi-rad"]) < 0.01 and abs(fdm["aero/beta-rad"]) < 1e-3
    assert point.theta == pytest.approx(point.alpha + gamma, abs=1e-4)
    # what JSBSim itself holds at the trim
    assert fdm["velocities/vt-fps"] * FT == pytest.approx(v, abs=1e-3)
    assert fdm["flight-path/gamma-rad"] == pytest.approx(gamma, abs=1e-4)
    assert fdm["position/h-sl-ft"] * FT == pytest.approx(geometric_height(h), abs=1e-3)
    assert point.alpha == fdm["aero/alpha-rad"]
    assert point.elevator == pytest.approx(fdm["fcs/elevator-pos-rad"], abs=1e-12)
    assert point.throttle == pytest.approx(fdm["fcs/throttle-cmd-norm"], abs=1e-12)
    # accelerations read directly: the trim is steady
    assert abs(fdm["accelerations/udot-ft_sec2"] * FT) < 1e-3
    assert abs(fdm["accelerations/wdot-ft_sec2"] * FT) < 1e-3
    assert abs(fdm["accelerations/qdot-rad_sec2"]) < 1e-3


def test_linearize_against_finite_differences_and_invariants(c172x):
    point = c172x.trim(**c172x.nominal)
    lin = c172x.linearize(point)
    A, B = lin.A, lin.B
    V = point.airspeed
    # kinematics: ḣ = V sin(θ − α) wings level, θ̇ = q cos φ, φ̇ = p + ...
    assert A[9, 7] == pytest.approx(V, rel=1e-3)
    assert A[9, 1] == pytest.approx(-V, rel=1e-3)
    assert A[7, 4] == pytest.approx(math.cos(point.z[6]), abs=1e-3)
    assert A[6, 3] == pytest.approx(1.0, abs=1e-3)
    # gravity along the path: ∂V̇/∂θ = −g cos γ (m/s² per rad, not ft/s²), level here
    g = G_EQUATOR - G_GRADIENT * geometric_height(point.altitude)
    assert A[0, 7] == pytest.approx(-g, rel=1e-3)
    # entries against FGLinearization in JSBSim's own units, converted here by hand
    fdm = c172x.new_fdm()
    c172x.trim(**c172x.nominal, fdm=fdm)
    with quiet():
        lin_js = jsbsim.FGLinearization(fdm)
    A_js, B_js = np.asarray(lin_js.system_matrix), np.asarray(lin_js.input_matrix)
    x, u = list(lin_js.x_names), list(lin_js.u_names)
    assert A[0, 1] == pytest.approx(A_js[x.index("Vt"), x.index("Alpha")] * 0.3048, rel=1e-3)
    assert A[4, 0] == pytest.approx(A_js[x.index("Q"), x.index("Vt")] / 0.3048, rel=2e-3)
    assert A[4, 1] == pytest.approx(A_js[x.index("Q"), x.index("Alpha")], rel=1e-3)
    assert A[1, 4] == pytest.approx(A_js[x.index("Alpha"), x.index("Q")], rel=1e-3)
    assert B[0, 3] == pytest.approx(B_js[x.index("Vt"), u.index("ThtlCmd")] * 0.3048, rel=1e-3)
    assert B[3, 2] == pytest.approx(B_js[x.index("P"), u.index("DrCmd")] / RUDDER, rel=1e-3)
    # the elevator column: q̇ per radian of deflection, by our own finite difference in JSBSim
    # with the state frozen (integration suspended) and the actuator passing its input through
    fdm = c172x.new_fdm()
    c172x.trim(**c172x.nominal, fdm=fdm)
    c0 = fdm["fcs/elevator-cmd-norm"]
    fdm.suspend_integration()
    fdm.set_trim_status(True)
    reads = []
    for dx in (0.01, -0.01):
        fdm["fcs/elevator-cmd-norm"] = c0 + dx
        for _ in range(3):  # q̇ settles on the second pass
            fdm.run()
        reads.append((fdm["accelerations/qdot-rad_sec2"], fdm["fcs/elevator-pos-rad"]))
    fdm.set_trim_status(False)
    (qd1, d1), (qd2, d2) = reads
    assert d1 - d2 == pytest.approx(0.02 * ELEVATOR_HI, rel=1e-9)  # the down side
    # within 1 %: the measured slope_hi is 0.4 % low (test_elevator_slopes_are_the_xml_gains)
    assert B[4, 0] == pytest.approx((qd1 - qd2) / (d1 - d2), rel=0.01)
    assert B[4, 0] < -5.0  # trailing edge down pitches the nose down


# -- 4. the fleet ----------------------------------------------------------------------------------

def test_planet_radii_by_hand(tmp_path, c172x):
    r_north, r_east = planet_radii(c172x.xml_path)  # no <planet>: WGS84
    assert r_east == WGS84_A
    assert r_north == pytest.approx(WGS84_B ** 2 / WGS84_A, rel=1e-12)
    assert r_north == pytest.approx(6335439.327, abs=1e-2)
    path = export_jsbsim(load_params(), tmp_path / "export")
    planet = ET.parse(path).getroot().find("planet")
    radius_ft = float(planet.find("semimajor_axis").text)
    assert planet_radii(path) == pytest.approx((radius_ft * 0.3048, radius_ft * 0.3048),
                                               rel=1e-12)
    ellipsoid = tmp_path / "oblate.xml"
    ellipsoid.write_text("<fdm_config><planet><semimajor_axis unit='M'>2000000"
                         "</semimajor_axis><semiminor_axis unit='FT'>6000000</semiminor_axis>"
                         "</planet></fdm_config>")
    b = 6000000 * 0.3048
    assert planet_radii(ellipsoid) == pytest.approx((b * b / 2e6, 2e6), rel=1e-12)


def test_reset_places_and_trims_as_asked(c172x, track):
    X = np.array([state_at(c172x, track, east=0.0),
                  state_at(c172x, track, east=12.5, height=120.0)])
    fleet = c172x.fleet(batch=2, sensors=False)
    fleet.reset(X)
    np.testing.assert_allclose(fleet.X[:, [X_PN, X_PE, X_PD]], X[:, [X_PN, X_PE, X_PD]],
                               atol=0.01)
    np.testing.assert_allclose(fleet.height, [-X[0, X_PD], 120.0], atol=0.01)
    for k, fdm in enumerate(fleet._fdms):
        assert fdm["position/h-agl-ft"] * FT == pytest.approx(fleet.height[k], abs=1e-6)
        assert fdm["velocities/v-north-fps"] * FT == pytest.approx(
            fleet.velocity_ned[k, 0], abs=1e-6)
        assert fdm["velocities/vt-fps"] * FT == pytest.approx(fleet.airspeed[k], abs=1e-6)
    # the track's ground speed north, level, in still air
    np.testing.assert_allclose(fleet.velocity_ned[:, 0], track.ground_speed, atol=0.03)
    np.testing.assert_allclose(fleet.velocity_ned[:, 1:], 0.0, atol=0.03)
    np.testing.assert_allclose(fleet.airspeed, track.ground_speed, atol=0.03)
    np.testing.assert_allclose(np.linalg.norm(fleet.X[:, X_Q0: X_Q3 + 1], axis=1), 1.0,
                               atol=1e-12)
    assert not fleet.weight_on_wheels.any()


def test_reset_in_wind_flies_the_asked_ground_velocity(c172x, track):
    wind = (-4.0, 3.0, 0.0)  # a headwind and a crosswind from the left
    fleet = c172x.fleet(wind=Wind(wind), sensors=False)
    fleet.reset(state_at(c172x, track, wind=wind))
    # the ground speed north is the air's 27.3 + 4 m/s plus the −4 m/s wind
    assert fleet.velocity_ned[0, 0] == pytest.approx(track.ground_speed, abs=0.03)
    assert fleet.velocity_ned[0, 1] == pytest.approx(0.0, abs=0.03)
    cmd = np.zeros(N_CMD)
    cmd[C_ELEVATOR], cmd[C_THROTTLE] = fleet.X[0, X_ELEVATOR], fleet.X[0, X_THROTTLE]
    for _ in range(50):
        fleet.step(cmd)
    assert fleet.airspeed[0] == pytest.approx(math.hypot(track.ground_speed + 4.0, 3.0),
                                              abs=0.2)


def test_north_and_east_advance_with_jsbsim_velocity(c172x, track):
    # the latitude and longitude scales (b²/a and a) are right if the distance flown is the
    # integral of JSBSim's own ground velocity; b²/a vs a differ by 0.67 %, 0.36 m here
    X = np.array([state_at(c172x, track, height=300.0),
                  state_at(c172x, track, height=300.0, heading=math.pi / 2)])
    fleet = c172x.fleet(batch=2, sensors=False)
    fleet.reset(X)
    start = fleet.X[:, [X_PN, X_PE]].copy()
    v = [np.array([[f["velocities/v-north-fps"], f["velocities/v-east-fps"]]
                   for f in fleet._fdms]) * FT]
    cmd = np.zeros((2, N_CMD))
    cmd[:, C_ELEVATOR], cmd[:, C_THROTTLE] = fleet.X[:, X_ELEVATOR], fleet.X[:, X_THROTTLE]
    cmd[:, C_AILERON], cmd[:, C_RUDDER] = fleet.X[:, X_AILERON], fleet.X[:, X_RUDDER]
    for _ in range(200):
        fleet.step(cmd)
        v.append(np.array([[f["velocities/v-north-fps"], f["velocities/v-east-fps"]]
                           for f in fleet._fdms]) * FT)
    v = np.array(v)
    flown = 0.5 * fleet.dt * (v[1:] + v[:-1]).sum(axis=0)  # trapezoids, (2, 2)
    moved = fleet.X[:, [X_PN, X_PE]] - start
    assert moved[0, 0] > 50.0 and moved[1, 1] > 50.0
    np.testing.assert_allclose(moved, flown, atol=0.05)


def test_wheel_height_and_weight_on_wheels_are_jsbsim_gear(c172x, track):
    # trimmed on a 3° glide with the wheels 3 m up (JSBSim trims no lower), held onto the runway
    z_main = c172x.airframe.points[1, 2]
    X = state_at(c172x, track, height=3.0 + z_main)
    v = track.ground_speed
    X[X_U: X_W + 1] = rotation_matrices(X[X_Q0: X_Q3 + 1]).T @ np.array(
        [v, 0.0, v * math.tan(math.radians(3.0))])
    fleet = c172x.fleet(sensors=False)
    fleet.reset(X)
    assert fleet.velocity_ned[0, 2] == pytest.approx(v * math.tan(math.radians(3.0)), abs=0.03)
    fdm = fleet._fdms[0]
    cmd = np.zeros(N_CMD)
    cmd[C_ELEVATOR], cmd[C_THROTTLE] = fleet.X[0, X_ELEVATOR], fleet.X[0, X_THROTTLE]
    seen_air = seen_ground = False
    for _ in range(400):
        wow = any(fdm[f"gear/unit[{i}]/WOW"] > 0 for i in range(3))
        if wow:  # JSBSim's height of a wheel on the runway is 0, its strut compressed
            lowest = -max(fdm[f"gear/unit[{i}]/compression-ft"] for i in range(3)) * FT
        else:
            lowest = min(fdm[f"gear/unit[{i}]/AGL-ft"] for i in range(3)) * FT
        assert fleet.wheel_height[0] == pytest.approx(lowest, abs=0.01)
        assert bool(fleet.weight_on_wheels[0]) == wow
        seen_air |= not wow
        seen_ground |= wow
        if seen_ground and fleet.wheel_height[0] < -0.01:
            break
        fleet.step(cmd)
    assert seen_air and seen_ground
    # the tail skid, placed by hand from the state and the XML: above the runway
    assert fleet.tail_height[0] > 0.3


def test_gusts_zero_in_calm_air_and_seeded_in_turbulence(c172x, track):
    X = state_at(c172x, track, wind=(-3.0, 2.0, 0.0))
    calm = c172x.fleet(wind=Wind((-3.0, 2.0, 0.0)), sensors=False)
    calm.reset(X)

    def gusts(fleet, steps=150):
        out = []
        cmd = np.zeros((fleet.batch, N_CMD))
        cmd[:, C_ELEVATOR], cmd[:, C_THROTTLE] = fleet.X[:, X_ELEVATOR], fleet.X[:, X_THROTTLE]
        for _ in range(steps):
            fleet.step(cmd)
            out.append(fleet.wind.gust.copy())
        return np.array(out)  # (steps, N, 3)

    assert np.max(np.abs(gusts(calm))) < 1e-9
    pair = c172x.fleet(batch=2, wind=Wind((-3.0, 2.0, 0.0), "light", seed=7), sensors=False)
    pair.reset(X)
    g2 = gusts(pair)
    alone = c172x.fleet(wind=Wind((-3.0, 2.0, 0.0), "light", seed=7), sensors=False)
    alone.reset(X)
    g1 = gusts(alone)
    assert np.sqrt(np.mean(g2[:, 0] ** 2)) > 0.05  # light turbulence moves the air
    np.testing.assert_array_equal(g1[:, 0], g2[:, 0])  # seed 7 alone or in a batch
    assert np.max(np.abs(g2[:, 0] - g2[:, 1])) > 0.05  # seeds 7 and 8 differ


def test_measure_has_our_engine_keys(c172x, track):
    params = load_params()
    ours = Aircraft(params)
    ours.reset(initial_state(params, np.zeros(3), StandardTrack()))
    fleet = c172x.fleet()
    fleet.reset(state_at(c172x, track))
    m = fleet.measure()
    assert set(m) == set(ours.measure())
    assert all(np.shape(v) == (1,) and np.all(np.isfinite(v)) for k, v in m.items()
               if k != "agl")


# -- 5. bad input ------------------------------------------------------------------------------

def test_step_and_reset_refuse_bad_input(high_fleet):
    for bad in (np.zeros(N_CMD - 1), np.zeros((2, N_CMD)), np.zeros((1, N_CMD + 1))):
        with pytest.raises(ValueError, match="commands"):
            high_fleet.step(bad)
    for value in (math.nan, math.inf, -math.inf):
        cmd = np.zeros(N_CMD)
        cmd[C_THROTTLE] = value
        with pytest.raises(ValueError, match=r"commands must be finite.*column 3"):
            high_fleet.step(cmd)
    with pytest.raises(ValueError, match="state"):
        high_fleet.reset(np.zeros(N_STATE - 1))
    with pytest.raises(ValueError, match="state"):
        high_fleet.reset(np.zeros((3, N_STATE)))
    with pytest.raises(ValueError, match="state"):
        high_fleet.reset(np.full(N_STATE, math.nan))


def test_airframe_faults_refused_sensor_faults_flown(c172x, track):
    with pytest.raises(ValueError, match=r"faults: .*elevator=0\.5"):
        c172x.fleet(faults=[ElevatorEffectiveness(0.5, at_time=1.0)])
    fleet = c172x.fleet(sensors=False, faults=[GyroBias(0.01, at_time=0.05)])
    fleet.reset(state_at(c172x, track))
    assert fleet.measure()["q"][0] == pytest.approx(fleet.X[0, X_Q], abs=1e-12)
    cmd = np.zeros(N_CMD)
    cmd[C_ELEVATOR], cmd[C_THROTTLE] = fleet.X[0, X_ELEVATOR], fleet.X[0, X_THROTTLE]
    for _ in range(10):
        fleet.step(cmd)
    assert fleet.measure()["q"][0] - fleet.X[0, X_Q] == pytest.approx(0.01, abs=1e-12)


def test_locate_refuses_what_is_no_aircraft(tmp_path):
    with pytest.raises(ValueError, match=r"'no_such_plane' is neither .* shipped with JSBSim"):
        locate("no_such_plane")
    with pytest.raises(ValueError, match=r"exactly one aircraft/NAME/NAME\.xml.*found none"):
        locate(tmp_path)
    with pytest.raises(TypeError, match="aircraft must be a JSBSim model name or a directory; "
                                        "got int"):
        locate(42)
    root, name = locate("c172x")
    assert name == "c172x" and (root / "aircraft" / "c172x" / "c172x.xml").is_file()


def test_fly_refuses_an_unknown_engine_and_a_jsbsim_aircraft_on_ours():
    with pytest.raises(ValueError, match="engine"):
        fly("aimc", engine="bogus", record=False)
    with pytest.raises(ValueError, match=r"aircraft names a JSBSim model and needs "
                                         r"engine='jsbsim'"):
        fly("aimc", engine="aimc", aircraft="c172x", record=False)


# -- 6. landings ---------------------------------------------------------------------------------

def test_c172x_calm_landing_with_aimc(c172x):
    r = fly("aimc", engine="jsbsim", aircraft="c172x", record=False)
    m = r.metrics[0]
    nose_first, tail_strike = pitch_limits(c172x.airframe)
    assert m["touched_down"] and m["on_runway"]
    assert abs(m["y"]) <= 2.0
    assert 0.0 < m["sink_rate"] <= 1.0
    assert math.degrees(nose_first) < m["pitch_deg"] < math.degrees(tail_strike)
    assert not m["bounced"]
    assert m["stopped"] and m["stopped_on_runway"]
    assert not m["wing_strike"] and not m["tipped_over"]


def test_exported_uav_flies_as_on_our_engine():
    # the paper's track without the flare, in still air, to just after touchdown (79.4 s);
    # measured: 0.21 m and 0.005 m/s apart
    theirs = fly("aimc", engine="jsbsim", flare=False, record=False, t_max=85.0).metrics[0]
    ours = fly("aimc", flare=False, record=False, t_max=85.0).metrics[0]
    assert theirs["touched_down"] and ours["touched_down"]
    assert abs(theirs["x"] - ours["x"]) <= 3.0
    assert abs(theirs["sink_rate"] - ours["sink_rate"]) <= 0.1
