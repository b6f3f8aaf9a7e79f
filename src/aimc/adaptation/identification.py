"""Online identification of ARX models (the paper's adjustable internal model, eqs. 18–20).

:class:`ARXEstimator` builds the regressor ``φ(k−1) = [−y(k−1) … −y(k−na), u(k−nk) …
u(k−nk−nb+1)]`` from the stream of inputs and outputs and feeds it to
:class:`~aimc.adaptation.rls.RecursiveLeastSquares`. :class:`InstrumentalVariableARX` is the
recursive instrumental-variable estimator with an auxiliary model, which stays consistent when
the output is measured with noise (plain least squares is then biased: the equation error
``A(q⁻¹) v`` is correlated with the regressor).

Calling convention, for both: ``update(u, y)`` takes ``u = u(k−1)``, the input applied over the
last sample interval, and ``y = y(k)``, the output measured now — the order in which a control
loop sees them. Values before the first call are taken as zero (the process starts at rest); to
record a non-zero initial output y(0), start with ``update(0.0, y0)`` (its regressor is zero, so
it carries no information and only fills the history).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from ..models.arx import ARX
from ..models.process import MAX_DELAY_SAMPLES
from .rls import MAX_PARAMS, RecursiveLeastSquares, as_covariance


class _Regressor:
    """Past outputs and inputs of one or N ARX streams, and the regressor built from them."""

    def __init__(self, na: int, nb: int, nk: int, N: int):
        self.na, self.nb, self.nk = na, nb, nk
        self.y_past = np.zeros((N, na))
        self.u_past = np.zeros((N, nk + nb - 1))  # u(k-1), u(k-2), …

    def regressor(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The input history with u(k−1) added, and φ(k−1) (shape (N, na + nb)); nothing is
        recorded until :meth:`record`."""
        u_past = np.concatenate([u[:, None], self.u_past[:, :-1]], axis=1)
        phi = np.concatenate([-self.y_past, u_past[:, self.nk - 1: self.nk - 1 + self.nb]],
                             axis=1)
        return u_past, phi

    def record(self, u_past: np.ndarray, y: np.ndarray) -> None:
        """Record the input history from :meth:`regressor` and y(k)."""
        self.u_past = u_past
        if self.na:
            self.y_past[:, 1:] = self.y_past[:, :-1]
            self.y_past[:, 0] = y


def _structure(na, nb, nk, dt):
    na = _checks.integer("na", na, minimum=0)
    nb = _checks.integer("nb", nb, minimum=1)
    nk = _checks.integer("nk", nk, minimum=1)
    if na + nb > MAX_PARAMS:
        raise ValueError(f"na + nb must be <= {MAX_PARAMS}; got na={na}, nb={nb}")
    if nk > MAX_DELAY_SAMPLES:
        raise ValueError(f"nk must be <= {MAX_DELAY_SAMPLES} samples; got {nk}")
    return na, nb, nk, _checks.positive("dt", dt)


