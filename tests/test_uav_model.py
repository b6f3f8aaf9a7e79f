"""The UAV model: parameter file, rigid-body invariants, trim equilibrium, wind, gear, batch."""

import math

import numpy as np
import pytest

from aimc.uav import Aircraft, Wind, load_params, trim
from aimc.uav.dynamics import N_STATE, X_P, X_PD, X_Q, X_R, X_U, X_V, X_W, euler_to_quaternion

PARAMS = load_params()
LANDING = trim(PARAMS, 45.0, -math.asin(2.0 / 45.0), 60.0)
CMD = np.array([LANDING.elevator, 0.0, 0.0, LANDING.throttle, 0.0, 0.0])


def fly(ac, seconds, cmd=CMD):
    for _ in range(round(seconds / ac.dt)):
        ac.step(cmd)


def test_parameter_file_errors_name_the_key(tmp_path):
    text = (__import__("importlib").resources.files("aimc.data") / "uav200.toml").read_text()
    cases = {
        "unknown key": (text.replace("mass = 200.0", "mass = 200.0\nmas = 1.0"),
                        r"unknown key \[mass\] mas"),
        "negative mass": (text.replace("mass = 200.0", "mass = -5.0"),
                          r"\[mass\] mass must lie in \[0.001, 1e6\]; got -5"),
        "missing key": (text.replace("chord = 0.54", ""), r"missing key \[geometry\] chord"),
        "non-SPD inertia": (text.replace("Ixz = 0.0", "Ixz = 500.0"), "not positive definite"),
        "bad gear": (text.replace("nose = [1.2, 0.0, 0.55]", "nose = [1.2, 0.0]"),
                     r"\[gear\] nose must be a list of three"),
        "unknown section": (text + "\n[extras]\nx = 1\n", r"unknown section \[extras\]"),
    }
    for name, (content, match) in cases.items():
        path = tmp_path / f"{name.replace(' ', '_')}.toml"
        path.write_text(content)
        with pytest.raises(ValueError, match=match):
            load_params(path)
    with pytest.raises(ValueError, match="does not exist"):
        load_params(tmp_path / "nope.toml")


def test_inertia_from_radii_of_gyration():
    m = PARAMS["mass"]
    b, L = PARAMS["geometry"]["span"], m["fuselage_length"]
    assert PARAMS.inertia[0, 0] == pytest.approx(200 * (b * 0.25 / 2) ** 2)
    assert PARAMS.inertia[1, 1] == pytest.approx(200 * (L * 0.38 / 2) ** 2)
    assert PARAMS.inertia[2, 2] == pytest.approx(200 * ((b + L) / 2 * 0.39 / 2) ** 2)


def test_free_rigid_body_conserves_angular_momentum_and_energy():
    p = PARAMS.with_switches(gravity=False, aero=False, thrust=False, gear=False)
    ac = Aircraft(p, dt=0.005)
    X = np.zeros(N_STATE)
    X[X_U], X[X_W] = 10.0, -3.0
    X[6:10] = euler_to_quaternion(0.3, -0.2, 1.0)
    X[X_P], X[X_Q], X[X_R] = 1.5, -0.7, 0.9  # tumbling about all three axes
    X[X_PD] = -1000.0
    ac.reset(X)
    inertia = p.inertia

    def invariants():
        w = ac.X[0, X_P: X_R + 1]
        R = __import__("aimc.uav.dynamics", fromlist=["x"]).rotation_matrices(ac.X[0, 6:10])
        v_ned = R @ ac.X[0, X_U: X_W + 1]
        return R @ (inertia @ w), 0.5 * 200 * v_ned @ v_ned + 0.5 * w @ inertia @ w, v_ned

    H0, E0, v0 = invariants()
    fly(ac, 10.0, np.zeros(6))
    H1, E1, v1 = invariants()
    np.testing.assert_allclose(H1, H0, rtol=1e-7, atol=1e-7 * np.linalg.norm(H0))
    assert E1 == pytest.approx(E0, rel=1e-8)
    np.testing.assert_allclose(v1, v0, atol=1e-9)  # no force: straight, constant velocity


def test_gliding_trim_stays_in_equilibrium():
    ac = Aircraft(PARAMS.with_switches(gear=False))
    ac.reset(LANDING.state)
    fly(ac, 5.0)
    gamma = math.atan2(-ac.velocity_ned[0, 2], ac.velocity_ned[0, 0])
    # the air thickens by 1 % over the 10 m of descent: the equilibrium moves by well under 0.1°
    assert gamma == pytest.approx(LANDING.gamma, abs=1e-3)
    assert ac.airspeed[0] == pytest.approx(45.0, abs=0.02)
    assert ac.alpha[0] == pytest.approx(LANDING.alpha, abs=2e-4)
    assert abs(ac.X[0, X_Q]) < 5e-4
    assert ac.height[0] == pytest.approx(60.0 - 5.0 * 45.0 * math.sin(-LANDING.gamma), abs=0.05)


