"""In-flight faults: IMC, AIMC and PID landing with a fault, on the same seeds.

:func:`run` flies every fault of :data:`DEFAULT_FAULTS` with each pitch-rate controller ``n``
times in light turbulence over a calm mean wind, flare on, landing i of every cell with seed
``seed + i`` (the same gusts and sensor noise for every controller and every fault). Each cell
reports the safe-landing rate (:func:`safe`) with its Wilson 95 % interval, the mean and maximum
touchdown sink, the 95th percentile of the touchdown's distance from the aim point, and for
AIMC its internal model's gain at the loop bandwidth 1/λ0 just before the fault and at
touchdown beside the aircraft's (:func:`~aimc.uav.pitch_gain.pitch_rate_gain`), and the worst
relative error of that gain from 5 s after the fault to touchdown (the re-identification
measure). :func:`figure` draws one landing per fault (the pitch rate and its command, the
elevator, the model gain against the truth); :func:`engine_out_glide` says where a glide with
the engine out from a given height comes down.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..autoland import StandardTrack, design_autopilot, fly
from ..autoland.autopilot import REIDENTIFY
from ..autoland.runway import Runway
from ..campaigns.statistics import wilson_interval
from ..uav.faults import parse_faults
from ..uav.params import load_params
from ..uav.trim import trim
from .flare_study import CENTRELINE

#: The faults of the study (the command-line grammar of :func:`aimc.uav.faults.parse_fault`).
DEFAULT_FAULTS = ("elevator=0.5@h=30", "elevator=1.8@h=30", "elevator-rate=0.3@h=30",
                  "cg=0.1@t=20", "mass=-40@t=20", "icing=1@t=0", "engine=0@h=30",
                  "gyro-bias=0.02@h=30", "gyro-dropout=1@h=5", "altimeter-bias=0.5@t=0")
CONTROLLERS = ("imc", "aimc", "pid")
#: The cells of a fault: (controller, the autopilot's cascade anti-windup, AIMC re-identifying
#: with :data:`~aimc.autoland.autopilot.REIDENTIFY`), each controller as the autopilot flies it
#: by default (the anti-windup on), AIMC without the anti-windup beside, and AIMC with the
#: re-identification preset.
CELLS = (("imc", True, False), ("aimc", True, False), ("pid", True, False),
         ("aimc", False, False), ("aimc", True, True))
#: The label's suffix of a cell flown without the cascade anti-windup.
NO_ANTI_WINDUP = " without anti-windup"
#: The label's suffix of AIMC with the re-identification preset.
REIDENTIFYING = " re-identifying"
#: A safe landing touches down at most this fast (m/s).
SAFE_SINK = 1.5
#: Landings flown in one batch (recording AIMC's gains costs memory in proportion).
CHUNK = 200
#: Re-identification: the model's gain error is measured from this long after the fault (s).
SETTLE = 5.0


def safe(m: dict) -> bool:
    """A safe landing: touched down on the runway, no bounce, sink at most :data:`SAFE_SINK`,
    every wheel within :data:`~aimc.experiments.flare_study.CENTRELINE` of the centreline
    through the roll-out, upright (not tipped over)."""
    return bool(m["touched_down"] and m["on_runway"] and not m["bounced"]
                and m["sink_rate"] <= SAFE_SINK and m["max_wheel_offset"] <= CENTRELINE
                and not m["tipped_over"])


def settled_samples(res, member: int) -> tuple[float, np.ndarray]:
    """(the first fault's time, the indices of the recorded samples from :data:`SETTLE` after
    it to touchdown, in the air) of one member of a recorded landing; (NaN, no indices)
    without a fault."""
    t, s, m = res.t, res.series, res.metrics[member]
    times = res.fault_times[:, member] if res.fault_times is not None else np.array([])
    if not (times.size and np.isfinite(times).any()):
        return math.nan, np.array([], dtype=int)
    t_fault = float(np.nanmin(times))
    t_end = m["time"] if m["touched_down"] else float(t[-1])
    sel = (t >= t_fault + SETTLE) & (t < t_end) & (s["wow"][:, member] == 0)
    return t_fault, np.flatnonzero(sel)


def _gains(res, member: int, w_loop: float) -> dict:
    """AIMC's model gain and the true one just before the fault and at touchdown, and the worst
    relative error from :data:`SETTLE` after the fault to touchdown, of one member."""
    t, s, m = res.t, res.series, res.metrics[member]
    out = {"model before": math.nan, "true before": math.nan, "worst error": math.nan}
    t_fault, sel = settled_samples(res, member)
    mg, tg = s["model_gain"][:, member], s["true_gain"][:, member]
    if math.isfinite(t_fault):
        i = max(int(np.searchsorted(t, t_fault - 1e-6)) - 1, 0)  # the last sample before it
        out["model before"], out["true before"] = float(mg[i]), float(tg[i])
        if sel.size:
            out["worst error"] = float(np.max(np.abs(mg[sel] / tg[sel] - 1.0)))
    out["model at touchdown"] = m.get("model_gain", math.nan)
    out["true at touchdown"] = m.get("true_gain", math.nan)
    return out


def run_cell(spec: str, controller: str, n: int = 200, seed: int = 1, *,
             turbulence: str = "light", wind=(0.0, 0.0, 0.0), design=None,
             anti_windup: bool = True, reidentify: bool = False) -> tuple[dict, list]:
    """One cell: ``n`` landings of ``controller`` with the faults of ``spec`` (with the cascade
    anti-windup unless told not to; ``reidentify``: AIMC with the re-identification preset
    :data:`~aimc.autoland.autopilot.REIDENTIFY`); returns its row (:func:`summarise`) and the
    touchdown metrics."""
    n = _checks.integer("n", n, minimum=1)
    if _checks.boolean("reidentify", reidentify) and controller != "aimc":
        raise ValueError(f"reidentify is AIMC's preset; got controller={controller!r}")
    design = design or design_autopilot()
    faults = parse_faults(spec)
    metrics, gains = [], []
    for start in range(0, n, CHUNK):
        size = min(CHUNK, n - start)
        res = fly(controller, wind, turbulence, seed=seed + start, batch=size, design=design,
                  faults=faults, record=controller == "aimc", anti_windup=anti_windup,
                  aimc_options=REIDENTIFY if reidentify else None)
        metrics += res.metrics
        if controller == "aimc":
            gains += [_gains(res, i, 1.0 / design.lam_q) for i in range(size)]
    label = (controller.upper() + ("" if anti_windup else NO_ANTI_WINDUP)
             + (REIDENTIFYING if reidentify else ""))
    return summarise(spec, label, metrics, gains), metrics


def summarise(spec: str, controller: str, metrics: list[dict], gains: list[dict]) -> dict:
    """A cell's row (``controller`` its label, e.g. ``"AIMC"``): the safe-landing rate (%) with
    its Wilson 95 % interval, the sink and
    distance statistics over the touchdowns, and AIMC's gains (medians over the landings)."""
    n = len(metrics)
    k = sum(safe(m) for m in metrics)
    lo, hi = wilson_interval(k, n)
    down = [m for m in metrics if m["touched_down"]]
    sink = np.array([m["sink_rate"] for m in down]) if down else np.array([math.nan])
    x = np.array([m["x"] for m in down]) if down else np.array([math.nan])
    row = {"fault": spec, "controller": controller, "landings": n,
           "touched down": len(down), "safe %": 100.0 * k / n,
           "safe 95 % interval": f"{100 * lo:.1f}–{100 * hi:.1f}",
           "safe low": 100 * lo, "safe high": 100 * hi,
           "on runway %": 100.0 * np.mean([m["on_runway"] for m in metrics]),
           "bounced %": 100.0 * np.mean([m["bounced"] for m in metrics]),
           "mean sink (m/s)": float(np.mean(sink)), "max sink (m/s)": float(np.max(sink)),
           "p95 abs x (m)": float(np.percentile(np.abs(x), 95)),
           "mean x (m)": float(np.mean(x))}
    for key in ("model before", "true before", "model at touchdown", "true at touchdown",
                "worst error"):
        vals = np.array([g[key] for g in gains], dtype=float)
        row[f"{key}"] = float(np.nanmedian(vals)) if np.isfinite(vals).any() else math.nan
    if gains:
        worst = np.array([g["worst error"] for g in gains], dtype=float)
        row["worst error max"] = float(np.nanmax(worst)) if np.isfinite(worst).any() else math.nan
    else:
        row["worst error max"] = math.nan
    return row


