"""The autoland: track, design, touchdown metrics and the landings of Table 3's three winds."""

import dataclasses
import math

import control
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aimc.autoland import Autopilot, StandardTrack, design_autopilot, fly
from aimc.autoland.autopilot import LOOSE_PRIOR
from aimc.autoland.landing import START_BEFORE_ARRIVAL, touchdown_metrics
from aimc.controllers import EstimatorOptions, SupervisorOptions
from aimc.uav import linearize, load_params, trim
from aimc.uav.dynamics import N_CMD, N_STATE, X_PD, X_PE, X_PN, X_U, X_V, X_W
from aimc.uav.pitch_gain import pitch_rate_gain

PARAMS = load_params()
WINDS = {"calm": (0.0, 0.0, 0.0), "windward": (6.0, 10.0, 0.0), "headwind": (-6.0, -10.0, 0.0)}


@pytest.fixture(scope="module")
def design():
    return design_autopilot(PARAMS)


@pytest.fixture(scope="module")
def landings(design):
    """Table 3: IMC and AIMC in the three winds, the same seed."""
    return {(c, w): fly(c, wind, design=design, seed=0, flare=False)
            for w, wind in WINDS.items() for c in ("imc", "aimc")}


# ---- the track (Table 2) ---------------------------------------------------------------------

def test_track_heights_and_sink_rates_by_hand():
    tr = StandardTrack()
    # shallow: 15 m over 15/0.5 = 30 s at 45 m/s = 1350 m; steep: 85 m over 42.5 s = 1912.5 m
    assert tr.shallow_start == pytest.approx(-1350.0)
    assert tr.arrival == pytest.approx(-1350.0 - 1912.5)
    np.testing.assert_allclose(tr.height([-5000.0, tr.arrival, -1350.0, -675.0, 0.0, 50.0]),
                               [100.0, 100.0, 15.0, 7.5, 0.0, 0.0])
    np.testing.assert_allclose(tr.sink_rate([-4000.0, -2000.0, -100.0, 10.0]),
                               [0.0, 2.0, 0.5, 0.0])
    # flying the track at 45 m/s: the height falls at the sink rate
    x = np.array([-2500.0, -600.0])
    dh = (tr.height(x) - tr.height(x + 45.0 * 0.1)) / 0.1
    np.testing.assert_allclose(dh, [2.0, 0.5])


def test_track_rejects_bad_geometry():
    with pytest.raises(ValueError, match="steep_sink must be > 0"):
        StandardTrack(steep_sink=0.0)
    with pytest.raises(ValueError, match="shallow_height must be below arrival_height"):
        StandardTrack(shallow_height=120.0)


# ---- the design (Figure 5) -------------------------------------------------------------------

# python-control's margin evaluates the high-order loop polynomials far above crossover
@pytest.mark.filterwarnings("ignore:overflow encountered in multiply:RuntimeWarning")
def test_ziegler_nichols_ultimate_points_agree_with_python_control(design):
    # the gain margin and phase-crossover frequency of each loop model are Ku and 2π/Pu
    for name, gains in (("pitch", design.pitch), ("height", design.height),
                        ("inner", design.inner_pid)):
        gm, _, wg, _ = control.margin(design.loop_models[name])
        assert gains.ku == pytest.approx(gm, rel=1e-3), name
        assert gains.pu == pytest.approx(2 * math.pi / wg, rel=1e-3), name
    # the "no overshoot" row for pitch and height, the classic row for the PID baseline
    for g in (design.pitch, design.height):
        assert (g.kp, g.ti, g.td) == pytest.approx((0.2 * g.ku, g.pu / 2, g.pu / 3))
    g = design.inner_pid
    assert (g.kp, g.ti, g.td) == pytest.approx((0.6 * g.ku, g.pu / 2, g.pu / 8))


def test_internal_model_comes_from_cruise_not_the_landing(design):
    assert design.nominal.airspeed == 50.0 and design.nominal.altitude == 4000.0
    assert design.landing.airspeed == 45.0
    g_nom = -np.real(linearize(design.nominal, PARAMS).q_over_de().dcgain())
    g_land = -np.real(linearize(design.landing, PARAMS).q_over_de().dcgain())
    assert g_nom == pytest.approx(np.real(design.gm_nominal.dcgain()), rel=1e-9)
    assert abs(g_land / g_nom - 1.0) > 0.1  # a real mismatch for fixed IMC