def test_steady_wind_moves_the_air_mass_and_nothing_else():
    wind = np.array([6.0, 10.0, 0.0])
    calm = Aircraft(PARAMS.with_switches(gear=False))
    calm.reset(LANDING.state)
    windy = Aircraft(PARAMS.with_switches(gear=False), wind=Wind(wind))
    X = LANDING.state.copy()
    R = __import__("aimc.uav.dynamics", fromlist=["x"]).rotation_matrices(X[6:10])
    X[X_U: X_W + 1] += R.T @ wind  # same air-relative velocity
    windy.reset(X)
    for _ in range(400):
        calm.step(CMD)
        windy.step(CMD)
        va = np.linalg.norm(windy.velocity_ned[0] - wind)
        assert windy.airspeed[0] == pytest.approx(va, rel=1e-12)
    np.testing.assert_allclose(windy.euler, calm.euler, atol=1e-9)
    np.testing.assert_allclose(windy.airspeed, calm.airspeed, rtol=1e-9)
    np.testing.assert_allclose(windy.X[0, :3], calm.X[0, :3] + wind * windy.time, atol=1e-6)


def test_gear_drop_settles_at_the_static_deflection():
    ac = Aircraft(PARAMS, dt=0.005)
    X = np.zeros(N_STATE)
    X[6:10] = euler_to_quaternion(0.0, 0.0, 0.0)
    X[X_PD] = -(0.55 + 0.3)  # wheels 0.3 m above the runway, no forward speed
    ac.reset(X)
    lowest = []
    for _ in range(round(6.0 / ac.dt)):
        ac.step(np.zeros(6))
        lowest.append(ac.wheel_height[0])
    assert ac.weight_on_wheels[0]
    assert np.linalg.norm(ac.X[0, X_U: X_W + 1]) < 1e-3
    # static: mains carry W·1.2/1.45 between two struts of 20 kN/m, the nose the rest at 12 kN/m
    W = PARAMS.weight
    main = W * 1.2 / 1.45 / 2 / 20000.0
    nose = W * 0.25 / 1.45 / 12000.0
    assert -ac.wheel_height[0] == pytest.approx(max(main, nose), rel=0.05)
    assert min(lowest) > -0.15  # no sinking through the runway, even on impact


def test_braking_stops_a_rolling_aircraft():
    ac = Aircraft(PARAMS, dt=0.005)
    X = np.zeros(N_STATE)
    X[6:10] = euler_to_quaternion(0.0, 0.0, 0.0)
    X[X_PD] = -(0.55 - 0.03)
    X[X_U] = 20.0
    ac.reset(X)
    for _ in range(round(20.0 / ac.dt)):
        ac.step(np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0]))
    assert np.hypot(*ac.velocity_ned[0, :2]) < 0.2
    assert 20.0 ** 2 / (2 * 9.81 * 0.6) < ac.X[0, 0] < 20.0 ** 2 / (2 * 9.81 * 0.25)


def test_batch_equals_single_aircraft_with_turbulence():
    seeds = (3, 4, 5)
    batch = Aircraft(PARAMS, batch=3, wind=Wind((6, 10, 0), "moderate", seed=3), seed=3)
    batch.reset(LANDING.state)
    fly(batch, 3.0)
    measured = batch.measure()
    for i, s in enumerate(seeds):
        single = Aircraft(PARAMS, wind=Wind((6, 10, 0), "moderate", seed=s), seed=s)
        single.reset(LANDING.state)
        fly(single, 3.0)
        np.testing.assert_allclose(batch.X[i], single.X[0], rtol=1e-12, atol=1e-12)
        assert measured["q"][i] == pytest.approx(single.measure()["q"][0], rel=1e-12)
    assert not np.allclose(batch.X[0], batch.X[1])  # members see different turbulence


def test_nonfinite_state_is_reported():
    ac = Aircraft(PARAMS, batch=3)
    ac.reset(LANDING.state)
    cmd = np.tile(CMD, (3, 1))
    cmd[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"commands must be finite; batch member 1, column "
                                         r"'elevator' is nan"):
        ac.step(cmd)
    ac.X[1, X_U] = np.nan  # a state corrupted from outside stops the run
    with pytest.raises(FloatingPointError, match=r"t = 0.010 s: batch member 1, state"):
        ac.step(CMD)
    with pytest.raises(ValueError, match=r"state must contain only finite"):
        ac.reset(np.full(N_STATE, np.nan))


def test_commands_need_all_six_columns():
    ac = Aircraft(PARAMS, batch=2)
    ac.reset(LANDING.state)
    for bad in (CMD[:5], np.tile(CMD[:5], (2, 1)), np.tile(CMD, (3, 1))):
        with pytest.raises(ValueError, match=r"commands must have shape \(6,\) or \(2, 6\)"):
            ac.step(bad)
    ac.step(np.tile(CMD, (2, 1)))
    assert ac.time == pytest.approx(0.01)


