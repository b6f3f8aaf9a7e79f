"""Nonlinear 6-DOF fixed-wing dynamics: flat earth, NED, quaternion attitude, RK4, batch axis.

State of each aircraft (17 numbers, the ``X_*`` indices)::

    position NED (m), ground-relative velocity in body axes u, v, w (m/s), attitude quaternion
    q0..q3 (body to NED, scalar first), body rates p, q, r (rad/s), surface deflections
    δe, δa, δr (rad) and throttle δT (0–1)

Commands (``C_*``): δe, δa, δr, δT, the wheel brake (0–1) and the nose-wheel steering angle
(rad, limited by the parameter file); a command beyond its limit saturates there, as the
actuator would. The air moves with the wind in NED plus a gust in body axes, both held over a
step.

Forces and moments, in body axes:

* aerodynamics (Beard & McLain, *Small Unmanned Aircraft*, §4.2): lift and the drag polar
  ``CD0 + CL_lin²/(π e AR)`` blended into flat-plate lift and drag past stall, side force, roll,
  pitch and yaw moments with the derivatives of the parameter file (the static ones on sin α
  and sin β, which keeps them bounded when a roll-out at walking pace sees the wind from the
  side or behind);
* thrust along body x, ``δT T0 (ρ/ρ0) max(0, 1 − u_air/V0)``;
* gravity; and
* the landing gear: at each contact point a spring-damper normal force ``k δ + c δ̇`` (never
  pulling), rolling and braking friction along the wheel's heading (the nose wheel's turned by
  the steering command) and side friction across it, each ``μ F_n v/√(v² + v_s²)`` (Coulomb,
  smoothed below the slip speed v_s); and at the tail-strike point (``[gear] tail``), a skid:
  the main gear's spring and damper, no steering and no brake, and side friction
  ``μ_side F_n v/√(|v|² + v_s²)`` against the skid's sliding velocity v in the ground plane,
  whichever way it slides. The tail's force is added after the wheels' and only while it
  touches, so a flight that never strikes its tail computes exactly what a model without it
  would;

with the rigid-body equations ``m(v̇ + ω × v) = F``, ``I ω̇ + ω × Iω = M`` and the quaternion
kinematics ``q̇ = ½ q ⊗ (0, ω)``. Surfaces follow their commands through a first-order lag with
rate and position limits. The compiled kernels work on the whole batch; the quaternion is
renormalised after each RK4 step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .._jit import kernel
from .atmosphere import G0, RHO0, density_fast
from .params import (
    N_PARAMS,
    P_AERO_ON,
    P_AR,
    P_ASTALL,
    P_B,
    P_C,
    P_CD0,
    P_CDDE,
    P_CDQ,
    P_CL0,
    P_CLA,
    P_CLDE,
    P_CLL0,
    P_CLLB,
    P_CLLDA,
    P_CLLDR,
    P_CLLP,
    P_CLLR,
    P_CLQ,
    P_CM0,
    P_CMA,
    P_CMAIN,
    P_CMDE,
    P_CMQ,
    P_CN0,
    P_CNB,
    P_CNDA,
    P_CNDR,
    P_CNOSE,
    P_CNP,
    P_CNR,
    P_CY0,
    P_CYB,
    P_CYDA,
    P_CYDR,
    P_CYP,
    P_CYR,
    P_E,
    P_GEAR,
    P_GEAR_ON,
    P_GRAVITY,
    P_IINV,
    P_IXX,
    P_IXZ,
    P_IYY,
    P_IZZ,
    P_KMAIN,
    P_KNOSE,
    P_LIM,
    P_MASS,
    P_MSTALL,
    P_MU_BRAKE,
    P_MU_ROLL,
    P_MU_SIDE,
    P_RATE,
    P_S,
    P_SLIP,
    P_STEER,
    P_T0,
    P_TAU,
    P_TAU_T,
    P_THRUST_ON,
    P_VMAX,
    P_XCG,
)

G = G0
#: Columns of the state.
(X_PN, X_PE, X_PD, X_U, X_V, X_W, X_Q0, X_Q1, X_Q2, X_Q3, X_P, X_Q, X_R, X_ELEVATOR, X_AILERON,
 X_RUDDER, X_THROTTLE) = range(17)
N_STATE = 17
#: Columns of the commands: surfaces (rad), throttle (0–1), wheel brake (0–1), nose-wheel
#: steering (rad).
(C_ELEVATOR, C_AILERON, C_RUDDER, C_THROTTLE, C_BRAKE, C_NOSE_STEER) = range(6)
N_CMD = 6
#: Columns of :func:`observe_kernel`'s output: airspeed (m/s), weight on wheels (0/1), height of
#: the lowest wheel above the runway (m), velocity relative to the air in body axes (m/s),
#: height of the tail-strike point above the runway (m). The wheels are points 0–2 of the gear;
#: the tail is not a wheel: its contact is neither weight on wheels nor the lowest wheel.
(O_AIRSPEED, O_WOW, O_WHEEL_HEIGHT, O_U_AIR, O_V_AIR, O_W_AIR, O_TAIL_HEIGHT) = range(7)
N_OBS = 7
#: Contact points of the landing gear in the parameter vector: nose, left main, right main
#: (the wheels, the first :data:`N_WHEELS`), then the tail (index :data:`TAIL`).
N_GEAR = 4
N_WHEELS = 3
TAIL = 3
#: Below this airspeed (m/s) the aerodynamic angles are not defined and aerodynamics is off.
MIN_AIRSPEED = 0.5
#: The fastest speed (m/s) a state or trim may have: the aerodynamics are incompressible, and
#: at the speed of sound at sea level they mean nothing.
MAX_SPEED = 340.0
#: The fastest body rate (rad/s, about any axis) a state may have: eight turns a second.
MAX_RATE = 50.0


@njit(cache=True, inline="always")
def dcm(q0, q1, q2, q3):
    """Rotation matrix body → NED of a unit quaternion, as 9 numbers row by row."""
    return (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 - q0 * q3),
            2.0 * (q1 * q3 + q0 * q2),
            2.0 * (q1 * q2 + q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3,
            2.0 * (q2 * q3 - q0 * q1),
            2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1),
            q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3)


@njit(cache=True, inline="always")
def air_velocity(u, v, w, r00, r01, r02, r10, r11, r12, r20, r21, r22, wn, we, wd, gu, gv, gw):
    """Velocity relative to the air in body axes: v_body − Rᵀ wind_NED − gust_body."""
    ur = u - (r00 * wn + r10 * we + r20 * wd) - gu
    vr = v - (r01 * wn + r11 * we + r21 * wd) - gv
    wr = w - (r02 * wn + r12 * we + r22 * wd) - gw
    return ur, vr, wr


@njit(cache=True, inline="always")
def air_angles(ur, vr, wr):
    """Airspeed and angle of attack from the air-relative velocity."""
    va = math.sqrt(ur * ur + vr * vr + wr * wr)
    if va < MIN_AIRSPEED:
        return va, 0.0
    return va, math.atan2(wr, ur)


@njit(cache=True, inline="always")
def lift_drag(alpha, sa, ca, P, c0):
    """CL with Beard & McLain's stall blend, and CD blended the same way from the polar into
    flat-plate drag ``CD0 + 2 sin²α`` (sa, ca: sin α, cos α).

    Below stall σ is below 1e-3 and the polar holds; past it (and in the reversed flow of a
    tailwind on the ground, α near ±180°) lift and drag stay those of a flat plate instead of
    growing with α². The blend is σ = (1 + e1 + e2)/((1 + e1)(1 + e2)) with e1 = exp(−M(α − α0)) and
    e2 = exp(M(α + α0)), computed from the single exponential E = exp(Mα): e1 = c0/E, e2 = c0 E,
    c0 = exp(M α0) (:func:`stall_constant`).
    """
    M = P[P_MSTALL]
    E = math.exp(min(max(M * alpha, -300.0), 300.0))
    e1 = c0 / E
    e2 = c0 * E
    sigma = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))
    cl_lin = P[P_CL0] + P[P_CLA] * alpha
    plate = 2.0 * math.copysign(1.0, alpha) * sa * sa * ca
    cl = (1.0 - sigma) * cl_lin + sigma * plate
    polar = cl_lin * cl_lin / (math.pi * P[P_E] * P[P_AR])
    cd = P[P_CD0] + (1.0 - sigma) * polar + sigma * 2.0 * sa * sa
    return cl, cd


@njit(cache=True)
def stall_constant(P):
    """c0 = e^(M α0) of :func:`lift_drag`."""
    return math.exp(P[P_MSTALL] * P[P_ASTALL])


@njit(cache=True, inline="always")
def _lag(cmd, pos, limit, rate, inv_tau):
    """Surface rate: toward the clipped command with time constant 1/inv_tau, rate-limited."""
    target = min(max(cmd, -limit), limit)
    return min(max((target - pos) * inv_tau, -rate), rate)


@njit(cache=True, inline="always")
def _constants(P):
    """What the model reads from a parameter vector, once per aircraft and call of
    :func:`integrate`:
    mass m and 1/m, wing area S, span b and chord c, the inertias Ixx, Iyy, Izz, Ixz, gravity
    (m/s², 0 when switched off), the aerodynamics, thrust and gear switches, the stall blend's
    c0, the inverse time constants of elevator, aileron, rudder and engine, the thrust per
    density T0/ρ0, 1/V0, the wheels' slip speed squared and the nose-wheel steering limit."""
    m = P[P_MASS]
    inv_m = 1.0 / m
    S, b, c = P[P_S], P[P_B], P[P_C]
    ixx, iyy, izz, ixz = P[P_IXX], P[P_IYY], P[P_IZZ], P[P_IXZ]
    gravity = G * P[P_GRAVITY]
    aero_on, thrust_on, gear_on = P[P_AERO_ON], P[P_THRUST_ON], P[P_GEAR_ON]
    c0 = stall_constant(P)
    inv_tau_e, inv_tau_a = 1.0 / P[P_TAU], 1.0 / P[P_TAU + 1]
    inv_tau_r, inv_tau_t = 1.0 / P[P_TAU + 2], 1.0 / P[P_TAU_T]
    thrust_k = P[P_T0] / RHO0
    inv_vmax = 1.0 / P[P_VMAX]
    slip2 = P[P_SLIP] * P[P_SLIP]
    steer_limit = P[P_STEER]
    return (m, inv_m, S, b, c, ixx, iyy, izz, ixz, gravity, aero_on, thrust_on, gear_on, c0,
            inv_tau_e, inv_tau_a, inv_tau_r, inv_tau_t, thrust_k, inv_vmax, slip2, steer_limit)