def test_yaw_damper_raises_dutch_roll_damping(design):
    AL, BL = linearize(design.landing, PARAMS).lateral  # x = [β, p, r, φ], u = [δa, δr]

    def zeta(A):
        e = next(e for e in np.linalg.eigvals(A) if e.imag > 1e-9)
        return -e.real / abs(e)

    closed = AL + design.yaw_damper * np.outer(BL[:, 1], [0.0, 0.0, 1.0, 0.0])
    assert zeta(AL) < 0.4
    assert zeta(closed) > 0.45


# ---- a track of its own: everything from the track, nothing from Table 2 ---------------------

SLOW = StandardTrack(arrival_height=80.0, steep_sink=1.6, shallow_height=12.0, shallow_sink=0.4,
                     ground_speed=40.0)


@pytest.fixture(scope="module")
def slow_design():
    return design_autopilot(PARAMS, track=SLOW)


def test_design_trims_the_landing_condition_of_its_track(slow_design, design):
    land = slow_design.landing
    # still air: the airspeed is the track's ground speed, the path its steep descent
    assert land.airspeed == 40.0
    assert land.airspeed * math.sin(-land.gamma) == pytest.approx(SLOW.steep_sink, rel=1e-12)
    assert math.tan(-land.gamma) == pytest.approx(SLOW.steep_slope, rel=1e-3)
    assert land.residual < 1e-6
    # the loops designed from it: course kp = ωc V/g, cross-track kp = ωc/V (by hand, at 40 m/s)
    assert slow_design.course.kp == pytest.approx(0.5 * 40.0 / 9.80665)
    assert slow_design.track.kp == pytest.approx(0.2 / 40.0)
    # the outer loops are tuned on the 40 m/s model, not on Table 2's 45 m/s one
    assert slow_design.pitch.ku != pytest.approx(design.pitch.ku, rel=1e-3)


def test_autopilot_feed_forward_is_trimmed_on_its_track(slow_design):
    ap = Autopilot(slow_design, "aimc", SLOW)
    level = trim(PARAMS, 40.0, 0.0, 80.0)
    steep = trim(PARAMS, 40.0, -math.asin(1.6 / 40.0), 50.0)
    shallow = trim(PARAMS, 40.0, -math.atan(0.4 / 40.0), 8.0)  # two thirds up its 12 m
    assert ap.theta_ff["level"] == pytest.approx(level.theta, abs=1e-9)
    assert ap.theta_ff["steep"] == pytest.approx(steep.theta, abs=1e-9)
    assert ap.theta_ff["shallow"] == pytest.approx(shallow.theta, abs=1e-9)
    assert (ap.elevator_ff, ap.throttle_ff) == pytest.approx((steep.elevator, steep.throttle),
                                                             abs=1e-9)
    # slower flight needs more angle of attack: level pitch well above 45 m/s's
    assert ap.theta_ff["level"] > trim(PARAMS, 45.0, 0.0, 100.0).theta + math.radians(1.0)
    with pytest.raises(ValueError, match="design is for a landing at 45 m/s"):
        Autopilot(design_autopilot(PARAMS), "aimc", SLOW)


def test_autopilot_has_its_batch_from_construction(slow_design):
    ap = Autopilot(slow_design, "imc", SLOW, batch=3)
    assert ap.commands.shape == (3, N_CMD)
    ap.reset()
    assert ap.commands.shape == (3, N_CMD) and not ap.on_ground.any()
    with pytest.raises(ValueError, match="batch"):
        Autopilot(slow_design, "imc", SLOW, batch=0)


def test_landing_on_a_40_m_s_track():
    # no design given: fly designs for its track (a 45 m/s design would be refused)
    m = fly("aimc", track=SLOW, record=False, flare=False).metrics[0]
    assert m["touched_down"] and m["stopped"] and not m["bounced"]
    # near the aim point: the slow outer height loop is still closing the transient of the
    # segments' kink at touchdown (4.7 cm above the 1 % path without sensor noise: 4.7 m long)
    assert abs(m["x"]) <= 6.0 and abs(m["y"]) <= 1.0
    assert m["ground_speed"] == pytest.approx(40.0, abs=0.5)
    # still air: the air moves with the ground (the sink adds 0.4²/80 m/s)
    assert m["airspeed"] == pytest.approx(math.hypot(m["ground_speed"], m["sink_rate"]),
                                          abs=0.05)
    assert m["sink_rate"] == pytest.approx(SLOW.shallow_sink, abs=0.15)
    # 300 m of level flight before the arrival point, then the track, all at 40 m/s
    distance = m["x"] - (SLOW.arrival - START_BEFORE_ARRIVAL)
    assert m["time"] == pytest.approx(distance / 40.0, rel=0.01)


