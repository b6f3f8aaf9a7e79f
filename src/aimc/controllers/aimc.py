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
  ``insufficient-excitation``. With ``criterion="simulation"`` the errors compared are those of
  the two models' simulated outputs, each driven by the estimator's inputs alone (output
  error), instead of their one-step predictions: measurement noise on the past outputs in the
  regressor biases least squares (toward a lower gain in a quiet closed loop) and the biased
  estimate predicts the noisy data one step ahead a little better than the true model, but it
  simulates them worse. With ``outlier_limit`` an error far above the model in use's
  recent level counts only at that limit, for both (a burst of bad data cannot buy the
  estimate its way in);
* the estimated A is stable with every pole inside |z| < ``pole_limit`` — ``unstable``;
* B̂ is not identically zero — ``non-invertible`` (negligible leading coefficients are treated
  by the design as extra delay);
* the estimated gain, at steady state (with the nominal sign) and at the design bandwidth
  ω = 1/λ, lies within ``gain_range`` times the nominal model's (a zero near z = 1, or an
  estimate whose high-frequency gain has collapsed, fails here) — ``gain``.

Otherwise the status is ``updated``.

With a :class:`ChangeDetector` (``change=``, off by default) the controller also watches for a
change of the plant: when the short-term mean square of the estimator's a-priori error (step 1)
jumps above ``ratio`` times its long-term one, while the member is ``armed`` (the attribute, an
(N,) bool array its user sets every sample), the estimator's covariance is reset to
``reset``·I — the textbook remedy for an estimator whose memory holds the old plant — and,
``delay`` later, a doublet of ``amplitude`` is added to the reference for ``period`` (steps 4–6
see it): the excitation that tells the estimator what the new plant is while the loop still
tracks well. A sample the estimator cannot use — finite data whose
update would overflow its state (signals far from order one, see docs/adaptation.md), or
non-finite filtered data — is not an error in flight: the estimator keeps that member's
estimate (its ``on_nonfinite="skip"`` mode, counted in ``rls.skipped``), the model in use stays,
and the status is ``refused``. Everything runs as compiled kernels over the batch.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit, prange

from .. import _checks, _jit
from .._jit import kernel
from ..adaptation.filter_law import AdaptiveFilterLaw
from ..adaptation.rls import KEPT, MAX_PARAMS, REFUSED, RecursiveLeastSquares
from ..design.discrete import _quadratic_roots, design_kernel
from ..models.arx import ARX
from .imc import IMC
from .mrac import MRAC

STATUS = ("updated", "insufficient-excitation", "unstable", "gain", "non-invertible", "refused")
_REFUSED = STATUS.index("refused")
#: The supervisor's comparison criteria (:class:`SupervisorOptions`).
CRITERIA = ("prediction", "simulation")