@njit(cache=True, inline="always")
def _stage_state(X, K, k, s, h):
    """K[k, 4] = the state at which RK4 stage s evaluates the model (X itself for s = 0)."""
    if s == 0:
        for j in range(N_STATE):
            K[k, 4, j] = X[k, j]
    else:
        hs = (0.5 if s < 3 else 1.0) * h
        for j in range(N_STATE):
            K[k, 4, j] = X[k, j] + hs * K[k, s - 1, j]


@njit(cache=True, inline="always")
def _aerodynamics(P, S, b, c, c0, rho, ur, vr, wr, va, alpha, p, q, r, de, da, dr):
    """Aerodynamic force (N) and moment (N m, about the centre of gravity, ``P_XCG`` behind the
    parameter file's reference point) in body axes (Beard & McLain §4.2) at density rho,
    air-relative velocity (ur, vr, wr) of speed va ≥ :data:`MIN_AIRSPEED` and angle of attack
    alpha, body rates p, q, r and surfaces δe, δa, δr.

    The static terms use sin α and sin β: the linear derivatives for small angles, bounded in
    the crosswinds and tailwinds of a roll-out at walking pace.
    """
    qbar = 0.5 * rho * va * va
    hxz = math.sqrt(ur * ur + wr * wr)
    inv_h = 1.0 / hxz if hxz > 0.0 else 0.0
    ca, sa = (ur * inv_h, wr * inv_h) if hxz > 0.0 else (1.0, 0.0)
    cl, cd = lift_drag(alpha, sa, ca, P, c0)
    half_inv_va = 0.5 / va
    cq = c * q * half_inv_va
    bp = b * p * half_inv_va
    br = b * r * half_inv_va
    cx = -cd * ca + cl * sa
    cxq = -P[P_CDQ] * ca + P[P_CLQ] * sa
    cxde = -P[P_CDDE] * ca + P[P_CLDE] * sa
    cz = -cd * sa - cl * ca
    czq = -P[P_CDQ] * sa - P[P_CLQ] * ca
    czde = -P[P_CDDE] * sa - P[P_CLDE] * ca
    qs = qbar * S
    sb = vr / va
    fx = qs * (cx + cxq * cq + cxde * de)
    fy = qs * (P[P_CY0] + P[P_CYB] * sb + P[P_CYP] * bp + P[P_CYR] * br + P[P_CYDA] * da
               + P[P_CYDR] * dr)
    fz = qs * (cz + czq * cq + czde * de)
    mx = qs * b * (P[P_CLL0] + P[P_CLLB] * sb + P[P_CLLP] * bp + P[P_CLLR] * br
                   + P[P_CLLDA] * da + P[P_CLLDR] * dr)
    my = qs * c * (P[P_CM0] + P[P_CMA] * sa + P[P_CMQ] * cq + P[P_CMDE] * de)
    mz = qs * b * (P[P_CN0] + P[P_CNB] * sb + P[P_CNP] * bp + P[P_CNR] * br + P[P_CNDA] * da
                   + P[P_CNDR] * dr)
    # moments about a centre of gravity d = P_XCG behind the reference point: + r × F with
    # r = (d, 0, 0) from the centre of gravity to the point where the force acts
    d = P[P_XCG]
    if d != 0.0:
        my -= d * fz
        mz += d * fy
    return fx, fy, fz, mx, my, mz


