"""Discrete ARX models ``A(q⁻¹) y(k) = q^(-nk) B(q⁻¹) u(k) + e(k)``.

Convention (the same as MATLAB's ``arx`` and the paper's §3.1)::

    A(q⁻¹) = 1 + a1 q⁻¹ + … + a_na q^(-na)
    B(q⁻¹) = b1 + b2 q⁻¹ + … + b_nb q^(-(nb-1))
    y(k) = -a1 y(k-1) - … - a_na y(k-na) + b1 u(k-nk) + … + b_nb u(k-nk-nb+1) + e(k)

so the parameter vector is θ = [a1 … a_na, b1 … b_nb] and the regressor is
φ(k) = [-y(k-1) … -y(k-na), u(k-nk) … u(k-nk-nb+1)] (paper eqs. 18–19, generalised).
The paper's example ``y(k) = -1.5y(k-1) - 0.6y(k-2) + 2u(k-1) - 1.4u(k-2)`` is
``ARX(a=[1.5, 0.6], b=[2, -1.4], nk=1)``.
"""

from __future__ import annotations

import control
import numpy as np
from scipy import signal

from .. import _checks

#: Coefficients smaller than this fraction of the largest one are treated as exact zeros when a
#: transfer function is converted to ARX form (round-off from polynomial algebra).
COEFFICIENT_TOLERANCE = 1e-12


