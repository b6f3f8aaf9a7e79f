"""Landings on the two engines: the paper's UAV on our model and on JSBSim (its export), and
JSBSim's c172x; per landing, one aircraft and batches, plus what a JSBSim aircraft costs to set
up (the command-mapping sweeps, the stall search, the first linearisation)."""

from __future__ import annotations

import time

from aimc.autoland import design_autopilot, fly
from aimc.jsbsim import JSBSimModel, export_jsbsim
from aimc.uav import load_params

TITLE = ("Landings on our engine and on JSBSim (AIMC, light turbulence, flare on, until every "
         "aircraft stops)")


def _per_landing(batch: int, **kwargs) -> tuple[float, float]:
    t0 = time.perf_counter()
    res = fly("aimc", turbulence="light", seed=list(range(batch)), batch=batch, record=False,
              **kwargs)
    return (time.perf_counter() - t0) / batch, res.duration


def run() -> list[dict]:
    import tempfile

    params = load_params()
    design = design_autopilot(params)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        export_jsbsim(params, tmp)
        t0 = time.perf_counter()
        uav = JSBSimModel(tmp, params=params)
        setup_uav = time.perf_counter() - t0
        t0 = time.perf_counter()
        c172 = JSBSimModel("c172x")
        setup_c172 = time.perf_counter() - t0
        t0 = time.perf_counter()
        c172_design = design_autopilot(c172, track=c172.default_track())
        design_c172 = time.perf_counter() - t0
        fly("aimc", record=False, design=design, t_max=1.0)  # compile our kernels first
        for batch in (1, 8):
            s, d = _per_landing(batch, design=design)
            rows.append({"case": f"UAV on our engine, batch {batch}", "s_per_landing": s,
                         "simulated_s": d, "realtime_x": d / s})
            s, d = _per_landing(batch, design=design, engine="jsbsim", aircraft=uav)
            rows.append({"case": f"UAV on JSBSim (export), batch {batch}", "s_per_landing": s,
                         "simulated_s": d, "realtime_x": d / s})
            s, d = _per_landing(batch, design=c172_design, engine="jsbsim", aircraft=c172)
            rows.append({"case": f"c172x on JSBSim, batch {batch}", "s_per_landing": s,
                         "simulated_s": d, "realtime_x": d / s})
    rows.append({"case": "set-up: JSBSimModel of the UAV's export (sweeps, probes, stall)",
                 "s_per_landing": setup_uav, "simulated_s": float("nan"),
                 "realtime_x": float("nan")})
    rows.append({"case": "set-up: JSBSimModel('c172x')", "s_per_landing": setup_c172,
                 "simulated_s": float("nan"), "realtime_x": float("nan")})
    rows.append({"case": "set-up: design_autopilot(c172x) (two FGLinearizations)",
                 "s_per_landing": design_c172, "simulated_s": float("nan"),
                 "realtime_x": float("nan")})
    return rows
