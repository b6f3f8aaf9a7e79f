"""Autonomous landing of the paper's UAV with AIMC in the pitch-rate loop (paper §3.2–3.3).

:mod:`~aimc.autoland.track` (Table 2's standard track), :mod:`~aimc.autoland.loop_design`
(every loop designed from the linear models), :mod:`~aimc.autoland.autopilot` (Figure 5's
cascade) and :mod:`~aimc.autoland.landing` (flying a landing, or a batch, to a stop).
"""

from .autopilot import Autopilot
from .landing import LandingResult, fly, touchdown_metrics
from .loop_design import AutopilotDesign, design_autopilot
from .track import StandardTrack

__all__ = ["Autopilot", "AutopilotDesign", "LandingResult", "StandardTrack", "design_autopilot",
           "fly", "touchdown_metrics"]
