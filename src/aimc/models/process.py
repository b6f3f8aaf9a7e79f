"""Continuous-time process models: a rational transfer function plus dead time.

``G(s) = N(s)/D(s) · exp(-θ s)`` — the model class of the paper's eq. 13 generalised. The rational
part is a python-control ``TransferFunction``; the delay is kept exact (a number of seconds), so
frequency responses carry the true phase ``-ωθ`` and no Padé approximation is made unless asked
for with :meth:`DelayedTF.pade`.

``FOPTD`` and ``SOPTD`` are the usual first- and second-order special cases. Their parameters may
be numbers or functions of time ``t`` (drift, jumps) for use as a simulated plant; everything that
designs a controller from them uses the values at ``t = 0``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import control
import numpy as np
from scipy import linalg, signal

from .. import _checks
from .arx import ARX

#: Delays within this many samples of an integer count are treated as an integer number of samples.
SAMPLE_TOLERANCE = 1e-9

#: The longest dead time, in samples, that a discretisation or a simulated plant accepts (every
#: delayed sample is stored).
MAX_DELAY_SAMPLES = 10**6

Param = float | Callable[[float], float]


def check_tf(name: str, G) -> control.TransferFunction:
    """Validate a continuous, SISO, proper transfer function with finite coefficients."""
    if not isinstance(G, control.TransferFunction):
        raise TypeError(f"{name} must be a control.TransferFunction; got {type(G).__name__}")
    if not G.issiso():
        raise ValueError(f"{name} must be SISO; got {G.noutputs} outputs and {G.ninputs} inputs")
    if G.isdtime(strict=True):
        raise ValueError(f"{name} must be continuous-time (dt=0); got dt={G.dt}")
    num = np.trim_zeros(np.asarray(G.num_array[0, 0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(G.den_array[0, 0], dtype=float), "f")
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError(f"{name} must have finite coefficients; got num={num}, den={den}")
    if den.size == 0:
        raise ValueError(f"{name} has a zero denominator")
    if num.size == 0:
        raise ValueError(f"{name} is identically zero")
    if num.size > den.size:
        raise ValueError(
            f"{name} must be proper (numerator degree <= denominator degree); got degrees "
            f"{num.size - 1} > {den.size - 1}"
        )
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        scaled = np.concatenate([num, den]) / den[0]
    if not np.all(np.isfinite(scaled)):
        raise ValueError(f"{name}'s coefficients divided by the leading denominator coefficient "
                         f"{den[0]:g} are beyond the float range; got num={num}, den={den}")
    return G


class DelayedTF:
    """A rational transfer function with an exact dead time, ``G(s) exp(-delay·s)``.

    Parameters
    ----------
    tf : control.TransferFunction
        The delay-free rational part: continuous, SISO, proper, finite coefficients.
    delay : float, default 0.0
        Dead time θ in seconds (>= 0).

    Examples
    --------
    >>> import control
    >>> G = DelayedTF(control.tf([2.0], [10.0, 1.0]), delay=3.0)
    >>> float(abs(G.frequency_response([0.0])[0]))
    2.0
    """

    time_varying = False

    def __init__(self, tf: control.TransferFunction, delay: float = 0.0):
        self._tf = check_tf("tf", tf)
        self._num = np.trim_zeros(np.asarray(tf.num_array[0, 0], dtype=float), "f")
        self._den = np.trim_zeros(np.asarray(tf.den_array[0, 0], dtype=float), "f")
        self._num.setflags(write=False)
        self._den.setflags(write=False)
        self._delay = _checks.nonnegative("delay", delay)

    @property
    def tf(self) -> control.TransferFunction:
        """The delay-free rational part N(s)/D(s)."""
        return self._tf

    @property
    def delay(self) -> float:
        """Dead time θ (s)."""
        return self._delay

    @property
    def num(self) -> np.ndarray:
        """Numerator coefficients, highest power of s first."""
        return self._num

    @property
    def den(self) -> np.ndarray:
        """Denominator coefficients, highest power of s first."""
        return self._den

    def at(self, t: float) -> DelayedTF:
        """The model frozen at time ``t`` (a constant model returns itself)."""
        return self

    def poles(self) -> np.ndarray:
        """Poles of the rational part."""
        return np.roots(self.den)

    def zeros(self) -> np.ndarray:
        """Zeros of the rational part."""
        return np.roots(self.num)

    def dcgain(self) -> float:
        """Steady-state gain G(0) (the delay does not change it)."""
        return float(np.real(self._tf.dcgain()))

    def relative_degree(self) -> int:
        """Degree of the denominator minus degree of the numerator."""
        return self.den.size - self.num.size

    def frequency_response(self, omega) -> np.ndarray:
        """Exact complex response ``G(jω) exp(-jωθ)`` for ``omega`` in rad/s (no Padé)."""
        omega = _checks.finite_array("omega", omega)
        s = 1j * omega
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            den = np.polyval(self._den, s)
            g = np.polyval(self._num, s) / den * np.exp(-s * self._delay)
        overflow = ~np.isfinite(g) & (den != 0)  # (a pole on the axis gives inf there)
        if np.any(overflow):
            raise ValueError(f"the frequency response at omega={omega[overflow][0]:g} rad/s is "
                             f"beyond the float range for num={self.num}, den={self.den}")
        return g

    def pade(self, order: int = 1) -> control.TransferFunction:
        """Rational approximation: the rational part times an ``order``-th order Padé delay.

        Uses python-control's :func:`control.pade`. ``order = 0`` drops the delay.
        """
        order = _checks.integer("order", order, minimum=0)
        if self._delay == 0.0 or order == 0:
            return self._tf
        num, den = control.pade(self._delay, order)
        return self._tf * control.tf(num, den)

    def discretize(self, dt: float, fractional: str = "exact") -> ARX:
        """Zero-order-hold discretisation with the dead time handled exactly.

        The delay is split as θ = ℓ·dt + τ' with ℓ an integer and 0 <= τ' < dt. The integer part
        becomes ℓ samples of input delay. The fractional remainder τ' is handled according to
        ``fractional``:

        ``"exact"`` (default)
            The modified z-transform (Åström & Wittenmark, *Computer-Controlled Systems*, §2.3):
            ``x(k+1) = Φ x(k) + Γ0 u(k-ℓ) + Γ1 u(k-ℓ-1)`` with ``Φ = e^{A dt}``,
            ``Γ0 = ∫0^{dt-τ'} e^{As} ds B``, ``Γ1 = e^{A(dt-τ')} ∫0^{τ'} e^{As} ds B``. The sampled
            response then equals the continuous one at every sample instant; B gains one
            coefficient.
        ``"round"``
            The delay is rounded to the nearest whole number of samples.
        ``"error"``
            A ``ValueError`` unless the delay is a whole number of samples.

        Returns
        -------
        ARX
            ``A(q⁻¹) y = q^(-nk) B(q⁻¹) u`` with sample time ``dt``.
        """
        dt = _checks.positive("dt", dt)
        _checks.choice("fractional", fractional, ("exact", "round", "error"))
        check_delay_samples(self._delay, dt)
        ell, frac = split_delay(self._delay, dt)
        if frac > 0.0 and fractional == "round":
            ell, frac = round(self._delay / dt), 0.0
        elif frac > 0.0 and fractional == "error":
            raise ValueError(
                f"delay {self._delay} s is {self._delay / dt:.6g} samples of dt={dt} s, not a "
                "whole number; pass fractional='exact' or 'round'"
            )
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            a_q, h = _sampled_impulse(self.num, self.den, dt, frac)
            # B(q⁻¹) = A(q⁻¹)·H(q⁻¹), truncated: exact because H is rational with denominator A.
            b_q = np.convolve(a_q, h)[: h.size]
        if not (np.all(np.isfinite(a_q)) and np.all(np.isfinite(b_q))):
            poles = ", ".join(f"{p:.3g}" for p in self.poles())
            raise ValueError(
                f"the zero-order-hold discretisation at dt={dt:g} s is not finite for this model "
                f"(poles {poles or 'none'}; gain {self.dcgain():.3g}): dt or the model's "
                "coefficients are beyond the float range relative to each other; rescale time or "
                "choose dt nearer the model's time constants")
        if not np.any(b_q):
            raise ValueError(
                f"the zero-order-hold discretisation at dt={dt:g} s has no input-output path left "
                f"(poles {', '.join(f'{p:.3g}' for p in self.poles())}): every sampled "
                "coefficient underflowed; choose dt nearer the model's time constants")
        return ARX.from_polynomials(b_q, a_q, dt=dt, extra_delay=ell)

    def __repr__(self) -> str:
        return f"DelayedTF(num={self.num.tolist()}, den={self.den.tolist()}, delay={self.delay:g})"


def check_delay_samples(delay: float, dt: float) -> None:
    """Refuse a dead time of more than :data:`MAX_DELAY_SAMPLES` samples, naming both."""
    if delay / dt > MAX_DELAY_SAMPLES:
        raise ValueError(
            f"the dead time {delay:g} s is {delay / dt:.3g} samples of dt={dt:g} s, more than "
            f"the {MAX_DELAY_SAMPLES:.0e} that are stored; choose a larger dt (or rescale time)")


def split_delay(delay: float, dt: float) -> tuple[int, float]:
    """θ = ℓ·dt + τ' with ℓ whole and 0 <= τ' < dt (a delay within :data:`SAMPLE_TOLERANCE`
    samples of a whole number counts as whole)."""
    samples = delay / dt
    whole = round(samples)
    if abs(samples - whole) <= SAMPLE_TOLERANCE * max(1.0, samples):
        return int(whole), 0.0
    ell = math.floor(samples)
    return ell, delay - ell * dt


def zoh_matrices(A, B, dt: float, frac: float):
    """Zero-order hold with a fractional input delay τ' = ``frac`` (the modified z-transform,
    Åström & Wittenmark, *Computer-Controlled Systems*, §2.3): ``x(k+1) = Φ x(k) + Γ0 u(k) +
    Γ1 u(k−1)`` with Φ = e^{A dt}, Γ0 = ∫0^{dt−τ'} e^{As} ds B, Γ1 = e^{A(dt−τ')} ∫0^{τ'} e^{As}
    ds B. ``A`` (n, n), ``B`` (n,); returns Φ (n, n), Γ0 (n,), Γ1 (n,)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1)
    n = A.shape[0]

    def expm_aug(t):
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = A * t
        m[:n, n] = B * t
        e = linalg.expm(m)
        return e[:n, :n], e[:n, n]

    phi, gamma = expm_aug(dt)
    if frac == 0.0:
        return phi, gamma, np.zeros(n)
    phi_rest, gamma0 = expm_aug(dt - frac)
    _, gamma_frac = expm_aug(frac)
    return phi, gamma0, phi_rest @ gamma_frac


