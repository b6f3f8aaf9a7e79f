"""The closed-loop engine: a fixed-step discrete loop of our own, batch axis throughout.

At every sample k (t = k·dt) the engine

1. reads the plant output and adds the output load disturbance: ``y(k)``;
2. adds white measurement noise: ``y_meas(k)``;
3. asks the controller for ``u = controller.step(r(k), y_meas(k))``;
4. passes ``u`` through the actuator (position limits, then rate limit) and tells the controller
   what was applied (``controller.applied(u)``, if it has that method);
5. advances the plant over [t, t + dt] with ``u + d_in(k)`` held (zero-order hold).

A single run is a batch of one. The plant and the controller are built for the run's batch
(``batch=`` at construction; ``simulate`` checks that they agree). Reference, disturbances and
noise are generated before the loop, so the loop itself does only the per-sample work. A
non-finite output or control signal stops the run with a :class:`SimulationError` naming the
sample, the time and the batch members.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import _checks
from .._checks import SimulationError
from .metrics import step_metrics
from .plants import Plant, as_plant


@dataclass(frozen=True)
class Disturbance:
    """Load disturbances: ``input`` is added to the plant input, ``output`` to its output.

    Each is a number, a function of t (returning a number or an (N,) array), or an array over
    the samples (shape (n,) or (n, N)).
    """

    input: object = None
    output: object = None


#: The longest run :func:`simulate` accepts, in samples (its arrays are (samples, batch)).
MAX_SAMPLES = 10**8


def step_at(t0: float, size: float = 1.0) -> Callable[[np.ndarray], np.ndarray]:
    """A step of ``size`` at ``t0``, vectorised over t (for references and disturbances)."""
    t0 = _checks.real("t0", t0)
    size = _checks.real("size", size)
    return lambda t: np.where(np.asarray(t) >= t0, size, 0.0)


class Actuator:
    """Position limits ``limits = (low, high)`` and a rate limit (units per second)."""

    def __init__(self, limits=None, rate_limit: float | None = None):
        self.limits = _checks.limits("limits", limits)
        self.rate = math.inf if rate_limit is None else _checks.positive("rate_limit", rate_limit)
        self.active = any(math.isfinite(v) for v in (*self.limits, self.rate))

    def apply(self, u: np.ndarray, u_prev: np.ndarray, dt: float) -> np.ndarray:
        """The actuator output for the command ``u`` after ``u_prev``."""
        if not self.active:
            return u
        if math.isfinite(self.rate):
            step = self.rate * dt
            u = np.clip(u, u_prev - step, u_prev + step)
        return np.clip(u, *self.limits)


#: The largest magnitude a reference or disturbance sample may have: beyond it a controller's
#: products (a gain times the signal, the estimator's φᵀFφ) leave the floating-point range
#: within a sample or two.
MAX_SIGNAL = 1e100


def _series(name: str, spec, t: np.ndarray, N: int) -> np.ndarray:
    """Evaluate a signal spec on the time grid as an (n, N) array."""
    n = t.size
    if spec is None:
        return np.zeros((n, N))
    if callable(spec):
        v = _vectorised(spec, t)
        if v is None or v.shape not in ((n,), (n, N)):
            v = np.array([_sample(name, spec(float(tk)), N) for tk in t])
    else:
        v = _checks.float_array(name, spec)
    if v.ndim == 0:
        v = np.full(n, float(v))
    if v.shape == (n,):
        v = np.repeat(v[:, None], N, axis=1)
    if v.shape != (n, N):
        raise ValueError(f"{name} must give one value per sample ({n},) or ({n}, {N}); got shape "
                         f"{v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite")
    if v.size and np.max(np.abs(v)) > MAX_SIGNAL:
        raise ValueError(f"{name} must lie within ±{MAX_SIGNAL:g} (signals of order one: "
                         f"docs/adaptation.md); got values up to {np.max(np.abs(v)):g}")
    return v


def _sample(name: str, value, N: int) -> np.ndarray:
    """One sample of a signal function: a number or an (N,) array."""
    v = _checks.float_array(f"{name}(t)", value)
    if v.shape not in ((), (N,)):
        raise ValueError(f"{name}(t) must return a number or an ({N},) array; got shape "
                         f"{v.shape}")
    return np.broadcast_to(v, (N,))


def _vectorised(spec, t: np.ndarray) -> np.ndarray | None:
    """``spec(t)`` on the whole grid, or None if ``spec`` only takes one time at a time (such a
    function raises TypeError or ValueError on an array: ``math.sin(t)``, ``1 if t > 5 else
    0``); any other error is the user's and propagates."""
    try:
        return np.asarray(spec(t), dtype=float)
    except (TypeError, ValueError, OverflowError):
        return None


