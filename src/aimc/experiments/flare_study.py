"""The flare in turbulence: IMC, AIMC and PID with and without it, on the same seeds.

:func:`monte_carlo` flies each cell (wind × controller × flare on/off) ``n`` times in one batch,
landing i of every cell with seed ``seed + i`` (the same gusts and sensor noise for every
controller and for both modes), and summarises the touchdowns (:func:`summarise`).
:func:`targets` sets the summaries beside the flare's targets, :func:`figure` draws the flare
(height, sink rate and pitch against the distance from the aim point, several seeds).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import _checks
from ..autoland import StandardTrack, design_autopilot, fly
from ..autoland.autopilot import TAIL_MARGIN
from ..autoland.runway import FIRM_SINK
from ..campaigns.statistics import wilson_interval
from ..uav.gear import pitch_limits
from ..uav.params import load_params
from .table3 import WINDS

CONTROLLERS = ("imc", "aimc", "pid")
#: Wheels within this distance (m) of the centreline through the roll-out count as kept on the
#: runway's centre.
CENTRELINE = 10.0
#: The statistics of :func:`summarise` after the counts (nan for a cell without touchdowns).
_SUMMARY = ("on runway %", "bounced %", "bounce 95 % interval", "mean sink (m/s)",
            "p99 sink (m/s)", "max sink (m/s)", "firm %", "mean x (m)", "p95 abs x (m)",
            "max abs y (m)", "pitch min (°)", "pitch max (°)", "pitch in band %",
            "mean abs drift (m/s)", "wing-tip strike %", "tipped over %",
            "stopped within 10 m of the centreline %")


def pitch_band(params=None) -> tuple[float, float]:
    """The touchdown pitch band (°): from the nose-wheel-first attitude to the tail-strike
    attitude less :data:`~aimc.autoland.autopilot.TAIL_MARGIN`."""
    low, high = pitch_limits(params or load_params())
    return math.degrees(low), math.degrees(high - TAIL_MARGIN)


def summarise(metrics: list[dict], band: tuple[float, float]) -> dict:
    """One cell's touchdown statistics: the landings and how many touched down within the run's
    time limit, then rates in % and statistics over those that touched down (the Wilson 95 %
    interval of the bounce rate with them)."""
    n = len(metrics)
    ms = [m for m in metrics if m["touched_down"]]
    k = len(ms)
    if not k:
        return {"landings": n, "touched down": 0,
                **{key: "nan–nan" if key.endswith("interval") else math.nan for key in _SUMMARY}}

    def col(key):
        return np.array([m[key] for m in ms], dtype=float)

    def rate(flags):
        return 100.0 * float(np.mean(flags))

    sink, x, y, pitch = col("sink_rate"), col("x"), col("y"), col("pitch_deg")
    bounced = int(sum(m["bounced"] for m in ms))
    lo, hi = wilson_interval(bounced, k)
    return {
        "landings": n, "touched down": k,
        "on runway %": rate([m["on_runway"] for m in ms]),
        "bounced %": 100.0 * bounced / k,
        "bounce 95 % interval": f"{100 * lo:.2f}–{100 * hi:.2f}",
        "mean sink (m/s)": float(np.mean(sink)),
        "p99 sink (m/s)": float(np.percentile(sink, 99)),
        "max sink (m/s)": float(np.max(sink)),
        "firm %": rate(sink > FIRM_SINK),
        "mean x (m)": float(np.mean(x)),
        "p95 abs x (m)": float(np.percentile(np.abs(x), 95)),
        "max abs y (m)": float(np.max(np.abs(y))),
        "pitch min (°)": float(pitch.min()),
        "pitch max (°)": float(pitch.max()),
        "pitch in band %": rate((pitch >= band[0]) & (pitch <= band[1])),
        "mean abs drift (m/s)": float(np.mean(np.abs(col("drift_velocity")))),
        "wing-tip strike %": rate([m["wing_strike"] for m in ms]),
        "tipped over %": rate([m["tipped_over"] for m in ms]),
        "stopped within 10 m of the centreline %": rate(
            [m["stopped_on_runway"] and m["max_wheel_offset"] <= CENTRELINE for m in ms]),
    }


def monte_carlo(n: int = 200, turbulence: str = "light", seed: int = 1,
                controllers=CONTROLLERS, winds=None, flare_modes=(False, True),
                design=None) -> tuple[list[dict], dict]:
    """Every wind × controller × flare mode flown ``n`` times, landing i with seed
    ``seed + i`` in every cell. Returns one row per cell (``wind, controller, flare,
    turbulence`` and the columns of :func:`summarise`) and the touchdown points
    ``{(controller, wind, flare): (x, sink rate)}`` for :func:`scatter_figure`."""
    design = design or design_autopilot()
    band = pitch_band()
    winds = WINDS if winds is None else winds
    rows, points = [], {}
    for wname, wind in winds.items():
        for ctrl in controllers:
            for flare in flare_modes:
                res = fly(ctrl, wind, turbulence, seed=seed, batch=n, design=design,
                          record=False, flare=flare)
                rows.append({"wind": wname, "controller": ctrl.upper(), "flare": flare,
                             "turbulence": turbulence, **summarise(res.metrics, band)})
                ms = [m for m in res.metrics if m["touched_down"]]
                points[ctrl, wname, flare] = (np.array([m["x"] for m in ms]),
                                              np.array([m["sink_rate"] for m in ms]))
    return rows, points


def scatter_figure(points: dict, path: Path, turbulence: str = "light",
                   controller: str = "aimc") -> Path:
    """Touchdown points (x against sink rate) of one controller per wind, with and without
    the flare."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    winds = sorted({w for (_, w, _) in points}, key=list(WINDS).index)
    fig, axes = plt.subplots(1, len(winds), figsize=(11, 3.6), sharey=True, squeeze=False)
    for ax, wname in zip(axes[0], winds, strict=True):
        for flare, color in ((False, "tab:red"), (True, "tab:blue")):
            if (controller, wname, flare) not in points:
                continue
            x, sink = points[controller, wname, flare]
            ax.scatter(x, sink, s=6, alpha=0.5, color=color,
                       label=f"{controller.upper()}, " + ("flare" if flare else "no flare"))
        ax.axvspan(-25, 25, color="0.92", zorder=0)
        ax.axhline(FIRM_SINK, color="k", lw=0.8, ls=":")
        ax.set_title(f"{wname} {WINDS[wname]}, {turbulence} turbulence", fontsize=9)
        ax.set_xlabel("touchdown x from the aim point (m)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("sink rate at touchdown (m/s)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


#: The flare's targets per turbulence, for AIMC with the flare: (column, limit, kind) with kind
#: "max" (the value must not exceed the limit) or "min".
TARGETS = {
    "none": (("p95 abs x (m)", 5.0, "max"), ("max abs y (m)", 1.0, "max"),
             ("max sink (m/s)", 0.4, "max"), ("pitch in band %", 100.0, "min"),
             ("bounced %", 0.0, "max")),
    "light": (("bounced %", 1.0, "max"), ("p99 sink (m/s)", 1.0, "max"),
              ("mean sink (m/s)", 0.45, "max"), ("p95 abs x (m)", 25.0, "max"),
              ("max abs y (m)", 1.5, "max"), ("pitch in band %", 99.0, "min")),
    "moderate": (("bounced %", 3.0, "max"), ("p99 sink (m/s)", 1.5, "max"),
                 ("tipped over %", 0.0, "max"),
                 ("stopped within 10 m of the centreline %", 99.9, "min")),
}


def targets(rows: list[dict], controllers=("AIMC",)) -> list[dict]:
    """The flare's targets beside the measured values of the flare rows of ``rows`` (with
    turbulence "none" the still-air targets hold for every controller)."""
    out = []
    for r in rows:
        if not r["flare"]:
            continue
        turb = r["turbulence"]
        if turb != "none" and r["controller"] not in controllers:
            continue
        for key, limit, kind in TARGETS.get(turb, ()):
            value = r[key]
            met = value <= limit if kind == "max" else value >= limit
            out.append({"turbulence": turb, "wind": r["wind"], "controller": r["controller"],
                        "target": f"{key} {'≤' if kind == 'max' else '≥'} {limit:g}",
                        "measured": value, "met": bool(met)})
    return out


def figure(path: Path, members: int = 8, turbulence: str = "light", seed: int = 1,
           wind=(0.0, 0.0, 0.0), design=None) -> Path:
    """The flare against the paper's track: height, sink rate and pitch against the distance
    from the aim point for ``members`` AIMC landings in turbulence (the same seeds with and
    without the flare) and, in black, one in still air."""
    import matplotlib.pyplot as plt

    design = design or design_autopilot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 2, figsize=(10, 7.5), sharex=True, sharey="row")
    for col, flare in enumerate((False, True)):
        turbulent = fly("aimc", wind, turbulence, seed=seed, batch=members, design=design,
                        flare=flare)
        calm = fly("aimc", wind, "none", seed=seed, design=design, flare=flare)
        for res, style in ((turbulent, {"lw": 0.7}), (calm, {"lw": 1.6, "color": "k"})):
            s = res.series
            for k in range(s["north"].shape[1]):
                air = ~s["wow"][:, k].astype(bool)
                last = int(np.argmin(air)) if not air.all() else len(air)
                sl = slice(max(0, last - 400), last + 25)  # the last 8 s, half a second after
                x = s["north"][sl, k]
                axes[0, col].plot(x, s["height"][sl, k], **style)
                axes[1, col].plot(x, s["sink_rate"][sl, k], **style)
                axes[2, col].plot(x, s["pitch"][sl, k], **style)
        xs = np.linspace(-360.0, 100.0, 200)
        track = StandardTrack()
        shift = design.flare_touchdown.offset if flare else 0.0
        axes[0, col].plot(xs, track.height(xs + shift), "k:", lw=1.0,
                          label="glide path")
        axes[0, col].set_title(("with the flare" if flare else "Table 2's track, no flare")
                               + f" — AIMC, {turbulence} turbulence, wind {tuple(wind)}",
                               fontsize=9)
        axes[0, col].legend(fontsize=7)
    band = pitch_band()
    for ax in axes[2]:
        ax.axhspan(*band, color="0.92", zorder=0)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.axvline(0.0, color="k", lw=0.6)
    axes[0, 0].set_xlim(-250.0, 100.0)
    axes[0, 0].set_ylim(-0.1, 2.5)
    axes[1, 0].set_ylim(-0.5, 2.0)
    axes[0, 0].set_ylabel("main-wheel height (m)")
    axes[1, 0].set_ylabel("sink rate (m/s)")
    axes[2, 0].set_ylabel("pitch (°)")
    for ax in axes[2]:
        ax.set_xlabel("distance from the aim point (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def rice_touchdown_sink(mean: float, std: float) -> float:
    """The mean sink rate (m/s) at which a height whose rate of descent is Gaussian, mean
    ``mean`` and standard deviation ``std``, first meets the ground, by Rice's formula: the
    crossings of a level are weighted by the crossing speed, so the sink at a crossing has the
    density v φ(v) / E[v⁺] for v > 0 and the mean E[v²; v > 0] / E[v; v > 0]. It exceeds
    ``mean`` by about std²/mean, and no mean brings it below about 1.3 std."""
    mu = _checks.in_range("mean", mean, 0.0, 100.0, low_open=True)
    s = _checks.in_range("std", std, 0.0, 100.0)
    if s == 0.0:
        return mu
    a = mu / s
    # the standard normal's density and distribution at a, in Python floats (a² overflows to
    # inf quietly for a tiny std, where the density is 0)
    pdf = math.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi)
    cdf = 0.5 * math.erfc(-a / math.sqrt(2.0))
    first = mu * cdf + s * pdf  # E[v; v > 0]
    second = (mu * mu + s * s) * cdf + mu * s * pdf  # E[v²; v > 0]
    return second / first