def test_aircraft_take_the_wind_settings_for_their_batch_and_step():
    given = Wind((6, 10, 0), "light", shear=True, seed=4, rate=20.0)
    ac = Aircraft(PARAMS, batch=3, dt=0.005, wind=given)
    w = ac.wind
    assert (w.batch, w.dt) == (3, 0.005) and w.gust.shape == (3, 3)
    np.testing.assert_array_equal(w.mean, [6, 10, 0])
    assert (w.turbulence, w.shear, w.seed, w.rate) == ("light", True, 4, 20.0)
    ac.reset(LANDING.state)
    fly(ac, 0.5)
    assert np.all(given.gust == 0.0) and given.batch is None  # the Wind passed in is untouched
    assert np.all(w.gust != 0.0)
    with pytest.raises(TypeError, match="wind must be a Wind"):
        Aircraft(PARAMS, wind=(6, 10, 0))


def test_reset_replays_the_same_flight():
    ac = Aircraft(PARAMS, batch=2, wind=Wind((6, 10, 0), "moderate", seed=1), seed=1)
    runs = []
    for _ in range(2):
        ac.reset(LANDING.state)
        fly(ac, 1.0)
        runs.append((ac.X.copy(), ac.measure()["q"].copy(), ac.time))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]


def test_sensors_unbatched_and_batched_draw_alike():
    from aimc.uav.sensors import N_SIGNALS, S_GROUND_SPEED, SIGNALS, Sensors

    assert SIGNALS[S_GROUND_SPEED] == "ground_speed" and N_SIGNALS == len(SIGNALS)
    true = np.linspace(1.0, 2.0, N_SIGNALS)
    one = Sensors(PARAMS, seed=7)
    many = Sensors(PARAMS, seed=7, batch=2)
    a = [one.measure(true) for _ in range(3)]
    b = [many.measure(np.tile(true, (2, 1))) for _ in range(3)]
    for x, y in zip(a, b, strict=True):
        assert all(isinstance(v, float) for v in x.values())
        assert all(x[k] == y[k][0] for k in SIGNALS)
        assert x["q"] != y["q"][1]  # member 1 has its own noise
    one.reset()
    assert one.measure(true) == a[0]
    with pytest.raises(ValueError, match=r"true must have shape \(15,\)"):
        one.measure(np.tile(true, (2, 1)))


def test_the_altimeter_is_the_last_signal_and_leaves_the_others_draws_alone():
    from aimc.uav.sensors import N_SIGNALS, S_AGL, S_HEIGHT, S_R, SIGNALS, Sensors
    from aimc.uav.wind import normal

    assert SIGNALS[-1] == "agl" and S_AGL == N_SIGNALS - 1 == 14 and S_R == 13
    sensors = Sensors(PARAMS, seed=11, batch=2)
    true = np.tile(np.linspace(1.0, 2.0, N_SIGNALS), (2, 1))
    for step in range(3):
        m = sensors.measure(true)
        for k in range(2):  # the 14 signals of before: deviate 14 step + j of stream 0x5EED5
            for j, name in enumerate(SIGNALS[:S_AGL]):
                noise = float(normal((11 + k) ^ 0x5EED5, 14 * step + j))
                assert m[name][k] == true[k, j] + noise * sensors.noise[j] + sensors.bias[j]
    assert sensors.noise[S_AGL] == 0.02 and sensors.noise[S_HEIGHT] == 0.05


def test_a_signal_left_unsampled_changes_no_other_and_keeps_its_row():
    from aimc.autoland.compiled import AUTOPILOT_SIGNALS
    from aimc.uav.sensors import ALL_SIGNALS, N_SIGNALS, S_AGL, S_P, SIGNALS, Sensors, _sample
    from aimc.uav.wind import normal

    assert [SIGNALS[j] for j in np.flatnonzero(~AUTOPILOT_SIGNALS)] == ["p"]
    sensors = Sensors(PARAMS, seed=3, batch=4)
    true = np.tile(np.linspace(1.0, 2.0, N_SIGNALS), (4, 1))
    true[1, S_AGL] = 50.0  # beyond the altimeter's 40 m: nan, and no deviate drawn
    rows = {}
    for name, wanted in (("all", ALL_SIGNALS), ("autopilot", AUTOPILOT_SIGNALS)):
        rows[name] = np.full((N_SIGNALS, 4), -7.0)
        _sample.serial(true, sensors._seeds, 5, True, sensors.noise, sensors.bias, 40.0, wanted,
                       rows[name])
    keep = np.arange(N_SIGNALS) != S_P
    assert np.array_equal(rows["all"][keep], rows["autopilot"][keep], equal_nan=True)
    assert np.all(rows["autopilot"][S_P] == -7.0)  # left as it was
    assert np.isnan(rows["all"][S_AGL]).tolist() == [False, True, False, False]
    # the others' readings are exactly true + deviate x noise + bias, deviate by its counter
    k, j = 2, SIGNALS.index("q")
    d = float(normal(sensors._seeds[k] ^ 0x5EED5, 14 * 5 + j))
    assert rows["autopilot"][j, k] == true[k, j] + d * sensors.noise[j] + sensors.bias[j]
    d = float(normal(sensors._seeds[k] ^ 0xA17_0000_0000_0000, 5))
    assert rows["autopilot"][S_AGL, k] == true[k, S_AGL] + d * sensors.noise[S_AGL]