@dataclass
class SimulationResult:
    """Time series of a run (axis 0 is time; a batch adds axis 1) and its metrics.

    Attributes
    ----------
    t : (n,) sample times
    r, y, y_meas, u : reference, process output (with output disturbance), measured output and
        applied input
    ym, dhat : internal-model output and the feedback signal d̂ = y − ym (IMC and AIMC)
    lam, theta, status : the filter time constant λ, the estimate θ̂ and the supervisor's
        status code (AIMC; :data:`aimc.controllers.aimc.STATUS`); θ̂ of an :class:`~aimc.MRAC`
    signals : dict of every signal the controller logged (a controller of your own included)
    metrics : dict of the metrics in :mod:`aimc.sim.metrics` (floats, or (N,) arrays for a batch)

    A signal the controller does not log is ``None``.
    """

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    u: np.ndarray
    signals: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    ym: np.ndarray | None = None
    dhat: np.ndarray | None = None
    lam: np.ndarray | None = None
    theta: np.ndarray | None = None
    status: np.ndarray | None = None

    def __post_init__(self):
        for name in ("ym", "dhat", "lam", "theta", "status"):
            if getattr(self, name) is None and name in self.signals:
                setattr(self, name, self.signals[name])

    def plot(self, ax=None, *, members: int = 10):
        """Reference, output and input against time as a matplotlib Figure
        (:func:`aimc.sim.result_plot.plot`)."""
        from .result_plot import plot

        return plot(self, ax, members=members)

    def to_pandas(self):
        """One row per sample (a batch in long format with a ``member`` column) as a pandas
        DataFrame (:func:`aimc.sim.result_plot.to_pandas`; needs ``aimc[pandas]``)."""
        from .result_plot import to_pandas

        return to_pandas(self)