class ARX:
    """A discrete single-input single-output ARX model.

    Parameters
    ----------
    a : array_like, shape (na,)
        Denominator coefficients a1 … a_na (the leading 1 of A is implied).
    b : array_like, shape (nb,)
        Numerator coefficients b1 … b_nb; ``b[0]`` multiplies ``u(k - nk)``.
    nk : int, default 1
        Input delay in samples (>= 0). ``nk = 0`` allows direct feed-through.
    dt : float, default 1.0
        Sample time in seconds.

    Examples
    --------
    >>> m = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)
    >>> m.theta
    array([ 1.5,  0.6,  2. , -1.4])
    """

    def __init__(self, a, b, nk: int = 1, dt: float = 1.0):
        self.a = _checks.finite_array("a", np.atleast_1d(_checks.float_array("a", a)), ndim=1)
        self.b = _checks.finite_array("b", np.atleast_1d(_checks.float_array("b", b)), ndim=1)
        if self.b.size == 0:
            raise ValueError("b must hold at least one coefficient (b1); got an empty array")
        if not np.any(self.b != 0.0):
            raise ValueError(f"b must have a non-zero coefficient; got {self.b}")
        self.nk = _checks.integer("nk", nk, minimum=0)
        self.dt = _checks.positive("dt", dt)
        self.a.setflags(write=False)
        self.b.setflags(write=False)

    # -- structure ----------------------------------------------------------------------------
    @property
    def na(self) -> int:
        """Number of a-coefficients."""
        return self.a.size

    @property
    def nb(self) -> int:
        """Number of b-coefficients."""
        return self.b.size

    @property
    def theta(self) -> np.ndarray:
        """Parameter vector θ = [a1 … a_na, b1 … b_nb] (paper eq. 18)."""
        return np.concatenate([self.a, self.b])

    @property
    def a_poly(self) -> np.ndarray:
        """A(q⁻¹) as coefficients of q⁰, q⁻¹, …: ``[1, a1, …, a_na]``."""
        return np.concatenate([[1.0], self.a])

    @property
    def b_poly(self) -> np.ndarray:
        """q^(-nk) B(q⁻¹) as coefficients of q⁰, q⁻¹, …: ``[0]*nk + [b1, …, b_nb]``."""
        return np.concatenate([np.zeros(self.nk), self.b])

    @classmethod
    def from_theta(cls, theta, na: int, nb: int, nk: int = 1, dt: float = 1.0) -> ARX:
        """Build a model from θ = [a1 … a_na, b1 … b_nb]."""
        na = _checks.integer("na", na, minimum=0)
        nb = _checks.integer("nb", nb, minimum=1)
        theta = _checks.finite_array("theta", theta, ndim=1)
        if theta.size != na + nb:
            raise ValueError(f"theta must have na + nb = {na + nb} entries; got {theta.size}")
        return cls(theta[:na], theta[na:], nk=nk, dt=dt)

    # -- conversions --------------------------------------------------------------------------
    def to_tf(self) -> control.TransferFunction:
        """The model as a discrete python-control ``TransferFunction`` in z (sample time dt)."""
        num_q, den_q = self.b_poly, self.a_poly
        order = max(num_q.size, den_q.size) - 1
        # Multiplying both polynomials in q⁻¹ by z^order gives polynomials in z (highest first).
        num_z = np.concatenate([num_q, np.zeros(order + 1 - num_q.size)])
        den_z = np.concatenate([den_q, np.zeros(order + 1 - den_q.size)])
        return control.tf(np.trim_zeros(num_z, "f"), den_z, self.dt)

    @classmethod
    def from_polynomials(cls, num_q, den_q, dt: float = 1.0, extra_delay: int = 0) -> ARX:
        """Build from B and A given as coefficient arrays in q⁻¹ (q⁰ first).

        Leading zeros of ``num_q`` become input delay; trailing zeros of both are dropped; the
        leading coefficient of ``den_q`` is normalised to 1.
        """
        num_q = _checks.finite_array("num_q", num_q, ndim=1)
        den_q = _checks.finite_array("den_q", den_q, ndim=1)
        if den_q.size == 0 or den_q[0] == 0.0:
            raise ValueError(
                f"den_q must start with a non-zero q^0 coefficient (a causal model); got {den_q}"
            )
        num_q = _clean(num_q / den_q[0])
        den_q = _clean(den_q / den_q[0])
        if not np.any(num_q):
            raise ValueError("num_q is zero: the model has no input-output path")
        nk = int(np.argmax(num_q != 0.0))
        b = np.trim_zeros(num_q[nk:], "b")
        a = np.trim_zeros(den_q[1:], "b")
        return cls(a, b, nk=nk + extra_delay, dt=dt)

    @classmethod
    def from_tf(cls, G: control.TransferFunction) -> ARX:
        """Convert a discrete, causal SISO python-control ``TransferFunction`` to ARX form."""
        if not isinstance(G, control.TransferFunction):
            raise TypeError(f"G must be a control.TransferFunction; got {type(G).__name__}")
        if not G.issiso():
            raise ValueError(f"G must be SISO; got {G.noutputs} outputs, {G.ninputs} inputs")
        if not G.isdtime(strict=True) or G.dt is True:
            raise ValueError(f"G must be discrete-time with a numeric sample time; got dt={G.dt}")
        num = np.trim_zeros(np.asarray(G.num_array[0, 0], dtype=float), "f")
        den = np.trim_zeros(np.asarray(G.den_array[0, 0], dtype=float), "f")
        if num.size > den.size:
            raise ValueError(
                f"G is not causal: numerator degree {num.size - 1} > denominator degree "
                f"{den.size - 1}"
            )
        # Dividing num and den by z^deg(den) turns them into polynomials in z⁻¹.
        num_q = np.concatenate([np.zeros(den.size - num.size), num])
        return cls.from_polynomials(num_q, den, dt=float(G.dt))

    # -- analysis -----------------------------------------------------------------------------
    def poles(self) -> np.ndarray:
        """Roots of z^na A(z⁻¹)."""
        return np.roots(self.a_poly) if self.na else np.empty(0, dtype=complex)

    def zeros(self) -> np.ndarray:
        """Roots of z^(nb-1) B(z⁻¹) (the input delay adds poles at z = 0, not zeros)."""
        return np.roots(self.b) if self.nb > 1 else np.empty(0, dtype=complex)

    def dcgain(self) -> float:
        """Steady-state gain B(1)/A(1) (±inf for a pole at z = 1)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return float(np.sum(self.b) / np.sum(self.a_poly))

    def is_stable(self) -> bool:
        """True when every pole lies strictly inside the unit circle."""
        return bool(np.all(np.abs(self.poles()) < 1.0))

    def frequency_response(self, omega) -> np.ndarray:
        """Complex response at z = exp(jω dt) for angular frequencies ``omega`` (rad/s)."""
        omega = _checks.finite_array("omega", omega)
        zinv = np.exp(-1j * omega * self.dt)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            num = np.polyval(self.b_poly[::-1], zinv)
            den = np.polyval(self.a_poly[::-1], zinv)
            g = num / den
        overflow = ~np.isfinite(g) & (den != 0)  # (a pole on the unit circle gives inf there)
        if np.any(overflow):
            raise ValueError(f"the frequency response at omega={omega[overflow][0]:g} rad/s "
                             "is beyond the float range (coefficients a, b up to "
                             f"{np.max(np.abs(self.theta)):.3g})")
        return g

    # -- simulation ---------------------------------------------------------------------------
    def simulate(self, u, e=None) -> np.ndarray:
        """Output sequence for input ``u`` from rest (all past inputs and outputs zero).

        Parameters
        ----------
        u : array_like, shape (..., N)
            Input samples; time runs along the last axis, leading axes are a batch.
        e : array_like, shape (..., N), optional
            Equation error (white noise entering as ``A y = B u + e``).

        Returns
        -------
        numpy.ndarray, shape (..., N)

        Raises
        ------
        aimc.SimulationError
            (a ``ValueError``) if the output becomes non-finite — an unstable model run for too
            long, or inputs beyond the float range — naming the first such sample. A growing
            output that stays finite is returned: an unstable model simulated briefly is
            legitimate.
        """
        u = _checks.finite_array("u", u)
        if e is not None:
            e = _checks.finite_array("e", e)
            if e.shape != u.shape:
                raise ValueError(f"e must have the shape of u {u.shape}; got {e.shape}")
        with np.errstate(over="ignore", invalid="ignore"):
            y = signal.lfilter(self.b_poly, self.a_poly, u, axis=-1)
            if e is not None:
                y = y + signal.lfilter([1.0], self.a_poly, e, axis=-1)
        if not np.all(np.isfinite(y)):
            self._nonfinite(y)
        return y

    def _nonfinite(self, y: np.ndarray):
        """Raise a :class:`~aimc.SimulationError` at the first sample where ``y`` is not finite.
        """
        bad = ~np.isfinite(y.reshape(-1, y.shape[-1]))
        k = int(np.min(np.argmax(bad, axis=1)[bad.any(axis=1)]))
        members = np.flatnonzero(bad[:, k]).tolist()
        rho = float(np.max(np.abs(self.poles()))) if self.na else 0.0
        where = f" for batch members {members[:10]}" if y.ndim > 1 else ""
        cause = (f"the model is unstable (A(q⁻¹), the coefficients a, has a pole of magnitude "
                 f"{rho:.6g} >= 1)" if rho >= 1.0
                 else "the input u or the coefficients b are too large for the float range")
        raise _checks.SimulationError(
            f"ARX.simulate: the output became non-finite at sample {k} (t = {k * self.dt:g} s)"
            f"{where}: {cause}; shorten the input (a growing but finite output is returned)",
            step=k, time=k * self.dt, members=members)

    def __repr__(self) -> str:
        return (
            f"ARX(a={self.a.tolist()}, b={self.b.tolist()}, nk={self.nk}, dt={self.dt:g})"
        )


def _clean(c: np.ndarray) -> np.ndarray:
    """Set coefficients that are round-off (relative to the largest) to exact zeros."""
    scale = np.max(np.abs(c)) if c.size else 0.0
    out = c.copy()
    out[np.abs(out) <= COEFFICIENT_TOLERANCE * scale] = 0.0
    return out
