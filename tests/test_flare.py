"""The flare: its formulas by hand, the sink-rate loop on an independent frequency response, the
glide path's placement against the nonlinear flight, still-air and turbulent landings, the
runway, the touchdown's drift and crab, and the CLI's fields."""

import json
import math

import control
import numpy as np
import pytest

from aimc.autoland import Autopilot, design_autopilot, fly, touchdown_metrics
from aimc.autoland.flare import Flare, height_sink
from aimc.autoland.runway import Runway
from aimc.campaigns.statistics import wilson_interval
from aimc.cli import main
from aimc.experiments import flare_study
from aimc.uav import load_params, pitch_limits, tip_over_angle
from aimc.uav.dynamics import X_PD, X_PN, X_Q0, X_Q3, X_U, X_W, euler_to_quaternion
from aimc.uav.faults import AltimeterDropout

WINDS = {"calm": (0.0, 0.0, 0.0), "windward": (6.0, 10.0, 0.0), "headwind": (-6.0, -10.0, 0.0)}


@pytest.fixture(scope="module")
def design():
    return design_autopilot()


@pytest.fixture(scope="module")
def still_air(design):
    """Every controller's flare in still air, ten seeds of sensor noise (0–9)."""
    return {c: fly(c, design=design, seed=0, batch=10, record=False).metrics
            for c in ("imc", "aimc", "pid")}


# -- the formulas --------------------------------------------------------------------------


def test_flare_height_by_hand():
    f = Flare(min_height=1.0, max_height=3.0, time_constant=1.5)
    # h_f = min(3, max(1, 1.5 s)): 1 m below 2/3 m/s, 1.5 s up to 2 m/s, 3 m above
    sinks = np.array([-1.0, 0.0, 0.5, 1.0, 1.8, 2.5, 10.0])
    np.testing.assert_allclose(f.height(sinks), [1.0, 1.0, 1.0, 1.5, 2.7, 3.0, 3.0])


def test_sink_command_by_hand():
    f = Flare(time_constant=2.0, sink_target=0.25)
    assert f.sink_command(0.0, 0.9) == pytest.approx(0.9)
    assert f.sink_command(2.0, 0.9) == pytest.approx(0.25 + 0.65 / math.e)
    assert f.sink_command(200.0, 0.9) == pytest.approx(0.25)
    assert f.sink_command(1.0, 0.1) == pytest.approx(0.25 - 0.15 * math.exp(-0.5))  # rising


def test_duration_reaches_the_runway():
    # with s₀ = s_td the command is constant: T = h_f / s₀ exactly
    f = Flare(min_height=1.0, sink_target=0.5, time_constant=1.5)
    assert f.duration(0.5) == pytest.approx(1.0 / 0.5)
    # otherwise the command integrated numerically over [0, T] is the flare height
    for s0 in (0.2, 0.5, 1.3, 4.0):
        f = Flare()
        T = f.duration(s0)
        t = np.linspace(0.0, T, 200001)
        assert np.trapezoid(f.sink_command(t, s0), t) == pytest.approx(float(f.height(s0)),
                                                                       rel=1e-9)


def test_height_law_command_by_hand():
    # s_td + (s₀ − s_td) h/h_f, clipped to h in [0, h_f]; a start below s_td holds s_td
    assert height_sink(0.5, 1.0, 0.9, 0.25) == pytest.approx(0.25 + 0.65 * 0.5)
    assert height_sink(1.7, 1.0, 0.9, 0.25) == pytest.approx(0.9)
    assert height_sink(-0.1, 1.0, 0.9, 0.25) == pytest.approx(0.25)
    assert height_sink(0.5, 1.0, 0.1, 0.25) == pytest.approx(0.25)
    # flown exactly it is the exponential ḣ = −s_td − (s₀ − s_td) h/h_f: from h_f = 1 m at
    # s₀ = 0.5 m/s with s_td = 0.25 it reaches the runway after 4 ln 2 s at s_td
    t, h = 0.0, 1.0
    while h > 0.0:
        h -= 1e-5 * height_sink(h, 1.0, 0.5, 0.25)
        t += 1e-5
    assert t == pytest.approx(4.0 * math.log(2.0), rel=1e-4)