@njit(cache=True, inline="always")
def _contact_velocity(R, rx, ry, rz, u, v, w, p, q, r):
    """NED velocity (m/s) of the body point (rx, ry, rz) (m) of an aircraft with rotation R
    (:func:`dcm`), body velocity (u, v, w) and rates (p, q, r): v + ω × r, then R (v + ω × r)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    vcx = u + q * rz - r * ry
    vcy = v + r * rx - p * rz
    vcz = w + p * ry - q * rx
    return (r00 * vcx + r01 * vcy + r02 * vcz, r10 * vcx + r11 * vcy + r12 * vcz,
            r20 * vcx + r21 * vcy + r22 * vcz)


@njit(cache=True, inline="always")
def _body_load(R, rx, ry, rz, fn, fe, fd):
    """Force (N) and moment (N m) in body axes of the NED force (fn, fe, fd) acting at the body
    point (rx, ry, rz): F = Rᵀ F_NED and r × F."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    gx = r00 * fn + r10 * fe + r20 * fd
    gy = r01 * fn + r11 * fe + r21 * fd
    gz = r02 * fn + r12 * fe + r22 * fd
    return gx, gy, gz, ry * gz - rz * gy, rz * gx - rx * gz, rx * gy - ry * gx


@njit(cache=True, inline="always")
def _wheel(P, C, k, i, rx, ry, rz, depth, R, u, v, w, p, q, r, cx_h, cy_h, steer_limit, slip2):
    """Force (N) and moment (N m) in body axes of landing-gear leg i (0 the nose wheel, 1 and 2
    the mains) at (rx, ry, rz) (m, body axes), ``depth`` > 0 (m) into the runway, for aircraft
    k under commands C (brake, nose-wheel steering), rotation R (:func:`dcm`), velocity
    (u, v, w), rates (p, q, r) and heading (cx_h, cy_h) on the ground."""
    vn, ve, vd = _contact_velocity(R, rx, ry, rz, u, v, w, p, q, r)
    k_s, c_s = (P[P_KNOSE], P[P_CNOSE]) if i == 0 else (P[P_KMAIN], P[P_CMAIN])
    fn = max(0.0, k_s * depth + c_s * vd)
    wx, wy = cx_h, cy_h  # the wheel's rolling direction on the ground
    if i == 0:
        st = min(max(C[k, C_NOSE_STEER], -steer_limit), steer_limit)
        cs, sn = math.cos(st), math.sin(st)
        wx, wy = cs * cx_h - sn * cy_h, sn * cx_h + cs * cy_h
    v_roll = vn * wx + ve * wy
    v_side = -vn * wy + ve * wx
    brake = min(max(C[k, C_BRAKE], 0.0), 1.0)
    mu_x = P[P_MU_ROLL] + (P[P_MU_BRAKE] * brake if i > 0 else 0.0)
    f_roll = -mu_x * fn * v_roll / math.sqrt(v_roll * v_roll + slip2)
    f_side = -P[P_MU_SIDE] * fn * v_side / math.sqrt(v_side * v_side + slip2)
    return _body_load(R, rx, ry, rz, f_roll * wx - f_side * wy, f_roll * wy + f_side * wx, -fn)


