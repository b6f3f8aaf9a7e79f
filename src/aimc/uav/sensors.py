"""Measurements of the aircraft state with white noise and a constant bias per signal.

Signals: pitch rate ``q`` (rad/s), attitude ``phi``, ``theta``, ``psi`` (rad), ``airspeed`` and
``ground_speed`` (horizontal, m/s), ``height`` of the centre of gravity above the runway (m),
``north``/``east`` position (m), the ground velocity ``vn``/``ve``/``vd`` (m/s, with the
ground-speed noise), the roll and yaw rates ``p``/``r`` (rad/s, with the pitch-rate gyro's
noise) and ``agl``, the height of the centre of gravity above the runway (m; on flat ground the
true value equals ``height``) as a radar or laser altimeter measures it: with its own noise and
bias (``[sensors] altimeter_noise``, ``altimeter_bias``) and ``nan`` — no reading — while the
true height exceeds ``altimeter_range``. The noise levels and biases are the ``[sensors]``
section of the parameter file; the noise uses the same counter-based generator as the
turbulence, on its own stream, so runs are reproducible member by member. The altimeter draws
from a stream of its own, one deviate per sample, so the other signals draw exactly what they
drew before it existed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange, uint64

from .. import _checks
from .._jit import kernel
from .dynamics import X_P, X_PD, X_PE, X_PN, X_Q, X_Q0, X_Q1, X_Q2, X_Q3, X_R, X_U, X_V, X_W, dcm
from .params import AircraftParams
from .wind import member_seeds, normal

SIGNALS = ("q", "phi", "theta", "psi", "airspeed", "ground_speed", "height", "north", "east",
           "vn", "ve", "vd", "p", "r", "agl")
_KEY = {"q": "q", "phi": "attitude", "theta": "attitude", "psi": "attitude",
        "airspeed": "airspeed", "ground_speed": "ground_speed", "height": "height",
        "north": "position", "east": "position", "vn": "ground_speed", "ve": "ground_speed",
        "vd": "ground_speed", "p": "q", "r": "q", "agl": "altimeter"}
_STREAM = uint64(0x5EED5)
_ALTIMETER_STREAM = uint64(0xA17_0000_0000_0000)
#: Column of each signal in :data:`SIGNALS` (and in :func:`true_signals`' output).
S_Q = SIGNALS.index("q")
S_PHI = SIGNALS.index("phi")
S_THETA = SIGNALS.index("theta")
S_PSI = SIGNALS.index("psi")
S_AIRSPEED = SIGNALS.index("airspeed")
S_GROUND_SPEED = SIGNALS.index("ground_speed")
S_HEIGHT = SIGNALS.index("height")
S_NORTH = SIGNALS.index("north")
S_EAST = SIGNALS.index("east")
S_VN = SIGNALS.index("vn")
S_VE = SIGNALS.index("ve")
S_VD = SIGNALS.index("vd")
S_P = SIGNALS.index("p")
S_R = SIGNALS.index("r")
S_AGL = SIGNALS.index("agl")
N_SIGNALS = len(SIGNALS)
#: The signals that draw their noise on the first stream (all but the altimeter).
_N_FIRST = S_AGL
#: :func:`_sample`'s ``wanted`` for every signal.
ALL_SIGNALS = np.ones(N_SIGNALS, dtype=np.bool_)


@njit(cache=True)
def true_signals(X, airspeed, out):
    """The noise-free signals of every aircraft, in the order of :data:`SIGNALS`.

    X (N, 17) states, airspeed (N,) in m/s; out (N, len(SIGNALS)) is written.
    """
    for k in range(X.shape[0]):
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = dcm(X[k, X_Q0], X[k, X_Q1], X[k, X_Q2],
                                                          X[k, X_Q3])
        u, v, w = X[k, X_U], X[k, X_V], X[k, X_W]
        vn = r00 * u + r01 * v + r02 * w
        ve = r10 * u + r11 * v + r12 * w
        vd = r20 * u + r21 * v + r22 * w
        out[k, S_Q] = X[k, X_Q]
        out[k, S_PHI] = math.atan2(r21, r22)  # roll
        out[k, S_THETA] = math.asin(min(max(-r20, -1.0), 1.0))  # pitch
        out[k, S_PSI] = math.atan2(r10, r00)  # yaw
        out[k, S_AIRSPEED] = airspeed[k]
        out[k, S_GROUND_SPEED] = math.hypot(vn, ve)
        out[k, S_HEIGHT] = -X[k, X_PD]
        out[k, S_NORTH] = X[k, X_PN]
        out[k, S_EAST] = X[k, X_PE]
        out[k, S_VN] = vn
        out[k, S_VE] = ve
        out[k, S_VD] = vd
        out[k, S_P] = X[k, X_P]
        out[k, S_R] = X[k, X_R]
        out[k, S_AGL] = -X[k, X_PD]


@kernel
def _sample(true, seeds, step, noisy, noise, bias, altimeter_range, wanted, rows):
    """One sample of every member into ``rows`` (len(SIGNALS), N): the true value (N,
    len(SIGNALS)), plus the signal's noise level times its deviate when ``noisy`` (the first
    :data:`_N_FIRST` signals deviate ``_N_FIRST step + j`` of the first stream, the altimeter
    deviate ``step`` of its own), plus its bias; the altimeter nan above its range.

    Only the signals j with ``wanted[j]`` are sampled (the others' rows are left as they are):
    each deviate comes from its own counter, so a signal left out changes no other. Nor is the
    altimeter's deviate drawn above its range, where the reading is nan whatever it is."""
    for k in prange(true.shape[0]):
        for j in range(N_SIGNALS):
            if not wanted[j]:
                continue
            if j == S_AGL and true[k, j] > altimeter_range:
                rows[j, k] = np.nan
                continue
            v = true[k, j]
            if noisy:
                if j == S_AGL:
                    d = normal(seeds[k] ^ _ALTIMETER_STREAM, step)
                else:
                    d = normal(seeds[k] ^ _STREAM, _N_FIRST * step + j)
                v = v + d * noise[j]
            rows[j, k] = v + bias[j]


class Sensors:
    """Noisy, biased measurements of the signals :data:`SIGNALS`.

    Parameters
    ----------
    params : AircraftParams
        Noise levels and biases come from its ``[sensors]`` section.
    seed : int or sequence of int, default 0
        Member i draws its noise with seed ``seed + i``, or ``seed[i]`` given one per member
        (:func:`~aimc.uav.wind.member_seeds`).
    enabled : bool, default True
        False: exact measurements (no noise, no bias). The altimeter still has its range and
        reads ``nan`` above it: a range is what the instrument can measure, not an error of
        its measurement.
    batch : int or None, default None
        Number of members. ``None``: one member with unbatched shapes — :meth:`measure` takes
        the true signals as (len(SIGNALS),) and returns floats; an int N: (N, len(SIGNALS)) in,
        (N,) arrays out.
    """

    def __init__(self, params: AircraftParams, seed: int = 0, enabled: bool = True, *,
                 batch: int | None = None):
        _checks.boolean("enabled", enabled)
        s = params["sensors"]
        self.noise = np.array([s[f"{_KEY[n]}_noise"] for n in SIGNALS]) * float(enabled)
        self.bias = np.array([s[f"{_KEY[n]}_bias"] for n in SIGNALS]) * float(enabled)
        #: The altimeter's range (m): above it ``agl`` is nan.
        self.altimeter_range = float(s["altimeter_range"])
        self.batch = _checks.batch("batch", batch)
        n = 1 if self.batch is None else self.batch
        self._seeds = member_seeds(seed, n)
        self.seed = seed if np.shape(seed) == () else self._seeds.copy()
        self._noisy = bool(np.any(self.noise))
        self._kernel = _sample.pick(n)
        self.reset()

    def reset(self) -> None:
        """Restart the noise streams."""
        self._step = 0

    def measure(self, true: np.ndarray) -> dict[str, np.ndarray]:
        """One sample of every signal from the true values (:func:`true_signals`): a dict from
        the names of :data:`SIGNALS` to (N,) arrays (floats when ``batch`` is None); ``agl`` is
        nan where the true one exceeds the altimeter's range."""
        shape = (N_SIGNALS,) if self.batch is None else (self.batch, N_SIGNALS)
        true = _checks.float_array("true", true)
        if true.shape != shape:
            raise ValueError(f"true must have shape {shape}; got {true.shape}")
        if not np.all(np.isfinite(true)):
            raise ValueError("true must be finite")
        return self.sample(true)

    def sample(self, true: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`measure` without its checks of ``true``, for the aircraft's own finite
        signals (each (N,) array of the dict is contiguous)."""
        n = 1 if self.batch is None else self.batch
        rows = np.empty((N_SIGNALS, n))  # fresh each sample: callers may keep the arrays
        self._kernel(np.reshape(true, (n, N_SIGNALS)), self._seeds, self._step, self._noisy,
                     self.noise, self.bias, self.altimeter_range, ALL_SIGNALS, rows)
        self._step += 1
        if self.batch is None:
            return {name: float(rows[j, 0]) for j, name in enumerate(SIGNALS)}
        return {name: rows[j] for j, name in enumerate(SIGNALS)}
