"""The landing autopilot of the paper's Figure 5, for a batch of aircraft.

Longitudinal, in the air::

    height error (track − main-wheel height) ─PID→ θ_cmd = θ_ff + …
    θ_cmd − θ ─PID→ q_cmd
    q_cmd, q ─[IMC | AIMC | PID]→ u,   δe = δe_ff − u          (Gm = −q/δe, eq. 35)
    track ground speed − ground speed ─PI→ δT = δT_ff + …

With the flare (``flare=True``, :mod:`aimc.autoland.flare`) the glide path is moved back by the
flare's distance and, on the shallow segment below the flare height and over the runway (from
its threshold on: a touchdown before it is not a landing, :mod:`aimc.autoland.runway`), the
height loop gives way to the sink-rate loop::

    −s_cmd − ḣ ─PI × V_land/V→ (+ feed-forward, bounded to the pitch band) ─notch→ θ_cmd
    throttle: from its value at the flare's start to idle over ``throttle_time``

(s_cmd from the sink at the flare's start to s_td; the pitch band bounds the PI and the
feed-forward together, the PI tracking its share of the bounded sum; the notch is the design's
:attr:`~aimc.autoland.loop_design.AutopilotDesign.flare_prefilter`, where there is one.)

The main wheels' height is h + x sin θ − z cos θ cos φ from the centre of gravity's height h
and the mean main-wheel point (x, z) in body axes (:func:`wheel_height`). With the flare the
autopilot flies on its sensor fusion (:mod:`aimc.autoland.fusion`): the pitch of a
complementary filter of the pitch and the gyros, and the height and sink rate of one of the
altimeter (``agl``, 0.02 m of noise against the height sensor's 0.05 m) and the vertical
velocity while the altimeter has a reading (below 40 m; else the height sensor and the vertical
velocity), the height loop's rate term on that sink rate through the design's derivative
filter (τf = td/10); the sink-rate PI tracks the pitch command until the flare starts, so that it
takes over without a bump, and its gain is scheduled with the airspeed (``sink_schedule``).

Lateral, in the air: cross-track error ─P→ course command; course error ─PI→ bank command;
bank error ─PID→ aileron; rudder: yaw damper on washed-out yaw rate.

The aircraft crabs into a crosswind (the course loop flies the ground track and the yaw damper
keeps the turn coordinated) and is **not de-crabbed** before touchdown: a decrab with the rudder
would need about 15° of sideslip and over 20° of bank in the paper's 10 m/s crosswind, with the
wing tip 1.2 m lower, at a few metres of height. The main wheels touch down in the crab; on the
ground the wheels' side friction and the rudder, now steering the heading onto the runway,
straighten the aircraft.

On the ground (from the first weight-on-wheels): throttle idle, the pitch command ramps to −3°
(nose wheel pressed down, lift off the wing) over 0.5 s (the flare's ``derotation_time``,
0.05 s, with the flare), then the elevator goes neutral; the brakes come on at once if the
wheels touched down rolling straight (the course within 6° of the heading), else after 1 s;
the ailerons hold the wings level with the roll loop's gains scheduled on dynamic pressure and
an integral against the crosswind's rolling moment; the nose wheel and the rudder steer the
heading toward the centreline, the nose wheel with yaw-rate damping (:data:`NOSE_STEER_DAMPING`).

The feed-forward terms come from still-air trims at the track's ground speed (as airspeed):
δe_ff, δT_ff and the steep segment's θ_ff from the design's landing condition (the track's steep
descent, :func:`~aimc.autoland.loop_design.landing_condition`), the level segment's θ_ff from
level flight at the arrival height, the shallow segment's from its slope two thirds of the way
up it (the design's ``theta_ff``); the integrators absorb what the wind changes. Every loop
runs at the design's control period on (N,) arrays.
"""

from __future__ import annotations

import math

import control
import numpy as np
from numba import njit, vectorize

from .. import _checks
from .._jit import atan2
from ..controllers import (
    AIMC,
    IMC,
    PID,
    ChangeDetector,
    EstimatorOptions,
    ModelStructure,
    SupervisorOptions,
)
from ..controllers.pid import pid_applied, pid_sample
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
from .flare import decayed_sink, flare_height, height_sink
from .fusion import blend_height, blend_pitch
from .loop_design import ROLL_WN, AutopilotDesign, landing_condition
from .runway import Runway
from .track import StandardTrack, track_height

INNER = ("imc", "aimc", "pid")
#: Corners (rad/s) of the band-pass filter on the AIMC estimator's data. The high-pass at
#: 1 rad/s removes the trim offset between the nominal feed-forward elevator and the one the
#: flight needs (a constant input with zero pitch rate, which would pull the estimate toward
#: zero gain) and the phugoid (0.28 rad/s). The low-pass at 25 rad/s, three times the short
#: period, removes the gyro noise: sampled at 50 Hz the short period moves q little from one
#: sample to the next, and unfiltered white noise on q in the regressor biased the least-squares
#: estimate to a fifth of the true gain at the loop bandwidth (the supervisor's lower limit).
PREFILTER = (1.0, 25.0)
#: Where the design's own linear models put the approach's pitch-rate gain more than this
#: factor from the internal model's (:attr:`~aimc.autoland.loop_design.AutopilotDesign.
#: model_mismatch`, either way), AIMC starts from the loose prior :data:`LOOSE_PRIOR`: an
#: internal model known to be that far off is not one to hold the estimate near.
MISMATCH_LIMIT = 1.5
#: AIMC's estimator and supervisor for an internal model known to be far off: the initial
#: covariance F0 = 10³ I with trace F ≤ 10⁵ (the default F0 = 10 I bounds trace F at 40, which
#: holds the estimate near the nominal, docs/faults.md), and an estimate adopted only when it
#: simulates the data 10 % better than the model in use, a squared error above 16 times that
#: model's recent level counted at that level (a burst of bad data does not buy its way in).
LOOSE_PRIOR = {"estimator": EstimatorOptions(f0=1e3, trace_max=1e5),
               "supervisor": SupervisorOptions(criterion="simulation", margin=0.1,
                                               outlier_limit=4.0)}