@kernel
def supervise_kernel(theta, err, phi, y, J, weight, margin, na, pole_limit, gain0, gain_lo, gain_hi,
                     zc_re, zc_im, gainc, clip, sim, X, a, b, rls_status, status, counts):
    """Accept θ̂ into the internal model (a, b) member by member, or keep the old one.

    A member whose estimator refused or skipped the sample (``rls_status`` KEPT or REFUSED of
    :mod:`aimc.adaptation.rls`) keeps its model and its error averages: status ``refused``.

    J[:, 0] and J[:, 1] are exponentially weighted (``weight``, the estimator's forgetting
    factor) mean squared a-priori prediction errors of the estimate (``err``) and of the model
    in use (computed here on the same φ, y) — or, with ``sim``, the errors of their simulated
    outputs: X[:, 0, :] and X[:, 1, :] hold the past simulated outputs of the estimate and of the
    model in use, driven by the inputs in φ; an adopted estimate's history becomes the model in
    use's. With ``clip`` > 0 a squared error above clip²
    times the model in use's J[:, 1] enters both at that value. The gain is
    checked at steady state (``gain0``) and at z⁻¹ = ``zc`` on the unit circle (the design
    bandwidth, nominal magnitude ``gainc``).
    """
    N, p = theta.shape
    for m in prange(N):
        if rls_status[m] == KEPT or rls_status[m] == REFUSED:
            status[m] = _REFUSED
            continue
        e_mod = y[m]
        for i in range(na):
            e_mod -= a[m, i] * phi[m, i]
        for j in range(p - na):
            e_mod -= b[m, j] * phi[m, na + j]
        e0 = err[m] * err[m]
        e1 = e_mod * e_mod
        if sim:
            # simulation errors: X[m, 0, :] the estimate's past simulated outputs, X[m, 1, :]
            # the model in use's, both driven by the regressor's inputs
            x0 = 0.0
            x1 = 0.0
            for i in range(na):
                x0 -= theta[m, i] * X[m, 0, i]
                x1 -= a[m, i] * X[m, 1, i]
            for j in range(p - na):
                x0 += theta[m, na + j] * phi[m, na + j]
                x1 += b[m, j] * phi[m, na + j]
            for i in range(na - 1, 0, -1):
                X[m, 0, i] = X[m, 0, i - 1]
                X[m, 1, i] = X[m, 1, i - 1]
            if na:
                X[m, 0, 0] = x0
                X[m, 1, 0] = x1
            e0 = (y[m] - x0) * (y[m] - x0)
            e1 = (y[m] - x1) * (y[m] - x1)
        if clip > 0.0 and J[m, 1] > 0.0:  # an outlier counts at clip² times the recent level
            c = clip * clip * J[m, 1]
            e0 = min(e0, c)
            e1 = min(e1, c)
        J[m, 0] = weight * J[m, 0] + (1.0 - weight) * e0
        J[m, 1] = weight * J[m, 1] + (1.0 - weight) * e1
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
            if sim:
                for i in range(na):
                    X[m, 1, i] = X[m, 0, i]
            for i in range(na):
                a[m, i] = theta[m, i]
            for j in range(p - na):
                b[m, j] = theta[m, na + j]
    for m in range(N):
        counts[status[m]] += 1


@kernel
def regressor_kernel(u_hist, y, filtered, nk, rho, beta, hp, lp, last, uf_hist, y_hist, phi,
                     y_data):
    """The estimator's data for every member: φ(k−1) = [−y(k−1) …, u(k−nk) …] into ``phi`` and
    y(k) into ``y_data``, then y(k) into the past outputs ``y_hist``. u(k−1) is ``u_hist[:, 0]``
    (the applied inputs). With ``filtered`` both pass through the same filter L (the module
    docstring): a first-order high-pass (1 − q⁻¹)/(1 − ρ q⁻¹) (``hp``, (2, N), of u and y;
    ``last`` their last raw samples), then, with ``beta`` ≥ 0, two first-order low-pass
    sections (1 − β)/(1 − β q⁻¹) (``lp``, (2, 2, N)); the filtered inputs are kept in
    ``uf_hist``. Unfiltered, the inputs come from ``u_hist`` and y(k) is ``y``."""
    N, na = y_hist.shape
    nb = phi.shape[1] - na
    for m in prange(N):
        if filtered:
            uf = u_hist[m, 0]  # u(k−1)
            yf = y[m]
            hp[0, m] = rho * hp[0, m] + (uf - last[0, m])
            hp[1, m] = rho * hp[1, m] + (yf - last[1, m])
            last[0, m] = uf
            last[1, m] = yf
            uf = hp[0, m]
            yf = hp[1, m]
            if beta >= 0.0:
                for i in range(2):
                    lp[0, i, m] = beta * lp[0, i, m] + (1.0 - beta) * hp[i, m]
                for i in range(2):
                    lp[1, i, m] = beta * lp[1, i, m] + (1.0 - beta) * lp[0, i, m]
                uf = lp[1, 0, m]
                yf = lp[1, 1, m]
            for j in range(uf_hist.shape[1] - 1, 0, -1):
                uf_hist[m, j] = uf_hist[m, j - 1]
            if uf_hist.shape[1]:
                uf_hist[m, 0] = uf
            for j in range(nb):
                phi[m, na + j] = uf_hist[m, nk - 1 + j]
        else:
            yf = y[m]
            for j in range(nb):
                phi[m, na + j] = u_hist[m, nk - 1 + j]
        for i in range(na):
            phi[m, i] = -y_hist[m, i]
        for i in range(na - 1, 0, -1):
            y_hist[m, i] = y_hist[m, i - 1]
        if na:
            y_hist[m, 0] = yf
        y_data[m] = yf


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