class ARXEstimator:
    """Recursive least-squares identification of ``A(q⁻¹) y = q^(-nk) B(q⁻¹) u``.

    Parameters
    ----------
    na, nb : int
        Numbers of a- and b-coefficients (na >= 0, nb >= 1).
    nk : int, default 1
        Input delay in samples (>= 1: a sampled process has no direct feed-through).
    dt : float, default 1.0
        Sample time (s) of the identified model.
    batch : int, optional
        Identify N independent streams at once (inputs of shape (N,)).
    **rls_options
        Passed to :class:`~aimc.adaptation.rls.RecursiveLeastSquares` (``theta0``, ``f0``,
        ``forgetting``, ``forgetting_rate``, ``trace_min``, ``trace_max``, ``bounds``,
        ``dead_zone``, ``on_nonfinite`` …).

    Examples
    --------
    >>> import numpy as np
    >>> from aimc import ARX
    >>> true = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)
    >>> u = np.sign(np.sin(np.arange(40)))
    >>> y = true.simulate(u)
    >>> est = ARXEstimator(2, 2, 1, f0=1e8)
    >>> for k in range(1, 40):
    ...     _ = est.update(u[k - 1], y[k])
    >>> np.round(est.theta, 6)
    array([ 1.5,  0.6,  2. , -1.4])
    """

    def __init__(self, na: int, nb: int, nk: int = 1, dt: float = 1.0, *,
                 batch: int | None = None, **rls_options):
        self.na, self.nb, self.nk, self.dt = _structure(na, nb, nk, dt)
        self.rls = RecursiveLeastSquares(self.na + self.nb, batch=batch, **rls_options)
        self.batch = self.rls.batch
        self._N = 1 if self.batch is None else self.batch
        self._reg = _Regressor(self.na, self.nb, self.nk, self._N)

    def reset(self) -> None:
        """Forget the data: initial estimate and covariance, zero history."""
        self.rls.reset()
        self._reg = _Regressor(self.na, self.nb, self.nk, self._N)

    @property
    def theta(self) -> np.ndarray:
        """θ̂ = [â1 … â_na, b̂1 … b̂_nb], shape (na+nb,) or (N, na+nb)."""
        return self.rls.theta

    @property
    def covariance(self) -> np.ndarray:
        """The adaptation gain F."""
        return self.rls.covariance

    @property
    def prediction_error(self):
        """A-priori error ε⁰ of the last update (eq. 21)."""
        return self.rls.prediction_error

    def _pair(self, u, y):
        u = _checks.float_array("u", u)
        y = _checks.float_array("y", y)
        shape = () if self.batch is None else (self.batch,)
        for name, v in (("u", u), ("y", y)):
            if v.shape != shape:
                raise ValueError(f"{name} must have shape {shape}; got {v.shape}")
        if self.rls.on_nonfinite == "raise" and not (np.all(np.isfinite(u))
                                                     and np.all(np.isfinite(y))):
            raise ValueError("non-finite u or y: the estimator state is unchanged")
        return u.reshape(self._N), y.reshape(self._N)

    def update(self, u, y) -> np.ndarray:
        """Record ``u = u(k−1)`` and ``y = y(k)`` and update the estimate; returns θ̂(k).

        Raises
        ------
        ValueError
            (``on_nonfinite="raise"``) for a non-finite u or y, or an update the estimator
            refuses (finite data that would overflow its state: see
            :class:`~aimc.adaptation.rls.RecursiveLeastSquares`); nothing is recorded then, the
            history included. With ``"skip"`` the sample enters the history and the affected
            members are counted in ``rls.skipped``.
        """
        u, y = self._pair(u, y)
        u_past, phi = self._reg.regressor(u)
        try:
            theta = self.rls.update(phi if self.batch else phi[0], y if self.batch else y[0])
        except ValueError as exc:  # say which of the caller's arguments fed the regressor
            raise ValueError(f"with u = u(k−1) and y = y(k) up to "
                             f"{max(np.max(np.abs(u)), np.max(np.abs(y))):.3g}: {exc}") from None
        self._reg.record(u_past, y)
        return theta

    def model(self, member: int | None = None) -> ARX:
        """The current estimate as an :class:`~aimc.ARX` model (``member`` for a batch)."""
        theta = self.rls.theta
        if self.batch is not None:
            if member is None:
                raise ValueError("member must be given for a batch estimator (0 … N-1)")
            theta = theta[_checks.integer("member", member, minimum=0)]
        return ARX.from_theta(theta, self.na, self.nb, self.nk, self.dt)

    def tf(self, member: int | None = None):
        """The current estimate as a discrete python-control ``TransferFunction``."""
        return self.model(member).to_tf()


