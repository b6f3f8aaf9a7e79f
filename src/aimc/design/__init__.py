"""Controller design (paper §2.1–2.2): continuous IMC (eqs. 1–12), discrete IMC, the PID tuning
rules including IMC-PID (eqs. 13–16), and the frequency-domain tools they share.

:mod:`~aimc.design.continuous`, :mod:`~aimc.design.discrete`, :mod:`~aimc.design.pid_rules` and
:mod:`~aimc.design.frequency`. Every function is pure: parameters in, a frozen dataclass out.
"""

from .continuous import Factorization, IMCDesign, design_imc, factorize, filter_tf, robust_lambda
from .discrete import DiscreteIMCDesign, design_imc_discrete
from .frequency import LoopMargins, UltimatePoint, loop_margins, phase, ultimate_point
from .pid_rules import (
    PIDGains,
    ZieglerNicholsGains,
    amigo_pi,
    amigo_pid,
    imc_pi,
    imc_pid,
    simc_pi,
    simc_pid,
    ziegler_nichols,
)

__all__ = ["DiscreteIMCDesign", "Factorization", "IMCDesign", "LoopMargins", "PIDGains",
           "UltimatePoint", "ZieglerNicholsGains", "amigo_pi", "amigo_pid", "design_imc",
           "design_imc_discrete", "factorize", "filter_tf", "imc_pi", "imc_pid", "loop_margins",
           "phase", "robust_lambda", "simc_pi", "simc_pid", "ultimate_point", "ziegler_nichols"]