@dataclass(frozen=True)
class ModelStructure:
    """The identified model's structure ``A(q⁻¹) y = q^(-nk) B(q⁻¹) u`` (paper eq. 18); each
    ``None`` takes the nominal model's. A wider B window (smaller nk, larger nb) lets the
    estimate move the dead time."""

    na: int | None = None
    nb: int | None = None
    nk: int | None = None


@dataclass(frozen=True)
class EstimatorOptions:
    """Options of the recursive least-squares estimator (:class:`~aimc.RecursiveLeastSquares`)
    besides the forgetting factor: the initial covariance F0 = f0·I and Landau's robustness
    options."""

    f0: float = 10.0
    forgetting_rate: float | None = None
    trace_min: float | None = None
    trace_max: float | None = None
    reset_threshold: float | None = None
    reset_covariance: object = None
    bounds: object = None
    dead_zone: float = 0.0

    def __post_init__(self):
        # the scalar options here; reset_covariance and bounds depend on the model's size and
        # are checked when the controller builds its estimator
        _checks.positive("f0", self.f0)
        if self.forgetting_rate is not None:
            _checks.in_range("forgetting_rate", self.forgetting_rate, 0.0, 1.0, low_open=True,
                             high_open=True)
        for name in ("trace_min", "trace_max", "reset_threshold"):
            if getattr(self, name) is not None:
                _checks.positive(name, getattr(self, name))
        _checks.nonnegative("dead_zone", self.dead_zone)


@dataclass(frozen=True)
class SupervisorOptions:
    """When an estimate may become the internal model (module docstring).

    margin : relative prediction-error improvement needed, in [0, 1)
    gain_range : accepted ratio (low, high) of the estimated to the nominal gain,
        0 < low <= 1 <= high
    pole_limit : largest accepted pole magnitude, in (0, 1]
    criterion : {"prediction", "simulation"}
        Which errors the comparison weighs: the one-step a-priori prediction errors (default), or
        the errors of each model's output simulated from the inputs alone (module docstring).
    outlier_limit : > 0, or None (off, the default). In the comparison a
        squared error above ``outlier_limit``² times the model in use's recent mean square
        enters, for both models, at that value: a burst of wild samples then raises both
        averages alike, by at most the factor w + (1 − w)·outlier_limit² per sample (w the
        forgetting factor: 1.075 for 4 at 0.995), instead of deciding the comparison for the
        estimator's whole memory; a lasting change of the plant raises them as fast (tenfold
        in about 30 samples at those values).
    """

    margin: float = 0.0
    gain_range: tuple[float, float] = (0.2, 5.0)
    pole_limit: float = 0.999
    outlier_limit: float | None = None
    criterion: str = "prediction"

    def __post_init__(self):
        _checks.in_range("margin", self.margin, 0.0, 1.0, high_open=True)
        _checks.in_range("pole_limit", self.pole_limit, 0.0, 1.0, low_open=True)
        if self.outlier_limit is not None:
            _checks.positive("outlier_limit", self.outlier_limit)
        _checks.choice("criterion", self.criterion, CRITERIA)
        lo, hi = _checks.limits("gain_range", self.gain_range)
        if not 0.0 < lo <= 1.0 <= hi:
            raise ValueError(f"gain_range must satisfy 0 < low <= 1 <= high; got "
                             f"{self.gain_range}")
        object.__setattr__(self, "gain_range", (lo, hi))


