"""Trim, linearisation and eq. 34 against hand-computed derivatives and the nonlinear model."""

import math

import numpy as np
import pytest
from scipy import linalg

from aimc.uav import Aircraft, linearize, load_params, modes, short_period, stall_speed, trim
from aimc.uav.atmosphere import density
from aimc.uav.dynamics import X_Q, X_U, X_W
from aimc.uav.trim import full_state

PARAMS = load_params()
POINT = trim(PARAMS, 45.0, -math.asin(2.0 / 45.0), 30.0)
LIN = linearize(POINT, PARAMS)


def test_trim_balances_forces_by_hand():
    # Lift + thrust·sinα ≈ W cos γ and the pitching moment (static term on sin α) vanishes at
    # the trim elevator.
    a = PARAMS["aero"]
    g = PARAMS["geometry"]
    qbar_s = 0.5 * density(30.0) * 45.0**2 * g["wing_area"]
    cm = a["Cm0"] + a["Cmalpha"] * math.sin(POINT.alpha) + a["Cmde"] * POINT.elevator
    assert cm == pytest.approx(0.0, abs=1e-9)
    cl = a["CL0"] + a["CLalpha"] * POINT.alpha + a["CLde"] * POINT.elevator
    W = PARAMS.weight
    assert qbar_s * cl == pytest.approx(W * math.cos(POINT.gamma), rel=0.02)


def test_short_period_derivatives_by_hand():
    # ∂q̇/∂α = q̄ S c Cmα cos α / Iyy, ∂q̇/∂q = q̄ S c² Cmq / (2 V Iyy), ∂q̇/∂δe = q̄ S c Cmδe / Iyy
    a, g = PARAMS["aero"], PARAMS["geometry"]
    Iyy = PARAMS.inertia[1, 1]
    qsc = 0.5 * density(30.0) * 45.0**2 * g["wing_area"] * g["chord"]
    sp = short_period(LIN)
    assert sp["A_sp"][1, 0] == pytest.approx(qsc * a["Cmalpha"] * math.cos(POINT.alpha) / Iyy,
                                             rel=1e-6)
    assert sp["A_sp"][1, 1] == pytest.approx(qsc * g["chord"] * a["Cmq"] / (2 * 45.0 * Iyy),
                                             rel=1e-6)
    assert sp["B_sp"][1, 1] == pytest.approx(qsc * a["Cmde"] / Iyy, rel=1e-6)
    np.testing.assert_allclose(sp["H"], np.diag([45.0, 1.0]))
    np.testing.assert_allclose(np.linalg.solve(sp["H"], sp["A"]), sp["A_sp"])


def test_q_over_de_is_the_short_period_models_transfer_function():
    sp = short_period(LIN)
    G = LIN.q_over_de()
    w = np.logspace(-1, 2, 50)
    resp = np.asarray(G(1j * w)).ravel()
    direct = [(np.array([0.0, 1.0]) @ np.linalg.solve(1j * x * np.eye(2) - sp["A_sp"],
                                                      sp["B_sp"][:, 1])) for x in w]
    np.testing.assert_allclose(resp, direct, rtol=1e-10)
    assert np.real(G.dcgain()) < 0  # trailing edge down pitches the nose down
    # above the phugoid the full longitudinal model agrees with the short-period one
    full = np.asarray(LIN.q_over_de("longitudinal")(1j * w)).ravel()
    hi = w > 3.0
    np.testing.assert_allclose(np.abs(full[hi]), np.abs(resp[hi]), rtol=0.1)


def test_linear_model_predicts_small_perturbations_of_the_nonlinear_model():
    # The difference between a perturbed and an unperturbed nonlinear run (which drifts slowly
    # as the air thickens on the descent) against exp(A t) δz of the longitudinal model.
    A, _ = LIN.longitudinal  # x = [V, α, q, θ]
    dz = np.array([0.2, math.radians(0.5), 0.01, 0.0])
    runs = []
    for delta in (np.zeros(4), dz):
        z = POINT.z.copy()
        z[[0, 1, 4, 7]] += delta
        ac = Aircraft(PARAMS.with_switches(gear=False), dt=0.005)
        ac.reset(full_state(z, POINT.ctrl))
        cmd = np.array([POINT.elevator, 0.0, 0.0, POINT.throttle, 0.0, 0.0])
        x = []
        for _ in range(600):  # 3 s: the short period and the start of the phugoid
            ac.step(cmd)
            V = np.linalg.norm(ac.X[0, X_U: X_W + 1])
            x.append([V, math.atan2(ac.X[0, X_W], ac.X[0, X_U]), ac.X[0, X_Q], ac.euler[0, 1]])
        runs.append(np.array(x))
    dx = runs[1] - runs[0]
    t = np.arange(1, 601) * 0.005
    lin = np.array([linalg.expm(A * tk) @ dz for tk in t])
    scale = np.array([dz[0], dz[1], dz[2], dz[1]])  # compare θ against the α perturbation
    err = np.abs(dx - lin) / scale
    assert np.max(err) < 0.05