def sink_budget(n: int = 200, seed: int = 1, design=None, window: float = 2.0,
                turbulences=("light", "moderate"), winds=None) -> list[dict]:
    """Why turbulent touchdowns are firmer than the flare's target: for AIMC with and without
    the flare, the true sink rate over the last ``window`` seconds before each touchdown (its
    mean and standard deviation over those samples of every landing), the mean touchdown sink
    Rice's formula gives for them (:func:`rice_touchdown_sink`), and the mean touchdown sink
    measured."""
    design = design or design_autopilot()
    winds = {"calm": WINDS["calm"]} if winds is None else winds
    rows = []
    for turbulence in turbulences:
        for wname, wind in winds.items():
            for flare in (False, True):
                res = fly("aimc", wind, turbulence, seed=seed, batch=n, design=design,
                          flare=flare)
                s = res.series
                k = round(window / design.dt)
                touch = np.argmax(s["wow"], axis=0)
                samples = np.concatenate([s["sink_rate"][max(0, i - k): i, j]
                                          for j, i in enumerate(touch) if i > 0])
                td = np.array([m["sink_rate"] for m in res.metrics if m["touched_down"]])
                mu, sd = float(np.mean(samples)), float(np.std(samples))
                rows.append({"turbulence": turbulence, "wind": wname, "flare": flare,
                             f"mean sink, last {window:g} s (m/s)": mu,
                             f"std of sink, last {window:g} s (m/s)": sd,
                             "Rice: mean touchdown sink (m/s)": rice_touchdown_sink(mu, sd),
                             "measured mean touchdown sink (m/s)": float(np.mean(td)),
                             "measured p99 (m/s)": float(np.percentile(td, 99))})
    return rows
