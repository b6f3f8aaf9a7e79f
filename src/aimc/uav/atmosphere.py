"""International Standard Atmosphere from −5 km to 32 km: the troposphere, the isothermal
tropopause layer and the lower stratosphere.

==================  ==========================  ===========================================
layer (m)           temperature T (K)           pressure p (Pa)
==================  ==========================  ===========================================
−5,000 to 11,000    T0 − L h                    p0 (T/T0)^(g/(R L))
11,000 to 20,000    T11 = 216.65                p11 exp(−g (h − 11,000)/(R T11))
20,000 to 32,000    T11 + L3 (h − 20,000)       p20 (T/T11)^(−g/(R L3))
==================  ==========================  ===========================================

and ρ = p/(R T), a = √(γ R T), with T0 = 288.15 K, L = 0.0065 K/m, L3 = 0.001 K/m, p0 = 101325 Pa,
R = 287.05287 J/(kg K), g = 9.80665 m/s², γ = 1.4 (ICAO Doc 7488; the same layers as the 1976
US Standard Atmosphere). p11 and p20 are the pressures at the bases of the layers, from the
formulas of the layers below.

Heights are **geopotential** metres above mean sea level, h = r0 z/(r0 + z) of the geometric
height z (:func:`geopotential_height`; 0.2 % apart at 11 km, 0.3 % at 20 km, at 30 m 0.14 mm).
:func:`density` and :func:`isa` refuse heights outside ``[H_MIN, H_TOP]`` with a ``ValueError``;
the flight kernels use :func:`density_fast`, which clamps there instead (an aircraft of this
toolkit flies low; :class:`~aimc.uav.Aircraft` refuses a start above ``H_TOP``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import _checks

T0 = 288.15
LAPSE = 0.0065
P0 = 101325.0
R_AIR = 287.05287
G0 = 9.80665
GAMMA = 1.4
RHO0 = P0 / (R_AIR * T0)  # 1.225 kg/m³
EXPONENT = G0 / (R_AIR * LAPSE)  # 5.2559
#: Bottom of the model and the bases of its layers (geopotential m).
H_MIN = -5000.0
H_TROPOPAUSE = 11000.0
H_STRATOSPHERE = 20000.0
#: Top of the model (geopotential m).
H_TOP = 32000.0
#: Temperature gradient of the 20–32 km layer (K/m; the temperature rises with height).
LAPSE_3 = 0.001
T11 = T0 - LAPSE * H_TROPOPAUSE  # 216.65 K
P11 = P0 * (T11 / T0) ** EXPONENT  # 22632 Pa
P20 = P11 * math.exp(-G0 * (H_STRATOSPHERE - H_TROPOPAUSE) / (R_AIR * T11))  # 5474.9 Pa
EXPONENT_3 = G0 / (R_AIR * LAPSE_3)  # 34.163
#: Effective earth radius of the geopotential height (m, 1976 US Standard Atmosphere).
R_EARTH = 6356766.0


@njit(cache=True)
def density_clamped(h: float) -> float:
    """Air density (kg/m³) at geopotential height h (m), h clamped into [H_MIN, H_TOP]
    (unchecked; NaN stays NaN)."""
    h = min(max(h, H_MIN), H_TOP)
    if h < H_TROPOPAUSE:
        T = T0 - LAPSE * h
        return P0 * (T / T0) ** EXPONENT / (R_AIR * T)
    if h < H_STRATOSPHERE:
        return P11 * math.exp(-G0 * (h - H_TROPOPAUSE) / (R_AIR * T11)) / (R_AIR * T11)
    T = T11 + LAPSE_3 * (h - H_STRATOSPHERE)
    return P20 * (T / T11) ** -EXPONENT_3 / (R_AIR * T)


def check_height(name: str, h) -> float:
    """``h`` as a float inside the modelled atmosphere, or a ValueError naming ``name``, the
    height and the range."""
    x = _checks.real(name, h)
    if not H_MIN <= x <= H_TOP:
        raise ValueError(f"{name} = {x:g} m is outside the modelled atmosphere: the ISA here "
                         f"covers {H_MIN:g} m to {H_TOP:g} m (geopotential)")
    return x


def density(h) -> float:
    """Air density (kg/m³) at geopotential height ``h`` (m), H_MIN ≤ h ≤ H_TOP.

    Raises
    ------
    ValueError
        For a height outside the modelled atmosphere (the message names ``h`` and the range).
    """
    return float(density_clamped(check_height("h", h)))


def isa(h) -> dict[str, np.ndarray]:
    """Temperature (K), pressure (Pa), density (kg/m³) and speed of sound (m/s) at geopotential
    heights ``h`` (m, any shape, each within [H_MIN, H_TOP]).

    Raises
    ------
    ValueError
        For a non-finite height or one outside the modelled atmosphere.
    """
    h = _checks.finite_array("h", h)
    bad = (h < H_MIN) | (h > H_TOP)
    if np.any(bad):
        check_height("h", float(h[bad].flat[0]))
    with np.errstate(over="ignore", invalid="ignore"):
        T = np.where(h < H_TROPOPAUSE, T0 - LAPSE * h,
                     np.where(h < H_STRATOSPHERE, T11, T11 + LAPSE_3 * (h - H_STRATOSPHERE)))
        p = np.where(h < H_TROPOPAUSE, P0 * (T / T0) ** EXPONENT,
                     np.where(h < H_STRATOSPHERE,
                              P11 * np.exp(-G0 * (h - H_TROPOPAUSE) / (R_AIR * T11)),
                              P20 * (T / T11) ** -EXPONENT_3))
    return {"temperature": T, "pressure": p, "density": p / (R_AIR * T),
            "speed_of_sound": np.sqrt(GAMMA * R_AIR * T)}


def geopotential_height(z):
    """Geopotential height (m) of geometric height ``z`` (m): r0 z/(r0 + z), r0 = 6,356,766 m."""
    z = _checks.finite_array("z", z)
    if np.any(z <= -R_EARTH):
        raise ValueError(f"z must lie above the centre of the earth (> {-R_EARTH:g} m)")
    h = R_EARTH * z / (R_EARTH + z)
    return float(h) if h.ndim == 0 else h


#: Density every TABLE_STEP metres from 0 to 11 km, for :func:`density_fast`.
TABLE_STEP = 5.0
_TABLE = np.array([P0 * ((T0 - LAPSE * h) / T0) ** EXPONENT / (R_AIR * (T0 - LAPSE * h))
                   for h in np.arange(0.0, H_TROPOPAUSE + TABLE_STEP, TABLE_STEP)])


@njit(cache=True, inline="always")
def density_fast(h: float) -> float:
    """:func:`density` by linear interpolation in a 5 m table (relative error below 1e-7) from
    0 to 11 km; elsewhere the layers' formulas (:func:`density_clamped`), with heights below
    H_MIN or above H_TOP clamped to the ends of the model. Unchecked: the flight kernels' air."""
    if h < 0.0 or h >= H_TROPOPAUSE:
        return density_clamped(h)
    x = h / TABLE_STEP
    i = int(x)
    f = x - i
    return _TABLE[i] + f * (_TABLE[i + 1] - _TABLE[i])