@dataclass(frozen=True)
class ChangeDetector:
    """Re-identification after a change of the plant (module docstring).

    ratio : the short-term mean square of the a-priori error over the long-term one above
        which a change is detected, > 1
    short, long : the two means' time constants (s), 0 < short < long (exponential averages)
    holdoff : the shortest time (s) between two detections, ≥ 0; the first comes at least
        ``long`` + ``holdoff`` after the start
    reset : the covariance after a detection, F = reset·I (> 0; the estimator's ``trace_max``
        must allow its trace, or it is rescaled to it)
    amplitude : the probing doublet's amplitude in the reference's units (≥ 0; 0: none)
    period : the doublet's length (s), > 0: +amplitude for half of it, −amplitude for the rest
    delay : from the detection to the doublet (s), ≥ 0
    """

    ratio: float = 9.0
    short: float = 0.2
    long: float = 5.0
    holdoff: float = 3.0
    reset: float = 100.0
    amplitude: float = 0.0
    period: float = 1.0
    delay: float = 0.5

    def __post_init__(self):
        _checks.in_range("ratio", self.ratio, 1.0, math.inf, low_open=True, high_open=True)
        _checks.positive("short", self.short)
        _checks.positive("long", self.long)
        if not self.short < self.long:
            raise ValueError(f"short must be < long (the two means' time constants, s); got "
                             f"short={self.short:g}, long={self.long:g}")
        _checks.nonnegative("holdoff", self.holdoff)
        _checks.positive("reset", self.reset)
        _checks.nonnegative("amplitude", self.amplitude)
        _checks.positive("period", self.period)
        _checks.nonnegative("delay", self.delay)


# The change detector's per-member state (AIMC._chg): the short and long mean squares, the time
# since the last detection (s) and the samples since it (−1: none).
_CH_SHORT, _CH_LONG, _CH_SINCE, _CH_COUNT = range(4)


@kernel
def change_kernel(err, S, cfg, armed, U, D, probe, counts):
    """The change detector of every member (module docstring) after the estimator's update:
    the two mean squares of the a-priori error ``err``, a detection where armed (the covariance
    U-D factors reset to ``cfg[3]``·I, counted in ``counts``) and this sample's probe into
    ``probe``. ``cfg`` = [dt/short, dt/long, ratio, reset, holdoff, dt, amplitude, delay,
    period]."""
    a_s, a_l, ratio, reset, holdoff, dt = cfg[0], cfg[1], cfg[2], cfg[3], cfg[4], cfg[5]
    amp, delay, period = cfg[6], cfg[7], cfg[8]
    n = U.shape[1]
    for m in prange(err.shape[0]):
        e = err[m]
        e2 = e * e if math.isfinite(e) else 0.0
        S[m, _CH_SHORT] += a_s * (e2 - S[m, _CH_SHORT])
        S[m, _CH_LONG] += a_l * (e2 - S[m, _CH_LONG])
        S[m, _CH_SINCE] += dt
        if (armed[m] and S[m, _CH_SINCE] >= holdoff
                and S[m, _CH_SHORT] > ratio * S[m, _CH_LONG]):
            S[m, _CH_SINCE] = 0.0
            S[m, _CH_COUNT] = 0.0
            for i in range(n):
                for j in range(n):
                    U[m, i, j] = 1.0 if i == j else 0.0
                D[m, i] = reset
            counts[m] += 1
        p = 0.0
        if S[m, _CH_COUNT] >= 0.0:
            s = S[m, _CH_COUNT] * dt - delay
            if 0.0 <= s < period:
                p = amp if s < 0.5 * period else -amp
            elif s >= period:
                S[m, _CH_COUNT] = -2.0  # the doublet is over
            S[m, _CH_COUNT] += 1.0
        probe[m] = p


def _prefilter_poles(prefilter, dt: float) -> tuple[tuple | None, float, float | None]:
    """(corners, high-pass pole, low-pass pole or None) of the estimator's data filter."""
    if prefilter is None:
        return None, 0.0, None
    if isinstance(prefilter, bool | np.bool_ | str | bytes):
        raise TypeError("prefilter must be a high-pass corner (rad/s) or a pair (high-pass, "
                        f"low-pass) of numbers; got {prefilter!r}")
    try:
        corners = np.atleast_1d(np.asarray(prefilter, dtype=float))
    except (TypeError, ValueError):
        raise TypeError("prefilter must be a high-pass corner (rad/s) or a pair (high-pass, "
                        f"low-pass) of numbers; got {prefilter!r}") from None
    if corners.shape not in ((1,), (2,)) or not np.all(np.isfinite(corners)) \
            or np.any(corners <= 0) or (len(corners) == 2 and corners[1] <= corners[0]):
        raise ValueError("prefilter must be a high-pass corner > 0 (rad/s) or a pair "
                         f"(high-pass, low-pass) with 0 < high < low; got {prefilter!r}")
    corners = tuple(float(c) for c in corners)  # Python floats: c·dt overflows to inf quietly
    low_pass = math.exp(-corners[1] * dt) if len(corners) == 2 else None
    return corners, math.exp(-corners[0] * dt), low_pass