# ---- touchdown metrics -----------------------------------------------------------------------

def test_touchdown_metrics_by_hand():
    phi, theta, psi = math.radians(2.0), math.radians(4.0), math.radians(-12.0)
    rot = Rotation.from_euler("ZYX", [psi, theta, phi])  # body to NED
    x, y, z, w = rot.as_quat()
    X = np.zeros(N_STATE)
    X[6:10] = [w, x, y, z]
    X[X_PN: X_PD + 1] = [-3.0, 0.4, -0.8]
    v_ned = np.array([44.0, 1.5, 0.45])
    X[X_U: X_W + 1] = rot.inv().apply(v_ned)
    wind, gust = np.array([6.0, 10.0, 0.0]), np.array([0.5, -0.3, 0.2])
    m = touchdown_metrics(X, wind, gust, 79.25, PARAMS)
    gear = PARAMS["gear"]
    main = 0.5 * (np.array(gear["left_main"]) + np.array(gear["right_main"]))
    pos = X[X_PN: X_PD + 1] + rot.apply(main)
    assert (m["x"], m["y"]) == pytest.approx((pos[0], pos[1]), abs=1e-12)
    assert m["sink_rate"] == pytest.approx(0.45)
    assert m["ground_speed"] == pytest.approx(math.hypot(44.0, 1.5))
    assert m["airspeed"] == pytest.approx(np.linalg.norm(v_ned - wind - rot.apply(gust)))
    assert m["pitch_deg"] == pytest.approx(4.0)
    assert m["bank_deg"] == pytest.approx(2.0)
    assert m["heading_deg"] == pytest.approx(-12.0)
    assert m["time"] == 79.25


def test_metrics_are_taken_at_the_weight_on_wheels_edge(landings):
    res = landings["aimc", "calm"]
    m = res.metrics[0]
    wow = res.series["wow"][:, 0]
    i0 = int(np.argmax(wow))
    assert not wow[:i0].any()
    # the first recorded sample with weight on wheels is the control period containing the edge
    assert res.t[i0] - 0.02 - 1e-9 < m["time"] <= res.t[i0] + 1e-9
    assert abs(res.series["height"][i0 - 1, 0]) < 0.05  # wheels within centimetres before it
    assert res.series["pitch"][i0 - 1, 0] == pytest.approx(m["pitch_deg"], abs=0.5)


# ---- the landings ----------------------------------------------------------------------------

@pytest.mark.parametrize("wind_name", list(WINDS))
def test_aimc_meets_the_targets_in_the_three_winds(landings, wind_name):
    m = landings["aimc", wind_name].metrics[0]
    wind = np.array(WINDS[wind_name])
    assert m["touched_down"] and m["stopped"]
    assert abs(m["x"]) <= 5.0
    assert abs(m["y"]) <= 1.0
    assert 0.0 < m["sink_rate"] <= 0.6
    assert 0.0 <= m["pitch_deg"] <= 6.0
    assert not m["bounced"]
    # the airspeed is |ground velocity − wind| for 45 m/s north (gusts: none)
    expected = float(np.linalg.norm(np.array([45.0, 0.0, 0.0]) - wind))
    assert m["airspeed"] == pytest.approx(expected, abs=1.0)
    assert m["ground_speed"] == pytest.approx(45.0, abs=1.0)
    # the paper's AIMC row: (0.3, 0.6), (−27, 3.2), (25, −1) m — ours is closer or as close
    paper = {"calm": 0.3, "windward": 27.0, "headwind": 25.0}[wind_name]
    assert abs(m["x"]) <= max(paper, 5.0)


def _true_gain(params, airspeed, w):
    """|q/δe(jw)| of the aircraft on the shallow final descent at this airspeed."""
    point = trim(params, airspeed, -math.atan(0.5 / airspeed), 5.0)
    return abs(linearize(point, params).q_over_de()(1j * w))


