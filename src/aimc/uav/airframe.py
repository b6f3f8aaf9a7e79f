"""What guidance and the touchdown watch need to know about an airframe, whatever flies it.

An :class:`Airframe` holds the facts the autopilot and :func:`~aimc.autoland.fly` read about an
aircraft: the control surfaces' travel, the nose-wheel steering limit, the gear's contact points,
the wing span and the stall speed. Our own flight model takes them from the parameter file
(:meth:`Airframe.from_params`); a JSBSim aircraft from its XML and JSBSim itself
(:mod:`aimc.jsbsim`). The elevator's travel may be asymmetric (a Cessna's goes further up than
down); the aileron and rudder are flown within a symmetric travel, the smaller of their two
sides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _checks
from .params import POINTS, AircraftParams


@dataclass(frozen=True, eq=False)
class Airframe:
    """An aircraft's surfaces, gear and stall speed.

    Attributes
    ----------
    name : str
        Where it came from (a parameter file or a JSBSim model).
    elevator_limits : (float, float)
        Lowest and highest elevator deflection (rad; positive trailing edge down), lowest < 0 <
        highest.
    aileron_limit, rudder_limit : float
        Symmetric travel (rad) of the aileron and rudder commands.
    steer_limit : float
        Nose-wheel steering limit (rad).
    points : numpy.ndarray
        (4, 3) the nose, left main, right main and tail contact points in body axes from the
        centre of gravity (m; x forward, y right, z down).
    span : float
        Wing span (m): the wing tips at (0, ±span/2, 0).
    stall_speed : float
        Stall speed (m/s) in level flight at sea level.
    """

    name: str
    elevator_limits: tuple
    aileron_limit: float
    rudder_limit: float
    steer_limit: float
    points: np.ndarray
    span: float
    stall_speed: float

    def __post_init__(self):
        try:
            lo, hi = (float(x) for x in self.elevator_limits)
        except (TypeError, ValueError):
            raise TypeError(f"elevator_limits must be two real numbers (lowest, highest) in "
                            f"rad; got {self.elevator_limits!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < 0.0 < hi):
            raise ValueError(f"elevator_limits must hold a finite lowest deflection below 0 and "
                             f"a finite highest above it (rad); got {self.elevator_limits}")
        object.__setattr__(self, "elevator_limits", (lo, hi))
        for name in ("aileron_limit", "rudder_limit", "steer_limit", "span", "stall_speed"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))
        points = np.array(_checks.finite_array("points", self.points), dtype=float)
        if points.shape != (4, 3):
            raise ValueError(f"points must be (4, 3): nose, left main, right main and tail; got "
                             f"{points.shape}")
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    @classmethod
    def from_params(cls, params: AircraftParams) -> Airframe:
        """The airframe of a parameter file (its ``[surfaces]``, ``[gear]`` and
        ``[geometry]`` sections, and :func:`~aimc.uav.trim.stall_speed` at sea level)."""
        from .trim import stall_speed  # trim imports the dynamics; keep this module light

        if not isinstance(params, AircraftParams):
            raise TypeError(f"params must be an AircraftParams; got {type(params).__name__}")
        s, gear = params["surfaces"], params["gear"]
        lim = math.radians(s["elevator_limit_deg"])
        return cls(name=params.source, elevator_limits=(-lim, lim),
                   aileron_limit=math.radians(s["aileron_limit_deg"]),
                   rudder_limit=math.radians(s["rudder_limit_deg"]),
                   steer_limit=math.radians(gear["nose_steer_limit_deg"]),
                   points=np.array([gear[p] for p in POINTS], dtype=float),
                   span=params["geometry"]["span"], stall_speed=stall_speed(params, 0.0)[0])

    @property
    def contact_points(self) -> dict[str, np.ndarray]:
        """``{"nose", "left_main", "right_main", "tail": (3,) array}``."""
        return {name: self.points[i].copy() for i, name in enumerate(POINTS)}

    @property
    def main_gear(self) -> np.ndarray:
        """The main wheels' mean point (3,) in body axes (m)."""
        return 0.5 * (self.points[1] + self.points[2])
