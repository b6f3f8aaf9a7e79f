"""Campaign throughput: AIMC landings in light turbulence with the flare, in one process as a
batch on the object path and in the compiled loop, beside the aircraft's RK4 steps alone for the
same landings (the ceiling), one recorded landing on each path, and the same landings as a
campaign (the compiled loop, as its chunks fly) through one and two local Dask workers, then a
campaign five times as long through two."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from aimc._jit import PARALLEL_BATCH
from aimc._jit import threads as numba_threads
from aimc.autoland import design_autopilot, fly
from aimc.autoland.landing import initial_state
from aimc.autoland.track import StandardTrack
from aimc.campaigns import parse_spec, run_campaign
from aimc.campaigns.seeds import landing_seeds
from aimc.uav import Aircraft, Wind, load_params
from aimc.uav.dynamics import C_ELEVATOR, C_THROTTLE, X_ELEVATOR, X_THROTTLE

TITLE = ("Campaign throughput (AIMC, light turbulence, calm mean wind, flare on; landings/s "
         "after compilation)")
LANDINGS = 2000  # per measurement, below the multi-threaded kernels' 2,048
CHUNK = 500
SMALL_CHUNK = 100
WORKERS = (1, 2)
CLUSTER_WORKERS = 100  # for the projection
LONG = 10_000  # landings of the longer two-worker campaign


def _spec(landings: int):
    return parse_spec({"campaign": {"name": "bench", "landings": landings, "seed": 1},
                       "grid": {"controller": ["aimc"], "turbulence": ["light"]}})


def _ceiling(n: int, steps: int, seeds) -> float:
    """Seconds for the aircraft alone: ``steps`` RK4 steps of ``n`` members in light turbulence
    from the landing's initial state, commands held at trim (no autopilot, no sensors)."""
    params = load_params()
    X0 = initial_state(params, (0.0, 0.0, 0.0), StandardTrack())
    ac = Aircraft(params, batch=n, dt=0.01, wind=Wind(turbulence="light", seed=seeds, batch=n),
                  seed=seeds)
    ac.reset(X0)
    cmd = np.zeros((n, 6))
    cmd[:, C_ELEVATOR] = X0[X_ELEVATOR]
    cmd[:, C_THROTTLE] = X0[X_THROTTLE]
    t0 = time.perf_counter()
    for _ in range(steps):
        ac.step(cmd)
    return time.perf_counter() - t0


