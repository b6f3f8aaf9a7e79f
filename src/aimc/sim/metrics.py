"""Performance metrics of a closed-loop response, computed for every batch member at once.

Definitions (time series along axis 0, batch along axis 1):

* ``iae = Σ |e| dt``, ``ise = Σ e² dt``, ``itae = Σ t |e| dt`` with ``e = r − y``;
* the *step* is from the initial output y(0) to the final reference r(end); ``overshoot`` is the
  largest excursion of y beyond r(end) in the direction of the step, as a fraction of the step
  size (0 if it never passes it);
* ``rise_time``: from the first time y covers 10 % of the step to the first time it covers 90 %;
* ``settling_time``: the time after which |y − r(end)| stays within ``band`` (2 %) of the step
  size (measured from t = 0);
* ``steady_state_error``: |r(end) − mean of y over the last 5 % of the run|;
* ``control_effort``: total variation Σ |u(k) − u(k−1)|;
* a run that diverges (finite samples too large to square or sum) has integrals of ``inf``,
  and ``stable`` False;
* ``stable``: every sample finite, |y| below 100·(max|r| + |step|), and the error not growing at
  the end: its RMS over the last 10 % of the run at most twice that over the preceding 10 %,
  plus 1 % of (max|r| + |step|) so that a settled, noisy response passes.

Rise time, settling time and overshoot describe step responses; for other references they are
still computed relative to r(end) and should be read with that in mind.
"""

from __future__ import annotations

import numpy as np


def _first_true(mask: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Time of the first True along axis 0 (nan where never)."""
    any_ = mask.any(axis=0)
    idx = np.argmax(mask, axis=0)
    return np.where(any_, t[idx], np.nan)


def step_metrics(t, r, y, u, band: float = 0.02) -> dict[str, np.ndarray]:
    """All metrics of the module docstring; arrays have shape (N,) for inputs of shape (n, N)."""
    t = np.asarray(t, dtype=float)
    r, y, u = (np.asarray(a, dtype=float) for a in (r, y, u))
    if y.ndim == 1:
        r, y, u = r[:, None], y[:, None], u[:, None]
    if r.ndim == 1:
        r = r[:, None]
    r = np.broadcast_to(r, y.shape)
    dt = t[1] - t[0] if t.size > 1 else 1.0
    finite = np.all(np.isfinite(y), axis=0) & np.all(np.isfinite(u), axis=0)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging run's integrals: inf
        e = r - y
        ae = np.abs(e)
        out = {
            "iae": np.sum(ae, axis=0) * dt,
            "ise": np.sum(e**2, axis=0) * dt,
            "itae": np.sum(t[:, None] * ae, axis=0) * dt,
            "control_effort": np.sum(np.abs(np.diff(u, axis=0)), axis=0),
        }
    r_end, y0 = r[-1], y[0]
    step = r_end - y0
    size = np.abs(step)
    direction = np.where(step >= 0, 1.0, -1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        progress = (y - y0) * direction / np.where(size > 0, size, np.nan)
        beyond = (y - r_end) * direction
        out["overshoot"] = np.where(size > 0, np.maximum(np.nanmax(beyond, axis=0), 0) / size,
                                    np.nan)
    out["rise_time"] = _first_true(progress >= 0.9, t) - _first_true(progress >= 0.1, t)
    outside = np.abs(y - r_end) > band * np.where(size > 0, size, 1.0)
    last_out = np.where(outside.any(axis=0), y.shape[0] - 1 - np.argmax(outside[::-1], axis=0),
                        -1)
    out["settling_time"] = np.where(last_out < 0, 0.0,
                                    np.where(last_out >= y.shape[0] - 1, np.nan,
                                             t[np.minimum(last_out + 1, y.shape[0] - 1)]))
    tail = max(1, y.shape[0] // 20)
    out["steady_state_error"] = np.abs(r_end - np.mean(y[-tail:], axis=0))
    scale = np.max(np.abs(r), axis=0) + size + 1e-12
    w = max(2, y.shape[0] // 10)
    with np.errstate(invalid="ignore", over="ignore"):
        late = np.sqrt(np.mean(e[-w:] ** 2, axis=0))
        before = np.sqrt(np.mean(e[-2 * w: -w] ** 2, axis=0)) if y.shape[0] >= 2 * w else late
        bounded = np.max(np.abs(y), axis=0) < 100.0 * scale
    out["stable"] = finite & bounded & (late <= 2.0 * before + 0.01 * scale)
    return out


def setpoint_transients(t, r, y, after: float = 0.0, band: float = 0.02) -> dict[str, np.ndarray]:
    """Worst overshoot and settling time over the set-point steps of a piecewise-constant r.

    Each change of r at or after ``after`` starts a transient that lasts until the next change;
    its overshoot is the excursion beyond the new set point as a fraction of the step, its
    settling time the time from the change until |y − r| stays within ``band`` of the step (inf
    if it is still outside when the next change comes). A change at the last sample is ignored.
    Inputs have time along axis 0 (and a batch along axis 1); outputs are the maxima over the
    transients, shape (N,).
    """
    t = np.asarray(t, dtype=float)
    r, y = np.asarray(r, dtype=float), np.asarray(y, dtype=float)
    if y.ndim == 1:
        r, y = r[:, None], y[:, None]
    r = np.broadcast_to(r, y.shape)
    N = y.shape[1]
    worst_os = np.zeros(N)
    worst_ts = np.zeros(N)
    for m in range(N):
        changes = np.flatnonzero(np.abs(np.diff(r[:, m])) > 1e-12) + 1
        changes = changes[(t[changes] >= after) & (changes < y.shape[0] - 1)]
        if changes.size == 0:
            worst_os[m] = worst_ts[m] = np.nan
            continue
        ends = np.append(changes[1:], y.shape[0])
        for start, end in zip(changes, ends, strict=True):
            step = r[start, m] - r[start - 1, m]
            seg = y[start:end, m]
            target = r[start, m]
            worst_os[m] = max(worst_os[m], max(0.0, np.max((seg - target) * np.sign(step)))
                              / abs(step))
            outside = np.flatnonzero(np.abs(seg - target) > band * abs(step))
            if outside.size == 0:
                ts = 0.0
            elif outside[-1] == seg.size - 1:
                ts = np.inf
            else:
                ts = t[start + outside[-1] + 1] - t[start]
            worst_ts[m] = max(worst_ts[m], ts)
    return {"overshoot": worst_os, "settling_time": worst_ts}
