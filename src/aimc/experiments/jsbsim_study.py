"""The JSBSim study: our engine checked against JSBSim, and the autoland on JSBSim's c172x.

* :func:`cross_validation` — the paper's UAV exported to JSBSim (:func:`aimc.jsbsim.export_jsbsim`)
  against our own model: trim, modes and doublets at Table 1's cruise and at the landing
  condition (:func:`aimc.jsbsim.validate.compare`), then the three Table 3 still-air landings
  (Table 2's track, no flare) with IMC, AIMC and PID flown on both engines with the same
  design, and the same landings with the flare (reported; no target).
* :func:`c172x_cases` — JSBSim's Cessna 172 (``c172x``) designed from JSBSim's own trim and
  linearisation (:class:`aimc.jsbsim.JSBSimModel`), flown with IMC, AIMC and PID, flare on,
  in calm air, a 5 m/s headwind and a 5 m/s crosswind.
* :func:`c172x_turbulence` — ``n`` landings per controller in light turbulence (JSBSim's own
  MIL-F-8785C turbulence), as a campaign (:func:`aimc.campaigns.run_campaign`) on this
  machine's cores, resumable in its folder.
* :func:`figure` — the c172x's calm landings (height, sink rate and pitch against the distance
  from the aim point) and the turbulent touchdowns' sink rates.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from ..autoland import fly
from ..jsbsim import export_jsbsim, open_model
from ..jsbsim.validate import compare
from ..uav.gear import pitch_limits
from ..uav.params import load_params

CONTROLLERS = ("imc", "aimc", "pid")
#: Table 3's winds (NED m/s).
TABLE3_WINDS = ((0.0, 0.0, 0.0), (6.0, 10.0, 0.0), (-6.0, -10.0, 0.0))
#: The c172x's cases: calm, a 5 m/s headwind (the runway heads north), a 5 m/s crosswind.
C172X_WINDS = {"calm": (0.0, 0.0, 0.0), "headwind 5 m/s": (-5.0, 0.0, 0.0),
               "crosswind 5 m/s": (0.0, 5.0, 0.0)}
#: The c172x's targets in every case: |y| (m), sink rate (m/s).
MAX_Y, MAX_SINK = 2.0, 1.0
#: The cross-validation's targets for the still-air landings: |Δx| (m), |Δsink| (m/s).
LANDING_DX, LANDING_DSINK = 3.0, 0.1
#: Light-turbulence landings of the c172x per controller in ``aimc reproduce`` (at most).
C172X_LANDINGS = 100
CRUISE = (50.0, 0.0, 4000.0)
LANDING = (45.0, -math.asin(2.0 / 45.0), 50.0)


def cross_validation(params=None) -> dict:
    """The exported UAV against our engine.

    Returns
    -------
    dict
        ``"static"``: rows of :func:`~aimc.jsbsim.validate.compare` at the cruise and the
        landing condition (with ``condition``); ``"landings"``: per wind, controller and flare
        setting, x, y and sink rate on both engines and the differences, with ``met`` for the
        targets of the no-flare landings.
    """
    params = params or load_params()
    with tempfile.TemporaryDirectory(prefix="aimc-export-") as tmp:
        export_jsbsim(params, tmp)
        static = []
        for name, cond in (("cruise 50 m/s, 4000 m", CRUISE), ("landing 45 m/s, 50 m", LANDING)):
            for row in compare(params, tmp, *cond):
                static.append({"condition": name, **row})
        landings = []
        for flare in (False, True):
            for wind in TABLE3_WINDS:
                for ctrl in CONTROLLERS:
                    ours = fly(ctrl, wind, params=params, record=False, flare=flare).metrics[0]
                    theirs = fly(ctrl, wind, params=params, record=False, flare=flare,
                                 engine="jsbsim", aircraft=tmp).metrics[0]
                    dx = theirs["x"] - ours["x"]
                    dsink = theirs["sink_rate"] - ours["sink_rate"]
                    landings.append({
                        "flare": flare, "wind": wind, "controller": ctrl,
                        "x_ours": ours["x"], "x_jsbsim": theirs["x"], "dx": dx,
                        "y_ours": ours["y"], "y_jsbsim": theirs["y"],
                        "sink_ours": ours["sink_rate"], "sink_jsbsim": theirs["sink_rate"],
                        "dsink": dsink, "pitch_ours": ours["pitch_deg"],
                        "pitch_jsbsim": theirs["pitch_deg"],
                        "met": (None if flare else bool(abs(dx) <= LANDING_DX
                                                        and abs(dsink) <= LANDING_DSINK))})
    return {"static": static, "landings": landings}


def _targets(m: dict, airframe) -> dict:
    low, high = pitch_limits(airframe)
    pitch = math.radians(m.get("pitch_deg", math.nan))
    checks = {"touched_down": m["touched_down"], "y": abs(m.get("y", math.inf)) <= MAX_Y,
              "sink": m.get("sink_rate", math.inf) <= MAX_SINK,
              "pitch": low <= pitch <= high, "no_bounce": not m["bounced"],
              "stopped_on_runway": m["stopped_on_runway"]}
    return {"met": all(checks.values()), "missed": [k for k, v in checks.items() if not v]}


def c172x_cases(aircraft: str = "c172x") -> list[dict]:
    """IMC, AIMC and PID on the c172x, flare on, in the three cases of :data:`C172X_WINDS`."""
    model = open_model(aircraft)
    rows = []
    for case, wind in C172X_WINDS.items():
        for ctrl in CONTROLLERS:
            m = fly(ctrl, wind, engine="jsbsim", aircraft=model, record=False).metrics[0]
            t = _targets(m, model.airframe)
            rows.append({"case": case, "controller": ctrl, "x": m["x"], "y": m["y"],
                         "sink_rate": m["sink_rate"], "pitch_deg": m["pitch_deg"],
                         "bounced": m["bounced"], "stopped_on_runway": m["stopped_on_runway"],
                         "drift_velocity": m["drift_velocity"],
                         "max_wheel_offset": m["max_wheel_offset"], "met": t["met"],
                         "missed": ", ".join(t["missed"]) or "—"})
    return rows


def c172x_spec(n: int, seed: int = 14, aircraft: str = "c172x") -> dict:
    """The campaign spec (parsed TOML) of :func:`c172x_turbulence`."""
    return {"campaign": {"name": "c172x light turbulence", "landings": n, "seed": seed,
                         "jsbsim_aircraft": aircraft},
            "grid": {"controller": list(CONTROLLERS), "turbulence": ["light"],
                     "engine": ["jsbsim"]}}


def c172x_turbulence(out: Path, n: int = 100, workers: int | None = None,
                     aircraft: str = "c172x", quiet: bool = True) -> tuple[list[dict], dict]:
    """``n`` light-turbulence landings of the c172x per controller, as a campaign in
    ``out`` (resumed if it is there).

    Returns
    -------
    (rows, results)
        Per controller: landings, touched down, bounces, landings meeting every target,
        max |y|, sink mean/p95/max, pitch range and the targets' counts; ``results`` the
        campaign's columns (:func:`aimc.campaigns.campaign_report.load_results`).
    """
    from ..campaigns import parse_spec, run_campaign
    from ..campaigns.campaign_report import load_results

    spec = parse_spec(c172x_spec(n, aircraft=aircraft), "c172x study")
    run_campaign(spec, out, workers=workers, chunk=max(1, min(25, n)), quiet=quiet)
    res = load_results(out)
    airframe = open_model(aircraft).airframe
    low, high = (math.degrees(a) for a in pitch_limits(airframe))
    rows = []
    for ctrl in CONTROLLERS:
        k = res["controller"] == ctrl
        sink = res["sink_rate"][k]
        pitch = res["pitch_deg"][k]
        y = np.abs(res["y"][k])
        ok = (res["touched_down"][k] & (y <= MAX_Y) & (sink <= MAX_SINK) & (pitch >= low)
              & (pitch <= high) & ~res["bounced"][k] & res["stopped_on_runway"][k])
        rows.append({"controller": ctrl, "landings": int(k.sum()),
                     "touched_down": int(res["touched_down"][k].sum()),
                     "all_targets_met": int(ok.sum()),
                     "y_within_2m": int((y <= MAX_Y).sum()),
                     "sink_within_1": int((sink <= MAX_SINK).sum()),
                     "pitch_within_limits": int(((pitch >= low) & (pitch <= high)).sum()),
                     "bounced": int(res["bounced"][k].sum()),
                     "stopped_on_runway": int(res["stopped_on_runway"][k].sum()),
                     "max_abs_y": float(y.max()), "sink_mean": float(sink.mean()),
                     "sink_p95": float(np.percentile(sink, 95)), "sink_max": float(sink.max())})
    return rows, res


def figure(path: Path, results: dict | None = None, aircraft: str = "c172x") -> Path:
    """The c172x's calm landings with IMC, AIMC and PID (height, sink rate, pitch against the
    distance from the aim point, the last 12 s) and, given a turbulence campaign's
    ``results``, the touchdown sink rates' CDF per controller."""
    from matplotlib.figure import Figure

    model = open_model(aircraft)
    low, high = (math.degrees(a) for a in pitch_limits(model.airframe))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(10, 7))
    axes = fig.subplots(2, 2)
    for ctrl, color in zip(CONTROLLERS, ("C0", "C1", "C2"), strict=True):
        s = fly(ctrl, engine="jsbsim", aircraft=model).series
        air = ~s["wow"][:, 0].astype(bool)
        last = int(np.argmin(air)) if not air.all() else len(air)
        sl = slice(max(0, last - 600), last + 25)
        x = s["north"][sl, 0]
        axes[0, 0].plot(x, s["height"][sl, 0], color=color, label=ctrl.upper())
        axes[0, 1].plot(x, s["sink_rate"][sl, 0], color=color)
        axes[1, 0].plot(x, s["pitch"][sl, 0], color=color)
    axes[0, 0].set_ylabel("main wheels' height (m)")
    axes[0, 1].set_ylabel("sink rate (m/s)")
    axes[1, 0].set_ylabel("pitch (deg)")
    axes[1, 0].axhspan(low, high, color="0.92", zorder=0,
                       label="nose-wheel-first to tail-strike")
    axes[1, 0].legend(fontsize=7)
    axes[0, 0].legend(fontsize=8)
    for ax in (axes[0, 0], axes[0, 1], axes[1, 0]):
        ax.set_xlabel("distance from the aim point (m)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_title(f"JSBSim {model.model}, calm air, flare on", fontsize=9)
    ax = axes[1, 1]
    if results is not None:
        for ctrl, color in zip(CONTROLLERS, ("C0", "C1", "C2"), strict=True):
            sink = np.sort(results["sink_rate"][results["controller"] == ctrl])
            ax.step(sink, np.arange(1, sink.size + 1) / sink.size, where="post", color=color,
                    label=f"{ctrl.upper()} ({sink.size} landings)")
        ax.axvline(MAX_SINK, color="k", ls=":", lw=1.0, label="target 1.0 m/s")
        ax.set_xlabel("touchdown sink rate (m/s)")
        ax.set_ylabel("fraction of landings")
        ax.set_title("light turbulence (JSBSim's MIL-F-8785C)", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    else:
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