#: Above this height (m, the centre of gravity's, measured), in the air and before the flare,
#: AIMC's change detector may fire (:attr:`~aimc.AIMC.armed`): a probing doublet near the
#: runway would move the touchdown, and the flare's own manoeuvre is no change of the aircraft.
REIDENTIFY_ABOVE = 10.0
#: AIMC that re-identifies an in-flight change (opt-in: ``aimc_options=REIDENTIFY``,
#: docs/faults.md): the internal model's structure with the elevator's lag, ARX(3, 4, 1) (the
#: nominal embedded in it, so the first design is the same), trace F ≤ 700 (F0 = 10 I), and a
#: change detector that resets F to 100 I and probes with a doublet of 6°/s for 1 s on the
#: pitch-rate command, 0.5 s after it fires (above :data:`REIDENTIFY_ABOVE`, before the flare).
REIDENTIFY = {"structure": ModelStructure(3, 4, 1),
              "estimator": EstimatorOptions(f0=10.0, trace_max=700.0),
              "change": ChangeDetector(reset=100.0, amplitude=math.radians(6.0), period=1.0,
                                       delay=0.5)}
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
#: Pitch command on the ground (rad): 3° below the three-point attitude of the shipped gear,
#: the nose wheel pressed down and the wing's angle of attack lowered against gusts that
#: would lift the rolling aircraft again (docs/flare.md, "The ground attitude").
THETA_GROUND = math.radians(-3.0)
#: The brakes come on this long (s) after the first contact, or at once if the wheels touched
#: down rolling straight (:data:`BRAKE_STRAIGHT`).
BRAKE_DELAY = 1.0
#: The main wheels touch down rolling straight when the course is within this angle (rad) of
#: the heading at the first contact; then the brakes come on at once. Braking a crabbed,
#: sliding aircraft turns it and, with the crosswind's sideslip growing as it slows, drops a
#: wing; braking a straight one at once pitches the nose down (the wheels' friction acts below
#: the centre of gravity) and sheds speed while the wing still carries most of the weight,
#: which halves the bounces in moderate turbulence without a crosswind (docs/flare.md,
#: "The brakes").
BRAKE_STRAIGHT = math.radians(6.0)
ELEVATOR_RELEASE = 0.5  # s after the derotation
NOSE_STEER_GAIN = 1.0  # nose-wheel angle per heading error
#: The rudder's steering on the ground: δr = −RUDDER_STEER_GAIN (ψ_cmd − ψ) + RUDDER_STEER_DAMPING r
#: (positive rudder yaws the nose left).
RUDDER_STEER_GAIN = 2.0
RUDDER_STEER_DAMPING = 0.5  # rudder (rad) per yaw rate (rad/s)
#: Yaw-rate damping of the nose-wheel steering (s): δn = k (ψ_cmd − ψ) − k_r r with k =
#: :data:`NOSE_STEER_GAIN`. Rolling without slip the wheels yaw the aircraft at r = V δn / L (L the
#: wheelbase), so the heading follows ψ_cmd with the time constant (L / V + k_r) / k: about k_r / k
#: at roll-out speeds (L / V = 0.03 s at 45 m/s on the shipped UAV) instead of L / (V k), which
#: there is shorter than the control period. k_r / k is the rudder's steering law's own ratio,
#: RUDDER_STEER_DAMPING / RUDDER_STEER_GAIN (0.25 s). Without it a crabbed touchdown in gusts
#: set off a heading oscillation that grew into a ground loop (docs/flare.md, "The roll-out").
NOSE_STEER_DAMPING = NOSE_STEER_GAIN * RUDDER_STEER_DAMPING / RUDDER_STEER_GAIN
AILERON_SCHEDULE_MAX = 10.0
#: Height (m) of the centre of gravity below which the ground roll loop runs (tracking the
#: aileron flown until touchdown).
GROUND_ROLL_WAKE = 10.0
#: Height (m) above the highest flare height from which the flare's sink-rate loop runs.
FLARE_WAKE = 2.0  # the roll loop's largest gain factor on the ground
GROUND_ROLL_TI_FACTOR = 4.0  # the ground roll loop's integral time, × 1/ωn of the roll design
#: Where on the shallow segment its pitch feed-forward is trimmed, as a fraction of the
#: segment's height (10 m on Table 2's track). The air's density changes by 0.15 % over the
#: segment, which moves the trim pitch by well under 0.01°: any height on it would do.


@njit(cache=True)
def arm_detector(armed, on_ground, flaring, height, above):
    """Which members' change detector may fire (:data:`REIDENTIFY_ABOVE`): in the air, not
    flaring, the measured height above ``above``."""
    for m in range(armed.shape[0]):
        armed[m] = not on_ground[m] and not flaring[m] and height[m] > above


