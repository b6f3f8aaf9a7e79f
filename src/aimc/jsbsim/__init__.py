"""JSBSim as a second flight-dynamics engine: :mod:`~aimc.jsbsim.model` (an aircraft as a
flight model: trim, linearisation, command mapping, airframe) and :mod:`~aimc.jsbsim.fleet` (N
JSBSim instances behind :class:`aimc.uav.Aircraft`'s interface)."""

from .model import JSBSimModel, SurfaceMap, locate, open_model

__all__ = ["JSBSimModel", "SurfaceMap", "locate", "open_model"]