@pytest.mark.parametrize("wind_name", list(WINDS))
def test_imc_lands_too_and_aimc_moves_its_model_toward_the_aircraft(landings, design,
                                                                     wind_name):
    m = landings["imc", wind_name].metrics[0]
    assert m["touched_down"] and not m["bounced"] and 0.0 < m["sink_rate"] <= 0.6
    assert abs(m["x"]) <= 5.0 and abs(m["y"]) <= 1.0 and 0.0 <= m["pitch_deg"] <= 6.0
    # the internal model's gain at the loop bandwidth: nominal (cruise) → nearer the landing's
    w = 1.0 / design.lam_q
    nominal = abs(design.arx_nominal.frequency_response([w])[0])
    wind = np.array(WINDS[wind_name])
    truth = _true_gain(PARAMS, float(np.linalg.norm([45.0 - wind[0], wind[1]])), w)
    adapted = landings["aimc", wind_name].metrics[0]["model_gain"]
    assert abs(adapted - truth) < abs(nominal - truth)


def test_aimc_identifies_a_weak_elevator_that_makes_fixed_imc_miss(design):
    # the design is for the healthy aircraft; the aircraft flies with 60 % elevator
    a = PARAMS["aero"]
    weak = PARAMS.with_values(aero={k: 0.6 * a[k] for k in ("Cmde", "CLde", "CDde")})
    imc = fly("imc", params=weak, design=design, record=False, flare=False).metrics[0]
    aimc = fly("aimc", params=weak, design=design, record=False, flare=False).metrics[0]
    assert imc["bounced"] or imc["sink_rate"] > 1.0 or abs(imc["x"]) > 10.0
    assert abs(aimc["x"]) <= 5.0 and aimc["sink_rate"] <= 0.6 and not aimc["bounced"]
    truth = _true_gain(weak, 45.0, 1.0 / design.lam_q)
    assert aimc["model_gain"] == pytest.approx(truth, rel=0.1)


def test_strong_tailwind_and_turbulence_end_on_the_ground(design):
    for wind, turbulence, batch in (((10.0, 0.0, 0.0), "none", None),
                                    ((0.0, 0.0, 0.0), "moderate", 3)):
        res = fly("aimc", wind, turbulence, seed=3, batch=batch, design=design, record=False)
        X = res.final_state
        assert np.isfinite(X).all()
        for i, m in enumerate(res.metrics):
            assert m["touched_down"] and m["stopped"], (wind, turbulence, i)
            assert np.isfinite([m["x"], m["y"], m["sink_rate"], m["airspeed"]]).all()
        # upright, on its wheels: the CG at its static height above the runway
        up = np.array([Rotation.from_quat(np.r_[x[7:10], x[6]]).apply([0, 0, 1])[2] for x in X])
        assert (up > 0.95).all()
        assert np.all(np.abs(X[:, X_PD] + 0.5) < 0.1)
        assert np.all(np.abs(X[:, X_U: X_V + 1]).max(axis=1) < 1.0)
        assert np.all(np.abs(X[:, X_PE]) < 5.0)
        assert np.all(X[:, X_PN] > 0.0)


def test_batch_members_fly_as_single_runs(design):
    batch = fly("aimc", (0.0, 0.0, 0.0), "light", seed=7, batch=2, design=design, record=False)
    single = fly("aimc", (0.0, 0.0, 0.0), "light", seed=8, design=design, record=False)
    for key in ("x", "y", "sink_rate", "pitch_deg", "time"):
        assert batch.metrics[1][key] == pytest.approx(single.metrics[0][key], rel=1e-9,
                                                      abs=1e-9)


def test_members_with_their_own_seed_and_wind_fly_as_single_runs(design):
    """A member's landing depends on its own seed and wind, not on its batch: bit for bit."""
    winds = np.array([[6.0, 10.0, 0.0], [-6.0, -10.0, 0.0], [6.0, 10.0, 0.0]])
    seeds = np.array([31, 2**62, 5])
    batch = fly("aimc", winds, "light", seed=seeds, batch=3, design=design, record=False)
    assert batch.wind == tuple(map(tuple, winds.tolist()))
    for k in (1, 2):
        single = fly("aimc", winds[k], "light", seed=int(seeds[k]), design=design,
                     record=False).metrics[0]
        assert single["touched_down"]
        for key, value in single.items():
            assert batch.metrics[k][key] == value or (value != value and
                                                      batch.metrics[k][key] != value), key


