"""The landing autopilot of the paper's Figure 5, for a batch of aircraft.

Longitudinal, in the air::

    height error (track − main-wheel height) ─PID→ θ_cmd = θ_ff + …
    θ_cmd − θ ─PID→ q_cmd
    q_cmd, q ─[IMC | AIMC | PID]→ u,   δe = δe_ff − u          (Gm = −q/δe, eq. 35)
    track ground speed − ground speed ─PI→ δT = δT_ff + …

With the flare (``flare=True``, :mod:`aimc.autoland.flare`) the glide path is moved back by the
flare's distance and, on the shallow segment below the flare height, the height loop gives way
to the sink-rate loop::

    −s_cmd(t) − ḣ ─PI→ θ_cmd          s_cmd from the sink at the flare's start to s_td
    throttle: from its value at the flare's start to idle over ``throttle_time``

With the flare the wheels' height, for the height loop as for the flare, comes from the
altimeter (``agl``, 0.02 m of noise against the height sensor's 0.05 m) while it has a reading
(below 40 m), else from the height sensor; the sink-rate PI tracks the pitch command until the
flare starts, so that it takes over without a bump.

Lateral, in the air: cross-track error ─P→ course command; course error ─PI→ bank command;
bank error ─PID→ aileron; rudder: yaw damper on washed-out yaw rate.

The aircraft crabs into a crosswind (the course loop flies the ground track and the yaw damper
keeps the turn coordinated) and is **not de-crabbed** before touchdown: a decrab with the rudder
would need about 15° of sideslip and over 20° of bank in the paper's 10 m/s crosswind, with the
wing tip 1.2 m lower, at a few metres of height. The main wheels touch down in the crab; on the
ground the wheels' side friction and the rudder, now steering the heading onto the runway,
straighten the aircraft.

On the ground (from the first weight-on-wheels): throttle idle, the pitch command ramps to −1°
(nose wheel pressed down, lift off the wing) over 0.5 s (the flare's ``derotation_time``,
0.15 s, with the flare), then the elevator goes neutral; brakes on after 1 s; the ailerons hold
the wings level with the roll loop's gains scheduled on dynamic pressure and an integral
against the crosswind's rolling moment; the nose wheel and the rudder steer the heading toward
the centreline.

The feed-forward terms come from still-air trims at the track's ground speed (as airspeed):
δe_ff, δT_ff and the steep segment's θ_ff from the design's landing condition (the track's steep
descent, :func:`~aimc.autoland.loop_design.landing_condition`), the level segment's θ_ff from
level flight at the arrival height, the shallow segment's from its slope two thirds of the way
up it (:func:`pitch_feed_forward`); the integrators absorb what the wind changes. Every loop
runs at the design's control period on (N,) arrays.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from ..controllers import AIMC, IMC, PID
from ..design.pid_rules import PIDGains
from ..uav.dynamics import (
    C_AILERON,
    C_BRAKE,
    C_ELEVATOR,
    C_NOSE_STEER,
    C_RUDDER,
    C_THROTTLE,
    N_CMD,
)
from ..uav.gear import pitch_limits
from ..uav.params import AircraftParams
from ..uav.trim import stall_speed, trim
from .loop_design import ROLL_WN, AutopilotDesign, landing_condition
from .track import StandardTrack

INNER = ("imc", "aimc", "pid")
#: Corners (rad/s) of the band-pass filter on the AIMC estimator's data. The high-pass at
#: 1 rad/s removes the trim offset between the nominal feed-forward elevator and the one the
#: flight needs (a constant input with zero pitch rate, which would pull the estimate toward
#: zero gain) and the phugoid (0.28 rad/s). The low-pass at 25 rad/s, three times the short
#: period, removes the gyro noise: sampled at 50 Hz the short period moves q little from one
#: sample to the next, and unfiltered white noise on q in the regressor biased the least-squares
#: estimate to a fifth of the true gain at the loop bandwidth (the supervisor's lower limit).
PREFILTER = (1.0, 25.0)
Q_MAX = math.radians(20.0)  # pitch-rate command limit (rad/s)
THETA_LIMITS = (math.radians(-10.0), math.radians(12.0))
#: In the flare the pitch command stays between the nose-wheel-first attitude and the
#: tail-strike attitude less this margin (:func:`~aimc.uav.gear.pitch_limits`).
TAIL_MARGIN = math.radians(2.0)
#: The pitch and height loops track the pitch rate and pitch flown once the inner loop's output
#: (the elevator) has been on a stop this long (s): the elevator held there, not a sample of
#: noise that touches it.
STOP_HOLD = 0.1
BANK_MAX = math.radians(20.0)
COURSE_MAX = math.radians(30.0)
WASHOUT = 1.0  # s, yaw-damper washout
GROUND_PITCH_RAMP = 0.5  # s: the nose comes down quickly to take the lift off the wing
THETA_GROUND = math.radians(-1.0)  # pitch command on the ground: nose wheel pressed down
BRAKE_DELAY = 1.0  # s
ELEVATOR_RELEASE = 0.5  # s after the derotation
NOSE_STEER_GAIN = 1.0  # nose-wheel angle per heading error
AILERON_SCHEDULE_MAX = 10.0
GROUND_ROLL_TI_FACTOR = 4.0  # the ground roll loop's integral time, × 1/ωn of the roll design
#: Where on the shallow segment its pitch feed-forward is trimmed, as a fraction of the
#: segment's height (10 m on Table 2's track). The air's density changes by 0.15 % over the
#: segment, which moves the trim pitch by well under 0.01°: any height on it would do.
SHALLOW_TRIM_FRACTION = 2.0 / 3.0


def _limit(x, lo, hi):
    """np.clip without its dispatch overhead (this runs seven times per control period)."""
    return np.minimum(np.maximum(x, lo), hi)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _pi(g):
    """The proportional and integral part of a PID."""
    return PIDGains(g.kp, g.ti)


def pitch_feed_forward(params: AircraftParams, track: StandardTrack,
                       design: AutopilotDesign) -> dict[str, float]:
    """θ_ff (rad) for each segment of ``track``: still-air trims at its ground speed (as
    airspeed) — level flight at the arrival height, the steep descent of the design's landing
    condition, and the shallow slope (tan γ = −shallow_slope) at
    :data:`SHALLOW_TRIM_FRACTION` of the shallow segment's height."""
    v = track.ground_speed
    return {
        "level": trim(params, v, 0.0, track.arrival_height).theta,
        "steep": design.landing.theta,
        "shallow": trim(params, v, -math.atan(track.shallow_slope),
                        SHALLOW_TRIM_FRACTION * track.shallow_height).theta,
    }


