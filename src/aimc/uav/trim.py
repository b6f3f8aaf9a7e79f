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
from scipy import optimize

from .. import _checks
from .atmosphere import density
from .dynamics import (
    C_AILERON,
    C_ELEVATOR,
    C_RUDDER,
    C_THROTTLE,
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
from .params import P_ASTALL, P_LIM, AircraftParams, load_params

Z_NAMES = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h")
U_NAMES = ("elevator", "aileron", "rudder", "throttle")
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
    """ż of the nonlinear model (still air, no gear), in the variables of :data:`Z_NAMES`."""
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


def stall_speed(params: AircraftParams, altitude: float = 0.0) -> tuple[float, float, float]:
    """(stall speed m/s, CLmax, α at CLmax rad) of the lift curve at ``altitude``."""
    P = params.vector()
    alphas = np.linspace(0.0, math.radians(40.0), 4001)
    c0 = stall_constant(P)
    cl = np.array([lift_drag(a, math.sin(a), math.cos(a), P, c0)[0] for a in alphas])
    i = int(np.argmax(cl))
    v = math.sqrt(2.0 * params.weight / (density(altitude) * params["geometry"]["wing_area"]
                                         * cl[i]))
    return v, float(cl[i]), float(alphas[i])


def trim(params: AircraftParams | None = None, airspeed: float = 45.0, gamma: float = 0.0,
         altitude: float = 0.0) -> TrimPoint:
    """Trim for steady wings-level flight at ``airspeed`` (m/s), flight-path angle ``gamma``
    (rad, negative descending) and ``altitude`` (m) in still air.

    Raises
    ------
    ValueError
        If the airspeed is at or below the stall speed, or the condition needs more than full
        throttle, less than idle, or more elevator than the limit.
    """
    params = params or load_params()
    V = _checks.positive("airspeed", airspeed)
    gamma = _checks.in_range("gamma", gamma, -math.pi / 4, math.pi / 4)
    h = _checks.real("altitude", altitude)
    P = params.with_switches(gear=False).vector()
    vs, _, alpha_max = stall_speed(params, h)
    if V <= vs:
        raise ValueError(f"no trim at {V:g} m/s: the stall speed at {h:g} m is {vs:.1f} m/s")
    lim = P[P_LIM]

    def residual(x):
        a, de, dt = x
        z = np.array([V, a, 0.0, 0.0, 0.0, 0.0, 0.0, a + gamma, 0.0, h])
        zd = z_rates(params, z, np.array([de, 0.0, 0.0, dt]), P)
        return np.array([zd[0], zd[1] * V, zd[4]])  # V̇, V α̇ (≈ normal acceleration), q̇

    # throttle may leave [0, 1] here so that an impossible condition is recognised as such
    lo = np.array([-math.radians(10.0), -lim, -5.0])
    hi = np.array([min(alpha_max, P[P_ASTALL]), lim, 5.0])
    sol = optimize.least_squares(residual, x0=np.array([0.05, -0.05, 0.3]), bounds=(lo, hi),
                                 xtol=1e-14, ftol=1e-14, gtol=1e-14)
    a, de, dt = sol.x
    res = float(np.max(np.abs(residual(sol.x))))
    where = f"{V:g} m/s, γ = {math.degrees(gamma):.2f}°, {h:g} m"
    if res > 1e-6:
        raise ValueError(f"no trim at {where}: the solver stops {res:.2g} m/s² short "
                         f"(α = {math.degrees(a):.1f}°, δe = {math.degrees(de):.1f}°, "
                         f"δT = {dt:.2f})")
    if dt > 1.0:
        raise ValueError(f"no trim at {where}: it needs throttle {dt:.2f} > 1 (full power)")
    if dt < 0.0:
        raise ValueError(f"no trim at {where}: even idle gives too much thrust "
                         f"(it would need throttle {dt:.2f}); descend more steeply or slower")
    if abs(de) >= lim * (1 - 1e-9):
        raise ValueError(f"no trim at {where}: the elevator would exceed its limit")
    z = np.array([V, a, 0.0, 0.0, 0.0, 0.0, 0.0, a + gamma, 0.0, h])
    ctrl = np.array([de, 0.0, 0.0, dt])
    return TrimPoint(V, gamma, h, float(a), float(a + gamma), float(de), float(dt), z, ctrl,
                     full_state(z, ctrl), res)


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
    """Central-difference Jacobians of :func:`z_rates` at a trim point."""
    params = params or load_params()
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