def run(faults=DEFAULT_FAULTS, n: int = 200, seed: int = 1, *, target_n: int = 1000,
        target_fault: str = "elevator=0.5@h=30", progress=None) -> list[dict]:
    """Every fault × cell of :data:`CELLS`, ``n`` landings a cell (``target_n`` for
    ``target_fault``, the study's target); ``progress(text)`` is called after each cell."""
    design = design_autopilot()
    rows = []
    for spec in faults:
        for ctrl, anti_windup, reidentify in CELLS:
            size = target_n if spec == target_fault else n
            row, _ = run_cell(spec, ctrl, size, seed, design=design, anti_windup=anti_windup,
                              reidentify=reidentify)
            rows.append(row)
            if progress is not None:
                progress(f"{spec} {row['controller']}: {row['safe %']:.1f} % safe of {size}")
    return rows


#: The columns of the study's table (the rest stay in the CSV).
COLUMNS = ("fault", "controller", "landings", "safe %", "safe 95 % interval", "bounced %",
           "mean sink (m/s)", "max sink (m/s)", "p95 abs x (m)", "model before", "true before",
           "model at touchdown", "true at touchdown", "worst error")


def comparisons(rows: list[dict]) -> list[dict]:
    """Per fault, AIMC's safe-landing rate against fixed IMC's and PID's: the difference and
    the two rates' combined 95 % uncertainty (the half-widths of their Wilson intervals added in
    quadrature), and whether AIMC is below IMC by more than it."""
    out = []
    by = {(r["fault"], r["controller"]): r for r in rows}
    for spec in dict.fromkeys(r["fault"] for r in rows):
        a, i = by.get((spec, "AIMC")), by.get((spec, "IMC"))
        if a is None or i is None:
            continue
        half = math.hypot((a["safe high"] - a["safe low"]) / 2,
                          (i["safe high"] - i["safe low"]) / 2)
        diff = a["safe %"] - i["safe %"]
        p = by.get((spec, "PID"))
        w = by.get((spec, "AIMC" + NO_ANTI_WINDUP))
        r = by.get((spec, "AIMC" + REIDENTIFYING))
        out.append({"fault": spec, "AIMC safe %": a["safe %"], "IMC safe %": i["safe %"],
                    "PID safe %": p["safe %"] if p else math.nan,
                    "AIMC" + NO_ANTI_WINDUP + " safe %": w["safe %"] if w else math.nan,
                    "AIMC" + REIDENTIFYING + " safe %": r["safe %"] if r else math.nan,
                    "AIMC − IMC (points)": diff, "combined 95 % (points)": half,
                    "AIMC below IMC beyond it": bool(diff < -half)})
    return out


