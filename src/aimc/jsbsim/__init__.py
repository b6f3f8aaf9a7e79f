"""JSBSim as a second flight-dynamics engine.

* :mod:`~aimc.jsbsim.export`: :func:`export_jsbsim` writes a parameter file's airframe as a
  JSBSim aircraft;
* :mod:`~aimc.jsbsim.model`: :class:`JSBSimModel`, a JSBSim aircraft (shipped or exported) as a
  flight model: trim, linearisation, the measured command mapping, the airframe;
* :mod:`~aimc.jsbsim.fleet`: N JSBSim instances behind :class:`aimc.uav.Aircraft`'s interface,
  what :func:`aimc.autoland.fly` flies with ``engine="jsbsim"``;
* :mod:`~aimc.jsbsim.validate`: the exported aircraft checked against our own engine (trim,
  modes, doublets).
"""

from .export import export_jsbsim
from .model import JSBSimModel, SurfaceMap, locate, open_model

__all__ = ["JSBSimModel", "SurfaceMap", "export_jsbsim", "locate", "open_model"]
