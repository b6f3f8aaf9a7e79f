"""The paper's §3.1 experiment (Figure 4): recursive least squares on a second-order ARX process.

``y(k) = −1.5 y(k−1) − 0.6 y(k−2) + 2 u(k−1) − 1.4 u(k−2)``, θ = [1.5, 0.6, 2, −1.4]. The input
is a square wave of amplitude 1 plus zero-mean white noise (the paper's "input noise", known to
the estimator since it is part of the applied input). The paper does not give the square wave's
period, the noise level or F0; the defaults here (period 10 samples, σ = 0.1, F0 = 1000·I,
θ̂(0) = 0) are stated in the output.

With ``output_noise_std > 0`` the measured output carries white noise as well. Plain least
squares is then biased (the equation error A(q⁻¹)v is correlated with the regressor); the
instrumental-variable estimator is run beside it on the same data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..adaptation.identification import ARXEstimator, InstrumentalVariableARX
from ..models.arx import ARX

PAPER_PROCESS = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)
NAMES = ("a1", "a2", "b1", "b2")
TOLERANCE = 0.01  # "converged": every estimate within 1 % of its true value


def square_wave(steps: int, period: int) -> np.ndarray:
    """±1 square wave of ``period`` >= 2 samples per cycle, starting high: high for the first
    ⌈period/2⌉ samples of each cycle (an odd period has one more high sample than low ones).

    >>> square_wave(7, 3).tolist()
    [1.0, 1.0, -1.0, 1.0, 1.0, -1.0, 1.0]
    """
    if isinstance(period, bool) or not isinstance(period, int | np.integer) or period < 2:
        raise ValueError(f"period must be an integer >= 2 (samples per cycle); got {period!r}")
    k = np.arange(steps)
    return np.where(2 * (k % period) < period, 1.0, -1.0)


def converged_step(history: np.ndarray, theta: np.ndarray, tol: float = TOLERANCE):
    """First step after which every estimate stays within ``tol`` (relative) of the truth.

    ``history[k - 1]`` is the estimate after step k. Returns None if the last estimate is not
    within tolerance.
    """
    ok = np.all(np.abs(history - theta) <= tol * np.abs(theta), axis=1)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return int(bad[-1] + 2) if bad.size else 1


def run(noise_std: float = 0.1, output_noise_std: float = 0.0, seed: int = 0,
        steps: int = 50, period: int = 10, f0: float = 1000.0) -> dict:
    """Run the experiment; returns a JSON-ready dict (histories as lists)."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1; got {steps}")
    square = square_wave(steps + 1, period)  # checks period
    if noise_std < 0 or output_noise_std < 0:
        raise ValueError("noise_std and output_noise_std must be >= 0")
    rng = np.random.default_rng(seed)
    u = square + noise_std * rng.standard_normal(steps + 1)
    y = PAPER_PROCESS.simulate(u)
    y_meas = y + output_noise_std * rng.standard_normal(steps + 1)
    theta = PAPER_PROCESS.theta
    rls = ARXEstimator(2, 2, 1, f0=f0)
    rls.update(0.0, y_meas[0])  # k = 0 records y(0); its regressor is zero
    hist = np.array([rls.update(u[k - 1], y_meas[k]) for k in range(1, steps + 1)])
    result = {
        "theta_true": theta.tolist(),
        "theta_final": hist[-1].tolist(),
        "converged_step": converged_step(hist, theta),
        "paper_converged_step": 7,
        "error_rls": float(np.max(np.abs(hist[-1] - theta) / np.abs(theta))),
        "options": {
            "noise_std": noise_std, "output_noise_std": output_noise_std, "seed": seed,
            "steps": steps, "period": period, "f0": f0, "theta0": [0.0] * 4,
        },
        "history": hist.tolist(),
    }
    if output_noise_std > 0.0:
        iv = InstrumentalVariableARX(2, 2, 1, f0=f0)
        iv.update(0.0, y_meas[0])
        hist_iv = np.array([iv.update(u[k - 1], y_meas[k]) for k in range(1, steps + 1)])
        result.update({
            "theta_final_iv": hist_iv[-1].tolist(),
            "converged_step_iv": converged_step(hist_iv, theta),
            "error_iv": float(np.max(np.abs(hist_iv[-1] - theta) / np.abs(theta))),
            "history_iv": hist_iv.tolist(),
        })
    return result


def figures(result: dict, out: Path) -> list[Path]:
    """Figure 4 (estimates against the true values) and, with output noise, RLS beside IV."""
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    hist = np.asarray(result["history"])
    theta = np.asarray(result["theta_true"])
    k = np.arange(1, hist.shape[0] + 1)
    paths = []
    fig, ax = plt.subplots(figsize=(7, 4))
    for j, name in enumerate(NAMES):
        line, = ax.plot(k, hist[:, j], marker="." if k.size <= 200 else None,
                        label=f"{name} estimate")
        ax.axhline(theta[j], color=line.get_color(), ls="--", lw=0.8)
    if result["converged_step"] is not None:
        ax.axvline(result["converged_step"], color="k", lw=0.8, ls=":",
                   label=f"within 1 % from step {result['converged_step']}")
    ax.set_xlabel("step k")
    ax.set_ylabel("parameter")
    ax.set_title("RLS on the paper's ARX process (dashed: true values)")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out / "fig4_rls.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    if "history_iv" in result:
        hist_iv = np.asarray(result["history_iv"])
        fig, axes = plt.subplots(2, 2, figsize=(9, 5.5), sharex=True)
        for j, ax in enumerate(axes.ravel()):
            ax.plot(k, hist[:, j], label="least squares", lw=1)
            ax.plot(k, hist_iv[:, j], label="instrumental variables", lw=1)
            ax.axhline(theta[j], color="k", ls="--", lw=0.8, label="true")
            ax.set_title(NAMES[j])
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        for ax in axes[1]:
            ax.set_xlabel("step k")
        sigma = result["options"]["output_noise_std"]
        fig.suptitle(f"Output noise σ = {sigma:g}: least squares is biased, IV is not")
        fig.tight_layout()
        paths.append(out / "rls_bias.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths
