"""Wind: a constant NED vector, optional logarithmic shear, and Dryden turbulence (MIL-F-8785C).

Turbulence, low altitude (h in ft, h < 1000 ft; V the airspeed)::

    L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    σ_w = 0.1 W20,  σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4
    H_u(s) = σ_u √(2 L_u/(π V)) / (1 + (L_u/V) s)
    H_v,w(s) = σ √(L/(π V)) (1 + √3 (L/V) s) / (1 + (L/V) s)²

with W20 = 15, 30, 45 kt (light, moderate, severe). Choices where the specification leaves room:

* h is floored at 10 ft (the scales vanish at the ground). From 1000 ft up the intensities keep
  their 1000-ft value σ = 0.1 W20 and the scales grow linearly to 1750 ft at 2000 ft and stay
  there (MIL-F-8785C's medium/high-altitude intensities come from an exceedance chart that is
  not reproduced here).
* The gusts are applied in body axes (u along x, v along y, w along z), as in Beard & McLain §4.4.
* The filters are driven by white noise with the intensity the transfer functions assume
  (one-sided PSD 1 in rad/s, i.e. a sample variance of π/Δt held over each update) and stepped
  exactly for that held input, so the gust spectra match the Dryden PSDs up to the sampling's
  own sinc² roll-off near the Nyquist frequency. They are updated at ``rate`` (default 25 Hz,
  a Nyquist frequency of 79 rad/s against filter bandwidths V/L below 15 rad/s even at 10 ft),
  the gusts held in between; the flight dynamics may step faster.
* The noise comes from a counter-based generator (SplitMix64 of seed and sample number), so
  batch member i with seed s + i draws exactly what a single run with seed s + i draws.

Shear (optional): the mean wind is the wind at 20 ft, scaled with height as
``ln(h/z0)/ln(20/z0)``, z0 = 0.15 ft (zero below z0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange, uint64

from .. import _checks
from .._jit import kernel

FT = 0.3048
KT = 0.514444
W20 = {"none": 0.0, "light": 15.0 * KT, "moderate": 30.0 * KT, "severe": 45.0 * KT}
Z0_FT = 0.15
SQRT3 = math.sqrt(3.0)
#: The strongest mean wind allowed (m/s), above the strongest gust measured at the surface
#: (113 m/s, Barrow Island, 1996).
MAX_WIND = 150.0
#: Allowed time steps (s) of a Wind (and of the Aircraft that own one).
DT_RANGE = (1e-6, 1.0)
#: Allowed update rates of the turbulence filters (Hz).
RATE_RANGE = (0.01, 1e4)


def check_seed(seed, members: int) -> int:
    """``seed`` as an int whose members seed, …, seed + members − 1 fit in 63 bits."""
    seed = _checks.integer("seed", seed, minimum=0)
    if seed + members - 1 >= 2**63:
        raise ValueError(f"seed must be an integer in [0, 2**63 - {members}] (one 63-bit seed "
                         f"for each of the {members} members); got {seed}")
    return seed


def member_seeds(seed, members: int) -> np.ndarray:
    """The seeds (members,) uint64 of a batch: an int ``seed`` gives seed, …, seed + members − 1
    (:func:`check_seed`); a sequence gives one seed per member, each an integer in
    [0, 2**63 − 1], so that a member's random numbers do not depend on the batch it flies in."""
    try:
        shape = np.shape(seed)
    except ValueError:  # a ragged sequence
        shape = "ragged"
    if shape == ():
        return (check_seed(seed, members) + np.arange(members)).astype(np.uint64)
    if shape != (members,):
        raise ValueError(f"seed must be an integer or one integer per member, shape "
                         f"({members},); got shape {shape}")
    values = [_checks.integer("seed", v, minimum=0) for v in np.asarray(seed, dtype=object)]
    big = [v for v in values if v >= 2**63]
    if big:
        raise ValueError(f"seed must hold integers in [0, 2**63 - 1]; got {big[0]}")
    return np.array(values, dtype=np.uint64)


_GOLDEN = uint64(0x9E3779B97F4A7C15)
_M1 = uint64(0xBF58476D1CE4E5B9)
_M2 = uint64(0x94D049BB133111EB)


@njit(cache=True, inline="always")
def _splitmix(x):
    x = x + _GOLDEN
    x = (x ^ (x >> uint64(30))) * _M1
    x = (x ^ (x >> uint64(27))) * _M2
    return x ^ (x >> uint64(31))


@njit(cache=True, inline="always")
def normal_pair(seed, counter):
    """Two independent standard normal deviates for (seed, counter): Box–Muller on two
    SplitMix64 uniforms."""
    base = _splitmix(uint64(seed) * _M1 + uint64(counter))
    u1 = (float(_splitmix(base) >> uint64(11)) + 1.0) * 2.0**-53  # (0, 1]
    u2 = float(_splitmix(base ^ _M2) >> uint64(11)) * 2.0**-53
    rad = math.sqrt(-2.0 * math.log(u1))
    return rad * math.cos(2.0 * math.pi * u2), rad * math.sin(2.0 * math.pi * u2)