def test_modes_are_plausible_and_consistent_with_the_eigenvalues():
    m = modes(LIN)
    lon = np.linalg.eigvals(LIN.longitudinal[0])
    assert m["short_period"]["wn"] == pytest.approx(np.max(np.abs(lon)), rel=1e-9)
    assert 4.0 < m["short_period"]["wn"] < 12.0 and 0.3 < m["short_period"]["zeta"] < 0.8
    assert 0.1 < m["phugoid"]["wn"] < 0.5 and m["phugoid"]["zeta"] < 0.2
    # Lanchester's phugoid estimate ωp ≈ √2 g / V
    assert m["phugoid"]["wn"] == pytest.approx(math.sqrt(2) * 9.80665 / 45.0, rel=0.15)
    assert 1.0 < m["dutch_roll"]["wn"] < 5.0 and m["dutch_roll"]["zeta"] > 0.05
    assert 0.05 < m["roll"]["tau"] < 0.5
    assert abs(m["spiral"]["tau"]) > 10.0  # slow either way


def test_stall_speed_and_trim_refusals():
    vs, clmax, _ = stall_speed(PARAMS)
    assert vs == pytest.approx(math.sqrt(2 * PARAMS.weight / (1.225 * 3.11 * clmax)), rel=1e-3)
    with pytest.raises(ValueError, match="stall speed"):
        trim(PARAMS, 0.9 * vs, 0.0, 0.0)
    with pytest.raises(ValueError, match="even idle"):
        trim(PARAMS, 45.0, math.radians(-15.0), 30.0)
    with pytest.raises(ValueError, match="full power"):
        trim(PARAMS, 45.0, math.radians(20.0), 30.0)
    with pytest.raises(ValueError, match="airspeed must be > 0"):
        trim(PARAMS, -1.0)


def _beard_mclain_cl(alpha, a):
    """CL of Beard & McLain's stall blend (Small Unmanned Aircraft, eq. 4.9), written out."""
    M, a0 = a["stall_sharpness"], math.radians(a["alpha_stall_deg"])
    sigma = ((1 + math.exp(-M * (alpha - a0)) + math.exp(M * (alpha + a0)))
             / ((1 + math.exp(-M * (alpha - a0))) * (1 + math.exp(M * (alpha + a0)))))
    flat = 2 * math.copysign(1.0, alpha) * math.sin(alpha) ** 2 * math.cos(alpha)
    return (1 - sigma) * (a["CL0"] + a["CLalpha"] * alpha) + sigma * flat


@pytest.mark.parametrize("changes", [{}, {"alpha_stall_deg": 50.0, "CLalpha": 2.0},
                                     {"alpha_stall_deg": 75.0, "CLalpha": 1.0,
                                      "stall_sharpness": 20.0}])
def test_stall_is_the_maximum_of_the_lift_curve_wherever_it_lies(changes):
    from scipy import optimize

    params = PARAMS.with_values(aero=changes)
    a = params["aero"]
    vs, clmax, alpha = stall_speed(params)
    best = optimize.minimize_scalar(lambda x: -_beard_mclain_cl(x, a),
                                    bounds=(alpha - 0.01, alpha + 0.01), method="bounded",
                                    options={"xatol": 1e-10})
    assert alpha == pytest.approx(best.x, abs=math.radians(0.01))
    assert clmax == pytest.approx(-best.fun, rel=1e-6)
    # a maximum of the whole curve up to there, not the edge of a search window
    grid = np.linspace(0.0, alpha, 2000)
    assert max(_beard_mclain_cl(x, a) for x in grid) <= -best.fun * (1 + 1e-12)
    assert vs == pytest.approx(math.sqrt(2 * params.weight / (1.225 * 3.11 * clmax)), rel=1e-4)
    if changes:
        assert math.degrees(alpha) > 40.0  # beyond the old 40° window


