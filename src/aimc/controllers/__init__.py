"""Discrete controllers with one interface (paper Figures 1–3): ``dt`` and ``batch`` fixed at
construction, ``reset()``, ``step(r, y) -> u`` (checked) and ``advance(r, y)`` (the unchecked
hot-path step on (N,) arrays).

``batch=None`` is one controller on floats; ``batch=N`` runs N members on (N,) arrays. A
controller that keeps an internal model also has ``applied(u)``: the engine reports the input
actually applied after the actuator, so the model (and the PID's anti-windup) follows the real
input. ``log`` holds the signals of the last step, ``summary()`` run totals.
"""

from .aimc import AIMC, ChangeDetector, EstimatorOptions, ModelStructure, SupervisorOptions
from .imc import IMC
from .mrac import MRAC
from .pid import PID

__all__ = ["AIMC", "IMC", "MRAC", "PID", "ChangeDetector", "EstimatorOptions",
           "ModelStructure", "SupervisorOptions"]
