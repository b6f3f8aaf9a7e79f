"""Internal model control design for a stable process model (paper §2–2.1, eqs. 1–12).

Steps, as in the paper:

1. Factorise ``Gm = Gm− · Gm+`` (eq. 6). ``Gm+`` holds the dead time and the right-half-plane
   zeros as an all-pass with ``Gm+(0) = 1``; ``Gm−`` is minimum phase.
2. The H2-optimal controller for step inputs is ``Q̃ = Gm−⁻¹`` (eqs. 7–9 with r = 1/s).
3. Add the low-pass filter ``f = 1/(λs + 1)^n`` (eq. 10) with the smallest ``n`` that makes
   ``Q = Q̃ f`` proper, or a larger ``n`` on request.

The equivalent feedback controller is ``C = Q/(1 − Q Gm)`` (eq. 1, eq. 14); with a perfect model
the closed loop is ``T = Gm+ f`` and ``S = 1 − T`` (eqs. 2–4). All frequency responses keep the
delay exact; rational (Padé-based) transfer functions are returned only on request.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from scipy import special

from .. import _checks
from ..models.process import DelayedTF, as_model, check_tf
from .frequency import frequency_grid

#: Roots whose real part is within this fraction of their magnitude (or of 1 for roots near the
#: origin) of the imaginary axis are treated as lying on it.
AXIS_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Factorization:
    """``Gm = Gm− · Gm+`` (paper eq. 6).

    Attributes
    ----------
    g_minus : control.TransferFunction
        Minimum-phase part (stable poles, zeros in the open left half-plane).
    g_plus : control.TransferFunction
        Rational all-pass holding the right-half-plane zeros: ``g_plus(0) = 1`` and
        ``|g_plus(jω)| = 1``.
    delay : float
        Dead time θ (s); the full ``Gm+`` is ``g_plus · exp(-θ s)``.
    """

    g_minus: control.TransferFunction
    g_plus: control.TransferFunction
    delay: float

    def g_plus_response(self, omega) -> np.ndarray:
        """Exact ``Gm+(jω) = g_plus(jω) exp(-jωθ)``."""
        omega = np.asarray(omega, dtype=float)
        return _evaluate(self.g_plus, omega) * np.exp(-1j * omega * self.delay)


def _evaluate(G: control.TransferFunction, omega: np.ndarray) -> np.ndarray:
    num = np.asarray(G.num_array[0, 0], dtype=float)
    den = np.asarray(G.den_array[0, 0], dtype=float)
    s = 1j * np.asarray(omega, dtype=float)
    return np.polyval(num, s) / np.polyval(den, s)


def _roots(roots) -> str:
    """Roots for a message, with three significant digits (not rounded to a fixed decimal)."""
    return "[" + ", ".join(f"{complex(r).real:.3g}" if complex(r).imag == 0.0
                           else f"{complex(r):.3g}" for r in roots) + "]"


def _on_axis(r: complex) -> bool:
    return abs(r.real) <= AXIS_TOLERANCE * max(1.0, abs(r))


def factorize(G, delay: float = 0.0) -> Factorization:
    """Split a stable model into its minimum-phase part and an all-pass ``Gm+`` (paper eq. 6).

    Every right-half-plane zero ``z`` moves into ``Gm+`` as the factor ``(z − s)/(z̄ + s)``
    (a mirrored pole, unit magnitude on the imaginary axis, unity at s = 0); ``Gm−`` receives the
    mirrored zero ``−z̄`` in its place, so ``Gm− Gm+ = Gm`` exactly.

    Parameters
    ----------
    G : control.TransferFunction or DelayedTF
        The process model (rational part, or a model carrying its delay).
    delay : float, default 0.0
        Dead time (s) when ``G`` is a bare transfer function.

    Raises
    ------
    ValueError
        If the model has a pole in the closed right half-plane (IMC needs a stable model), or a
        zero on the imaginary axis (no stable, causal inverse of any all-pass split exists).
    """
    model = as_model(G, delay)
    poles = model.poles()
    bad = [p for p in poles if p.real >= 0.0 or _on_axis(p)]
    if bad:
        unstable = [p for p in bad if p.real > 0.0 and not _on_axis(p)]
        what = ("in the right half-plane" if len(unstable) == len(bad) else
                f"on the imaginary axis (within {AXIS_TOLERANCE:g}·max(1, |p|) of it: an "
                "integrator, or a time constant so long that it acts as one)")
        raise ValueError(
            "G must be stable (all poles in the open left half-plane) for IMC design; it has "
            f"the pole(s) {_roots(bad)} {what}. Stabilise an unstable or integrating process "
            "with an inner feedback loop first"
        )
    zeros = model.zeros()
    axis = [z for z in zeros if _on_axis(z)]
    if axis:
        raise ValueError(
            f"G has zeros on the imaginary axis {_roots(axis)}: Gm- would not be "
            "invertible (a zero at s = 0 means zero steady-state gain)"
        )
    rhp = np.array([z for z in zeros if z.real > 0.0])
    lhp = np.array([z for z in zeros if z.real < 0.0])
    lead = model.num[0] / model.den[0]
    if rhp.size == 0:
        g_plus = control.tf([1.0], [1.0])
        g_minus = model.tf
    else:
        p_rhp = np.real(np.poly(rhp))  # ∏ (s − z)
        p_mirror = np.real(np.poly(-np.conj(rhp)))  # ∏ (s + z̄)
        c = p_mirror[-1] / p_rhp[-1]  # makes g_plus(0) = 1
        g_plus = control.tf(c * p_rhp, p_mirror)
        num_minus = (lead / c) * np.real(np.poly(np.concatenate([lhp, -np.conj(rhp)])))
        g_minus = control.tf(num_minus, model.den / model.den[0])
    return Factorization(g_minus=g_minus, g_plus=g_plus, delay=model.delay)


def filter_tf(lam: float, n: int) -> control.TransferFunction:
    """The IMC filter ``f = 1/(λs + 1)^n`` (paper eq. 10)."""
    lam = _checks.positive("lam", lam)
    n = _checks.integer("n", n, minimum=0)
    return control.tf([1.0], _lam_poly(lam, n))


def _lam_poly(lam: float, n: int) -> np.ndarray:
    """Coefficients of (λs + 1)^n, highest power first."""
    k = np.arange(n, -1, -1)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        c = special.comb(n, k) * np.float64(lam) ** k
    if not np.all(np.isfinite(c)) or c[0] == 0.0:
        raise ValueError(f"the filter (λs + 1)^n with lam={lam:g} and n={n} has coefficients "
                         "beyond the float range; use a smaller filter order n or rescale time")
    return c


@dataclass(frozen=True, eq=False)
class IMCDesign:
    """An IMC controller for a stable model (paper eqs. 1–12).

    Attributes
    ----------
    model : DelayedTF
        The process model Gm (rational part plus exact delay).
    lam : float
        Filter time constant λ (s).
    filter_order : int
        Filter order n.
    factorization : Factorization
        ``Gm− · Gm+``.
    q : control.TransferFunction
        The IMC controller ``Q = Gm−⁻¹ f`` (proper, stable).
    """

    model: DelayedTF
    lam: float
    filter_order: int
    factorization: Factorization
    q: control.TransferFunction

    @property
    def q_tilde(self) -> control.TransferFunction:
        """The H2-optimal controller for steps before filtering, ``Q̃ = Gm−⁻¹`` (eq. 8); may be
        improper."""
        g = self.factorization.g_minus
        return control.tf(g.den_array[0, 0], g.num_array[0, 0])

    @property
    def filter(self) -> control.TransferFunction:
        """The filter ``f = 1/(λs + 1)^n``."""
        return filter_tf(self.lam, self.filter_order)

    def _f(self, omega):
        return (1.0 + 1j * omega * self.lam) ** (-self.filter_order)

    def complementary_sensitivity(self, omega) -> np.ndarray:
        """Nominal closed loop ``T(jω) = Gm+(jω) f(jω)`` with the delay exact (eqs. 2, 4)."""
        omega = _checks.finite_array("omega", omega)
        return self.factorization.g_plus_response(omega) * self._f(omega)

    def sensitivity(self, omega) -> np.ndarray:
        """Nominal sensitivity ``S(jω) = 1 − Gm+(jω) f(jω)`` (eqs. 3, 4)."""
        return 1.0 - self.complementary_sensitivity(omega)

    def q_response(self, omega) -> np.ndarray:
        """``Q(jω)``."""
        omega = _checks.finite_array("omega", omega)
        return _evaluate(self.q, omega)

    def controller_response(self, omega) -> np.ndarray:
        """The equivalent feedback controller ``C(jω) = Q/(1 − Q Gm)`` (eq. 1), delay exact.

        ``C`` has integral action, so it is infinite at ω = 0.
        """
        omega = _checks.finite_array("omega", omega)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.q_response(omega) / self.sensitivity(omega)

    def closed_loop(self, omega, plant=None, plant_delay: float = 0.0):
        """Closed-loop maps of eq. 4 for a (possibly mismatched) plant Gp, delays exact.

        Returns
        -------
        (T, S) : tuple of complex arrays
            ``T = Q Gp / (1 + Q (Gp − Gm))`` from r to y and ``S = (1 − Q Gm)/(1 + Q (Gp − Gm))``
            from the output disturbance d to y. With ``plant=None`` the plant is the model and
            ``T = Gm+ f``.
        """
        omega = _checks.finite_array("omega", omega)
        gm = self.model.frequency_response(omega)
        gp = (gm if plant is None
              else as_model(plant, plant_delay, "plant").frequency_response(omega))
        q = self.q_response(omega)
        den = 1.0 + q * (gp - gm)
        return q * gp / den, (1.0 - q * gm) / den

    def _g_plus_pade(self, pade_order: int) -> control.TransferFunction:
        order = _checks.integer("pade_order", pade_order, minimum=1)
        g_plus = self.factorization.g_plus
        if self.model.delay == 0.0:
            return g_plus
        return g_plus * control.tf(*control.pade(self.model.delay, order))

    def feedback_controller(self, pade_order: int = 1) -> control.TransferFunction:
        """``C = Gm−⁻¹ / (f⁻¹ − Gm+)`` (eq. 14) as a rational transfer function, the delay in
        ``Gm+`` replaced by a Padé approximation of ``pade_order``.

        The constant coefficient of ``f⁻¹ − Gm+`` is zero because ``Gm+(0) = f(0) = 1``; it is
        set to exactly zero so ``C`` has an exact integrator rather than a round-off pole.
        """
        gp = self._g_plus_pade(pade_order)
        np_, dp = (np.asarray(x[0, 0], dtype=float) for x in (gp.num_array, gp.den_array))
        finv = _lam_poly(self.lam, self.filter_order)
        denom = np.polysub(np.polymul(finv, dp), np_)
        denom[-1] = 0.0
        gm = self.factorization.g_minus
        num = np.polymul(np.asarray(gm.den_array[0, 0], dtype=float), dp)
        den = np.polymul(np.asarray(gm.num_array[0, 0], dtype=float), denom)
        return control.tf(num, np.trim_zeros(den, "f"))

    def complementary_sensitivity_tf(self, pade_order: int = 1) -> control.TransferFunction:
        """``T = Gm+ f`` with the delay Padé-approximated."""
        return self._g_plus_pade(pade_order) * self.filter

    def sensitivity_tf(self, pade_order: int = 1) -> control.TransferFunction:
        """``S = 1 − Gm+ f`` with the delay Padé-approximated."""
        return 1 - self.complementary_sensitivity_tf(pade_order)


def design_imc(G, lam: float, delay: float = 0.0, n: int | None = None) -> IMCDesign:
    """Design an IMC controller ``Q = Gm−⁻¹ · 1/(λs + 1)^n`` (paper eqs. 6–10).

    Parameters
    ----------
    G : control.TransferFunction or DelayedTF
        Stable process model: the delay-free rational part (with ``delay``), or a model such as
        :class:`~aimc.FOPTD` that carries its own delay.
    lam : float
        Filter time constant λ in seconds (> 0): the closed-loop time constant.
    delay : float, default 0.0
        Dead time (s) of a bare transfer function ``G``.
    n : int, optional
        Filter order. Default: the relative degree of ``Gm−`` (the smallest that makes ``Q``
        proper). A smaller ``n`` is refused because ``Q`` would be improper.

    Returns
    -------
    IMCDesign

    Examples
    --------
    >>> from aimc import FOPTD, design_imc
    >>> d = design_imc(FOPTD(K=2.0, T=10.0, theta=1.0), lam=3.0)
    >>> d.filter_order
    1
    >>> d.q.num_array[0, 0].tolist(), d.q.den_array[0, 0].tolist()
    ([10.0, 1.0], [6.0, 2.0])
    """
    model = as_model(G, delay)
    lam = _checks.filter_lambda(lam, model.delay)
    fac = factorize(model)
    gm = fac.g_minus
    num = np.trim_zeros(np.asarray(gm.num_array[0, 0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(gm.den_array[0, 0], dtype=float), "f")
    rel = den.size - num.size
    if n is None:
        n = rel
    else:
        n = _checks.integer("n", n, minimum=0)
        if n < rel:
            raise ValueError(
                f"n must be >= {rel}, the relative degree of Gm-, so that Q = Gm-^-1 f is proper; "
                f"got n={n}"
            )
    with np.errstate(over="ignore", invalid="ignore"):
        q_den = np.polymul(num, _lam_poly(lam, n))
    if not np.all(np.isfinite(q_den)):
        raise ValueError(f"Q = Gm-^-1 f with lam={lam:g}, n={n} has coefficients beyond the float "
                         f"range for this model G (gain {model.dcgain():.3g}); rescale time or "
                         "the gain")
    q = control.tf(den, q_den)
    return IMCDesign(model=model, lam=lam, filter_order=n, factorization=fac, q=q)


def _uncertainty_response(uncertainty, omega: np.ndarray, *, check: bool = True) -> np.ndarray:
    if isinstance(uncertainty, control.TransferFunction):
        check_tf("uncertainty", uncertainty)
        with np.errstate(over="ignore", invalid="ignore"):
            return np.abs(_evaluate(uncertainty, omega))
    if callable(uncertainty):
        with np.errstate(over="ignore", invalid="ignore"):
            lm = np.abs(np.asarray(uncertainty(omega), dtype=complex)) * np.ones_like(omega)
        if lm.shape != omega.shape:
            raise ValueError(f"uncertainty(omega) must return one value per frequency, shape "
                             f"{omega.shape}; got shape {lm.shape}")
        if check and not np.all(np.isfinite(lm)):
            raise ValueError("uncertainty(omega) returned non-finite values on the frequency grid "
                             f"[{omega.min():.3g}, {omega.max():.3g}] rad/s")
        return lm
    raise TypeError(
        "uncertainty must be a callable l_m(omega) or a control.TransferFunction; got "
        f"{type(uncertainty).__name__}"
    )


#: Decades above the frequency grid on which robust_lambda checks that the condition no longer
#: binds, and how many times it extends the grid by them.
TAIL_DECADES, TAIL_EXTENSIONS = 8.0, 3
#: Above the grid a product within this of 1 counts as below 1: a bound that approaches 1 from
#: below (an unmodelled lag, τω/|1 + jτω|) rounds to exactly 1 at high enough frequency.
TAIL_ROUNDING = 1e-12


def robust_lambda(
    G,
    delay: float = 0.0,
    uncertainty: Callable | control.TransferFunction | None = None,
    *,
    n: int | None = None,
    omega=None,
    rtol: float = 1e-9,
) -> float:
    """The smallest filter time constant λ for robust stability (the condition after eq. 12).

    Finds the smallest λ with ``max_ω |Gm+(jω) f(jω)| l_m(ω) < 1`` on a dense frequency grid by
    bisection. The left side falls monotonically as λ grows (|f| does at every ω > 0), so the
    bisection bracket is valid.

    A grid is finite, so the answer is checked above it: |Gm+| = 1 (an all-pass), hence the
    condition reads ``l_m(ω) < |1 + jωλ|^n`` and binds only where l_m >= 1. On
    ``TAIL_DECADES`` decades above the grid the product ``|Gm+ f| l_m`` at the λ found must stay
    below 1; where it does not, those frequencies join the grid and λ is found again (up to
    ``TAIL_EXTENSIONS`` times). If l_m grows faster than ω^n at the top of the checked range,
    no λ satisfies the condition with this filter order and the function refuses.

    Parameters
    ----------
    G : control.TransferFunction or DelayedTF
        The stable process model.
    delay : float, default 0.0
        Dead time (s) of a bare transfer function ``G``.
    uncertainty : callable or control.TransferFunction
        Multiplicative uncertainty bound ``l_m(ω) >= |(Gp − Gm)/Gm|``: a function of ω (rad/s)
        returning magnitudes, or a transfer function whose magnitude is the bound.
    n : int, optional
        Filter order (default as in :func:`design_imc`).
    omega : array_like, optional
        The frequency grid (rad/s). Default: 20000 points spanning the model's corners by four
        decades each side.
    rtol : float, default 1e-9
        Relative tolerance of the bisection, in (0, 1).

    Returns
    -------
    float
        The smallest robust λ (s). ``0.0`` when every λ > 0 satisfies the condition
        (``l_m < 1`` at every frequency).

    Raises
    ------
    ValueError
        If ``l_m(0) >= 1``: the model's steady-state gain may be wrong by 100 % or more, and no
        filter with ``f(0) = 1`` can make the loop robustly stable; or if l_m grows faster than
        ω^n at high frequency, so that ``|Gm+ f| l_m`` does not fall below 1 for any λ with the
        filter order n in use (a higher n is needed).
    """
    if uncertainty is None:
        raise TypeError("robust_lambda() needs the uncertainty bound l_m (a callable or a TF)")
    rtol = _checks.in_range("rtol", rtol, 0.0, 1.0, low_open=True, high_open=True)
    model = as_model(G, delay)
    design = design_imc(model, 1.0, n=n)
    n = design.filter_order
    w = frequency_grid(model, points=20000, decades=4.0) if omega is None else omega
    w = _checks.finite_array("omega", w, ndim=1)
    if w.size == 0 or np.any(w < 0.0):
        raise ValueError(f"omega must be a non-empty grid of frequencies >= 0 (rad/s); got {w}")
    lm0 = float(_uncertainty_response(uncertainty, np.zeros(1))[0])
    if not lm0 < 1.0:
        raise ValueError(
            f"the uncertainty bound at steady state is l_m(0) = {lm0:g} >= 1: no filter with "
            "f(0) = 1 satisfies |Gm+ f| l_m < 1 there, so no λ is robustly stable"
        )
    lam = 0.0
    for _ in range(TAIL_EXTENSIONS + 1):
        lam = _bisect_lambda(design, uncertainty, w, n, rtol)
        top = float(np.max(w))
        if top >= 1e290:  # the grid reaches the end of the float range
            return lam
        start = np.log10(max(top, 1e-300))
        tail = np.logspace(start, min(start + TAIL_DECADES, 300.0),
                           int(50 * TAIL_DECADES) + 1)[1:]
        lm = _uncertainty_response(uncertainty, tail, check=False)
        ratio = _ratio(design, lm, tail, lam, n)
        if np.all(ratio < 1.0 + TAIL_ROUNDING):
            return lam
        _refuse_if_unbounded(tail, lm, n)
        w = np.concatenate([w, tail])
    raise ValueError(
        f"the robust stability condition still binds {TAIL_EXTENSIONS * TAIL_DECADES:g} decades "
        f"above the frequency grid (up to {float(np.max(w)):.3g} rad/s) for filter order n={n}: "
        "|Gm+ f|·l_m does not fall below 1 at high frequency; use a higher n or a bound l_m "
        "that levels off"
    )


def _ratio(design: IMCDesign, lm: np.ndarray, w: np.ndarray, lam: float, n: int) -> np.ndarray:
    """|Gm+(jω) f(jω)| l_m(ω) for the filter time constant ``lam`` (non-finite l_m → inf)."""
    g_plus = np.abs(design.factorization.g_plus_response(w))
    with np.errstate(over="ignore", invalid="ignore"):
        r = g_plus * lm * np.abs(1.0 + 1j * w * lam) ** (-n)
    return np.where(np.isfinite(r), r, np.inf)


def _refuse_if_unbounded(w: np.ndarray, lm: np.ndarray, n: int) -> None:
    """Refuse when l_m grows faster than ω^n over the last decade of ``w`` (or overflows)."""
    last = w >= w[-1] / 10.0
    if np.all(np.isfinite(lm[last])) and np.all(lm[last] > 0.0):
        slope = float(np.log(lm[-1] / lm[last][0]) / np.log(w[-1] / w[last][0]))
        if slope <= n + 1e-3 or lm[-1] < 1.0:
            return
        grows = f"grows like ω^{slope:.3g} up to {w[-1]:.3g} rad/s"
    else:
        grows = f"overflows below {w[-1]:.3g} rad/s"
    raise ValueError(
        f"no λ is robustly stable with filter order n={n}: |Gm+ f|·l_m does not fall below 1 "
        f"at high frequency — l_m(ω) {grows}, faster than |1/f| = |1 + jωλ|^{n} for any λ; use "
        f"a higher filter order n (n >= {n + 1}) or a bound l_m that levels off"
    )


def _bisect_lambda(design: IMCDesign, uncertainty, w: np.ndarray, n: int, rtol: float) -> float:
    """The smallest λ with ``max_ω |Gm+ f| l_m < 1`` on the grid ``w``."""
    lm = _uncertainty_response(uncertainty, w)
    g_plus = np.abs(design.factorization.g_plus_response(w))

    def worst(lam):
        with np.errstate(over="ignore", under="ignore"):
            return float(np.max(g_plus * lm * np.abs(1.0 + 1j * w * lam) ** (-n)))

    if worst(0.0) < 1.0:
        return 0.0
    positive = w[w > 0]
    hi = 1.0 / float(np.min(positive)) if positive.size else 1.0
    while worst(hi) >= 1.0:
        hi *= 2.0
        if hi > 1e12:
            raise ValueError(
                f"no λ below 1e12 s satisfies the robust stability condition with filter order "
                f"n={n} on the grid up to {float(np.max(w)):.3g} rad/s: |Gm+ f|·l_m does not "
                "fall below 1 there; use a higher n")
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if worst(mid) < 1.0:
            hi = mid
        else:
            lo = mid
    return hi
