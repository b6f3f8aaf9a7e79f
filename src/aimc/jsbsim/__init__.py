"""Our aircraft as a JSBSim aircraft: :func:`export_jsbsim` writes a parameter file's airframe
as a JSBSim model (:mod:`~aimc.jsbsim.export`); :mod:`~aimc.jsbsim.validate` checks the model
JSBSim flies against our own engine (trim, modes, doublets)."""

from .export import export_jsbsim

__all__ = ["export_jsbsim"]
