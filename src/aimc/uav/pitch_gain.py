"""The gain of the pitch-rate loop's plant, |q/δe_cmd(jω)|, of each aircraft as it flies now.

The short-period approximation (paper eq. 34–35) at each member's current airspeed V, angle of
attack α and air density, from its own parameter vector (so with its faults,
:mod:`aimc.uav.faults`): the dimensional derivatives are central differences of the flight
model's own aerodynamics (:func:`~aimc.uav.dynamics._aerodynamics`, stall blend and
centre-of-gravity offset included),

    Z_x = ∂(F_z cos α − F_x sin α)/∂x / (m V),   M_x = ∂M_y/∂x / I_yy,   x ∈ {α, q, δe},

    q/δe = (M_δ s + M_α Z_δ − Z_α M_δ) / (s² − (Z_α + M_q) s + Z_α M_q − M_α (1 + Z_q)),

times the elevator's lag 1/(τ_e s + 1) (the loop commands the actuator, not the surface). A few
dozen flops per member: cheap enough to evaluate every control period beside an adaptive
controller's internal model, and checked against the full linearisation
(:func:`~aimc.uav.trim.linearize`) in the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import _checks
from .._jit import kernel
from .atmosphere import H_MIN, H_TOP, check_height, density_fast
from .dynamics import MAX_SPEED, MIN_AIRSPEED, _aerodynamics, stall_constant
from .params import N_PARAMS, P_B, P_C, P_IINV, P_MASS, P_S, P_TAU

_H_ALPHA = 1e-4  # rad
_H_Q = 1e-3  # rad/s
_H_DE = 1e-3  # rad


@kernel
def _gain_kernel(PP, airspeed, alpha, height, w, out):
    for k in prange(airspeed.shape[0]):
        P = PP[k] if PP.shape[0] > 1 else PP[0]
        V, a0 = airspeed[k], alpha[k]
        if V < MIN_AIRSPEED:
            out[k] = np.nan
            continue
        rho = density_fast(height[k])
        S, b, c = P[P_S], P[P_B], P[P_C]
        c0 = stall_constant(P)
        d = np.zeros((3, 2))  # rows α, q, δe; columns normal force/(mV), q̇
        for j in range(3):
            h = _H_ALPHA if j == 0 else (_H_Q if j == 1 else _H_DE)
            for sgn in (1.0, -1.0):
                a = a0 + (sgn * h if j == 0 else 0.0)
                q = sgn * h if j == 1 else 0.0
                de = sgn * h if j == 2 else 0.0
                ca, sa = math.cos(a), math.sin(a)
                fx, _, fz, mx, my, mz = _aerodynamics(P, S, b, c, c0, rho, V * ca, 0.0,
                                                      V * sa, V, a, 0.0, q, 0.0, de, 0.0, 0.0)
                normal = (fz * ca - fx * sa) / (P[P_MASS] * V)
                qdot = P[P_IINV + 3] * mx + P[P_IINV + 4] * my + P[P_IINV + 5] * mz
                d[j, 0] += sgn * normal / (2.0 * h)
                d[j, 1] += sgn * qdot / (2.0 * h)
        za, zq, zd = d[0, 0], d[1, 0], d[2, 0]
        ma, mq, md = d[0, 1], d[1, 1], d[2, 1]
        s = 1j * w
        g = (md * s + ma * zd - za * md) / (s * s - (za + mq) * s + za * mq - ma * (1.0 + zq))
        out[k] = abs(g) / math.sqrt(1.0 + (w * P[P_TAU]) ** 2)


def pitch_rate_gain(P, airspeed, alpha, height, w: float) -> np.ndarray:
    """|q/δe_cmd(jω)| (rad/s per rad) of each aircraft's short period and elevator lag (module
    docstring).

    Parameters
    ----------
    P : array_like
        (N_PARAMS,) one parameter vector for all, or (N, N_PARAMS) one per aircraft
        (:attr:`aimc.uav.Aircraft.P`).
    airspeed, alpha, height : array_like
        (N,) airspeed (m/s, at most 340), angle of attack (rad, within ±π) and height (m,
        inside the modelled atmosphere) of each aircraft. Where the airspeed is below
        :data:`~aimc.uav.dynamics.MIN_AIRSPEED` (no aerodynamics) the gain is nan.
    w : float
        Frequency (rad/s, > 0).
    """
    w = _checks.positive("w", w)
    arrays = _ready(P, airspeed, alpha, height)
    PP, V, a, h = _checked(P, airspeed, alpha, height) if arrays is None else arrays
    out = np.empty(V.size)
    _gain_kernel.pick(V.size)(PP, V, a, h, float(w), out)
    return out


@njit(cache=True)
def _in_range(PP, V, a, h):
    """Whether every entry is finite, every height inside the modelled atmosphere, every angle
    of attack within ±π and every airspeed at most :data:`MAX_SPEED` (what :func:`_checked`
    refuses, without the message)."""
    for k in range(V.shape[0]):
        if not (np.isfinite(V[k]) and np.isfinite(a[k]) and H_MIN <= h[k] <= H_TOP
                and abs(a[k]) <= math.pi and V[k] <= MAX_SPEED):
            return False
    for x in PP.flat:
        if not np.isfinite(x):
            return False
    return True


def _ready(P, airspeed, alpha, height):
    """(P, airspeed, alpha, height) as they are when they are already what the kernel takes
    — C-contiguous float64 arrays (N, N_PARAMS) or (1, N_PARAMS) and (N,), all valid — else
    None (then :func:`_checked` converts and checks them)."""
    arrays = (P, airspeed, alpha, height)
    for x in arrays:  # a loop, not all() of a generator: this runs every control period
        if not (type(x) is np.ndarray and x.dtype == np.float64 and x.flags.c_contiguous):
            return None
    N = airspeed.shape
    if (P.ndim != 2 or P.shape[1] != N_PARAMS or len(N) != 1 or P.shape[0] not in (1, N[0])
            or alpha.shape != N or height.shape != N or not _in_range(*arrays)):
        return None
    return arrays


def _checked(P, airspeed, alpha, height):
    """The parameter vectors (M, N_PARAMS) and the (N,) airspeed, alpha and height as the
    kernel takes them, or the error that names what is wrong (:func:`pitch_rate_gain`)."""
    V = np.atleast_1d(_checks.finite_array("airspeed", airspeed)).astype(float)
    a = np.atleast_1d(_checks.finite_array("alpha", alpha)).astype(float)
    h = np.atleast_1d(_checks.finite_array("height", height)).astype(float)
    outside = (h < H_MIN) | (h > H_TOP)
    if np.any(outside):
        check_height("height", float(h[outside][0]))
    if not (V.shape == a.shape == h.shape) or V.ndim != 1:
        raise ValueError(f"airspeed, alpha and height must be (N,) arrays of one length; got "
                         f"{V.shape}, {a.shape}, {h.shape}")
    if np.any(np.abs(a) > math.pi):
        raise ValueError(f"alpha must be within ±π rad; got {float(a[np.abs(a) > math.pi][0]):g}")
    if np.any(V > MAX_SPEED):
        raise ValueError(f"airspeed must be at most {MAX_SPEED:g} m/s (the aerodynamics are "
                         f"incompressible); got {float(V.max()):g}")
    PP = np.atleast_2d(_checks.finite_array("P", P))
    if PP.ndim != 2 or PP.shape[1] != N_PARAMS or PP.shape[0] not in (1, V.size):
        raise ValueError(f"P must be one parameter vector of {N_PARAMS} numbers "
                         f"(AircraftParams.vector()) or one per aircraft, ({V.size}, "
                         f"{N_PARAMS}); got shape {np.shape(P)}")
    return np.ascontiguousarray(PP), V, a, h
