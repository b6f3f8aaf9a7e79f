"""The gear's geometry: where the contact points touch.

The contact points of ``[gear]`` (body axes from the centre of gravity: x forward, y right,
z down, in m) are the nose wheel, the two main wheels and the tail-strike point (the tail skid,
or the aft fuselage's lower line). For the aircraft on a flat runway with its wings level at
pitch θ, a point (x, z) of the symmetry plane lies at ``x sin θ − z cos θ`` above the centre of
gravity's height: raising the nose lifts the points ahead of the centre of gravity and lowers
those behind it. Two points touch the runway together where their heights are equal,

    tan θ = (z₁ − z₂) / (x₁ − x₂),

which gives the two pitch attitudes that bound a landing's (:func:`pitch_limits`): below the
first the nose wheel touches before the mains, above the second the tail strikes.
"""

from __future__ import annotations

import math

import numpy as np

from .airframe import Airframe
from .params import POINTS, AircraftParams, as_params


def contact_points(params: AircraftParams | Airframe | None = None) -> dict[str, np.ndarray]:
    """The contact points of the gear.

    Parameters
    ----------
    params : AircraftParams or Airframe, optional
        Default: the paper's UAV (:func:`~aimc.uav.load_params`). Every function of this
        module takes an :class:`~aimc.uav.airframe.Airframe` as well (a JSBSim aircraft's).

    Returns
    -------
    dict
        ``{"nose", "left_main", "right_main", "tail": (3,) array}``: each point's x, y, z (m)
        in body axes from the centre of gravity (x forward, y right, z down); the tail's
        default when the parameter file has none (:data:`~aimc.uav.params.OPTIONAL`).
    """
    if isinstance(params, Airframe):
        return params.contact_points
    gear = as_params(params)["gear"]
    return {name: np.array(gear[name], dtype=float) for name in POINTS}


def pitch_limits(params: AircraftParams | Airframe | None = None) -> tuple[float, float]:
    """The pitch attitudes (rad) at which the aircraft, wings level on a flat runway, stands on
    its main wheels together with its nose wheel, and with its tail.

    With the main wheels' mean point (x_m, z_m), the nose wheel (x_n, z_n) and the tail point
    (x_t, z_t) (body axes, z down)::

        nose_wheel_first = atan2(z_n − z_m, x_n − x_m)
        tail_strike      = atan2(z_m − z_t, x_m − x_t)

    Below ``nose_wheel_first`` the nose wheel meets the runway before the mains; above
    ``tail_strike`` the tail meets it before them. For the shipped aircraft (all wheels at
    z = 0.55 m, mains at x = −0.25 m, the default tail at (−2.4, 0.11) m): 0 and
    atan(0.44/2.15) = 11.57°.

    Parameters
    ----------
    params : AircraftParams or Airframe, optional
        Default: the paper's UAV (:func:`~aimc.uav.load_params`).

    Returns
    -------
    (nose_wheel_first, tail_strike) : tuple of float
        Pitch attitudes in rad, positive nose up.

    Raises
    ------
    TypeError
        If ``params`` is not an AircraftParams.

    Examples
    --------
    >>> import math
    >>> nose_first, tail_strike = pitch_limits()
    >>> round(math.degrees(nose_first), 2), round(math.degrees(tail_strike), 2)
    (0.0, 11.57)
    """
    points = contact_points(params)
    main = 0.5 * (points["left_main"] + points["right_main"])
    nose, tail = points["nose"], points["tail"]
    nose_wheel_first = math.atan2(nose[2] - main[2], nose[0] - main[0])
    tail_strike = math.atan2(main[2] - tail[2], main[0] - tail[0])
    return float(nose_wheel_first), float(tail_strike)


def tip_over_angle(params: AircraftParams | Airframe | None = None) -> float:
    """The bank (rad) at which the aircraft, standing on its wheels, tips over sideways: the
    centre of gravity passes over the line through the nose wheel and a main wheel.

    Seen from above, the centre of gravity lies a distance d inside that line; it stands
    h = mean z of the two wheels above them; banking about the line by atan(d / h) brings it
    over the line (the smaller of the left and right sides). For the shipped gear (nose at
    (1.2, 0), mains at (−0.25, ±0.8), all 0.55 m below the centre of gravity):
    d = 1.2 · 0.8 / √(1.45² + 0.8²) = 0.580 m and atan(0.580 / 0.55) = 46.5°. The wing tip meets
    the runway well before (about 10° for a 6.5 m span).

    Examples
    --------
    >>> round(math.degrees(tip_over_angle()), 1)
    46.5
    """
    points = contact_points(params)
    nose = points["nose"]
    angles = []
    for side in ("left_main", "right_main"):
        main = points[side]
        edge = main[:2] - nose[:2]
        d = abs(edge[0] * (0.0 - nose[1]) - edge[1] * (0.0 - nose[0])) / np.hypot(*edge)
        h = 0.5 * (nose[2] + main[2])
        angles.append(math.atan2(d, h))
    return float(min(angles))