def test_the_altimeter_reads_the_height_with_its_noise_and_bias_within_its_range():
    from aimc.uav.sensors import S_AGL, S_HEIGHT

    p = PARAMS.with_values(sensors={"altimeter_bias": 0.3, "altimeter_noise": 0.1,
                                    "altimeter_range": 25.0})
    ac = Aircraft(p.with_switches(gear=False), batch=2)
    X = np.tile(LANDING.state, (2, 1))
    X[:, X_PD] = [-20.0, -30.0]
    ac.reset(X)
    assert ac.signals[0, S_AGL] == ac.signals[0, S_HEIGHT] == 20.0  # flat ground: −pd
    low = np.array([ac.measure()["agl"] for _ in range(4000)])
    assert np.all(np.isnan(low[:, 1]))  # 30 m: beyond the range, no reading
    assert np.mean(low[:, 0]) == pytest.approx(20.3, abs=0.01)
    assert np.std(low[:, 0]) == pytest.approx(0.1, rel=0.05)
    exact = Aircraft(p.with_switches(gear=False), batch=2, sensors=False)
    exact.reset(X)
    m = exact.measure()
    assert m["agl"][0] == 20.0 and np.isnan(m["agl"][1])  # exact, but still out of range
    assert m["height"][1] == 30.0
    # the range is the true height's: just inside reads, just beyond does not
    from aimc.uav.sensors import N_SIGNALS, Sensors

    one = Sensors(p, enabled=False)
    true = np.zeros(N_SIGNALS)
    true[S_AGL] = 25.0
    assert one.measure(true)["agl"] == 25.0
    true[S_AGL] = math.nextafter(25.0, 26.0)
    assert math.isnan(one.measure(true)["agl"])


def test_sensors_add_configured_noise_and_bias():
    ac = Aircraft(PARAMS.with_switches(gear=False))
    ac.reset(LANDING.state)
    q = []
    for _ in range(2000):
        q.append(ac.measure()["q"][0] - ac.X[0, X_Q])
    assert np.std(q) == pytest.approx(PARAMS["sensors"]["q_noise"], rel=0.1)
    quiet = Aircraft(PARAMS, sensors=False)
    quiet.reset(LANDING.state)
    assert quiet.measure()["airspeed"][0] == pytest.approx(45.0)


def test_with_values_changes_a_checked_copy():
    weak = PARAMS.with_values(aero={"Cmde": -0.5}, mass={"mass": 250.0})
    assert weak["aero"]["Cmde"] == -0.5 and PARAMS["aero"]["Cmde"] == -0.99
    assert weak.inertia[1, 1] == pytest.approx(PARAMS.inertia[1, 1] * 250.0 / 200.0)
    assert weak["aero"]["CLalpha"] == PARAMS["aero"]["CLalpha"]
    assert "aero.Cmde" in weak.source
    assert PARAMS.with_switches(gear=False).with_values(aero={"Cm0": 0.0}).switches["gear"] is False
    with pytest.raises(ValueError, match=r"unknown key \[aero\] Cmx"):
        PARAMS.with_values(aero={"Cmx": 1.0})
    with pytest.raises(ValueError, match=r"\[mass\] mass must lie in \[0.001, 1e6\]; got 0"):
        PARAMS.with_values(mass={"mass": 0.0})
    with pytest.raises(ValueError, match=r"unknown section \[wings\]"):
        PARAMS.with_values(wings={"span": 1.0})


def _aero_only(wind_ned):
    """ẋ with aerodynamics alone, the aircraft at rest heading north at 50 m, surfaces neutral."""
    from aimc.uav.atmosphere import density
    from aimc.uav.dynamics import derivatives

    X = np.zeros((1, N_STATE))
    X[0, 6] = 1.0
    X[0, X_PD] = -50.0
    P = PARAMS.with_switches(gravity=False, thrust=False, gear=False).vector()
    xdot = derivatives(X, np.zeros((1, 6)), np.array([wind_ned], dtype=float), np.zeros((1, 3)),
                       P)[0]
    g = PARAMS["geometry"]
    qs = 0.5 * density(50.0) * 10.0**2 * g["wing_area"]
    return xdot, qs, g