@pytest.mark.parametrize("key, value", [
    ("min_height", 0.0), ("min_height", -1.0), ("max_height", 0.5), ("time_constant", 0.0),
    ("sink_target", 0.0), ("throttle_time", -1.0), ("min_airspeed", 0.9),
    ("sink_crossover", 0.0), ("sink_filter", -0.1), ("derotation_time", 0.0),
    ("time_constant", math.nan), ("sink_target", "fast"), ("law", "space"), ("law", 1),
    ("altimeter_blend", -1.0), ("altimeter_blend", 51.0), ("attitude_blend", math.inf),
    ("sink_schedule", 1), ("pitch_prefilter", "yes")])
def test_bad_flare_settings_name_the_setting(key, value):
    with pytest.raises((ValueError, TypeError), match=key):
        Flare(**{key: value})


def test_design_refuses_a_flare_that_is_not_a_flare():
    with pytest.raises(TypeError, match="flare must be a Flare"):
        design_autopilot(flare={"min_height": 1.0})


# -- the loop and the placement --------------------------------------------------------------


def test_sink_loop_margins_on_the_linear_model(design):
    """The PI meets its crossover on the design model, with margins, as python-control sees
    them."""
    g = design.sink
    C = control.tf([g.kp * g.ti, g.kp], [g.ti, 0.0])
    L = C * design.loop_models["climb"]
    gm, pm, _, _, wgc, _ = control.stability_margins(L)
    assert abs(L(1j * design.flare.sink_crossover)) == pytest.approx(1.0, rel=1e-9)
    assert wgc == pytest.approx(design.flare.sink_crossover, rel=1e-3)
    assert gm > 2.0 and pm > 45.0
    # the feed-forward is the inverse of the model's gain at the command's frequency
    assert design.sink_feed_forward * abs(
        design.loop_models["climb"](1j / design.flare.time_constant)) == pytest.approx(1.0)


def test_pitch_prefilter_cancels_the_pitch_loops_resonance(design):
    """The notch's zeros are the closed pitch loop's least-damped pole pair near its resonant
    peak (the poles from numpy's eigenvalues of the loop's state-space form, the peak from
    a frequency sweep), its poles the same frequency at ζ = 1/√2, its DC gain 1; python-control's
    step response of the pitch loop overshoots by 46 % without it and by under 5 % with it."""
    T = control.feedback(design.pitch.to_tf() * design.loop_models["pitch"], 1)
    F = design.flare_prefilter
    poles = np.linalg.eigvals(control.ss(T).A)
    w = np.logspace(-1, 2, 3000)
    peak = w[np.argmax(np.abs(T(1j * w)))]
    pair = poles[np.argmin(np.abs(poles - 1j * peak))]
    zeros = np.roots(np.ravel(F.num[0][0]))
    assert np.sort_complex(zeros) == pytest.approx(np.sort_complex([pair, pair.conjugate()]),
                                                   rel=1e-6)
    wn = abs(pair)
    assert np.ravel(F.den[0][0]) == pytest.approx([1.0, math.sqrt(2.0) * wn, wn**2], rel=1e-9)
    assert abs(F(0.0)) == pytest.approx(1.0)
    assert wn == pytest.approx(3.15, abs=0.05) and -pair.real / wn == pytest.approx(0.30, abs=0.02)
    t = np.linspace(0.0, 10.0, 4001)
    for system, low, high in ((T, 40.0, 50.0), (T * F, 0.0, 5.0)):
        y = control.step_response(system, t).outputs
        overshoot = 100.0 * (np.max(y) - y[-1]) / y[-1]
        assert low <= overshoot <= high


def test_pitch_prefilter_of_a_damped_loop_is_none():
    """Nothing to cancel: a loop damped at ζ ≥ 1/√2, or without a complex pair; nor below the
    frequency it is to stay above."""
    from aimc.autoland.loop_design import pitch_prefilter

    assert pitch_prefilter(control.tf([9.0], [1.0, 4.5, 9.0])) is None  # ζ = 0.75
    assert pitch_prefilter(control.tf([2.0], [1.0, 3.0, 2.0])) is None  # real poles
    F = pitch_prefilter(control.tf([9.0], [1.0, 1.2, 9.0]))  # ζ = 0.2 at 3 rad/s
    assert np.ravel(F.num[0][0]) == pytest.approx([1.0, 1.2, 9.0])
    assert np.ravel(F.den[0][0]) == pytest.approx([1.0, 3.0 * math.sqrt(2.0), 9.0])
    # a resonance below twice the crossover is left alone
    assert pitch_prefilter(control.tf([9.0], [1.0, 1.2, 9.0]), above=3.01) is None
    assert pitch_prefilter(control.tf([9.0], [1.0, 1.2, 9.0]), above=2.99) is not None


