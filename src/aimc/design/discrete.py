"""Discrete-time IMC design for an ARX model (the sampled counterpart of paper eqs. 6–10).

For ``y = q^(-nk) B(q⁻¹)/A(q⁻¹) u`` with ``B(q⁻¹) = b1 ∏ (1 − z_i q⁻¹)``:

* a zero ``z_i`` is *invertible* when it lies strictly inside the circle ``|z| < zero_radius``
  (default 1, the unit circle) **and** at least ``ringing_distance`` (default 0.5) from ``z = −1``.
  Zeros near −1 are stable but their inverse is a controller pole near −1, whose mode alternates
  sign every sample ("ringing"): the input chatters between samples while the output looks
  smooth. Keeping them in ``G+`` trades a little speed for a calm input (Morari & Zafiriou,
  *Robust Process Control*, ch. 6).
* ``G+ = q^(-nk) ∏_kept (1 − z_i q⁻¹)/(1 − z_i)``: the delay and the non-invertible zeros,
  with unit steady-state gain.
* ``G− = G/G+`` and the step-optimal controller is ``Q̃ = G−⁻¹``, which is always causal.
* The filter is ``f = ((1 − α)/(1 − α q⁻¹))^n`` with ``α = exp(−Ts/λ)``: the sampled
  ``1/(λs + 1)^n`` with unit steady-state gain.

The nominal closed loop is ``T = G+ f`` and ``S = 1 − T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numba import njit, prange

from .. import _checks
from .._jit import kernel
from ..models.arx import ARX

#: The highest filter order n (1/(λs + 1)ⁿ): far above any useful one (1–3), below where
#: the filter's binomial coefficients and the kernel's work grow without bound.
MAX_ORDER = 100


@dataclass(frozen=True, eq=False)
class DiscreteIMCDesign:
    """A discrete IMC controller. Polynomials are coefficient arrays in q⁻¹ (q⁰ first).

    Attributes
    ----------
    model : ARX
        The internal model.
    lam : float
        Filter time constant λ (s).
    filter_order : int
        Filter order n.
    alpha : float
        Filter pole ``exp(−Ts/λ)``.
    q_num, q_den : numpy.ndarray
        ``Q = q_num/q_den``.
    g_plus_num : numpy.ndarray
        ``G+`` (its denominator is 1): the delay and the non-invertible zeros.
    inverted_zeros, kept_zeros : numpy.ndarray
        Zeros of B placed in ``G−`` (inverted) and in ``G+`` (kept).
    """

    model: ARX
    lam: float
    filter_order: int
    alpha: float
    q_num: np.ndarray
    q_den: np.ndarray
    g_plus_num: np.ndarray
    inverted_zeros: np.ndarray
    kept_zeros: np.ndarray

    @property
    def q(self) -> control.TransferFunction:
        """``Q`` as a discrete python-control transfer function."""
        return _tf_q(self.q_num, self.q_den, self.model.dt)

    @property
    def g_plus(self) -> control.TransferFunction:
        """``G+`` as a discrete python-control transfer function."""
        return _tf_q(self.g_plus_num, np.ones(1), self.model.dt)

    def filter_den(self) -> np.ndarray:
        """Denominator of f in q⁻¹: ``(1 − α q⁻¹)^n`` (numerator ``(1 − α)^n``)."""
        return _filter_den(self.alpha, self.filter_order)

    def reference_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The designed closed loop ``T = G+ f`` as (numerator, denominator) in q⁻¹: the
        response the IMC gives on a perfect model (paper eq. 7), used as the reference model
        of the MRAC compensation and for the designed response to a reference."""
        return (np.convolve(self.g_plus_num, [(1.0 - self.alpha) ** self.filter_order]),
                self.filter_den())

    def _zinv(self, omega):
        return np.exp(-1j * _checks.finite_array("omega", omega) * self.model.dt)

    def complementary_sensitivity(self, omega) -> np.ndarray:
        """Nominal ``T = G+ f`` at z = exp(jω Ts)."""
        zi = self._zinv(omega)
        num, den = self.reference_model()
        return _polyval_q(num, zi) / _polyval_q(den, zi)

    def sensitivity(self, omega) -> np.ndarray:
        """Nominal ``S = 1 − G+ f``."""
        return 1.0 - self.complementary_sensitivity(omega)

    def feedback_controller(self) -> control.TransferFunction:
        """The equivalent feedback controller ``C = Q / (1 − Q G)`` (paper eq. 1), exact in
        discrete time: ``C = G−⁻¹ f / (1 − G+ f)``. Its constant-term cancellation at z = 1
        (the integrator) is exact by construction."""
        fnum = (1.0 - self.alpha) ** self.filter_order
        fden = self.filter_den()
        # 1 − G+ f = (fden − fnum·G+)/fden, so C = Q·fden / (fden − fnum·G+).
        one_minus = _padd(fden, -fnum * self.g_plus_num)
        num = np.convolve(self.q_num, fden)
        den = np.convolve(self.q_den, one_minus)
        return _tf_q(num, den, self.model.dt)


