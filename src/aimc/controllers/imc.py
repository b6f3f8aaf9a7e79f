"""Discrete internal model control with a fixed internal model (paper Figures 1–2).

At each sample::

    ym(k) = model output, driven by the inputs actually applied (after saturation)
    d̂(k)  = y(k) − ym(k)                      (the feedback signal, eq. 5)
    u(k)  = Q(q⁻¹) [r(k) − d̂(k)]              (Q = G−⁻¹ f, :func:`aimc.design_imc_discrete`)

Driving the model with the applied input is IMC's natural anti-windup: while the actuator
saturates the loop is open and stable, and d̂ still measures only mismatch and disturbance.
The step is one compiled kernel over the batch; the model and Q coefficients may differ per
member (the adaptive controller changes them every sample).
"""

from __future__ import annotations

import math

import control
import numpy as np
from numba import prange
from scipy import signal

from .. import _checks
from .._jit import kernel
from ..design.discrete import DiscreteIMCDesign, design_imc_discrete
from ..models.arx import ARX
from ..models.process import DelayedTF, as_model
from ._base import BatchController


@kernel
def imc_kernel(a, b, nk, q_num, q_den, ym_hist, u_hist, v_hist, uq_hist, r, y, lo, hi, rate_dt,
               u_out, ym_out, dh_out):
    """One IMC sample for every member. Coefficient arrays have 1 row (shared) or N rows.

    ym_hist[:, i] = ym(k−1−i); u_hist[:, j] = applied u(k−1−j); v_hist / uq_hist hold the past
    inputs and outputs of Q.
    """
    N = r.shape[0]
    na = a.shape[1]
    nb = b.shape[1]
    Lq = q_num.shape[1]
    sa = 1 if a.shape[0] > 1 else 0  # row strides: shared (0) or per member (1)
    sq = 1 if q_num.shape[0] > 1 else 0
    for m in prange(N):
        ra = m * sa
        rq = m * sq
        ym = 0.0
        for i in range(na):
            ym -= a[ra, i] * ym_hist[m, i]
        for j in range(nb):
            ym += b[ra, j] * u_hist[m, nk - 1 + j]
        dh = y[m] - ym
        v = r[m] - dh
        acc = q_num[rq, 0] * v
        for i in range(1, Lq):
            acc += q_num[rq, i] * v_hist[m, i - 1] - q_den[rq, i] * uq_hist[m, i - 1]
        uq = acc / q_den[rq, 0]
        u = uq
        if rate_dt < np.inf:
            last = u_hist[m, 0]
            u = min(max(u, last - rate_dt), last + rate_dt)
        u = min(max(u, lo), hi)
        for i in range(na - 1, 0, -1):
            ym_hist[m, i] = ym_hist[m, i - 1]
        if na:
            ym_hist[m, 0] = ym
        for j in range(u_hist.shape[1] - 1, 0, -1):
            u_hist[m, j] = u_hist[m, j - 1]
        u_hist[m, 0] = u
        for i in range(Lq - 2, 0, -1):
            v_hist[m, i] = v_hist[m, i - 1]
            uq_hist[m, i] = uq_hist[m, i - 1]
        if Lq > 1:
            v_hist[m, 0] = v
            uq_hist[m, 0] = uq
        u_out[m] = u
        ym_out[m] = ym
        dh_out[m] = dh


def nominal_arx(nominal, dt: float, delay: float = 0.0) -> ARX:
    """The internal model at sample time ``dt``: an ARX as given, or a continuous model
    (``FOPTD``, ``SOPTD``, ``DelayedTF``, or a python-control ``TransferFunction`` with
    ``delay``) discretised by ZOH with the exact fractional delay."""
    if isinstance(nominal, ARX):
        if delay:
            raise ValueError(f"delay={delay!r} was given with an ARX model, whose delay is nk")
        if not math.isclose(nominal.dt, dt, rel_tol=1e-9):
            raise ValueError(f"the nominal ARX model's dt={nominal.dt} differs from dt={dt}")
        return nominal
    if isinstance(nominal, DelayedTF | control.TransferFunction):
        return as_model(nominal, delay, "nominal").discretize(dt)
    raise TypeError(
        "nominal must be an FOPTD/SOPTD/DelayedTF, a python-control TransferFunction (with "
        f"delay=) or an ARX model; got {type(nominal).__name__}"
    )