@njit(cache=True, inline="always")
def _skid(P, rx, ry, rz, depth, R, u, v, w, p, q, r, slip2):
    """Force (N) and moment (N m) in body axes of the tail skid at (rx, ry, rz) (m, body axes),
    ``depth`` > 0 (m) into the runway: the main gear's spring and damper, and side friction
    against the sliding velocity in the ground plane, ``−μ_side F_n v/√(|v|² + v_s²)``."""
    vn, ve, vd = _contact_velocity(R, rx, ry, rz, u, v, w, p, q, r)
    fn = max(0.0, P[P_KMAIN] * depth + P[P_CMAIN] * vd)
    f = -P[P_MU_SIDE] * fn / math.sqrt(vn * vn + ve * ve + slip2)
    return _body_load(R, rx, ry, rz, f * vn, f * ve, -fn)


@njit(cache=True, inline="always")
def _gear(P, C, k, pd, R, u, v, w, p, q, r, steer_limit, slip2, fx, fy, fz, mx, my, mz):
    """(fx, fy, fz, mx, my, mz) plus the force and moment of every wheel on the ground
    (:func:`_wheel`), then of the tail skid if it touches (:func:`_skid`), the centre of
    gravity at depth pd (m, NED down)."""
    r00, _, _, r10, _, _, r20, r21, r22 = R
    hn = math.hypot(r00, r10)
    cx_h, cy_h = (r00 / hn, r10 / hn) if hn > 0.0 else (1.0, 0.0)
    for i in range(N_GEAR):  # the wheels, then the tail skid
        rx, ry, rz = P[P_GEAR + 3 * i], P[P_GEAR + 3 * i + 1], P[P_GEAR + 3 * i + 2]
        depth = pd + r20 * rx + r21 * ry + r22 * rz
        if depth <= 0.0:
            continue
        if i < N_WHEELS:
            gx, gy, gz, lx, ly, lz = _wheel(P, C, k, i, rx, ry, rz, depth, R, u, v, w, p, q,
                                            r, cx_h, cy_h, steer_limit, slip2)
        else:
            gx, gy, gz, lx, ly, lz = _skid(P, rx, ry, rz, depth, R, u, v, w, p, q, r, slip2)
        fx += gx
        fy += gy
        fz += gz
        mx += lx
        my += ly
        mz += lz
    return fx, fy, fz, mx, my, mz


