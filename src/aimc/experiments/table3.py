"""The paper's Table 3 and Figures 6–17: IMC and AIMC landings in three winds.

Winds (NED, m/s) as in the paper: calm, (6, 10, 0) — a 6 m/s tailwind with 10 m/s from the west,
which the paper calls "windward" — and (−6, −10, 0), a 6 m/s headwind with 10 m/s from the east
("headwind"). The runway heads north, so with a 45 m/s ground speed the airspeeds are 45,
√(39² + 10²) = 40.3 and √(51² + 10²) = 52.0 m/s. The same seed (sensor noise) for IMC and AIMC.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..autoland import StandardTrack, design_autopilot, fly

WINDS = {"calm": (0.0, 0.0, 0.0), "windward": (6.0, 10.0, 0.0), "headwind": (-6.0, -10.0, 0.0)}
CONTROLLERS = ("imc", "aimc")

#: The paper's Table 3: landing coordinates (x, y), airspeed, ground speed, pitch (°).
PAPER = {
    ("imc", "calm"): (110.0, 1.0, 45.0, 45.0, 1.6),
    ("aimc", "calm"): (0.3, 0.6, 45.0, 45.0, 1.6),
    ("imc", "windward"): (12.0, 3.5, 40.5, 45.0, 2.5),
    ("aimc", "windward"): (-27.0, 3.2, 40.5, 45.0, 2.5),
    ("imc", "headwind"): (206.0, -1.6, 52.0, 46.0, 0.2),
    ("aimc", "headwind"): (25.0, -1.0, 51.5, 45.5, 0.2),
}

#: Figure numbers of the paper per wind: height, airspeed/ground speed, sink rate, pitch.
FIGURES = {"calm": (6, 7, 8, 9), "windward": (10, 11, 12, 13), "headwind": (14, 15, 16, 17)}


def expected_airspeed(wind) -> float:
    """|ground velocity − wind| for 45 m/s north."""
    return math.hypot(45.0 - wind[0], wind[1])


def run(seed: int = 0) -> tuple[list[dict], dict]:
    """Fly the six landings; returns the table rows and the results for the figures."""
    design = design_autopilot()
    rows, results = [], {}
    for wname, wind in WINDS.items():
        for ctrl in CONTROLLERS:
            res = fly(ctrl, wind, design=design, seed=seed, flare=False)
            m = res.metrics[0]
            px, py, pva, pvg, ppitch = PAPER[ctrl, wname]
            rows.append({
                "method": ctrl.upper(), "wind": f"({wind[0]:g},{wind[1]:g},{wind[2]:g})",
                "x": m["x"], "y": m["y"], "airspeed": m["airspeed"],
                "ground_speed": m["ground_speed"], "pitch_deg": m["pitch_deg"],
                "sink_rate": m["sink_rate"], "bank_deg": m["bank_deg"],
                "bounced": m["bounced"], "rollout_distance": m["rollout_distance"],
                "time": m["time"], "q_rms_error": m["q_rms_error"],
                "airspeed_expected": expected_airspeed(wind),
                "paper_x": px, "paper_y": py, "paper_airspeed": pva,
                "paper_ground_speed": pvg, "paper_pitch_deg": ppitch,
            })
            results[ctrl, wname] = res
    return rows, results


def write_csv(rows: list[dict], path: Path) -> Path:
    """``table3.csv``."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def markdown(rows: list[dict]) -> str:
    """Our Table 3 beside the paper's."""
    lines = ["| Method | Wind | Landing coordinates (x, y) | Air speed | Ground speed "
             "| Pitch (°) | Sink (m/s) | Paper: coordinates | Paper: air / ground speed "
             "| Paper: pitch |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['wind']} | ({r['x']:.2f}, {r['y']:.2f}) | "
            f"{r['airspeed']:.1f} | {r['ground_speed']:.1f} | {r['pitch_deg']:.2f} | "
            f"{r['sink_rate']:.2f} | ({r['paper_x']:g}, {r['paper_y']:g}) | "
            f"{r['paper_airspeed']:g} / {r['paper_ground_speed']:g} | {r['paper_pitch_deg']:g} |")
    return "\n".join(lines)


def figures(results: dict, out: Path) -> list[Path]:
    """Figures 6–17: height, airspeed and ground speed, sink rate and pitch against time."""
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    panels = (("height", "height of the main wheels (m)", ("height",)),
              ("speed", "speed (m/s)", ("airspeed", "ground_speed")),
              ("sink", "sink rate (m/s)", ("sink_rate",)),
              ("pitch", "pitch (°)", ("pitch",)))
    for wname, numbers in FIGURES.items():
        for number, (key, label, signals) in zip(numbers, panels, strict=True):
            fig, ax = plt.subplots(figsize=(7, 3.6))
            for ctrl, color in (("imc", "tab:red"), ("aimc", "tab:blue")):
                res = results[ctrl, wname]
                for sig, ls in zip(signals, ("-", "--"), strict=False):
                    ax.plot(res.t, res.series[sig][:, 0], color=color, ls=ls, lw=1.0,
                            label=f"{ctrl.upper()} {sig.replace('_', ' ')}")
            if key == "height":
                ref = results["aimc", wname]
                ax.plot(ref.t, StandardTrack().height(ref.series["north"][:, 0]), color="k",
                        ls=":", lw=1.0, label="standard track (Table 2)")
                ax.set_ylim(-1, 105)
            if key == "sink":
                ax.set_ylim(-1, 4)
            if key == "pitch":
                ax.axhspan(0, 6, color="0.9", zorder=0, label="touchdown band 0–6°")
            ax.set_xlabel("t (s)")
            ax.set_ylabel(label)
            ax.set_title(f"Figure {number}: {wname}, wind {WINDS[wname]}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            path = out / f"fig{number:02d}_{key}_{wname}.png"
            fig.savefig(path, dpi=100)
            plt.close(fig)
            paths.append(path)
    paths.append(q_tracking_figure(results, out / "q_tracking_windward.png"))
    return paths


def q_tracking_figure(results: dict, path: Path, wind: str = "windward",
                      window=(46.0, 58.0)) -> Path:
    """The pitch-rate loop at the break from the steep to the shallow descent: command and
    response, IMC against AIMC."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for ax, ctrl, color in zip(axes, ("imc", "aimc"), ("tab:red", "tab:blue"), strict=True):
        res = results[ctrl, wind]
        sel = (res.t >= window[0]) & (res.t <= window[1])
        rms = math.degrees(res.metrics[0]["q_rms_error"])
        ax.plot(res.t[sel], np.degrees(res.series["q_cmd"][sel, 0]), color="k", lw=1.0,
                ls="--", label="q command")
        ax.plot(res.t[sel], np.degrees(res.series["q"][sel, 0]), color=color, lw=1.0,
                label=f"{ctrl.upper()} q (rms error over the flight {rms:.2f} °/s)")
        ax.set_ylabel("pitch rate (°/s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title(f"Pitch-rate loop at the start of the shallow descent, {wind} "
                      f"{WINDS[wind]}", fontsize=9)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