def _campaign(spec, workers: int, one: float | None, two: float, case: str):
    """Run ``spec`` on ``workers`` local workers in a throw-away directory: its summary and the
    table's row, whose note sets its rate beside the compiled in-process batch's of the same
    landings on one thread (``one``, if measured) and on two (``two``; landings/s)."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_campaign(spec, Path(tmp) / "c", workers=workers, chunk=CHUNK, quiet=True)
    rate = summary.working_rate
    return summary, {"case": case, "landings": summary.flown, "wall (s)": summary.seconds,
                     "landings/s": rate,
                     "note": ((f"{rate / one:.0%} of the in-process batch on one thread, "
                               if one else "") + f"{rate / two:.0%} of it on two threads; "
                              f"{summary.rate:.1f}/s with the cluster's {summary.startup:.1f} s "
                              "start-up")}


def _timed_batch(seeds, design, threads: int, compiled: bool = True, size: int | None = None):
    """Seconds for ``seeds``' landings in process with ``threads`` numba threads (a compiled
    batch flies as one group per thread: aimc.autoland.landing.SPLIT_BATCH), as one batch or
    in batches of ``size`` one after another, the touched-down count and the last batch's
    result."""
    with numba_threads(threads):
        size = size or len(seeds)
        t0 = time.perf_counter()
        touched = 0
        for k in range(0, len(seeds), size):
            res = fly("aimc", (0.0, 0.0, 0.0), "light", seed=seeds[k: k + size],
                      batch=len(seeds[k: k + size]), design=design, record=False,
                      compiled=compiled)
            touched += sum(m["touched_down"] for m in res.metrics)
        return time.perf_counter() - t0, touched, res


def run() -> list[dict]:
    design = design_autopilot()
    spec = _spec(LANDINGS)
    seeds = landing_seeds(1, spec.cells[0], range(LANDINGS))
    rows = []
    t_path = {}
    for compiled, path in ((False, "object path"), (True, "compiled loop")):
        fly("aimc", (0.0, 0.0, 0.0), "light", seed=seeds[:4], batch=4, design=design,
            record=False, compiled=compiled)  # compile
        t_path[compiled], touched, res = _timed_batch(seeds, design, 1, compiled)
        rows.append({"case": f"in-process batch of {LANDINGS}, {path} (one core)",
                     "landings": LANDINGS, "wall (s)": t_path[compiled],
                     "landings/s": LANDINGS / t_path[compiled],
                     "note": f"{touched} touched down" + (
                         f"; {t_path[False] / t_path[True]:.2f} × the object path"
                         if compiled else "")})
    t_batch = t_path[True]  # what a campaign's chunks fly (aimc.campaigns.chunk)
    t_two, touched, _ = _timed_batch(seeds, design, 2)
    rows.append({"case": f"in-process batch of {LANDINGS}, compiled loop, two threads (two "
                         "cores)", "landings": LANDINGS, "wall (s)": t_two,
                 "landings/s": LANDINGS / t_two,
                 "note": f"{touched} touched down; two groups in threads; "
                         f"{t_batch / t_two:.2f} × one thread"})
    for size in (CHUNK, SMALL_CHUNK):
        t, _, _ = _timed_batch(seeds, design, 1, size=size)
        rows.append({"case": f"in-process, compiled loop, chunks of {size} one after another",
                     "landings": LANDINGS, "wall (s)": t, "landings/s": LANDINGS / t,
                     "note": f"{LANDINGS // size} batches, one thread"})
    # one larger batch: its kernels take their multi-threaded builds on both cores (the object
    # path; the compiled loop calls the serial builds)
    big = 2 * LANDINGS + 96
    seeds_big = list(range(1, big + 1))
    fly("aimc", (0.0, 0.0, 0.0), "light", seed=seeds_big[:PARALLEL_BATCH], batch=PARALLEL_BATCH,
        design=design, record=False, t_max=1.0)  # compile the threaded builds
    t0 = time.perf_counter()
    fly("aimc", (0.0, 0.0, 0.0), "light", seed=seeds_big, batch=big, design=design, record=False)
    t = time.perf_counter() - t0
    rows.append({"case": f"in-process batch of {big}, object path, threaded kernels (two cores)",
                 "landings": big, "wall (s)": t, "landings/s": big / t,
                 "note": f"seeds 1–{big}; {big / t / (LANDINGS / t_path[True]):.2f} × the "
                         "compiled batch"})
    steps = round(res.duration / 0.01)
    t_ceiling = _ceiling(LANDINGS, steps, seeds)
    rows.append({"case": "ceiling: the aircraft's RK4 steps alone, same landings", "landings":
                 LANDINGS, "wall (s)": t_ceiling, "landings/s": LANDINGS / t_ceiling,
                 "note": f"{steps} steps of 0.01 s; the compiled landings reach "
                         f"{t_ceiling / t_path[True]:.0%} of it"})
    for compiled, path in ((False, "object path"), (True, "compiled loop")):
        fly("aimc", (6.0, 10.0, 0.0), design=design, compiled=compiled)
        t0 = time.perf_counter()
        fly("aimc", (6.0, 10.0, 0.0), design=design, compiled=compiled)
        t_one = time.perf_counter() - t0
        rows.append({"case": f"one recorded AIMC landing, windward, {path}", "landings": 1,
                     "wall (s)": t_one, "landings/s": 1.0 / t_one, "note": "time series kept"})
    rates = {}
    for n in WORKERS:
        summary, row = _campaign(spec, n, LANDINGS / t_batch, LANDINGS / t_two,
                                 f"campaign, {n} local worker{'s' * (n > 1)}, chunks of {CHUNK}")
        rates[n] = summary.working_rate
        rows.append(row)
    # a longer campaign: each worker's one-off costs (its first chunk designs the autopilot and
    # loads the compiled code) spread over more chunks, as in a campaign of millions
    long_seeds = landing_seeds(1, spec.cells[0], range(LONG))
    t_long, touched, _ = _timed_batch(long_seeds, design, 2)
    rows.append({"case": f"in-process batch of {LONG:,}, compiled loop, two threads (two "
                         "cores)", "landings": LONG, "wall (s)": t_long,
                 "landings/s": LONG / t_long,
                 "note": f"{touched} touched down; the longer campaign's landings"})
    summary, row = _campaign(_spec(LONG), 2, None, LONG / t_long,
                             f"campaign, 2 local workers, chunks of {CHUNK}, {LONG:,} landings")
    rows.append(row)
    per_worker = summary.working_rate / 2
    rows.append({"case": f"projected: {CLUSTER_WORKERS} workers at the longer campaign's rate "
                         "per worker",
                 "landings": "—", "wall (s)": "—",
                 "landings/s": per_worker * CLUSTER_WORKERS,
                 "note": f"{per_worker * CLUSTER_WORKERS * 3600:,.0f} landings per hour; "
                         f"scaling 1 → 2 workers ×{rates[2] / rates[1]:.2f}"})
    return rows