def engine_out_glide(height: float = 30.0, params=None, track: StandardTrack | None = None,
                     runway: Runway | None = None, shift: float | None = None) -> dict:
    """Where a glide with the engine out from ``height`` (m, the main wheels on the track's
    steep segment) comes down: the still-air glide angle at the track's airspeed with zero
    thrust (the flight-path angle at which the trim's throttle is 0, by root search), the
    lift-to-drag ratio it implies, the ground distance to touchdown and how far short of the
    threshold that is. ``shift`` (m) is how far the glide path is moved back (default the
    flare's, as flown)."""
    params = params or load_params()
    track = track or StandardTrack()
    runway = runway or Runway()
    if shift is None:
        shift = design_autopilot(params, track=track).flare_touchdown.offset
    v = track.ground_speed

    def throttle(g):  # the trim's throttle; −1 where even idle is too much (trim refuses)
        try:
            return trim(params, v, g, height).throttle
        except ValueError:
            return -1.0

    gamma = brentq(throttle, -0.25, 0.0, xtol=1e-10)
    x_fault = track.shallow_start - (height - track.shallow_height) / track.steep_slope - shift
    distance = height / math.tan(-gamma)
    return {"height (m)": height, "airspeed (m/s)": v, "glide angle (°)": math.degrees(gamma),
            "lift to drag": 1.0 / math.tan(-gamma), "sink rate (m/s)": -v * math.sin(gamma),
            "fault at x (m)": x_fault, "glide distance (m)": distance,
            "touchdown x (m)": x_fault + distance, "threshold x (m)": runway.threshold,
            "short of the threshold (m)": runway.threshold - (x_fault + distance),
            "track's glide angle (°)": -math.degrees(math.atan(track.steep_slope))}