@njit(cache=True)
def _limit(x, lo, hi):
    """x clipped to [lo, hi] (nan stays nan)."""
    return np.minimum(np.maximum(x, lo), hi)


@njit(cache=True)
def _wrap(a):
    """An angle (rad) wrapped to [−π, π)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


@vectorize(["float64(float64, float64, float64, float64, float64)"], cache=True)
def wheel_height(h, theta, phi, main_x, main_z):
    """Height (m) of the main wheels, at (main_x, main_z) in body axes (m), from the height h
    (m) of the centre of gravity, the pitch and the bank (rad): a ufunc that compiled kernels
    call too (:meth:`Autopilot.wheel_height`)."""
    return h + main_x * np.sin(theta) - main_z * np.cos(theta) * np.cos(phi)


# Rows of the autopilot's per-member state (Autopilot._state) and of its scratch rows passed
# from the first kernel to the second.
(_T_FLARE, _FLARE_HEIGHT, _SINK0, _THR0, _THR, _SINK_CMD, _SINK_F, _T_GROUND, _THETA_TOUCH,
 _R_LOW, _Q_CMD, _THETA_CMD, _STOP_TIME,
 _SEG_FF, _HEIGHT_OUT, _PITCH_OUT, _THETA_AIR, _THR_AIR, _H_MEAS, _H_NEXT, _AGL_LAST,
 _THETA_EST, _Q_LAST, _RATE_F, _PF1, _PF2, _BRAKE_AT_ONCE) = range(27)
_N_ROWS = 27
# The PIDs in the tuples the kernels take.
_HEIGHT, _PITCH, _SINK, _SPEED = range(4)
_CROSS, _COURSE, _ROLL, _ROLL_GROUND = range(4)
# Entries of the longitudinal kernel's constants (Autopilot._lon).
(_L_DT, _L_SHIFT, _L_ARRIVAL, _L_SHALLOW_START, _L_FF_LEVEL, _L_FF_STEEP, _L_FF_SHALLOW,
 _L_MAIN_X, _L_MAIN_Z, _L_K_SINK, _L_THR_FF, _L_GROUND_SPEED, _L_DEROTATION, _L_K_PITCH_RATE,
 _L_FLARE, _L_WAKE, _L_SINK_A, _L_FL_MIN, _L_FL_MAX, _L_FL_TAU, _L_FL_TARGET, _L_SINK_FF,
 _L_PITCH_LO, _L_PITCH_HI, _L_THROTTLE_TIME, _L_V_MIN, _L_HEIGHT_LAW, _L_ALT_BLEND,
 _L_ATT_BLEND, _L_V_SCHEDULE, _L_RATE_A, _L_PF_ON, _L_PF_B0, _L_PF_B1, _L_PF_B2, _L_PF_A1,
 _L_PF_A2, _L_THRESHOLD) = range(38)
# Entries of the commands kernel's constants (Autopilot._cmd).
(_C_DT, _C_U_LO, _C_U_HI, _C_ANTI_WINDUP, _C_K_PITCH_RATE, _C_K_SINK, _C_RELEASE,
 _C_ELEVATOR_FF, _C_V_LAND, _C_AILERON, _C_WASHOUT, _C_YAW_DAMPER, _C_RUDDER, _C_STEER) = range(14)


def _biquad(tf: control.TransferFunction, dt: float) -> tuple[float, ...]:
    """(b0, b1, b2, a1, a2) of a second-order transfer function sampled at ``dt`` by the
    bilinear (Tustin) rule, normalised to a0 = 1."""
    d = control.sample_system(tf, dt, method="tustin")
    num, den = (np.ravel(np.asarray(v, dtype=float)) for v in (d.num[0][0], d.den[0][0]))
    num = np.concatenate([np.zeros(3 - num.size), num]) / den[0]
    den = den / den[0]
    return (*num.tolist(), float(den[1]), float(den[2]))


@njit(cache=True)
def _longitudinal(c, track, st, flaring, on_ground, wow, north, height, agl, theta, phi, vd,
                  ground_speed, airspeed, q, r, decay, pids):
    """The longitudinal loops of :meth:`Autopilot.step` down to the pitch-rate command, for
    every member: the touchdown bookkeeping, the height and speed loops, the flare (with
    ``decay`` = e^{−t/τ_f} of each member's flare time this period, computed outside), the
    ground's pitch ramp and the pitch loop. ``c`` the constants (``_L_*``), ``track`` the
    track's :attr:`~StandardTrack.height_numbers`, ``st`` the state rows (``_T_FLARE`` …),
    ``pids`` the (state, coefficients) of the height, pitch, sink and speed PIDs. Returns how
    many members are flaring (or past the flare's start) after this period."""
    dt = c[_L_DT]
    N = north.shape[0]
    flare = c[_L_FLARE] > 0.0
    n_flaring = 0
    for m in range(N):
        th, sink_m, h = theta[m], vd[m], height[m]
        if flare:
            # the flare's sensor fusion (:mod:`aimc.autoland.fusion`): the pitch, the wheels'
            # height (the altimeter's, within its range) and the sink rate, each blended with
            # the rate that integrates to it
            th = st[_THETA_EST, m] = blend_pitch(st[_THETA_EST, m], theta[m], q[m],
                                                 st[_Q_LAST, m], r[m], phi[m],
                                                 c[_L_ATT_BLEND], dt)
            st[_Q_LAST, m] = q[m]
            h_agl, sink_m, st[_H_NEXT, m] = blend_height(st[_H_NEXT, m], agl[m],
                                                         st[_AGL_LAST, m], vd[m],
                                                         c[_L_ALT_BLEND], dt)
            st[_AGL_LAST, m] = agl[m]
            if np.isfinite(h_agl):
                h = h_agl
            st[_SINK_F, m] += c[_L_SINK_A] * (sink_m - st[_SINK_F, m])
            st[_RATE_F, m] += c[_L_RATE_A] * (sink_m - st[_RATE_F, m])
        else:
            # without the flare the loops fly the raw pitch and vertical velocity
            st[_THETA_EST, m] = th
            st[_RATE_F, m] = vd[m]
        if wow[m] and not on_ground[m]:
            st[_THETA_TOUCH, m] = th
        on_ground[m] = on_ground[m] or wow[m]
        st[_T_GROUND, m] = st[_T_GROUND, m] + dt if on_ground[m] else 0.0
        x = north[m] + c[_L_SHIFT]  # along the track
        h_track = track_height(x, track[0], track[1], track[2], track[3], track[4])
        seg_ff = (c[_L_FF_LEVEL] if x < c[_L_ARRIVAL] else
                  (c[_L_FF_STEEP] if x < c[_L_SHALLOW_START] else c[_L_FF_SHALLOW]))
        h_meas = wheel_height(h, th, phi[m], c[_L_MAIN_X], c[_L_MAIN_Z])
        S, prm = pids[_HEIGHT]
        height_out = pid_sample(S, prm, m, h_track, h_meas)
        st[_SEG_FF, m] = seg_ff
        st[_HEIGHT_OUT, m] = height_out
        st[_H_MEAS, m] = h_meas
        # −kp td dh/dt, dh/dt = −vd (with the flare: the blended sink through the design's
        # derivative filter)
        st[_THETA_AIR, m] = seg_ff + height_out + c[_L_K_SINK] * st[_RATE_F, m]
        v_meas = ground_speed[m] if not on_ground[m] else c[_L_GROUND_SPEED]
        S, prm = pids[_SPEED]
        st[_THR_AIR, m] = c[_L_THR_FF] + pid_sample(S, prm, m, c[_L_GROUND_SPEED], v_meas)
        if flare:
            st[_SINK_CMD, m] = st[_SINK_F, m]
    for m in range(N):
        air = not on_ground[m]
        theta_air = st[_THETA_AIR, m]
        thr_air = st[_THR_AIR, m]
        if flare and (flaring[m] or st[_H_MEAS, m] <= c[_L_WAKE]):
            # the flare (:mod:`aimc.autoland.flare`): who starts it this period, the sink-rate
            # loop for those in it; a member not near it does not run the sink-rate PI (it
            # tracks the pitch command for at least FLARE_WAKE of height, some seconds, before
            # the member flares). Each member wakes on its own height, so that its numbers do
            # not depend on the others in its batch
            h = st[_H_MEAS, m]
            sink = st[_SINK_F, m]
            x = north[m] + c[_L_SHIFT]
            started = False
            # armed over the runway only: before its threshold a wheel height below h_f is
            # the aircraft below the glide path, which the height loop climbs back to
            if (not flaring[m] and air and x >= c[_L_SHALLOW_START]
                    and north[m] >= c[_L_THRESHOLD]
                    and h <= flare_height(sink, c[_L_FL_MIN], c[_L_FL_MAX], c[_L_FL_TAU])):
                flaring[m] = started = True
                st[_SINK0, m] = sink
                st[_THR0, m] = st[_THR, m]
                st[_FLARE_HEIGHT, m] = h
            st[_T_FLARE, m] = st[_T_FLARE, m] + dt if flaring[m] else 0.0
            t = st[_T_FLARE, m] - dt  # 0 in the period the flare starts
            if flaring[m]:
                st[_SINK_CMD, m] = (
                    height_sink(h, st[_FLARE_HEIGHT, m], st[_SINK0, m], c[_L_FL_TARGET])
                    if c[_L_HEIGHT_LAW] > 0.0 else
                    decayed_sink(st[_SINK0, m], c[_L_FL_TARGET], decay[m]))
            # the airspeed schedule: the climb per pitch command is about the airspeed
            g = 1.0
            if c[_L_V_SCHEDULE] > 0.0:
                g = _limit(c[_L_V_SCHEDULE] / np.maximum(airspeed[m], 1.0), 0.5, 2.0)
            S, prm = pids[_SINK]
            theta_sink = pid_sample(S, prm, m, -g * st[_SINK_CMD, m], -g * sink)
            th = theta_sink if flaring[m] else theta_air
            if flaring[m]:
                # the pitch band bounds the PI and the feed-forward together: the PI is told
                # the share of the bounded sum it gave (it tracks it, tt = dt), so that it
                # can take back a feed-forward that a downdraft at the flare's start made large
                ff = g * c[_L_SINK_FF] * (st[_SINK0, m] - st[_SINK_CMD, m])
                th = _limit(th + ff, c[_L_PITCH_LO], c[_L_PITCH_HI])
                pid_applied(S, m, th - ff)
                if c[_L_PF_ON] > 0.0:
                    # the notch on the pitch command (loop_design.pitch_prefilter), transposed
                    # direct form II, started in its steady state on the first command
                    b0, b1, b2 = c[_L_PF_B0], c[_L_PF_B1], c[_L_PF_B2]
                    a1, a2 = c[_L_PF_A1], c[_L_PF_A2]
                    if started:
                        st[_PF2, m] = (b2 - a2) * th
                        st[_PF1, m] = (b1 - a1) * th + st[_PF2, m]
                    y = b0 * th + st[_PF1, m]
                    st[_PF1, m] = b1 * th - a1 * y + st[_PF2, m]
                    st[_PF2, m] = b2 * th - a2 * y
                    th = _limit(y, c[_L_PITCH_LO], c[_L_PITCH_HI])
            else:
                pid_applied(S, m, th)
            retard = 0.0
            if c[_L_THROTTLE_TIME] > 0:
                retard = np.maximum(1.0 - t / c[_L_THROTTLE_TIME], 0.0)
            # no retard below the lowest airspeed: there the speed loop keeps the throttle
            if flaring[m] and airspeed[m] >= c[_L_V_MIN]:
                thr_air = st[_THR0, m] * retard
            theta_air = th
        st[_THR, m] = thr_air
        st[_THR_AIR, m] = thr_air
        ramp = _limit(st[_T_GROUND, m] / c[_L_DEROTATION], 0.0, 1.0)
        theta_ground = st[_THETA_TOUCH, m] + (THETA_GROUND - st[_THETA_TOUCH, m]) * ramp
        theta_cmd = _limit(theta_air if air else theta_ground, THETA_LIMITS[0], THETA_LIMITS[1])
        st[_THETA_CMD, m] = theta_cmd
        S, prm = pids[_PITCH]
        pitch_out = pid_sample(S, prm, m, theta_cmd, st[_THETA_EST, m])
        st[_PITCH_OUT, m] = pitch_out
        st[_Q_CMD, m] = _limit(pitch_out - c[_L_K_PITCH_RATE] * q[m], -Q_MAX, Q_MAX)
        n_flaring += flaring[m]
    return n_flaring


@njit(cache=True)
def _commands(c, st, on_ground, u, theta, vd, q, chi, east, phi, psi, r, height, airspeed,
              longitudinal, lateral, out):
    """The rest of :meth:`Autopilot.step` once the pitch-rate loop has given u, for every
    member: the cascade anti-windup, elevator, throttle and brake, then the lateral loops and
    the steering on the ground, into the commands ``out`` (N, 6). ``chi`` is the course
    (:func:`aimc._jit.atan2` of the ground velocity), ``c`` the constants (``_C_*``), ``st``
    the state rows, ``longitudinal`` the height, pitch, sink and speed PIDs and ``lateral`` the
    cross-track, course, roll and ground roll PIDs, each (state, coefficients)."""
    dt = c[_C_DT]
    N = u.shape[0]
    for m in range(N):
        air = not on_ground[m]
        # cascade anti-windup: with the elevator on a stop the pitch-rate loop cannot deliver
        # its command, so the pitch PI tracks the output that would have asked for the pitch
        # rate flown (the inner loop's saturation is the outer loop's)
        if c[_C_ANTI_WINDUP] > 0.0:
            at_stop = u[m] <= c[_C_U_LO] or u[m] >= c[_C_U_HI]
            st[_STOP_TIME, m] = st[_STOP_TIME, m] + dt if at_stop else 0.0
            if st[_STOP_TIME, m] >= STOP_HOLD:
                pid_applied(longitudinal[_PITCH][0], m, (1.0 + c[_C_K_PITCH_RATE]) * q[m])
                # and the height PI the output that would have asked for the pitch flown, on
                # the signals the height loop flies (with the flare: the fused pitch and the
                # filtered blended sink)
                pid_applied(longitudinal[_HEIGHT][0], m,
                            st[_THETA_EST, m] - st[_SEG_FF, m] - c[_C_K_SINK] * st[_RATE_F, m])
        # once the nose is down the elevator goes neutral: at roll-out speeds it has no
        # authority left and the pitch loops would only wind up
        out[m, C_ELEVATOR] = (0.0 if st[_T_GROUND, m] > c[_C_RELEASE]
                              else c[_C_ELEVATOR_FF] - u[m])
        out[m, C_THROTTLE] = st[_THR_AIR, m] if air else 0.0
        # the brakes: decided at the first contact (the ground time one period), on at once if
        # the wheels touched down rolling straight, else after BRAKE_DELAY
        if 0.0 < st[_T_GROUND, m] <= 1.5 * dt:
            straight = abs(_wrap(chi[m] - psi[m])) < BRAKE_STRAIGHT
            st[_BRAKE_AT_ONCE, m] = 1.0 if straight else 0.0
        # (both set on the ground only: the ground time and the decision stay 0 in the air)
        braking = st[_T_GROUND, m] > BRAKE_DELAY or st[_BRAKE_AT_ONCE, m] > 0.0
        out[m, C_BRAKE] = 1.0 if braking else 0.0
        # ---- lateral ---------------------------------------------------------------------
        S, prm = lateral[_CROSS]
        chi_cmd = pid_sample(S, prm, m, 0.0, east[m])
        S, prm = lateral[_COURSE]
        phi_air = pid_sample(S, prm, m, _wrap(chi_cmd - chi[m]), 0.0)
        phi_cmd = phi_air if air else 0.0
        S, prm = lateral[_ROLL]
        roll_air = pid_sample(S, prm, m, phi_cmd, phi[m])
        # on the ground the roll loop's gain is scheduled with the dynamic pressure,
        # (V_land/V)² (at most AILERON_SCHEDULE_MAX): the aileron's authority falls with V²
        # while the crosswind's sideslip, and with it the dihedral's rolling moment, grows as
        # the aircraft slows; and an integral holds the wings level against that moment,
        # which the proportional loop alone would balance only at some 10° of bank; until
        # touchdown it tracks the aileron flown, so that it takes over without a bump
        # the ground roll loop runs for a member once it is low (its own height, not its
        # batch's: see the flare)
        if on_ground[m] or height[m] < GROUND_ROLL_WAKE:
            scale = 1.0 if air else _limit(
                (c[_C_V_LAND] / np.maximum(airspeed[m], 1.0)) ** 2, 1.0, AILERON_SCHEDULE_MAX)
            S, prm = lateral[_ROLL_GROUND]
            roll_ground = pid_sample(S, prm, m, 0.0, phi[m])
            roll = roll_air if air else roll_ground
            aileron = _limit(roll * scale, -c[_C_AILERON], c[_C_AILERON])
            pid_applied(S, m, aileron / scale)
        else:
            aileron = roll_air
        out[m, C_AILERON] = aileron
        st[_R_LOW, m] += c[_C_WASHOUT] * (r[m] - st[_R_LOW, m])
        # positive rudder yaws the nose left (Cnδr < 0): δr = k_r r damps the yaw rate
        yaw_damper = c[_C_YAW_DAMPER] * (r[m] - st[_R_LOW, m])
        # on the ground: steer the heading (toward the centreline) with the nose wheel, and
        # with the rudder while it still has authority
        heading_err = _wrap(_limit(-0.02 * east[m], -0.1, 0.1) - psi[m])
        steer_rudder = -RUDDER_STEER_GAIN * heading_err + RUDDER_STEER_DAMPING * r[m]
        out[m, C_RUDDER] = _limit(yaw_damper if air else steer_rudder, -c[_C_RUDDER],
                                  c[_C_RUDDER])
        nose = NOSE_STEER_GAIN * heading_err - NOSE_STEER_DAMPING * r[m]
        out[m, C_NOSE_STEER] = 0.0 if air else _limit(nose, -c[_C_STEER], c[_C_STEER])


def _pi(g):
    """The proportional and integral part of a PID."""
    return PIDGains(g.kp, g.ti)


class Autopilot:
    """Guidance and control for N aircraft flying the standard track.

    Parameters
    ----------
    design : AutopilotDesign
        Gains and models (:func:`~aimc.autoland.loop_design.design_autopilot`); the gear
        geometry, surface travel and stall speed come from its ``airframe``.
    inner : {"imc", "aimc", "pid"}
        The pitch-rate controller.
    track : StandardTrack, optional
        Default: Table 2's. The design must be for its landing condition
        (``design_autopilot(params, track=track)``), else ``ValueError``.
    aimc_options : dict, optional
        Extra options for :class:`~aimc.AIMC` (default: adaptive λ and MRAC compensation on,
        as in the paper, forgetting 0.995, the estimator's data band-passed to 1–25 rad/s, and
        :data:`LOOSE_PRIOR` where the design's ``model_mismatch`` is beyond
        :data:`MISMATCH_LIMIT`); they override the defaults key by key. :data:`REIDENTIFY`
        re-identifies an in-flight change of the elevator (a change detector, armed by the
        autopilot above :data:`REIDENTIFY_ABOVE` before the flare, and a probing doublet).
    batch : int, default 1
        Number of aircraft: measurements and commands have a leading axis of this length.
    flare : bool, default False
        Fly the flare of ``design.flare`` (False: Table 2's track exactly, as the paper).
    anti_windup : bool, default True
        Cascade anti-windup: once the inner loop's output (the elevator) has been on a stop for
        :data:`STOP_HOLD`, the pitch PI tracks the output that would have commanded the pitch
        rate flown and the height PI the one that would have commanded the pitch flown (their
        back-calculation, :meth:`~aimc.PID.applied`), instead of winding up against an elevator
        that cannot move further (docs/faults.md measures it). False: the PIs as in the
        paper, which wind up while the elevator is on a stop (Table 3's still-air landings
        never put it there and are the same either way).
    runway : Runway, optional
        The runway (default ``Runway()``): the flare starts only from its threshold on.

    Attributes
    ----------
    elevator_ff, throttle_ff : float
        The feed-forward elevator (rad) and throttle (0–1) of the design's landing condition.
    theta_ff : dict
        The pitch feed-forward (rad) per segment, ``"level"``, ``"steep"``, ``"shallow"``
        (the design's ``theta_ff``).
    shift : float
        How far (m) the glide path is moved back for the flare (0 without it).
    flaring : numpy.ndarray of bool
        Which aircraft are in the flare (or past it); ``flare_height`` the wheels' measured
        height (m) at its start (nan before).
    """

    def __init__(self, design: AutopilotDesign, inner: str = "aimc",
                 track: StandardTrack | None = None, aimc_options: dict | None = None, *,
                 batch: int = 1, flare: bool = False, anti_windup: bool = True,
                 runway: Runway | None = None):
        self.design = design
        if runway is not None and not isinstance(runway, Runway):
            raise TypeError(f"runway must be a Runway; got {type(runway).__name__}")
        self.runway = runway or Runway()
        self.inner_kind = _checks.choice("inner", inner, INNER)
        self.track = track or StandardTrack()
        self.batch = _checks.integer("batch", batch, minimum=1)
        self.flare = design.flare if _checks.boolean("flare", flare) else None
        self.anti_windup = _checks.boolean("anti_windup", anti_windup)
        self.shift = 0.0 if self.flare is None else design.flare_touchdown.offset
        self._derotation = (GROUND_PITCH_RAMP if self.flare is None
                            else self.flare.derotation_time)
        if self.flare is not None:
            self._v_min = self.flare.min_airspeed * design.airframe.stall_speed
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
        af = design.airframe
        lo, hi = af.elevator_limits
        self.elevator_ff, self.throttle_ff = land.elevator, land.throttle
        self.theta_ff = dict(design.theta_ff)
        # u = δe_ff − δe within the surface
        u_limits = (self.elevator_ff - hi, self.elevator_ff - lo)
        eps = 1e-9 * (hi - lo)
        self._u_lo, self._u_hi = u_limits[0] + eps, u_limits[1] - eps
        if self.inner_kind == "imc":
            self.inner = IMC(design.arx_nominal, design.lam_q, dt, batch=N, limits=u_limits)
        elif self.inner_kind == "aimc":
            opts = {"adaptive_lambda": {"memory": "cumulative", "lam_max": 2.0 * design.lam_q},
                    "mrac": True, "forgetting": 0.995, "prefilter": PREFILTER}
            mismatch = design.model_mismatch
            if not (isinstance(mismatch, float | int) and 0.0 < mismatch < math.inf):
                raise ValueError(f"design.model_mismatch must be a finite number > 0 (the "
                                 f"approach's pitch-rate gain over the internal model's); got "
                                 f"{mismatch!r}")
            if max(mismatch, 1.0 / mismatch) > MISMATCH_LIMIT:
                opts.update(LOOSE_PRIOR)
            opts.update(aimc_options or {})
            self.inner = AIMC(design.arx_nominal, design.lam_q, dt, batch=N, limits=u_limits,
                              **opts)
        else:
            self.inner = PID(design.inner_pid, dt, batch=N, limits=u_limits)
        self._detects = getattr(self.inner, "change", None) is not None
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
        nose_first, tail_strike = pitch_limits(af)
        self.flare_pitch = (max(THETA_LIMITS[0], nose_first),
                            min(THETA_LIMITS[1], tail_strike - TAIL_MARGIN))
        # the PI's own range: the pitch band's width either way (the band bounds it with the
        # feed-forward, in the kernel)
        width = self.flare_pitch[1] - self.flare_pitch[0]
        self.sink = PID(design.sink, dt, batch=N, tt=dt, limits=(-width, width))
        self.speed = PID(design.speed, dt, batch=N,
                         limits=(-self.throttle_ff, 1.0 - self.throttle_ff))
        ail = self.aileron_limit = af.aileron_limit
        self.roll = PID(design.roll, dt, batch=N, limits=(-ail, ail))
        g = design.roll
        self.roll_ground = PID(PIDGains(g.kp, GROUND_ROLL_TI_FACTOR / ROLL_WN, g.td, g.tau_f),
                               dt, batch=N, limits=(-ail, ail))
        self._v_land = land.airspeed
        self.course = PID(design.course, dt, batch=N, limits=(-BANK_MAX, BANK_MAX))
        self.cross = PID(design.track, dt, batch=N, limits=(-COURSE_MAX, COURSE_MAX))
        self.rudder_limit = af.rudder_limit
        self.steer_limit = af.steer_limit
        self.main_x, _, self.main_z = (float(x) for x in af.main_gear)
        self.reset()

    def reset(self) -> None:
        """Zero every loop and forget the touchdown."""
        N = self.batch
        for c in (self.inner, self.pitch, self.height, self.sink, self.speed, self.roll,
                  self.roll_ground, self.course, self.cross):
            c.reset()
        self.flaring = np.zeros(N, dtype=bool)
        self._n_flaring = 0  # how many flare (the last period's count: flaring.any() cheaply)
        self.on_ground = np.zeros(N, dtype=bool)
        # the per-member numbers, one row each (the public ones are views of their rows)
        st = self._state = np.zeros((_N_ROWS, N))
        self.t_flare = st[_T_FLARE]
        self.flare_height = st[_FLARE_HEIGHT]
        self.flare_height[:] = np.nan
        # the fusion's filters start on a reading
        st[[_H_NEXT, _AGL_LAST, _THETA_EST, _Q_LAST]] = np.nan
        self._sink0, self._thr0, self._thr = st[_SINK0], st[_THR0], st[_THR]
        self._thr[:] = self.throttle_ff
        self.sink_cmd = st[_SINK_CMD]
        self._sink_f = st[_SINK_F]  # the measured sink rate, low-passed
        self.t_ground, self.theta_touch = st[_T_GROUND], st[_THETA_TOUCH]
        self._r_low = st[_R_LOW]
        self.q_cmd, self.theta_cmd = st[_Q_CMD], st[_THETA_CMD]
        self._stop_time = st[_STOP_TIME]  # how long the inner loop's output has been on a stop
        self._ones = np.ones(N)  # the flare's decay while nobody flares
        self._washout = self.dt / (WASHOUT + self.dt)  # the yaw damper's washout per period
        fl = self.flare
        if fl is not None:
            self._sink_a = self.dt / (fl.sink_filter + self.dt)
        track = self.track
        lon = np.zeros(38)
        lon[[_L_DT, _L_SHIFT, _L_ARRIVAL, _L_SHALLOW_START, _L_FF_LEVEL, _L_FF_STEEP,
             _L_FF_SHALLOW, _L_MAIN_X, _L_MAIN_Z, _L_K_SINK, _L_THR_FF, _L_GROUND_SPEED,
             _L_DEROTATION, _L_K_PITCH_RATE]] = [
            self.dt, self.shift, track.arrival, track.shallow_start, self.theta_ff["level"],
            self.theta_ff["steep"], self.theta_ff["shallow"], self.main_x, self.main_z,
            self.k_sink, self.throttle_ff, track.ground_speed, self._derotation,
            self.k_pitch_rate]
        if fl is not None:
            lon[[_L_FLARE, _L_WAKE, _L_SINK_A, _L_FL_MIN, _L_FL_MAX, _L_FL_TAU, _L_FL_TARGET,
                 _L_SINK_FF, _L_PITCH_LO, _L_PITCH_HI, _L_THROTTLE_TIME, _L_V_MIN, _L_HEIGHT_LAW,
                 _L_ALT_BLEND, _L_ATT_BLEND, _L_V_SCHEDULE]] = [
                1.0, fl.max_height + FLARE_WAKE, self._sink_a, fl.min_height, fl.max_height,
                fl.time_constant, fl.sink_target, self.design.sink_feed_forward,
                self.flare_pitch[0], self.flare_pitch[1], fl.throttle_time, self._v_min,
                float(fl.law == "height"), fl.altimeter_blend, fl.attitude_blend,
                self._v_land if fl.sink_schedule else 0.0]
            # the height loop's rate term on the blended sink, through the design's derivative
            # filter (τf = td/10)
            lon[_L_RATE_A] = self.dt / (self.design.height.tau_f + self.dt)
            lon[_L_THRESHOLD] = self.runway.threshold
            if self.design.flare_prefilter is not None:
                lon[_L_PF_ON:_L_PF_A2 + 1] = [1.0, *_biquad(self.design.flare_prefilter,
                                                            self.dt)]
        self._lon = lon
        cmd = np.zeros(14)
        cmd[:] = [self.dt, self._u_lo, self._u_hi, float(self.anti_windup), self.k_pitch_rate,
                  self.k_sink, self._derotation + ELEVATOR_RELEASE, self.elevator_ff,
                  self._v_land, self.aileron_limit, self._washout, self.design.yaw_damper,
                  self.rudder_limit, self.steer_limit]
        self._cmd = cmd
        self._track = np.array(track.height_numbers)
        self.commands = np.zeros((N, N_CMD))
        self._primed = False

    def track_height(self, north) -> np.ndarray:
        """The glide path's height (m) at ``north``: the track, moved back by :attr:`shift`."""
        return self.track.height(north + self.shift)

    def _prime(self, m: dict) -> None:
        """Bumpless start of the loops whose derivatives act on measurements."""
        self.height.prime(self.track_height(m["north"]), self.wheel_height(m))
        self.pitch.prime(m["theta"], m["theta"])
        self._sink_f[:] = m["vd"]
        self._state[_RATE_F] = m["vd"]
        self.speed.prime(np.full(self.batch, self.track.ground_speed), m["ground_speed"])
        self.roll.prime(np.zeros(self.batch), m["phi"])
        self.cross.prime(np.zeros(self.batch), m["east"])
        self._primed = True

    def wheel_height(self, m: dict, height: np.ndarray | None = None) -> np.ndarray:
        """Height of the main wheels from a measured height of the centre of gravity (default
        the height sensor's) and the attitude."""
        h = m["height"] if height is None else height
        return wheel_height(h, m["theta"], m["phi"], self.main_x, self.main_z)

    def step(self, m: dict, wow: np.ndarray) -> np.ndarray:
        """One control period: measurements (:mod:`aimc.uav.sensors`) and weight-on-wheels in,
        commands (N, 6) out."""
        if not self._primed:
            self._prime(m)
        longitudinal = (self.height.arrays, self.pitch.arrays, self.sink.arrays,
                        self.speed.arrays)
        # the time law's decay e^{−t/τ_f} at this period's flare time (computed here, not in the
        # kernel, to keep the kernel's arguments as they are): 1 for a flare that starts now
        if self.flare is not None and self.flare.law == "time" and self._n_flaring:
            decay = self.flare.decay((self.t_flare + self.dt) - self.dt)
        else:
            decay = self._ones
        self._n_flaring = _longitudinal(
            self._lon, self._track, self._state, self.flaring, self.on_ground,
            np.ascontiguousarray(wow), m["north"], m["height"], m["agl"], m["theta"], m["phi"],
            m["vd"], m["ground_speed"], m["airspeed"], m["q"], m["r"], decay, longitudinal)
        if self._detects:
            arm_detector(self.inner.armed, self.on_ground, self.flaring, m["height"],
                         REIDENTIFY_ABOVE)
        u = self.inner.advance(self.q_cmd, m["q"])
        lateral = (self.cross.arrays, self.course.arrays, self.roll.arrays,
                   self.roll_ground.arrays)
        _commands(self._cmd, self._state, self.on_ground, u, m["theta"], m["vd"], m["q"],
                  atan2(m["ve"], m["vn"]), m["east"], m["phi"], m["psi"], m["r"],
                  m["height"], m["airspeed"], longitudinal, lateral, self.commands)
        return self.commands