@njit(cache=True, inline="always")
def _rigid_body(K, k, s, P, u, v, w, q0, q1, q2, q3, p, q, r, R, F, M, inv_m, inertia):
    """K[k, s, X_PN … X_R]: the rigid body's kinematics and dynamics, ṗ_NED = R v,
    m(v̇ + ω × v) = F, q̇ = ½ q ⊗ (0, ω), I ω̇ + ω × Iω = M, under force F (N) and moment M
    (N m) in body axes; ``inertia`` = (Ixx, Iyy, Izz, Ixz)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    fx, fy, fz = F
    mx, my, mz = M
    ixx, iyy, izz, ixz = inertia
    K[k, s, X_PN] = r00 * u + r01 * v + r02 * w
    K[k, s, X_PE] = r10 * u + r11 * v + r12 * w
    K[k, s, X_PD] = r20 * u + r21 * v + r22 * w
    K[k, s, X_U] = r * v - q * w + fx * inv_m
    K[k, s, X_V] = p * w - r * u + fy * inv_m
    K[k, s, X_W] = q * u - p * v + fz * inv_m
    K[k, s, X_Q0] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    K[k, s, X_Q1] = 0.5 * (q0 * p + q2 * r - q3 * q)
    K[k, s, X_Q2] = 0.5 * (q0 * q - q1 * r + q3 * p)
    K[k, s, X_Q3] = 0.5 * (q0 * r + q1 * q - q2 * p)
    # I ω̇ = M − ω × I ω
    hx = ixx * p - ixz * r
    hy = iyy * q
    hz = izz * r - ixz * p
    ex = mx - (q * hz - r * hy)
    ey = my - (r * hx - p * hz)
    ez = mz - (p * hy - q * hx)
    K[k, s, X_P] = P[P_IINV] * ex + P[P_IINV + 1] * ey + P[P_IINV + 2] * ez
    K[k, s, X_Q] = P[P_IINV + 3] * ex + P[P_IINV + 4] * ey + P[P_IINV + 5] * ez
    K[k, s, X_R] = P[P_IINV + 6] * ex + P[P_IINV + 7] * ey + P[P_IINV + 8] * ez


@njit(cache=True, inline="always")
def _surfaces(K, k, s, C, P, de, da, dr, thr, inv_tau_e, inv_tau_a, inv_tau_r, inv_tau_t):
    """K[k, s, X_ELEVATOR … X_THROTTLE]: the surfaces and the engine following their commands
    (:func:`_lag`; the throttle without rate limit)."""
    K[k, s, X_ELEVATOR] = _lag(C[k, C_ELEVATOR], de, P[P_LIM], P[P_RATE], inv_tau_e)
    K[k, s, X_AILERON] = _lag(C[k, C_AILERON], da, P[P_LIM + 1], P[P_RATE + 1], inv_tau_a)
    K[k, s, X_RUDDER] = _lag(C[k, C_RUDDER], dr, P[P_LIM + 2], P[P_RATE + 2], inv_tau_r)
    K[k, s, X_THROTTLE] = (min(max(C[k, C_THROTTLE], 0.0), 1.0) - thr) * inv_tau_t


@njit(cache=True, inline="always")
def _rk4_update(X, K, k, h):
    """X[k] += h/6 (k1 + 2 k2 + 2 k3 + k4), then the quaternion renormalised."""
    for j in range(N_STATE):
        X[k, j] += h / 6.0 * (K[k, 0, j] + 2.0 * K[k, 1, j] + 2.0 * K[k, 2, j] + K[k, 3, j])
    n = math.sqrt(X[k, X_Q0] ** 2 + X[k, X_Q1] ** 2 + X[k, X_Q2] ** 2 + X[k, X_Q3] ** 2)
    for j in range(X_Q0, X_Q3 + 1):
        X[k, j] /= n


@kernel
def integrate(X, C, W, Gust, PP, h, stages, K):
    """The model ẋ = f(x, command, wind, gust) for every aircraft, in one pass per aircraft.

    ``stages = 1``: K[:, 0] = f(X) (X unchanged). ``stages = 4``: one classical RK4 step of
    length h, in place, with the quaternion renormalised; the density is evaluated at the start
    of the step and held (it changes by less than 1e-5 relative over 10 ms of a descent).
    K (N, 5, 17) holds the stage derivatives and, in K[:, 4], the stage state; every stage of
    an aircraft stays in cache. Each stage sums gravity, :func:`_aerodynamics`, thrust and
    :func:`_gear` into the body-axis force and moment, then writes :func:`_rigid_body` and
    :func:`_surfaces`; the helpers are compiled into this one loop. PP (M, N_PARAMS) holds
    the parameter vectors: one row for every aircraft (M = 1) or one per aircraft (M = N).
    """
    for k in prange(X.shape[0]):
        P = PP[k] if PP.shape[0] > 1 else PP[0]
        (m, inv_m, S, b, c, ixx, iyy, izz, ixz, gravity, aero_on, thrust_on, gear_on, c0,
         inv_tau_e, inv_tau_a, inv_tau_r, inv_tau_t, thrust_k, inv_vmax, slip2,
         steer_limit) = _constants(P)
        rho = density_fast(-X[k, X_PD])
        for s in range(stages):
            _stage_state(X, K, k, s, h)
            u, v, w = K[k, 4, X_U], K[k, 4, X_V], K[k, 4, X_W]
            q0, q1, q2, q3 = K[k, 4, X_Q0], K[k, 4, X_Q1], K[k, 4, X_Q2], K[k, 4, X_Q3]
            p, q, r = K[k, 4, X_P], K[k, 4, X_Q], K[k, 4, X_R]
            de, da, dr = K[k, 4, X_ELEVATOR], K[k, 4, X_AILERON], K[k, 4, X_RUDDER]
            thr = K[k, 4, X_THROTTLE]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm(q0, q1, q2, q3)
            R = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
            ur, vr, wr = air_velocity(u, v, w, r00, r01, r02, r10, r11, r12, r20, r21, r22,
                                      W[k, 0], W[k, 1], W[k, 2], Gust[k, 0], Gust[k, 1],
                                      Gust[k, 2])
            va, alpha = air_angles(ur, vr, wr)
            fx = m * gravity * r20
            fy = m * gravity * r21
            fz = m * gravity * r22
            mx = 0.0
            my = 0.0
            mz = 0.0
            if aero_on > 0.0 and va >= MIN_AIRSPEED:
                ax, ay, az, lx, ly, lz = _aerodynamics(P, S, b, c, c0, rho, ur, vr, wr, va,
                                                       alpha, p, q, r, de, da, dr)
                fx += ax
                fy += ay
                fz += az
                mx += lx
                my += ly
                mz += lz
            if thrust_on > 0.0:  # δT T0 (ρ/ρ0) max(0, 1 − u_air/V0) along body x
                fx += thr * thrust_k * rho * max(0.0, 1.0 - ur * inv_vmax)
            if gear_on > 0.0:
                fx, fy, fz, mx, my, mz = _gear(P, C, k, K[k, 4, X_PD], R, u, v, w, p, q, r,
                                               steer_limit, slip2, fx, fy, fz, mx, my, mz)
            _rigid_body(K, k, s, P, u, v, w, q0, q1, q2, q3, p, q, r, R, (fx, fy, fz),
                        (mx, my, mz), inv_m, (ixx, iyy, izz, ixz))
            _surfaces(K, k, s, C, P, de, da, dr, thr, inv_tau_e, inv_tau_a, inv_tau_r,
                      inv_tau_t)
        if stages == 4:
            _rk4_update(X, K, k, h)


def _batch_array(name: str, value, N: int | None, columns: int) -> np.ndarray:
    """``value`` as a finite C-contiguous float array of shape (N, columns)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers; got {value!r}") from None
    if arr.ndim != 2 or arr.shape[1] != columns or (N is not None and arr.shape[0] != N):
        rows = "N" if N is None else str(N)
        raise ValueError(f"{name} must have shape ({rows}, {columns}); got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        k, j = (int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name} must be finite; member {k}, column {j} is {arr[k, j]}")
    return np.ascontiguousarray(arr)


