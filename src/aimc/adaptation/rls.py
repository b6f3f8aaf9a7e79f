"""Recursive least squares with the robustness options of Landau's parameter adaptation
algorithms (paper §2.3, eqs. 18–33).

The update is the paper's eq. 33 generalised to forgetting,

    ε⁰(t+1) = y(t+1) − θ̂ᵀ(t) φ(t)                                   (eq. 21, a-priori error)
    F(t+1)  = [F − F φ φᵀ F / (λ1 + φᵀ F φ)] / λ1                     (eq. 32, λ1 = 1 in the paper)
    θ̂(t+1) = θ̂(t) + F(t+1) φ(t) ε⁰(t+1)                             (eq. 31)

with ``F(t+1) φ = F φ / (λ1 + φᵀ F φ)``.

Why U-D factorisation
---------------------
F is carried as ``F = U D Uᵀ`` (U unit upper triangular, D diagonal) and updated by Bierman's
algorithm. Each step multiplies every ``d_j`` by a ratio of two positive partial sums
``α_{j−1}/α_j`` and divides by ``λ1 > 0``, so D stays strictly positive in floating point and F
stays symmetric positive definite *by construction*, whatever the regressors do (rank-deficient
data, long runs of zero excitation). A symmetrised Joseph update guarantees the same only up to
round-off in the symmetrisation, and costs O(n³) instead of O(n²) per step.

Options (all may be combined)
-----------------------------
* constant or **variable forgetting** ``λ1(t) = λ0 λ1(t−1) + 1 − λ0`` (λ1 → 1);
* **covariance bounds**: ``trace_max`` rescales F when forgetting would wind it up; ``trace_min``
  keeps it from vanishing (the constant-trace algorithm once the trace reaches it);
* **covariance resetting** to F_reset when the trace falls below ``reset_threshold``;
* **parameter projection** of θ̂ onto a box ``[lower, upper]`` (clipping is the orthogonal
  projection onto a box);
* a **dead zone**: no adaptation while ``|ε⁰| <= dead_zone`` (bounded noise then cannot make the
  estimate drift).

Never silently non-finite
-------------------------
Finite data can still overflow (|φ| ≈ 1e153 with f0 = 1000 puts φᵀFφ beyond the float range),
so the kernel checks the updated state, not only the inputs: an update is kept only if θ̂, the
a-priori error and trace(F) are finite and every d_j and every partial sum α_j of Bierman's
algorithm is positive and finite. Otherwise the update is *refused*, exactly like a non-finite
input: the member keeps U, D, θ̂, λ1 and ε⁰ bit for bit (its state is copied to preallocated
scratch space before the update and put back), and ``on_nonfinite`` decides between an error
and a count in :attr:`RecursiveLeastSquares.skipped`. docs/adaptation.md says how to scale data.

Every estimator is batch-aware: ``batch=N`` runs N independent estimators with θ̂ of shape (N, n)
and F of shape (N, n, n) through the same compiled kernel; ``batch=None`` is one estimator with
shapes (n,) and (n, n).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .. import _checks
from .._jit import kernel

_INF = np.inf


@njit(cache=True)
def _flag_nonfinite(phi, y, bad):
    """Flag batch members whose φ or y is not finite; return how many there are."""
    N, n = phi.shape
    n_bad = 0
    for b in range(N):
        ok = np.isfinite(y[b])
        for i in range(n):
            ok = ok and np.isfinite(phi[b, i])
        bad[b] = not ok
        n_bad += not ok
    return n_bad


#: The most parameters an estimator takes (its state is O(n²) per member).
MAX_PARAMS = 1000

#: What the last update did to each batch member (:attr:`RecursiveLeastSquares.status_view`).
KEPT, ERROR_ONLY, UPDATED, REFUSED = 0, 1, 2, 3


@njit(cache=True)
def _restore(U, D, theta, lam, err, work, b):
    """Put member ``b``'s state back from its copy in ``work[b]`` (see :func:`_ud_update`)."""
    n = D.shape[1]
    err[b] = work[b, 5 + n, 0]
    lam[b] = work[b, 6 + n, 0]
    for j in range(n):
        D[b, j] = work[b, 3, j]
        theta[b, j] = work[b, 4, j]
    for j in range(n):  # U is unit upper triangular: only its strict upper part changes
        for i in range(j):
            U[b, i, j] = work[b, 5 + i, j]