def _sampled_impulse(num, den, dt, frac):
    """A(q⁻¹) and the first samples of the pulse response of the ZOH-sampled system.

    The pulse response excludes the integer part of the delay; ``frac`` (0 <= frac < dt) is the
    fractional remainder.
    """
    poles = np.roots(den)
    a_q = np.real(np.poly(np.exp(poles * dt))) if poles.size else np.ones(1)
    n = poles.size
    length = n + 2  # enough samples to fix all n+2 numerator coefficients
    h = np.zeros(length)
    if n == 0:
        d = num[-1] / den[-1]
        h[1 if frac > 0.0 else 0] = d
        return a_q, h
    with warnings.catch_warnings():  # tiny leading coefficients: the result is checked instead
        warnings.simplefilter("ignore", signal.BadCoefficients)
        A, B, C, D = signal.tf2ss(num, den)
    D = float(D.squeeze())
    C = C[0]
    phi, gamma0, gamma1 = zoh_matrices(A, B[:, 0], dt, frac)
    if frac == 0.0:
        h[0] = D
        x = gamma0
        for k in range(1, length):
            h[k] = C @ x
            x = phi @ x
        return a_q, h
    # Unit pulse at k = 0: x(1) = Γ0, x(2) = Φ Γ0 + Γ1, then the free response;
    # y(k) = C x(k) + D u(k-1).
    h[0] = 0.0
    x = gamma0
    h[1] = C @ x + D
    x = phi @ x + gamma1
    for k in range(2, length):
        h[k] = C @ x
        x = phi @ x
    return a_q, h