def check_quaternions(name: str, X: np.ndarray, tolerance: float | None = None) -> None:
    """Refuse states X (N, 17) whose quaternion q0..q3 has zero norm (or, with a
    ``tolerance``, a norm further than that from 1), naming ``name`` and the entries."""
    q = X[:, X_Q0: X_Q3 + 1]
    with np.errstate(over="ignore"):
        norm = np.sqrt(np.sum(q * q, axis=1))
    bad = ~(norm > 1e-12) if tolerance is None else ~(np.abs(norm - 1.0) <= tolerance)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        need = ("a non-zero norm" if tolerance is None else
                f"norm 1 (within {tolerance:g}; euler_to_quaternion gives one)")
        raise ValueError(f"{name}: the attitude quaternion q0..q3 (columns {X_Q0}–{X_Q3}) of "
                         f"member {k} is {q[k].tolist()} with norm {norm[k]:.6g}; it must have "
                         f"{need}")


def derivatives(X, C, W, Gust, P) -> np.ndarray:
    """ẋ (N, 17) at states X (N, 17) under commands C (N, 6), wind W and gusts (N, 3), all
    finite; P the parameter vector (:meth:`AircraftParams.vector`), or one per state (N, N_PARAMS).

    The quaternion of each state is used as given, as the stages of RK4 use theirs (a
    non-unit one scales the rotation matrix by its squared norm); one of zero norm, which is
    no attitude, is refused.

    Raises
    ------
    ValueError
        For a wrong shape, a non-finite entry or a zero quaternion (naming the argument, the
        member and the entries), or a state so far outside the envelope that its derivative
        overflows.
    """
    X = _batch_array("X (state)", X, None, N_STATE)
    N = X.shape[0]
    C = _batch_array("C (commands)", C, N, N_CMD)
    W = _batch_array("W (wind)", W, N, 3)
    Gust = _batch_array("Gust", Gust, N, 3)
    P = np.ascontiguousarray(P, dtype=float)
    if P.shape not in ((N_PARAMS,), (N, N_PARAMS)):
        raise ValueError(f"P must be a parameter vector of {N_PARAMS} numbers "
                         f"(AircraftParams.vector()) or one per state, ({N}, {N_PARAMS}); got "
                         f"shape {P.shape}")
    check_quaternions("state X", X)
    K = np.zeros((N, 5, N_STATE))
    integrate(X, C, W, Gust, np.atleast_2d(P), 0.0, 1, K)
    xdot = K[:, 0].copy()
    if not np.all(np.isfinite(xdot)):
        k, j = (int(i) for i in np.argwhere(~np.isfinite(xdot))[0])
        raise ValueError(f"X (state) of member {k} is beyond the model's range: its derivative "
                         f"in column {j} is {xdot[k, j]} (speeds up to {MAX_SPEED:g} m/s, rates "
                         f"up to {MAX_RATE:g} rad/s are the envelope)")
    return xdot


