"""The flare: the last metres of the shallow segment flown as a sink-rate command.

Below the flare height

    h_f = min(h_max, max(h_min, τ_f · ṡ))                       (ṡ: the sink rate, m/s)

the height command gives way to a sink-rate command that decays exponentially from the sink
rate s₀ at the flare's start to the touchdown target s_td,

    s_cmd(t) = s_td + (s₀ − s_td) e^{−t/τ_f}                     (t from the flare's start),

flown by a sink-rate loop through the pitch cascade (the pitch-rate loop — IMC, AIMC or PID —
unchanged), while the throttle is retarded linearly from its value at the flare's start to idle
over ``throttle_time``. Flown exactly, the command brings the wheels from h_f to the runway in
the time T that solves

    h_f = s_td T + (s₀ − s_td) τ_f (1 − e^{−T/τ_f})              (:meth:`Flare.duration`),

and h_f = τ_f s₀ is the height at which a pure exponential flare (s_td = 0) would start with
the sink it has: the rule of PX4's flare height max(FW_LND_FLALT, FW_LND_FL_TIME × sink).
Where it touches down on the aircraft's linear model, and with it where the glide path is put,
is :mod:`aimc.autoland.flare_placement`'s.

Defaults and why (the anchors: ArduPilot LAND_FLARE_ALT 3 m, LAND_FLARE_SEC 2 s,
TECS_LAND_SINK 0.25 m/s; PX4 FW_LND_FLALT 0.5 m, FW_LND_FL_TIME 1 s, FW_LND_FL_SINK 0.25 m/s;
the numbers measured are in ``docs/flare.md``):

* ``time_constant`` τ_f = 1.5 s, between PX4's 1 s and ArduPilot's 2 s. At the shallow
  segment's 0.5 m/s, τ_f s₀ = 0.75 m stays below h_min, so the flare starts at h_min whatever
  the noise on the measured sink, and the command has decayed to within 10 % of s_td
  (1 − e^{−T/τ_f} = 0.84) at the touchdown, 2.7 s later. With 2 s the flare height sat on the
  edge between the two rules and the touchdown came at 1.2 τ_f, with a third of the excess sink
  left; in light turbulence the mean touchdown sink was 0.59–0.66 m/s against 0.55–0.57.
* ``min_height`` h_min = 1 m, between PX4's 0.5 m and ArduPilot's 3 m: two and a half seconds
  of flare at this speed and sink.
* ``max_height`` h_max = 3 m, ArduPilot's LAND_FLARE_ALT. In turbulence the sink rate swings
  by metres per second; without the cap a downdraft at 15 m started the flare there, and the
  retarded throttle then bled the speed away in the gusts until the aircraft stalled.
* ``sink_target`` s_td = 0.25 m/s, the touchdown sink of both PX4 (FW_LND_FL_SINK) and
  ArduPilot (TECS_LAND_SINK); a quarter of the 1.0 m/s at which a touchdown counts as firm
  (:mod:`aimc.autoland.runway`).
* ``throttle_time`` = 4 s: from the flare's start to idle, half of it gone at the touchdown.
  Cutting it over 2 s took the lift of 1–2 m/s of speed away faster than the sink-rate loop
  put it back with pitch, and the touchdown came harder (0.38–0.39 against 0.34–0.36 m/s in
  Table 3's three winds without turbulence or sensor noise).
* ``min_airspeed`` = 1.2: the retard stops, and the speed loop takes the throttle back, while
  the measured airspeed is below this multiple of the sea-level stall speed
  (:func:`~aimc.uav.trim.stall_speed`): 35 m/s for the shipped UAV, against 40–52 m/s on
  the approach in Table 3's winds.
* ``sink_crossover`` = 1 rad/s: the sink-rate loop's crossover on the linear model with the
  pitch command's notch (:func:`~aimc.autoland.loop_design.design_autopilot`; gain margin 6.4,
  phase margin 74°). Without the notch the pitch loop's resonance (3.1 rad/s, ζ = 0.3) held
  the loop to 0.5 rad/s (gain margin 3.4; 2.4 at 1 rad/s): faster, it fed the gusts' sink
  into the pitch near the resonance and the touchdowns came harder. With the notch, on 300
  AIMC landings a wind, 1 rad/s against 0.5: in still air p95 |x| 5.7–6.3 m against 6.7–8.6
  m; in light turbulence 0.3–1.3 % bounces against 1.0–2.0 % and p95 |x| 65–85 m against
  101–105 m, for a mean touchdown sink of 0.57–0.61 against 0.52–0.58 m/s. At 1.5 and 2 rad/s
  the sensors' noise moved the touchdown point more (p95 |x| 8–9 and 11–12 m in still air).
* ``sink_filter`` = 0.1 s: the sink rate the flare starts from and flies is the measured
  vertical speed through a first-order low-pass of this time constant (the sensor's 0.1 m/s
  of white noise at 50 Hz falls to about 0.03 m/s); the lag is in the loop model.
* ``derotation_time`` = 0.05 s: after touchdown the pitch command comes down to the ground
  attitude in this time (Table 2's track keeps 0.5 s): in effect a step, the pitch-rate
  command's limit (20°/s) setting how fast the nose comes down. Landing slower and softer, the
  aircraft keeps most of its lift at touchdown, and a gust lifts the wheels off again until
  the nose is down. Of 1,000 AIMC landings a wind in light turbulence more than 5 cm off again
  (calm, windward, headwind): 10–13 % with 0.5 s, 0.9 / 1.1 / 1.3 % with 0.15 s and 0.1 / 0.4 /
  0.6 % with 0.05 s (seeds 1–1000; on seeds 2001–3000 2.4 / 1.1 / 1.5 against 1.2 / 0.6 /
  0.5 %); the nose wheel meets the runway no harder (its sink at contact 0.39–0.41 m/s on
  average and at most 1.0–1.05 m/s with either, 200 landings a wind).
* ``law`` = ``"time"``: the command above. The height law (``"height"``, :func:`height_sink`)
  ties the command to the measured height instead, which pins the touchdown point better and
  lands softer in still air but harder in turbulence, where a gust that lifts the aircraft
  asks for more sink after it (1,000 AIMC landings a cell, ``docs/flare.md``).
* ``altimeter_blend`` = 5 rad/s and ``attitude_blend`` = 1 rad/s: the crossovers of the flare's
  complementary filters (:mod:`aimc.autoland.fusion`), each the steady-state Kalman gain
  σ_rate / σ_level of the shipped sensors (0.1 m/s on the vertical velocity against 0.02 m on
  the altimeter; 0.002 rad/s on the gyro against 0.002 rad on the pitch). With the raw signals
  the vertical velocity's noise, through the height loop's rate term, set the touchdown point's
  scatter (σ 5.4 m in still air, 2.5 m with a noise-free vertical velocity) and the pitch's
  noise half the touchdown sink's (σ 0.035 m/s, 0.020 without it); a held altimeter reading
  (a drop-out) is flown through on the vertical velocity.
* ``sink_schedule`` = True: the sink-rate loop's model, the climb rate per pitch command, is
  about the airspeed, so its gain is scheduled by V_land / V. In Table 3's winds without noise
  the touchdowns spread over 6.1 m without it (the tailwind's 40 m/s airspeed lands short, the
  headwind's 52 m/s long) and over 0.6 m with it; (V_land / V)² overcorrects (6.2 m, the
  other way round).
* ``pitch_prefilter`` = True: the flare's pitch command (the sink-rate PI's output and the
  feed-forward) passes a notch that cancels the closed pitch loop's resonance
  (:func:`~aimc.autoland.loop_design.pitch_prefilter`): through the Ziegler–Nichols pitch loop
  (46 % overshoot) the flare's command rang, and where in the ring the wheels met the runway
  set the still-air touchdown sink's tail (in the last second the sink swung 0.1 m/s around
  the command). With the notch the largest still-air sink of 300 AIMC landings a wind fell
  from 0.40–0.41 to 0.36–0.37 m/s at the same crossover, the mean from 0.35 to 0.32.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import vectorize
from scipy.optimize import brentq

from .. import _checks, _jit

#: The largest sink rate (m/s, in magnitude) that :meth:`Flare.duration` takes.
MAX_SINK = 340.0
#: The largest crossover (rad/s) of the flare's complementary filters.
MAX_BLEND = 50.0


@vectorize(["float64(float64, float64, float64, float64)"], cache=True)
def flare_height(sink, min_height, max_height, time_constant):
    """h_f = min(h_max, max(h_min, τ_f · sink)) (m) at a sink rate (m/s, positive down; a climb
    counts as zero): :meth:`Flare.height`, a ufunc that compiled kernels call too."""
    return np.minimum(max_height, np.maximum(min_height, time_constant * np.maximum(sink, 0.0)))


@vectorize(["float64(float64, float64, float64)"], cache=True)
def decayed_sink(sink0, sink_target, decay):
    """s_cmd = s_td + (s₀ − s_td) · decay (m/s), decay = e^{−t/τ_f} (:meth:`Flare.decay`):
    :meth:`Flare.sink_command`, a ufunc that compiled kernels call too."""
    return sink_target + (sink0 - sink_target) * decay


@vectorize(["float64(float64, float64, float64, float64)"], cache=True)
def height_sink(height, flare_height, sink0, sink_target):
    """s_cmd = s_td + max(s₀ − s_td, 0) · clip(h / h_f, 0, 1) (m/s) at the wheels' height
    ``height`` h (m) in a flare that began at ``flare_height`` h_f with the sink ``sink0`` s₀:
    the command of the height law (:attr:`Flare.law`), a ufunc that compiled kernels call
    too."""
    # clipped before the division, which then cannot overflow for a huge height (the same
    # numbers: h_f / h_f is 1); a nan height stays nan
    frac = np.maximum(np.minimum(height, flare_height), 0.0) / flare_height
    return sink_target + np.maximum(sink0 - sink_target, 0.0) * frac


#: The flare's laws (:attr:`Flare.law`).
LAWS = ("time", "height")


@dataclass(frozen=True)
class Flare:
    """The flare's settings (see the module docstring for the defaults).

    Attributes
    ----------
    min_height, max_height : float
        h_min and h_max (m, 0 < h_min ≤ h_max ≤ 100): the bounds of the flare height.
    time_constant : float
        τ_f (s, in (0, 60]): the flare height per sink rate and the sink command's decay time.
    sink_target : float
        s_td (m/s, in (0, 10]): the touchdown sink rate the command decays to.
    throttle_time : float
        Seconds (in [0, 600]) from the flare's start to idle throttle (0: idle at once).
    min_airspeed : float
        Airspeed (× the sea-level stall speed, in [1, 10]) below which the throttle is not
        retarded.
    sink_crossover : float
        Crossover frequency (rad/s, in (0, 100]) of the sink-rate loop
        (:func:`~aimc.autoland.loop_design.design_autopilot` places it on the linear model).
    sink_filter : float
        Time constant (s, in [0, 60]) of the low-pass on the measured sink rate.
    derotation_time : float
        Seconds (in (0, 60]) over which the pitch command comes down to the ground attitude
        after touchdown (Table 2's track without the flare keeps
        :data:`~aimc.autoland.autopilot.GROUND_PITCH_RAMP`).
    law : {"time", "height"}
        ``"time"``: the sink command decays in time, s_cmd(t) above. ``"height"``: it falls
        with the wheels' measured height, s_cmd = s_td + (s₀ − s_td) h / h_f (clipped to
        [s_td, s₀]; :func:`height_sink`), which flown exactly is the same exponential in time
        with the time constant h_f / (s₀ − s_td), reaching s_td at the touchdown.
    altimeter_blend : float
        Crossover k (rad/s, in [0, 50]) of the complementary filter that blends the altimeter
        with the vertical velocity into the height and the sink rate the autopilot flies with
        the flare (:mod:`aimc.autoland.fusion`); 0: the raw altimeter and vertical velocity.
    attitude_blend : float
        Crossover k (rad/s, in [0, 50]) of the complementary filter that blends the pitch
        measurement with the gyros into the pitch the pitch loop flies with the flare; 0: the
        raw pitch.
    sink_schedule : bool
        Schedule the sink-rate loop (its PI and feed-forward) with the airspeed, × V_land / V
        with V the measured airspeed (clipped to [0.5, 2]): its model, the climb rate per
        pitch command, is about the airspeed.
    pitch_prefilter : bool
        Pass the flare's pitch command through the notch that takes the pitch loop's
        resonance out of its response (:func:`~aimc.autoland.loop_design.pitch_prefilter`):
        the Ziegler–Nichols pitch loop overshoots a step by 46 %, and the flare's command
        rang the touchdown sink through it. Only where the resonance lies well above the
        sink-rate loop's crossover (:data:`~aimc.autoland.loop_design.PREFILTER_SEPARATION`).
    """

    min_height: float = 1.0
    max_height: float = 3.0
    time_constant: float = 1.5
    sink_target: float = 0.25
    throttle_time: float = 4.0
    min_airspeed: float = 1.2
    sink_crossover: float = 1.0
    sink_filter: float = 0.1
    derotation_time: float = 0.05
    law: str = "time"
    altimeter_blend: float = 5.0
    attitude_blend: float = 1.0
    sink_schedule: bool = True
    pitch_prefilter: bool = True

    def __post_init__(self):
        _checks.in_range("min_height", self.min_height, 0.0, 100.0, low_open=True)
        _checks.in_range("max_height", self.max_height, 0.0, 100.0, low_open=True)
        if self.max_height < self.min_height:
            raise ValueError(f"max_height must be at least min_height = {self.min_height:g}; "
                             f"got max_height = {self.max_height:g}")
        _checks.in_range("time_constant", self.time_constant, 0.0, 60.0, low_open=True)
        _checks.in_range("sink_target", self.sink_target, 0.0, 10.0, low_open=True)
        _checks.in_range("throttle_time", self.throttle_time, 0.0, 600.0)
        _checks.in_range("min_airspeed", self.min_airspeed, 1.0, 10.0)
        _checks.in_range("sink_crossover", self.sink_crossover, 0.0, 100.0, low_open=True)
        _checks.in_range("sink_filter", self.sink_filter, 0.0, 60.0)
        _checks.in_range("derotation_time", self.derotation_time, 0.0, 60.0, low_open=True)
        _checks.choice("law", self.law, LAWS)
        _checks.in_range("altimeter_blend", self.altimeter_blend, 0.0, MAX_BLEND)
        _checks.in_range("attitude_blend", self.attitude_blend, 0.0, MAX_BLEND)
        _checks.boolean("sink_schedule", self.sink_schedule)
        _checks.boolean("pitch_prefilter", self.pitch_prefilter)

    def height(self, sink):
        """The flare height h_f = min(h_max, max(h_min, τ_f · sink)) (m) at a sink rate (m/s,
        positive down; a climb counts as zero)."""
        return flare_height(sink, self.min_height, self.max_height, self.time_constant)

    def sink_command(self, t, sink0):
        """s_cmd(t) = s_td + (s₀ − s_td) e^{−t/τ_f} (m/s) at ``t`` s after the flare's start
        with the sink rate ``sink0`` then."""
        return decayed_sink(sink0, self.sink_target, self.decay(t))

    def decay(self, t):
        """e^{−t/τ_f} at ``t`` s after the flare's start."""
        return _jit.exp(-np.asarray(t, dtype=float) / self.time_constant)

    def duration(self, sink0: float) -> float:
        """Time (s) the command takes from h_f(sink0) (a sink rate in m/s, at most
        :data:`MAX_SINK` in magnitude) to the runway, flown exactly: the root
        of h_f = s_td T + (s₀ − s_td) τ_f (1 − e^{−T/τ_f})."""
        s0 = max(_checks.in_range("sink0", sink0, -MAX_SINK, MAX_SINK), 0.0)
        h, tau, s_td = float(self.height(s0)), self.time_constant, self.sink_target

        def gap(t):
            return s_td * t + (s0 - s_td) * tau * (1.0 - math.exp(-t / tau)) - h

        # gap rises from −h at t = 0 (its slope is the commanded sink, > 0); at the upper end
        # of the bracket it is ≥ 0: the command is at least s_td when s₀ ≥ s_td, and otherwise
        # falls short of s_td t by less than (s_td − s₀) τ_f (a bracket that stays short however
        # small s₀ is)
        upper = h / s_td + (tau if s0 < s_td else 0.0)
        return float(brentq(gap, 0.0, upper))