class InstrumentalVariableARX:
    """Recursive instrumental variables with an auxiliary model (IVAM; Young 1970, Ljung §10).

    The instrument replaces the measured outputs in the regressor by those of an auxiliary model
    driven by the same input, ``x(k) = −Σ â_i x(k−i) + Σ b̂_j u(k−nk−j+1)``, using the current
    estimate. It is correlated with the regressor but not with output noise, so the estimate is
    consistent under white or coloured measurement noise where least squares is biased::

        ε⁰ = y(k) − θ̂ᵀ φ,   L = F ξ / (λ + φᵀ F ξ),   θ̂ += L ε⁰,   F = (F − L φᵀ F)/λ

    F is not symmetric in this algorithm. The first ``n_init`` samples run ordinary least
    squares (ξ = φ) so the auxiliary model starts from a sensible estimate; afterwards the
    auxiliary model takes the current estimate whenever its A polynomial is stable (otherwise it
    keeps the last stable one).

    Parameters
    ----------
    na, nb, nk, dt
        Model structure as in :class:`ARXEstimator`.
    f0 : float or array_like, default 1000.0
        Initial gain F0 (scalar, diagonal or SPD matrix).
    forgetting : float, default 1.0
        Forgetting factor λ in (0, 1].
    n_init : int, optional
        Least-squares start-up samples; default ``10·(na + nb)``.
    theta0 : array_like, optional
        Initial estimate.
    """

    def __init__(self, na: int, nb: int, nk: int = 1, dt: float = 1.0, *, f0=1000.0,
                 forgetting: float = 1.0, n_init: int | None = None, theta0=None):
        self.na, self.nb, self.nk, self.dt = _structure(na, nb, nk, dt)
        n = self.na + self.nb
        self._F0 = as_covariance("f0", f0, n)
        self.forgetting = _checks.in_range("forgetting", forgetting, 0.0, 1.0, low_open=True)
        self.n_init = 10 * n if n_init is None else _checks.integer("n_init", n_init, minimum=0)
        self._theta0 = np.zeros(n) if theta0 is None else _checks.finite_array("theta0", theta0)
        if self._theta0.shape != (n,):
            raise ValueError(f"theta0 must have shape ({n},); got {self._theta0.shape}")
        self.reset()

    def reset(self) -> None:
        """Initial estimate and gain, zero history."""
        self._theta = self._theta0.copy()
        self._aux = self._theta0.copy()
        self._F = self._F0.copy()
        self._reg = _Regressor(self.na, self.nb, self.nk, 1)
        self._x_past = np.zeros(self.na)  # auxiliary-model outputs x(k-1), …
        self.n_updates = 0
        self.prediction_error = 0.0

    @property
    def theta(self) -> np.ndarray:
        """θ̂ = [â1 … â_na, b̂1 … b̂_nb]."""
        return self._theta.copy()

    @property
    def covariance(self) -> np.ndarray:
        """The (non-symmetric) gain matrix F."""
        return self._F.copy()

    def update(self, u, y) -> np.ndarray:
        """Record ``u = u(k−1)``, ``y = y(k)`` and update; returns θ̂(k).

        Raises
        ------
        ValueError
            For a non-finite u or y, or finite data whose update would leave θ̂, F or the
            auxiliary model's output non-finite (data far from order one: an overflow). The
            estimator is then exactly as before the call, its history included.
        """
        u = _checks.real("u", u)
        y = _checks.real("y", y)
        u_past, phi = self._reg.regressor(np.array([u]))
        phi = phi[0]
        xi_u = phi[self.na:]
        xi = np.concatenate([-self._x_past, xi_u]) if self.n_updates >= self.n_init else phi
        lam = self.forgetting
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            Fxi = self._F @ xi
            denom = lam + phi @ Fxi
            L = Fxi / denom
            e = y - self._theta @ phi
            theta = self._theta + L * e
            F = (self._F - np.outer(L, phi @ self._F)) / lam
        valid = (math.isfinite(e) and math.isfinite(denom) and denom != 0.0
                 and np.all(np.isfinite(theta)) and np.all(np.isfinite(F)))
        if valid:
            # The auxiliary model follows the estimate while its A stays stable.
            a = theta[: self.na]
            stable = self.na == 0 or np.all(np.abs(np.roots(np.concatenate([[1.0], a]))) < 1.0)
            aux = theta if stable else self._aux
            with np.errstate(over="ignore", invalid="ignore"):
                x = -aux[: self.na] @ self._x_past + aux[self.na:] @ xi_u
            valid = math.isfinite(x)
        if not valid:
            raise ValueError(
                f"update refused (u={u:.3g}, y={y:.3g}, trace(F0) = {np.trace(self._F0):.3g} "
                f"from f0, forgetting {self.forgetting:.3g}): it would make the estimate, the "
                "gain F or the auxiliary model's output non-finite; scale inputs and outputs to "
                "order one (see docs/adaptation.md); the estimator state is kept as before the "
                "update")
        self._theta, self._F, self._aux = theta, F, aux.copy()
        if self.na:
            self._x_past[1:] = self._x_past[:-1]
            self._x_past[0] = x
        self._reg.record(u_past, np.array([y]))
        self.prediction_error = float(e)
        self.n_updates += 1
        return self._theta.copy()

    def model(self) -> ARX:
        """The current estimate as an :class:`~aimc.ARX` model."""
        return ARX.from_theta(self._theta, self.na, self.nb, self.nk, self.dt)

    def tf(self):
        """The current estimate as a discrete python-control ``TransferFunction``."""
        return self.model().to_tf()