def data_filter(prefilter, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The estimator's data filter of :func:`regressor_kernel` as a transfer function,
    L(q⁻¹) = (1 − q⁻¹)/(1 − ρ q⁻¹) · [(1 − β)/(1 − β q⁻¹)]², ρ = e^{−ω_hp dt}, β = e^{−ω_lp dt}.

    Parameters
    ----------
    prefilter : float or (float, float)
        The corners (rad/s): ω_hp alone (the high-pass only) or (ω_hp, ω_lp), 0 < ω_hp < ω_lp.
    dt : float
        Sample time (s), > 0, with each pole e^{−ω dt} strictly between 0 and 1 in floating
        point (neither corner negligible nor beyond the sampling).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Numerator and denominator coefficients in powers of q⁻¹, for
        :func:`scipy.signal.lfilter`.
    """
    dt = _checks.positive("dt", dt)
    if prefilter is None:
        raise ValueError("prefilter must be a high-pass corner > 0 (rad/s) or a pair "
                         "(high-pass, low-pass) with 0 < high < low; got None")
    _, rho, beta = _prefilter_poles(prefilter, dt)
    poles = (rho,) if beta is None else (rho, beta)
    if not all(0.0 < p < 1.0 for p in poles):
        raise ValueError(f"prefilter's corners times dt = {dt:g} s must give poles e^(-w dt) "
                         f"strictly inside (0, 1); got {rho!r} and {beta!r} for {prefilter!r}")
    num, den = np.array([1.0, -1.0]), np.array([1.0, -rho])
    if beta is not None:
        section = np.array([1.0, -beta])
        num = num * (1.0 - beta) ** 2
        den = np.convolve(den, np.convolve(section, section))
    return num, den


class AIMC(IMC):
    """Adaptive IMC: online identification of the internal model, redesign every sample.

    Parameters
    ----------
    nominal : FOPTD, SOPTD, DelayedTF, control.TransferFunction or ARX
        The starting internal model (discretised at ``dt``).
    lam : float
        Filter time constant λ (the initial λ0 with the adaptive law).
    dt : float
        Sample time (s).
    n : int, default 1
        Filter order.
    batch : int, optional
        Number of members N (``None``: one controller on floats).
    delay : float, default 0.0
        Dead time (s) of a ``TransferFunction`` nominal.
    forgetting : float, default 0.99
        Forgetting factor of the estimator (its memory is about dt/(1 − forgetting)).
    prefilter : float or (float, float), optional
        Corner frequency (rad/s) of the high-pass filter on the estimator's data, or the
        corners (high-pass, low-pass) of a band-pass: the high-pass followed by two first-order
        low-pass sections, which keep measurement noise out of the regressor when the loop is
        sampled fast against its dynamics (default: no filter).
    adaptive_lambda : bool or dict, default False
        Use the adaptive law of eq. 17 (a dict passes options to
        :class:`~aimc.AdaptiveFilterLaw`; the default ``lam_max`` is 5 λ0).
    mrac : bool or dict, default False
        Add the MRAC compensation; a dict passes ``gamma`` (default 1/(10 |K| (λ + delay))),
        ``terms`` (default ("uc", "1")) and ``bounds`` (default ±1/|K|) to :class:`~aimc.MRAC`.
    limits, rate_limit
        Output limits and rate limit, as for :class:`IMC`.
    structure : ModelStructure, optional
        na, nb, nk of the identified model (default: the nominal's).
    estimator : EstimatorOptions, optional
        f0 (default 10) and the estimator's robustness options.
    supervisor : SupervisorOptions, optional
        margin, gain_range and pole_limit of the acceptance rule.
    change : ChangeDetector, optional
        Reset the covariance and probe the plant when the prediction error jumps (module
        docstring; default off). The attribute ``armed`` ((N,) bool, all True at reset) says
        which members may detect a change at the next sample.
    zero_radius, ringing_distance : float
        Which zeros of the model are inverted (:func:`aimc.design_imc_discrete`).
    """

    def __init__(self, nominal, lam: float, dt: float, n: int = 1, *, batch: int | None = None,
                 delay: float = 0.0, forgetting: float = 0.99, prefilter=None,
                 adaptive_lambda=False, mrac=False, limits=None, rate_limit: float | None = None,
                 structure: ModelStructure | None = None,
                 estimator: EstimatorOptions | None = None,
                 supervisor: SupervisorOptions | None = None,
                 change: ChangeDetector | None = None,
                 zero_radius: float = 1.0, ringing_distance: float = 0.5):
        # the options of the adaptive part are checked before anything is designed
        self.forgetting = _checks.in_range("forgetting", forgetting, 0.0, 1.0, low_open=True)
        _options_type("structure", structure, ModelStructure)
        _options_type("estimator", estimator, EstimatorOptions)
        _options_type("supervisor", supervisor, SupervisorOptions)
        _options_type("change", change, ChangeDetector)
        self.change = change
        self._law_options = _switch_options("adaptive_lambda", adaptive_lambda, _LAW_OPTIONS)
        self._mrac_options = _switch_options("mrac", mrac, _MRAC_OPTIONS)
        super().__init__(nominal, lam, dt, n, batch=batch, delay=delay, limits=limits,
                         rate_limit=rate_limit, zero_radius=zero_radius,
                         ringing_distance=ringing_distance)
        nominal_model = self.model
        self.structure = _checked_structure(structure or ModelStructure(), nominal_model)
        na, nb, nk = self.structure.na, self.structure.nb, self.structure.nk
        self._theta0 = _embed(nominal_model, na, nb, nk)
        self.model = ARX.from_theta(self._theta0, na, nb, nk, self.dt)
        self._lq = nb + self.n
        self._coefficients(self.model, self.design)
        self.estimator = estimator or EstimatorOptions()
        self.supervisor = supervisor or SupervisorOptions()
        # "skip": a sample the estimator cannot use (an update that would overflow its state)
        # leaves that member's estimate as it was; the supervisor counts it as "refused".
        self.rls = RecursiveLeastSquares(na + nb, theta0=self._theta0, batch=self.size,
                                         forgetting=self.forgetting, on_nonfinite="skip",
                                         **asdict(self.estimator))
        self.gain0 = nominal_model.dcgain()
        self._zc = complex(np.exp(-1j * self.dt / self.lam))  # z⁻¹ at ω = 1/λ
        self._gainc = float(abs(nominal_model.frequency_response([1.0 / self.lam])[0]))
        self.prefilter, self._hp_pole, self._lp_pole = _prefilter_poles(prefilter, self.dt)
        self.law = self._filter_law(self._law_options)
        self.mrac = self._compensation(self._mrac_options)
        self.reset()

    def _filter_law(self, options: dict | None) -> AdaptiveFilterLaw | None:
        if options is None:
            return None
        opts = {"lam_max": 5 * self.lam}
        opts.update(options)
        return AdaptiveFilterLaw(self.lam, self.dt, batch=self.size, **opts)

    def _compensation(self, options: dict | None) -> MRAC | None:
        if options is None:
            return None
        # Adaptation ten times slower than the closed loop (λ plus the dead time), scaled by the
        # nominal gain; bounds of ±1/|K| on the gain and ±1/|K| on the offset (unit-sized
        # signals).
        k0 = abs(self.gain0)
        tau = 10.0 * (self.lam + self.model.nk * self.dt)
        opts = {"gamma": 1.0 / (k0 * tau), "terms": ("uc", "1"),
                "bounds": (-np.ones(3) / k0, np.ones(3) / k0)}
        opts.update(options)
        try:
            return MRAC(self.design.reference_model(), self.dt,
                        sign=math.copysign(1.0, self.gain0), batch=self.size, **opts)
        except (TypeError, ValueError) as exc:  # a user's option: say it came through mrac
            raise type(exc)(f"mrac: {exc}") from None

    def _allocate(self, N: int) -> None:
        m = self.model
        self._a = np.tile(m.a, (N, 1)) if m.na else np.zeros((N, 0))
        self._b = np.tile(m.b, (N, 1))
        L = self._q_num.shape[1]
        self._q_num = np.zeros((N, L))  # the design kernel writes Q before the IMC step reads it
        self._q_den = np.zeros((N, L))
        super()._allocate(N)
        self.rls.reset()
        self._J = np.zeros((N, 2))
        self._X = np.zeros((N, 2, m.na))  # the simulated outputs of the "simulation" criterion
        self._y_hist = np.zeros((N, m.na))
        self._phi = np.zeros((N, m.na + m.nb))
        # the estimator's (filtered) data: past outputs, inputs and the last raw samples
        self._uf_hist = np.zeros((N, m.nk + m.nb - 1))
        self._hp = np.zeros((2, N))  # high-pass outputs of u, y
        self._lp = np.zeros((2, 2, N))  # the two low-pass sections of u, y
        self._last = np.zeros((2, N))  # last raw u, y
        self._y_data = np.zeros(N)  # the estimator's y(k)
        self._regressor = regressor_kernel.pick(N)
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
        c = self.change
        self._chg = np.zeros((N, 4))
        self._chg[:, _CH_COUNT] = -1.0
        self.armed = np.ones(N, dtype=np.bool_)
        self._probe = np.zeros(N)
        self._r_probed = np.zeros(N)
        self._changes = np.zeros(N, dtype=np.int64)
        if c is not None:
            self._chg[:, _CH_SINCE] = -c.long
            self._chg_cfg = np.array([self.dt / c.short, self.dt / c.long, c.ratio, c.reset,
                                      c.holdoff, self.dt, c.amplitude, c.delay, c.period])
            self._change = change_kernel.pick(N)
        if self.law is not None:
            self.law.reset()
        if self.mrac is not None:
            self.mrac.reset()
        self.log = {"ym": self._ym, "dhat": self._dh, "lam": self._lam,
                    "theta": self.rls.theta_view, "status": self._status}
        if c is not None:
            self.log["changes"] = self._changes

    def _estimate(self, y) -> np.ndarray:
        """Step 1: φ(k−1) from the measured outputs and applied inputs (filtered if asked,
        :func:`regressor_kernel`), then the RLS update with y(k); returns the estimator's
        y(k)."""
        m = self.model
        lp = -1.0 if self._lp_pole is None else self._lp_pole
        self._regressor(self._u_hist, y, self.prefilter is not None, m.nk, self._hp_pole, lp,
                        self._hp, self._lp, self._last, self._uf_hist, self._y_hist,
                        self._phi, self._y_data)
        self.rls.advance(self._phi, self._y_data)
        return self._y_data

    def advance(self, r, y):
        """One sample, unchecked (see :class:`~aimc.controllers._base.BatchController`)."""
        y_data = self._estimate(y)
        if self.change is not None:  # a change of the plant: reset F, probe the reference
            rls = self.rls
            self._change(rls.prediction_error_view, self._chg, self._chg_cfg, self.armed,
                         rls._U, rls._D, self._probe, self._changes)
            r = np.add(r, self._probe, out=self._r_probed)
        # 2. supervisor, 3. redesign
        sup = self.supervisor
        self._supervise(self.rls.theta_view, self.rls.prediction_error_view, self._phi, y_data,
                        self._J, self.forgetting, sup.margin, self.model.na, sup.pole_limit,
                        self.gain0, sup.gain_range[0], sup.gain_range[1], self._zc.real,
                        self._zc.imag, self._gainc, sup.outlier_limit or 0.0,
                        sup.criterion == "simulation", self._X, self._a, self._b,
                        self.rls.status_view, self._status, self._counts)
        self._design(self._a, self._b, self.model.nk, self._alpha, self.n, self.zero_radius,
                     self.ringing_distance, self._q_num, self._q_den, self._g_plus, self._zr,
                     self._zi, self._inv, self._work)
        # 4. IMC
        self._imc_step(r, y)
        # 5. adaptive λ (used by the next design)
        if self.law is not None:
            self._lam[:] = self.law.advance(r, y, self._ym)
            _jit.exp(-self.dt / self._lam, out=self._alpha)
        # 6. MRAC compensation
        if self.mrac is not None:
            lo, hi = self.limits
            _compensate(self._u, self.mrac.advance(r, y), lo, hi, self._u_hist)
        return self._u

    def summary(self) -> dict:
        """How often the supervisor accepted the estimate, and why it did not."""
        total = int(self._counts.sum())
        out = {"supervisor": {name: int(c) for name, c in zip(STATUS, self._counts,
                                                                strict=True)},
               "adapted_fraction": float(self._counts[0] / total) if total else 0.0}
        if self.change is not None:
            out["changes_detected"] = self._changes.tolist()
        return out

    def current_model(self, member: int = 0) -> ARX:
        """The internal model now in use (for batch member ``member``)."""
        member = _checks.integer("member", member, minimum=0)
        if member >= self.size:
            raise ValueError(f"member must be < {self.size} (the batch); got {member}")
        return ARX(self._a[member], self._b[member], self.model.nk, self.dt)


@njit(cache=True)
def _compensate(u, v, lo, hi, u_hist):
    """Step 6 for every member: u ← u + v within [lo, hi] (NaN stays NaN, as np.clip leaves
    it), and the internal model is driven with that total input (``u_hist[:, 0]``)."""
    for m in range(u.shape[0]):
        x = u[m] + v[m]
        if x < lo:
            x = lo
        elif x > hi:
            x = hi
        u[m] = x
        u_hist[m, 0] = x


#: Options a dict may pass to the filter law and to the MRAC compensation (the rest is set here).
_LAW_OPTIONS = ("lam_min", "lam_max", "settle_band", "settle_time", "ym_floor", "kappa", "memory",
                "step_threshold")
_MRAC_OPTIONS = ("gamma", "terms", "bounds", "theta0")


def _options_type(name: str, value, cls) -> None:
    """Refuse an options object of the wrong type (``None`` takes the defaults)."""
    if value is not None and not isinstance(value, cls):
        article = "an" if cls.__name__[0] in "AEIOU" else "a"
        raise TypeError(f"{name} must be {article} {cls.__name__} (or None for the defaults); "
                        f"got {value!r} ({type(value).__name__})")


def _switch_options(name: str, value, allowed: tuple[str, ...]) -> dict | None:
    """``False`` → None (off), ``True`` → {} (defaults), a dict of known options → itself."""
    if isinstance(value, bool | np.bool_):
        return {} if value else None
    if isinstance(value, dict):
        unknown = sorted(map(str, set(value) - set(allowed)))
        if unknown:
            raise TypeError(f"{name} got unknown option(s) {', '.join(unknown)}; allowed: "
                            f"{', '.join(allowed)}")
        return dict(value)
    raise TypeError(f"{name} must be True, False or a dict of options; got {value!r} "
                    f"({type(value).__name__})")


def _checked_structure(s: ModelStructure, nominal: ARX) -> ModelStructure:
    """The structure with every ``None`` filled from the nominal model, checked."""
    na = nominal.na if s.na is None else _checks.integer("structure.na", s.na, minimum=0)
    nk = nominal.nk if s.nk is None else _checks.integer("structure.nk", s.nk, minimum=1)
    nb = (nominal.nk + nominal.nb - nk if s.nb is None
          else _checks.integer("structure.nb", s.nb, minimum=1))
    if na + nb > MAX_PARAMS:
        raise ValueError(f"structure.na + structure.nb must be <= {MAX_PARAMS}; got na={na}, "
                         f"nb={nb}")
    return ModelStructure(na, nb, nk)