def test_design_report_carries_the_notch(design):
    """``AutopilotDesign.as_dict`` (JSON-serialisable) holds the notch's coefficients, None
    without one."""
    d = json.loads(json.dumps(design.as_dict()))
    F = design.flare_prefilter
    assert d["flare_prefilter"]["num"] == pytest.approx(np.ravel(F.num[0][0]), rel=1e-15)
    assert d["flare_prefilter"]["den"] == pytest.approx(np.ravel(F.den[0][0]), rel=1e-15)
    plain = design_autopilot(flare=Flare(pitch_prefilter=False))
    assert json.loads(json.dumps(plain.as_dict()))["flare_prefilter"] is None


def test_prefilter_coefficients_are_scipys_bilinear_discretisation(design):
    from scipy.signal import cont2discrete

    from aimc.autoland.autopilot import _biquad

    F = design.flare_prefilter
    num, den, _ = cont2discrete((np.ravel(F.num[0][0]), np.ravel(F.den[0][0])), design.dt,
                                method="bilinear")
    num = np.ravel(num) / den[0]
    assert _biquad(F, design.dt) == pytest.approx([*num, den[1] / den[0], den[2] / den[0]],
                                                  rel=1e-9)


def test_the_notch_lets_the_sink_loop_keep_its_gain_margin_at_1_rad_s(design):
    """At the default crossover of 1 rad/s the sink-rate loop's gain margin (python-control)
    is 6.4 on the model with the notch and 2.4 without it, where the pitch loop's resonance
    sets the phase crossover."""
    plain = design_autopilot(flare=Flare(pitch_prefilter=False))
    assert plain.flare_prefilter is None
    margins = []
    for d in (design, plain):
        g = d.sink
        L = control.tf([g.kp * g.ti, g.kp], [g.ti, 0.0]) * d.loop_models["climb"]
        margins.append(control.stability_margins(L)[0])
    assert margins[0] == pytest.approx(6.4, abs=0.2)
    assert margins[1] == pytest.approx(2.4, abs=0.2)


@pytest.mark.filterwarnings("ignore:overflow encountered in multiply:RuntimeWarning")
def test_height_loop_keeps_its_margins_with_the_filtered_rate_term(design):
    """With the flare the height loop's rate term acts on the blended sink through the
    design's derivative filter τf = td/10 (0.071 s): on the design's loop model
    (python-control) the gain margin falls from 6.0 to 4.1 and the phase margin stays at 34°
    (with the 0.1 s of ``sink_filter``, tried first, 3.6)."""
    g, P = design.height, design.loop_models["height"]
    pi = control.tf([g.kp * g.ti, g.kp], [g.ti, 0.0])

    def margins(tau):
        gm, pm, *_ = control.stability_margins((pi + control.tf([g.kp * g.td, 0.0],
                                                                [tau, 1.0])) * P)
        return gm, pm

    gm0, pm0 = margins(design.dt)
    gm, pm = margins(design.height.tau_f)
    assert gm > 3.5 and abs(pm - pm0) < 3.0 and pm > 30.0
    assert gm < gm0  # the lag costs gain margin, not phase