def test_wind_from_behind_meets_flat_plate_aerodynamics():
    # 10 m/s of tailwind on a parked aircraft: α = 180°, where the linear model would give
    # CD ≈ 8 and Cm = Cmα π; the stall blend leaves CD0 along the wind and Cm0.
    xdot, qs, g = _aero_only((10.0, 0.0, 0.0))
    a = PARAMS["aero"]
    assert xdot[X_U] == pytest.approx(qs * a["CD0"] / PARAMS.mass, rel=1e-3)
    assert abs(xdot[X_W]) < 1e-6
    assert xdot[X_Q] == pytest.approx(qs * g["chord"] * a["Cm0"] / PARAMS.inertia[1, 1], rel=1e-3)


def test_wind_from_the_side_gives_the_sideslip_derivatives_at_sin_beta_1():
    xdot, qs, g = _aero_only((0.0, -10.0, 0.0))  # air moving west: β = +90°
    a = PARAMS["aero"]
    inertia = PARAMS.inertia
    assert xdot[X_V] == pytest.approx(qs * a["CYbeta"] / PARAMS.mass, rel=1e-3)
    assert xdot[X_P] == pytest.approx(qs * g["span"] * a["Clbeta"] / inertia[0, 0], rel=1e-3)
    assert xdot[X_R] == pytest.approx(qs * g["span"] * a["Cnbeta"] / inertia[2, 2], rel=1e-3)


SHIPPED = (__import__("importlib").resources.files("aimc.data") / "uav200.toml").read_text()


def _load(tmp_path, text):
    path = tmp_path / "aircraft.toml"
    path.write_text(text)
    return load_params(path)


@pytest.mark.parametrize(("old", "new", "match"), [
    ("elevator_limit_deg = 25.0", "elevator_limit_deg = 720.0",
     r"\[surfaces\] elevator_limit_deg must lie in \(0, 90\]; got 720"),
    ("aileron_tau = 0.05", "aileron_tau = 0.0", r"\[surfaces\] aileron_tau must lie in \[0.0001"),
    ("throttle_tau = 0.5", "throttle_tau = -1", r"\[propulsion\] throttle_tau must lie in"),
    ("span = 6.51", "span = 0.0", r"\[geometry\] span must lie in \[0.01, 100\]"),
    ("mu_side = 0.8", "mu_side = -0.1", r"\[gear\] mu_side must lie in \[0, 2\]"),
    ("alpha_stall_deg = 14.0", "alpha_stall_deg = 90.0",
     r"\[aero\] alpha_stall_deg must lie in \(0, 90\)"),
    ("CLalpha = 5.61", "CLalpha = -5.61", r"\[aero\] CLalpha must lie in \(0, 20\]"),
    ("q_noise = 0.002", "q_noise = 1e300", r"\[sensors\] q_noise must lie in \[0, 10\]"),
    ("# altimeter_range = 40.0", "altimeter_range = 0",
     r"\[sensors\] altimeter_range must lie in \(0, 1e4\]; got 0"),
    ("# altimeter_noise = 0.02", "altimeter_noise = -0.02",
     r"\[sensors\] altimeter_noise must lie in \[0, 1000\]"),
    ("# altimeter_bias = 0.0", "altimeter_bias = 2000.0",
     r"\[sensors\] altimeter_bias must lie in \[-1000, 1000\]"),
    ("# altimeter_range = 40.0", 'altimeter_range = "40 m"',
     r"\[sensors\] altimeter_range must be a number"),
    ("# tail = [-2.4, 0.0, 0.11]", "tail = [0.5, 0.0, 0.11]",
     r"\[gear\] tail must lie behind the main wheels"),
    ("Rx = 0.25", "Rx = 0.9", r"\[mass\] Rx, Ry, Rz, Ixz, mass, fuselage_length and \[geometry\] "
                              r"span give principal moments .* break the triangle inequality"),
    ("Rz = 0.39", "Rz = 0.05", r"Rx, Ry, Rz.* the largest, 132.4, must not exceed the sum of "
                               r"the other two, 119"),
    ("chord = 0.54", "chord = 5.4", r"\[geometry\] chord = 5.4 m is 11.3 × the mean geometric"),
    ("wing_area = 3.11", "wing_area = 0.5",
     r"\[geometry\] span and wing_area give an aspect ratio b²/S = 84.76"),
    ("alpha_stall_deg = 14.0\nstall_sharpness = 50.0",
     "alpha_stall_deg = 30.0\nstall_sharpness = 1000.0",
     r"\[aero\] stall_sharpness × alpha_stall_deg \(in rad\) = 523.6 must be at most 300"),
    ("nose = [1.2, 0.0, 0.55]", "nose = [1.2, 0.0, -0.55]",
     r"\[gear\] nose: z must lie in \(0, 20\] m \(below the centre of gravity\)"),
    ("nose = [1.2, 0.0, 0.55]", "nose = [-1.2, 0.0, 0.55]",
     r"\[gear\] nose must be ahead of the centre of gravity"),
    ("left_main = [-0.25, -0.8, 0.55]", "left_main = [-0.25, 0.8, 0.55]",
     r"\[gear\] left_main must lie on the left"),
    ("left_main = [-0.25, -0.8, 0.55]\nright_main = [-0.25, 0.8, 0.55]",
     "left_main = [0.5, -0.8, 0.55]\nright_main = [0.5, 0.8, 0.55]",
     r"the centre of gravity \(x = y = 0\) must lie inside the triangle"),
    # badly shaped values
    ("nose = [1.2, 0.0, 0.55]", "nose = [[1, 2], [3]]",
     r"\[gear\] nose must be a list of three numbers \(x, y, z in m\); got \[\[1, 2\], \[3\]\]"),
    ("nose = [1.2, 0.0, 0.55]", 'nose = [1.2, "0", 0.55]',
     r"\[gear\] nose must be a list of three"),
    ("nose = [1.2, 0.0, 0.55]", "nose = 1.2", r"\[gear\] nose must be a list of three"),
    ("mass = 200.0", "mass = [200.0]", r"\[mass\] mass must be a number; got \[200.0\]"),
    ("mass = 200.0", 'mass = "200"', r"\[mass\] mass must be a number; got '200'"),
    ("mass = 200.0", "mass = true", r"\[mass\] mass must be a number; got True"),
    ("mass = 200.0", "mass = {value = 200.0}", r"\[mass\] mass must be a number; got \{"),
    ("mass = 200.0", "mass = nan", r"\[mass\] mass must be finite; got nan"),
    ("mass = 200.0", "mass = " + "9" * 400, r"\[mass\] mass must be a number of floating-point "
                                            r"size; got 9999.*\.\.\.$"),
])
def test_nonphysical_or_badly_shaped_values_are_refused_naming_the_keys(tmp_path, old, new,
                                                                        match):
    text = SHIPPED
    for o, n in zip(old.split("\n"), new.split("\n"), strict=True):  # one key per line
        assert o in text
        text = text.replace(o, n, 1)
    with pytest.raises(ValueError, match=match):
        _load(tmp_path, text)


