"""The closed loop: plants, the fixed-step batch engine and the step-response metrics.

:mod:`~aimc.sim.plants` (LTI with dead time, ARX, discrete state space, nonlinear),
:mod:`~aimc.sim.engine` (``simulate``) and :mod:`~aimc.sim.metrics`.
"""

from .engine import Disturbance, SimulationError, SimulationResult, simulate, step_at
from .metrics import setpoint_transients, step_metrics
from .plants import ARXPlant, LTIPlant, NonlinearPlant, StateSpacePlant, as_plant

__all__ = ["ARXPlant", "Disturbance", "LTIPlant", "NonlinearPlant", "SimulationError",
           "SimulationResult", "StateSpacePlant", "as_plant", "setpoint_transients", "simulate",
           "step_at", "step_metrics"]