class RK4:
    """Classical fourth-order Runge–Kutta on the batch (:func:`integrate`), with the build
    chosen for the batch size. Unchecked, the hot path: :class:`~aimc.uav.Aircraft` checks
    states and commands (a zero quaternion here divides by zero)."""

    def __init__(self, batch: int):
        self.batch = batch
        self._integrate = integrate.pick(batch)
        self._K = np.zeros((batch, 5, N_STATE))

    def step(self, X, C, W, Gust, P, h: float) -> None:
        """Advance every aircraft by h, in place."""
        self._integrate(X, C, W, Gust, P, h, 4, self._K)


@kernel
def observe_kernel(X, W, Gust, PP, out):
    """Air data and ground contact for every aircraft: out (N, N_OBS) = [airspeed, weight on
    wheels (0/1), height of the lowest wheel above ground (m), u, v, w relative to the air
    (m/s), height of the tail point above ground (m)], the columns ``O_*``. The wheels alone
    give weight on wheels and the lowest wheel. PP: the parameter vectors, as for
    :func:`integrate`."""
    for k in prange(X.shape[0]):
        P = PP[k] if PP.shape[0] > 1 else PP[0]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm(X[k, X_Q0], X[k, X_Q1], X[k, X_Q2],
                                                          X[k, X_Q3])
        ur, vr, wr = air_velocity(X[k, X_U], X[k, X_V], X[k, X_W], r00, r01, r02, r10, r11, r12,
                                  r20, r21, r22, W[k, 0], W[k, 1], W[k, 2], Gust[k, 0],
                                  Gust[k, 1], Gust[k, 2])
        lowest = -1e300
        for i in range(N_WHEELS):
            depth = (X[k, X_PD] + r20 * P[P_GEAR + 3 * i] + r21 * P[P_GEAR + 3 * i + 1]
                     + r22 * P[P_GEAR + 3 * i + 2])
            lowest = max(lowest, depth)
        tail = (X[k, X_PD] + r20 * P[P_GEAR + 3 * TAIL] + r21 * P[P_GEAR + 3 * TAIL + 1]
                + r22 * P[P_GEAR + 3 * TAIL + 2])
        out[k, O_AIRSPEED] = math.sqrt(ur * ur + vr * vr + wr * wr)
        out[k, O_WOW] = 1.0 if lowest > 0.0 else 0.0
        out[k, O_WHEEL_HEIGHT] = -lowest
        out[k, O_U_AIR] = ur
        out[k, O_V_AIR] = vr
        out[k, O_W_AIR] = wr
        out[k, O_TAIL_HEIGHT] = -tail


