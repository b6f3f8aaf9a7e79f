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
included), ground speed, pitch and bank, and the time. ``bounced`` is true if the wheels rise
more than 5 cm off the runway after touchdown; ``rollout_distance`` is the distance from
touchdown to where the ground speed falls below 0.5 m/s (nan if the run ends first).
``q_rms_error`` (rad/s) measures the pitch-rate loop in the air: the rms of the aircraft's true
pitch rate minus the autopilot's pitch-rate command over the control periods before touchdown.
With AIMC, ``model_gain`` is the gain |Gm(e^{jω dt})| of the internal model in use at
touchdown at the loop bandwidth ω = 1/λ0 (compare ``design.arx_nominal``'s and the aircraft's),
and ``lambda`` the filter time constant then in use (eq. 17).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _checks
from ..uav.aircraft import Aircraft
from ..uav.dynamics import X_PD, X_PE, X_PN, X_Q, X_U, X_W, quaternion_to_euler, rotation_matrices
from ..uav.params import AircraftParams, load_params
from ..uav.trim import trim
from ..uav.wind import Wind
from .autopilot import INNER, Autopilot
from .loop_design import AutopilotDesign, design_autopilot
from .track import StandardTrack

START_BEFORE_ARRIVAL = 300.0  # m
STOP_SPEED = 0.5  # m/s
BOUNCE_HEIGHT = 0.05  # m
SUBSTEPS = 2

RECORDED = ("north", "east", "height", "airspeed", "ground_speed", "sink_rate", "pitch",
            "bank", "heading", "q", "q_cmd", "theta_cmd", "elevator", "throttle", "wow")


@dataclass
class LandingResult:
    """Touchdown metrics (one dict per aircraft), the final states (N, 17) and, when recorded,
    the time series."""

    metrics: list[dict]
    final_state: np.ndarray | None = None
    t: np.ndarray | None = None
    series: dict = field(default_factory=dict)
    controller: str = ""
    wind: tuple = (0.0, 0.0, 0.0)


def initial_state(params: AircraftParams, wind, track: StandardTrack) -> np.ndarray:
    """Level flight at the arrival height, crabbed to fly north at the track's ground speed."""
    wind = np.asarray(wind, dtype=float)
    air = np.array([track.ground_speed - wind[0], -wind[1]])
    va = float(np.hypot(*air))
    heading = math.atan2(air[1], air[0])
    point = trim(params, va, 0.0, track.arrival_height)
    X = point.state.copy()
    c, s = math.cos(heading / 2), math.sin(heading / 2)
    q0, q1, q2, q3 = X[6:10]
    X[6:10] = [c * q0 - s * q3, c * q1 - s * q2, c * q2 + s * q1, c * q3 + s * q0]  # yaw first
    R = rotation_matrices(X[6:10])
    X[X_U: X_W + 1] += R.T @ wind  # ground-relative body velocity
    X[X_PN] = track.arrival - START_BEFORE_ARRIVAL
    X[X_PE] = 0.0
    X[X_PD] = -(track.arrival_height + params["gear"]["left_main"][2] * math.cos(point.theta))
    return X


def touchdown_metrics(X: np.ndarray, wind_ned: np.ndarray, gust: np.ndarray, t: float,
                      params: AircraftParams) -> dict:
    """The touchdown numbers of the module docstring from one aircraft's state (17,)."""
    R = rotation_matrices(X[6:10])
    gear = params["gear"]
    main = 0.5 * (np.asarray(gear["left_main"]) + np.asarray(gear["right_main"]))
    pos = X[X_PN: X_PD + 1] + R @ main
    v_ned = R @ X[X_U: X_W + 1]
    v_air = v_ned - wind_ned - R @ gust
    euler = quaternion_to_euler(X[6:10])
    return {"x": float(pos[0]), "y": float(pos[1]), "sink_rate": float(v_ned[2]),
            "airspeed": float(np.linalg.norm(v_air)),
            "ground_speed": float(np.hypot(v_ned[0], v_ned[1])),
            "pitch_deg": float(math.degrees(euler[1])), "bank_deg": float(math.degrees(euler[0])),
            "heading_deg": float(math.degrees(euler[2])), "time": float(t)}


def _contact_fraction(h_before: float, h_after: float) -> float:
    """Where in the step the lowest wheel reached the runway (linear in its height)."""
    if not h_before > 0.0:
        return 0.0
    return float(min(max(h_before / (h_before - h_after), 0.0), 1.0))


def _interpolate(before: dict, after: dict, f: float) -> dict:
    return {k: (1.0 - f) * before[k] + f * after[k] for k in after}


