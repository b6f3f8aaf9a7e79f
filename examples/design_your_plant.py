"""Design an IMC and an IMC-PID controller for a plant of your own, and compare them.

The plant is a python-control transfer function with a dead time: 2 e^{-1.5 s}/((8s+1)(2s+1)).
The IMC design inverts its minimum-phase part and adds the filter 1/(λs+1) (paper eqs. 1–12);
the IMC-PID rule (eq. 16) needs a first-order-plus-dead-time model, which Skogestad's half rule
gives. Both controllers then run in closed loop against the real plant.

Run: python examples/design_your_plant.py
"""

import control

import aimc
from aimc.models import half_rule

G = control.tf([2.0], [16.0, 10.0, 1.0])  # 2/((8s+1)(2s+1))
DELAY = 1.5  # s
DT = 0.1  # s, the controllers' sample time

plant = aimc.DelayedTF(G, DELAY)
foptd = half_rule(plant)  # K e^{-θs}/(Ts+1) for the PID rules
lam = foptd.theta  # the "tight" choice λ = θ

imc = aimc.design_imc(G, lam, delay=DELAY)
margins = aimc.loop_margins(imc.controller_response, plant)  # the delay exact
pid = aimc.imc_pid(foptd.K, foptd.T, foptd.theta, lam).with_derivative_filter(10.0)

print(f"half rule: K = {foptd.K:.3g}, T = {foptd.T:.3g} s, θ = {foptd.theta:.3g} s")
print(f"IMC, λ = {lam:.3g} s: Ms = {margins.ms:.2f}, phase margin {margins.phase_margin_deg:.0f}°")
print(f"IMC-PID (eq. 16): kp = {pid.kp:.3g}, ti = {pid.ti:.3g} s, td = {pid.td:.3g} s")

controllers = {
    "IMC": aimc.IMC(G, lam, DT, delay=DELAY),
    "IMC-PID": aimc.PID(pid, DT),
}
for name, controller in controllers.items():
    res = aimc.simulate(plant, controller, t_final=60.0, dt=DT, reference=1.0)
    m = res.metrics
    print(f"{name:8s} step: IAE {m['iae']:.2f}, overshoot {100 * m['overshoot']:.1f} %, "
          f"settling {m['settling_time']:.1f} s")