def test_a_file_without_the_optional_keys_loads_as_before(tmp_path):
    import tomllib

    from aimc.uav.params import OPTIONAL

    raw = tomllib.loads(SHIPPED)
    assert not any(k in raw[s] for s, keys in OPTIONAL.items() for k in keys)
    for section, keys in raw.items():  # every key of the file exactly as written
        for key, value in keys.items():
            assert PARAMS[section][key] == value
            assert type(PARAMS[section][key]) is (list if isinstance(value, list) else float)
    assert set(PARAMS.defaulted) == {(s, k) for s, keys in OPTIONAL.items() for k in keys}
    assert PARAMS["sensors"]["altimeter_noise"] == 0.02
    assert PARAMS["sensors"]["altimeter_bias"] == 0.0
    assert PARAMS["sensors"]["altimeter_range"] == 40.0
    # written out, the defaults give the same aircraft
    text = SHIPPED.replace("# altimeter_noise = 0.02", "altimeter_noise = 0.02").replace(
        "# altimeter_range = 40.0", "altimeter_range = 40.0")
    p = _load(tmp_path, text)
    assert p.values == PARAMS.values and not {k for _, k in p.defaulted} & {"altimeter_noise",
                                                                            "altimeter_range"}
    np.testing.assert_array_equal(p.vector(), PARAMS.vector())
    # the old keys keep their places in the packed vector; the tail comes after the wheels,
    # the centre of gravity's offset (0 in a file, moved by a fault) last
    from aimc.uav import params as P

    v = PARAMS.vector()
    assert (P.P_GEAR, P.P_KMAIN, P.P_STEER, P.P_XCG, P.N_PARAMS) == (62, 74, 86, 87, 88)
    assert v[P.P_XCG] == 0.0
    np.testing.assert_allclose(v[P.P_GEAR + 9: P.P_GEAR + 12], [-2.4, 0.0, 0.11], rtol=1e-12)
    assert v[P.P_KMAIN] == 20000.0 and v[P.P_STEER] == math.radians(15.0)


def test_badly_shaped_sections_and_paths_are_refused(tmp_path):
    start = SHIPPED.index("[geometry]")
    end = SHIPPED.index("[aero]")
    text = "geometry = 1\n" + SHIPPED[:start] + SHIPPED[end:]
    with pytest.raises(ValueError, match=r"\[geometry\] in .* must be a table of keys "
                                         r"\(wing_area, span, chord\); got geometry = 1"):
        _load(tmp_path, text)
    with pytest.raises(ValueError, match=r"params file .* is a directory, not a TOML file"):
        load_params(tmp_path)
    with pytest.raises(TypeError, match=r"path must be a file name"):
        load_params(3.0)
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="is not a UTF-8 text file"):
        load_params(tmp_path / "binary.toml")
    with pytest.raises(TypeError, match=r"\[aero\] must be a dict"):
        PARAMS.with_values(aero=0.5)


