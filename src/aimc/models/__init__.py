"""Process models (paper §2.1): continuous models with dead time, discrete ARX models, and
Skogestad's half rule for reducing a model to first order plus dead time.

:mod:`~aimc.models.process` (``DelayedTF``, ``FOPTD``, ``SOPTD``), :mod:`~aimc.models.arx`
(``ARX``, paper eq. 18) and :mod:`~aimc.models.reduction` (``half_rule``).
"""

from .arx import ARX
from .process import FOPTD, SOPTD, DelayedTF, as_model
from .reduction import half_rule

__all__ = ["ARX", "FOPTD", "SOPTD", "DelayedTF", "as_model", "half_rule"]
