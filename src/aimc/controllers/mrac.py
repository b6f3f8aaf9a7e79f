"""Model reference adaptive control with the Lyapunov rule (Åström & Wittenmark, *Adaptive
Control*, 2nd ed., Examples 5.2 and 5.7).

For a plant ``ẏ = −a y + b u`` and a reference model ``ẏm = −am ym + bm uc`` the control law
``u = θ1 uc − θ2 y`` with the Lyapunov rule

    θ̇1 = −γ uc e,   θ̇2 = γ y e,   e = y − ym

makes e → 0, and with a persistently exciting command θ1 → bm/b, θ2 → (am − a)/b. Here the law
is written with the regressor ``w = [uc, −y, 1]``, of which ``terms`` selects the entries in use
(default ``("uc", "y")``, Åström & Wittenmark's law): ``u = θᵀ w``, ``θ̇ = −γ sign(b) w e``,
integrated with a forward-Euler step of dt and projected onto ``bounds``.

The same element, with the IMC's designed closed loop ``G+ f`` as reference model and the terms
``("uc", "1")``, is the adaptive controller's compensation (paper §2, "compensation based on MRAC"):
a feed-forward gain and an offset adapted so the output follows the designed response. The
feedback term −θ2 y is left out there on purpose: the Lyapunov argument assumes a first-order
plant without delay, and with dead time that term destabilises the loop.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numba import prange

from .. import _checks
from .._jit import kernel
from ._base import BatchController


@kernel
def mrac_kernel(theta, num, den, uc_hist, ym_hist, uc, y, gain, lower, upper, use, u, ym_out,
                e_out):
    """One MRAC sample for every member; ``gain`` = γ·dt·sign(b), ``use`` masks w = [uc, −y, 1].
    """
    N = theta.shape[0]
    Ln = num.shape[0]
    Ld = den.shape[0]
    for m in prange(N):
        ym = num[0] * uc[m]
        for i in range(1, Ln):
            ym += num[i] * uc_hist[m, i - 1]
        for i in range(1, Ld):
            ym -= den[i] * ym_hist[m, i - 1]
        ym /= den[0]
        e = y[m] - ym
        um = 0.0
        for i in range(3):
            if use[i]:
                w = uc[m] if i == 0 else (-y[m] if i == 1 else 1.0)
                theta[m, i] = min(max(theta[m, i] - gain * w * e, lower[i]), upper[i])
                um += theta[m, i] * w
        u[m] = um
        ym_out[m] = ym
        e_out[m] = e
        for i in range(Ln - 2, 0, -1):
            uc_hist[m, i] = uc_hist[m, i - 1]
        if Ln > 1:
            uc_hist[m, 0] = uc[m]
        for i in range(Ld - 2, 0, -1):
            ym_hist[m, i] = ym_hist[m, i - 1]
        if Ld > 1:
            ym_hist[m, 0] = ym


def first_order_model(am: float, bm: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretisation of ``ẏm = −am ym + bm uc`` as polynomials in q⁻¹."""
    am = _checks.positive("reference_model am", am)
    bm = _checks.real("reference_model bm", bm)
    dt = _checks.positive("dt", dt)
    phi = math.exp(-am * dt)
    return np.array([0.0, bm / am * (1.0 - phi)]), np.array([1.0, -phi])


TERMS = ("uc", "y", "1")


class MRAC(BatchController):
    """Lyapunov-rule MRAC, ``u = θ1 uc − θ2 y + θ3`` (with the terms selected by ``terms``).

    Parameters
    ----------
    reference_model : (am, bm) or (num, den)
        Either the first-order model ``ẏm = −am ym + bm uc`` (two numbers), or a discrete model
        given as two arrays of coefficients in q⁻¹ (numerator, denominator).
    dt : float
        Sample time (s).
    batch : int, optional
        Number of members N (``None``: one controller on floats).
    gamma : float, default 1.0
        Adaptation gain γ (> 0).
    sign : {1, -1}, default 1
        Sign of the plant's high-frequency gain b.
    terms : tuple of {"uc", "y", "1"}, default ("uc", "y")
        The regressor entries in use: the command, the (negated) output, a constant.
    bounds : (array_like, array_like), optional
        Projection bounds on θ = [θ1, θ2, θ3] (default ±1e6).
    theta0 : array_like, optional
        Initial θ, shape (3,) (default zeros).

    Examples
    --------
    >>> mrac = MRAC((2.0, 2.0), dt=0.01, gamma=1.0)
    >>> mrac.step(1.0, 0.0)  # θ = 0 at first, e = 0: no control yet
    0.0
    """

    def __init__(self, reference_model, dt: float, gamma: float = 1.0, sign: float = 1.0,
                 terms=("uc", "y"), bounds=None, theta0=None, *, batch: int | None = None):
        super().__init__(dt, batch)
        try:
            rm = tuple(reference_model)
        except TypeError:
            rm = ()
        if len(rm) != 2 or isinstance(reference_model, str):
            raise TypeError("reference_model must be a pair (am, bm) of numbers or (num, den) of "
                            f"coefficient arrays; got {reference_model!r}")
        if np.ndim(rm[0]) == 0 and np.ndim(rm[1]) == 0:
            self.num, self.den = first_order_model(
                _checks.real("reference_model am", rm[0]),
                _checks.real("reference_model bm", rm[1]), self.dt)
        else:
            self.num = _checks.finite_array("reference_model num", rm[0], ndim=1)
            self.den = _checks.finite_array("reference_model den", rm[1], ndim=1)
            if self.den.size == 0 or self.den[0] == 0.0:
                raise ValueError("reference_model den must start with a non-zero coefficient")
        self.gamma = _checks.positive("gamma", gamma)
        if not np.isfinite(self.gamma * self.dt) or self.gamma * self.dt == 0.0:
            raise ValueError(f"gamma·dt must be a positive finite step; got gamma={self.gamma:g}, "
                             f"dt={self.dt:g}")
        if (isinstance(sign, bool) or not isinstance(sign, numbers.Real | np.integer | np.floating)
                or sign not in (1, -1)):
            raise ValueError(f"sign must be 1 or -1; got {sign!r}")
        self.sign = float(sign)
        if isinstance(terms, str):
            terms = (terms,)
        try:
            terms = tuple(terms)
        except TypeError:
            raise TypeError(f"terms must be a tuple of 'uc', 'y', '1'; got {terms!r}") from None
        for term in terms:
            _checks.choice("terms", term, TERMS)
        if not terms:
            raise ValueError("terms must name at least one of 'uc', 'y', '1'")
        self.terms = terms
        self._use = np.array([name in terms for name in TERMS])
        p = 3
        if bounds is None:
            self._lower, self._upper = np.full(p, -1e6), np.full(p, 1e6)
        else:
            self._lower, self._upper = _checks.bounds("bounds", bounds, p)
        self._theta0 = np.zeros(p) if theta0 is None else _checks.finite_array("theta0", theta0)
        if self._theta0.shape != (p,):
            raise ValueError(f"theta0 must have shape ({p},); got {self._theta0.shape}")
        self.reset()

    def _allocate(self, N: int) -> None:
        self.theta = np.tile(self._theta0, (N, 1))
        self._uc_hist = np.zeros((N, max(self.num.size - 1, 1)))
        self._ym_hist = np.zeros((N, max(self.den.size - 1, 1)))
        self._u, self._ym, self._e = np.empty(N), np.empty(N), np.empty(N)
        self._kernel = mrac_kernel.pick(N)
        self.log = {"theta": self.theta, "ym": self._ym, "e": self._e}

    def advance(self, uc: np.ndarray, y: np.ndarray) -> np.ndarray:
        """One sample, unchecked (see :class:`~aimc.controllers._base.BatchController`)."""
        self._kernel(self.theta, self.num, self.den, self._uc_hist, self._ym_hist, uc, y,
                    self.gamma * self.dt * self.sign, self._lower, self._upper, self._use,
                    self._u, self._ym, self._e)
        return self._u