def test_unusual_but_physical_values_stay_allowed(tmp_path):
    unusual = {"Cmalpha = -2.74": "Cmalpha = 0.3",  # statically unstable
               "Cmq = -38.21": "Cmq = 2.0", "Ixz = 0.0": "Ixz = 10.0",
               "mu_brake = 0.5": "mu_brake = 0.0", "main_damping = 1600.0": "main_damping = 0",
               "mass = 200.0": "mass = 200"}
    text = SHIPPED
    for old, new in unusual.items():
        text = text.replace(old, new)
    p = _load(tmp_path, text)
    assert p["aero"]["Cmalpha"] == 0.3 and p["aero"]["Cmq"] == 2.0 and p.mass == 200.0


def test_the_shipped_file_states_every_keys_range():
    import re

    from aimc.uav.params import OPTIONAL, POINT_RANGES, RANGES, WHEELS

    stated, optional = {}, {}
    for line in SHIPPED.splitlines():
        m = re.match(r"^(# )?(\w+) = ([^#]*)#(.*)$", line)
        if m:
            (optional if m.group(1) else stated)[m.group(2)] = (m.group(3), m.group(4))
    scalars = {k for keys in OPTIONAL.values() for k in keys if k in RANGES}
    assert set(stated) == set(RANGES) - scalars  # every scalar key has its comment
    assert set(optional) == scalars  # the optional ones commented out, with their defaults
    for key, allowed in RANGES.items():
        assert f"in {allowed}" in {**stated, **optional}[key][1], key
    for key in scalars:
        section = next(s for s, keys in OPTIONAL.items() if key in keys)
        assert float(optional[key][0]) == OPTIONAL[section][key] == PARAMS[section][key]
    for axis, allowed in POINT_RANGES.items():
        assert f"{axis} in {allowed}" in SHIPPED
    assert all(f"\n{k} = [" in SHIPPED for k in WHEELS)
    assert "\n# tail = [-2.4, 0.0, 0.11]\n" in SHIPPED
    # and the shipped values lie inside them, away from the ends
    for section in PARAMS.values.values():
        for key, value in section.items():
            if key in RANGES:
                assert value in RANGES[key], key


def test_a_state_without_an_attitude_is_refused():
    from aimc.uav.dynamics import derivatives, quaternion_to_euler, rotation_matrices

    ac = Aircraft(PARAMS, batch=2)
    X = np.tile(LANDING.state, (2, 1))
    X[1, 6:10] = 0.0
    with pytest.raises(ValueError, match=r"state: the attitude quaternion q0..q3 \(columns 6–9\) "
                                         r"of member 1 is \[0.0, 0.0, 0.0, 0.0\] with norm 0"):
        ac.reset(X)
    X[1, 6:10] = [0.3, -0.2, 1.0, 0.0]  # Euler angles where the quaternion belongs
    with pytest.raises(ValueError, match=r"member 1 .* norm 1.063\d*; it must have norm 1 \(within "
                                         r"1e-06; euler_to_quaternion gives one\)"):
        ac.reset(X)
    X[1, 6:10] = [0.0, 0.0, 0.0, 0.0]
    zero = np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"state X: the attitude quaternion q0..q3 .* member 1 "
                                         r".* must have a non-zero norm"):
        derivatives(X, np.zeros((2, 6)), zero, zero, PARAMS.vector())
    X[1, 6:10] = 2 * LANDING.state[6:10]  # non-unit: used as given, as in the RK4 stages
    assert np.all(np.isfinite(derivatives(X, np.zeros((2, 6)), zero, zero, PARAMS.vector())))
    with pytest.raises(ValueError, match=r"C \(commands\) must have shape \(2, 6\)"):
        derivatives(X, np.zeros((1, 6)), zero, zero, PARAMS.vector())
    for f in (quaternion_to_euler, rotation_matrices):
        with pytest.raises(ValueError, match=r"q must be quaternions of finite, non-zero norm"):
            f(np.zeros(4))


@pytest.mark.parametrize(("column", "value", "match"), [
    (X_U, 400.0, r"state: the speed \|\(u, v, w\)\| of member 0 is 400.* at most 340 m/s"),
    (X_Q, -60.0, r"a body rate p, q or r of member 0 is 60; it must be at most 50 rad/s"),
    (X_PD, 1.0, r"the height -pd of member 0 is -1; it must be in \[0, 32000\] m"),
    (X_PD, -40000.0, r"the height -pd of member 0 is 40000"),
    (13, 0.5, r"the elevator deflection of member 0 is 0.5; it must be within its limit "
              r"±0.436332 rad \(\[surfaces\] elevator_limit_deg\)"),
    (16, 1.5, r"the throttle of member 0 is 1.5; it must be in \[0, 1\]"),
])
def test_states_outside_the_envelope_are_refused(column, value, match):
    X = LANDING.state.copy()
    X[column] = value
    with pytest.raises(ValueError, match=match):
        Aircraft(PARAMS).reset(X)


