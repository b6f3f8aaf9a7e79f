"""Process-control scenarios: where adaptive IMC beats fixed IMC and PID, and where it does not.

Every controller is designed from the same nominal model, FOPTD K = 1, T = 10 s, θ = 2 s,
sampled at dt = 0.5 s:

* ``zn-pid``   Ziegler–Nichols closed-loop PID (Ku, Pu from the exact phase crossover),
               derivative filtered at td/10;
* ``simc-pi``  SIMC PI with τc = θ;
* ``imc-pid``  the paper's eq. 16 with λ = θ, derivative filtered at td/10;
* ``imc``      discrete IMC, λ = θ;
* ``aimc``     adaptive IMC (RLS with forgetting 0.99 and the supervisor; λ fixed at θ);
* ``aimc-mrac`` the same plus the MRAC compensation.

The reference is a square wave of ±1 with a 120 s period (set-point steps every 60 s), except in
the load-disturbance scenario. The parameter jumps happen at t = 210 s, between set-point steps.
Metrics: IAE over the run; the worst overshoot and settling time (±2 % band) over the set-point
steps after the plant has changed (from 240 s for the jumps, 360 s for the drift), and
``overshoot_late`` without the first of those steps; ``model_following_iae``, the IAE
between y and the designed closed loop ``G+ f r`` of the nominal IMC design — what adaptation is
meant to restore; ``stable`` as in :mod:`aimc.sim.metrics`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np

from ..controllers import AIMC, IMC, PID, ModelStructure
from ..design.pid_rules import imc_pid, simc_pi, ziegler_nichols
from ..models.process import FOPTD, DelayedTF
from ..models.reduction import half_rule
from ..sim.engine import Disturbance, SimulationError, simulate
from ..sim.metrics import setpoint_transients

DT = 0.5
T_FINAL = 720.0
NOMINAL = FOPTD(K=1.0, T=10.0, theta=2.0)
CONTROLLERS = ("zn-pid", "simc-pi", "imc-pid", "imc", "aimc", "aimc-mrac")
#: ``overshoot_late`` leaves out the first set-point step after the change (the estimator has
#: had only the change itself to learn from by then).
LATE = 60.0


def square(period: float = 120.0, amplitude: float = 1.0):
    """±amplitude square wave starting high, vectorised over t."""
    return lambda t: np.where((np.asarray(t) // (period / 2)) % 2 == 0, amplitude, -amplitude)


def ramp(v0: float, v1: float, t0: float = 0.0, t1: float = T_FINAL):
    """Linear drift from v0 (at t0) to v1 (at t1), held outside."""
    return lambda t: v0 + (v1 - v0) * min(max((t - t0) / (t1 - t0), 0.0), 1.0)


def jump(v0: float, v1: float, at: float):
    """v0 before ``at``, v1 from then on."""
    return lambda t: v0 if t < at else v1


@dataclass
class Scenario:
    name: str
    description: str
    plant: object
    nominal: DelayedTF = NOMINAL
    reference: Callable = field(default_factory=square)
    disturbance: Disturbance | None = None
    noise: float | None = None
    after: float = 0.0  # transients counted from here (the plant change)
    aimc_structure: dict = field(default_factory=dict)


def scenarios() -> list[Scenario]:
    """The five scenario families of the comparison."""
    rhp_plant = DelayedTF(control.tf([-2.0, 1.0], np.polymul([10.0, 1.0], [2.0, 1.0])), 1.0)
    return [
        Scenario("drift", "K 1 → 2 and T 10 → 15 s linearly over the run",
                 FOPTD(K=ramp(1.0, 2.0), T=ramp(10.0, 15.0), theta=2.0), after=360.0),
        Scenario("gain-drop", "K falls from 1 to 0.4 at t = 210 s",
                 FOPTD(K=jump(1.0, 0.4, 210.0), T=10.0, theta=2.0), after=240.0),
        Scenario("gain-rise", "K rises from 1 to 2.5 at t = 210 s",
                 FOPTD(K=jump(1.0, 2.5, 210.0), T=10.0, theta=2.0), after=240.0),
        Scenario("delay+30%", "true dead time 2.6 s (model 2 s)",
                 FOPTD(K=1.0, T=10.0, theta=2.6), aimc_structure={"nk": 3, "nb": 4}),
        Scenario("delay-30%", "true dead time 1.4 s (model 2 s)",
                 FOPTD(K=1.0, T=10.0, theta=1.4), aimc_structure={"nk": 2, "nb": 4}),
        Scenario("load+noise", "input load steps +0.5 at 200 s and −0.8 at 450 s, noise σ = 0.02",
                 NOMINAL, reference=lambda t: np.ones_like(np.asarray(t, dtype=float)),
                 disturbance=Disturbance(input=lambda t: np.where(
                     np.asarray(t) >= 450.0, -0.3, np.where(np.asarray(t) >= 200.0, 0.5, 0.0))),
                 noise=0.02),
        Scenario("rhp-zero", "(1 − 2s)e^{−s}/((10s + 1)(2s + 1)), designed from its half-rule "
                 "FOPTD (K 1, T 11 s, θ 4 s); AIMC identifies a 2nd-order model",
                 rhp_plant, nominal=half_rule(rhp_plant),
                 aimc_structure={"na": 2, "nb": 8, "nk": 2}),
    ]


def make_controller(name: str, nominal: FOPTD, structure: dict | None = None):
    """One of :data:`CONTROLLERS`, designed from ``nominal``."""
    K, T, theta = nominal.K, nominal.T, nominal.theta
    lam = theta
    if name == "zn-pid":
        return PID(ziegler_nichols(nominal).with_derivative_filter(10.0), DT)
    if name == "simc-pi":
        return PID(simc_pi(K, T, theta), DT)
    if name == "imc-pid":
        return PID(imc_pid(K, T, theta, lam).with_derivative_filter(10.0), DT)
    if name == "imc":
        return IMC(nominal, lam, DT)
    if name in ("aimc", "aimc-mrac"):
        return AIMC(nominal, lam, DT, mrac=name == "aimc-mrac",
                    structure=ModelStructure(**(structure or {})))
    raise ValueError(f"controller must be one of {CONTROLLERS}; got {name!r}")


def designed_response(nominal: FOPTD, r: np.ndarray) -> np.ndarray:
    """y_des = G+ f r of the nominal discrete IMC design (λ = θ)."""
    return IMC(nominal, nominal.theta, DT).closed_loop_reference(r)


def run_scenario(sc: Scenario, seed: int = 0) -> tuple[list[dict], dict]:
    """All controllers on one scenario: table rows and the time series for the figure."""
    rows, series = [], {}
    for name in CONTROLLERS:
        ctrl = make_controller(name, sc.nominal, sc.aimc_structure)
        try:
            res = simulate(sc.plant, ctrl, T_FINAL, DT, reference=sc.reference,
                           disturbance=sc.disturbance, noise=sc.noise, seed=seed)
        except SimulationError as exc:
            rows.append({"scenario": sc.name, "controller": name, "iae": float("inf"),
                         "overshoot": float("nan"), "settling_time": float("nan"),
                         "overshoot_late": float("nan"),
                         "model_following_iae": float("inf"), "stable": False,
                         "note": f"diverged at t = {exc.time:g} s"})
            continue
        m = res.metrics
        tr = setpoint_transients(res.t, res.r, res.y, after=sc.after)
        late = setpoint_transients(res.t, res.r, res.y, after=sc.after + LATE)
        y_des = designed_response(sc.nominal, res.r)
        row = {
            "scenario": sc.name,
            "controller": name,
            "iae": m["iae"],
            "overshoot": float(tr["overshoot"][0]),
            "settling_time": float(tr["settling_time"][0]),
            "overshoot_late": float(late["overshoot"][0]),
            "model_following_iae": float(np.sum(np.abs(res.y - y_des)) * DT),
            "stable": bool(m["stable"]),
            "control_effort": m["control_effort"],
        }
        if "adapted_fraction" in m:
            row["adapted_fraction"] = m["adapted_fraction"]
        rows.append(row)
        series[name] = (res.t, res.y, res.u)
    series["reference"] = (res.t, res.r, designed_response(sc.nominal, res.r))
    return rows, series


def run(seed: int = 0) -> tuple[list[dict], dict]:
    """Every scenario; returns (rows, {scenario: series})."""
    rows, figures = [], {}
    for sc in scenarios():
        r, s = run_scenario(sc, seed)
        rows += r
        figures[sc.name] = (sc, s)
    return rows, figures


def figure(sc: Scenario, series: dict, out: Path) -> Path:
    """y and u against t for every controller of one scenario."""
    import matplotlib.pyplot as plt

    fig, (ax_y, ax_u) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    t, r, y_des = series["reference"]
    ax_y.plot(t, r, color="0.6", lw=0.8, label="r")
    ax_y.plot(t, y_des, color="k", ls=":", lw=1.0, label="designed G+ f r")
    for name in CONTROLLERS:
        if name in series:
            tt, y, u = series[name]
            ax_y.plot(tt, y, lw=1.0, label=name)
            ax_u.plot(tt, u, lw=0.8, label=name)
    lim = 3.0 * max(1.0, float(np.max(np.abs(r))))
    ax_y.set_ylim(-lim, lim)
    ax_y.set_ylabel("y")
    ax_u.set_ylabel("u")
    ax_u.set_xlabel("t (s)")
    ax_u.set_ylim(-4 * lim, 4 * lim)
    ax_y.set_title(f"{sc.name}: {sc.description}", fontsize=9)
    ax_y.legend(fontsize=7, ncol=4)
    for ax in (ax_y, ax_u):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"process_{sc.name}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
