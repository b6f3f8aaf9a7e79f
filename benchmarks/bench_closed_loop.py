"""Closed-loop steps: aimc's engine with PID and AIMC against python-control's
input_output_response on the same PID loop."""

from __future__ import annotations

import time

import control
import numpy as np

from aimc import AIMC, FOPTD, IMC, PID, ModelStructure, PIDGains, simulate

TITLE = "Closed loop (single run: µs per step; batch of 10,000: ns per loop-step)"

DT = 0.1
PLANT = FOPTD(K=2.0, T=10.0, theta=0.0)  # python-control's loops cannot carry a dead time
GAINS = PIDGains(kp=2.0, ti=4.0)


def _timed(fn, repeats=3):
    fn()  # warm-up (compilation, caches)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _python_control_loops(n):
    kp, ki = GAINS.kp, GAINS.kp / GAINS.ti

    def upd(t, x, u, params):
        return [x[0] + DT * (u[0] - u[1])]

    def out(t, x, u, params):
        return [kp * (u[0] - u[1]) + ki * x[0]]

    pd = control.ss(control.sample_system(PLANT.tf, DT), name="plant", inputs="u", outputs="y")
    cd = control.nlsys(upd, out, name="pi", inputs=["r", "y"], outputs="u", states=1, dt=DT)
    loop_d = control.interconnect([pd, cd], inputs="r", outputs="y")

    def upd_c(t, x, u, params):
        return [u[0] - u[1]]

    pc = control.ss(PLANT.tf, name="plant", inputs="u", outputs="y")
    cc = control.nlsys(upd_c, out, name="pi", inputs=["r", "y"], outputs="u", states=1)
    loop_c = control.interconnect([pc, cc], inputs="r", outputs="y")
    T = np.arange(n) * DT
    return (lambda: control.input_output_response(loop_d, T, np.ones(n)),
            lambda: control.input_output_response(loop_c, T, np.ones(n)))


def run() -> list[dict]:
    n_single, n_batch, N = 2000, 200, 10_000
    t_final = (n_single - 1) * DT
    rows = []
    ct_discrete, ct_continuous = _python_control_loops(n_single)
    base_d = _timed(ct_discrete, 1) / n_single * 1e6
    base_c = _timed(ct_continuous, 1) / n_single * 1e6
    makers = {
        "PID": lambda batch=None: PID(GAINS, DT, batch=batch),
        "IMC": lambda batch=None: IMC(PLANT, 2.0, DT, batch=batch),
        "AIMC (3 parameters)": lambda batch=None: AIMC(FOPTD(2.0, 10.0, 0.25), 2.0, DT,
                                                       batch=batch),
        "AIMC (4 parameters)": lambda batch=None: AIMC(
            FOPTD(2.0, 10.0, 0.25), 2.0, DT, batch=batch,
            structure=ModelStructure(na=2, nb=2, nk=3)),
        "AIMC + adaptive λ + MRAC": lambda batch=None: AIMC(
            FOPTD(2.0, 10.0, 0.25), 2.0, DT, batch=batch, adaptive_lambda=True, mrac=True),
    }
    for name, make in makers.items():
        plant = FOPTD(2.0, 10.0, 0.25) if name.startswith("AIMC") else PLANT
        single = _timed(lambda make=make, plant=plant: simulate(
            plant, make(), t_final, DT)) / n_single * 1e6
        batch = _timed(lambda make=make, plant=plant: simulate(
            plant, make(N), (n_batch - 1) * DT, DT), 2) / (n_batch * N) * 1e9
        row = {"loop": name, "single µs/step": single, "batch ns/loop-step": batch}
        if name == "PID":
            row["python-control discrete µs/step"] = base_d
            row["python-control continuous µs/step"] = base_c
            row["speed-up (single, vs discrete)"] = base_d / single
            row["speed-up (single, vs continuous)"] = base_c / single
        rows.append(row)
    return rows