@njit(cache=True)
def normal(seed, counter):
    """A standard normal deviate for (seed, counter)."""
    return normal_pair(seed, counter)[0]


@njit(cache=True, inline="always")
def dryden_scales(h_m, w20):
    """(L_u, L_v, L_w) in m and (σ_u, σ_v, σ_w) in m/s at height h_m."""
    h = max(h_m / FT, 10.0)
    sw = 0.1 * w20
    if h < 1000.0:
        d = 0.177 + 0.000823 * h
        d02 = d**0.2
        lu = h / (d * d02)  # h / d^1.2
        su = sw / (d02 * d02)  # σw / d^0.4
        return lu * FT, lu * FT, h * FT, su, su, sw
    L = min(1000.0 + 0.75 * (h - 1000.0), 1750.0) * FT
    return L, L, L, sw, sw, sw


@kernel
def dryden_kernel(S, height, airspeed, seeds, step, dt, w20, gust):
    """Advance the shaping filters of every member one step; write the gusts (N, 3).

    S (N, 5): normalised filter states [x_u, x_v1, x_v2, x_w1, x_w2]; the v and w filters are
    ``√3 G + (1 − √3) G²`` with ``G = 1/(1 + (L/V) s)``, stepped exactly for the input held over
    the step. L_u = L_v and σ_u = σ_v at every height, so they share their factors.
    """
    sd = math.sqrt(math.pi / dt)
    for k in prange(S.shape[0]):
        luv, _, lw, suv, _, sw = dryden_scales(height[k], w20)
        V = max(airspeed[k], 1.0)
        n_u, n_v = normal_pair(seeds[k], 2 * step)
        n_w = normal_pair(seeds[k], 2 * step + 1)[0]
        n_u *= sd
        n_v *= sd
        n_w *= sd
        b_uv = V / luv
        b_w = V / lw
        a_uv = math.exp(-b_uv * dt)
        a_w = math.exp(-b_w * dt)
        S[k, 0] = a_uv * S[k, 0] + (1.0 - a_uv) * n_u
        x1, x2 = S[k, 1], S[k, 2]
        S[k, 2] = n_v + a_uv * (x2 - n_v + b_uv * dt * (x1 - n_v))
        S[k, 1] = n_v + a_uv * (x1 - n_v)
        x1, x2 = S[k, 3], S[k, 4]
        S[k, 4] = n_w + a_w * (x2 - n_w + b_w * dt * (x1 - n_w))
        S[k, 3] = n_w + a_w * (x1 - n_w)
        k_uv = suv * math.sqrt(luv / (math.pi * V))
        gust[k, 0] = math.sqrt(2.0) * k_uv * S[k, 0]
        gust[k, 1] = k_uv * (SQRT3 * S[k, 1] + (1.0 - SQRT3) * S[k, 2])
        gust[k, 2] = sw * math.sqrt(lw / (math.pi * V)) * (SQRT3 * S[k, 3]
                                                           + (1.0 - SQRT3) * S[k, 4])


def shear_factor(height) -> np.ndarray:
    """ln(h/z0)/ln(20/z0) with h in ft (0 below z0), for heights in m."""
    h = np.asarray(height, dtype=float) / FT
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.log(np.maximum(h, Z0_FT) / Z0_FT) / math.log(20.0 / Z0_FT)
    return np.where(h > Z0_FT, f, 0.0)


def wind_speed(mean: np.ndarray) -> float:
    """The fastest of the NED winds ``mean`` ((3,) or (N, 3), finite; m/s), or its largest
    component where that alone exceeds :data:`MAX_WIND` (the norm could overflow)."""
    big = float(np.max(np.abs(mean)))
    return big if big > MAX_WIND else float(np.max(np.linalg.norm(mean.reshape(-1, 3), axis=1)))