def figure(spec: str, path: Path, seed: int = 1, turbulence: str = "light") -> Path:
    """One landing of AIMC and of fixed IMC with the faults of ``spec`` (same seed): the pitch
    rate and its command, the elevator, and the internal models' gains at 1/λ0 against the
    aircraft's, from 15 s before the first fault to touchdown."""
    import matplotlib.pyplot as plt

    design = design_autopilot()
    faults = parse_faults(spec)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    t_fault = math.nan
    for ctrl, color in (("imc", "tab:red"), ("aimc", "tab:blue")):
        res = fly(ctrl, (0.0, 0.0, 0.0), turbulence, seed=seed, design=design, faults=faults)
        s, t, m = res.series, res.t, res.metrics[0]
        t_fault = float(np.nanmin(res.fault_times[:, 0])) if len(faults) else math.nan
        t_end = m["time"] if m["touched_down"] else float(t[-1])
        start = t_fault - 15.0 if math.isfinite(t_fault) else 0.0
        sel = (t >= start) & (t <= t_end)
        label = ctrl.upper()
        axes[0].plot(t[sel], np.degrees(s["q"][sel, 0]), color=color, lw=0.7, label=f"{label} q")
        if ctrl == "aimc":
            axes[0].plot(t[sel], np.degrees(s["q_cmd"][sel, 0]), color="k", lw=0.7, ls=":",
                         label="AIMC q command")
        axes[1].plot(t[sel], s["elevator"][sel, 0], color=color, lw=0.8, label=label)
        axes[2].plot(t[sel], s["model_gain"][sel, 0], color=color, lw=1.0,
                     label=f"{label} internal model")
        if ctrl == "aimc":
            axes[2].plot(t[sel], s["true_gain"][sel, 0], color="k", lw=1.0, ls="--",
                         label="aircraft (truth)")
    for ax, lab in zip(axes, ("pitch rate (°/s)", "elevator (°)", "gain at 1/λ0"), strict=True):
        if math.isfinite(t_fault):
            ax.axvline(t_fault, color="0.5", lw=0.8)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title(f"Fault {spec} ({turbulence} turbulence, seed {seed}; grey line: the "
                      "fault)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def figure_name(spec: str) -> str:
    """A file name for the figure of ``spec`` (``fault_elevator_0.5_h30.png``)."""
    safe_text = spec.replace("=", "_").replace("@", "_").replace("+", "__")
    return "fault_" + "".join(c for c in safe_text if c.isalnum() or c in "._-") + ".png"