def test_fly_rejects_bad_arguments(design):
    with pytest.raises(ValueError, match="controller must be one of"):
        fly("lqr", design=design)
    with pytest.raises(ValueError, match="turbulence must be one of"):
        fly("aimc", turbulence="gale", design=design)
    with pytest.raises(ValueError, match="wind must be a NED vector of 3"):
        fly("aimc", wind=(1.0, 2.0), design=design)
    with pytest.raises(ValueError, match=r"one per member, shape \(2, 3\); got shape \(3, 3\)"):
        fly("aimc", wind=np.zeros((3, 3)), batch=2, design=design)
    with pytest.raises(ValueError, match=r"seed must be an integer or one integer per member"):
        fly("aimc", seed=[1, 2, 3], batch=2, design=design)
    with pytest.raises(ValueError, match="wind"):
        fly("aimc", wind=(np.nan, 0.0, 0.0), design=design)
    with pytest.raises(ValueError, match="batch"):
        fly("aimc", batch=0, design=design)
    with pytest.raises(ValueError, match=r"t_max must lie in \(0.0, 3600.0\]"):
        fly("aimc", t_max=-1.0, design=design)
    with pytest.raises(ValueError, match=r"t_max must lie in \(0.0, 3600.0\]"):
        fly("aimc", t_max=1e300, design=design)  # a time the recorder could not hold
    with pytest.raises(ValueError, match=r"wind must be at most 150 m/s"):
        fly("aimc", wind=(1e6, 0.0, 0.0), design=design)  # named wind, not the Wind's mean
    with pytest.raises(ValueError, match=r"batch must be at most 1,000,000"):
        fly("aimc", batch=10**9, design=design)
    # the integration step divides the control period (0.02 s) into 1 to 1,000 steps
    with pytest.raises(ValueError, match=r"dt must lie in \[2e-05, 0.02\]; got 0.5"):
        fly("aimc", dt=0.5, design=design)
    with pytest.raises(ValueError, match=r"dt must lie in \[2e-05, 0.02\]; got 1e-06"):
        fly("aimc", dt=1e-6, design=design)
    # by default the step is 0.01 s, or the control period where that is shorter: a design at
    # 0.005 s flies, one step a period, as with dt given
    fast = design_autopilot(dt=0.005)
    assert (fly("aimc", design=fast, record=False, t_max=5.0).final_state.tolist()
            == fly("aimc", design=fast, record=False, t_max=5.0, dt=0.005).final_state.tolist())
    for kwargs, name in ((dict(track="x"), "track must be a StandardTrack"),
                         (dict(design="x"), "design must be an AutopilotDesign"),
                         (dict(aimc_options="x"), "aimc_options must be a mapping"),
                         (dict(record="no"), "record must be True or False"),
                         (dict(sensor_noise=1), "sensor_noise must be True or False"),
                         (dict(anti_windup="yes"), "anti_windup must be True or False")):
        with pytest.raises(TypeError, match=name):
            fly("aimc", **{"design": design, **kwargs})


def test_pid_baseline_lands_too(design):
    m = fly("pid", design=design, record=False, flare=False).metrics[0]
    assert m["touched_down"] and not m["bounced"]
    assert abs(m["x"]) <= 5.0 and 0.0 < m["sink_rate"] <= 0.6 and 0.0 <= m["pitch_deg"] <= 6.0
    assert "model_gain" not in m


def test_turbulence_monte_carlo_rows(design):
    from aimc.experiments import flare_study

    rows, points = flare_study.monte_carlo(n=2, turbulence="light", seed=5, design=design)
    assert [(r["wind"], r["controller"], r["flare"]) for r in rows[:6]] == [
        ("calm", c, f) for c in ("IMC", "AIMC", "PID") for f in (False, True)]
    assert len(rows) == 18 and all(r["touched down"] == 2 for r in rows)
    for r in rows:
        # touching down, not hard (6 ft/s, 14 CFR 25.473)
        assert 0.0 < r["mean sink (m/s)"] and r["max sink (m/s)"] < 1.83
    assert set(points) == {(c, w, f) for c in ("imc", "aimc", "pid") for w in WINDS
                           for f in (False, True)}
    # a cell recomputed from its own landings, the same seeds
    cells = {(r["controller"], r["wind"], r["flare"]): r for r in rows}
    for ctrl, wind, flare in (("imc", "calm", False), ("aimc", "windward", True),
                              ("pid", "headwind", True)):
        ms = fly(ctrl, WINDS[wind], "light", seed=5, batch=2, design=design, record=False,
                 flare=flare).metrics
        sink = [m["sink_rate"] for m in ms]
        r = cells[ctrl.upper(), wind, flare]
        assert r["mean sink (m/s)"] == pytest.approx(np.mean(sink), rel=1e-12)
        assert r["max sink (m/s)"] == pytest.approx(max(sink), rel=1e-12)
        assert r["bounced %"] == pytest.approx(50.0 * sum(m["bounced"] for m in ms))
        assert r["p95 abs x (m)"] == pytest.approx(
            np.percentile([abs(m["x"]) for m in ms], 95), rel=1e-12)
        np.testing.assert_array_equal(points[ctrl, wind, flare][1], sink)