@kernel
def _ud_update(U, D, theta, lam, phi, y, bad, cfg, lower, upper, U_reset, D_reset, err, work,
               status):
    """Bierman U-D update of every batch member not flagged in ``bad``; returns how many
    members' updates were refused.

    A member's update is made only if it leaves a valid state: ε⁰, θ̂ and trace(F) finite,
    every partial sum α_j of Bierman's algorithm and every d_j positive and finite (trace(F) =
    Σ d_j (1 + Σ_i U_ij²) finite with every d_j > 0 finite implies U finite). Otherwise the
    member keeps U, D, θ̂, λ1 and ε⁰ bit for bit: the update runs in place after the member's
    state is copied into its scratch ``work[b]`` (shape (n + 7, n): rows 0–2 the algorithm's
    f = Uᵀφ, v = D f and K = F φ; row 3 D, row 4 θ̂, rows 5 … 5 + n − 1 U, then ε⁰ and λ1 in
    column 0 of rows 5 + n and 6 + n), and the copy is put back if the result is invalid.
    ``status[b]`` records what happened: KEPT (flagged input), ERROR_ONLY (inside the dead
    zone: only ε⁰ changes), UPDATED or REFUSED. With ``cfg[6] > 0`` (all or nothing) one refused
    member puts every member back, so that no member changes. Nothing is allocated.

    cfg = [lam0 (variable-forgetting rate, 0 for constant), dead_zone, trace_min, trace_max,
           reset_threshold, use_bounds, all_or_nothing].
    """
    N, n = theta.shape
    lam0 = cfg[0]
    dead_zone = cfg[1]
    trace_min = cfg[2]
    trace_max = cfg[3]
    reset_threshold = cfg[4]
    use_bounds = cfg[5] > 0.0
    for b in prange(N):
        if bad[b]:
            status[b] = KEPT
            continue
        e = y[b]
        for i in range(n):
            e -= theta[b, i] * phi[b, i]
        if not abs(e) < _INF:
            status[b] = REFUSED
            continue
        lb = lam[b]
        # the state as it was: ε⁰, λ1, D, θ̂, U
        work[b, 5 + n, 0] = err[b]
        work[b, 6 + n, 0] = lb
        err[b] = e
        if dead_zone > 0.0 and abs(e) <= dead_zone:
            status[b] = ERROR_ONLY
            continue
        for j in range(n):
            work[b, 3, j] = D[b, j]
            work[b, 4, j] = theta[b, j]
        for j in range(n):  # the strict upper part of U, all an update changes
            for i in range(j):
                work[b, 5 + i, j] = U[b, i, j]
        for j in range(n):
            s = 0.0
            for i in range(j + 1):
                s += U[b, i, j] * phi[b, i]
            work[b, 0, j] = s  # f = Uᵀφ
            work[b, 1, j] = D[b, j] * s  # v = D f
        alpha = lb + work[b, 1, 0] * work[b, 0, 0]
        D[b, 0] *= lb / alpha
        work[b, 2, 0] = work[b, 1, 0]  # K accumulates F φ
        for j in range(1, n):
            a_prev = alpha
            vj = work[b, 1, j]
            alpha += vj * work[b, 0, j]
            D[b, j] *= a_prev / alpha
            mu = -work[b, 0, j] / a_prev
            for i in range(j):
                uij = U[b, i, j]
                U[b, i, j] = uij + mu * work[b, 2, i]
                work[b, 2, i] += vj * uij
            work[b, 2, j] = vj
        # α_j only grows (it adds d_j f_j² >= 0 to α_0 = λ1 + d_0 f_0² > 0) and a non-finite
        # one stays non-finite, so the last one tells whether all were positive and finite.
        ok = (alpha > 0.0) & (alpha < _INF)
        for i in range(n):
            theta[b, i] += work[b, 2, i] / alpha * e
        # F(t+1) = F'/λ1, then the trace bounds and resetting.
        tr = 0.0
        for j in range(n):
            D[b, j] /= lb
            s = 0.0
            for i in range(j + 1):
                s += U[b, i, j] * U[b, i, j]
            tr += D[b, j] * s
        scale = 1.0
        if tr > trace_max:
            scale = trace_max / tr
        elif tr < trace_min and tr > 0.0:  # (tr = 0: every d_j underflowed, refused below)
            scale = trace_min / tr
        if scale != 1.0:
            for j in range(n):
                D[b, j] *= scale
            tr *= scale
        ok &= tr < _INF
        if tr < reset_threshold:
            for j in range(n):
                D[b, j] = D_reset[j]
                for i in range(n):
                    U[b, i, j] = U_reset[i, j]
        if use_bounds:
            for i in range(n):
                if theta[b, i] < lower[i]:
                    theta[b, i] = lower[i]
                elif theta[b, i] > upper[i]:
                    theta[b, i] = upper[i]
        for j in range(n):
            d = D[b, j]
            ok &= (d > 0.0) & (d < _INF) & (abs(theta[b, j]) < _INF)
        if ok:
            status[b] = UPDATED
            if lam0 > 0.0:
                lam[b] = lam0 * lb + 1.0 - lam0
        else:
            status[b] = REFUSED
            _restore(U, D, theta, lam, err, work, b)
    n_refused = 0
    for b in range(N):
        if status[b] == REFUSED:
            n_refused += 1
    if n_refused > 0 and cfg[6] > 0.0:
        for b in prange(N):
            if status[b] == ERROR_ONLY:
                err[b] = work[b, 5 + n, 0]
            elif status[b] == UPDATED:
                _restore(U, D, theta, lam, err, work, b)
    return n_refused


