"""Adaptive internal model control (the paper's Figure 3).

The internal model is an ARX model identified online; every sample

1. the estimator takes the new measurement: φ(k−1) = [−y(k−1) …, u(k−nk) …] from the measured
   outputs and the *applied* inputs, recursive least squares (eq. 33) gives θ̂(k); optionally
   both signals first pass through the same high-pass filter L(q⁻¹) = (1 − q⁻¹)/(1 − ρ q⁻¹),
   or that and a low-pass (a band-pass).
   Since A y = B u implies A (L y) = B (L u), filtering changes what the estimator weighs, not
   the model it converges to: it removes operating-point offsets (a constant input with a zero
   output would otherwise pull the estimate toward zero steady-state gain) and slow modes below
   the loop's bandwidth; the low-pass removes the measurement noise above it, which in the
   regressor's past outputs biases least squares (errors in variables);
2. a supervisor decides whether θ̂(k) may become the internal model (below); if not, the last
   good model stays and the reason is recorded;
3. Q is re-derived from the internal model by the discrete IMC design with α = exp(−dt/λ);
4. the IMC step runs: ym, d̂ = y − ym, u = Q (r − d̂);
5. λ follows the adaptive law of eq. 17 (or stays fixed);
6. optionally an MRAC term drives y toward the designed closed loop G+ f r (the paper's
   "compensation based on MRAC"): u ← u + θ1 r + θ3, adapted by the Lyapunov rule
   (:class:`~aimc.MRAC`); the internal model is driven by the total input, so the IMC does not
   undo the compensation.

The supervisor accepts θ̂ only when

* the data show the estimate to be better: its recent mean squared a-priori prediction error
  (exponentially weighted over the estimator's memory, 1/(1 − forgetting) samples) is at most
  (1 − ``margin``) times that of the model in use, evaluated on the same samples. In a quiet loop
  both errors are small and alike, and the model in use stays — status
  ``insufficient-excitation``;
* the estimated A is stable with every pole inside |z| < ``pole_limit`` — ``unstable``;
* B̂ is not identically zero — ``non-invertible`` (negligible leading coefficients are treated
  by the design as extra delay);
* the estimated gain, at steady state (with the nominal sign) and at the design bandwidth
  ω = 1/λ, lies within ``gain_range`` times the nominal model's (a zero near z = 1, or an
  estimate whose high-frequency gain has collapsed, fails here) — ``gain``.

Otherwise the status is ``updated``. Everything runs as compiled kernels over the batch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .. import _checks
from .._jit import kernel
from ..adaptation.filter_law import AdaptiveFilterLaw
from ..adaptation.rls import RecursiveLeastSquares
from ..design.discrete import _quadratic_roots, design_kernel
from ..models.arx import ARX
from .imc import IMC
from .mrac import MRAC

STATUS = ("updated", "insufficient-excitation", "unstable", "gain", "non-invertible")


@kernel
def supervise_kernel(theta, err, phi, y, J, beta, margin, na, pole_limit, gain0, gain_lo, gain_hi,
                     zc_re, zc_im, gainc, a, b, status, counts):
    """Accept θ̂ into the internal model (a, b) member by member, or keep the old one.

    J[:, 0] and J[:, 1] are exponentially weighted mean squared a-priori prediction errors of
    the estimate (``err``) and of the model in use (computed here on the same φ, y). The gain is
    checked at steady state (``gain0``) and at z⁻¹ = ``zc`` on the unit circle (the design
    bandwidth, nominal magnitude ``gainc``).
    """
    N, p = theta.shape
    for m in prange(N):
        e_mod = y[m]
        for i in range(na):
            e_mod -= a[m, i] * phi[m, i]
        for j in range(p - na):
            e_mod -= b[m, j] * phi[m, na + j]
        J[m, 0] = beta * J[m, 0] + (1.0 - beta) * err[m] * err[m]
        J[m, 1] = beta * J[m, 1] + (1.0 - beta) * e_mod * e_mod
        code = 0
        if J[m, 0] > (1.0 - margin) * J[m, 1]:
            code = 1
        else:
            # stability of A(z) = z^na + a1 z^(na−1) + …
            rho = 0.0
            if na == 1:
                rho = abs(theta[m, 0])
            elif na == 2:
                r1, i1, r2, i2 = _quadratic_roots(1.0, theta[m, 0], theta[m, 1])
                rho = max(math.hypot(r1, i1), math.hypot(r2, i2))
            elif na > 2:
                c = np.empty(na + 1, dtype=np.complex128)
                c[0] = 1.0
                for i in range(na):
                    c[i + 1] = theta[m, i]
                for z in np.roots(c):
                    rho = max(rho, abs(z))
            bsum = 0.0
            babs = 0.0
            for j in range(na, p):
                bsum += theta[m, j]
                babs += abs(theta[m, j])
            asum = 1.0
            for i in range(na):
                asum += theta[m, i]
            # |B/A| at the design bandwidth: z⁻¹ = zc, powers accumulated in complex form
            ar, ai, br, bi = 1.0, 0.0, 0.0, 0.0
            pr, pi_ = 1.0, 0.0
            for i in range(max(na, p - na)):
                pr, pi_ = pr * zc_re - pi_ * zc_im, pr * zc_im + pi_ * zc_re  # zc^(i+1)
                if i < na:
                    ar += theta[m, i] * pr
                    ai += theta[m, i] * pi_
                if i < p - na:  # b_j multiplies zc^j (the nk shift is common to both)
                    br += theta[m, na + i] * (pr * zc_re + pi_ * zc_im)
                    bi += theta[m, na + i] * (pi_ * zc_re - pr * zc_im)
            mag = math.sqrt((br * br + bi * bi) / (ar * ar + ai * ai))
            if rho >= pole_limit:
                code = 2
            elif babs == 0.0:
                code = 4
            elif not (gain_lo <= bsum / asum / gain0 <= gain_hi
                      and gain_lo <= mag / gainc <= gain_hi):
                code = 3
        status[m] = code
        if code == 0:
            for i in range(na):
                a[m, i] = theta[m, i]
            for j in range(p - na):
                b[m, j] = theta[m, na + j]
    for m in range(N):
        counts[status[m]] += 1


def _embed(model: ARX, na: int, nb: int, nk: int) -> np.ndarray:
    """θ of ``model`` in the structure (na, nb, nk), padding with zeros."""
    if na < model.na or nk > model.nk or nk + nb < model.nk + model.nb:
        raise ValueError(
            f"the estimator structure (na={na}, nb={nb}, nk={nk}) must contain the nominal "
            f"model's (na={model.na}, nb={model.nb}, nk={model.nk})"
        )
    a = np.zeros(na)
    a[: model.na] = model.a
    b = np.zeros(nb)
    b[model.nk - nk: model.nk - nk + model.nb] = model.b
    return np.concatenate([a, b])


class AIMC(IMC):
    """Adaptive IMC: online identification of the internal model, redesign every sample.

    Parameters
    ----------
    nominal : FOPTD, SOPTD, DelayedTF or ARX
        The starting internal model (discretised at ``dt``).
    lam : float
        Filter time constant λ (the initial λ0 with the adaptive law).
    dt : float
        Sample time (s).
    n : int, default 1
        Filter order.
    na, nb, nk : int, optional
        Structure of the identified model (default: the nominal's). A wider B window
        (smaller nk, larger nb) lets the estimate move the dead time.
    adaptive_lambda : bool or dict, default False
        Use the adaptive law of eq. 17 (a dict passes options to
        :class:`~aimc.AdaptiveFilterLaw`; the default ``lam_max`` is 5 λ0).
    mrac : bool or dict, default False
        Add the MRAC compensation; a dict passes ``gamma`` (default 1/(10 |K| (λ + delay))),
        ``terms`` (default ("uc", "1")) and ``bounds`` (default ±1/|K|) to :class:`~aimc.MRAC`.
    f0 : float, default 10.0
        Initial covariance F0 = f0·I of the estimator.
    forgetting : float, default 0.99
        Forgetting factor of the estimator (its memory is about dt/(1 − forgetting)).
    margin : float, default 0.0
        Relative prediction-error improvement the estimate needs before it replaces the model
        in use (in [0, 1)).
    gain_range : (float, float), default (0.2, 5.0)
        Accepted ratio of the estimated to the nominal steady-state gain.
    pole_limit : float, default 0.999
        Largest accepted pole magnitude of the estimate.
    limits, rate_limit
        Output limits and rate limit, as for :class:`IMC`.
    prefilter : float or (float, float), optional
        Corner frequency (rad/s) of the high-pass filter on the estimator's data, or the
        corners (high-pass, low-pass) of a band-pass: the high-pass followed by two first-order
        low-pass sections, which keep measurement noise out of the regressor when the loop is
        sampled fast against its dynamics (default: no filter).
    estimator_options : dict, optional
        Further options for :class:`~aimc.RecursiveLeastSquares` (``trace_min``, ``dead_zone``,
        ``bounds`` …).
    **design_options
        ``zero_radius``, ``ringing_distance`` for the discrete design.
    """

    def __init__(self, nominal, lam: float, dt: float, n: int = 1, *, na: int | None = None,
                 nb: int | None = None, nk: int | None = None, adaptive_lambda=False,
                 mrac=False, f0: float = 10.0, forgetting: float = 0.99,
                 margin: float = 0.0, gain_range=(0.2, 5.0), pole_limit: float = 0.999,
                 limits=None, rate_limit: float | None = None, prefilter: float | None = None,
                 estimator_options: dict | None = None, **design_options):
        super().__init__(nominal, lam, dt, n, limits=limits, rate_limit=rate_limit,
                         **design_options)
        nominal_model = self.model
        na = nominal_model.na if na is None else _checks.integer("na", na, minimum=0)
        nk = nominal_model.nk if nk is None else _checks.integer("nk", nk, minimum=1)
        nb = (nominal_model.nk + nominal_model.nb - nk if nb is None
              else _checks.integer("nb", nb, minimum=1))
        self._theta0 = _embed(nominal_model, na, nb, nk)
        self.model = ARX.from_theta(self._theta0, na, nb, nk, self.dt)
        self._lq = nb + self.n
        self._coefficients(self.model, self.design)
        self.f0 = _checks.positive("f0", f0)
        self._rls_options = dict(f0=self.f0, forgetting=forgetting, **(estimator_options or {}))
        self.margin = _checks.in_range("margin", margin, 0.0, 1.0, high_open=True)
        self.beta = float(forgetting)
        lo, hi = (float(g) for g in gain_range)
        if not 0.0 < lo <= 1.0 <= hi:
            raise ValueError(f"gain_range must satisfy 0 < low <= 1 <= high; got {gain_range}")
        self.gain_range = (lo, hi)
        self.pole_limit = _checks.in_range("pole_limit", pole_limit, 0.0, 1.0, low_open=True)
        self.gain0 = nominal_model.dcgain()
        self._zc = complex(np.exp(-1j * self.dt / self.lam))  # z⁻¹ at ω = 1/λ
        self._gainc = float(abs(nominal_model.frequency_response([1.0 / self.lam])[0]))
        self.prefilter, self._rho, self._beta = None, 0.0, None
        if prefilter is not None:
            corners = np.atleast_1d(np.asarray(prefilter, dtype=float))
            if corners.shape not in ((1,), (2,)) or not np.all(np.isfinite(corners)) \
                    or np.any(corners <= 0) or (len(corners) == 2 and corners[1] <= corners[0]):
                raise ValueError("prefilter must be a high-pass corner > 0 (rad/s) or a pair "
                                 f"(high-pass, low-pass) with 0 < high < low; got {prefilter!r}")
            self.prefilter = tuple(float(c) for c in corners)
            self._rho = math.exp(-self.prefilter[0] * self.dt)
            if len(corners) == 2:
                self._beta = math.exp(-self.prefilter[1] * self.dt)
        self.zero_radius = float(design_options.get("zero_radius", 1.0))
        self.ringing_distance = float(design_options.get("ringing_distance", 0.5))
        if adaptive_lambda:
            opts = {"lam_max": 5 * self.lam}
            opts.update(adaptive_lambda if isinstance(adaptive_lambda, dict) else {})
            self.law: AdaptiveFilterLaw | None = AdaptiveFilterLaw(self.lam, **opts)
        else:
            self.law = None
        if mrac:
            # Adaptation ten times slower than the closed loop (λ plus the dead time), scaled
            # by the nominal gain; bounds of ±1/|K| on the gain and ±1/|K| on the offset
            # (unit-sized signals).
            k0 = abs(self.gain0)
            tau = 10.0 * (self.lam + self.model.nk * self.dt)
            opts = {"gamma": 1.0 / (k0 * tau), "terms": ("uc", "1"),
                    "bounds": (-np.ones(3) / k0, np.ones(3) / k0)}
            opts.update(mrac if isinstance(mrac, dict) else {})
            d = self.design
            ref_num = np.convolve(d.g_plus_num, [(1.0 - d.alpha) ** d.filter_order])
            self.mrac: MRAC | None = MRAC((ref_num, d.filter_den()), self.dt,
                                          sign=math.copysign(1.0, self.gain0), **opts)
        else:
            self.mrac = None

    def _allocate(self, N: int) -> None:
        m = self.model
        self._a = np.tile(m.a, (N, 1)) if m.na else np.zeros((N, 0))
        self._b = np.tile(m.b, (N, 1))
        L = self._q_num.shape[1]
        self._q_num = np.tile(self._q_num[0], (N, 1))
        self._q_den = np.tile(self._q_den[0], (N, 1))
        super()._allocate(N)
        self.rls = RecursiveLeastSquares(m.na + m.nb, theta0=self._theta0, batch=N,
                                         **self._rls_options)
        self._J = np.zeros((N, 2))
        self._y_hist = np.zeros((N, m.na))
        self._phi = np.zeros((N, m.na + m.nb))
        # the estimator's (filtered) data: past outputs, inputs and the last raw samples
        self._uf_hist = np.zeros((N, m.nk + m.nb - 1))
        self._hp = np.zeros((N, 2))  # high-pass outputs of u, y
        self._lp = np.zeros((N, 2, 2))  # low-pass sections of u, y
        self._last = np.zeros((N, 2))  # last raw u, y
        self._status = np.zeros(N, dtype=np.int64)
        self._counts = np.zeros(len(STATUS), dtype=np.int64)
        self._alpha = np.full(N, self.design.alpha)
        self._lam = np.full(N, self.lam)
        nz = max(m.nb - 1, 1)
        self._g_plus = np.zeros((N, m.nk + m.nb))
        self._zr, self._zi = np.zeros((N, nz)), np.zeros((N, nz))
        self._inv = np.zeros((N, nz), dtype=np.bool_)
        self._work = np.empty((N, 2, max(L, m.nb + 1)))  # the design kernel's scratch space
        self._supervise = supervise_kernel.pick(N)
        self._design = design_kernel.pick(N)
        if self.law is not None:
            self.law.reset()
        if self.mrac is not None:
            self.mrac.reset()
            self.mrac.ensure(N)
        self.log = {"ym": self._ym, "dhat": self._dh, "lam": self._lam,
                    "theta": self.rls._theta, "status": self._status}

    def _filter_data(self, u, y):
        """The same filter L on u and y: a first-order high-pass (1 − q⁻¹)/(1 − ρ q⁻¹), then,
        with a low-pass corner, two first-order low-pass sections (1 − β)/(1 − β q⁻¹)."""
        hp = self._hp
        hp[:, 0] = self._rho * hp[:, 0] + (u - self._last[:, 0])
        hp[:, 1] = self._rho * hp[:, 1] + (y - self._last[:, 1])
        self._last[:, 0], self._last[:, 1] = u, y
        if self._beta is None:
            return hp[:, 0].copy(), hp[:, 1].copy()
        lp, b = self._lp, self._beta
        lp[:, :, 0] = b * lp[:, :, 0] + (1.0 - b) * hp
        lp[:, :, 1] = b * lp[:, :, 1] + (1.0 - b) * lp[:, :, 0]
        return lp[:, 0, 1].copy(), lp[:, 1, 1].copy()

    def _advance(self, r, y):
        m = self.model
        na, nk, nb = m.na, m.nk, m.nb
        # 1. estimator: φ(k−1) from measured outputs and applied inputs, then y(k)
        if self.prefilter is None:
            u_data, y_data = self._u_hist, y
        else:
            uf, yf = self._filter_data(self._u_hist[:, 0], y)  # u(k−1), y(k)
            if self._uf_hist.shape[1]:
                self._uf_hist[:, 1:] = self._uf_hist[:, :-1]
                self._uf_hist[:, 0] = uf
            u_data, y_data = self._uf_hist, yf
        self._phi[:, :na] = -self._y_hist
        self._phi[:, na:] = u_data[:, nk - 1: nk - 1 + nb]
        self.rls.advance(self._phi, y_data)
        if na:
            self._y_hist[:, 1:] = self._y_hist[:, :-1]
            self._y_hist[:, 0] = y_data
        # 2. supervisor, 3. redesign
        self._supervise(self.rls._theta, self.rls._err, self._phi, y_data, self._J, self.beta,
                        self.margin, na, self.pole_limit, self.gain0, self.gain_range[0],
                        self.gain_range[1], self._zc.real, self._zc.imag, self._gainc, self._a,
                        self._b, self._status, self._counts)
        self._design(self._a, self._b, nk, self._alpha, self.n, self.zero_radius,
                     self.ringing_distance, self._q_num, self._q_den, self._g_plus, self._zr,
                     self._zi, self._inv, self._work)
        # 4. IMC
        self._imc_step(r, y)
        # 5. adaptive λ (used by the next design)
        if self.law is not None:
            self._lam[:] = self.law.advance(r, y, self._ym, self.dt)
            np.exp(-self.dt / self._lam, out=self._alpha)
        # 6. MRAC compensation
        if self.mrac is not None:
            np.clip(self._u + self.mrac._advance(r, y), self.lo, self.hi, out=self._u)
            self._u_hist[:, 0] = self._u
        return self._u

    def summary(self) -> dict:
        """How often the supervisor accepted the estimate, and why it did not."""
        if self._N is None:
            return {}
        total = int(self._counts.sum())
        return {"supervisor": {name: int(c) for name, c in zip(STATUS, self._counts,
                                                                 strict=True)},
                "adapted_fraction": float(self._counts[0] / total) if total else 0.0}

    def current_model(self, member: int = 0) -> ARX:
        """The internal model now in use (for batch member ``member``)."""
        if self._N is None:
            return self.model
        return ARX(self._a[member], self._b[member], self.model.nk, self.dt)