def _param(name: str, value: Param, check) -> tuple[float, Callable[[float], float] | None]:
    """Split a parameter into its value at t = 0 and, if time-varying, its schedule."""
    if callable(value):
        return check(f"{name}(0)", value(0.0)), value
    return check(name, value), None


def _representable(given: str, *values) -> None:
    """Refuse parameters whose model coefficients (gain over time constants …) overflow or
    vanish in floating point."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        v = np.array(values, dtype=float)
    if not np.all(np.isfinite(v)) or np.any(v == 0.0):
        raise ValueError(f"the model with {given} has coefficients beyond the float range (gain "
                         "over time constants, or their products); rescale time or the gain")


def _nonzero(name: str, value) -> float:
    x = _checks.real(name, value)
    if x == 0.0:
        raise ValueError(f"{name} must be non-zero (a process with zero gain cannot be controlled)")
    return x


class FOPTD(DelayedTF):
    """First-order plus dead time ``K exp(-θ s) / (T s + 1)`` (paper eq. 13).

    Parameters
    ----------
    K : float or callable
        Steady-state gain (non-zero), or a function ``K(t)``.
    T : float or callable
        Time constant in seconds (> 0), or ``T(t)``.
    theta : float or callable, default 0.0
        Dead time in seconds (>= 0), or ``theta(t)``.

    Notes
    -----
    A function of time makes the model time-varying for simulation (see :meth:`at`); every design
    function uses the values at ``t = 0`` (``model.K``, ``model.T``, ``model.theta``).
    """

    def __init__(self, K: Param, T: Param, theta: Param = 0.0):
        self.K, self._K = _param("K", K, _nonzero)
        self.T, self._T = _param("T", T, _checks.positive)
        self.theta, self._theta = _param("theta", theta, _checks.nonnegative)
        self.time_varying = any(f is not None for f in (self._K, self._T, self._theta))
        with np.errstate(all="ignore"):
            K, T = np.float64(self.K), np.float64(self.T)
            _representable(f"K={self.K:g}, T={self.T:g}", K / T, 1.0 / T)
        super().__init__(control.tf([self.K], [self.T, 1.0]), self.theta)

    def params_at(self, t: float) -> tuple[float, float, float]:
        """``(K, T, theta)`` at time ``t`` (not validated: see :meth:`at`)."""
        pairs = ((self.K, self._K), (self.T, self._T), (self.theta, self._theta))
        return tuple(float(f(t)) if f is not None else v for v, f in pairs)

    def at(self, t: float) -> FOPTD:
        """The constant model with the parameter values at time ``t``."""
        return self if not self.time_varying else FOPTD(*self.params_at(t))

    def __repr__(self) -> str:
        tag = ", time-varying" if self.time_varying else ""
        return f"FOPTD(K={self.K:g}, T={self.T:g}, theta={self.theta:g}{tag})"


class SOPTD(DelayedTF):
    """Second-order plus dead time ``K exp(-θ s) / ((T1 s + 1)(T2 s + 1))``.

    Parameters
    ----------
    K : float or callable
        Steady-state gain (non-zero), or ``K(t)``.
    T1, T2 : float or callable
        Time constants in seconds (> 0), or functions of t.
    theta : float or callable, default 0.0
        Dead time in seconds (>= 0), or ``theta(t)``.
    """

    def __init__(self, K: Param, T1: Param, T2: Param, theta: Param = 0.0):
        self.K, self._K = _param("K", K, _nonzero)
        self.T1, self._T1 = _param("T1", T1, _checks.positive)
        self.T2, self._T2 = _param("T2", T2, _checks.positive)
        self.theta, self._theta = _param("theta", theta, _checks.nonnegative)
        self.time_varying = any(f is not None for f in (self._K, self._T1, self._T2, self._theta))
        with np.errstate(all="ignore"):
            T1, T2 = np.float64(self.T1), np.float64(self.T2)
            T12 = T1 * T2
            den = np.polymul([self.T1, 1.0], [self.T2, 1.0])
            _representable(f"K={self.K:g}, T1={self.T1:g}, T2={self.T2:g}", T12, self.K / T12,
                           1.0 / T12, (T1 + T2) / T12)
        super().__init__(control.tf([self.K], den), self.theta)

    def params_at(self, t: float) -> tuple[float, float, float, float]:
        """``(K, T1, T2, theta)`` at time ``t`` (not validated: see :meth:`at`)."""
        pairs = ((self.K, self._K), (self.T1, self._T1), (self.T2, self._T2),
                 (self.theta, self._theta))
        return tuple(float(f(t)) if f is not None else v for v, f in pairs)

    def at(self, t: float) -> SOPTD:
        """The constant model with the parameter values at time ``t``."""
        return self if not self.time_varying else SOPTD(*self.params_at(t))

    def __repr__(self) -> str:
        tag = ", time-varying" if self.time_varying else ""
        return (
            f"SOPTD(K={self.K:g}, T1={self.T1:g}, T2={self.T2:g}, theta={self.theta:g}{tag})"
        )


def as_model(G, delay: float | None = 0.0, name: str = "G") -> DelayedTF:
    """Accept a process model, or a ``TransferFunction`` plus a delay, as a :class:`DelayedTF`
    (``name`` is the argument's name in error messages)."""
    if not isinstance(G, DelayedTF | control.TransferFunction):
        raise TypeError(f"{name} must be a process model (FOPTD, SOPTD, DelayedTF) or a "
                        f"continuous control.TransferFunction; got {G!r} ({type(G).__name__})")
    if delay is not None:
        delay = _checks.nonnegative("delay", delay)
    if isinstance(G, DelayedTF):
        if delay not in (None, 0.0):
            raise ValueError(
                f"delay={delay!r} was given with a {type(G).__name__} that already carries its "
                f"delay ({G.delay:g} s); pass one or the other"
            )
        return G
    return DelayedTF(G, 0.0 if delay is None else delay)