def euler_to_quaternion(phi, theta, psi) -> np.ndarray:
    """Unit quaternion (scalar first) of the 3-2-1 Euler angles (rad); arrays broadcast."""
    cf, sf = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    ct, st = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cp, sp = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.stack([cf * ct * cp + sf * st * sp, sf * ct * cp - cf * st * sp,
                     cf * st * cp + sf * ct * sp, cf * ct * sp - sf * st * cp], axis=-1)


def _quaternions(q) -> np.ndarray:
    """``q`` as a float array (..., 4) of quaternions with non-zero norms."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise ValueError(f"q must hold quaternions q0..q3 along its last axis; got shape "
                         f"{q.shape}")
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.sqrt(np.sum(q * q, axis=-1))
    good = np.isfinite(norm) & (norm > 1e-12)
    if not np.all(good):
        bad = q[~good][0]
        raise ValueError(f"q must be quaternions of finite, non-zero norm; got {bad.tolist()}")
    return q


def quaternion_to_euler(q) -> np.ndarray:
    """3-2-1 Euler angles (φ, θ, ψ) in rad of unit quaternions q (..., 4)."""
    q = _quaternions(q)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    phi = np.arctan2(2 * (q0 * q1 + q2 * q3), 1 - 2 * (q1 * q1 + q2 * q2))
    theta = np.arcsin(np.clip(2 * (q0 * q2 - q3 * q1), -1.0, 1.0))
    psi = np.arctan2(2 * (q0 * q3 + q1 * q2), 1 - 2 * (q2 * q2 + q3 * q3))
    return np.stack([phi, theta, psi], axis=-1)


def rotation_matrices(q) -> np.ndarray:
    """Body → NED rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    q = _quaternions(q)
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 - q0 * q3),
                  2 * (q1 * q3 + q0 * q2)], axis=-1),
        np.stack([2 * (q1 * q2 + q0 * q3), q0**2 - q1**2 + q2**2 - q3**2,
                  2 * (q2 * q3 - q0 * q1)], axis=-1),
        np.stack([2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1),
                  q0**2 - q1**2 - q2**2 + q3**2], axis=-1),
    ], axis=-2)