def _arx_gain(a: np.ndarray, b: np.ndarray, za: np.ndarray, zb: np.ndarray) -> np.ndarray:
    """|B| / |A| of ARX coefficients a (..., na), b (..., nb) at the powers za = z⁻¹ … z⁻ⁿᵃ
    and zb = 1 … z⁻⁽ⁿᵇ⁻¹⁾ of one z on the unit circle (the delay z⁻ⁿᵏ has gain 1)."""
    return np.abs(b @ zb) / np.abs(1.0 + a @ za)


class IMC(BatchController):
    """Discrete IMC with a fixed internal model.

    Parameters
    ----------
    nominal : FOPTD, SOPTD, DelayedTF, control.TransferFunction or ARX
        The internal model (a continuous model is discretised at ``dt``).
    lam : float
        Filter time constant λ (s).
    dt : float
        Sample time (s).
    n : int, default 1
        Filter order.
    batch : int, optional
        Number of members N (``None``: one controller on floats).
    delay : float, default 0.0
        Dead time (s) of a ``TransferFunction`` nominal (the process models carry their own).
    limits : (low, high), optional
        Output limits the controller applies itself (and drives its model with).
    rate_limit : float, optional
        Output rate limit (units/s).
    zero_radius, ringing_distance : float
        Which zeros of the model are inverted (:func:`aimc.design_imc_discrete`).

    Examples
    --------
    >>> import control
    >>> imc = IMC(control.tf([2.0], [10.0, 1.0]), lam=2.0, dt=0.1, delay=0.5)
    >>> imc.model.nk  # 0.5 s of dead time at 0.1 s, plus the sample of the ZOH
    6
    """

    def __init__(self, nominal, lam: float, dt: float, n: int = 1, *, batch: int | None = None,
                 delay: float = 0.0, limits=None, rate_limit: float | None = None,
                 zero_radius: float = 1.0, ringing_distance: float = 0.5):
        super().__init__(dt, batch)
        self.model = nominal_arx(nominal, self.dt, delay)
        self.n = _checks.integer("n", n, minimum=1)
        self.zero_radius, self.ringing_distance = zero_radius, ringing_distance
        self.design = design_imc_discrete(self.model, lam, n, zero_radius=zero_radius,
                                          ringing_distance=ringing_distance)
        self.lam = self.design.lam
        self.limits = _checks.limits("limits", limits)
        self.rate_dt = (math.inf if rate_limit is None
                        else _checks.positive("rate_limit", rate_limit) * self.dt)
        self._lq = self.model.nb + n  # Q's length: B may contribute up to nb − 1 zeros + f
        self._coefficients(self.model, self.design)
        if type(self) is IMC:
            self.reset()

    def _coefficients(self, model: ARX, design: DiscreteIMCDesign) -> None:
        L = max(self._lq, model.na + 1)
        self._a = model.a.reshape(1, -1).copy()
        self._b = model.b.reshape(1, -1).copy()
        self._q_num = np.zeros((1, L))
        self._q_den = np.zeros((1, L))
        self._q_num[0, : design.q_num.size] = design.q_num
        self._q_den[0, : design.q_den.size] = design.q_den

    def _allocate(self, N: int) -> None:
        m = self.model
        L = self._q_num.shape[1]
        self._ym_hist = np.zeros((N, m.na))
        self._u_hist = np.zeros((N, m.nk + m.nb - 1))
        self._v_hist = np.zeros((N, L - 1))
        self._uq_hist = np.zeros((N, L - 1))
        self._u = np.empty(N)
        self._ym = np.empty(N)
        self._dh = np.empty(N)
        self._kernel = imc_kernel.pick(N)
        self.log = {"ym": self._ym, "dhat": self._dh}

    def _imc_step(self, r, y):
        lo, hi = self.limits
        self._kernel(self._a, self._b, self.model.nk, self._q_num, self._q_den, self._ym_hist,
                     self._u_hist, self._v_hist, self._uq_hist, r, y, lo, hi, self.rate_dt,
                     self._u, self._ym, self._dh)

    def advance(self, r, y):
        """One sample, unchecked (see :class:`~aimc.controllers._base.BatchController`)."""
        self._imc_step(r, y)
        return self._u

    def applied(self, u) -> None:
        """Drive the internal model with the input actually applied."""
        self._u_hist[:, 0] = self._applied_array(u)

    def model_gain(self, w: float):
        """|Gm(e^{jω dt})|, the gain at ω (rad/s, > 0) of the internal model each member uses
        now: an (N,) array, a float for an unbatched controller (the fixed model's for IMC, the
        adopted estimate's for :class:`~aimc.AIMC`)."""
        za, zb = self._powers(_checks.positive("w", w))
        a, b = self.model_coefficients()
        g = _arx_gain(a, b, za, zb)
        return float(g[0]) if self.batch is None else g

    def model_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the internal model's A (a1 … a_na) and B (b0 … b_{nb−1}) coefficients in
        use now, (N, na) and (N, nb) (one row for an unbatched controller)."""
        a, b = self._a, self._b  # a fixed model has one row for the batch
        if a.shape[0] == self.size:
            return a.copy(), b.copy()
        return np.repeat(a, self.size, axis=0), np.repeat(b, self.size, axis=0)

    def model_gain_of(self, a: np.ndarray, b: np.ndarray, w: float) -> np.ndarray:
        """|B(z⁻¹)| / |A(z⁻¹)| at z = e^{jω dt} (ω = ``w`` rad/s, > 0) of ARX coefficients of
        this controller's structure, (..., na) and (..., nb) as :meth:`model_coefficients`
        gives them (stacked over samples, say): the gain of :meth:`model_gain`, shape (...)."""
        w = _checks.positive("w", w)
        za, zb = self._powers(w)
        a = _checks.finite_array("a", a)
        b = _checks.finite_array("b", b)
        if a.ndim < 1 or a.shape[-1] != za.size or b.ndim < 1 or b.shape[-1] != zb.size:
            raise ValueError(f"a and b must end in the model's na = {za.size} and nb = "
                             f"{zb.size} coefficients; got shapes {a.shape} and {b.shape}")
        if a.shape[:-1] != b.shape[:-1]:
            raise ValueError(f"a and b must be stacked alike; got shapes {a.shape} and "
                             f"{b.shape}")
        return _arx_gain(a, b, za, zb)

    def _model_gain_of(self, a: np.ndarray, b: np.ndarray, w: float) -> np.ndarray:
        """:meth:`model_gain_of` unchecked, for coefficients :meth:`model_coefficients` gave
        (a recorder's, stacked over the samples of a run)."""
        za, zb = self._powers(w)
        return _arx_gain(a, b, za, zb)

    def _powers(self, w: float) -> tuple[np.ndarray, np.ndarray]:
        """z⁻ⁱ at z = e^{jω dt} for the powers of A (1 … na) and of B (0 … nb − 1), kept for
        the last ω asked."""
        if getattr(self, "_powers_w", None) != w:
            zinv = np.exp(-1j * w * self.dt)
            na, nb = self._a.shape[1], self._b.shape[1]
            self._powers_at = (zinv ** np.arange(1, na + 1), zinv ** np.arange(nb))
            self._powers_w = w
        return self._powers_at

    def closed_loop_reference(self, r: np.ndarray) -> np.ndarray:
        """The designed response ``G+ f r`` to a reference sequence r (samples along axis 0)."""
        num, den = self.design.reference_model()
        return signal.lfilter(num, den, np.asarray(r, dtype=float), axis=0)