def test_stall_search_refuses_a_lift_curve_without_a_maximum():
    rising = PARAMS.with_values(aero={"alpha_stall_deg": 30.0, "stall_sharpness": 0.5,
                                      "CLalpha": 20.0})
    with pytest.raises(ValueError, match=r"rises all the way to α = 90° .* no maximum inside; "
                                         r"check \[aero\] CL0 = .*stall_sharpness = 0.5"):
        stall_speed(rising)
    stalled = PARAMS.with_values(aero={"alpha_stall_deg": 2.0, "stall_sharpness": 100.0,
                                       "CLalpha": 0.1, "CL0": 2.0})
    with pytest.raises(ValueError, match=r"falls from α = 0 .* stalled at zero incidence"):
        stall_speed(stalled)
    with pytest.raises(ValueError, match="falls from α = 0"):
        trim(stalled, 45.0)


def test_a_tiny_elevator_limit_is_named_in_the_trim_failure():
    for limit in (0.5, 2.0, 5.0):  # below the 2.9° of the solver's usual start, and above
        small = PARAMS.with_values(surfaces={"elevator_limit_deg": limit})
        with pytest.raises(ValueError, match=(
                rf"no trim at 45 m/s, γ = -2.55°, altitude 30 m: the aircraft cannot trim "
                rf"there with \[surfaces\] elevator_limit_deg = {limit:g}°: it needs "
                rf"δe = -7.6°")):
            trim(small, 45.0, -math.asin(2.0 / 45.0), 30.0)
    # where the elevator the condition needs is inside the limit it trims
    small = PARAMS.with_values(surfaces={"elevator_limit_deg": 2.0})
    fast = trim(small, 62.0, math.radians(-3.0), 30.0)
    assert abs(fast.elevator) < math.radians(2.0)
    assert fast.residual < 1e-6


def test_trim_failures_name_the_condition_and_the_cause():
    cases = [
        ((45.0, 0.0, 32000.0), r"altitude 32000 m: the stall speed at 32000 m is 278.8 m/s"),
        ((125.0, 0.0, 0.0), r"no thrust at or above \[propulsion\] zero_thrust_speed = 120"),
        ((119.0, 0.0, 0.0), r"needs throttle above 5 .*\[propulsion\] static_thrust"),
        ((30.0, 0.0, 0.0), r"30 m/s, γ = 0.00°, altitude 0 m: the aircraft cannot trim there "
                           r"with \[surfaces\] elevator_limit_deg = 25°: it needs δe = -27.5°"),
        ((29.5, 0.0, 0.0), r"near the stall .* beyond \[surfaces\] elevator_limit_deg = 25°; "
                           r"fly faster"),
    ]
    for (v, gamma, h), match in cases:
        with pytest.raises(ValueError, match=match):
            trim(PARAMS, v, gamma, h)
    weak = PARAMS.with_values(propulsion={"static_thrust": 1e-9})
    with pytest.raises(ValueError, match=r"the whole throttle range changes the acceleration by "
                                         r"only .*\[propulsion\] static_thrust = 1e-09 N"):
        trim(weak, 45.0)
    with pytest.raises(ValueError, match=r"airspeed must be at most 340 m/s"):
        trim(PARAMS, 400.0)
    with pytest.raises(ValueError, match=r"gamma must lie in"):
        trim(PARAMS, 45.0, 1.0)
    with pytest.raises(TypeError, match="params must be an AircraftParams"):
        trim("uav200.toml", 45.0)


def test_linearize_checks_its_arguments():
    with pytest.raises(TypeError, match="point must be a TrimPoint"):
        linearize(POINT.state, PARAMS)
    with pytest.raises(ValueError, match=r"rel_step must lie in \(0.0, 0.01\]"):
        linearize(POINT, PARAMS, rel_step=0.0)
    strong = PARAMS.with_values(propulsion={"static_thrust": 30000.0, "zero_thrust_speed": 600.0})
    top = trim(strong, 300.0, 0.0, 32000.0)
    assert np.all(np.isfinite(linearize(top, strong).A))  # at the top of the atmosphere


def test_an_elevator_limit_that_is_zero_in_radians_is_refused_by_trim():
    # 5e-324° is a valid float > 0 in degrees but underflows to 0 rad: no elevator travel
    p = load_params().with_values(surfaces={"elevator_limit_deg": 5e-324})
    with pytest.raises(ValueError, match=r"no trim at .* elevator_limit_deg = 4.94066e-324° "
                                         r"leaves the elevator no travel"):
        trim(p, 45.0, -0.03, 30.0)
