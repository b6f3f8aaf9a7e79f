"""Online adaptation (paper §2.3): recursive least squares (eqs. 18–33), ARX and
instrumental-variable estimators built on it, and the adaptive filter law for λ (eq. 17).

:mod:`~aimc.adaptation.rls`, :mod:`~aimc.adaptation.identification` and
:mod:`~aimc.adaptation.filter_law`.
"""

from .filter_law import AdaptiveFilterLaw
from .identification import ARXEstimator, InstrumentalVariableARX
from .rls import RecursiveLeastSquares

__all__ = ["ARXEstimator", "AdaptiveFilterLaw", "InstrumentalVariableARX",
           "RecursiveLeastSquares"]
