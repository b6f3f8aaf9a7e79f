"""What the flight data say about a changed elevator: least squares on everything since the fault.

AIMC's worst gain error after an elevator fault (the fault study's re-identification measure,
:data:`~aimc.experiments.fault_study.SETTLE` after the fault to touchdown) belongs to its
estimator — forgetting, prior, covariance bound, supervisor — and to the data the flight gives.
:func:`since_fault` separates the two: it flies AIMC with the fault, and at every ``every``
seconds from the settling time to touchdown fits ARX models by ordinary least squares
(:func:`least_squares_gain`, numpy's ``lstsq``) to *all* the equations recorded since the
fault — the estimate of an estimator that knows when the fault came, uses no equation from
before it and forgets none after, and has no prior — and measures the fit's gain at the loop
bandwidth 1/λ0 against the aircraft's (:func:`~aimc.uav.pitch_gain.pitch_rate_gain`), beside
AIMC's own. Where that estimate misses the bound on a structure, unweighted least squares on
these data does not meet it; a weighting or a prior the fit does not have might.

The structures (:data:`STRUCTURES`): the internal model's ARX(2, 2, 3), whose dead time stands
for the elevator's lag, and ARX(3, 4, 1), which holds the lag itself, both on the estimator's
band-passed data (:func:`~aimc.controllers.aimc.data_filter` with the autopilot's
:data:`~aimc.autoland.autopilot.PREFILTER`, run through the whole flight as the estimator's
filter is, so that for a second or so after the fault the filtered signals still carry the
high-pass's memory of the flight before it); and ARX(3, 4, 1) on the raw data with a constant
term, in which the fault's step of the trim elevator is consistent data rather than a decaying
input the high-pass leaves behind. The output is the measured pitch rate, the input the
elevator command (AIMC's input is the feed-forward less it: the gain's magnitude does not see
the sign, the band-pass and the constant term take the feed-forward).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from .. import _checks
from ..autoland import design_autopilot, fly
from ..autoland.autopilot import PREFILTER
from ..controllers.aimc import data_filter
from ..uav.faults import parse_faults
from .fault_study import settled_samples

#: label → (na, nb, nk, data): "band-pass" (the estimator's filter, no constant term) or
#: "offset" (raw data and a constant term).
STRUCTURES = {
    "ARX(2, 2, 3) band-passed (the internal model's)": (2, 2, 3, "band-pass"),
    "ARX(3, 4, 1) band-passed (with the elevator's lag)": (3, 4, 1, "band-pass"),
    "ARX(3, 4, 1) raw with a constant": (3, 4, 1, "offset"),
}
AIMC_LABEL = "AIMC (the autopilot's estimator)"


def least_squares_gain(y, u, start: int, stop: int, na: int, nb: int, nk: int, omega: float,
                       dt: float, offset: bool = False) -> float:
    """The gain |B(z)/A(z)| at z = e^{jω dt} of an ARX model fitted by least squares.

    The model is A(q⁻¹) y = q^(−nk) B(q⁻¹) u (+ c with ``offset``), fitted to the equations of
    samples ``start`` … ``stop`` − 1:
    y(k) = −a₁ y(k−1) − … − a_na y(k−na) + b₀ u(k−nk) + … + b_(nb−1) u(k−nk−nb+1) (+ c).

    Parameters
    ----------
    y, u : (T,) array_like
        The output and the input, finite; u(k) is the input applied from sample k on.
    start, stop : int
        The equations fitted: start ≥ max(na, nk + nb − 1) (the regressor's history inside the
        record), stop ≤ T, and at least as many equations as parameters.
    na, nb, nk : int
        The structure: na ≥ 0 a-coefficients, nb ≥ 1 b-coefficients, nk ≥ 1 samples of delay.
    omega : float
        Frequency (rad/s) of the gain, in (0, π/dt].
    dt : float
        Sample time (s), > 0.
    offset : bool, default False
        Fit a constant term c as well.

    Returns
    -------
    float
        The gain (the delay's magnitude is 1). A record that does not determine the parameters
        (rank-deficient regressors: too little excitation, or a structure larger than the data
        need) is refused with a ValueError naming ``y`` and ``u``.
    """
    y = _checks.finite_array("y", y, ndim=1)
    u = _checks.finite_array("u", u, ndim=1)
    if u.shape != y.shape:
        raise ValueError(f"u must have the shape of y {y.shape}; got {u.shape}")
    na = _checks.integer("na", na, minimum=0)
    nb = _checks.integer("nb", nb, minimum=1)
    nk = _checks.integer("nk", nk, minimum=1)
    dt = _checks.positive("dt", dt)
    omega = _checks.positive("omega", omega)
    if omega > math.pi / dt:
        raise ValueError(f"omega must be in (0, pi/dt] (the Nyquist frequency of dt = {dt:g} s: "
                         f"{math.pi / dt:g} rad/s); got {omega!r}")
    offset = _checks.boolean("offset", offset)
    if na >= len(y) or nk + nb - 1 >= len(y):
        raise ValueError(f"na and nk + nb - 1 must be below the record's length {len(y)}; got "
                         f"na={na}, nb={nb}, nk={nk}")
    n_par = na + nb + int(offset)
    first = max(na, nk + nb - 1)
    start = _checks.integer("start", start)
    if start < first:
        raise ValueError(f"start must be >= max(na, nk + nb - 1) = {first} (na={na}, nb={nb}, "
                         f"nk={nk}: the regressor's history inside the record); got {start}")
    stop = _checks.integer("stop", stop)
    if stop < start + n_par:
        raise ValueError(f"stop must be >= start + {n_par} (as many equations as parameters: "
                         f"na={na}, nb={nb}, offset={offset}); got start={start}, stop={stop}")
    if stop > len(y):
        raise ValueError(f"stop must be <= {len(y)} (the record's length); got {stop}")
    k = np.arange(start, stop)
    columns = [-y[k - i] for i in range(1, na + 1)] + [u[k - nk - j] for j in range(nb)]
    if offset:
        columns.append(np.ones(len(k)))
    theta, _, rank, _ = np.linalg.lstsq(np.column_stack(columns), y[k], rcond=None)
    if rank < n_par:
        raise ValueError(f"y and u do not determine the {n_par} parameters on samples "
                         f"{start}–{stop - 1} (the regressors' rank is {rank}): too little "
                         f"excitation, or a structure larger than the data need")
    zinv = np.exp(-1j * omega * dt)
    a = 1.0 + sum(theta[i] * zinv ** (i + 1) for i in range(na))
    b = sum(theta[na + j] * zinv ** j for j in range(nb))
    gain = float(abs(b / a)) if a != 0 else math.inf
    if not math.isfinite(gain):
        raise ValueError(f"y and u give no finite least-squares gain (values up to "
                         f"{max(np.max(np.abs(y)), np.max(np.abs(u))):g}, or a fit with A(z) = 0 "
                         f"at omega)")
    return gain


def since_fault(spec: str = "elevator=0.5@h=30", n: int = 8, seed: int = 1, *,
                turbulence: str = "none", design=None, every: float = 0.2) -> list[dict]:
    """AIMC's re-identification beside least squares on all the data since the fault.

    Parameters
    ----------
    spec : str
        The faults (the ``aimc landing --fault`` grammar, :func:`~aimc.uav.faults.parse_faults`).
    n : int, default 8
        Landings, one batch (recorded; seeds ``seed`` … ``seed + n − 1``).
    seed : int, default 1
    turbulence : {"none", "light", "moderate", "severe"}, default "none"
    design : AutopilotDesign, optional
        Default: :func:`~aimc.autoland.design_autopilot`'s.
    every : float, default 0.2
        Seconds between the least-squares fits.

    Returns
    -------
    list of dict
        Per landing: ``"seed"``; under :data:`AIMC_LABEL` and each label of
        :data:`STRUCTURES` the worst |gain / true − 1| over the samples of
        :func:`~aimc.experiments.fault_study.settled_samples` (AIMC's every control period, the
        fits every ``every`` s, each on every equation from the first sample measured after
        the fault to that sample); and under ``label + " at the end"`` the error of the last
        of those fits. NaN for a landing without a fault or without a settled sample.
    """
    faults = parse_faults(spec)
    n = _checks.integer("n", n, minimum=1)
    seed = _checks.integer("seed", seed, minimum=0)
    every = _checks.positive("every", every)
    design = design or design_autopilot()
    dt, omega = design.dt, 1.0 / design.lam_q
    res = fly("aimc", turbulence=turbulence, seed=seed, batch=n, design=design, faults=faults)
    num, den = data_filter(PREFILTER, dt)
    stride = max(1, round(every / dt))
    s = res.series
    rows = []
    for i in range(n):
        row = {"seed": seed + i, AIMC_LABEL: math.nan}
        for label in STRUCTURES:
            row[label] = row[label + " at the end"] = math.nan
        rows.append(row)
        t_fault, sel = settled_samples(res, i)
        if not sel.size:
            continue
        true = s["true_gain"][:, i]
        row[AIMC_LABEL] = float(np.max(np.abs(s["model_gain"][sel, i] / true[sel] - 1.0)))
        q = s["q"][:, i]
        u = np.radians(s["elevator"][:, i])
        data = {"band-pass": (signal.lfilter(num, den, q), signal.lfilter(num, den, u)),
                "offset": (q, u)}
        # sample j holds the pitch rate measured and the elevator commanded at t[j] − dt
        first = int(np.searchsorted(res.t - dt, t_fault - 1e-9))
        for label, (na, nb, nk, kind) in STRUCTURES.items():
            yk, uk = data[kind]
            start = first + max(na, nk + nb - 1)
            errors = [abs(least_squares_gain(yk, uk, start, j, na, nb, nk, omega, dt,
                                             offset=kind == "offset") / true[j] - 1.0)
                      for j in sel[::stride]]
            row[label] = float(max(errors))
            row[label + " at the end"] = float(errors[-1])
    return rows


def summarise(rows: list[dict]) -> dict:
    """(median, maximum) over the landings of each column of :func:`since_fault` but the seed
    (NaN landings left out)."""
    out = {}
    for label in (k for k in rows[0] if k != "seed") if rows else ():
        v = np.array([r[label] for r in rows], dtype=float)
        v = v[np.isfinite(v)]
        out[label] = ((float(np.median(v)), float(v.max())) if v.size else (math.nan, math.nan))
    return out
