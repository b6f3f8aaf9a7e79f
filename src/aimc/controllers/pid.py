"""Discrete PID in ISA form with derivative filter, limits, anti-windup and bumpless changes.

The algorithm (Åström & Hägglund, *Advanced PID Control*, §13; Åström & Murray, *Feedback
Systems*, §10.5), with e = r − y and set-point weights b (proportional) and c (derivative):

    P(k) = kp (b r(k) − y(k))
    D(k) = ad D(k−1) + bd [(c r(k) − y(k)) − (c r(k−1) − y(k−1))],
           ad = τf/(τf + dt),  bd = kp td/(τf + dt)          (backward difference, filtered)
    v(k) = P(k) + I(k) + D(k);  w(k) = lag filter of v (backward Euler, if ``lag`` > 0)
    u(k) = sat(w(k))
    I(k+1) = I(k) + (kp dt/ti) e(k) + (dt/tt)(u_applied(k) − w(k))      (back-calculation)

With ``anti_windup="clamping"`` the integral is frozen instead while the output is saturated and
the error would drive it further. ``tt`` defaults to √(ti·td) (ti without derivative action).
The controller starts at rest: every past signal is zero, so with c = 1 the first sample has a
derivative kick, exactly as the linear controller has.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import _checks
from .._jit import kernel
from ..design.pid_rules import PIDGains
from ._base import BatchController

# State columns
_I, _D, _YP, _RP, _W, _E, _WL, _UA = range(8)


@njit(cache=True, inline="always")
def pid_sample(S, prm, m, r, y):
    """One PID sample of member ``m`` (state row ``S[m]``, coefficients ``prm`` as for
    :func:`_pid_kernel`) with set point ``r`` and measurement ``y``; returns u. The step of
    :class:`PID`, for kernels that fuse several loops into one pass (:attr:`PID.arrays`)."""
    kp, ki_dt, ad, bd, b, c = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5]
    lag_a, lag_b, lo, hi, bt, clamping = prm[6], prm[7], prm[8], prm[9], prm[10], prm[11]
    # the integral update of the previous sample, now that the applied input is known
    e_prev = S[m, _E]
    w_prev = S[m, _WL]
    if clamping > 0.0:
        saturated = S[m, _UA] != w_prev
        if not (saturated and e_prev * (w_prev - S[m, _UA]) > 0.0):
            S[m, _I] += ki_dt * e_prev
    else:
        S[m, _I] += ki_dt * e_prev + bt * (S[m, _UA] - w_prev)
    S[m, _D] = ad * S[m, _D] - bd * ((c * S[m, _RP] - S[m, _YP]) - (c * r - y))
    p = kp * (b * r - y)
    v = p + S[m, _I] + S[m, _D]
    w = lag_a * S[m, _W] + lag_b * v
    S[m, _W] = w
    um = min(max(w, lo), hi)
    S[m, _E] = r - y
    S[m, _WL] = w
    S[m, _UA] = um
    S[m, _YP] = y
    S[m, _RP] = r
    return um


@njit(cache=True, inline="always")
def pid_applied(S, m, u):
    """Member ``m`` of a PID's state ``S`` applied ``u`` (:meth:`PID.applied`)."""
    S[m, _UA] = u


@kernel
def _pid_kernel(S, prm, r, y, u):
    """One PID sample for every member (:func:`pid_sample`); prm = [kp, ki_dt, ad, bd, b, c,
    lag_a, lag_b, lo, hi, bt (dt/tt), clamping]. A zero state is the controller at rest (all
    past signals zero), so the first sample needs no special case."""
    for m in prange(r.shape[0]):
        u[m] = pid_sample(S, prm, m, r[m], y[m])


