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