def _padd(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Sum of two polynomials in q⁻¹ of different lengths."""
    out = np.zeros(max(p.size, r.size))
    out[: p.size] += p
    out[: r.size] += r
    return out


def _polyval_q(c: np.ndarray, zinv: np.ndarray) -> np.ndarray:
    return np.polyval(c[::-1], zinv)


def _filter_den(alpha: float, n: int) -> np.ndarray:
    den = np.ones(1)
    for _ in range(n):
        den = np.convolve(den, [1.0, -alpha])
    return den


def _tf_q(num_q: np.ndarray, den_q: np.ndarray, dt: float) -> control.TransferFunction:
    """Transfer function in z from polynomials in q⁻¹."""
    size = max(num_q.size, den_q.size)
    num = np.concatenate([num_q, np.zeros(size - num_q.size)])
    den = np.concatenate([den_q, np.zeros(size - den_q.size)])
    return control.tf(np.trim_zeros(num, "f"), den, dt)


#: Imaginary parts below this (relative to the magnitude) make a zero real.
REAL_TOLERANCE = 1e-12


@njit(cache=True)
def _quadratic_roots(c0, c1, c2):
    """Roots of c0 x² + c1 x + c2 as (re1, im1, re2, im2), computed without cancellation."""
    disc = c1 * c1 - 4.0 * c0 * c2
    if disc >= 0.0:
        q = -0.5 * (c1 + math.copysign(math.sqrt(disc), c1))
        r1 = q / c0
        r2 = c2 / q if q != 0.0 else 0.0
        return r1, 0.0, r2, 0.0
    re = -c1 / (2.0 * c0)
    im = math.sqrt(-disc) / (2.0 * abs(c0))
    return re, im, re, -im


@njit(cache=True)
def _zeros_of_row(b, m, lead, zr, zi):
    """Zeros of b[m, lead] z^d + … + b[m, nb−1] into zr[m, :d], zi[m, :d] (d = nb − 1 − lead),
    in closed form for d <= 2 and by the companion matrix (np.roots) beyond."""
    nb = b.shape[1]
    d = nb - 1 - lead
    if d == 1:
        zr[m, 0] = -b[m, lead + 1] / b[m, lead]
        zi[m, 0] = 0.0
    elif d == 2:
        zr[m, 0], zi[m, 0], zr[m, 1], zi[m, 1] = _quadratic_roots(
            b[m, lead], b[m, lead + 1], b[m, lead + 2])
    elif d > 2:
        c = np.empty(d + 1, dtype=np.complex128)
        for i in range(d + 1):
            c[i] = b[m, lead + i]
        roots = np.roots(c)
        for i in range(d):
            zr[m, i] = roots[i].real
            zi[m, i] = roots[i].imag


#: Leading b-coefficients below this fraction of Σ|b| count as zero: extra delay, not a zero.
LEAD_TOLERANCE = 1e-9


@kernel
def design_kernel(a, b, nk, alpha, n, zero_radius, ringing_distance, q_num, q_den, g_plus,
                  zr, zi, inverted, work):
    """Discrete IMC design for every row (member) of ``a`` (N, na) and ``b`` (N, nb).

    Writes Q = q_num/q_den (rows padded with zeros), G+ (with the delay), the zeros of B and
    which of them were inverted (unused entries of ``zr``/``zi`` are NaN). ``alpha`` (N,) is
    exp(−dt/λ) per member. Negligible leading b-coefficients are extra delay and go into G+.
    ``work`` is scratch space of shape (N, 2, max(Lq, nb + 1)).
    """
    N, na = a.shape
    nb = b.shape[1]
    Lq = q_num.shape[1]
    for m in prange(N):  # work[m, 0]: inverted part of B, work[m, 1]: kept part
        total = 0.0
        for j in range(nb):
            total += abs(b[m, j])
        lead = 0
        while lead < nb - 1 and abs(b[m, lead]) <= LEAD_TOLERANCE * total:
            lead += 1
        nz = nb - 1 - lead
        for i in range(zr.shape[1]):
            zr[m, i] = np.nan
            zi[m, i] = np.nan
            inverted[m, i] = False
        _zeros_of_row(b, m, lead, zr, zi)
        # Classify: real zeros and conjugate pairs (the pair's head has im > 0).
        gain = b[m, lead]
        work[m, 0, 0] = 1.0
        work[m, 1, 0] = 1.0
        lp = 1  # length of the inverted part
        lk = 1  # length of the kept part
        for i in range(nz):
            re, im = zr[m, i], zi[m, i]
            mag = math.hypot(re, im)
            ok = mag < zero_radius and math.hypot(re + 1.0, im) >= ringing_distance
            inverted[m, i] = ok
            is_real = abs(im) <= REAL_TOLERANCE * max(1.0, mag)
            if not is_real and im < 0.0:
                continue  # handled with its conjugate
            if is_real:
                c1, c2, width = -re, 0.0, 1
                factor = 1.0 - re
            else:
                c1, c2, width = -2.0 * re, mag * mag, 2
                factor = (1.0 - re) ** 2 + im * im
            row = 0 if ok else 1
            if not ok:
                gain *= factor
            length = lp if ok else lk
            for j in range(length + width - 1, -1, -1):  # row *= (1 + c1 q⁻¹ + c2 q⁻²)
                acc = work[m, row, j] if j < length else 0.0
                if j >= 1 and j - 1 < length:
                    acc += c1 * work[m, row, j - 1]
                if width == 2 and j >= 2 and j - 2 < length:
                    acc += c2 * work[m, row, j - 2]
                work[m, row, j] = acc
            if ok:
                lp = length + width
            else:
                lk = length + width
        # q_den = gain · (inverted part) · (1 − α q⁻¹)^n
        for j in range(Lq):
            q_den[m, j] = gain * work[m, 0, j] if j < lp else 0.0
        length = lp
        for _ in range(n):
            for j in range(length, 0, -1):
                q_den[m, j] -= alpha[m] * q_den[m, j - 1]
            length += 1
        scale = (1.0 - alpha[m]) ** n
        q_num[m, 0] = scale
        for j in range(1, Lq):
            q_num[m, j] = scale * a[m, j - 1] if j - 1 < na else 0.0
        kg = gain / b[m, lead]
        for j in range(g_plus.shape[1]):
            g_plus[m, j] = 0.0
        for j in range(lk):
            g_plus[m, nk + lead + j] = work[m, 1, j] / kg


def split_zeros(zeros: np.ndarray, zero_radius: float, ringing_distance: float):
    """Split zeros into (invertible, kept) by the rule in the module docstring."""
    ok = (np.abs(zeros) < zero_radius) & (np.abs(zeros + 1.0) >= ringing_distance)
    return zeros[ok], zeros[~ok]


def design_imc_discrete(
    model: ARX,
    lam: float,
    n: int = 1,
    *,
    zero_radius: float = 1.0,
    ringing_distance: float = 0.5,
) -> DiscreteIMCDesign:
    """Design a discrete IMC controller for a stable ARX model.

    Parameters
    ----------
    model : ARX
        The internal model; its poles must lie strictly inside the unit circle.
    lam : float
        Filter time constant λ (s, > 0); ``α = exp(−dt/λ)``.
    n : int, default 1
        Filter order (>= 1). ``Q̃`` is always causal in discrete time, so n = 1 suffices;
        a larger n gives more roll-off.
    zero_radius : float, default 1.0
        Zeros with ``|z| >= zero_radius`` are not inverted (range (0, 1]).
    ringing_distance : float, default 0.5
        Zeros closer than this to −1 are not inverted (range [0, 2]).

    Raises
    ------
    ValueError
        For an unstable model, a zero at z = 1 (zero steady-state gain) or bad arguments.
    """
    if not isinstance(model, ARX):
        raise TypeError(f"model must be an ARX model; got {type(model).__name__}")
    lam = _checks.filter_lambda(lam, model.nk * model.dt if model.nk > 1 else 0.0)
    n = _checks.integer("n", n, minimum=1)
    if n > MAX_ORDER:
        raise ValueError(f"n must be a filter order from 1 to {MAX_ORDER}; got {n}")
    zero_radius = _checks.in_range("zero_radius", zero_radius, 0.0, 1.0, low_open=True)
    ringing_distance = _checks.in_range("ringing_distance", ringing_distance, 0.0, 2.0)
    poles = model.poles()
    if np.any(np.abs(poles) >= 1.0):
        bad = poles[np.abs(poles) >= 1.0]
        listed = ", ".join(f"{p.real:.6g}" if p.imag == 0 else f"{p:.6g}" for p in bad)
        raise ValueError(
            f"model must be stable (poles strictly inside the unit circle); it has the pole(s) "
            f"{listed} with |z| = {', '.join(f'{abs(p):.17g}' for p in bad)} >= 1"
            + (" — a pole at z = 1 to double precision: a time constant so long against dt "
               "that the sampled model integrates" if np.any(np.isclose(bad, 1.0, rtol=0,
                                                                         atol=1e-12)) else "")
        )
    zeros = model.zeros()
    if np.any(np.isclose(zeros, 1.0, rtol=0.0, atol=1e-12)):
        raise ValueError("model has a zero at z = 1 (zero steady-state gain): IMC cannot invert it")
    alpha = float(np.exp(-model.dt / lam))
    nb, nz = model.nb, model.nb - 1
    L = max(nb + n, model.na + 1)
    q_num, q_den = np.zeros((1, L)), np.zeros((1, L))
    g_plus = np.zeros((1, model.nk + nb))
    zr, zi = np.zeros((1, max(nz, 1))), np.zeros((1, max(nz, 1)))
    inverted = np.zeros((1, max(nz, 1)), dtype=np.bool_)
    design_kernel(model.a.reshape(1, -1), model.b.reshape(1, -1), model.nk, np.array([alpha]), n,
                  zero_radius, ringing_distance, q_num, q_den, g_plus, zr, zi, inverted,
                  np.empty((1, 2, max(L, nb + 1))))
    if not (np.all(np.isfinite(q_num)) and np.all(np.isfinite(q_den))) or q_num[0, 0] == 0.0:
        raise ValueError(
            f"the filter ((1 − α)/(1 − α q⁻¹))^n with lam={lam:g} (α = {alpha:.6g}) and n={n} "
            "has coefficients beyond the float range; use a smaller filter order n")
    keep = np.isfinite(zr[0])
    z = (zr[0] + 1j * zi[0])[keep]
    inv = inverted[0][keep]
    return DiscreteIMCDesign(
        model=model, lam=lam, filter_order=n, alpha=alpha,
        q_num=np.trim_zeros(q_num[0], "b"), q_den=np.trim_zeros(q_den[0], "b"),
        g_plus_num=np.trim_zeros(g_plus[0], "b"), inverted_zeros=z[inv], kept_zeros=z[~inv],
    )
