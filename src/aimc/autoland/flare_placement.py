"""Where the flare touches down, from the linear models: the glide path's placement.

The flare's sink command (:mod:`aimc.autoland.flare`) is followed with a lag — the flight
path answers the pitch command through the pitch loops and the heave of the airframe, and the
throttle's retard takes lift away — so the wheels meet the runway sooner than the command alone
says (:meth:`~aimc.autoland.flare.Flare.duration`). :func:`flare_touchdown` flies the flare on
the landing condition's linear model with every loop the autopilot closes in it: the
longitudinal model ``[V, α, q, θ, h]`` with the elevator's and the engine's first-order lags,
the pitch-rate loop as designed (IMC on the internal model, with the 1.5-period digital delay),
the pitch PID, the sink-rate PI on the low-passed ḣ, its feed-forward, the notch on the pitch
command and the throttle's schedule; from a steady descent at the shallow segment's sink at the
flare height until the height reaches zero. The glide path is then moved back by
``V (T − h_f / s₀)``: the flare's distance less what the glide path would take from h_f.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from .flare import Flare

#: Time step (s) and horizon (s) of the linear simulation.
STEP = 0.005
HORIZON = 30.0


@dataclass(frozen=True)
class FlareTouchdown:
    """The flare flown on the linear model: ``duration`` (s) from its start to the touchdown,
    ``sink_rate`` (m/s) then, and ``offset`` (m), how far the glide path is moved back."""

    duration: float
    sink_rate: float
    offset: float


def _named(sys, inputs, outputs, name):
    s = control.ss(sys)
    return control.ss(s.A, s.B, s.C, s.D, inputs=inputs, outputs=outputs, name=name)


def flare_touchdown(A: np.ndarray, B: np.ndarray, *, elevator_tau: float, engine_tau: float,
                    inner: control.TransferFunction, pitch: control.TransferFunction,
                    sink, sink_feed_forward: float, flare: Flare, sink0: float,
                    throttle0: float, ground_speed: float,
                    prefilter: control.TransferFunction | None = None) -> FlareTouchdown:
    """Fly the flare on the linear model (see the module docstring).

    ``A, B``: the longitudinal model ``[V, α, q, θ, h]`` per ``[δe, δT]``; ``inner``: the
    pitch-rate controller per q error giving u = −δe; ``pitch``: the pitch PID per θ error
    giving q_cmd; ``sink``: the sink-rate PIGains; ``sink0``: the sink at the flare's start;
    ``throttle0``: the throttle then (retarded to idle over ``flare.throttle_time``);
    ``prefilter``: the notch on the flare's pitch command (None: without it).
    """
    n = A.shape[0]
    out = np.vstack([np.eye(n)[2], np.eye(n)[3], A[4]])
    plant = control.ss(A, B, out, np.vstack([np.zeros(2), np.zeros(2), B[4]]),
                       inputs=["de", "dT"], outputs=["q", "th", "hd"], name="plant")
    parts = [
        plant,
        _named(control.tf([-1.0], [elevator_tau, 1.0]), "u", "de", "elevator"),
        _named(control.tf([1.0], [engine_tau, 1.0]), "thr", "dT", "engine"),
        _named(inner, "eq", "u", "inner"),
        _named(pitch, "eth", "qc", "pitch"),
        _named(sink.to_tf(), "es", "thpi", "sink"),
        _named(control.tf([1.0], [flare.sink_filter, 1.0]), "hd", "hdf", "filter"),
        control.summing_junction(inputs=["qc", "-q"], output="eq", name="q_error"),
        control.summing_junction(inputs=["thc", "-th"], output="eth", name="theta_error"),
        control.summing_junction(inputs=["hdc", "-hdf"], output="es", name="sink_error"),
        control.summing_junction(inputs=["thpi", "thff"], output="thr_cmd", name="theta_cmd"),
        _named(control.tf([1.0], [1.0]) if prefilter is None else prefilter, "thr_cmd", "thc",
               "prefilter"),
    ]
    t = np.arange(0.0, HORIZON, STEP)
    h0 = float(flare.height(sink0))
    retard = (np.minimum(t / flare.throttle_time, 1.0) if flare.throttle_time > 0
              else np.ones_like(t))
    if flare.law == "height":
        # s₀ − s_cmd = (s₀ − s_td)(1 − h/h_f) with h = h_f − s₀ t + ∫δḣ: a ramp less a gain on
        # the integral of the climb's change (the clip to [s_td, s₀] is not modelled)
        gain = max(sink0 - flare.sink_target, 0.0) / h0
        parts += [
            _named(control.tf([1.0], [1.0, 0.0]), "hd", "hint", "height"),
            _named(control.tf([gain], [1.0]), "hint", "hfb", "height_gain"),
            _named(control.tf([sink_feed_forward], [1.0]), "hdc", "thff", "feed_forward"),
            control.summing_junction(inputs=["ramp", "-hfb"], output="hdc", name="command"),
        ]
        loop = control.interconnect(parts, inputs=["ramp", "thr"], outputs=["hd"])
        inputs = np.vstack([gain * sink0 * t, -throttle0 * retard])
    else:
        loop = control.interconnect(parts, inputs=["hdc", "thff", "thr"], outputs=["hd"])
        s_cmd = flare.sink_command(t, sink0)
        inputs = np.vstack([sink0 - s_cmd,  # the change of the ḣ command
                            sink_feed_forward * (sink0 - s_cmd),
                            -throttle0 * retard])
    climb = -sink0 + np.ravel(control.forced_response(loop, t, inputs).outputs)
    h = h0 + np.concatenate([[0.0], np.cumsum(0.5 * (climb[1:] + climb[:-1]) * STEP)])
    below = np.flatnonzero(h <= 0.0)
    if below.size == 0:
        raise ValueError(f"on the linear model the flare from {h0:g} m does not reach the "
                         f"runway within {HORIZON:g} s; check the Flare settings")
    i = int(below[0])
    f = h[i - 1] / (h[i - 1] - h[i])  # linear between the samples
    duration = float(t[i - 1] + f * STEP)
    sink_td = float(-((1 - f) * climb[i - 1] + f * climb[i]))
    return FlareTouchdown(duration=duration, sink_rate=sink_td,
                          offset=float(ground_speed * (duration - h0 / sink0)))
