"""Simulated plants for the closed-loop engine. Every state carries a leading batch axis.

A plant has ``dt`` and ``batch`` fixed at construction, ``reset()`` (back to rest),
``output()`` → y(k) from the current state, and ``step(u, t)``, which advances from t to t + dt
with the input held constant (zero-order hold); with ``batch=None`` these take and return
floats, with ``batch=N`` (N,) arrays. The engine uses the unchecked hot-path pair
``observe()`` → the (N,) output buffer and ``advance(u, t)`` with an (N,) array (N = 1 for
``batch=None``). The engine reads the output before the controller acts, so a plant may not
feed its input straight through to its output without delay.

* :class:`LTIPlant` — a continuous rational model plus dead time, discretised exactly: the state
  advances by ``x ← Φ x + Γ0 u(k−ℓ) + Γ1 u(k−ℓ−1)`` with the delay θ = ℓ·dt + τ' split into
  whole samples (a ring buffer of past inputs) and a fraction τ' (the modified z-transform).
  Parameters may be functions of time: the realisation is rebuilt whenever they change, and the
  physical state (the output and its derivatives) carries over.
* :class:`ARXPlant` — a discrete ARX model (possibly time-varying).
* :class:`StateSpacePlant` — a discrete python-control state-space model.
* :class:`NonlinearPlant` — ``dx/dt = f(x, u, t)`` integrated with RK4.

:func:`as_plant` turns ``FOPTD``, ``SOPTD``, ``DelayedTF``, ``ARX`` and discrete python-control
systems into plants.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import control
import numpy as np
from numba import njit, prange
from scipy import signal

from .. import _checks
from .._jit import kernel
from ..models.arx import ARX
from ..models.process import (
    FOPTD,
    SOPTD,
    DelayedTF,
    check_delay_samples,
    split_delay,
    zoh_matrices,
)


@kernel
def _lti_step(x, ring, pos, u, phi, g0, g1, ell, xnew):
    """x ← Φ x + Γ0 u(k−ℓ) + Γ1 u(k−ℓ−1) for every member; ``u`` is u(k), written at ``pos``."""
    N, n = x.shape
    L = ring.shape[1]
    for b in prange(N):
        ring[b, pos] = u[b]
        u0 = ring[b, (pos - ell) % L]
        u1 = ring[b, (pos - ell - 1) % L]
        for i in range(n):
            s = g0[i] * u0 + g1[i] * u1
            for j in range(n):
                s += phi[i, j] * x[b, j]
            xnew[b, i] = s
        for i in range(n):
            x[b, i] = xnew[b, i]


@njit(cache=True)
def _lti_output(x, ring, pos, c, d, lag, y):
    """y = C x + D u(t − θ); ``lag`` is how many samples back u(t − θ) sits."""
    N, n = x.shape
    L = ring.shape[1]
    for b in range(N):
        s = d * ring[b, (pos - lag) % L]
        for i in range(n):
            s += c[i] * x[b, i]
        y[b] = s


Realisation = tuple[np.ndarray, np.ndarray, np.ndarray, float, float]


def foptd_realisation(K: float, T: float, theta: float) -> Realisation:
    """x = y: ``T ẋ = −x + K u(t − θ)``."""
    _check_params(K=K, T=T, theta=theta)
    return np.array([[-1.0 / T]]), np.array([K / T]), np.array([1.0]), 0.0, theta


def soptd_realisation(K: float, T1: float, T2: float, theta: float) -> Realisation:
    """x1 = output of the first lag, x2 = y."""
    _check_params(K=K, T1=T1, T2=T2, theta=theta)
    A = np.array([[-1.0 / T1, 0.0], [1.0 / T2, -1.0 / T2]])
    return A, np.array([K / T1, 0.0]), np.array([0.0, 1.0]), 0.0, theta


def _check_params(**values):
    """Time-varying parameters are checked whenever they are evaluated."""
    for name, v in values.items():
        if not math.isfinite(v) or (name != "K" and (v < 0 or (v == 0 and name != "theta"))):
            raise ValueError(f"plant parameter {name} became {v} (must be finite, time "
                             "constants > 0, delay >= 0)")


def tf_realisation(m: DelayedTF) -> Realisation:
    """Controllable canonical form of the rational part (scipy's ``tf2ss``)."""
    if m.relative_degree() == 0 and m.num.size == 1:  # a pure gain
        return np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(m.num[0] / m.den[0]), m.delay
    A, B, C, D = signal.tf2ss(m.num, m.den)
    return A, B[:, 0], C[0], float(D[0, 0]), m.delay


class Plant:
    """What every plant shares: ``dt`` and ``batch`` at construction, the checked public
    ``output()``/``step(u, t)`` and the unchecked ``observe()``/``advance(u, t)``.

    Subclasses implement ``_allocate(N)``, ``observe()`` and ``advance(u, t)``.
    """

    def __init__(self, dt: float, batch: int | None = None):
        self.dt = _checks.positive("dt", dt)
        self.batch = _checks.batch("batch", batch)

    @property
    def size(self) -> int:
        """The number of members N (1 for ``batch=None``)."""
        return 1 if self.batch is None else self.batch

    def reset(self) -> None:
        """Back to rest (zero state and input history, or the initial state)."""
        self._allocate(self.size)

    def _allocate(self, N: int) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def observe(self) -> np.ndarray:  # pragma: no cover - overridden
        """y(k) as an (N,) buffer, valid until the next call (unchecked)."""
        raise NotImplementedError

    def advance(self, u: np.ndarray, t: float) -> None:  # pragma: no cover - overridden
        """Advance from t to t + dt with the (N,) float64 input ``u`` held (unchecked)."""
        raise NotImplementedError

    def output(self):
        """y(k): a float for ``batch=None``, else an (N,) array."""
        y = self.observe()
        return float(y[0]) if self.batch is None else np.array(y, dtype=float)

    def step(self, u, t: float) -> None:
        """Advance from t to t + dt with ``u`` (a number, or (N,) for a batch) held."""
        u = _checks.float_array("u", u)
        shape = () if self.batch is None else (self.size,)
        if u.shape != shape:
            raise ValueError(f"u must have shape {shape} (batch={self.batch}); got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError(f"u must be finite; got {u}")
        self.advance(np.ascontiguousarray(u.reshape(self.size)), _checks.real("t", t))


class LTIPlant(Plant):
    """A continuous linear plant with dead time, exact ZOH at the simulation step.

    Parameters
    ----------
    realisation : callable
        ``t -> (A, B, C, D, delay)``: state matrices (A (n, n), B (n,), C (n,), D scalar) and
        the dead time in seconds at time t.
    dt : float
        Sample time (s).
    time_varying : bool
        Whether ``realisation`` depends on t (otherwise it is evaluated once).
    batch : int, optional
        Number of members N (``None``: one plant on floats).
    """

    def __init__(self, realisation: Callable[[float], Realisation], dt: float,
                 time_varying: bool = False, *, batch: int | None = None):
        super().__init__(dt, batch)
        self._realise = realisation
        self.time_varying = time_varying
        A, _, _, D, delay = realisation(0.0)
        self.n_states = A.shape[0]
        check_delay_samples(_checks.nonnegative("delay", delay), self.dt)
        ell, frac = split_delay(delay, self.dt)
        if D != 0.0 and ell == 0 and frac == 0.0:
            raise ValueError(
                "the plant feeds its input straight to its output (D != 0, no delay): the loop "
                "would be algebraic; add a delay or a lag"
            )
        self._key = None
        self._ring_len = ell + 3
        self.reset()

    def _matrices(self, t: float):
        A, B, C, D, delay = self._realise(t)
        key = (A.tobytes(), B.tobytes(), C.tobytes(), D, delay)
        if key != self._key:
            check_delay_samples(_checks.nonnegative("delay", delay), self.dt)
            ell, frac = split_delay(delay, self.dt)
            if ell + 2 >= self._ring.shape[1]:  # a growing delay needs a longer buffer
                self._grow(ell + 3)
            if A.shape[0]:
                phi, g0, g1 = zoh_matrices(A, B, self.dt, frac)
            else:  # a pure gain with delay: only the input buffer moves
                phi, g0, g1 = np.zeros((0, 0)), np.zeros(0), np.zeros(0)
            self._key = key
            self._phi, self._g0, self._g1 = phi, g0, g1
            self._c, self._d = np.ascontiguousarray(C, dtype=float), float(D)
            self._ell = ell
            # u(t_k − θ) = u(k − ℓ) (or u(k − ℓ − 1) with a fraction); at output time the ring's
            # newest entry is u(k − 1), so u(k − j) sits j − 1 places back.
            self._lag = max(ell + (1 if frac > 0.0 else 0) - 1, 0)
        return self

    def _grow(self, length: int) -> None:
        old, L = self._ring, self._ring.shape[1]
        new = np.zeros((old.shape[0], length))
        for j in range(L):  # keep the last L inputs at their ages
            new[:, (self._pos - j) % length] = old[:, (self._pos - j) % L]
        self._ring = new

    def _allocate(self, N: int) -> None:
        self._x = np.zeros((N, self.n_states))
        self._xnew = np.zeros_like(self._x)
        self._step_kernel = _lti_step.pick(N)
        self._ring = np.zeros((N, self._ring_len))
        self._pos = 0
        self._y = np.zeros(N)
        self._key = None
        self._matrices(0.0)

    def observe(self) -> np.ndarray:
        """y(k) (shape (N,); an internal buffer, valid until the next call)."""
        _lti_output(self._x, self._ring, self._pos, self._c, self._d, self._lag, self._y)
        return self._y

    def advance(self, u: np.ndarray, t: float) -> None:
        """Advance from t to t + dt with the input ``u`` (N,) held."""
        if self.time_varying:
            self._matrices(t)
        self._pos = (self._pos + 1) % self._ring.shape[1]
        if self.n_states:
            self._step_kernel(self._x, self._ring, self._pos, u, self._phi, self._g0, self._g1,
                              self._ell, self._xnew)
        else:
            self._ring[:, self._pos] = u

    @property
    def state(self) -> np.ndarray:
        """The continuous state x (N, n)."""
        return self._x.copy()


@njit(cache=True)
def _arx_step(a, b, nk, y_hist, u_hist, u, y_out):
    """Shift u(k) in; y(k+1) = −Σ a_i y(k+1−i) + Σ b_j u(k+1−nk−j)."""
    N = y_hist.shape[0]
    na = a.shape[0]
    nb = b.shape[0]
    L = u_hist.shape[1]
    for m in range(N):
        for j in range(L - 1, 0, -1):
            u_hist[m, j] = u_hist[m, j - 1]
        u_hist[m, 0] = u[m]  # u_hist[:, j] = u(k − j)
        s = 0.0
        for i in range(na):
            s -= a[i] * y_hist[m, i]
        for j in range(nb):
            s += b[j] * u_hist[m, nk - 1 + j]
        for i in range(na - 1, 0, -1):
            y_hist[m, i] = y_hist[m, i - 1]
        if na:
            y_hist[m, 0] = s
        y_out[m] = s


class ARXPlant(Plant):
    """A discrete ARX plant, ``A(q⁻¹) y = q^(-nk) B(q⁻¹) u``.

    Parameters
    ----------
    model : ARX or callable
        The model, or ``t -> ARX`` for a time-varying plant (same na, nb, nk throughout).
    dt : float
        Simulation step; must equal the model's sample time.
    batch : int, optional
        Number of members N (``None``: one plant on floats).
    """

    def __init__(self, model: ARX | Callable[[float], ARX], dt: float, *,
                 batch: int | None = None):
        super().__init__(dt, batch)
        self.time_varying = callable(model) and not isinstance(model, ARX)
        self._model_at = model if self.time_varying else (lambda t: model)
        m = self._model_at(0.0)
        if not isinstance(m, ARX):
            raise TypeError(f"model must be an ARX model (or return one); got {type(m).__name__}")
        if m.nk < 1:
            raise ValueError("an ARX plant needs nk >= 1 (no direct feed-through)")
        if not math.isclose(m.dt, self.dt, rel_tol=1e-9):
            raise ValueError(f"the ARX model's sample time {m.dt} differs from dt={self.dt}")
        self.na, self.nb, self.nk = m.na, m.nb, m.nk
        self.reset()

    def _allocate(self, N: int) -> None:
        self._y_hist = np.zeros((N, max(self.na, 1)))
        self._u_hist = np.zeros((N, self.nk + self.nb))
        self._y = np.zeros(N)

    def observe(self) -> np.ndarray:
        """y(k) (an internal buffer, valid until the next ``advance``)."""
        return self._y

    def advance(self, u: np.ndarray, t: float) -> None:
        """Record u(k) and compute y(k+1)."""
        m = self._model_at(t + self.dt)
        if (m.na, m.nb, m.nk) != (self.na, self.nb, self.nk):
            raise ValueError("a time-varying ARX plant must keep na, nb and nk")
        y_hist = self._y_hist if self.na else self._y_hist[:, :0]
        _arx_step(m.a, m.b, m.nk, y_hist, self._u_hist, u, self._y)


class StateSpacePlant(Plant):
    """A discrete python-control state-space (or transfer-function) plant with D = 0."""

    def __init__(self, sys, dt: float, *, batch: int | None = None):
        super().__init__(dt, batch)
        if not isinstance(sys, control.TransferFunction | control.StateSpace):
            raise TypeError(f"sys must be a discrete control.StateSpace or TransferFunction; got "
                            f"{sys!r} ({type(sys).__name__})")
        ss = control.ss(sys)
        if not ss.isdtime(strict=True) or not math.isclose(float(ss.dt), self.dt, rel_tol=1e-9):
            raise ValueError(f"sys must be discrete with sample time dt={self.dt}; got {ss.dt}")
        if ss.ninputs != 1 or ss.noutputs != 1:
            raise ValueError("sys must be SISO")
        if np.any(np.asarray(ss.D) != 0):
            raise ValueError("sys must have D = 0 (no direct feed-through)")
        self._phi = np.asarray(ss.A, dtype=float)
        self._g0 = np.asarray(ss.B, dtype=float)[:, 0]
        self._g1 = np.zeros_like(self._g0)
        self._c = np.asarray(ss.C, dtype=float)[0]
        self.n_states = self._phi.shape[0]
        self.reset()

    def _allocate(self, N: int) -> None:
        self._x = np.zeros((N, self.n_states))
        self._xnew = np.zeros_like(self._x)
        self._ring = np.zeros((N, 2))
        self._y = np.zeros(N)

    def observe(self) -> np.ndarray:
        """y(k) = C x(k)."""
        np.dot(self._x, self._c, out=self._y)
        return self._y

    def advance(self, u: np.ndarray, t: float) -> None:
        """x(k+1) = A x(k) + B u(k)."""
        _lti_step(self._x, self._ring, 0, u, self._phi, self._g0, self._g1, 0, self._xnew)


class NonlinearPlant(Plant):
    """``dx/dt = f(x, u, t)``, integrated with the classical RK4 at ``substeps`` per sample.

    Parameters
    ----------
    f : callable
        ``f(x, u, t)`` with x of shape (N, n) and u of shape (N,), returning (N, n).
    x0 : array_like, shape (n,) or (N, n)
        Initial state.
    dt : float
        Sample time (s).
    output : callable, optional
        ``h(x) -> (N,)``; default the first state.
    substeps : int, default 1
        RK4 steps per sample (the input is held over the sample).
    batch : int, optional
        Number of members N (``None``: one plant on floats; an (N, n) ``x0`` needs
        ``batch=N``).
    """

    def __init__(self, f: Callable, x0, dt: float, output: Callable | None = None,
                 substeps: int = 1, *, batch: int | None = None):
        super().__init__(dt, batch)
        if not callable(f):
            raise TypeError(f"f must be a callable f(x, u, t); got {f!r}")
        if output is not None and not callable(output):
            raise TypeError(f"output must be a callable h(x) or None; got {output!r}")
        self.f = f
        self.x0 = _checks.finite_array("x0", x0)
        if self.x0.ndim not in (1, 2):
            raise ValueError(f"x0 must have shape (n,) or (N, n); got {self.x0.shape}")
        if self.x0.ndim == 2 and self.x0.shape[0] != self.size:
            raise ValueError(f"x0 of shape {self.x0.shape} needs batch={self.x0.shape[0]}; "
                             f"got batch={self.batch}")
        self.h = output or (lambda x: x[:, 0])
        self.substeps = _checks.integer("substeps", substeps, minimum=1)
        self.reset()

    def _allocate(self, N: int) -> None:
        self._x = np.broadcast_to(self.x0, (N, self.x0.shape[-1])).astype(float).copy()

    def observe(self) -> np.ndarray:
        """y(k) = h(x(k))."""
        return np.asarray(self.h(self._x), dtype=float).reshape(self.size)

    def advance(self, u: np.ndarray, t: float) -> None:
        """One sample of RK4 with u held."""
        h = self.dt / self.substeps
        x = self._x
        for i in range(self.substeps):
            ti = t + i * h
            k1 = self.f(x, u, ti)
            k2 = self.f(x + 0.5 * h * k1, u, ti + 0.5 * h)
            k3 = self.f(x + 0.5 * h * k2, u, ti + 0.5 * h)
            k4 = self.f(x + h * k3, u, ti + h)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        self._x = x

    @property
    def state(self) -> np.ndarray:
        """x (N, n)."""
        return self._x.copy()


def as_plant(obj, dt: float, batch: int | None = None):
    """Turn a model into a plant for :func:`aimc.simulate` with ``batch`` members.

    FOPTD and SOPTD keep a physical realisation (so time-varying K, T, θ act on a state that
    keeps its meaning); other :class:`~aimc.DelayedTF` use scipy's canonical form; ``ARX`` and
    discrete python-control systems run as they are; a :class:`Plant` (or any object with
    ``reset``/``output``/``step``) is returned unchanged.
    """
    if isinstance(obj, Plant) or all(hasattr(obj, a) for a in ("reset", "output", "step")):
        return obj
    if isinstance(obj, FOPTD):
        return LTIPlant(lambda t: foptd_realisation(*obj.params_at(t)), dt, obj.time_varying,
                        batch=batch)
    if isinstance(obj, SOPTD):
        return LTIPlant(lambda t: soptd_realisation(*obj.params_at(t)), dt, obj.time_varying,
                        batch=batch)
    if isinstance(obj, DelayedTF):
        real = tf_realisation(obj)
        return LTIPlant(lambda t: real, dt, batch=batch)
    if isinstance(obj, ARX):
        return ARXPlant(obj, dt, batch=batch)
    if isinstance(obj, control.TransferFunction | control.StateSpace):
        if obj.isdtime(strict=True):
            return StateSpacePlant(obj, dt, batch=batch)
        return as_plant(DelayedTF(control.tf(obj)), dt, batch)
    raise TypeError(
        "plant must be an FOPTD, SOPTD, DelayedTF, ARX, python-control system or an object with "
        f"reset/output/step; got {type(obj).__name__}"
    )
