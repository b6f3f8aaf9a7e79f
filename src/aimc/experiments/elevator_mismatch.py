"""Where adaptation matters: landings with an elevator stronger or weaker than the design's.

The autopilot is designed once, for the healthy aircraft (the pitch-rate IMC's internal model
at cruise, the outer loops on the landing model with that inner loop closed). The aircraft then
flies with its elevator effectiveness (Cmδe, CLδe, CDδe) scaled by ``k`` — a damaged or iced
surface for k < 1, a larger one for k > 1 — so the internal model's gain is off by 1/k on top of
the cruise-to-landing mismatch. For each k and each pitch-rate controller: the touchdown, the
pitch-rate tracking error, and for AIMC the gain of its internal model at the loop bandwidth
1/λ at touchdown beside the true one (the landing condition's linear model at the same
frequency).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..autoland import StandardTrack, design_autopilot, fly
from ..uav import linearize, load_params, trim

FACTORS = (0.6, 0.7, 0.8, 1.0, 1.5, 2.5)
CONTROLLERS = ("imc", "aimc", "pid")
SURFACE_KEYS = ("Cmde", "CLde", "CDde")


def scaled(params, k: float):
    """``params`` with the elevator effectiveness scaled by ``k``."""
    aero = params["aero"]
    return params.with_values(aero={key: aero[key] * k for key in SURFACE_KEYS})


def true_gain(params, w: float) -> float:
    """|q/δe(jw)| of the shallow final descent (45 m/s, 0.5 m/s sink, 5 m)."""
    point = trim(params, 45.0, -math.atan(0.5 / 45.0), 5.0)
    return float(abs(linearize(point, params).q_over_de()(1j * w)))


def run(factors=FACTORS, wind=(0.0, 0.0, 0.0), seed: int = 0) -> list[dict]:
    """One landing per factor and controller, the same seed for all."""
    params = load_params()
    design = design_autopilot(params)
    w = 1.0 / design.lam_q
    nominal_gain = float(abs(design.arx_nominal.frequency_response([w])[0]))
    rows = []
    for k in factors:
        p = scaled(params, k)
        truth = true_gain(p, w)
        for ctrl in CONTROLLERS:
            m = fly(ctrl, wind, params=p, design=design, seed=seed, record=False,
                    flare=False).metrics[0]
            rows.append({
                "elevator k": k, "method": ctrl.upper(),
                "x (m)": m.get("x", math.nan), "sink (m/s)": m.get("sink_rate", math.nan),
                "pitch (°)": m.get("pitch_deg", math.nan), "bounced": m["bounced"],
                "q rms (°/s)": math.degrees(m["q_rms_error"]),
                "model gain at 1/λ": m.get("model_gain", nominal_gain if ctrl == "imc"
                                           else math.nan),
                "true gain at 1/λ": truth,
            })
    return rows


def figure(rows: list[dict], path: Path) -> Path:
    """Touchdown x, sink rate and pitch-rate error against the elevator factor."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    colors = {"IMC": "tab:red", "AIMC": "tab:blue", "PID": "tab:green"}
    for method, color in colors.items():
        sel = [r for r in rows if r["method"] == method]
        k = [r["elevator k"] for r in sel]
        for ax, key in zip(axes, ("x (m)", "sink (m/s)", "q rms (°/s)"), strict=True):
            ax.plot(k, [r[key] for r in sel], "o-", color=color, lw=1.0, ms=4, label=method)
    for ax, key in zip(axes, ("touchdown x from the aim point (m)", "sink rate (m/s)",
                              "pitch-rate rms error (°/s)"), strict=True):
        ax.set_xscale("log")
        ax.minorticks_off()
        ax.set_xticks(sorted({r["elevator k"] for r in rows}))
        ax.set_xticklabels([f"{k:g}" for k in sorted({r["elevator k"] for r in rows})])
        ax.set_xlabel("elevator effectiveness k (design: 1)")
        ax.set_ylabel(key)
        ax.grid(alpha=0.3)
    axes[1].axhline(0.6, color="k", lw=0.8, ls=":")
    axes[0].legend(fontsize=7)
    fig.suptitle("Landing with an elevator stronger or weaker than designed (calm air)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path



def time_series_figure(path: Path, k: float = 0.6, wind=(0.0, 0.0, 0.0)) -> Path:
    """The final approach with the elevator at ``k``: height against the track, and the
    pitch-rate loop, fixed IMC beside AIMC."""
    import matplotlib.pyplot as plt

    params = load_params()
    design = design_autopilot(params)
    p = scaled(params, k)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for ctrl, color in (("imc", "tab:red"), ("aimc", "tab:blue")):
        res = fly(ctrl, wind, params=p, design=design, flare=False)
        s, t = res.series, res.t
        sel = (t > 40.0) & (s["wow"][:, 0] == 0)
        track = StandardTrack().height(s["north"][:, 0])
        axes[0].plot(t[sel], s["height"][sel, 0], color=color, lw=1.0, label=ctrl.upper())
        axes[1].plot(t[sel], s["sink_rate"][sel, 0], color=color, lw=1.0, label=ctrl.upper())
        axes[2].plot(t[sel], np.degrees(s["q"][sel, 0] - s["q_cmd"][sel, 0]), color=color,
                     lw=0.8, label=ctrl.upper())
    axes[0].plot(t[sel], track[sel], color="k", ls=":", lw=1.0, label="standard track")
    axes[0].set_ylabel("wheel height (m)")
    axes[1].set_ylabel("sink rate (m/s)")
    axes[2].set_ylabel("q − q command (°/s)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title(f"Final approach with the elevator at {k:g}× its design effectiveness "
                      "(calm air)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
