"""The paper's 200 kg fixed-wing UAV as a flight model (paper §3.2, Table 1, eq. 34).

:mod:`~aimc.uav.params` (the TOML parameter file), :mod:`~aimc.uav.atmosphere` (ISA),
:mod:`~aimc.uav.wind` (mean wind, shear, Dryden turbulence), :mod:`~aimc.uav.dynamics` (6-DOF
equations, aerodynamics, propulsion, landing gear, RK4), :mod:`~aimc.uav.gear` (the gear's
geometry: where the contact points touch), :mod:`~aimc.uav.sensors`,
:mod:`~aimc.uav.aircraft` (a batch of aircraft) and :mod:`~aimc.uav.trim` (trim, linearisation,
eq. 34, modes).
"""

from .aircraft import Aircraft
from .gear import contact_points, pitch_limits, tip_over_angle
from .params import AircraftParams, load_params, parse_params
from .trim import LinearModel, TrimPoint, linearize, modes, short_period, stall_speed, trim
from .wind import Wind

__all__ = ["Aircraft", "AircraftParams", "LinearModel", "TrimPoint", "Wind", "contact_points",
           "linearize", "load_params", "modes", "parse_params", "pitch_limits", "short_period",
           "stall_speed", "tip_over_angle", "trim"]