@pytest.mark.parametrize("law, notch", [("time", True), ("height", True), ("time", False)])
def test_flare_on_the_linear_model_matches_the_nonlinear_flight(design, law, notch):
    """The placement's linear flare (for the height law its command closed on the linear
    model's height; with the notch on the pitch command as the continuous filter, which the
    autopilot flies discretised) against the 6-DOF model flying it in still air without
    sensor noise: the time from the flare's start to touchdown and the sink then. Without the
    notch at its earlier crossover of 0.5 rad/s (at 1 rad/s the flight's sink, ringing through
    the pitch loop, lands 0.035 m/s above the linear model's)."""
    if law != "time" or not notch:
        design = design_autopilot(flare=Flare(law=law, pitch_prefilter=notch,
                                              sink_crossover=1.0 if notch else 0.5))
    res = fly("aimc", design=design, seed=0, sensor_noise=False)
    s, m = res.series, res.metrics[0]
    start = int(np.argmax(s["flaring"][:, 0]))
    touch = int(np.argmax(s["wow"][:, 0]))
    predicted = design.flare_touchdown
    assert (touch - start) * design.dt == pytest.approx(predicted.duration, rel=0.1)
    assert m["sink_rate"] == pytest.approx(predicted.sink_rate, abs=0.03)
    # both below the command flown exactly (the loop lags it): the time law's duration, the
    # height law's 4 ln 2 s from h_f = 1 m at 0.5 m/s, reaching s_td
    exact = design.flare.duration(0.5) if law == "time" else 4.0 * math.log(2.0)
    assert predicted.duration < exact
    assert predicted.sink_rate > design.flare.sink_target
    assert abs(m["x"]) <= 5.0


def test_airspeed_schedule_gathers_the_touchdowns_of_the_three_winds():
    """Without sensor noise, Table 3's three winds: the touchdown points spread over 6.1 m
    without the schedule (the tailwind's 40 m/s airspeed gets less climb per pitch, the
    headwind's 52 m/s more) and over 0.6 m with it."""
    spread = {}
    for schedule in (False, True):
        d = design_autopilot(flare=Flare(sink_schedule=schedule))
        x = [fly("aimc", w, design=d, seed=0, record=False, sensor_noise=False).metrics[0]["x"]
             for w in WINDS.values()]
        spread[schedule] = max(x) - min(x)
    assert spread[True] < 0.25 * spread[False] and spread[True] < 1.5


def test_an_altimeter_drop_out_in_the_flare_is_flown_through():
    """The altimeter holds its reading for 1 s from 2 m: the height estimate runs on the
    vertical velocity meanwhile, and the landing is the one without the fault (with the raw
    altimeter it was 50 m short)."""
    design = design_autopilot()
    clean = fly("aimc", design=design, seed=0, record=False, sensor_noise=False).metrics[0]
    held = fly("aimc", design=design, seed=0, record=False, sensor_noise=False,
               faults=[AltimeterDropout(1.0, at_height=2.0)]).metrics[0]
    assert held["x"] == pytest.approx(clean["x"], abs=1.0)
    assert held["sink_rate"] == pytest.approx(clean["sink_rate"], abs=0.02)


def test_pitch_band_from_the_gear(design):
    """Nose-wheel-first to tail-strike less 2°, by hand for the shipped gear: mains at
    (−0.25, 0.55), nose at (1.2, 0.55), the default tail at (−2.4, 0.11)."""
    ap = Autopilot(design, "aimc", flare=True)
    low, high = ap.flare_pitch
    assert low == pytest.approx(0.0, abs=1e-12)
    assert high == pytest.approx(math.atan2(0.55 - 0.11, 2.4 - 0.25) - math.radians(2.0))
    assert flare_study.pitch_band() == pytest.approx(
        (0.0, math.degrees(math.atan(0.44 / 2.15)) - 2.0))
    assert pitch_limits()[1] == pytest.approx(math.atan(0.44 / 2.15))


@pytest.mark.parametrize("theta_deg, phi", [(-5.0, 0.0), (0.0, 0.0), (3.0, 0.0), (8.0, 0.2),
                                             (3.0, -0.4)])
def test_the_autopilots_wheel_height_is_the_rotated_contact_point(theta_deg, phi):
    """The main wheels' height the autopilot flies, from the c.g.'s height and the attitude,
    against the body point (x, 0, z) rotated into NED by the flight model's rotation matrix:
    nose up lowers the wheels behind the c.g."""
    from aimc.autoland.autopilot import wheel_height
    from aimc.uav.dynamics import dcm

    x, _, z = (float(v) for v in load_params()["gear"]["left_main"])
    theta = math.radians(theta_deg)
    R = np.array(dcm(*euler_to_quaternion(phi, theta, 0.3))).reshape(3, 3)
    down = (R @ np.array([x, 0.0, z]))[2]
    assert wheel_height(10.0, theta, phi, x, z) == pytest.approx(10.0 - down, abs=1e-12)
    if theta_deg > 0:
        assert wheel_height(10.0, theta, phi, x, z) < wheel_height(10.0, 0.0, phi, x, z)


