"""aimc — adaptive internal model control.

IMC and IMC-PID design, tuning-rule baselines, process models, recursive parameter adaptation and
the adaptive filter law, and the closed loop: PID, IMC, adaptive IMC and MRAC controllers run by
a batch simulation engine. The source is Chen et al., "Adaptive Internal Model Control Based on
Parameter Adaptation"; docstrings cite its equation numbers.
"""

from . import _cache  # noqa: F401  (first: drops numba's cache if the sources changed)
from .adaptation import (
    AdaptiveFilterLaw,
    ARXEstimator,
    InstrumentalVariableARX,
    RecursiveLeastSquares,
)
from .controllers import AIMC, IMC, MRAC, PID, EstimatorOptions, ModelStructure, SupervisorOptions
from .design import (
    DiscreteIMCDesign,
    Factorization,
    IMCDesign,
    LoopMargins,
    PIDGains,
    UltimatePoint,
    ZieglerNicholsGains,
    amigo_pi,
    amigo_pid,
    design_imc,
    design_imc_discrete,
    factorize,
    filter_tf,
    imc_pi,
    imc_pid,
    loop_margins,
    phase,
    robust_lambda,
    simc_pi,
    simc_pid,
    ultimate_point,
    ziegler_nichols,
)
from .models import ARX, FOPTD, SOPTD, DelayedTF
from .sim import Disturbance, NonlinearPlant, SimulationError, SimulationResult, simulate, step_at

__version__ = "0.1.0"

__all__ = [
    "AIMC",
    "ARX",
    "FOPTD",
    "IMC",
    "MRAC",
    "PID",
    "SOPTD",
    "ARXEstimator",
    "AdaptiveFilterLaw",
    "DelayedTF",
    "DiscreteIMCDesign",
    "Disturbance",
    "EstimatorOptions",
    "Factorization",
    "IMCDesign",
    "InstrumentalVariableARX",
    "LoopMargins",
    "ModelStructure",
    "NonlinearPlant",
    "PIDGains",
    "RecursiveLeastSquares",
    "SimulationError",
    "SimulationResult",
    "SupervisorOptions",
    "UltimatePoint",
    "ZieglerNicholsGains",
    "amigo_pi",
    "amigo_pid",
    "design_imc",
    "design_imc_discrete",
    "factorize",
    "filter_tf",
    "imc_pi",
    "imc_pid",
    "loop_margins",
    "phase",
    "robust_lambda",
    "simc_pi",
    "simc_pid",
    "simulate",
    "step_at",
    "ultimate_point",
    "ziegler_nichols",
]