def test_commands_beyond_their_limits_saturate():
    # an elevator, throttle and brake commanded far past their stops act as at the stops
    ground = np.zeros(N_STATE)
    ground[6], ground[X_PD], ground[X_U] = 1.0, -0.5, 10.0
    runs = []
    for cmd in ([1e6, 0, 0, 1e6, 1e6, 1e6], [math.radians(25.0), 0, 0, 1.0, 1.0,
                                              math.radians(15.0)]):
        ac = Aircraft(PARAMS, dt=0.005)
        ac.reset(ground)
        fly(ac, 0.5, np.array(cmd, dtype=float))
        runs.append(ac.X.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    with pytest.raises(TypeError, match="commands must be an array of real numbers"):
        Aircraft(PARAMS).step(["a"] * 6)


def test_aircraft_arguments_are_checked():
    with pytest.raises(ValueError, match=r"dt = 0.2 s is too long for \[surfaces\] elevator_tau "
                                         r"= 0.05 s: RK4 needs dt below 2.5"):
        Aircraft(PARAMS, dt=0.2)
    stiff = PARAMS.with_values(gear={"main_stiffness": 1e9})
    with pytest.raises(ValueError, match=r"dt = 0.01 s is too long for the landing gear's heave "
                                         r"on its struts \(3162 rad/s.*\[gear\] main_stiffness"):
        Aircraft(stiff)
    Aircraft(stiff.with_switches(gear=False))  # no gear, no bounce
    # on its mains and tail skid the lever arm is longer: a damping that the three wheels
    # allow at 10 ms is too much once the tail touches
    damped = PARAMS.with_values(gear={"main_damping": 1e4})
    with pytest.raises(ValueError, match=r"too long for the landing gear's pitch on its main "
                                         r"wheels and tail skid .*\[gear\] main_stiffness, "
                                         r"main_damping, left_main, right_main and tail"):
        Aircraft(damped)
    Aircraft(damped, dt=0.002)
    with pytest.raises(ValueError, match=r"dt must lie in \[1e-06, 1.0\]"):
        Aircraft(PARAMS, dt=1e-9)
    with pytest.raises(TypeError, match="params must be an AircraftParams"):
        Aircraft({"mass": 200.0})
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*63 - 4\]"):
        Aircraft(PARAMS, batch=4, seed=2**63 - 2)
    with pytest.raises(TypeError, match="sensors must be True or False"):
        Aircraft(PARAMS, sensors="no")


def test_the_multi_threaded_builds_compile_and_agree_with_the_serial_ones():
    """Batches of PARALLEL_BATCH and more fly the parallel builds (whose prange index once made
    the row index min(k, last) a float, so that they did not compile)."""
    from aimc.uav.dynamics import integrate, observe_kernel
    from aimc.uav.pitch_gain import _gain_kernel

    N = 8
    rng = np.random.default_rng(3)
    X = np.tile(LANDING.state, (N, 1))
    X[:, X_U: X_W + 1] += rng.normal(0.0, 1.0, (N, 3))
    X[:, X_PD] = -rng.uniform(0.2, 2.0, N)  # some wheels on the runway
    C = np.tile(CMD, (N, 1))
    W, G = np.tile([6.0, 10.0, 0.0], (N, 1)), rng.normal(0.0, 1.0, (N, 3))
    P = Aircraft(PARAMS, batch=N).P
    serial, parallel = X.copy(), X.copy()
    for _ in range(20):
        integrate.serial(serial, C, W, G, P, 0.01, 4, np.zeros((N, 5, N_STATE)))
        integrate.parallel(parallel, C, W, G, P, 0.01, 4, np.zeros((N, 5, N_STATE)))
    np.testing.assert_array_equal(parallel, serial)  # each member's arithmetic is the same
    obs = [np.zeros((N, 7)), np.zeros((N, 7))]
    observe_kernel.serial(serial, W, G, P, obs[0])
    observe_kernel.parallel(serial, W, G, P, obs[1])
    assert np.array_equal(obs[0], obs[1])
    gains = [np.zeros(N), np.zeros(N)]
    V, alpha, h = np.full(N, 45.0), rng.uniform(0.0, 0.1, N), np.full(N, 30.0)
    _gain_kernel.serial(P, V, alpha, h, 5.0, gains[0])
    _gain_kernel.parallel(P, V, alpha, h, 5.0, gains[1])
    assert np.array_equal(gains[0], gains[1])
    from aimc.uav.sensors import ALL_SIGNALS, N_SIGNALS, Sensors, _sample
    sensors = Sensors(PARAMS, seed=5, batch=N)
    true = rng.normal(0.0, 30.0, (N, N_SIGNALS))
    rows = [np.zeros((N_SIGNALS, N)), np.zeros((N_SIGNALS, N))]
    for build, out in zip((_sample.serial, _sample.parallel), rows, strict=True):
        build(true, sensors._seeds, 3, True, sensors.noise, sensors.bias, 20.0, ALL_SIGNALS,
              out)
    assert np.array_equal(rows[0], rows[1], equal_nan=True) and np.isnan(rows[0]).any()
