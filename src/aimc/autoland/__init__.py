"""Autonomous landing of the paper's UAV with AIMC in the pitch-rate loop (paper §3.2–3.3).

:mod:`~aimc.autoland.track` (Table 2's standard track), :mod:`~aimc.autoland.runway` (the
runway), :mod:`~aimc.autoland.flare` and :mod:`~aimc.autoland.flare_placement` (the flare and
where it puts the glide path), :mod:`~aimc.autoland.loop_design` (every loop designed from the
linear models), :mod:`~aimc.autoland.autopilot` (Figure 5's cascade) and
:mod:`~aimc.autoland.landing` (flying a landing, or a batch, to a stop).
"""

from .autopilot import Autopilot
from .flare import Flare
from .landing import LandingResult, fly, touchdown_metrics
from .loop_design import AutopilotDesign, design_autopilot
from .runway import Runway
from .track import StandardTrack

__all__ = ["Autopilot", "AutopilotDesign", "Flare", "LandingResult", "Runway", "StandardTrack",
           "design_autopilot", "fly", "touchdown_metrics"]
