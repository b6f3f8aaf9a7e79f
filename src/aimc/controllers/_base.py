"""What every controller shares: the batch fixed at construction, checked and unchecked steps.

Every controller (and every other online element of the toolkit) has one shape: ``dt`` and
``batch`` are fixed when it is built, ``reset()`` returns it to rest, and one call per sample
advances it. ``batch=None`` is a single controller that takes and returns floats; ``batch=N``
runs N independent members on (N,) arrays.

``step(r, y)`` checks its inputs; ``advance(r, y)`` is the unchecked hot-path step that the
simulation engine and the autopilot call: it takes C-contiguous (N,) float64 arrays (N = 1 for
``batch=None``) and returns an internal buffer, valid until the next call.
"""

from __future__ import annotations

import numpy as np

from .. import _checks


class BatchController:
    """Base class: ``dt`` and ``batch`` at construction, ``reset()``, ``step`` and ``advance``.

    Subclasses implement ``_allocate(N)`` (called by ``reset``) and ``advance(r, y) -> u``.
    ``log`` maps signal names to (N,) arrays that ``advance`` updates in place.
    """

    def __init__(self, dt: float, batch: int | None = None):
        self.dt = _checks.positive("dt", dt)
        self.batch = _checks.batch("batch", batch)
        self.log: dict = {}

    @property
    def size(self) -> int:
        """The number of members N (1 for ``batch=None``)."""
        return 1 if self.batch is None else self.batch

    def reset(self) -> None:
        """Forget all state; the next step starts from rest."""
        self.log = {}
        self._allocate(self.size)

    def _allocate(self, N: int) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def _inputs(self, r, y) -> tuple[np.ndarray, np.ndarray]:
        """``r`` and ``y`` as C-contiguous (N,) arrays, checked against the batch."""
        r = _checks.float_array("r", r)
        y = _checks.float_array("y", y)
        N = self.size
        if self.batch is None:
            if r.shape not in ((), (1,)) or y.shape not in ((), (1,)):
                raise ValueError("this controller was built with batch=None: r and y must be "
                                 f"numbers; got shapes {r.shape} and {y.shape}")
        elif y.shape != (N,) or r.shape not in ((), (N,)):
            raise ValueError(f"this controller was built with batch={N}: y must have shape "
                             f"({N},) and r shape () or ({N},); got {y.shape} and {r.shape}")
        r = np.broadcast_to(r.reshape(-1), (N,))
        y = y.reshape(N)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            bad = np.flatnonzero(~(np.isfinite(r) & np.isfinite(y))).tolist()
            raise ValueError(f"r and y must be finite; non-finite for batch members {bad[:10]}")
        return np.ascontiguousarray(r), np.ascontiguousarray(y)

    def _output(self, u: np.ndarray):
        """A float for ``batch=None``, else a copy of the (N,) array."""
        return float(u[0]) if self.batch is None else u.copy()

    def step(self, r, y):
        """One sample, checked: returns u (a float for ``batch=None``, else an (N,) array).

        Raises
        ------
        ValueError
            For r or y of the wrong shape or not finite, or (with finite r and y) an output
            that is not finite: the signals are too large for the float range.
        """
        r, y = self._inputs(r, y)
        u = self.advance(r, y)
        if not np.all(np.isfinite(u)):
            bad = np.flatnonzero(~np.isfinite(u)).tolist()
            raise ValueError(
                f"the controller output became non-finite for batch members {bad[:10]} (r and y "
                f"up to {max(np.max(np.abs(r)), np.max(np.abs(y))):.3g} in magnitude): the "
                "signals or gains exceed the float range; scale them, and reset() the controller")
        return self._output(u)

    def advance(self, r: np.ndarray, y: np.ndarray) -> np.ndarray:  # pragma: no cover
        """One sample, unchecked: (N,) float64 arrays in, the (N,) output buffer out."""
        raise NotImplementedError

    def applied(self, u) -> None:
        """The input actually applied this sample (default: nothing to correct)."""

    def _applied_array(self, u) -> np.ndarray:
        """``u`` as an (N,) array, checked."""
        u = _checks.float_array("u", u)
        if u.size != self.size:
            raise ValueError(f"u must have {self.size} value(s) (the batch); got shape {u.shape}")
        return u.reshape(self.size)

    def summary(self) -> dict:
        """Totals over the run, merged into the simulation metrics."""
        return {}