def simulate(
    plant,
    controller,
    t_final: float,
    dt: float,
    reference=1.0,
    disturbance: Disturbance | dict | None = None,
    noise=None,
    seed: int | Sequence[int] | None = None,
    *,
    batch: int | None = None,
    limits=None,
    rate_limit: float | None = None,
) -> SimulationResult:
    """Run ``controller`` against ``plant`` from t = 0 to ``t_final`` in steps of ``dt``.

    Parameters
    ----------
    plant : FOPTD, SOPTD, DelayedTF, ARX, python-control system or plant object
        See :func:`aimc.sim.plants.as_plant`. Time-varying FOPTD/SOPTD parameters act as drift.
        A plant object must be built for the run's batch.
    controller : object with ``reset()`` and ``step(r, y)``
        ``PID``, ``IMC``, ``AIMC``, ``MRAC`` (built with the run's ``batch``) or your own; its
        ``dt`` (if any) must equal ``dt``.
    t_final, dt : float
        Length of the run and sample time (s, > 0).
    reference : number, callable of t, or array over the samples
        Finite, within ±:data:`MAX_SIGNAL` (as are the disturbances).
    disturbance : Disturbance or dict with keys ``input``/``output``
    noise : float or (N,) array
        Standard deviation of white Gaussian measurement noise.
    seed : int or sequence of int
        Member i draws its noise from ``numpy.random.default_rng(seed + i)`` (or ``seed[i]``),
        so member i of a batch equals a single run with that seed.
    batch : int, optional
        Number of members N (default: ``len(seed)`` for a sequence, else the controller's
        ``batch``, else a single run).
    limits, rate_limit
        Actuator position limits (low, high) and rate limit (units/s).

    Returns
    -------
    SimulationResult
    """
    t_final = _checks.positive("t_final", t_final)
    dt = _checks.positive("dt", dt)
    _checks.has_methods("controller", controller, ("reset", "step"),
                        "a controller with reset() and step(r, y) (PID, IMC, AIMC, MRAC or your "
                        "own)")
    if plant is None:
        raise TypeError("plant must be an FOPTD, SOPTD, DelayedTF, ARX, python-control system or "
                        "an object with reset/output/step; got None")
    samples = t_final / dt
    if not samples <= MAX_SAMPLES:
        raise ValueError(f"t_final / dt = {samples:.3g} samples (t_final={t_final:g} s, "
                         f"dt={dt:g} s) exceeds the limit of {MAX_SAMPLES:.0e}; use a shorter "
                         "run or a longer dt")
    c_dt = getattr(controller, "dt", None)
    if c_dt is not None and not math.isclose(c_dt, dt, rel_tol=1e-9):
        raise ValueError(f"the controller's dt={c_dt} differs from the simulation's dt={dt}")
    batch, seeds = _run_batch(batch, seed, controller)
    N = 1 if batch is None else batch
    t = np.arange(round(t_final / dt) + 1) * dt
    disturbance = _disturbance(disturbance)
    r = _series("reference", reference, t, N)
    d_in = _series("disturbance.input", disturbance.input, t, N)
    d_out = _series("disturbance.output", disturbance.output, t, N)
    v = _noise(noise, seeds, t.size, N)
    plant = _engine_plant(as_plant(plant, dt, batch), dt, batch)
    controller.reset()
    Y, U, signals = _loop(plant, controller, batch, dt, t, r, d_in, d_out, v,
                          Actuator(limits, rate_limit))
    metrics = step_metrics(t, r, Y, U)
    y_meas = Y + v
    if batch is None:
        r, Y, y_meas, U = r[:, 0], Y[:, 0], y_meas[:, 0], U[:, 0]
        signals = {k: (s[:, 0] if s.ndim >= 2 and s.shape[1] == 1 else s)
                   for k, s in signals.items()}
        metrics = {k: (bool(m[0]) if m.dtype == bool else float(m[0])) for k, m in metrics.items()}
    metrics.update(getattr(controller, "summary", dict)())
    return SimulationResult(t=t, r=r, y=Y, y_meas=y_meas, u=U, signals=signals, metrics=metrics)


def _run_batch(batch, seed, controller) -> tuple[int | None, list]:
    """The run's batch (``None`` for a single run) and the noise seed of every member."""
    seeds = None
    if isinstance(seed, bool) or not (seed is None or isinstance(seed, int | np.integer)
                                      or _int_sequence(seed)):
        raise TypeError(f"seed must be an int, a sequence of ints or None; got {seed!r}")
    if seed is not None and not isinstance(seed, int | np.integer):
        seeds = [int(s) for s in seed]
        if not seeds:
            raise ValueError("seed must hold one seed per member; got an empty sequence")
        if batch is not None and batch != len(seeds):
            raise ValueError(f"batch={batch} but {len(seeds)} seeds were given")
        batch = len(seeds)
    own = getattr(controller, "batch", batch)
    batch = own if batch is None else _checks.integer("batch", batch, minimum=1)
    if own != batch and hasattr(controller, "batch"):
        source = f" (one member per seed: len(seed) = {len(seeds)})" if seeds else ""
        raise ValueError(f"the controller was built with batch={own}, the run has batch={batch}"
                         f"{source}: build the controller with the run's batch")
    N = 1 if batch is None else batch
    if seeds is None:
        seeds = [None] * N if seed is None else [int(seed) + i for i in range(N)]
    return batch, seeds


def _int_sequence(value) -> bool:
    if isinstance(value, str | bytes):
        return False
    try:
        return all(isinstance(s, int | np.integer) and not isinstance(s, bool) for s in value)
    except TypeError:
        return False


def _disturbance(disturbance) -> Disturbance:
    if disturbance is not None and not isinstance(disturbance, dict | Disturbance):
        raise TypeError("disturbance must be a Disturbance, a dict with keys 'input'/'output' or "
                        f"None; got {disturbance!r}")
    if isinstance(disturbance, dict):
        unknown = set(disturbance) - {"input", "output"}
        if unknown:
            raise ValueError(f"disturbance keys must be 'input' and 'output'; got {unknown}")
        return Disturbance(**disturbance)
    return disturbance or Disturbance()


