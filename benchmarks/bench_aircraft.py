"""The 6-DOF aircraft: aimc's batch RK4 against stepping aircraft one by one, and JSBSim; and
the RK4 kernel as shipped (IEEE rounding) beside the same kernel compiled with fast-math
licences, which the project dropped so that its rounding does not depend on how numba compiles
it (:mod:`aimc._jit`)."""

from __future__ import annotations

import math
import os
import time

import numpy as np
from numba import njit

from aimc.uav import Aircraft, Wind, load_params, trim
from aimc.uav.dynamics import N_STATE, integrate

TITLE = "Aircraft model (RK4, full 6-DOF with wind and moderate turbulence, dt = 0.01 s)"
#: The licences the RK4 kernel was compiled with before (the baseline row).
FAST_MATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
KERNEL_BATCH = 2000  # a campaign chunk's size: the serial build


def _kernel_rows(params, state, cmd) -> list[dict]:
    """ns per aircraft-step of the serial RK4 kernel alone, as shipped and with fast-math."""
    n = KERNEL_BATCH
    rng = np.random.default_rng(1)
    X0 = np.tile(state, (n, 1))
    C = np.tile(cmd, (n, 1))
    W = np.tile([6.0, 10.0, 0.0], (n, 1))
    G = rng.normal(0.0, 1.0, (n, 3))
    P = Aircraft(params, batch=n).P
    K = np.zeros((n, 5, N_STATE))
    fast = njit(fastmath=FAST_MATH)(integrate.py_func)
    cases = {"RK4 kernel alone, batch of 2,000, IEEE (shipped)": integrate.serial,
             "the same kernel with fast-math licences (baseline, not shipped)": fast}
    best = dict.fromkeys(cases, math.inf)
    for _ in range(3):  # alternated, the best of three
        for name, fn in cases.items():
            X = X0.copy()
            best[name] = min(best[name],
                             _per_step(lambda fn=fn, X=X: fn(X, C, W, G, P, 0.01, 4, K), 200))
    return [{"case": name, "ns/aircraft-step": t / n * 1e9, "µs/step": t * 1e6}
            for name, t in best.items()]


def _per_step(step, n):
    step()  # warm-up
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    return (time.perf_counter() - t0) / n


def _jsbsim_step_us(n=5000):
    try:
        import jsbsim
    except ImportError:
        return None
    saved = os.dup(1)  # JSBSim prints its banner and the model on stdout: keep the table clean
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
            fdm.set_debug_level(0)
            fdm.load_model("c172x")
        finally:
            os.dup2(saved, 1)
            os.close(saved)
    fdm["ic/h-sl-ft"] = 300.0
    fdm["ic/vc-kts"] = 90.0
    fdm.run_ic()
    fdm.set_dt(0.01)
    fdm["atmosphere/turb-type"] = 3  # Dryden, MIL-F-8785C
    fdm["atmosphere/turbulence/milspec/severity"] = 3
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = 50.0
    return _per_step(fdm.run, n) * 1e6


def run() -> list[dict]:
    params = load_params()
    point = trim(params, 45.0, -math.asin(2.0 / 45.0), 60.0)
    cmd = np.array([point.elevator, 0.0, 0.0, point.throttle, 0.0, 0.0])
    rows = []
    N = 10_000
    batch = Aircraft(params, batch=N, wind=Wind((6, 10, 0), "moderate"))
    batch.reset(point.state)
    C = np.tile(cmd, (N, 1))
    t_batch = _per_step(lambda: batch.step(C), 200)
    single = Aircraft(params, wind=Wind((6, 10, 0), "moderate"))
    single.reset(point.state)
    t_single = _per_step(lambda: single.step(cmd), 5000)
    fleet = [Aircraft(params, wind=Wind((6, 10, 0), "moderate", seed=i), seed=i)
             for i in range(100)]
    for ac in fleet:
        ac.reset(point.state)

    def one_by_one():
        for ac in fleet:
            ac.step(cmd)

    t_loop = _per_step(one_by_one, 100) / len(fleet)
    rows.append({"case": f"aimc batch of {N:,}", "ns/aircraft-step": t_batch / N * 1e9,
                 "µs/step": t_batch * 1e6})
    rows.append({"case": "aimc single aircraft", "ns/aircraft-step": t_single * 1e9,
                 "µs/step": t_single * 1e6})
    rows.append({"case": "naive: 100 aircraft stepped one by one", "ns/aircraft-step":
                 t_loop * 1e9, "µs/step": t_loop * 1e6})
    js = _jsbsim_step_us()
    if js is not None:
        rows.append({"case": "JSBSim c172x, one aircraft (Dryden severe)",
                     "ns/aircraft-step": js * 1e3, "µs/step": js})
    rows += _kernel_rows(params, point.state, cmd)
    for r in rows:
        r["threads"] = os.cpu_count() if r["case"].startswith("aimc batch") else 1
    return rows
