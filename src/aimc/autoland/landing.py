"""One landing, or a batch of them: the aircraft flies the standard track to a stop.

The aircraft arrive in level flight at 100 m, 300 m before the arrival point, at 45 m/s ground
speed on the runway centreline, crabbed into the wind and trimmed for the air-relative speed the
wind leaves them. The autopilot runs every control period (0.02 s), the flight dynamics every
0.01 s.

Touchdown metrics come from the aircraft's state at the first contact of a wheel with the
runway, independently of the autopilot: linearly interpolated between the states before and
after the integration step in which the lowest wheel's height crosses zero. They are the
position of the main-gear midpoint relative to the aim point (x along the runway, y across),
the sink rate, airspeed (relative to the air, gusts
included), ground speed, pitch, bank and heading, the time, ``drift_velocity`` (m/s: the main
wheels' velocity across the aircraft's heading, positive to the right — the side load a crabbed
touchdown puts on the gear) and ``crab_deg`` (heading minus the runway's, wrapped to ±180°).
``on_runway`` says whether every wheel touched within the runway (:mod:`aimc.autoland.runway`):
a touchdown before the threshold or beyond a side is not a landing. ``flare_height`` is the
wheels' measured height (m) when the flare began (nan without one, or if it never began).
``bounced`` is true if the wheels rise more than 5 cm off the runway after touchdown;
``rollout_distance`` is the distance from touchdown to where the ground speed falls below
0.5 m/s (nan if the run ends first);
``stopped_on_runway`` whether the main wheels were then on the runway. From touchdown to the
stop (or the end of the run), ``max_wheel_offset`` is the largest distance (m) of any wheel from the
centreline, ``wing_strike`` whether a wing tip (0, ±span/2, 0 in body axes) reached the
runway (the flight model has no contact there: the wing passes through it) and ``tipped_over``
whether the bank went past the gear's tip-over angle
(:func:`~aimc.uav.gear.tip_over_angle`), where the centre of gravity passes over the line
through the nose wheel and a main wheel.
``q_rms_error`` (rad/s) measures the pitch-rate loop in the air: the rms of the aircraft's true
pitch rate minus the autopilot's pitch-rate command over the control periods before touchdown.
With AIMC, ``model_gain`` is the gain |Gm(e^{jω dt})| of the internal model in use at
touchdown at the loop bandwidth ω = 1/λ0, ``true_gain`` the aircraft's own there and then
(:func:`~aimc.uav.pitch_gain.pitch_rate_gain`: short period and elevator lag at the current
airspeed, angle of attack, height and faults), and ``lambda`` the filter time constant then in
use (eq. 17).

``faults`` (:mod:`aimc.uav.faults`) change the aircraft or its sensors in flight, each member
on its own time and height; ``LandingResult.fault_times`` (len(faults), N) says when each
member met each trigger (nan: never). The recorded series ``model_gain`` and ``true_gain``
follow the internal model (IMC: the fixed one; PID: nan) and the aircraft at 1/λ0 every control
period (``true_gain`` nan below 0.5 m/s of airspeed).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit

from .. import _checks
from .._jit import PARALLEL_BATCH
from ..models.arx import ARX
from ..uav.aircraft import Aircraft
from ..uav.airframe import Airframe
from ..uav.dynamics import (
    C_ELEVATOR,
    C_THROTTLE,
    X_P,
    X_PD,
    X_PE,
    X_PN,
    X_Q,
    X_Q0,
    X_Q1,
    X_Q2,
    X_Q3,
    X_R,
    X_U,
    X_V,
    X_W,
    check_quaternions,
    dcm,
    rotation_matrices,
)
from ..uav.gear import contact_points as gear_points
from ..uav.gear import tip_over_angle
from ..uav.params import AircraftParams, load_params
from ..uav.sensors import S_GROUND_SPEED, S_PHI, S_PSI, S_THETA, S_VD
from ..uav.wind import MAX_WIND, Wind, member_seeds, wind_speed
from .autopilot import INNER, Autopilot
from .loop_design import AutopilotDesign, OwnModel, design_autopilot, flight_model
from .runway import Runway
from .track import StandardTrack

#: The flight-dynamics engines :func:`fly` flies on.
ENGINES = ("aimc", "jsbsim")
#: The longest simulated time (s) and the largest batch :func:`fly` takes, and the most
#: integration steps per control period (``dt`` at least the control period over this).
MAX_TIME = 3600.0
MAX_BATCH = 10**6
MAX_SUBSTEPS = 1000
#: The integration step (s) :func:`fly` takes by default (two per 0.02 s control period).
DEFAULT_STEP = 0.01
START_BEFORE_ARRIVAL = 300.0  # m
STOP_SPEED = 0.5  # m/s
BOUNCE_HEIGHT = 0.05  # m

RECORDED = ("north", "east", "height", "airspeed", "ground_speed", "sink_rate", "pitch",
            "bank", "heading", "q", "q_cmd", "theta_cmd", "elevator", "throttle", "wow",
            "sink_cmd", "flaring", "model_gain", "true_gain")


@dataclass
class LandingResult:
    """Touchdown metrics (one dict per aircraft), the final states (N, 17) and, when recorded,
    the time series; ``glide_path_shift`` (m) is how far the glide path was moved back for the
    flare (0 on Table 2's track); ``faults`` the faults flown and ``fault_times``
    (len(faults), N) when each member met each one's trigger (s; nan: never); ``duration`` the
    simulated time flown (s: until every member stopped, or ``t_max``)."""

    metrics: list[dict]
    final_state: np.ndarray | None = None
    t: np.ndarray | None = None
    series: dict = field(default_factory=dict)
    controller: str = ""
    wind: tuple = (0.0, 0.0, 0.0)
    glide_path_shift: float = 0.0
    faults: tuple = ()
    fault_times: np.ndarray | None = None
    duration: float = 0.0

    def plot(self, *, members: int = 10, track: StandardTrack | None = None):
        """Height against the track, speeds, sink rate and pitch as a matplotlib Figure
        (:func:`aimc.autoland.landing_plot.plot`; needs ``record=True``)."""
        from .landing_plot import plot

        return plot(self, members=members, track=track)

    def to_pandas(self, series: bool = False, member: int = 0):
        """The touchdown metrics, one row per landing, or with ``series=True`` one member's
        time series, as a pandas DataFrame (:func:`aimc.autoland.landing_plot.to_pandas`)."""
        from .landing_plot import to_pandas

        return to_pandas(self, series=series, member=member)


def initial_state(params, wind, track: StandardTrack,
                  shift: float = 0.0) -> np.ndarray:
    """Level flight at the arrival height, crabbed to fly north at the track's ground speed,
    :data:`START_BEFORE_ARRIVAL` before the arrival point of the track moved back by ``shift``
    (m; the flare's, :attr:`Autopilot.shift`). ``params``: an AircraftParams or a flight model
    (:func:`~aimc.autoland.loop_design.flight_model`), trimmed by its own engine."""
    model = flight_model(params)
    wind = np.asarray(wind, dtype=float)
    air = np.array([track.ground_speed - wind[0], -wind[1]])
    va = float(np.hypot(*air))
    heading = math.atan2(air[1], air[0])
    point = model.trim(va, 0.0, track.arrival_height)
    X = point.state.copy()
    quat = slice(X_Q0, X_Q3 + 1)
    c, s = math.cos(heading / 2), math.sin(heading / 2)
    q0, q1, q2, q3 = X[quat]
    X[quat] = [c * q0 - s * q3, c * q1 - s * q2, c * q2 + s * q1, c * q3 + s * q0]  # yaw first
    R = rotation_matrices(X[quat])
    X[X_U: X_W + 1] += R.T @ wind  # ground-relative body velocity
    X[X_PN] = track.arrival - shift - START_BEFORE_ARRIVAL
    X[X_PE] = 0.0
    X[X_PD] = -(track.arrival_height + model.airframe.points[1][2] * math.cos(point.theta))
    return X


def _initial_states(params, wind: np.ndarray, track: StandardTrack,
                    shift: float) -> np.ndarray:
    """:func:`initial_state` for one wind (3,), or (N, 17) for one wind per member (N, 3), each
    distinct wind trimmed once."""
    if wind.ndim == 1:
        return initial_state(params, wind, track, shift)
    distinct, which = np.unique(wind, axis=0, return_inverse=True)
    states = np.array([initial_state(params, w, track, shift) for w in distinct])
    return states[np.ravel(which)]


def _as_tuple(wind: np.ndarray) -> tuple:
    return tuple(wind.tolist()) if wind.ndim == 1 else tuple(map(tuple, wind.tolist()))


#: The columns of :func:`_touchdown_kernel`: the main wheels' position (x, y), the sink rate,
#: the drift velocity, the heading ψ (the crab), the airspeed, the ground speed, the pitch θ
#: and the bank φ (angles in rad).
_TD_COLUMNS = ("x", "y", "sink_rate", "drift_velocity", "psi", "airspeed", "ground_speed",
               "theta", "phi")


@njit(cache=True)
def _touchdown_kernel(X, wind, gust, main, out):
    """The touchdown numbers :data:`_TD_COLUMNS` of aircraft i into ``out[i]``, from its state
    X[i] (17,), mean wind (NED) and gust (body axes) and its main wheels' midpoint ``main[i]``
    (body axes, m): the midpoint's position p + R m, the velocity R v (its down part the sink),
    the airspeed |R v − wind − R gust| (by hypot, without overflow), the main wheels' velocity
    R (v + ω × m) across the heading ψ, and the 3-2-1 Euler angles of the quaternion (the
    formulas of :func:`~aimc.uav.dynamics.quaternion_to_euler`), each in the C library's
    arithmetic, so that no number depends on the batch, the processor's vector units or a
    BLAS."""
    for i in range(X.shape[0]):
        q0, q1, q2, q3 = X[i, X_Q0], X[i, X_Q1], X[i, X_Q2], X[i, X_Q3]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm(q0, q1, q2, q3)
        mx, my, mz = main[i, 0], main[i, 1], main[i, 2]
        u, v, w = X[i, X_U], X[i, X_V], X[i, X_W]
        vn = r00 * u + r01 * v + r02 * w
        ve = r10 * u + r11 * v + r12 * w
        vd = r20 * u + r21 * v + r22 * w
        gx, gy, gz = gust[i, 0], gust[i, 1], gust[i, 2]
        an = vn - wind[i, 0] - (r00 * gx + r01 * gy + r02 * gz)
        ae = ve - wind[i, 1] - (r10 * gx + r11 * gy + r12 * gz)
        ad = vd - wind[i, 2] - (r20 * gx + r21 * gy + r22 * gz)
        p, q, r = X[i, X_P], X[i, X_Q], X[i, X_R]
        cx, cy, cz = u + (q * mz - r * my), v + (r * mx - p * mz), w + (p * my - q * mx)
        phi = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
        theta = math.asin(min(max(2.0 * (q0 * q2 - q3 * q1), -1.0), 1.0))
        psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
        out[i, 0] = X[i, X_PN] + (r00 * mx + r01 * my + r02 * mz)
        out[i, 1] = X[i, X_PE] + (r10 * mx + r11 * my + r12 * mz)
        out[i, 2] = vd
        out[i, 3] = (-math.sin(psi) * (r00 * cx + r01 * cy + r02 * cz)
                     + math.cos(psi) * (r10 * cx + r11 * cy + r12 * cz))
        out[i, 4] = psi
        out[i, 5] = math.hypot(math.hypot(an, ae), ad)
        out[i, 6] = math.hypot(vn, ve)
        out[i, 7] = theta
        out[i, 8] = phi


def _main_midpoints(contact_points: np.ndarray) -> np.ndarray:
    """The main wheels' midpoint (..., 3) of contact points (..., 4, 3) (nose, left and right
    main, tail)."""
    return 0.5 * (contact_points[..., 1, :] + contact_points[..., 2, :])


def _metrics_of(row: np.ndarray, t: float) -> dict:
    """The touchdown metrics' dict of one row of :func:`_touchdown_kernel` at time t."""
    x, y, sink, drift, psi, airspeed, ground_speed, theta, phi = (float(v) for v in row)
    return {"x": x, "y": y, "sink_rate": sink, "drift_velocity": drift,
            "crab_deg": math.degrees(psi), "airspeed": airspeed, "ground_speed": ground_speed,
            "pitch_deg": math.degrees(theta), "bank_deg": math.degrees(phi),
            "heading_deg": math.degrees(psi), "time": float(t)}


#: How far from 1 the norm of :func:`touchdown_metrics`' attitude quaternion may be (the flight
#: model renormalises it every step).
QUATERNION_TOLERANCE = 1e-6


def touchdown_metrics(X: np.ndarray, wind_ned: np.ndarray, gust: np.ndarray, t: float,
                      params: AircraftParams | Airframe,
                      contact_points: np.ndarray | None = None) -> dict:
    """The touchdown numbers of the module docstring from one aircraft's state (17,); the main
    wheels from ``contact_points`` (4, 3) (:attr:`aimc.uav.Aircraft.contact_points`, which a
    centre-of-gravity fault moves) or else from ``params`` (a parameter file or an
    :class:`~aimc.uav.airframe.Airframe`). The arrays must be finite, X's quaternion of norm 1
    (within :data:`QUATERNION_TOLERANCE`)."""
    X = _shaped("X", X, (17,))
    check_quaternions("X", X[None, :], tolerance=QUATERNION_TOLERANCE)
    wind_ned, gust = _shaped("wind_ned", wind_ned, (3,)), _shaped("gust", gust, (3,))
    t = _checks.real("t", t)
    if contact_points is None:
        points = gear_points(params)
        main = 0.5 * (points["left_main"] + points["right_main"])
    else:
        main = _main_midpoints(_shaped("contact_points", contact_points, (4, 3)))
    out = np.empty((1, len(_TD_COLUMNS)))
    _touchdown_kernel(X[None, :], wind_ned[None, :], gust[None, :],
                      np.asarray(main, dtype=float)[None, :], out)
    return _metrics_of(out[0], t)


def _shaped(name: str, value, shape: tuple) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or an error naming ``name``."""
    arr = _checks.finite_array(name, value)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got {arr.shape}")
    return arr


def _contact_fraction(h_before: float, h_after: float) -> float:
    """Where in the step the lowest wheel reached the runway (linear in its height)."""
    if not h_before > 0.0:
        return 0.0
    return float(min(max(h_before / (h_before - h_after), 0.0), 1.0))


def _interpolate(before: dict, after: dict, f: float) -> dict:
    return {k: (1.0 - f) * before[k] + f * after[k] for k in after}


def _rotate(R: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``R @ p`` (N, P, 3) of rotations R (N, 3, 3) and points (P, 3), or (N, P, 3) one set per
    aircraft, each entry summed in the same order whatever N (einsum and matmul may sum in
    another order for another batch size, and a landing's numbers would depend on its batch)."""
    return (R[:, None, :, 0] * points[..., 0, None] + R[:, None, :, 1] * points[..., 1, None]
            + R[:, None, :, 2] * points[..., 2, None])


def _points_ned(X: np.ndarray, points: np.ndarray) -> np.ndarray:
    """NED positions (N, P, 3) of body-axis points (P, 3), or (N, P, 3) one set per aircraft,
    of every aircraft (N, 17)."""
    R = rotation_matrices(X[:, X_Q0: X_Q3 + 1])
    return X[:, None, X_PN: X_PD + 1] + _rotate(R, points)


@njit(cache=True)
def _after_step(touched, wow, wheel_height, stopped_at, max_lift, new):
    """One integration step's bookkeeping for every member (:meth:`_Touchdowns.step`): the
    first contacts into ``new`` (returns how many), the weight on wheels into ``touched`` and,
    for the members rolling since an earlier step, the highest wheel lift (a bounce)."""
    n = 0
    for i in range(touched.shape[0]):
        first = wow[i] and not touched[i]
        new[i] = first
        n += first
        touched[i] = touched[i] or wow[i]
        if touched[i] and not first and math.isnan(stopped_at[i]):
            h, top = wheel_height[i], max_lift[i]
            max_lift[i] = h if (h > top or math.isnan(h)) else top  # np.maximum's NaN rule
    return n


@njit(cache=True)
def _rollout(X, ground_speed, points, tips, tip_angle, touched, stopped_at, max_offset,
             wing_strike, tipped, stop, X_stop, points_stop):
    """One control period's roll-out watch for every member on the ground and not yet stopped
    (:meth:`_Touchdowns.ground`): the wheels' largest offset from the centreline, a wing tip
    at the runway, the bank past ``tip_angle``, and the stop (below :data:`STOP_SPEED`: its
    north into ``stopped_at``, its state and contact points into ``X_stop`` and
    ``points_stop``, flagged in ``stop``; returns how many stopped). ``points`` (N, 4, 3)
    the nose and main wheels and the tail in body axes, ``tips`` (2, 3) the wing tips."""
    n = 0
    for i in range(X.shape[0]):
        stop[i] = False
        if not (touched[i] and math.isnan(stopped_at[i])):
            continue
        _, _, _, r10, r11, r12, r20, r21, r22 = dcm(X[i, X_Q0], X[i, X_Q1], X[i, X_Q2],
                                                    X[i, X_Q3])
        offset = 0.0
        for j in range(3):
            p0, p1, p2 = points[i, j, 0], points[i, j, 1], points[i, j, 2]
            offset = max(offset, abs(X[i, X_PE] + (r10 * p0 + r11 * p1 + r12 * p2)))
        max_offset[i] = max(max_offset[i], offset)
        for j in range(2):
            down = X[i, X_PD] + (r20 * tips[j, 0] + r21 * tips[j, 1] + r22 * tips[j, 2])
            wing_strike[i] = wing_strike[i] or down >= 0.0
        tipped[i] = tipped[i] or abs(math.atan2(r21, r22)) >= tip_angle
        if ground_speed[i] < STOP_SPEED:
            stopped_at[i] = X[i, X_PN]
            X_stop[i] = X[i]
            points_stop[i] = points[i]
            stop[i] = True
            n += 1
    return n


@njit(cache=True)
def _pitch_rate_error(touched, q, q_cmd, q_sq, n_air):
    """Accumulate (q − q_cmd)² and the count of the members still in the air."""
    for i in range(touched.shape[0]):
        if not touched[i]:
            e = q[i] - q_cmd[i]
            q_sq[i] += e * e
            n_air[i] += 1.0


class _Touchdowns:
    """What :func:`fly` watches per aircraft: the touchdown metrics at the first contact of a
    wheel, the highest wheel lift after it (a bounce), where the roll-out stopped, the wheels'
    largest offset from the centreline and the wing tips' contact after touchdown, and the
    pitch-rate tracking error in the air."""

    def __init__(self, N: int, airframe: Airframe, ap: Autopilot, w_loop: float,
                 runway: Runway):
        self.params, self.ap, self.w_loop, self.runway = airframe, ap, w_loop, runway
        self.adaptive = ap.inner_kind == "aimc"
        self.touched = np.zeros(N, dtype=bool)
        self.metrics: list[dict | None] = [None] * N
        self.max_lift = np.zeros(N)
        self.stopped_at = np.full(N, np.nan)
        self.stopped_on_runway = np.zeros(N, dtype=bool)
        self.q_sq = np.zeros(N)
        self.n_air = np.zeros(N)
        half = 0.5 * airframe.span
        self.tips = np.array([[0.0, -half, 0.0], [0.0, half, 0.0]])
        self.max_offset = np.zeros(N)
        self.wing_strike = np.zeros(N, dtype=bool)
        self.tip_angle = tip_over_angle(airframe)
        self.tipped = np.zeros(N, dtype=bool)
        self._new = np.zeros(N, dtype=bool)
        self._stop = np.zeros(N, dtype=bool)
        # what the touchdown metrics are computed from (:meth:`result`), kept at the first
        # contact: the states before and after its step, the lowest wheel's heights then, the
        # time after it, the mean wind and the gust, the contact points, the flare's height,
        # and with AIMC the internal model's coefficients, λ and the true gain at 1/λ0; and at
        # the stop the state and the contact points (where the main wheels stopped)
        self.contact = {"X_before": np.zeros((N, 17)), "X": np.zeros((N, 17)),
                        "h_before": np.zeros(N), "h": np.zeros(N), "t": np.zeros(N),
                        "wind": np.zeros((N, 3)), "gust": np.zeros((N, 3)),
                        "points": np.zeros((N, 4, 3)), "flare_height": np.zeros(N),
                        "true_gain": np.zeros(N), "lambda": np.zeros(N)}
        if self.adaptive:
            a, b = ap.inner.model_coefficients()
            self.contact["a"], self.contact["b"] = np.zeros_like(a), np.zeros_like(b)
        self.X_stop = np.zeros((N, 17))
        self.points_stop = np.zeros((N, 4, 3))
        # touched.all(), touched.any() and the count of stops, kept as they change (at a first
        # contact, at a stop) so that the per-step path makes no numpy call to learn them
        self._all_touched = self._any_touched = False
        self._n_stopped = 0

    def pitch_rate_error(self, q: np.ndarray, q_cmd: np.ndarray) -> None:
        """Accumulate (q − q_cmd)² of the aircraft still in the air."""
        if not self._all_touched:
            _pitch_rate_error(self.touched, q, q_cmd, self.q_sq, self.n_air)

    def step(self, ac: Aircraft, cmd: np.ndarray) -> None:
        """One integration step of ``ac``, taking the metrics of the aircraft whose wheels
        reach the runway in it."""
        if not self._all_touched:  # the state before the step, for the touchdown instant
            self._X_before, self._h_before = ac.X.copy(), ac.wheel_height
        ac.step(cmd)
        if _after_step(self.touched, ac.weight_on_wheels, ac.wheel_height, self.stopped_at,
                       self.max_lift, self._new):
            self._keep_contacts(ac, self._new)
            self._any_touched, self._all_touched = True, bool(self.touched.all())

    def _keep_contacts(self, ac: Aircraft, new: np.ndarray) -> None:
        """Keep what the touchdown metrics of the aircraft ``new`` (a mask) come from
        (:attr:`contact`), each of the aircraft's readings taken once for them all."""
        c = self.contact
        c["X_before"][new], c["X"][new] = self._X_before[new], ac.X[new]
        c["h_before"][new], c["h"][new] = self._h_before[new], ac.wheel_height[new]
        c["t"][new] = ac.time
        c["wind"][new], c["gust"][new] = ac.wind.ned[new], ac.wind.gust[new]
        c["points"][new] = ac.contact_points[new]
        c["flare_height"][new] = self.ap.flare_height[new]
        if self.adaptive:
            a, b = self.ap.inner.model_coefficients()
            c["a"][new], c["b"][new] = a[new], b[new]
            c["true_gain"][new] = ac.pitch_gain(self.w_loop)[new]
            c["lambda"][new] = self.ap.inner.log["lam"][new]

    def _contacts(self, idx: np.ndarray, dt: float) -> list[dict]:
        """The touchdown metrics of the aircraft ``idx``, each interpolated to the instant of
        its contact in the integration step ``dt`` (s) that reached it."""
        c = self.contact
        wind, gust, t, points = c["wind"][idx], c["gust"][idx], c["t"][idx], c["points"][idx]
        main = _main_midpoints(points)
        rows = {}
        for key in ("X_before", "X"):
            rows[key] = np.empty((idx.size, len(_TD_COLUMNS)))
            _touchdown_kernel(c[key][idx], wind, gust, main, rows[key])
        wheels = _points_ned(c["X"][idx], points[:, :3])
        on_runway = np.all(self.runway.contains(wheels[..., 0], wheels[..., 1]), axis=1)
        out = []
        for j, i in enumerate(idx):
            f = _contact_fraction(c["h_before"][i], c["h"][i])
            m = _interpolate(_metrics_of(rows["X_before"][j], t[j] - dt),
                             _metrics_of(rows["X"][j], t[j]), f)
            m["on_runway"] = bool(on_runway[j])
            m["flare_height"] = float(c["flare_height"][i])
            if self.adaptive:
                inner = self.ap.inner
                model = ARX(c["a"][i], c["b"][i], inner.model.nk, inner.dt)
                m["model_gain"] = float(abs(model.frequency_response([self.w_loop])[0]))
                m["true_gain"] = float(c["true_gain"][i])
                m["lambda"] = float(c["lambda"][i])
            out.append(m)
        return out

    def ground(self, ac: Aircraft) -> None:
        """Once per control period: the wheels' offset from the centreline and the wing tips
        of the aircraft on the ground, and where they slowed below :data:`STOP_SPEED` (each
        member's wheels from :attr:`aimc.uav.Aircraft.contact_points`), watched until the stop,
        so that a member's numbers do not depend on how long the rest of its batch keeps the
        run going (:func:`_rollout`)."""
        if not self._any_touched:
            return
        n = _rollout(ac.X, ac.signals[:, S_GROUND_SPEED], ac.contact_points, self.tips,
                     self.tip_angle, self.touched, self.stopped_at, self.max_offset,
                     self.wing_strike, self.tipped, self._stop, self.X_stop, self.points_stop)
        self._n_stopped += n

    @property
    def all_stopped(self) -> bool:
        return self._n_stopped == self.touched.size

    def results(self, dt: float) -> list[dict]:
        """Every aircraft's metrics (the module docstring's), after a run of integration steps
        of ``dt`` (s)."""
        stopped = np.flatnonzero(~np.isnan(self.stopped_at))
        if stopped.size:
            mains = _points_ned(self.X_stop[stopped], self.points_stop[stopped, 1:3])
            self.stopped_on_runway[stopped] = np.all(
                self.runway.contains(mains[..., 0], mains[..., 1]), axis=1)
        idx = np.flatnonzero(self.touched)
        for i, m in zip(idx, self._contacts(idx, dt), strict=True):
            self.metrics[i] = m
        return [self.result(i) for i in range(self.touched.size)]

    def result(self, i: int) -> dict:
        """Aircraft i's metrics (the module docstring's), once :meth:`results` has computed
        the touchdowns'."""
        if self.metrics[i] is None:
            return {"touched_down": False, "time": float("nan"), "bounced": False,
                    "on_runway": False, "rollout_distance": float("nan"), "stopped": False,
                    "stopped_on_runway": False, "max_wheel_offset": float("nan"),
                    "wing_strike": False, "tipped_over": False,
                    "flare_height": float(self.ap.flare_height[i]),
                    "q_rms_error": float(math.sqrt(self.q_sq[i] / max(self.n_air[i], 1)))}
        d = dict(self.metrics[i])
        d["touched_down"] = True
        d["bounced"] = bool(self.max_lift[i] > BOUNCE_HEIGHT)
        d["stopped"] = bool(not np.isnan(self.stopped_at[i]))
        d["stopped_on_runway"] = bool(self.stopped_on_runway[i])
        d["max_wheel_offset"] = float(self.max_offset[i])
        d["wing_strike"] = bool(self.wing_strike[i])
        d["tipped_over"] = bool(self.tipped[i])
        d["rollout_distance"] = float(self.stopped_at[i] - d["x"])
        d["q_rms_error"] = float(math.sqrt(self.q_sq[i] / self.n_air[i]))
        return d


@njit(cache=True)
def _record_row(X, signals, cmd, wheel_height, airspeed, wow, q, q_cmd, theta_cmd, sink_cmd,
                flaring, row):
    """One control period of :data:`_Recorder.COLUMNS` for every member into ``row`` (K, N)
    (the angles in radians; the booleans as 0 and 1)."""
    for i in range(X.shape[0]):
        row[0, i] = X[i, X_PN]
        row[1, i] = X[i, X_PE]
        row[2, i] = wheel_height[i]
        row[3, i] = airspeed[i]
        row[4, i] = signals[i, S_GROUND_SPEED]
        row[5, i] = signals[i, S_VD]
        row[6, i] = signals[i, S_THETA]
        row[7, i] = signals[i, S_PHI]
        row[8, i] = signals[i, S_PSI]
        row[9, i] = q[i]
        row[10, i] = q_cmd[i]
        row[11, i] = theta_cmd[i]
        row[12, i] = cmd[i, C_ELEVATOR]
        row[13, i] = cmd[i, C_THROTTLE]
        row[14, i] = wow[i]
        row[15, i] = sink_cmd[i]
        row[16, i] = flaring[i]


class _Recorder:
    """The time series of :data:`RECORDED`, one sample per control period (the angles in
    degrees): each period one compiled pass copies the signals into a row, the true gain is
    evaluated then (it needs the aircraft's parameters and faults of the moment), and the
    internal model's coefficients are kept so that its gain is evaluated once, over the whole
    run, at the end (as :meth:`~aimc.controllers.IMC.model_gain_of` does, unchecked)."""

    #: The rows of :func:`_record_row`, then the true gain.
    COLUMNS = ("north", "east", "height", "airspeed", "ground_speed", "sink_rate", "pitch",
               "bank", "heading", "q", "q_cmd", "theta_cmd", "elevator", "throttle", "wow",
               "sink_cmd", "flaring", "true_gain")
    _DEGREES = ("pitch", "bank", "heading", "theta_cmd", "elevator")
    _BOOLEAN = ("wow", "flaring")

    @classmethod
    def bytes_for(cls, inner, batch: int, periods: int) -> int:
        """The bytes a recorder of ``periods`` control periods of ``batch`` members keeps: its
        rows, and for a controller with an internal model its coefficients."""
        per = len(cls.COLUMNS)
        if hasattr(inner, "model_gain"):
            a, b = inner.model_coefficients()
            per += (a.size + b.size) // max(batch, 1)
        return 8 * per * batch * periods

    def __init__(self, w_loop: float, inner, batch: int, periods: int):
        self.w_loop, self.inner, self.batch = w_loop, inner, batch
        #: The rows of every period (periods, len(COLUMNS), N), the first :attr:`n` of them
        #: written.
        self.rows = np.empty((periods, len(self.COLUMNS), batch))
        self.n = 0
        self._model = hasattr(inner, "model_gain")  # IMC and AIMC; a PID has no model
        if self._model:
            a, b = inner.model_coefficients()
            self.a = np.empty((periods, *a.shape))
            self.b = np.empty((periods, *b.shape))

    def sample(self, ac: Aircraft, ap: Autopilot, m: dict, cmd: np.ndarray) -> None:
        row = self.rows[self.n]
        _record_row(ac.X, ac.signals, cmd, ac.wheel_height, ac.airspeed, ac.weight_on_wheels,
                    m["q"], ap.q_cmd, ap.theta_cmd, ap.sink_cmd, ap.flaring, row)
        row[-1] = ac.pitch_gain(self.w_loop)
        if self._model:
            self.a[self.n], self.b[self.n] = self.inner.model_coefficients()
        self.n += 1

    def arrays(self) -> dict:
        rows = self.rows[: self.n]
        out = {k: rows[:, j] for j, k in enumerate(self.COLUMNS)}
        for k in self._BOOLEAN:
            out[k] = out[k] > 0.5
        for k in self._DEGREES:
            out[k] = np.degrees(out[k])
        if self._model and self.n:
            out["model_gain"] = self.inner._model_gain_of(self.a[: self.n], self.b[: self.n],
                                                          self.w_loop)
        else:
            out["model_gain"] = np.full(rows.shape[::2], np.nan)
        return {k: np.ascontiguousarray(out[k]) for k in RECORDED}


def period(ac, ap: Autopilot, watch: _Touchdowns, rec: _Recorder | None, sub: int) -> bool:
    """One control period of :func:`fly` on the object path: the sensors, the autopilot, ``sub``
    integration steps, the roll-out watch and the recorder; returns whether every aircraft
    has stopped."""
    m = ac.measure()
    cmd = ap.step(m, ac.weight_on_wheels | watch.touched)
    watch.pitch_rate_error(ac.X[:, X_Q], ap.q_cmd)
    for _ in range(sub):
        watch.step(ac, cmd)
    watch.ground(ac)
    if rec is not None:
        rec.sample(ac, ap, m, cmd)
    return watch.all_stopped


def default_design(model, track: StandardTrack) -> AutopilotDesign:
    """The design a landing of ``model`` (a flight model: :class:`OwnModel` or
    :class:`~aimc.jsbsim.JSBSimModel`) flies on ``track`` unless given one: on our model of its
    parameter file where it has one (an export flies the design of the file it came from),
    else on the model's own trim and linearisation."""
    params = getattr(model, "params", None)
    return design_autopilot(model if params is None else params, track=track)


def fly(controller: str = "aimc", wind=(0.0, 0.0, 0.0), turbulence: str = "none",
        seed: int = 0, batch: int | None = None, *, params: AircraftParams | None = None,
        design: AutopilotDesign | None = None, track: StandardTrack | None = None,
        t_max: float = 160.0, record: bool = True, dt: float | None = None,
        aimc_options: dict | None = None, sensor_noise: bool = True,
        flare: bool = True, runway: Runway | None = None, faults=None,
        anti_windup: bool = True, engine: str = "aimc", aircraft=None,
        compiled: bool = False) -> LandingResult:
    """Fly the standard track to a stop.

    Parameters
    ----------
    controller : {"imc", "aimc", "pid"}
        The pitch-rate loop.
    wind : (3,) or (N, 3) array_like
        NED wind (m/s), e.g. the paper's (6, 10, 0), or one per member (each member then
        starts trimmed and crabbed for its own).
    turbulence : {"none", "light", "moderate", "severe"}
    seed : int or sequence of int
        Turbulence and sensor noise of member i use seed + i, or ``seed[i]`` given one per
        member (:func:`~aimc.uav.wind.member_seeds`). A member's landing depends only on its
        seed, wind, controller and faults, not on the batch it flies in.
    batch : int, optional
        Number of aircraft (default one, at most :data:`MAX_BATCH`).
    params, design, track : optional
        The aircraft (default: the shipped parameter file), the track (default: Table 2) and
        the autopilot design (default: :func:`design_autopilot` of ``params`` for ``track``;
        a given design must be for the track's landing condition).
    t_max : float
        Simulated time limit (s, in (0, :data:`MAX_TIME`]); the run ends earlier once every
        aircraft has stopped.
    record : bool
        Keep the time series (at the control period).
    dt : float, optional
        Integration step (s, from the design's control period over :data:`MAX_SUBSTEPS` to
        the control period), rounded to divide the control period; default
        :data:`DEFAULT_STEP` or the control period if that is shorter.
    aimc_options : dict, optional
        Passed to :class:`~aimc.autoland.Autopilot`.
    sensor_noise : bool
        Whether the sensors carry the parameter file's noise and bias.
    flare : bool, default True
        Fly the flare of ``design.flare`` (:mod:`aimc.autoland.flare`); False flies Table 2's
        track exactly, as the paper does.
    runway : Runway, optional
        Where a touchdown counts as a landing (default :class:`~aimc.autoland.runway.Runway`);
        the flare starts only from its threshold on.
    faults : list of Fault, optional
        In-flight faults (:mod:`aimc.uav.faults`), e.g.
        ``[ElevatorEffectiveness(0.5, at_height=30.0), GyroBias(0.01, at_time=40.0)]``, or
        :func:`~aimc.uav.faults.parse_faults` of the command-line form.
    anti_windup : bool, default True
        The autopilot's cascade anti-windup (:class:`~aimc.autoland.Autopilot`); False lets
        the pitch and height PIs wind up while the elevator is on a stop.
    engine : {"aimc", "jsbsim"}, default "aimc"
        The flight-dynamics engine: our 6-DOF model (:class:`~aimc.uav.Aircraft`) or JSBSim
        (:class:`~aimc.jsbsim.fleet.JSBSimFleet`), which starts each member trimmed by JSBSim
        and flies JSBSim's own turbulence; the autopilot and the metrics are the same.
    aircraft : str, path or JSBSimModel, optional
        With ``engine="jsbsim"``: a model shipped with JSBSim (``"c172x"``) or a directory
        written by ``aimc aircraft --export-jsbsim``; default the export of ``params``. A
        JSBSim model without a parameter file (``params``, or an export's own) is designed on
        JSBSim's own trim and linearisation (:func:`default_design`) and flies, by default, its
        :meth:`~aimc.jsbsim.JSBSimModel.default_track`: Table 2's heights at 1.3 × its stall
        speed with the steep segment on a 3° glide slope; with one, the design and the track
        are those of the parameter file.
    compiled : bool, default False
        Run the control periods in one compiled loop (:mod:`aimc.autoland.compiled`): the same
        kernels in the same order, so the same landings bit for bit, without a Python call per
        period (campaign chunks fly it). Our engine only: with ``engine="jsbsim"`` the object
        path flies. A batch of at least :data:`SPLIT_BATCH` members without time series
        (``record=False``) flies as one group of members per numba thread
        (``numba.get_num_threads()``, the calling thread's; a campaign's chunk sets it to one),
        each group in a thread of its own: the same landings, final states and duration as
        the whole batch in one thread.
    """
    controller = _checks.choice("controller", controller, INNER)
    engine = _checks.choice("engine", engine, ENGINES)
    if params is not None and not isinstance(params, AircraftParams):
        raise TypeError(f"params must be an AircraftParams; got {type(params).__name__}")
    if engine == "aimc":
        if aircraft is not None:
            raise ValueError("aircraft names a JSBSim model and needs engine='jsbsim'; our "
                             "engine flies params (an AircraftParams)")
        params = params or load_params()
        model = OwnModel(params)
    else:
        from ..jsbsim import open_model  # the JSBSim engine, imported when it is asked for

        model = open_model(aircraft, params)
        params = model.params
    if track is not None and not isinstance(track, StandardTrack):
        raise TypeError(f"track must be a StandardTrack; got {type(track).__name__}")
    if design is not None and not isinstance(design, AutopilotDesign):
        raise TypeError(f"design must be an AutopilotDesign (design_autopilot's); got "
                        f"{type(design).__name__}")
    if aimc_options is not None and not isinstance(aimc_options, Mapping):
        raise TypeError(f"aimc_options must be a mapping (a dict) of AIMC's options; got "
                        f"{type(aimc_options).__name__}")
    record = _checks.boolean("record", record)
    sensor_noise = _checks.boolean("sensor_noise", sensor_noise)
    anti_windup = _checks.boolean("anti_windup", anti_windup)
    t_max = _checks.in_range("t_max", t_max, 0.0, MAX_TIME, low_open=True)
    N = 1 if batch is None else _checks.integer("batch", batch, minimum=1)
    if N > MAX_BATCH:
        raise ValueError(f"batch must be at most {MAX_BATCH:,} landings; got {N:,}")
    track = track or model.default_track()
    design = design or default_design(model, track)
    dt = (min(DEFAULT_STEP, design.dt) if dt is None
          else _checks.in_range("dt", dt, design.dt / MAX_SUBSTEPS, design.dt))
    wind = _checks.finite_array("wind", wind)
    if wind.shape not in ((3,), (N, 3)):
        raise ValueError(f"wind must be a NED vector of 3 numbers or one per member, shape "
                         f"({N}, 3); got shape {wind.shape}")
    if wind_speed(wind) > MAX_WIND:
        raise ValueError(f"wind must be at most {MAX_WIND:g} m/s (each member's); got "
                         f"{wind.tolist() if wind.ndim == 1 else 'a member faster'}")
    flare = _checks.boolean("flare", flare)
    compiled = _checks.boolean("compiled", compiled)
    runway = Runway() if runway is None else runway
    if not isinstance(runway, Runway):
        raise TypeError(f"runway must be a Runway; got {type(runway).__name__}")
    sub = max(1, round(design.dt / dt))
    periods = round(t_max / design.dt)
    setup = dict(model=model, params=params, design=design, track=track, controller=controller,
                 turbulence=turbulence, sub=sub, sensor_noise=sensor_noise, faults=faults,
                 aimc_options=aimc_options, flare=flare, anti_windup=anti_windup,
                 runway=runway, record=record, periods=periods, engine=engine)
    compiled = compiled and engine == "aimc" and periods > 1
    groups = _groups(N) if compiled and not record else 1
    if groups > 1:
        try:
            return _fly_groups(setup, wind, seed, N, groups)
        except Exception:  # flown again whole below: its error names the batch's member
            pass
    flight = _Flight(wind=wind, seed=seed, N=N, **setup)
    flight.run(compiled)
    return flight.result(wind)


#: From this many members a compiled batch without time series flies as one group per numba
#: thread, each group in a thread of its own (:func:`_fly_groups`).
SPLIT_BATCH = 64


def physical_memory() -> float:
    """The machine's physical memory (bytes; inf where the system does not say): what a
    recorded run may keep at most (numpy allocates lazily, so a larger allocation may succeed
    and the process be killed later)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return math.inf


def _groups(N: int) -> int:
    """How many groups a compiled batch of N members flies in: one per numba thread from
    :data:`SPLIT_BATCH` members on (more if a group would reach :data:`PARALLEL_BATCH`, where
    the first period's kernels would take their threaded builds), else one."""
    threads = numba.get_num_threads()
    if threads < 2 or N < SPLIT_BATCH:
        return 1
    per_thread = math.ceil(N / (threads * (PARALLEL_BATCH - 1)))
    return min(N, threads * per_thread)


def _fly_groups(setup: dict, wind: np.ndarray, seed, N: int, groups: int) -> LandingResult:
    """:func:`fly`'s compiled batch as ``groups`` contiguous groups of members, each flown in a
    thread (the compiled loop releases the GIL), the result the whole batch's: a member's
    landing does not depend on the batch it flies in, and a group whose members all stopped
    before the others' flies on, as in the whole batch, until the last one stops (or
    ``t_max``), so that its final states and the duration are the whole batch's too. An error
    in a group (whose messages would number the group's members) has :func:`fly` fly the batch
    again in one thread, which raises it as a batch in one thread does."""
    seeds = member_seeds(seed, N)
    parts = np.array_split(np.arange(N), groups)
    winds = [wind[idx] if wind.ndim == 2 else wind for idx in parts]
    flights = [_Flight(wind=w, seed=[int(v) for v in seeds[idx]], N=idx.size, **setup)
               for w, idx in zip(winds, parts, strict=True)]
    with ThreadPoolExecutor(max_workers=numba.get_num_threads()) as pool:
        list(pool.map(lambda f: f.run(True), flights))
        last = max(f.flown for f in flights)
        list(pool.map(lambda f: f.run(True, until=last), flights))
    results = [f.result(w) for f, w in zip(flights, winds, strict=True)]
    first = results[0]
    return LandingResult(metrics=[m for r in results for m in r.metrics],
                         final_state=np.concatenate([r.final_state for r in results]),
                         controller=first.controller, wind=_as_tuple(wind),
                         glide_path_shift=first.glide_path_shift, faults=first.faults,
                         fault_times=np.concatenate([r.fault_times for r in results], axis=1),
                         duration=first.duration)


class _Flight:
    """One batch of :func:`fly`: the aircraft, the autopilot, the touchdown watch and the
    recorder, flown period by period (:meth:`run`) and turned into a :class:`LandingResult`."""

    def __init__(self, *, model, params, design, track, controller, turbulence, sub,
                 sensor_noise, faults, aimc_options, flare, anti_windup, runway, record,
                 periods, engine, wind, seed, N):
        self.design, self.controller, self.sub, self.periods = design, controller, sub, periods
        self.flown, self.stopped = 0, False
        h = design.dt / sub
        air = Wind(wind, turbulence, seed=seed, batch=N)
        if engine == "aimc":
            self.ac = Aircraft(params, batch=N, dt=h, wind=air, seed=seed,
                               sensors=sensor_noise, faults=faults)
        else:
            self.ac = model.fleet(batch=N, dt=h, wind=air, seed=seed, sensors=sensor_noise,
                                  faults=faults)
        self.ap = Autopilot(design, controller, track, aimc_options, batch=N, flare=flare,
                            anti_windup=anti_windup, runway=runway)
        self.ac.reset(_initial_states(model, wind, track, self.ap.shift))
        self.watch = _Touchdowns(N, model.airframe, self.ap, w_loop=1.0 / design.lam_q,
                                 runway=runway)
        self.rec = None
        if record:
            need = _Recorder.bytes_for(self.ap.inner, N, periods)
            try:
                if need > physical_memory():
                    raise MemoryError
                self.rec = _Recorder(1.0 / design.lam_q, self.ap.inner, N, periods)
            except MemoryError:
                raise ValueError(
                    f"record=True keeps {periods:,} control periods of {N:,} landings "
                    f"({need / 2**30:.3g} GiB), more than this machine's memory holds: lower "
                    f"t_max or batch, or pass record=False"
                ) from None

    def run(self, compiled: bool, until: int | None = None) -> None:
        """Fly until every member has stopped or ``t_max``; with ``until``, on to that many
        periods (or ``t_max``) whether they have stopped or not."""
        end = self.periods if until is None else min(until, self.periods)
        if self.flown >= end or (self.stopped and until is None):
            return
        args = (self.ac, self.ap, self.watch, self.rec, self.sub)
        if compiled and self.flown == 0:
            self.stopped = period(*args)
            self.flown = 1
        if compiled:
            if not self.stopped or until is not None:
                from .compiled import _run_loop  # the loop in one call

                self.flown += _run_loop(*args, end - self.flown, until_stopped=until is None)
                self.stopped = self.stopped or self.watch.all_stopped
            return
        while self.flown < end:
            self.stopped = period(*args)
            self.flown += 1
            if self.stopped and until is None:
                return

    def result(self, wind: np.ndarray) -> LandingResult:
        ac, ap, watch, rec = self.ac, self.ap, self.watch, self.rec
        result = LandingResult(metrics=watch.results(ac.dt),
                               final_state=ac.X.copy(), controller=self.controller,
                               wind=_as_tuple(wind), glide_path_shift=ap.shift,
                               faults=ac.faults.faults,
                               fault_times=ac.faults.triggered_at.copy(), duration=ac.time)
        if rec is not None:
            result.series = rec.arrays()
            result.t = np.arange(1, len(result.series["north"]) + 1) * self.design.dt
        if self.controller == "aimc" and rec is not None:
            result.series["supervisor"] = ap.inner.summary()
        return result