def test_tip_over_angle_by_hand():
    d = 1.2 * 0.8 / math.hypot(1.45, 0.8)  # the c.g.'s distance to the nose–main line
    assert tip_over_angle() == pytest.approx(math.atan2(d, 0.55))


# -- landings ---------------------------------------------------------------------------------


@pytest.mark.parametrize("controller", ["imc", "aimc", "pid"])
def test_still_air_flare_lands_near_the_targets(still_air, controller):
    """Calm air, ten seeds. The sink, y, pitch and bounce targets hold in every landing; the
    touchdown point is within 5 m of the aim point in the median, but not in every landing
    (up to 7.4 m long): with the sensors' noise the touchdown point scatters by σ ≈ 3 m
    (docs/flare.md)."""
    ms = still_air[controller]
    low, high = flare_study.pitch_band()
    x = np.array([m["x"] for m in ms])
    assert all(m["touched_down"] and m["on_runway"] and not m["bounced"] for m in ms)
    assert np.median(np.abs(x)) <= 5.0 and np.max(np.abs(x)) <= 10.0
    for m in ms:
        assert abs(m["y"]) <= 1.0 and m["sink_rate"] <= 0.4
        assert low <= m["pitch_deg"] <= high
        assert m["flare_height"] == pytest.approx(1.0, abs=0.1)  # h_min at 0.5 m/s
        assert m["stopped_on_runway"] and not m["wing_strike"] and not m["tipped_over"]


def test_flare_lowers_the_still_air_touchdown_sink(design, still_air):
    for c in ("imc", "aimc", "pid"):
        paper = fly(c, design=design, seed=0, batch=10, record=False, flare=False).metrics
        flared = [m["sink_rate"] for m in still_air[c]]
        assert np.mean(flared) < np.mean([m["sink_rate"] for m in paper]) - 0.05
        assert all(math.isnan(m["flare_height"]) for m in paper)


def test_no_flare_flies_the_paper_track_as_before(design, on_paper_track):
    """``flare=False`` at seed 0: the touchdown numbers of Table 2's track, pinned
    (``conftest.PAPER_TRACK``) so that a change of the flare cannot move the paper's track."""
    for wind in ("calm", "windward", "headwind"):
        on_paper_track(fly("aimc", WINDS[wind], design=design, seed=0, record=False,
                           flare=False).metrics[0], wind)


def test_short_monte_carlo_in_light_turbulence_meets_loosened_targets(design):
    """50 AIMC landings with the flare in light turbulence in the windward case, against
    loosened versions of the targets (docs/flare.md has the 1,000-landing tables and the
    targets themselves)."""
    res = fly("aimc", WINDS["windward"], "light", seed=1, batch=50, design=design,
              record=False)
    row = flare_study.summarise(res.metrics, flare_study.pitch_band())
    assert row["touched down"] == 50 and row["on runway %"] == 100.0
    assert row["bounced %"] <= 6.0
    assert row["mean sink (m/s)"] <= 0.8 and row["p99 sink (m/s)"] <= 1.6
    assert row["max abs y (m)"] <= 2.0 and row["pitch in band %"] >= 96.0
    assert row["tipped over %"] == 0.0


# -- the runway, drift and crab -----------------------------------------------------------------


def test_runway_edges():
    r = Runway()
    north = np.array([-300.0, -300.1, 1700.0, 1700.1, 0.0, 0.0, 0.0])
    east = np.array([0.0, 0.0, 0.0, 0.0, 15.0, -15.0, 15.01])
    np.testing.assert_array_equal(r.contains(north, east),
                                  [True, False, True, False, True, True, False])
    with pytest.raises(ValueError, match="width"):
        Runway(width=0.0)


def test_a_touchdown_beyond_the_runway_is_not_a_landing(design):
    """A 10 m/s updraft holds the aircraft up until past the runway's far end."""
    m = fly("aimc", (0.0, 0.0, -10.0), design=design, record=False, flare=False).metrics[0]
    assert m["touched_down"] and m["x"] > Runway().end and not m["on_runway"]


