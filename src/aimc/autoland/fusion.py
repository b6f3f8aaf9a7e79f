"""The flare's sensor fusion: complementary filters for the wheels' height, the sink rate and
the pitch attitude.

Near the ground the autopilot with the flare (:mod:`aimc.autoland.flare`) flies on three
signals whose noise it feels: the sink rate (the vertical velocity ``vd``, with the ground
speed's white noise), the height above the runway (the altimeter ``agl``) and the pitch
attitude ``theta``. Each pair of a rate and a level measured independently is blended by a
complementary filter,

    x̂' = ṙ + k (y − x̂),        ṙ: the measured rate, y: the measured level,

which passes the true signal unchanged (x̂/x = 1 when ṙ = ẋ exactly) and takes the level's
noise below the crossover k and the integrated rate's above it. With white noise on both, of
standard deviations σ_rate and σ_level at the same sample rate, it is the steady-state Kalman
filter of the integrator x' = ṙ with y measured, and its gain is k = σ_rate / σ_level (the
scalar Riccati equation 0 = Q − P²/R gives K = √(Q/R)). For the shipped UAV's sensors
(``[sensors]`` of its parameter file):

* height and sink: ḣ = −vd, y = agl; k = 0.1 m/s / 0.02 m = 5 rad/s. The sink rate the flare
  flies is then −(dĥ/dt) = vd − k (agl − ĥ): below 5 rad/s it is the altimeter's derivative
  (its bias drops out), above it the vertical velocity.
* pitch: θ' = q cos φ − r sin φ (gyros), y = theta; k = 0.002 rad/s / 0.002 rad = 1 rad/s.

A reading the altimeter repeats exactly (a held value: an altimeter drop-out,
:class:`~aimc.uav.faults.AltimeterDropout`) or that is missing (``nan``, above its range)
carries nothing new: the height estimate then runs on the vertical velocity alone until a
fresh reading comes. Likewise a held gyro (:class:`~aimc.uav.faults.GyroDropout`): the pitch
is then the measured one, not one integrated from a frozen rate. The filters run in the
autopilot's compiled kernel, one member at a time; :func:`blend_height` and
:func:`blend_pitch` are one step of each.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def blend_height(prior, agl, last_agl, vd, gain, dt):
    """One period of the height/sink complementary filter. From the height predicted for this
    period ``prior`` (m; nan before the first reading), the altimeter's reading ``agl`` and
    the previous one ``last_agl`` (m), the vertical velocity ``vd`` (m/s), the crossover
    ``gain`` k (rad/s; 0: the vertical velocity alone) and the period ``dt`` (s), returns
    ``(ĥ, sink, next)``: the height now (m), the blended sink rate (m/s, positive down) and
    the height predicted for the next period (ĥ' = −sink, one Euler step)."""
    fresh = math.isfinite(agl) and agl != last_agl
    if gain <= 0.0:
        return agl, vd, math.nan
    if not math.isfinite(prior):
        if not fresh:
            return math.nan, vd, math.nan
        prior = agl
    innovation = agl - prior if fresh else 0.0
    sink = vd - gain * innovation
    return prior + dt * gain * innovation, sink, prior - dt * sink


@njit(cache=True)
def blend_pitch(estimate, theta, q, last_q, r, phi, gain, dt):
    """One period of the pitch complementary filter: the pitch (rad) now from the previous
    period's estimate (nan: start at ``theta``), the measured pitch ``theta``, the pitch rate
    ``q`` and the previous period's ``last_q``, the yaw rate ``r`` (rad/s) and the bank ``phi``
    (rad), with the crossover ``gain`` k (rad/s; 0: the measured pitch) and the period ``dt``
    (s). A pitch rate repeated exactly (a held gyro: a drop-out) carries nothing new: the
    filter gives the measured pitch until the gyro moves again."""
    if gain <= 0.0 or not math.isfinite(estimate) or q == last_q or not math.isfinite(q):
        return theta
    return estimate + dt * (q * math.cos(phi) - r * math.sin(phi) + gain * (theta - estimate))