def test_elevator_scaling_changes_only_the_surface_derivatives():
    from aimc.experiments.elevator_mismatch import SURFACE_KEYS, scaled

    weak = scaled(PARAMS, 0.5)
    for key, value in PARAMS["aero"].items():
        expected = 0.5 * value if key in SURFACE_KEYS else value
        assert weak["aero"][key] == pytest.approx(expected)


# -- the internal model's mismatch on the approach, and AIMC's prior ----------------------------

def test_model_mismatch_is_the_short_period_gain_ratio_of_the_two_conditions(design):
    """The design's ratio of the approach's pitch-rate gain at 1/λ0 to the internal model's,
    against the short-period gains of :func:`~aimc.uav.pitch_gain.pitch_rate_gain` (central
    differences of the aerodynamics, not the linearisation) at the two trims."""
    P = load_params().vector()
    w = 1.0 / design.lam_q
    gains = [pitch_rate_gain(P, [pt.airspeed], [pt.alpha], [pt.altitude], w)[0]
             for pt in (design.nominal, design.landing)]
    assert design.model_mismatch == pytest.approx(gains[1] / gains[0], rel=0.01)
    assert 0.8 < design.model_mismatch < 0.9  # the UAV's internal model: 16 % too strong


@pytest.mark.parametrize(("mismatch", "loose"), [(0.86, False), (1.0, False), (1.49, False),
                                                 (0.48, True), (1.51, True), (2.0, True)])
def test_aimc_starts_from_the_loose_prior_only_for_an_internal_model_far_off(design, mismatch,
                                                                            loose):
    d = dataclasses.replace(design, model_mismatch=mismatch)
    inner = Autopilot(d, "aimc").inner
    if loose:
        assert inner.estimator == LOOSE_PRIOR["estimator"]
        assert inner.supervisor == LOOSE_PRIOR["supervisor"]
    else:
        assert inner.estimator == EstimatorOptions()
        assert inner.supervisor == SupervisorOptions()
    # the caller's options win, key by key
    mine = EstimatorOptions(f0=5.0)
    inner = Autopilot(d, "aimc", aimc_options={"estimator": mine}).inner
    assert inner.estimator == mine
    assert inner.supervisor == (LOOSE_PRIOR["supervisor"] if loose else SupervisorOptions())


@pytest.mark.parametrize("bad", [0.0, -0.5, math.nan, math.inf, "1"])
def test_autopilot_refuses_a_design_whose_mismatch_is_not_a_positive_number(design, bad):
    with pytest.raises(ValueError, match=r"design\.model_mismatch must be a finite number > 0"):
        Autopilot(dataclasses.replace(design, model_mismatch=bad), "aimc")


def test_a_recorded_run_larger_than_the_memory_is_refused_before_it_flies(design, monkeypatch):
    from aimc.autoland import landing

    # the rows by hand: 18 recorded columns and AIMC's 2 + 2 model coefficients, 8 bytes each,
    # per member and control period (160 s at 0.02 s: 8,000 periods)
    need = 8 * (18 + 4) * 3 * 8000
    monkeypatch.setattr(landing, "physical_memory", lambda: need - 1)
    with pytest.raises(ValueError, match=r"record=True keeps 8,000 control periods of 3 "
                                         r"landings .* lower t_max or batch, or pass record"):
        fly("aimc", batch=3, design=design)
    monkeypatch.setattr(landing, "physical_memory", lambda: need)
    assert fly("aimc", batch=3, design=design).metrics  # exactly fits: flies
    assert fly("aimc", batch=3, design=design, record=False).metrics  # nothing kept: flies
