"""The in-flight fault study (aimc.experiments.fault_study): the safe-landing rule, the rates and
their comparison, the engine-out glide against the aerodynamics by hand, and a small cell."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aimc.campaigns.statistics import wilson_interval
from aimc.experiments import fault_study
from aimc.uav import load_params, trim
from aimc.uav.dynamics import lift_drag, stall_constant
from aimc.uav.params import P_CDDE, P_CLDE

GOOD = {"touched_down": True, "on_runway": True, "bounced": False, "sink_rate": 0.5,
        "max_wheel_offset": 2.0, "tipped_over": False, "x": 1.0}


@pytest.mark.parametrize(("change", "is_safe"), [
    ({}, True), ({"sink_rate": 1.5}, True), ({"sink_rate": 1.5000001}, False),
    ({"bounced": True}, False), ({"on_runway": False}, False),
    ({"max_wheel_offset": 10.0}, True), ({"max_wheel_offset": 10.01}, False),
    ({"tipped_over": True}, False),
])
def test_safe_landing_rule(change, is_safe):
    assert fault_study.safe({**GOOD, **change}) is is_safe
    assert not fault_study.safe({"touched_down": False})


def test_summary_rates_and_the_comparison_by_hand():
    metrics = [GOOD] * 97 + [{**GOOD, "bounced": True}] * 3
    row = fault_study.summarise("engine=0@h=30", "AIMC", metrics, [])
    lo, hi = wilson_interval(97, 100)
    assert row["safe %"] == 97.0 and row["bounced %"] == 3.0
    assert (row["safe low"], row["safe high"]) == pytest.approx((100 * lo, 100 * hi))
    imc = fault_study.summarise("engine=0@h=30", "IMC", [GOOD] * 100, [])
    pid = fault_study.summarise("engine=0@h=30", "PID", [GOOD] * 50 + [{"touched_down": False,
                                                                          **{k: v for k, v in
                                                                             GOOD.items() if k
                                                                             != "touched_down"}}]
                                * 50, [])
    assert pid["safe %"] == 50.0 and pid["touched down"] == 50
    (c,) = fault_study.comparisons([row, imc, pid])
    lo2, hi2 = wilson_interval(100, 100)
    half = math.hypot(50 * (hi - lo), 50 * (hi2 - lo2))
    assert c["AIMC − IMC (points)"] == -3.0
    assert c["combined 95 % (points)"] == pytest.approx(half)
    assert c["AIMC below IMC beyond it"] is (3.0 > half)
    assert c["PID safe %"] == 50.0 and math.isnan(c["AIMC without anti-windup safe %"])


def test_gains_are_medians_over_the_landings():
    gains = [{"model before": g, "true before": 2.0, "model at touchdown": 1.0,
              "true at touchdown": 1.0, "worst error": e}
             for g, e in ((1.0, 0.1), (2.0, 0.3), (4.0, 0.2))]
    row = fault_study.summarise("elevator=0.5@h=30", "AIMC", [GOOD] * 3, gains)
    assert row["model before"] == 2.0 and row["worst error"] == 0.2
    assert row["worst error max"] == 0.3


def test_engine_out_glide_is_the_polar_lift_to_drag():
    """At the zero-thrust trim, L/D = cot γ (steady gliding flight) equals CL/CD from the
    aerodynamic coefficients at the trim's α and elevator, computed here by hand."""
    params = load_params()
    g = fault_study.engine_out_glide(30.0, params, shift=0.0)
    gamma = math.radians(g["glide angle (°)"])
    point = trim(params, 45.0, gamma, 30.0)
    assert abs(point.throttle) < 1e-6
    P = params.vector()
    cl, cd = lift_drag(point.alpha, math.sin(point.alpha), math.cos(point.alpha), P,
                       stall_constant(P))
    cl += P[P_CLDE] * point.elevator
    cd += P[P_CDDE] * point.elevator
    assert g["lift to drag"] == pytest.approx(cl / cd, rel=2e-3)
    # the fault point on the steep segment: 15 m + (2/45)(−1350 − x) = 30 m → x = −1687.5 m
    assert g["fault at x (m)"] == pytest.approx(-1687.5)
    assert g["glide distance (m)"] == pytest.approx(30.0 * g["lift to drag"])
    assert g["short of the threshold (m)"] == pytest.approx(-300.0 + 1687.5
                                                           - g["glide distance (m)"])
    assert g["short of the threshold (m)"] > 500.0  # 30 m at L/D ≈ 10 does not reach it


def test_a_small_cell_flies_and_reports_the_gains():
    row, metrics = fault_study.run_cell("elevator=0.5@h=30", "aimc", n=3, seed=1)
    assert len(metrics) == 3 and row["landings"] == 3
    # before the fault the truth is the healthy aircraft's, at touchdown half of it (the
    # airspeed barely changes: within 10 %)
    assert row["true at touchdown"] / row["true before"] == pytest.approx(0.5, rel=0.1)
    assert np.isfinite(row["worst error"]) and np.isfinite(row["model at touchdown"])


def test_figure_names_are_file_names():
    assert fault_study.figure_name("elevator=0.5@h=30") == "fault_elevator_0.5_h_30.png"
    assert fault_study.figure_name("mass=-40@t=20") == "fault_mass_-40_t_20.png"