def fly(controller: str = "aimc", wind=(0.0, 0.0, 0.0), turbulence: str = "none",
        seed: int = 0, batch: int | None = None, *, params: AircraftParams | None = None,
        design: AutopilotDesign | None = None, track: StandardTrack | None = None,
        t_max: float = 160.0, record: bool = True, dt: float = 0.01,
        aimc_options: dict | None = None, sensor_noise: bool = True) -> LandingResult:
    """Fly the standard track to a stop.

    Parameters
    ----------
    controller : {"imc", "aimc", "pid"}
        The pitch-rate loop.
    wind : (3,) array_like
        NED wind (m/s), e.g. the paper's (6, 10, 0).
    turbulence : {"none", "light", "moderate", "severe"}
    seed : int
        Turbulence and sensor noise of member i use seed + i.
    batch : int, optional
        Number of aircraft (default one).
    params, design, track : optional
        The aircraft (default: the shipped parameter file), the autopilot design (default:
        :func:`design_autopilot` of ``params``) and the track (default: Table 2).
    t_max : float
        Simulated time limit (s); the run ends earlier once every aircraft has stopped.
    record : bool
        Keep the time series (at the control period).
    dt : float
        Integration step (s), rounded to divide the control period.
    aimc_options : dict, optional
        Passed to :class:`~aimc.autoland.Autopilot`.
    sensor_noise : bool
        Whether the sensors carry the parameter file's noise and bias.
    """
    controller = _checks.choice("controller", controller, INNER)
    params = params or load_params()
    design = design or design_autopilot(params)
    track = track or StandardTrack()
    t_max = _checks.positive("t_max", t_max)
    dt = _checks.positive("dt", dt)
    N = 1 if batch is None else _checks.integer("batch", batch, minimum=1)
    wind = _checks.finite_array("wind", wind, ndim=1)
    if wind.shape != (3,):
        raise ValueError(f"wind must be a NED vector of 3 numbers; got shape {wind.shape}")
    sub = max(1, round(design.dt / dt))
    h = design.dt / sub
    ac = Aircraft(params, batch=N, dt=h, wind=Wind(wind, turbulence, seed=seed), seed=seed,
                  sensors=sensor_noise)
    ac.reset(initial_state(params, wind, track))
    ap = Autopilot(design, params, controller, track, aimc_options)
    ap.reset(N)
    touched = np.zeros(N, dtype=bool)
    metrics: list[dict | None] = [None] * N
    max_lift = np.zeros(N)
    stopped_at = np.full(N, np.nan)
    q_sq = np.zeros(N)
    n_air = np.zeros(N)
    n_steps = round(t_max / design.dt)
    w_loop = 1.0 / design.lam_q
    rec = {k: [] for k in RECORDED} if record else None
    t = 0.0
    for _ in range(n_steps):
        m = ac.measure()
        wow_meas = ac.weight_on_wheels | touched
        cmd = ap.step(m, wow_meas)
        airborne = ~touched
        q_sq += np.where(airborne, (ac.X[:, X_Q] - ap.q_cmd) ** 2, 0.0)
        n_air += airborne
        for _ in range(sub):
            if not touched.all():  # the state before the step, for the touchdown instant
                X_before, h_before = ac.X.copy(), ac.wheel_height
            ac.step(cmd)
            t += h
            wow = ac.weight_on_wheels
            new = wow & ~touched
            for i in np.flatnonzero(new):
                wind_i, gust_i = ac.wind.ned[i], ac.wind.gust[i]
                f = _contact_fraction(h_before[i], ac.wheel_height[i])
                metrics[i] = _interpolate(
                    touchdown_metrics(X_before[i], wind_i, gust_i, t - h, params),
                    touchdown_metrics(ac.X[i], wind_i, gust_i, t, params), f)
                if controller == "aimc":
                    model = ap.inner.current_model(i)
                    metrics[i]["model_gain"] = float(abs(model.frequency_response([w_loop])[0]))
                    metrics[i]["lambda"] = float(ap.inner.log["lam"][i])
            touched |= wow
            max_lift = np.where(touched & ~new, np.maximum(max_lift, ac.wheel_height), max_lift)
        sig = ac.signals
        gs = sig[:, 5]
        stop = touched & np.isnan(stopped_at) & (gs < STOP_SPEED)
        stopped_at[stop] = ac.X[stop, X_PN]
        if rec is not None:
            rec["north"].append(ac.X[:, X_PN].copy())
            rec["east"].append(ac.X[:, X_PE].copy())
            rec["height"].append(ac.wheel_height)
            rec["airspeed"].append(ac.airspeed)
            rec["ground_speed"].append(gs.copy())
            rec["sink_rate"].append(sig[:, 11].copy())
            rec["pitch"].append(np.degrees(sig[:, 2]))
            rec["bank"].append(np.degrees(sig[:, 1]))
            rec["heading"].append(np.degrees(sig[:, 3]))
            rec["q"].append(m["q"].copy())
            rec["q_cmd"].append(ap.q_cmd.copy())
            rec["theta_cmd"].append(np.degrees(ap.theta_cmd))
            rec["elevator"].append(np.degrees(cmd[:, 0]))
            rec["throttle"].append(cmd[:, 3].copy())
            rec["wow"].append(ac.weight_on_wheels)
        if np.all(~np.isnan(stopped_at)):
            break
    out = []
    for i in range(N):
        if metrics[i] is None:
            out.append({"touched_down": False, "time": float("nan"), "bounced": False,
                        "rollout_distance": float("nan"), "stopped": False,
                        "q_rms_error": float(math.sqrt(q_sq[i] / max(n_air[i], 1)))})
            continue
        d = dict(metrics[i])
        d["touched_down"] = True
        d["bounced"] = bool(max_lift[i] > BOUNCE_HEIGHT)
        d["stopped"] = bool(not np.isnan(stopped_at[i]))
        d["rollout_distance"] = float(stopped_at[i] - d["x"])
        d["q_rms_error"] = float(math.sqrt(q_sq[i] / n_air[i]))
        out.append(d)
    result = LandingResult(metrics=out, final_state=ac.X.copy(), controller=controller,
                           wind=tuple(wind.tolist()))
    if rec is not None:
        result.t = np.arange(1, len(rec["north"]) + 1) * design.dt
        result.series = {k: np.array(v) for k, v in rec.items()}
    if controller == "aimc" and record:
        result.series["supervisor"] = ap.inner.summary()
    return result
