"""Model reduction to FOPTD by Skogestad's half rule (Skogestad 2003, §3).

The FOPTD-based tuning rules (eq. 16, SIMC, AMIGO) need ``K, T, θ``. For a model with real
stable poles and real right-half-plane zeros,

    K e^{-θ0 s} ∏(−T0_j s + 1) / ∏(T_i s + 1),   T_1 >= T_2 >= …

the half rule keeps ``T = T_1 + T_2/2`` and lumps the rest into the delay:
``θ = θ0 + T_2/2 + Σ_{i>=3} T_i + Σ_j T0_j``.
"""

from __future__ import annotations

import numpy as np

from .process import FOPTD, DelayedTF

#: Imaginary parts below this fraction of a root's magnitude count as zero (real root).
REAL_TOLERANCE = 1e-9


def half_rule(model: DelayedTF) -> FOPTD:
    """Approximate ``model`` by an FOPTD with the half rule.

    Raises
    ------
    ValueError
        If a pole is complex, unstable or at the origin, or a zero is complex or in the left
        half-plane (the simple half rule does not cover them).
    """
    if not isinstance(model, DelayedTF):
        raise TypeError(f"model must be a DelayedTF (FOPTD, SOPTD …); got {model!r} "
                        f"({type(model).__name__})")
    poles = model.poles()
    zeros = model.zeros()
    for what, roots in (("pole", poles), ("zero", zeros)):
        for r in roots:
            if abs(r.imag) > REAL_TOLERANCE * max(1.0, abs(r)):
                raise ValueError(f"half_rule needs real {what}s; model has the {what} {r:.6g}")
    if np.any(poles.real >= 0.0):
        raise ValueError(f"half_rule needs stable poles; got {poles.real.tolist()}")
    if np.any(zeros.real <= 0.0):
        raise ValueError(
            "half_rule here handles right-half-plane zeros only; model has zeros "
            f"{zeros.real.tolist()} (approximate left-half-plane zeros by hand)"
        )
    tau = np.sort(-1.0 / poles.real)[::-1]
    t0 = 1.0 / zeros.real
    if tau.size == 0:
        raise ValueError("half_rule needs at least one pole")
    T = tau[0] + (tau[1] / 2.0 if tau.size > 1 else 0.0)
    theta = (
        model.delay
        + (tau[1] / 2.0 if tau.size > 1 else 0.0)
        + float(np.sum(tau[2:]))
        + float(np.sum(t0))
    )
    return FOPTD(K=model.dcgain(), T=float(T), theta=float(theta))