def test_the_flare_starts_over_the_runway_only(design):
    """Moderate turbulence, the paper's crosswind, seed 22: a downdraft on the shallow segment
    takes the wheels below the flare height 814 m before the aim point, 514 m before the
    threshold. The flare waits for the threshold and the height loop climbs back toward the
    glide path, so that the aircraft lands on the runway; with the threshold moved 1 km back
    the same landing flares there and touches down 124 m short of the runway's first metre."""
    for runway, short in ((Runway(), False), (Runway(threshold=-1000.0), True)):
        r = fly("aimc", (6.0, 10.0, 0.0), "moderate", seed=22, design=design, runway=runway)
        m = r.metrics[0]
        start = int(np.argmax(r.series["flaring"][:, 0]))
        assert r.series["flaring"][start, 0]
        assert r.series["north"][start, 0] >= runway.threshold
        assert m["touched_down"] and m["on_runway"]  # on the runway it was given
        assert (m["x"] < Runway().threshold) is short
    assert r.series["north"][start, 0] < Runway().threshold - 500.0  # the ungated flare
    with pytest.raises(TypeError, match="runway must be a Runway"):
        Autopilot(design, runway=-300.0)


def test_drift_and_crab_by_hand():
    """Flying north at 45 m/s with the nose 10° right of the runway: the main wheels move
    across the heading at −45 sin 10° (to the left), the crab is 10°."""
    params = load_params()
    X = np.zeros(17)
    q = euler_to_quaternion(0.0, 0.0, math.radians(10.0))
    X[X_Q0: X_Q3 + 1] = q
    psi = math.radians(10.0)
    X[X_U: X_W + 1] = [45.0 * math.cos(psi), -45.0 * math.sin(psi), 0.5]  # body axes
    X[X_PN], X[X_PD] = 0.0, -0.55
    m = touchdown_metrics(X, np.zeros(3), np.zeros(3), 80.0, params)
    assert m["crab_deg"] == pytest.approx(10.0)
    assert m["drift_velocity"] == pytest.approx(-45.0 * math.sin(psi))
    assert m["sink_rate"] == pytest.approx(0.5)


def test_wilson_interval_by_hand():
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.236593, 0.763407), abs=1e-6)
    z2 = 1.959963984540054 ** 2
    assert wilson_interval(0, 1000) == pytest.approx((0.0, z2 / (1000 + z2)))
    assert wilson_interval(1000, 1000) == pytest.approx((1000 / (1000 + z2), 1.0))
    for bad in ((3, 2), (-1, 5), (1, 0)):
        with pytest.raises(ValueError):
            wilson_interval(*bad)


# -- the command line -------------------------------------------------------------------------


