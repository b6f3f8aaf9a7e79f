"""The runway every landing study uses, defined once.

Heading north; the aim point at north = 0 (where Table 2's shallow segment meets the ground);
the threshold :data:`THRESHOLD` = 300 m before it; :data:`LENGTH` = 2,000 m long from the
threshold and :data:`WIDTH` = 30 m wide, centred on east = 0. A touchdown before the threshold,
or with a wheel beyond a side, is not a landing. Touchdown sink rates are classed as *firm*
above :data:`FIRM_SINK` (1.0 m/s) and *hard* above :data:`HARD_SINK` (1.83 m/s, 6 ft/s); the
structural limit of a landing gear is :data:`STRUCTURAL_SINK` (3.05 m/s, 10 ft/s,
14 CFR 25.473).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _checks

THRESHOLD = -300.0  # m, north of the aim point
LENGTH = 2000.0  # m
WIDTH = 30.0  # m
FIRM_SINK = 1.0  # m/s
HARD_SINK = 1.83  # m/s (6 ft/s)
STRUCTURAL_SINK = 3.05  # m/s (10 ft/s)


@dataclass(frozen=True)
class Runway:
    """A runway heading north: ``threshold`` (m north of the aim point), ``length`` and
    ``width`` (m), centred on east = 0."""

    threshold: float = THRESHOLD
    length: float = LENGTH
    width: float = WIDTH

    def __post_init__(self):
        _checks.real("threshold", self.threshold)
        _checks.positive("length", self.length)
        _checks.positive("width", self.width)

    @property
    def end(self) -> float:
        """North position (m) of the far end."""
        return self.threshold + self.length

    def contains(self, north, east) -> np.ndarray:
        """Whether the points (north, east) (m; arrays broadcast) lie on the runway, edges
        included."""
        north, east = np.asarray(north, dtype=float), np.asarray(east, dtype=float)
        return ((north >= self.threshold) & (north <= self.end)
                & (np.abs(east) <= 0.5 * self.width))
