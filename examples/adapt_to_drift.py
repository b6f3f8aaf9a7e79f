"""Adaptive IMC on a plant whose gain drifts: fixed IMC against AIMC (paper Figure 3).

The plant starts as the nominal model 1·e^{-2s}/(10s+1) and its gain falls linearly to 0.4
between t = 200 s and t = 400 s. Fixed IMC keeps the nominal model and becomes sluggish; AIMC
re-identifies the model by recursive least squares (eq. 33) and redesigns Q every sample.

Run: python examples/adapt_to_drift.py
"""

import numpy as np

import aimc

DT = 0.5
nominal = aimc.FOPTD(K=1.0, T=10.0, theta=2.0)
plant = aimc.FOPTD(K=lambda t: float(np.interp(t, [200.0, 400.0], [1.0, 0.4])), T=10.0,
                   theta=2.0)


def square(t):
    """A set point that switches between +1 and −1 every 50 s."""
    return np.where((np.asarray(t) // 50) % 2 == 0, 1.0, -1.0)


late = None
for name, controller in (("IMC", aimc.IMC(nominal, 2.0, DT)),
                         ("AIMC", aimc.AIMC(nominal, 2.0, DT))):
    res = aimc.simulate(plant, controller, t_final=800.0, dt=DT, reference=square)
    late = res.t >= 400.0
    iae = np.sum(np.abs(res.r - res.y)[late]) * DT
    print(f"{name:5s} IAE after the drift: {iae:6.1f}")
    if name == "AIMC":
        model = controller.current_model()
        print(f"AIMC's model gain at the end: {model.dcgain():.3f} (the plant's: 0.400)")
