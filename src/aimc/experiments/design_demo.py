"""Design demonstration: IMC, IMC-PID (eq. 16) and the baseline rules on five processes.

For each process the table gives the controller parameters and the robustness they achieve on
the *true* model, delay exact: peak sensitivity Ms, gain margin and phase margin. A second table
gives the robust λ (condition after eq. 12) for ±20 % gain and ±30 % uncertainty in the
model's dead time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from ..design.continuous import design_imc, robust_lambda
from ..design.frequency import frequency_grid, loop_margins
from ..design.pid_rules import amigo_pi, amigo_pid, imc_pid, simc_pi, ziegler_nichols
from ..models.process import FOPTD, SOPTD, DelayedTF
from ..models.reduction import half_rule

GAIN_UNCERTAINTY = 0.2
DELAY_UNCERTAINTY = 0.3
#: Every PID in the table has its derivative filtered at td/N: with an ideal derivative and a
#: delay, |C G| stays at kp·td·K/T as ω → ∞ and the loop is unstable whenever that exceeds 1
#: (Ziegler–Nichols on the delay-dominant process does).
DERIVATIVE_FILTER_N = 10.0


@dataclass(frozen=True)
class Case:
    name: str
    model: DelayedTF


def default_cases() -> list[Case]:
    """The demonstration processes."""
    return [
        Case("lag-dominant FOPTD", FOPTD(K=1.0, T=10.0, theta=1.0)),
        Case("balanced FOPTD", FOPTD(K=1.0, T=5.0, theta=5.0)),
        Case("delay-dominant FOPTD", FOPTD(K=1.0, T=1.0, theta=5.0)),
        Case("SOPTD", SOPTD(K=2.0, T1=10.0, T2=3.0, theta=1.0)),
        Case("RHP zero + delay", DelayedTF(control.tf([-2.0, 1.0], [20.0, 12.0, 1.0]), 1.0)),
    ]


def uncertainty_bound(theta: float, gain: float = GAIN_UNCERTAINTY,
                      delay: float = DELAY_UNCERTAINTY):
    """``l_m(ω) = max |k e^{-jωδ} − 1|`` over ``k ∈ [1−gain, 1+gain]``, ``|δ| <= delay·θ``.

    For ``ω·delay·θ <= π`` the maximum is at ``k = 1 + gain`` and the largest phase; beyond it
    the phase can reach π and the bound is ``2 + gain``.
    """
    dmax = delay * theta

    def lm(omega):
        omega = np.asarray(omega, dtype=float)
        phi = np.minimum(omega * dmax, np.pi)
        return np.abs((1.0 + gain) * np.exp(-1j * phi) - 1.0)

    return lm


def run(cases: list[Case] | None = None) -> dict:
    """Compute the design table and the robust-λ table."""
    cases = default_cases() if cases is None else cases
    rows, robust = [], []
    for case in cases:
        model = case.model
        fo = model if isinstance(model, FOPTD) else half_rule(model)
        lam = fo.theta  # the "tight" choice λ = θ (SIMC's τc = θ)
        w = frequency_grid(model, points=20000)
        imc = design_imc(model, lam)
        rules = {
            "imc (exact)": (None, imc.controller_response),
            "imc-pid eq.16": (imc_pid(fo.K, fo.T, fo.theta, lam), None),
            "imc-pid all-pass": (imc_pid(fo.K, fo.T, fo.theta, lam, variant="allpass"), None),
            "simc-pi": (simc_pi(fo.K, fo.T, fo.theta), None),
            "amigo-pi": (amigo_pi(fo.K, fo.T, fo.theta), None),
            "amigo-pid": (amigo_pid(fo.K, fo.T, fo.theta), None),
            "zn-pid": (ziegler_nichols(model), None),
        }
        for rule, (gains, response) in rules.items():
            if gains is not None and gains.td > 0.0:
                gains = gains.with_derivative_filter(DERIVATIVE_FILTER_N)
            m = loop_margins(response or gains.response, model, omega=w)
            rows.append({
                "process": case.name,
                "rule": rule,
                "kp": gains.kp if gains else float("nan"),
                "ti": gains.ti if gains else float("nan"),
                "td": gains.td if gains else float("nan"),
                "Ms": m.ms,
                "GM": m.gain_margin,
                "PM_deg": m.phase_margin_deg,
            })
        robust.append({
            "process": case.name,
            "foptd": f"K={fo.K:.3g} T={fo.T:.3g} θ={fo.theta:.3g}",
            "lambda_used": lam,
            "robust_lambda": robust_lambda(model, uncertainty=uncertainty_bound(model.delay)),
        })
    return {"rows": rows, "robust": robust}


def figure(cases: list[Case], out: Path) -> Path:
    """|S(jω)| of IMC and four rules for every process, one panel per process."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cases), figsize=(4 * len(cases), 3.4), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        model = case.model
        fo = model if isinstance(model, FOPTD) else half_rule(model)
        w = frequency_grid(model, points=2000, decades=2.0)
        g = model.frequency_response(w)
        imc = design_imc(model, fo.theta)
        ax.loglog(w, np.abs(imc.sensitivity(w)), label="imc (exact)", lw=2)
        for label, gains in (
            ("imc-pid eq.16", imc_pid(fo.K, fo.T, fo.theta, fo.theta)),
            ("simc-pi", simc_pi(fo.K, fo.T, fo.theta)),
            ("amigo-pid", amigo_pid(fo.K, fo.T, fo.theta)),
            ("zn-pid", ziegler_nichols(model)),
        ):
            gains = gains.with_derivative_filter(DERIVATIVE_FILTER_N) if gains.td else gains
            ax.loglog(w, 1.0 / np.abs(1.0 + gains.response(w) * g), label=label)
        ax.set_title(case.name, fontsize=9)
        ax.set_xlabel("ω (rad/s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("|S(jω)|")
    axes[0, -1].legend(fontsize=7)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "design_sensitivity.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
