"""Adaptive IMC filter time constant (paper eq. 17).

    λ = λ0 · (1 + κ ∫_{t_r}^{t_s} |e| · |(y − ym)/ym| dt),    e = r − y

The filter starts fast (λ0) and slows down in proportion to the model mismatch seen during the
transient, which keeps the loop stable when the internal model is wrong.

Choices where the paper is silent
---------------------------------
*Episodes.* Eq. 17 is written for one transient. Online, every set-point step
(``|r(k) − r(k−1)| > step_threshold``) starts an *episode*: t_r and t_s are detected afresh.
With ``memory="episode"`` (default) the integral also restarts, so λ returns to λ0 — eq. 17 as
written, applied to each transient. With ``memory="cumulative"`` the integral carries over:
λ only grows, which suits a loop whose mismatch persists.

*t_r* is the first sample at which the output reaches the set point: ``e`` changes sign (or
becomes zero) relative to its sign at the start of the episode.

*t_s* is the first sample at which ``|e|`` has stayed inside the band ``settle_band·|Δr|``
(default ±2 % of the step) for ``settle_time`` seconds (default 0: the first sample inside the
band after t_r). Integration runs from t_r up to t_s and then stops until the next episode.

*ym near zero.* The ratio uses ``max(|ym|, ym_floor)``; the default floor is 1 % of the size of
the episode's set-point step (or of |r| for the first episode, if it is non-zero), and never
below 1e-12, so a model output crossing zero cannot blow the integral up.

*Units.* Eq. 17 is not dimensionless (|e| carries the output's unit, dt seconds); ``kappa``
(default 1, the paper's form) scales the integral for outputs in other units.

*Bounds.* λ is kept in [lam_min, lam_max] (defaults λ0 and 10·λ0).

The law is batch-aware: ``r``, ``y`` and ``ym`` may be arrays of shape (N,).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from .. import _checks
from .._jit import kernel

# State columns: integral, r(k−1), step size, sign of e at the episode start, reached (t_r
# passed), settled (t_s passed), time inside the band.
_INT, _RP, _STEP, _SIGN0, _REACHED, _SETTLED, _INBAND = range(7)


@kernel
def law_kernel(S, r, y, ym, dt, cfg, lam):
    """One sample of eq. 17 for every member; cfg = [lam0, lam_min, lam_max, band, settle_time,
    ym_floor (< 0: 1 % of the step), kappa, cumulative, step_threshold]."""
    lam0, lam_min, lam_max, band_rel = cfg[0], cfg[1], cfg[2], cfg[3]
    settle_time, ym_floor, kappa, cumulative, thr = cfg[4], cfg[5], cfg[6], cfg[7], cfg[8]
    for m in prange(r.shape[0]):
        jump = abs(r[m] - S[m, _RP])
        if jump > thr:  # a set-point step starts a new episode
            S[m, _STEP] = jump
            S[m, _SIGN0] = 0.0
            S[m, _REACHED] = 0.0
            S[m, _SETTLED] = 0.0
            S[m, _INBAND] = 0.0
            if cumulative == 0.0:
                S[m, _INT] = 0.0
        S[m, _RP] = r[m]
        e = r[m] - y[m]
        sign = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
        if S[m, _SIGN0] == 0.0:
            S[m, _SIGN0] = sign
        if sign != S[m, _SIGN0] or sign == 0.0:
            S[m, _REACHED] = 1.0
        size = max(S[m, _STEP], 1e-12)
        inside = abs(e) <= band_rel * size
        S[m, _INBAND] = S[m, _INBAND] + dt if inside else 0.0
        if S[m, _REACHED] > 0.0 and S[m, _SETTLED] == 0.0:
            floor = 0.01 * size if ym_floor < 0.0 else ym_floor
            ratio = abs(y[m] - ym[m]) / max(abs(ym[m]), floor)
            if e != 0.0 and ratio != 0.0:  # (0 · an overflowed ratio is 0, not NaN)
                S[m, _INT] += abs(e) * ratio * dt
            if inside and S[m, _INBAND] >= settle_time:
                S[m, _SETTLED] = 1.0
        growth = kappa * S[m, _INT] if kappa > 0.0 else 0.0  # an integral of inf: lam_max
        lam[m] = min(max(lam0 * (1.0 + growth), lam_min), lam_max)


class AdaptiveFilterLaw:
    """The online element of eq. 17, stepped once per sample.

    Parameters
    ----------
    lam0 : float
        Initial (and, with episode memory, baseline) filter time constant λ0 (s, > 0).
    dt : float
        Sample time (s, > 0).
    batch : int, optional
        Number of members N (``None``: one law on floats).
    lam_min, lam_max : float, optional
        Bounds on λ; defaults λ0 and 10·λ0.
    settle_band : float, default 0.02
        Relative settling band (fraction of the set-point step), in (0, 1).
    settle_time : float, default 0.0
        Time |e| must stay inside the band before the transient counts as settled (s, >= 0).
    ym_floor : float, optional
        Absolute floor on |ym| in the ratio; default 1 % of the set-point step size.
    kappa : float, default 1.0
        Scale of the integral (>= 0).
    memory : {"episode", "cumulative"}, default "episode"
    step_threshold : float, default 1e-9
        A change of r larger than this starts a new episode (>= 0).

    Examples
    --------
    >>> law = AdaptiveFilterLaw(lam0=1.0, dt=0.1)
    >>> lam = [law.step(r=1.0, y=y, ym=0.5 * y if y else 0.0)
    ...        for y in (0.0, 0.5, 1.1, 1.05, 1.0)]
    >>> [round(x, 3) for x in lam]
    [1.0, 1.0, 1.01, 1.015, 1.015]
    """

    def __init__(self, lam0: float, dt: float, *, batch: int | None = None,
                 lam_min: float | None = None, lam_max: float | None = None,
                 settle_band: float = 0.02, settle_time: float = 0.0,
                 ym_floor: float | None = None, kappa: float = 1.0, memory: str = "episode",
                 step_threshold: float = 1e-9):
        self.lam0 = _checks.positive("lam0", lam0)
        self.dt = _checks.positive("dt", dt)
        self.batch = _checks.batch("batch", batch)
        self.lam_min = self.lam0 if lam_min is None else _checks.positive("lam_min", lam_min)
        self.lam_max = 10 * self.lam0 if lam_max is None else _checks.positive("lam_max", lam_max)
        if not self.lam_min <= self.lam0 <= self.lam_max:
            raise ValueError(
                f"need lam_min <= lam0 <= lam_max; got {self.lam_min}, {self.lam0}, {self.lam_max}"
            )
        self.settle_band = _checks.in_range("settle_band", settle_band, 0.0, 1.0,
                                            low_open=True, high_open=True)
        self.settle_time = _checks.nonnegative("settle_time", settle_time)
        self.ym_floor = None if ym_floor is None else _checks.positive("ym_floor", ym_floor)
        self.kappa = _checks.nonnegative("kappa", kappa)
        self.memory = _checks.choice("memory", memory, ("episode", "cumulative"))
        self.step_threshold = _checks.nonnegative("step_threshold", step_threshold)
        N = 1 if self.batch is None else self.batch
        self._kernel = law_kernel.pick(N)
        self._cfg = np.array([
            self.lam0, self.lam_min, self.lam_max, self.settle_band, self.settle_time,
            -1.0 if self.ym_floor is None else self.ym_floor, self.kappa,
            1.0 if self.memory == "cumulative" else 0.0, self.step_threshold,
        ])
        self._S = np.zeros((N, 7))
        self._lam = np.full(N, self.lam0)
        self.reset()

    def reset(self) -> None:
        """Back to λ0, no episode in progress."""
        self._S[:] = 0.0
        self._lam[:] = self.lam0
        self._started = False

    @property
    def lam(self) -> np.ndarray | float:
        """The current λ (λ0 before the first step): a float, or (N,) for a batch."""
        return float(self._lam[0]) if self.batch is None else self._lam.copy()

    @property
    def integral(self) -> np.ndarray:
        """The accumulated integral of eq. 17 (per member, shape (N,); N = 1 unbatched)."""
        return self._S[:, _INT].copy()

    def step(self, r, y, ym):
        """Advance one sample, checked; returns λ (a float, or an (N,) array for a batch).

        Parameters
        ----------
        r, y, ym : float or array_like (N,)
            Set point, process output and internal-model output.
        """
        N = self._S.shape[0]
        shape = () if self.batch is None else (N,)
        arrays = []
        for name, v in (("r", r), ("y", y), ("ym", ym)):
            v = _checks.float_array(name, v)
            if v.shape != shape:
                raise ValueError(f"{name} must have shape {shape} (batch={self.batch}); got "
                                 f"{v.shape}")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite; got {v}")
            arrays.append(np.ascontiguousarray(v.reshape(N)))
        self.advance(*arrays)
        return self.lam

    def advance(self, r: np.ndarray, y: np.ndarray, ym: np.ndarray) -> np.ndarray:
        """The unchecked step used by controllers: (N,) float arrays in, the λ buffer (N,)
        out."""
        if not self._started:
            self._S[:, _RP] = r  # the first episode's step is |r(0)|
            self._S[:, _STEP] = np.abs(r)
            self._started = True
        self._kernel(self._S, r, y, ym, self.dt, self._cfg, self._lam)
        return self._lam