class Autopilot:
    """Guidance and control for N aircraft flying the standard track.

    Parameters
    ----------
    design : AutopilotDesign
        Gains and models (:func:`~aimc.autoland.loop_design.design_autopilot`).
    params : AircraftParams
        The aircraft (gear geometry and surface limits are read from it).
    inner : {"imc", "aimc", "pid"}
        The pitch-rate controller.
    track : StandardTrack, optional
        Default: Table 2's. The design must be for its landing condition
        (``design_autopilot(params, track=track)``), else ``ValueError``.
    aimc_options : dict, optional
        Extra options for :class:`~aimc.AIMC` (default: adaptive λ and MRAC compensation on,
        as in the paper, forgetting 0.995, the estimator's data band-passed to 1–25 rad/s).
    batch : int, default 1
        Number of aircraft: measurements and commands have a leading axis of this length.
    flare : bool, default False
        Fly the flare of ``design.flare`` (False: Table 2's track exactly, as the paper).
    anti_windup : bool, default False
        Cascade anti-windup: once the inner loop's output (the elevator) has been on a stop for
        :data:`STOP_HOLD`, the pitch PI tracks the output that would have commanded the pitch
        rate flown and the height PI the one that would have commanded the pitch flown (their
        back-calculation, :meth:`~aimc.PID.applied`), instead of winding up against an elevator
        that cannot move further (docs/faults.md measures it).

    Attributes
    ----------
    elevator_ff, throttle_ff : float
        The feed-forward elevator (rad) and throttle (0–1) of the design's landing condition.
    theta_ff : dict
        The pitch feed-forward (rad) per segment, ``"level"``, ``"steep"``, ``"shallow"``
        (:func:`pitch_feed_forward`).
    shift : float
        How far (m) the glide path is moved back for the flare (0 without it).
    flaring : numpy.ndarray of bool
        Which aircraft are in the flare (or past it); ``flare_height`` the wheels' measured
        height (m) at its start (nan before).
    """

    def __init__(self, design: AutopilotDesign, params: AircraftParams, inner: str = "aimc",
                 track: StandardTrack | None = None, aimc_options: dict | None = None, *,
                 batch: int = 1, flare: bool = False, anti_windup: bool = False):
        self.design = design
        self.inner_kind = _checks.choice("inner", inner, INNER)
        self.track = track or StandardTrack()
        self.batch = _checks.integer("batch", batch, minimum=1)
        self.flare = design.flare if _checks.boolean("flare", flare) else None
        self.anti_windup = _checks.boolean("anti_windup", anti_windup)
        self.shift = 0.0 if self.flare is None else design.flare_touchdown.offset
        self._derotation = (GROUND_PITCH_RAMP if self.flare is None
                            else self.flare.derotation_time)
        if self.flare is not None:
            self._v_min = self.flare.min_airspeed * stall_speed(params)[0]
        land = design.landing
        want = landing_condition(self.track)
        if (land.airspeed, land.gamma) != (want["airspeed"], want["gamma"]):
            raise ValueError(
                f"design is for a landing at {land.airspeed:g} m/s, γ = "
                f"{math.degrees(land.gamma):.3f}°, but the track flies {want['airspeed']:g} m/s, "
                f"γ = {math.degrees(want['gamma']):.3f}°: design it with "
                f"design_autopilot(params, track=track)")
        dt = self.dt = design.dt
        N = self.batch
        lim = math.radians(params["surfaces"]["elevator_limit_deg"])
        self.elevator_ff, self.throttle_ff = land.elevator, land.throttle
        self.theta_ff = pitch_feed_forward(params, self.track, design)
        # u = δe_ff − δe within the surface
        u_limits = (self.elevator_ff - lim, self.elevator_ff + lim)
        eps = 1e-9 * lim
        self._u_lo, self._u_hi = u_limits[0] + eps, u_limits[1] - eps
        if self.inner_kind == "imc":
            self.inner = IMC(design.arx_nominal, design.lam_q, dt, batch=N, limits=u_limits)
        elif self.inner_kind == "aimc":
            opts = {"adaptive_lambda": {"memory": "cumulative", "lam_max": 2.0 * design.lam_q},
                    "mrac": True, "forgetting": 0.995, "prefilter": PREFILTER}
            opts.update(aimc_options or {})
            self.inner = AIMC(design.arx_nominal, design.lam_q, dt, batch=N, limits=u_limits,
                              **opts)
        else:
            self.inner = PID(design.inner_pid, dt, batch=N, limits=u_limits)
        # The derivative terms of the pitch and height loops act on measured rates (the gyro's q
        # for dθ/dt, the vertical velocity for dh/dt) instead of differentiating noisy angles
        # and heights: the PIDs run as PI and the rate terms are added here.
        self.pitch = PID(_pi(design.pitch), dt, batch=N, limits=(-Q_MAX, Q_MAX))
        self.height = PID(_pi(design.height), dt, batch=N,
                          limits=(THETA_LIMITS[0] - 0.2, THETA_LIMITS[1]))
        self.k_pitch_rate = design.pitch.kp * design.pitch.td
        self.k_sink = design.height.kp * design.height.td
        # the flare's sink-rate loop on ḣ (r = −s_cmd, y = −vd); tt = dt: until the flare it
        # tracks the pitch command in one period, so that it starts without a bump
        nose_first, tail_strike = pitch_limits(params)
        self.flare_pitch = (max(THETA_LIMITS[0], nose_first),
                            min(THETA_LIMITS[1], tail_strike - TAIL_MARGIN))
        self.sink = PID(design.sink, dt, batch=N, tt=dt, limits=self.flare_pitch)
        self.speed = PID(design.speed, dt, batch=N,
                         limits=(-self.throttle_ff, 1.0 - self.throttle_ff))
        ail = self.aileron_limit = math.radians(params["surfaces"]["aileron_limit_deg"])
        self.roll = PID(design.roll, dt, batch=N, limits=(-ail, ail))
        g = design.roll
        self.roll_ground = PID(PIDGains(g.kp, GROUND_ROLL_TI_FACTOR / ROLL_WN, g.td, g.tau_f),
                               dt, batch=N, limits=(-ail, ail))
        self._v_land = land.airspeed
        self.course = PID(design.course, dt, batch=N, limits=(-BANK_MAX, BANK_MAX))
        self.cross = PID(design.track, dt, batch=N, limits=(-COURSE_MAX, COURSE_MAX))
        self.rudder_limit = math.radians(params["surfaces"]["rudder_limit_deg"])
        self.steer_limit = math.radians(params["gear"]["nose_steer_limit_deg"])
        gear = params["gear"]
        self.main_x = 0.5 * (gear["left_main"][0] + gear["right_main"][0])
        self.main_z = 0.5 * (gear["left_main"][2] + gear["right_main"][2])
        self.reset()

    def reset(self) -> None:
        """Zero every loop and forget the touchdown."""
        N = self.batch
        for c in (self.inner, self.pitch, self.height, self.sink, self.speed, self.roll,
                  self.roll_ground, self.course, self.cross):
            c.reset()
        self.flaring = np.zeros(N, dtype=bool)
        self.t_flare = np.zeros(N)
        self.flare_height = np.full(N, np.nan)
        self._sink0 = np.zeros(N)
        self._thr0 = np.zeros(N)
        self._thr = np.full(N, self.throttle_ff)
        self.sink_cmd = np.zeros(N)
        self._sink_f = np.zeros(N)  # the measured sink rate, low-passed
        if self.flare is not None:
            self._sink_a = self.dt / (self.flare.sink_filter + self.dt)
        self.on_ground = np.zeros(N, dtype=bool)
        self.t_ground = np.zeros(N)
        self.theta_touch = np.zeros(N)
        self._r_low = np.zeros(N)
        self._zeros = np.zeros(N)  # read-only references and measurements of the loops
        self._ground_speed = np.full(N, self.track.ground_speed)
        self._washout = self.dt / (WASHOUT + self.dt)  # the yaw damper's washout per period
        self.q_cmd = np.zeros(N)
        self.theta_cmd = np.zeros(N)
        self._stop_time = np.zeros(N)  # how long the inner loop's output has been on a stop
        self.commands = np.zeros((N, N_CMD))
        self._primed = False

    def track_height(self, north) -> np.ndarray:
        """The glide path's height (m) at ``north``: the track, moved back by :attr:`shift`."""
        return self.track.height(north + self.shift)

    def _prime(self, m: dict) -> None:
        """Bumpless start of the loops whose derivatives act on measurements."""
        self.height.prime(self.track_height(m["north"]), self.wheel_height(m))
        self.pitch.prime(m["theta"], m["theta"])
        self._sink_f = np.array(m["vd"], dtype=float)
        self.speed.prime(self._ground_speed, m["ground_speed"])
        self.roll.prime(np.zeros(self.batch), m["phi"])
        self.cross.prime(np.zeros(self.batch), m["east"])
        self._primed = True

    def wheel_height(self, m: dict, height: np.ndarray | None = None) -> np.ndarray:
        """Height of the main wheels from a measured height of the centre of gravity (default
        the height sensor's) and the attitude."""
        h = m["height"] if height is None else height
        return (h - self.main_x * np.sin(m["theta"])
                - self.main_z * np.cos(m["theta"]) * np.cos(m["phi"]))

    def _flare(self, m: dict, h: np.ndarray, x_track: np.ndarray, air: np.ndarray,
               theta_air: np.ndarray, thr_air: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pitch command and throttle with the flare, from the measurements, the wheels'
        height ``h`` and the position along the track: who starts it this period, the
        sink-rate loop for those in it (:mod:`aimc.autoland.flare`)."""
        fl, dt = self.flare, self.dt
        self._sink_f += self._sink_a * (m["vd"] - self._sink_f)
        sink = self._sink_f
        self.sink_cmd = sink
        # the sink-rate PI runs (tracking the pitch command until its member flares) every
        # period for every member: skipping it while nobody is near the flare would make a
        # member's numbers depend on the others in its batch
        start = (~self.flaring & air & (x_track >= self.track.shallow_start)
                 & (h <= fl.height(sink)))
        if start.any():
            self.flaring |= start
            self._sink0 = np.where(start, sink, self._sink0)
            self._thr0 = np.where(start, self._thr, self._thr0)
            self.flare_height = np.where(start, h, self.flare_height)
        self.t_flare = np.where(self.flaring, self.t_flare + dt, 0.0)
        t = self.t_flare - dt  # 0 in the period the flare starts
        self.sink_cmd = np.where(self.flaring, fl.sink_command(t, self._sink0), sink)
        theta_sink = self.sink.advance(-self.sink_cmd, -sink)
        theta = np.where(self.flaring, theta_sink, theta_air)
        self.sink.applied(theta)
        theta = np.where(self.flaring, _limit(
            theta + self.design.sink_feed_forward * (self._sink0 - self.sink_cmd),
            *self.flare_pitch), theta)
        if fl.throttle_time > 0:
            retard = np.maximum(1.0 - t / fl.throttle_time, 0.0)
        else:
            retard = 0.0
        # no retard below the lowest airspeed: there the speed loop keeps the throttle
        retarding = self.flaring & (m["airspeed"] >= self._v_min)
        thr = np.where(retarding, self._thr0 * retard, thr_air)
        return theta, thr

    def step(self, m: dict, wow: np.ndarray) -> np.ndarray:
        """One control period: measurements (:mod:`aimc.uav.sensors`) and weight-on-wheels in,
        commands (N, 6) out."""
        dt = self.dt
        if not self._primed:
            self._prime(m)
        newly = wow & ~self.on_ground
        self.theta_touch = np.where(newly, m["theta"], self.theta_touch)
        self.on_ground |= wow
        self.t_ground = np.where(self.on_ground, self.t_ground + dt, 0.0)
        air = ~self.on_ground
        # ---- longitudinal ----------------------------------------------------------------
        x = m["north"] + self.shift  # along the track
        h_track = self.track.height(x)
        seg_ff = np.where(x < self.track.arrival, self.theta_ff["level"],
                          np.where(x < self.track.shallow_start, self.theta_ff["steep"],
                                   self.theta_ff["shallow"]))
        h_meas = self.wheel_height(m)
        if self.flare is not None:
            agl = m["agl"]
            h_meas = np.where(np.isfinite(agl), self.wheel_height(m, agl), h_meas)
        height_out = self.height.advance(h_track, h_meas)
        theta_air = seg_ff + height_out + self.k_sink * m["vd"]  # −kp td dh/dt, dh/dt = −vd
        v_meas = np.where(air, m["ground_speed"], self.track.ground_speed)
        thr_air = self.throttle_ff + self.speed.advance(self._ground_speed, v_meas)
        if self.flare is not None:
            theta_air, thr_air = self._flare(m, h_meas, x, air, theta_air, thr_air)
        self._thr = thr_air
        ramp = _limit(self.t_ground / self._derotation, 0.0, 1.0)
        theta_ground = self.theta_touch + (THETA_GROUND - self.theta_touch) * ramp
        self.theta_cmd = _limit(np.where(air, theta_air, theta_ground), *THETA_LIMITS)
        pitch_out = self.pitch.advance(self.theta_cmd, m["theta"])
        self.q_cmd = _limit(pitch_out - self.k_pitch_rate * m["q"], -Q_MAX, Q_MAX)
        u = self.inner.advance(self.q_cmd, m["q"])
        # cascade anti-windup (``anti_windup=True``): with the elevator on a stop the pitch-rate
        # loop cannot deliver its command, so the pitch PI tracks the output that would have
        # asked for the pitch rate flown (the inner loop's saturation is the outer loop's)
        if self.anti_windup:
            at_stop = (u <= self._u_lo) | (u >= self._u_hi)
            self._stop_time = np.where(at_stop, self._stop_time + dt, 0.0)
            stop = self._stop_time >= STOP_HOLD
            if stop.any():
                self.pitch.applied(np.where(stop, (1.0 + self.k_pitch_rate) * m["q"],
                                            pitch_out))
                # and the height PI the output that would have asked for the pitch flown
                self.height.applied(np.where(stop, m["theta"] - seg_ff - self.k_sink * m["vd"],
                                             height_out))
        # once the nose is down the elevator goes neutral: at roll-out speeds it has no
        # authority left and the pitch loops would only wind up
        elevator = np.where(self.t_ground > self._derotation + ELEVATOR_RELEASE, 0.0,
                            self.elevator_ff - u)
        throttle = np.where(air, thr_air, 0.0)
        brake = np.where(self.t_ground > BRAKE_DELAY, 1.0, 0.0)
        # ---- lateral ---------------------------------------------------------------------
        chi = np.arctan2(m["ve"], m["vn"])
        chi_cmd = self.cross.advance(self._zeros, m["east"])
        phi_air = self.course.advance(_wrap(chi_cmd - chi), self._zeros)
        phi_cmd = np.where(air, phi_air, 0.0)
        # on the ground the roll loop's gain is scheduled with the dynamic pressure, (V_land/V)²
        # (at most AILERON_SCHEDULE_MAX): the aileron's authority falls with V² while the
        # crosswind's sideslip, and with it the dihedral's rolling moment, grows as the
        # aircraft slows
        # and an integral holds the wings level against that moment, which the proportional
        # loop alone would balance only at some 10° of bank; until touchdown it tracks the
        # aileron flown, so that it takes over without a bump
        # (both roll loops run every period for every member, as the sink-rate PI does)
        roll_air = self.roll.advance(phi_cmd, m["phi"])
        scale = np.where(air, 1.0, _limit(
            (self._v_land / np.maximum(m["airspeed"], 1.0)) ** 2, 1.0, AILERON_SCHEDULE_MAX))
        roll = np.where(air, roll_air, self.roll_ground.advance(self._zeros, m["phi"]))
        aileron = _limit(roll * scale, -self.aileron_limit, self.aileron_limit)
        self.roll_ground.applied(aileron / scale)
        self._r_low += self._washout * (m["r"] - self._r_low)
        # positive rudder yaws the nose left (Cnδr < 0): δr = k_r r damps the yaw rate
        yaw_damper = self.design.yaw_damper * (m["r"] - self._r_low)
        # on the ground: steer the heading (toward the centreline) with the nose wheel, and with
        # the rudder while it still has authority
        heading_err = _wrap(_limit(-0.02 * m["east"], -0.1, 0.1) - m["psi"])
        steer_rudder = -2.0 * heading_err + 0.5 * m["r"]
        rudder = _limit(np.where(air, yaw_damper, steer_rudder), -self.rudder_limit,
                         self.rudder_limit)
        nose = np.where(air, 0.0, _limit(NOSE_STEER_GAIN * heading_err, -self.steer_limit,
                                          self.steer_limit))
        c = self.commands
        c[:, C_ELEVATOR] = elevator
        c[:, C_AILERON] = aileron
        c[:, C_RUDDER] = rudder
        c[:, C_THROTTLE] = throttle
        c[:, C_BRAKE] = brake
        c[:, C_NOSE_STEER] = nose
        return c