def _noise(noise, seeds: list, n: int, N: int) -> np.ndarray:
    """White measurement noise (n, N), member i drawn with ``seeds[i]``."""
    if noise is None:
        return np.zeros((n, N))
    sigma = _checks.finite_array("noise", noise)
    if sigma.shape not in ((), (N,)):
        raise ValueError(f"noise must be a number or have shape ({N},) (one standard deviation "
                         f"per member); got shape {sigma.shape}")
    sigma = np.broadcast_to(sigma, (N,))
    if np.any(sigma < 0):
        raise ValueError(f"noise must be >= 0; got {noise}")
    return np.stack([np.random.default_rng(s).standard_normal(n) for s in seeds], axis=1) * sigma


class _ForeignPlant(Plant):
    """A plant object of the user's own (``reset``/``output``/``step``) behind the hot path."""

    def __init__(self, plant, dt, batch):
        super().__init__(dt, batch)
        self.plant = plant

    def _allocate(self, N):
        self.plant.reset()

    def observe(self):
        return np.asarray(self.plant.output(), dtype=float).reshape(self.size)

    def advance(self, u, t):
        self.plant.step(float(u[0]) if self.batch is None else u, t)


def _engine_plant(plant, dt, batch) -> Plant:
    """The plant, checked against the run's batch, reset."""
    if not isinstance(plant, Plant):
        plant = _ForeignPlant(plant, dt, batch)
    elif plant.batch != batch:
        raise ValueError(f"the plant was built with batch={plant.batch}, the run has "
                         f"batch={batch}: build it with the run's batch")
    plant.reset()
    return plant


def _controller_step(controller, batch):
    """The controller's unchecked step on (N,) arrays: its ``advance`` if it is one of ours,
    else its public ``step`` with the output checked."""
    if hasattr(controller, "advance") and hasattr(controller, "batch"):
        return controller.advance
    N = 1 if batch is None else batch

    def advance(rk, yk):
        if batch is None:
            return np.asarray(controller.step(float(rk[0]), float(yk[0])), dtype=float).reshape(1)
        return np.asarray(controller.step(rk, yk), dtype=float).reshape(N)
    return advance


def _loop(plant: Plant, controller, batch, dt, t, r, d_in, d_out, v, actuator: Actuator):
    """The per-sample loop of the module docstring: output Y (n, N), applied input U (n, N) and
    the controller's logged signals."""
    n, N = r.shape
    advance = _controller_step(controller, batch)
    applied = getattr(controller, "applied", None)
    has_d_out, has_d_in, has_noise = d_out.any(), d_in.any(), v.any()
    Y, U = np.empty((n, N)), np.empty((n, N))
    records: list[tuple[str, np.ndarray, np.ndarray]] = []
    u_prev = np.zeros(N)
    for k in range(n):
        y = plant.observe()
        if has_d_out:
            y = y + d_out[k]
        ym = y + v[k] if has_noise else y
        if not _all_finite(ym):
            _fail("plant output", k, t[k], ym)
        Y[k] = y
        u = advance(r[k], ym)
        if not _all_finite(u):
            _fail("controller output", k, t[k], u)
        if actuator.active:
            u = actuator.apply(u, u_prev, dt)
            if applied is not None:
                applied(u)
        U[k] = u
        if k == 0:
            log = getattr(controller, "log", None) or {}
            records = [(name, np.empty((n, *np.shape(val))), val) for name, val in log.items()]
        for _, buf, val in records:
            buf[k] = val
        plant.advance(u + d_in[k] if has_d_in else u, t[k])
        u_prev = U[k]
    return Y, U, {name: buf for name, buf, _ in records}


def _all_finite(x: np.ndarray) -> bool:
    return math.isfinite(x[0]) if x.size == 1 else bool(np.isfinite(x).all())


def _fail(what: str, k: int, t: float, x: np.ndarray):
    members = np.flatnonzero(~np.isfinite(x)).tolist()
    raise SimulationError(
        f"{what} became non-finite at sample {k} (t = {t:g} s) for batch members "
        f"{members[:10]}", step=k, time=float(t), members=members,
    )