class PID(BatchController):
    """A discrete PID controller from :class:`~aimc.PIDGains`.

    Parameters
    ----------
    gains : PIDGains
        kp, ti, td, the derivative filter tau_f and the series lag.
    dt : float
        Sample time (s).
    batch : int, optional
        Number of members N (``None``: one controller on floats).
    limits : (low, high), optional
        Output limits.
    anti_windup : {"back-calculation", "clamping"}, default "back-calculation"
    tt : float, optional
        Tracking time constant for back-calculation (s).
    b, c : float, default 1.0, 0.0
        Set-point weights of the proportional and derivative terms (c = 0: derivative on the
        measurement, no derivative kick).

    Examples
    --------
    >>> from aimc import PIDGains
    >>> pid = PID(PIDGains(kp=2.0, ti=5.0), dt=0.1)
    >>> pid.step(1.0, 0.0)  # 2·(1 − 0) + 0
    2.0
    >>> round(pid.step(1.0, 0.0), 6)  # the integral has collected kp·dt/ti·e = 0.04
    2.04
    """

    def __init__(self, gains: PIDGains, dt: float, *, batch: int | None = None, limits=None,
                 anti_windup: str = "back-calculation", tt: float | None = None,
                 b: float = 1.0, c: float = 0.0):
        super().__init__(dt, batch)
        if not isinstance(gains, PIDGains):
            raise TypeError(f"gains must be PIDGains; got {type(gains).__name__}")
        self.anti_windup = _checks.choice("anti_windup", anti_windup,
                                          ("back-calculation", "clamping"))
        self.limits = _checks.limits("limits", limits)
        self._tt = None if tt is None else _checks.positive("tt", tt)
        self.b = _checks.real("b", b)
        self.c = _checks.real("c", c)
        self._set(gains)
        self.reset()

    def _set(self, g: PIDGains) -> None:
        dt = np.float64(self.dt)
        with np.errstate(all="ignore"):
            ki_dt = g.kp * dt / g.ti if math.isfinite(g.ti) else 0.0
            tt = self._tt or (math.sqrt(g.ti * g.td) if g.td > 0 and math.isfinite(g.ti)
                              else g.ti)
            bt = dt / tt if math.isfinite(tt) else 0.0
            lag_a, lag_b = ((g.lag / (g.lag + dt), dt / (g.lag + dt)) if g.lag > 0
                            else (0.0, 1.0))
            prm = np.array([
                g.kp, ki_dt, g.tau_f / (g.tau_f + dt), g.kp * g.td / (g.tau_f + dt), self.b,
                self.c, lag_a, lag_b, self.limits[0], self.limits[1], bt,
                1.0 if self.anti_windup == "clamping" else 0.0,
            ])
        coefficients = np.delete(prm, [8, 9])  # (the limits may be infinite)
        if not np.all(np.isfinite(coefficients)):
            raise ValueError(f"the discrete PID coefficients for gains {g} at dt={self.dt:g} s "
                             "are beyond the float range (kp·dt/ti, kp·td/(tau_f + dt) …); "
                             "rescale time or the gains")
        self.gains = g
        self._prm = prm

    def _allocate(self, N: int) -> None:
        self._S = np.zeros((N, 8))
        self._u = np.empty(N)
        self._kernel = _pid_kernel.pick(N)

    def advance(self, r, y):
        """One sample, unchecked (see :class:`~aimc.controllers._base.BatchController`)."""
        self._kernel(self._S, self._prm, r, y, self._u)
        return self._u

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(state (N, 8), coefficients): what :func:`pid_sample` steps, for kernels that run
        this PID inside their own loop over the batch (valid until the next ``reset`` or
        ``set_gains``)."""
        return self._S, self._prm

    def prime(self, r, y) -> None:
        """Start without a bump from the current signals: the previous set point and
        measurement become ``r`` and ``y``, so the first derivative term is zero."""
        r, y = self._inputs(r, y)
        self._S[:, _YP] = y
        self._S[:, _RP] = r

    def applied(self, u) -> None:
        """Track the input actually applied (back-calculation uses it)."""
        self._S[:, _UA] = self._applied_array(u)

    def set_gains(self, gains: PIDGains) -> None:
        """Change the gains without a bump in u: the integral absorbs the change in P."""
        if not isinstance(gains, PIDGains):
            raise TypeError(f"gains must be PIDGains; got {type(gains).__name__}")
        S = self._S
        old = self.gains.kp * (self.b * S[:, _RP] - S[:, _YP])
        new = gains.kp * (self.b * S[:, _RP] - S[:, _YP])
        S[:, _I] += old - new
        self._set(gains)
