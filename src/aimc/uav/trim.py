"""Trim, numerical linearisation, the paper's eq. 34 short-period model and the modes.

* :func:`trim` solves for angle of attack, elevator and throttle that hold a steady, wings-level
  glide or level flight at a given airspeed, flight-path angle and height in still air (the
  body rates and u̇, ẇ, q̇ vanish), and refuses when no trim exists.
* :func:`linearize` differentiates the nonlinear model numerically (central differences) in the
  variables ``z = [V, α, β, p, q, r, φ, θ, ψ, h]`` with the surfaces and throttle as inputs
  ``[δe, δa, δr, δT]`` (actuator lags left out), and splits it into the longitudinal
  ``[V, α, q, θ]`` / ``[δe, δT]`` and lateral ``[β, p, r, φ]`` / ``[δa, δr]`` models.
* :func:`short_period` gives the paper's eq. 34: x = [α, q], u = [δT, δe],
  ``ẋ = H⁻¹A x + H⁻¹B u`` with ``H = [[V + L_α̇/m, 0], [−c7 M̄_α̇, 1]]``. The aerodynamic set has no
  α̇ derivatives, so H = diag(V, 1); A and B are then H times the numerical Jacobians. The
  transfer function q/δe of this model is the internal model G_m of eq. 35.
* :func:`modes` finds the short-period, phugoid and Dutch-roll pairs (ωn, ζ) and the roll and
  spiral time constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numba import njit
from scipy import optimize

from .. import _checks
from .atmosphere import check_height, density
from .dynamics import (
    C_AILERON,
    C_ELEVATOR,
    C_RUDDER,
    C_THROTTLE,
    MAX_SPEED,
    N_CMD,
    N_STATE,
    X_AILERON,
    X_ELEVATOR,
    X_P,
    X_PD,
    X_Q,
    X_Q0,
    X_R,
    X_RUDDER,
    X_THROTTLE,
    X_U,
    X_V,
    X_W,
    derivatives,
    euler_to_quaternion,
    lift_drag,
    stall_constant,
)
from .params import P_ASTALL, P_LIM, AircraftParams, as_params

Z_NAMES = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h")
LON, LON_U = (0, 1, 4, 7), (0, 3)
LAT, LAT_U = (2, 3, 5, 6), (1, 2)


def full_state(z, ctrl) -> np.ndarray:
    """The 17-number state of ``z`` = [V, α, β, p, q, r, φ, θ, ψ, h] with the surfaces at
    ``ctrl`` = [δe, δa, δr, δT]."""
    V, a, b, p, q, r, phi, theta, psi, h = z
    X = np.zeros(N_STATE)
    X[X_PD] = -h
    X[X_U] = V * math.cos(a) * math.cos(b)
    X[X_V] = V * math.sin(b)
    X[X_W] = V * math.sin(a) * math.cos(b)
    X[X_Q0: X_Q0 + 4] = euler_to_quaternion(phi, theta, psi)
    X[X_P], X[X_Q], X[X_R] = p, q, r
    X[X_ELEVATOR], X[X_AILERON], X[X_RUDDER], X[X_THROTTLE] = ctrl
    return X


def _commands(ctrl) -> np.ndarray:
    C = np.zeros((1, N_CMD))
    C[0, [C_ELEVATOR, C_AILERON, C_RUDDER, C_THROTTLE]] = ctrl
    return C


def z_rates(params: AircraftParams, z, ctrl, P=None) -> np.ndarray:
    """ż of the nonlinear model (still air, no gear), in the variables of :data:`Z_NAMES`
    (V > 0, |β| < 90°, |θ| < 90°, where the variables are defined)."""
    if not (z[0] > 0.0 and abs(z[2]) < math.pi / 2 and abs(z[7]) < math.pi / 2):
        raise ValueError(f"z must have V > 0, |beta| < 90° and |theta| < 90°; got V = {z[0]}, "
                         f"beta = {z[2]}, theta = {z[7]}")
    P = params.with_switches(gear=False).vector() if P is None else P
    X = full_state(z, ctrl)[None, :]
    zero = np.zeros((1, 3))
    Xd = derivatives(X, _commands(ctrl), zero, zero, P)
    u, v, w = X[0, X_U], X[0, X_V], X[0, X_W]
    ud, vd, wd = Xd[0, X_U], Xd[0, X_V], Xd[0, X_W]
    V = math.sqrt(u * u + v * v + w * w)
    Vd = (u * ud + v * vd + w * wd) / V
    ad = (u * wd - w * ud) / (u * u + w * w)
    bd = (vd * V - v * Vd) / (V * V * math.cos(math.asin(v / V)))
    p, q, r, phi, theta = z[3], z[4], z[5], z[6], z[7]
    phid = p + (q * math.sin(phi) + r * math.cos(phi)) * math.tan(theta)
    thetad = q * math.cos(phi) - r * math.sin(phi)
    psid = (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)
    return np.array([Vd, ad, bd, Xd[0, X_P], Xd[0, X_Q], Xd[0, X_R], phid, thetad, psid,
                     -Xd[0, X_PD]])


@dataclass(frozen=True)
class TrimPoint:
    """A trimmed flight condition.

    Attributes
    ----------
    airspeed, gamma, altitude : float
        The requested condition (m/s, rad, m).
    alpha, theta, elevator, throttle : float
        The solution (rad, rad, rad, 0–1).
    z, ctrl : numpy.ndarray
        The linearisation variables and inputs at trim.
    state : numpy.ndarray
        The full 17-number state (heading north, at the origin, at ``altitude``).
    residual : float
        Largest remaining acceleration (m/s² or rad/s²).
    """

    airspeed: float
    gamma: float
    altitude: float
    alpha: float
    theta: float
    elevator: float
    throttle: float
    z: np.ndarray
    ctrl: np.ndarray
    state: np.ndarray
    residual: float

    def as_dict(self) -> dict:
        """The JSON form used by ``aimc aircraft``."""
        return {"airspeed": self.airspeed, "altitude": self.altitude,
                "gamma_deg": math.degrees(self.gamma), "alpha_deg": math.degrees(self.alpha),
                "theta_deg": math.degrees(self.theta), "throttle": self.throttle,
                "elevator_deg": math.degrees(self.elevator)}


#: Step of the stall search (rad): 0.01°.
STALL_STEP = math.radians(40.0) / 4000
#: The stall search covers 0 to 90° (the lift curve of the blend is defined at every angle;
#: past 90° the flow is reversed).
STALL_SEARCH_DEG = 90.0


def lift_curve(params: AircraftParams, alpha) -> np.ndarray:
    """CL of the stall blend (:func:`~aimc.uav.dynamics.lift_drag`) at angles of attack
    ``alpha`` (rad, 1-D)."""
    P = params.vector()
    return _lift_curve(np.asarray(alpha, dtype=float), P, stall_constant(P))


@njit(cache=True)
def _lift_curve(alpha, P, c0):
    cl = np.empty(alpha.size)
    for i in range(alpha.size):
        cl[i] = lift_drag(alpha[i], math.sin(alpha[i]), math.cos(alpha[i]), P, c0)[0]
    return cl


def stall_speed(params: AircraftParams | None = None,
                altitude: float = 0.0) -> tuple[float, float, float]:
    """(stall speed m/s, CLmax, α at CLmax rad) of the lift curve at ``altitude`` (m).

    The stall is the first maximum of CL(α) above α = 0, searched in steps of 0.01° up to 90°
    (beyond it the blend is flat-plate lift: deep stall, not flight). The stall speed is
    √(2 W/(ρ S CLmax)).

    Raises
    ------
    ValueError
        If CL(α) has no maximum inside (0°, 90°) — it falls from α = 0 (the wing is stalled at
        zero incidence) or rises all the way to 90° — naming the ``[aero]`` keys of the stall
        blend; or if the altitude is outside the modelled atmosphere.
    """
    params = as_params(params)
    h = check_height("altitude", altitude)
    n = round(math.radians(STALL_SEARCH_DEG) / STALL_STEP)
    alphas = np.arange(n + 1) * STALL_STEP
    cl = lift_curve(params, alphas)
    rising = np.diff(cl) > 0
    a = params["aero"]
    keys = (f"[aero] CL0 = {a['CL0']:g}, CLalpha = {a['CLalpha']:g}, alpha_stall_deg = "
            f"{a['alpha_stall_deg']:g}, stall_sharpness = {a['stall_sharpness']:g}")
    if not rising[0]:
        raise ValueError(f"no stall: the lift coefficient falls from α = 0 (CL = {cl[0]:.3g}), "
                         f"the wing is stalled at zero incidence; check {keys}")
    falls = np.flatnonzero(~rising)
    if falls.size == 0:
        raise ValueError(f"no stall: the lift coefficient rises all the way to α = "
                         f"{STALL_SEARCH_DEG:g}° (CL = {cl[-1]:.3g}) and has no maximum inside; "
                         f"check {keys}")
    i = int(falls[0])
    if cl[i] <= 0:
        raise ValueError(f"no stall: the first maximum of the lift coefficient, at α = "
                         f"{math.degrees(alphas[i]):.2f}°, is CL = {cl[i]:.3g} ≤ 0; check {keys}")
    v = math.sqrt(2.0 * params.weight / (density(h) * params["geometry"]["wing_area"] * cl[i]))
    return v, float(cl[i]), float(alphas[i])


def _where(V: float, gamma: float, h: float) -> str:
    return f"{V:g} m/s, γ = {math.degrees(gamma):.2f}°, altitude {h:g} m"


def trim(params: AircraftParams | None = None, airspeed: float = 45.0, gamma: float = 0.0,
         altitude: float = 0.0) -> TrimPoint:
    """Trim for steady wings-level flight at ``airspeed`` (m/s, at most :data:`MAX_SPEED`),
    flight-path angle ``gamma`` (rad in [−π/4, π/4], negative descending) and ``altitude``
    (m, inside the modelled atmosphere) in still air.

    The unknowns α, δe and δT are solved within bounds: α from −10° to the stall, δe within
    the elevator limit, δT within ±5 (so that a condition beyond full throttle or idle is
    recognised as such).

    Raises
    ------
    ValueError
        For an argument outside its range; or, naming the condition (airspeed, γ, altitude)
        and the likely cause, if no trim exists: the airspeed is at or below the stall speed,
        the condition needs more than full throttle or less than idle, more elevator than
        ``[surfaces] elevator_limit_deg`` allows, or an angle of attack outside −10° to the
        stall.
    """
    params = as_params(params)
    V = _checks.positive("airspeed", airspeed)
    if V > MAX_SPEED:
        raise ValueError(f"airspeed must be at most {MAX_SPEED:g} m/s (the aerodynamic model is "
                         f"incompressible); got {V:g}")
    gamma = _checks.in_range("gamma", gamma, -math.pi / 4, math.pi / 4)
    h = check_height("altitude", altitude)
    where = _where(V, gamma, h)
    P = params.with_switches(gear=False).vector()
    vs, _, alpha_max = stall_speed(params, h)
    if V <= vs:
        raise ValueError(f"no trim at {where}: the stall speed at {h:g} m is {vs:.1f} m/s")
    v0 = params["propulsion"]["zero_thrust_speed"]
    if V >= v0:
        raise ValueError(f"no trim at {where}: the propeller gives no thrust at or above "
                         f"[propulsion] zero_thrust_speed = {v0:g} m/s")
    lim = P[P_LIM]

    def residual(x):
        a, de, dt = x
        z = np.array([V, a, 0.0, 0.0, 0.0, 0.0, 0.0, a + gamma, 0.0, h])
        zd = z_rates(params, z, np.array([de, 0.0, 0.0, dt]), P)
        return np.array([zd[0], zd[1] * V, zd[4]])  # V̇, V α̇ (≈ normal acceleration), q̇

    def solve(elevator_limit):
        lo = np.array([-math.radians(10.0), -elevator_limit, -5.0])
        hi = np.array([min(alpha_max, P[P_ASTALL]), elevator_limit, 5.0])
        # the usual start, moved inside the bounds when they are narrow (scipy refuses a start
        # outside them)
        margin = 0.01 * (hi - lo)
        x0 = np.clip(np.array([0.05, -0.05, 0.3]), lo + margin, hi - margin)
        sol = optimize.least_squares(residual, x0=x0, bounds=(lo, hi), xtol=1e-14, ftol=1e-14,
                                     gtol=1e-14)
        return sol.x, float(np.max(np.abs(residual(sol.x)))), lo, hi

    if not lim > 0.0:  # a limit of a few denormal degrees is 0 rad
        raise ValueError(f"no trim at {where}: [surfaces] elevator_limit_deg = "
                         f"{params['surfaces']['elevator_limit_deg']:g}° leaves the elevator no "
                         "travel")
    x, res, lo, hi = solve(lim)
    a, de, dt = x
    if res > 1e-6 or abs(de) >= lim * (1 - 1e-9):
        raise ValueError(_no_trim(where, x, res, lo, hi, solve, residual, params))
    if dt > 1.0:
        raise ValueError(f"no trim at {where}: it needs throttle {dt:.2f} > 1 (full power)")
    if dt < 0.0:
        raise ValueError(f"no trim at {where}: even idle gives too much thrust "
                         f"(it would need throttle {dt:.2f}); descend more steeply or slower")
    z = np.array([V, a, 0.0, 0.0, 0.0, 0.0, 0.0, a + gamma, 0.0, h])
    ctrl = np.array([de, 0.0, 0.0, dt])
    return TrimPoint(V, gamma, h, float(a), float(a + gamma), float(de), float(dt), z, ctrl,
                     full_state(z, ctrl), res)


def _no_trim(where, x, res, lo, hi, solve, residual, params) -> str:
    """Why the trim at ``where`` failed, from the bounds the solution ``x`` sits on."""

    def on_bounds(x, lo, hi):
        return (x <= lo + 1e-9 * np.maximum(1.0, np.abs(lo)),
                x >= hi - 1e-9 * np.maximum(1.0, np.abs(hi)))

    at_lo, at_hi = on_bounds(x, lo, hi)
    if at_lo[1] or at_hi[1]:
        # what the condition needs with the elevator free (up to 90°)
        lim_deg = params["surfaces"]["elevator_limit_deg"]
        wide, wide_res, lo, hi = solve(math.pi / 2)
        if wide_res <= 1e-6:
            return (f"no trim at {where}: the aircraft cannot trim there with [surfaces] "
                    f"elevator_limit_deg = {lim_deg:g}°: it needs δe = "
                    f"{math.degrees(wide[1]):.1f}° (with the elevator at its limit the solver "
                    f"stops {res:.2g} m/s² short)")
        x, res = wide, wide_res
        at_lo, at_hi = on_bounds(x, lo, hi)
        others = at_lo[[0, 2]].any() or at_hi[[0, 2]].any()
        if (at_lo[1] or at_hi[1]) and not others:
            return (f"no trim at {where}: no elevator deflection, even beyond [surfaces] "
                    f"elevator_limit_deg = {lim_deg:g}° up to 90°, balances the pitching "
                    f"moment there; check the [aero] Cm coefficients")
    a, de, dt = x
    if at_hi[2]:
        return (f"no trim at {where}: it needs throttle above {hi[2]:g} (full power is 1); "
                f"the thrust ([propulsion] static_thrust) is far too small for it")
    if at_lo[2]:
        return (f"no trim at {where}: even idle gives too much thrust (it would need throttle "
                f"below {lo[2]:g}); descend more steeply or slower")
    if at_hi[0]:
        return (f"no trim at {where}: it needs an angle of attack at or beyond the stall "
                f"(α = {math.degrees(hi[0]):.2f}°); fly faster")
    if a > hi[0] - math.radians(1.0):
        lim_deg = params["surfaces"]["elevator_limit_deg"]
        beyond = (f", beyond [surfaces] elevator_limit_deg = {lim_deg:g}°"
                  if abs(math.degrees(de)) > lim_deg else "")
        return (f"no trim at {where}: near the stall (α = {math.degrees(a):.2f}°, the stall "
                f"at {math.degrees(hi[0]):.2f}°) the wing gives too little lift with the "
                f"elevator at the δe = {math.degrees(de):.1f}° the pitching moment needs"
                f"{beyond}; fly faster")
    if at_lo[0]:
        return (f"no trim at {where}: it needs an angle of attack below "
                f"{math.degrees(lo[0]):.0f}°; fly slower or check the [aero] lift coefficients")
    authority = abs(residual(x + np.array([0.0, 0.0, 1.0]))[0] - residual(x)[0])
    if authority * (hi[2] - lo[2]) < res:
        thrust = params["propulsion"]["static_thrust"]
        return (f"no trim at {where}: the whole throttle range changes the acceleration by "
                f"only {authority * (hi[2] - lo[2]):.2g} m/s², and the solver stops {res:.2g} "
                f"m/s² short; the thrust ([propulsion] static_thrust = {thrust:g} N) is far too "
                f"small for it")
    return (f"no trim at {where}: the solver stops {res:.2g} m/s² short (α = "
            f"{math.degrees(a):.1f}°, δe = {math.degrees(de):.1f}°, δT = {dt:.2f}); the "
            f"[aero] lift and pitching-moment coefficients may admit no equilibrium there")


@dataclass(frozen=True)
class LinearModel:
    """Linearisation ``ż = A z + B u`` about a trim point (full, longitudinal and lateral)."""

    trim: TrimPoint
    A: np.ndarray
    B: np.ndarray

    @property
    def longitudinal(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) for x = [V, α, q, θ], u = [δe, δT]."""
        return self.A[np.ix_(LON, LON)], self.B[np.ix_(LON, LON_U)]

    @property
    def lateral(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) for x = [β, p, r, φ], u = [δa, δr]."""
        return self.A[np.ix_(LAT, LAT)], self.B[np.ix_(LAT, LAT_U)]

    def q_over_de(self, model: str = "short-period") -> control.TransferFunction:
        """q/δe of the short-period model (eq. 34–35) or of the full ``"longitudinal"`` one."""
        _checks.choice("model", model, ("short-period", "longitudinal"))
        if model == "longitudinal":
            A, B = self.longitudinal
            C = np.array([[0.0, 0.0, 1.0, 0.0]])
            Bde = B[:, [0]]
        else:
            sp = short_period(self)
            A, Bde, C = sp["A_sp"], sp["B_sp"][:, [1]], np.array([[0.0, 1.0]])
        return control.ss2tf(control.ss(A, Bde, C, 0.0))


def linearize(point: TrimPoint, params: AircraftParams | None = None,
              rel_step: float = 1e-6) -> LinearModel:
    """Central-difference Jacobians of :func:`z_rates` at a trim point, each variable
    perturbed by ``rel_step`` × max(1, |value|) (``rel_step`` in (0, 0.01]).

    Raises
    ------
    TypeError
        If ``point`` is not a :class:`TrimPoint` or ``params`` not an AircraftParams.
    ValueError
        For a step outside its range or a point outside the modelled atmosphere.
    """
    if not isinstance(point, TrimPoint):
        raise TypeError(f"point must be a TrimPoint (from trim); got {type(point).__name__}")
    params = as_params(params)
    rel_step = _checks.in_range("rel_step", rel_step, 0.0, 0.01, low_open=True)
    check_height("point.altitude", point.altitude)
    P = params.with_switches(gear=False).vector()
    z0, u0 = point.z, point.ctrl
    A = np.zeros((10, 10))
    B = np.zeros((10, 4))
    for j in range(10):
        h = rel_step * max(1.0, abs(z0[j]))
        dz = np.zeros(10)
        dz[j] = h
        A[:, j] = (z_rates(params, z0 + dz, u0, P) - z_rates(params, z0 - dz, u0, P)) / (2 * h)
    for j in range(4):
        h = rel_step * max(1.0, abs(u0[j]))
        du = np.zeros(4)
        du[j] = h
        B[:, j] = (z_rates(params, z0, u0 + du, P) - z_rates(params, z0, u0 - du, P)) / (2 * h)
    return LinearModel(point, A, B)


def short_period(lin: LinearModel) -> dict[str, np.ndarray]:
    """The paper's eq. 34: ``H``, ``A``, ``B`` (x = [α, q], u = [δT, δe]) and the state-space
    form ``A_sp = H⁻¹A``, ``B_sp = H⁻¹B``."""
    idx, iu = (1, 4), (3, 0)
    A_sp = lin.A[np.ix_(idx, idx)]
    B_sp = lin.B[np.ix_(idx, iu)]
    H = np.diag([lin.trim.airspeed, 1.0])
    return {"H": H, "A": H @ A_sp, "B": H @ B_sp, "A_sp": A_sp, "B_sp": B_sp}


def _pair(eigs: np.ndarray) -> dict:
    lam = eigs[0]
    wn = float(abs(lam))
    return {"wn": wn, "zeta": float(-lam.real / wn), "eigenvalue": [lam.real, abs(lam.imag)]}


def modes(lin: LinearModel) -> dict:
    """Short period and phugoid (longitudinal), Dutch roll, roll and spiral (lateral)."""
    lon = np.linalg.eigvals(lin.longitudinal[0])
    lat = np.linalg.eigvals(lin.lateral[0])
    cplx = sorted([e for e in lon if e.imag > 1e-9], key=abs)
    if len(cplx) != 2:
        raise ValueError(f"expected two oscillatory longitudinal modes; eigenvalues {lon}")
    osc = [e for e in lat if e.imag > 1e-9]
    real = sorted([e.real for e in lat if abs(e.imag) <= 1e-9], key=abs)
    if len(osc) != 1 or len(real) != 2:
        raise ValueError(f"expected a Dutch roll pair and two real lateral modes; eigenvalues "
                         f"{lat}")
    return {
        "short_period": _pair([cplx[1]]),
        "phugoid": _pair([cplx[0]]),
        "dutch_roll": _pair(osc),
        "roll": {"tau": float(-1.0 / real[1]), "eigenvalue": float(real[1])},
        "spiral": {"tau": float(-1.0 / real[0]), "eigenvalue": float(real[0]),
                   "stable": bool(real[0] < 0)},
    }
