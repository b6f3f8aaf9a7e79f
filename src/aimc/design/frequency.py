"""Frequency-domain analysis with the dead time kept exact.

Frequency grids scaled to a model, the continuous (unwrapped) phase of a delayed model, its
ultimate point (phase crossover, used by the Ziegler–Nichols rule) and the robustness margins of a
loop. Margins come from python-control's :func:`control.stability_margins` applied to the exact
frequency response as an ``FrequencyResponseData`` object.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy import optimize

from .. import _checks
from ..models.process import DelayedTF, as_model


def frequency_grid(model: DelayedTF, points: int = 4000, decades: float = 3.0) -> np.ndarray:
    """Logarithmic grid (rad/s) spanning the model's corner frequencies by ``decades`` each side.

    The corners are the magnitudes of the poles and zeros and ``1/delay``.
    """
    model = as_model(model, 0.0, "model")
    decades = _checks.positive("decades", decades)
    points = _checks.integer("points", points, minimum=10)
    corners = [abs(r) for r in np.concatenate([model.poles(), model.zeros()]) if abs(r) > 0]
    if model.delay > 0.0:
        corners.append(1.0 / model.delay)
    if not corners:
        corners = [1.0]
    lo = np.log10(min(corners)) - decades
    hi = np.log10(max(corners)) + decades
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError(f"the model's corner frequencies {corners} are beyond the float range "
                         "for a frequency grid")
    return np.logspace(lo, hi, points)


def _grid(model: DelayedTF, omega, decades: float) -> np.ndarray:
    """``omega`` checked as an increasing grid of frequencies >= 0, or a 20000-point
    :func:`frequency_grid` over ``decades``."""
    if omega is None:
        return frequency_grid(model, points=20000, decades=decades)
    w = _checks.finite_array("omega", omega, ndim=1)
    if w.size < 2 or np.any(np.diff(w) <= 0) or w[0] < 0:
        raise ValueError("omega must be an increasing grid of at least two frequencies >= 0 "
                         f"(rad/s); got {w}")
    return w


def _sign_and_order(model: DelayedTF) -> tuple[float, int]:
    """Sign of the low-frequency asymptote k·s^m of the rational part, and m."""
    num, den = model.num[::-1], model.den[::-1]  # lowest power first
    i = int(np.argmax(num != 0.0))
    j = int(np.argmax(den != 0.0))
    return float(np.sign(num[i] / den[j])), i - j


def _rational_angle(model: DelayedTF, omega: np.ndarray) -> np.ndarray:
    """Angle of ``sign·N(jω)/D(jω)`` as a sum of continuous per-root angles (not yet anchored)."""
    sign, _ = _sign_and_order(model)
    out = np.full_like(omega, np.angle(sign * model.num[0] / model.den[0]))
    for roots, sgn in ((model.zeros(), 1.0), (model.poles(), -1.0)):
        for r in roots:
            x, y = r.real, r.imag
            if x < 0.0:
                out += sgn * np.arctan2(omega - y, -x)
            elif x > 0.0:  # the branch of arg(jω - r) that does not jump at ω = Im r
                out += sgn * (np.pi - np.arctan2(omega - y, x))
            else:
                out += sgn * np.where(omega > y, np.pi / 2, -np.pi / 2)
    return out


def phase(model: DelayedTF, omega) -> np.ndarray:
    """Continuous phase (rad) of ``sign·G(jω) e^{-jωθ}``, where sign makes the low-frequency gain
    positive.

    Each pole and zero contributes a continuous angle, and the total is anchored at the
    low-frequency asymptote ``m·π/2`` of ``k s^m`` (k > 0). The delay adds ``-ωθ`` exactly.
    """
    model = as_model(model, 0.0, "model")
    omega = _checks.finite_array("omega", omega)
    _, m = _sign_and_order(model)
    ph = _rational_angle(model, omega)
    positive = np.abs(omega[omega != 0.0])
    w0 = 1e-9 * float(np.min(positive)) if positive.size else 1e-9
    ph0 = _rational_angle(model, np.array([w0]))[0]
    ph = ph - 2 * np.pi * np.round((ph0 - m * np.pi / 2) / (2 * np.pi))
    return ph - omega * model.delay


@dataclass(frozen=True)
class UltimatePoint:
    """Where a proportional loop reaches the stability limit.

    Attributes
    ----------
    gain : float
        Ultimate gain Ku; its sign is the sign of the process gain.
    frequency : float
        Phase-crossover frequency ωu (rad/s).
    period : float
        Ultimate period Pu = 2π/ωu (s).
    """

    gain: float
    frequency: float
    period: float


def ultimate_point(G, delay: float = 0.0, omega=None) -> UltimatePoint:
    """The ultimate gain and period: the first frequency where the phase reaches -180°.

    The phase is the exact one of :func:`phase` (delay included, no Padé); the crossing is
    bracketed on a grid and refined with Brent's method.

    Raises
    ------
    ValueError
        If the phase never reaches -180° on the grid (infinite gain margin: for example a
        first-order process without delay).
    """
    model = as_model(G, delay)
    w = _grid(model, omega, decades=4.0)
    excess = phase(model, w) + np.pi
    below = np.nonzero(excess <= 0.0)[0]
    if below.size == 0:
        raise ValueError(
            "the phase of the process never reaches -180 degrees on the frequency grid "
            f"[{w[0]:.3g}, {w[-1]:.3g}] rad/s: the ultimate gain is infinite and the "
            "Ziegler-Nichols closed-loop rule is undefined for this model"
        )
    k = below[0]
    if k == 0:
        raise ValueError(
            f"the phase is already below -180 degrees at the lowest grid frequency {w[0]:.3g} rad/s"
        )
    wu = optimize.brentq(lambda x: phase(model, np.array([x]))[0] + np.pi, w[k - 1], w[k],
                         xtol=1e-14, rtol=1e-12)
    sign, _ = _sign_and_order(model)
    ku = sign / abs(model.frequency_response(np.array([wu]))[0])
    return UltimatePoint(gain=float(ku), frequency=float(wu), period=float(2 * np.pi / wu))


@dataclass(frozen=True)
class LoopMargins:
    """Robustness of a loop ``L(jω) = C(jω) G(jω)``.

    Attributes
    ----------
    ms : float
        Peak sensitivity max |1/(1 + L)| on the grid.
    gain_margin : float
        Gain margin (absolute, not dB): the smallest ``1/|L|`` over the phase crossovers
        (``Im L = 0``, ``Re L < 0``); inf if there is none.
    phase_margin_deg : float
        Phase margin in degrees: the smallest ``180° + ∠L`` over the gain crossovers
        (``|L| = 1``); inf if there is none.
    w_ms : float
        Frequency of the sensitivity peak (rad/s).
    """

    ms: float
    gain_margin: float
    phase_margin_deg: float
    w_ms: float


def _crossings(f, w, values, score, keep: int = 5):
    """Roots of ``f`` between grid points where ``values`` changes sign, refined by Brent.

    Only the ``keep`` brackets with the smallest ``score`` (a grid estimate of the quantity to be
    minimised) are refined: a loop with an ideal derivative and a delay has endlessly many
    crossovers at high frequency, and only the worst ones matter.
    """
    idx = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
    idx = idx[np.argsort(np.minimum(score[idx], score[idx + 1]))][:keep]
    return [optimize.brentq(f, w[i], w[i + 1], xtol=1e-14, rtol=1e-12) for i in idx]


def loop_margins(controller, G, delay: float = 0.0, omega=None) -> LoopMargins:
    """Peak sensitivity and gain and phase margins of ``controller`` on ``G`` (delay exact).

    Crossovers are bracketed on the grid and refined with Brent's method on the exact loop
    response, so the margins do not depend on interpolating sampled data.

    Parameters
    ----------
    controller : control.TransferFunction or callable
        The feedback controller C(s), or a function returning C(jω) for an array of ω.
    G : DelayedTF or control.TransferFunction
        The process (with ``delay`` if a bare transfer function).
    omega : array_like, optional
        Frequency grid in rad/s (default: :func:`frequency_grid` with 20000 points).
    """
    model = as_model(G, delay)
    w = _grid(model, omega, decades=3.0)
    if not (isinstance(controller, control.TransferFunction) or callable(controller)):
        raise TypeError("controller must be a control.TransferFunction or a callable returning "
                        f"C(jω) for an array of ω; got {controller!r}")
    if isinstance(controller, control.TransferFunction):
        num = np.asarray(controller.num_array[0, 0], dtype=float)
        den = np.asarray(controller.den_array[0, 0], dtype=float)

        def c_of(x):
            return np.polyval(num, 1j * x) / np.polyval(den, 1j * x)
    else:
        def c_of(x):
            return np.asarray(controller(np.atleast_1d(x)), dtype=complex)

    def loop(x):
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return c_of(x) * model.frequency_response(x)

    ell = loop(w)
    s = 1.0 / np.abs(1.0 + ell)
    i = int(np.argmax(s))
    # Phase crossovers on the negative real axis; the worst has the largest |L|.
    imag = np.where(ell.real < 0.0, ell.imag, np.nan)
    phase_x = [x for x in _crossings(lambda x: loop(x)[0].imag, w, imag, -np.abs(ell))
               if loop(x)[0].real < 0.0]
    gm = min((1.0 / abs(loop(x)[0]) for x in phase_x), default=np.inf)
    pm_grid = np.mod(180.0 + np.degrees(np.angle(ell)), 360.0)
    gain_x = _crossings(lambda x: abs(loop(x)[0]) - 1.0, w, np.abs(ell) - 1.0, pm_grid)
    pm = min((180.0 + np.degrees(np.angle(loop(x)[0])) for x in gain_x), default=np.inf)
    return LoopMargins(
        ms=float(s[i]), gain_margin=float(gm), phase_margin_deg=float(pm), w_ms=float(w[i])
    )
