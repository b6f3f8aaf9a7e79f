"""The standard landing track of the paper's Table 2, along a runway heading north.

Arrival at 100 m, a steep descent at 2 m/s sink, a shallow descent from 15 m at 0.5 m/s sink,
all at 45 m/s ground speed. The track is the height of the main wheels above the runway as a
function of the distance flown north; the *aim point* (north = 0) is where the shallow segment
meets the ground:

    h(x) = 0.5/45 · (−x)                       on the shallow segment (x ≥ −1350 m)
    h(x) = 15 + 2/45 · (−1350 − x)             on the steep segment, up to 100 m
    h(x) = 100                                  before the arrival point (x < −3262.5 m)

Slopes are sink rate over ground speed, so flying the track at 45 m/s gives exactly Table 2's
sink rates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import vectorize

from .. import _checks


@vectorize(["float64(float64, float64, float64, float64, float64, float64)"], cache=True)
def track_height(north, arrival_height, shallow_height, shallow_start, shallow_slope,
                 steep_slope):
    """The height (m) of :meth:`StandardTrack.height` at ``north`` (m) from the track's numbers:
    a ufunc that compiled kernels call too."""
    shallow = np.maximum(-north, 0.0) * shallow_slope
    steep = shallow_height + (shallow_start - north) * steep_slope
    return shallow if north >= shallow_start else np.minimum(steep, arrival_height)


@dataclass(frozen=True)
class StandardTrack:
    """Table 2's track. Heights in m, speeds in m/s, distances north of the aim point in m."""

    arrival_height: float = 100.0
    steep_sink: float = 2.0
    shallow_height: float = 15.0
    shallow_sink: float = 0.5
    ground_speed: float = 45.0

    def __post_init__(self):
        for name in ("arrival_height", "steep_sink", "shallow_height", "shallow_sink",
                     "ground_speed"):
            _checks.positive(name, getattr(self, name))
        if not self.shallow_height < self.arrival_height:
            raise ValueError("shallow_height must be below arrival_height")

    @property
    def steep_slope(self) -> float:
        """tan γ of the steep segment."""
        return self.steep_sink / self.ground_speed

    @property
    def shallow_slope(self) -> float:
        """tan γ of the shallow segment."""
        return self.shallow_sink / self.ground_speed

    @property
    def shallow_start(self) -> float:
        """North position (m) where the shallow segment begins (negative: before the aim)."""
        return -self.shallow_height / self.shallow_slope

    @property
    def arrival(self) -> float:
        """North position (m) of the arrival point, where the steep descent begins."""
        return self.shallow_start - (self.arrival_height - self.shallow_height) / self.steep_slope

    def height(self, north) -> np.ndarray:
        """Track height (m) of the main wheels at ``north`` (m); 0 beyond the aim point."""
        return track_height(np.asarray(north, dtype=float), *self.height_numbers)

    @property
    def height_numbers(self) -> tuple[float, ...]:
        """The numbers :func:`track_height` takes after ``north``: the arrival and shallow
        heights, the shallow segment's start and the two slopes."""
        return (self.arrival_height, self.shallow_height, self.shallow_start, self.shallow_slope,
                self.steep_slope)

    def sink_rate(self, north) -> np.ndarray:
        """The track's sink rate (m/s, positive down) at ``north`` when flown at ground speed."""
        x = np.asarray(north, dtype=float)
        return np.where(x < self.arrival, 0.0,
                        np.where(x < self.shallow_start, self.steep_sink,
                                 np.where(x < 0.0, self.shallow_sink, 0.0)))