class Wind:
    """Mean wind (NED, m/s; the direction the air moves to), shear and Dryden turbulence.

    Parameters
    ----------
    mean : (3,) or (N, 3) array_like, default (0, 0, 0)
        Wind vector in NED (m/s), e.g. the paper's (6, 10, 0), or one per member; at most
        :data:`MAX_WIND` m/s.
    turbulence : {"none", "light", "moderate", "severe"}, default "none"
    shear : bool, default False
        Scale the mean wind with height (the mean then applies at 20 ft).
    seed : int or sequence of int, default 0
        Member i draws turbulence with seed ``seed + i`` (all below 2**63), or with
        ``seed[i]`` given one per member (:func:`member_seeds`).
    rate : float, default 25.0
        Update rate of the turbulence filters (Hz, in [0.01, 1e4]); a step shorter than
        1/rate updates them every ``round(1/(rate dt))`` steps.
    batch : int or None, default None
        Number of members. ``None``: one member with unbatched shapes — ``ned`` and ``gust``
        of shape (3,), ``step`` with scalar height and airspeed; an int N: (N, 3) and (N,).
    dt : float, default 0.01
        Time between calls of :meth:`step` (s, in [1e-6, 1]).

    Attributes
    ----------
    ned : ndarray, (3,) or (N, 3)
        The mean wind at each member's height (m/s, NED).
    gust : ndarray, (3,) or (N, 3)
        The turbulence in body axes (m/s), held between filter updates.
    """

    def __init__(self, mean=(0.0, 0.0, 0.0), turbulence: str = "none", shear: bool = False,
                 seed: int = 0, rate: float = 25.0, *, batch: int | None = None,
                 dt: float = 0.01):
        self.mean = _checks.finite_array("mean", mean)
        n = 1 if batch is None else _checks.batch("batch", batch)
        if self.mean.shape != (3,) and (batch is None or self.mean.shape != (n, 3)):
            per = f" or ({n}, 3), one per member" if batch is not None else ""
            raise ValueError(f"mean must be a NED vector of 3 numbers{per}; got shape "
                             f"{self.mean.shape}")
        speed = wind_speed(self.mean)
        if speed > MAX_WIND:
            got = self.mean.tolist() if self.mean.ndim == 1 else "a member's wind"
            raise ValueError(f"mean must be a wind of at most {MAX_WIND:g} m/s; got {got} "
                             f"({speed:.4g} m/s)")
        if not isinstance(turbulence, str):
            raise TypeError(f"turbulence must be one of {', '.join(map(repr, W20))}; got "
                            f"{turbulence!r}")
        self.turbulence = _checks.choice("turbulence", turbulence, tuple(W20))
        self.w20 = W20[self.turbulence]
        self.shear = _checks.boolean("shear", shear)
        self.batch = _checks.batch("batch", batch)
        n = 1 if self.batch is None else self.batch
        self._seeds = member_seeds(seed, n)
        self.seed = seed if np.shape(seed) == () else self._seeds.copy()
        self.rate = _checks.in_range("rate", rate, *RATE_RANGE)
        self.dt = _checks.in_range("dt", dt, *DT_RANGE)
        self._every = max(1, round(1.0 / (self.rate * self.dt)))
        self._S = np.zeros((n, 5))
        self._ned = np.zeros((n, 3))
        self._gust = np.zeros((n, 3))
        self._kernel = dryden_kernel.pick(n)
        self.ned = self._ned if self.batch is not None else self._ned[0]
        self.gust = self._gust if self.batch is not None else self._gust[0]
        self.reset()

    def for_batch(self, batch: int | None, dt: float) -> Wind:
        """A new Wind of the same mean, turbulence, shear, seed and rate for ``batch`` members
        stepped every ``dt`` (s) (per-member means and seeds need the same batch)."""
        return Wind(self.mean, self.turbulence, self.shear, self.seed, self.rate, batch=batch,
                    dt=dt)

    def reset(self) -> None:
        """Zero the filter states and restart the noise streams; ``ned`` back to the mean."""
        self._S[:] = 0.0
        self._step = 0
        self._calls = 0
        self._ned[:] = self.mean
        self._gust[:] = 0.0

    def step(self, height, airspeed) -> None:
        """Advance by dt and update ``ned`` and, when due, ``gust``.

        Parameters
        ----------
        height, airspeed : float or ndarray (N,)
            Height above the runway (m) and airspeed (m/s, ≥ 0) of each member, which set the
            Dryden scales (scalars when ``batch`` is None); finite.
        """
        height = self._signal("height", height)
        airspeed = self._signal("airspeed", airspeed)
        if np.any(airspeed < 0.0):
            raise ValueError(f"airspeed must be >= 0; got {airspeed.tolist()[:10]}")
        self.advance(height, airspeed)

    def _signal(self, name: str, value) -> np.ndarray:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{name} must be a number or an array of numbers; got "
                            f"{value!r}") from None
        n = 1 if self.batch is None else self.batch
        shapes = ((), (1,)) if self.batch is None else ((n,),)
        if arr.shape not in shapes:
            want = "a number" if self.batch is None else f"shape ({n},)"
            raise ValueError(f"{name} must be {want} (batch={self.batch}); got shape "
                             f"{arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite; got {arr.tolist()}")
        return np.ascontiguousarray(arr.reshape(n))

    def advance(self, height: np.ndarray, airspeed: np.ndarray) -> None:
        """:meth:`step` unchecked, the hot path: ``height`` and ``airspeed`` float arrays
        (N,) (N = 1 when ``batch`` is None), finite, the airspeed ≥ 0."""
        if self.batch is None:
            height = np.reshape(np.asarray(height, dtype=float), (1,))
            airspeed = np.reshape(np.asarray(airspeed, dtype=float), (1,))
        if self.shear:
            self._ned[:] = self.mean * shear_factor(height)[:, None]
        if self.w20 > 0.0 and self._calls % self._every == 0:
            self._kernel(self._S, np.ascontiguousarray(height), np.ascontiguousarray(airspeed),
                         self._seeds, self._step, self._every * self.dt, self.w20, self._gust)
            self._step += 1
        self._calls += 1