def ud_factor(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Factor a symmetric positive definite F as ``U diag(D) Uᵀ`` (U unit upper triangular)."""
    P = np.array(F, dtype=float, copy=True)
    n = P.shape[0]
    U = np.eye(n)
    D = np.zeros(n)
    for j in range(n - 1, -1, -1):
        D[j] = P[j, j]
        U[:j, j] = P[:j, j] / D[j]
        P[:j, :j] -= D[j] * np.outer(U[:j, j], U[:j, j])
    return U, D


def as_covariance(name: str, value, n: int) -> np.ndarray:
    """Accept a scalar, a diagonal (n,) or a full (n, n) SPD matrix; return (n, n)."""
    arr = _checks.finite_array(name, value)
    if arr.ndim == 0:
        F = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        F = np.diag(arr)
    elif arr.shape == (n, n):
        F = arr.copy()
    else:
        raise ValueError(f"{name} must be a scalar, shape ({n},) or ({n}, {n}); got {arr.shape}")
    if not np.allclose(F, F.T, rtol=1e-12, atol=0.0):
        raise ValueError(f"{name} must be symmetric")
    with np.errstate(over="ignore"):
        trace = float(np.trace(F))
    if not np.isfinite(trace):
        raise ValueError(f"{name} has a trace beyond the float range (every update would be "
                         "refused); scale the data and F0 as in docs/adaptation.md")
    try:
        np.linalg.cholesky(F)
    except np.linalg.LinAlgError:
        raise ValueError(
            f"{name} must be positive definite; its eigenvalues are {np.linalg.eigvalsh(F)}"
        ) from None
    return F


class RecursiveLeastSquares:
    """Recursive least squares (paper eq. 33) with forgetting, covariance bounds and resetting,
    projection and a dead zone, for one estimator or a batch.

    Parameters
    ----------
    n_params : int
        Number of parameters n.
    theta0 : array_like, optional
        Initial estimate, shape (n,) or (N, n); default zeros.
    f0 : float or array_like, default 1000.0
        Initial covariance (adaptation gain) F0: scalar (F0 = f0·I), diagonal (n,) or full SPD
        (n, n).
    forgetting : float, default 1.0
        Forgetting factor λ1 in (0, 1]; with ``forgetting_rate`` it is the initial λ1(0).
    forgetting_rate : float, optional
        λ0 in (0, 1) for variable forgetting ``λ1(t) = λ0 λ1(t−1) + 1 − λ0``.
    trace_min, trace_max : float, optional
        Bounds on trace(F). ``trace_max`` defaults to trace(F0) when forgetting is used (so the
        gain cannot wind up without excitation) and to no bound otherwise.
    reset_threshold : float, optional
        Reset F to ``reset_covariance`` (default F0) whenever trace(F) falls below this.
    reset_covariance : float or array_like, optional
        The covariance F is reset to.
    bounds : (array_like, array_like), optional
        Lower and upper bounds (n,) for projection of θ̂.
    dead_zone : float, default 0.0
        No adaptation while ``|ε⁰| <= dead_zone``.
    batch : int, optional
        Number N of independent estimators; ``None`` for a single one.
    on_nonfinite : {"raise", "skip"}, default "raise"
        What a non-finite φ or y, or a *refused* update, does: ``"raise"`` raises
        ``ValueError`` and changes no member; ``"skip"`` leaves the affected batch members
        unchanged, updates the rest and counts the skipped samples in :attr:`skipped`. An
        update is refused when, with finite data, it would make θ̂ or F non-finite or F lose
        positive definiteness (some d_j <= 0 or a partial sum α_j <= 0 in the U-D form): data
        far from order one overflow (for example |φ| of 1e152 with f0 = 1000, where φᵀFφ
        reaches the float range). The state is checked after the update, not only the inputs.

    Examples
    --------
    >>> import numpy as np
    >>> rls = RecursiveLeastSquares(2, f0=1e8)
    >>> for x in ([1.0, 0.0], [0.0, 1.0], [1.0, 1.0]):
    ...     _ = rls.update(x, 2.0 * x[0] - 3.0 * x[1])
    >>> np.round(rls.theta, 6)
    array([ 2., -3.])
    """

    def __init__(
        self,
        n_params: int,
        theta0=None,
        f0=1000.0,
        forgetting: float = 1.0,
        *,
        forgetting_rate: float | None = None,
        trace_min: float | None = None,
        trace_max: float | None = None,
        reset_threshold: float | None = None,
        reset_covariance=None,
        bounds=None,
        dead_zone: float = 0.0,
        batch: int | None = None,
        on_nonfinite: str = "raise",
    ):
        n = self.n_params = _checks.integer("n_params", n_params, minimum=1)
        if n > MAX_PARAMS:
            raise ValueError(f"n_params must be <= {MAX_PARAMS} (F alone takes n² numbers per "
                             f"member); got {n}")
        self.batch = _checks.batch("batch", batch)
        N = 1 if self.batch is None else self.batch
        self.forgetting = _checks.in_range("forgetting", forgetting, 0.0, 1.0, low_open=True)
        if forgetting_rate is None:
            self.forgetting_rate = None
        else:
            self.forgetting_rate = _checks.in_range(
                "forgetting_rate", forgetting_rate, 0.0, 1.0, low_open=True, high_open=True
            )
        self.on_nonfinite = _checks.choice("on_nonfinite", on_nonfinite, ("raise", "skip"))
        self._F0 = as_covariance("f0", f0, n)
        forgets = self.forgetting < 1.0 or self.forgetting_rate is not None
        if trace_max is None:
            trace_max = float(np.trace(self._F0)) if forgets else _INF
        else:
            trace_max = _checks.positive("trace_max", trace_max)
        trace_min = 0.0 if trace_min is None else _checks.positive("trace_min", trace_min)
        if trace_min > trace_max:
            raise ValueError(f"trace_min ({trace_min}) must not exceed trace_max ({trace_max})")
        reset_threshold = (
            0.0 if reset_threshold is None else _checks.positive("reset_threshold", reset_threshold)
        )
        F_reset = self._F0 if reset_covariance is None else as_covariance(
            "reset_covariance", reset_covariance, n
        )
        if reset_threshold > 0.0 and np.trace(F_reset) <= reset_threshold:
            raise ValueError(
                f"reset_covariance has trace {np.trace(F_reset):g} <= reset_threshold "
                f"{reset_threshold:g}: it would be reset at every step"
            )
        self._U_reset, self._D_reset = ud_factor(F_reset)
        if bounds is None:
            self._lower = np.full(n, -_INF)
            self._upper = np.full(n, _INF)
            use_bounds = 0.0
        else:
            self._lower, self._upper = _checks.bounds("bounds", bounds, n)
            use_bounds = 1.0
        dead_zone = _checks.nonnegative("dead_zone", dead_zone)
        self._cfg = np.array([
            0.0 if self.forgetting_rate is None else self.forgetting_rate,
            dead_zone, trace_min, trace_max, reset_threshold, use_bounds,
            1.0 if self.on_nonfinite == "raise" else 0.0,
        ])
        if theta0 is None:
            self._theta0 = np.zeros((N, n))
        else:
            t0 = _checks.finite_array("theta0", theta0)
            if t0.shape not in ((n,), (N, n)):
                raise ValueError(f"theta0 must have shape ({n},) or ({N}, {n}); got {t0.shape}")
            self._theta0 = np.broadcast_to(t0, (N, n)).copy()
        if use_bounds and np.any((self._theta0 < self._lower) | (self._theta0 > self._upper)):
            raise ValueError("theta0 must lie within bounds")
        self._work = np.empty((N, n + 7, n))  # the kernel's scratch: a copy of each state
        self._bad = np.zeros(N, dtype=np.bool_)
        self._status = np.zeros(N, dtype=np.int8)
        self._status_ro = self._status.view()
        self._status_ro.flags.writeable = False
        self._kernel = _ud_update.pick(N)
        self.reset()

    # -- state ---------------------------------------------------------------------------------
    def reset(self) -> None:
        """Return to the initial estimate θ0 and covariance F0."""
        N, n = self._theta0.shape
        U0, D0 = ud_factor(self._F0)
        self._theta = self._theta0.copy()
        self._U = np.broadcast_to(U0, (N, n, n)).copy()
        self._D = np.broadcast_to(D0, (N, n)).copy()
        self._lam = np.full(N, self.forgetting)
        self._err = np.zeros(N)
        self._theta_ro, self._err_ro = self._theta.view(), self._err.view()
        self._theta_ro.flags.writeable = False
        self._err_ro.flags.writeable = False
        self._status[:] = KEPT
        self.skipped = np.zeros(N, dtype=np.int64)
        self.n_updates = 0

    def reset_covariance(self, F=None) -> None:
        """Reset F (all members) to ``F`` (default F0), keeping the estimate."""
        F = self._F0 if F is None else as_covariance("F", F, self.n_params)
        U, D = ud_factor(F)
        self._U[:] = U
        self._D[:] = D

    def _out(self, a):
        return a[0].copy() if self.batch is None else a.copy()

    @property
    def theta(self) -> np.ndarray:
        """Current estimate θ̂, shape (n,) or (N, n)."""
        return self._out(self._theta)

    @property
    def covariance(self) -> np.ndarray:
        """Current F = U D Uᵀ, shape (n, n) or (N, n, n)."""
        F = np.einsum("bij,bj,bkj->bik", self._U, self._D, self._U)
        return F[0] if self.batch is None else F

    @property
    def forgetting_factor(self) -> np.ndarray | float:
        """Current λ1 (changes over time with variable forgetting)."""
        return float(self._lam[0]) if self.batch is None else self._lam.copy()

    @property
    def prediction_error(self) -> np.ndarray | float:
        """The a-priori error ε⁰ of the last update (eq. 21)."""
        return float(self._err[0]) if self.batch is None else self._err.copy()

    # -- update --------------------------------------------------------------------------------
    def _inputs(self, phi, y):
        n = self.n_params
        phi = _checks.float_array("phi", phi)
        y = _checks.float_array("y", y)
        if self.batch is None:
            if phi.shape != (n,):
                raise ValueError(f"phi must have shape ({n},); got {phi.shape}")
            if y.shape != ():
                raise ValueError(f"y must be a scalar; got shape {y.shape}")
            return phi.reshape(1, n), y.reshape(1)
        N = self.batch
        if phi.shape != (N, n):
            raise ValueError(f"phi must have shape ({N}, {n}); got {phi.shape}")
        if y.shape != (N,):
            raise ValueError(f"y must have shape ({N},); got {y.shape}")
        return phi, y

    def advance(self, phi: np.ndarray, y: np.ndarray) -> None:
        """The batch update without shape checks, for controllers that own the arrays.

        ``phi`` (N, n) and ``y`` (N,) must be C-contiguous float64; non-finite members and
        refused updates are handled as in :meth:`update`, and :attr:`status_view` says what
        happened to each member.
        """
        n_bad = _flag_nonfinite(phi, y, self._bad)
        if n_bad and self.on_nonfinite == "raise":
            raise ValueError(self._message("non-finite regressor phi or measurement y", self._bad,
                                           "the estimator state is unchanged"))
        n_refused = self._kernel(self._U, self._D, self._theta, self._lam, phi, y, self._bad,
                                 self._cfg, self._lower, self._upper, self._U_reset,
                                 self._D_reset, self._err, self._work, self._status)
        if n_refused:
            refused = self._status == REFUSED
            if self.on_nonfinite == "raise":
                big = max(float(np.max(np.abs(phi[refused]))), float(np.max(np.abs(y[refused]))))
                raise ValueError(self._message(
                    "update refused", refused,
                    "it would make the estimate or the covariance F non-finite, or F not "
                    f"positive definite (phi and y up to {big:.3g} in magnitude, trace(F0) = "
                    f"{np.trace(self._F0):.3g} from f0, forgetting {self.forgetting:.3g}; scale "
                    "regressors and outputs to order one and f0 to about 1/|phi|^2, see "
                    "docs/adaptation.md); the estimator state is kept as before the update"))
            self.skipped[refused] += 1
        if n_bad:
            self.skipped[self._bad] += 1
        self.n_updates += 1

    def _message(self, what: str, members: np.ndarray, consequence: str) -> str:
        if self.batch is None:
            return f"{what}: {consequence}"
        return f"{what} for batch members {np.flatnonzero(members).tolist()[:10]}: {consequence}"

    @property
    def status_view(self) -> np.ndarray:
        """What the last update did to each member, (N,) int8, read-only view: :data:`KEPT`
        (non-finite data, skipped), :data:`ERROR_ONLY` (inside the dead zone: only ε⁰
        changed), :data:`UPDATED` or :data:`REFUSED` (the update would have left an invalid
        state, so none was made)."""
        return self._status_ro

    @property
    def theta_view(self) -> np.ndarray:
        """θ̂ of every member, (N, n) (N = 1 for ``batch=None``), as a read-only view that
        follows the estimator without copying (for controllers that read it every sample)."""
        return self._theta_ro

    @property
    def prediction_error_view(self) -> np.ndarray:
        """The a-priori error ε⁰ of the last update of every member, (N,), read-only view."""
        return self._err_ro

    @property
    def factors(self) -> tuple[np.ndarray, np.ndarray]:
        """The U-D factors (views, do not modify): U (N, n, n) unit upper triangular, D (N, n)."""
        return self._U, self._D

    def update(self, phi, y) -> np.ndarray:
        """One step of eq. 33 with regressor ``phi`` = φ(t) and measurement ``y`` = y(t+1).

        Returns the new estimate θ̂(t+1) (a copy).

        Raises
        ------
        ValueError
            On wrong shapes, or (``on_nonfinite="raise"``) a non-finite φ or y, or finite data
            whose update would leave θ̂ or F non-finite or F not positive definite (data far
            from order one: an overflow); the state of every member is then unchanged.
        """
        phi, y = self._inputs(phi, y)
        self.advance(np.ascontiguousarray(phi), np.ascontiguousarray(y))
        return self._out(self._theta)