def test_landing_json_has_the_flare_fields(capsys, on_paper_track):
    assert main(["landing", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["flare"] is True and 0.5 <= out["flare_height"] <= 3.0
    for key in ("drift_velocity", "crab_deg", "on_runway", "wing_strike", "tipped_over",
                "max_wheel_offset", "stopped_on_runway"):
        assert key in out
    assert abs(out["drift_velocity"]) < 0.1 and abs(out["crab_deg"]) < 0.5
    assert main(["landing", "--no-flare", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["flare"] is False and out["flare_height"] is None
    on_paper_track(out)  # as fly(..., flare=False), above


def test_landing_crab_in_a_crosswind(capsys):
    assert main(["landing", "--wind", "6,10,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # crabbed into the 10 m/s crosswind, and the wheels moving sideways at touchdown
    assert out["crab_deg"] == pytest.approx(-math.degrees(math.atan2(10, 39)), abs=1.0)
    assert out["drift_velocity"] == pytest.approx(45.0 * math.sin(math.atan2(10, 39)), abs=1.0)


def test_flare_and_no_flare_are_exclusive(capsys):
    assert main(["landing", "--flare", "--no-flare"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_a_downdraft_at_the_flares_start_does_not_lock_the_pitch_up(design):
    """A flare that starts sinking at 4 m/s (a downdraft at 3 m) has a feed-forward of about
    g · 0.023 · (4 − 0.25) rad, some 5° of nose-up; once the aircraft climbs instead, the
    sink-rate PI must be able to take it back: the pitch band bounds the PI and the
    feed-forward together, so the pitch command comes down to the band's lower edge (the
    nose-wheel-first attitude). With the PI bounded alone to the band the feed-forward stayed
    in the command and the aircraft climbed away in moderate turbulence."""
    from aimc.uav.sensors import SIGNALS as names

    ap = Autopilot(design, "pid", batch=1, flare=True)
    m = {k: np.zeros(1) for k in names}
    m["theta"][:] = design.landing.theta
    m["airspeed"][:] = m["ground_speed"][:] = m["vn"][:] = 45.0
    north = Runway().threshold + 50.0  # over the runway, where the flare may start
    assert north + ap.shift > ap.track.shallow_start  # and on the shallow segment
    h, dt = 5.0, design.dt
    wow = np.zeros(1, dtype=bool)
    for i in range(round(6.0 / dt)):
        vd = 4.0 if i * dt < 0.6 else -2.0  # a downdraft into the flare, then a climb
        h -= vd * dt
        north += 45.0 * dt
        m["vd"][:], m["height"][:], m["agl"][:], m["north"][:] = vd, h, h, north
        ap.step(m, wow)
    ff = design.sink_feed_forward * (ap._sink0[0] - ap.flare.sink_target)  # g ≈ 1 at 45 m/s
    assert ap.flaring[0] and ap._sink0[0] > 2.5
    assert ff > math.radians(3.0)  # the feed-forward the downdraft left
    assert ap.theta_cmd[0] == pytest.approx(ap.flare_pitch[0], abs=math.radians(0.2))


@pytest.mark.parametrize("flare", [True, False])
def test_derotation_brings_the_pitch_command_to_the_ground_attitude(design, flare):
    """From the first weight on wheels the pitch command goes linearly from the pitch at that
    moment to the ground attitude (−3°) over the derotation time, by hand: 0.05 s with the
    flare (``Flare.derotation_time``), 0.5 s on Table 2's track (``GROUND_PITCH_RAMP``). The
    pitch is held steady in the air long enough for the flare's pitch filter to read it."""
    from aimc.autoland.autopilot import GROUND_PITCH_RAMP, THETA_GROUND
    from aimc.uav.sensors import SIGNALS as names

    assert Flare().derotation_time == 0.05
    ap = Autopilot(design, "aimc", batch=1, flare=flare)
    m = {k: np.zeros(1) for k in names}
    theta = math.radians(4.0)
    m["theta"][:] = theta
    m["airspeed"][:] = m["ground_speed"][:] = m["vn"][:] = 40.0
    m["height"][:] = m["agl"][:] = 0.6
    m["north"][:] = 0.0
    for i in range(round(30.0 / design.dt)):
        m["agl"][:] = 0.6 + (1e-6 if i % 2 else -1e-6)  # fresh readings
        ap.step(m, np.zeros(1, dtype=bool))
    ramp = Flare().derotation_time if flare else GROUND_PITCH_RAMP
    for k in range(1, round(ramp / design.dt) + 4):
        ap.step(m, np.ones(1, dtype=bool))
        f = min(k * design.dt / ramp, 1.0)
        expected = theta + (THETA_GROUND - theta) * f
        assert ap.theta_cmd[0] == pytest.approx(expected, abs=1e-6), k


def test_rice_touchdown_sink_against_quadrature():
    """Rice's mean touchdown sink, E[v²; v > 0] / E[v; v > 0] for a Gaussian sink, against
    scipy's quadrature of the Gaussian density, with its two limits (no spread: the mean; no
    mean: √(π/2) σ) and a spread so small that the density underflows."""
    from scipy import integrate, stats

    from aimc.experiments.flare_study import rice_touchdown_sink

    for mean, std in ((0.25, 0.33), (0.5, 0.7), (1.0, 0.1), (0.05, 1.5)):
        pdf = stats.norm(mean, std).pdf
        first = integrate.quad(lambda v, p=pdf: v * p(v), 0.0, mean + 12 * std)[0]
        second = integrate.quad(lambda v, p=pdf: v * v * p(v), 0.0, mean + 12 * std)[0]
        assert rice_touchdown_sink(mean, std) == pytest.approx(second / first, rel=1e-8)
    assert rice_touchdown_sink(0.4, 0.0) == 0.4
    assert rice_touchdown_sink(1e-12, 0.5) == pytest.approx(math.sqrt(math.pi / 2) * 0.5,
                                                           rel=1e-9)
    assert rice_touchdown_sink(100.0, 1e-300) == pytest.approx(100.0, rel=1e-12)
