"""The campaign report, on small campaign directories built by hand: counts, rates and their
Wilson intervals, percentiles, thresholds, failures and the files written, each against values
worked out independently of the code under test."""

import csv
import json
import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from aimc.campaigns import campaign_report as cr

PNG = b"\x89PNG\r\n\x1a\n"
A = "aimc wind=6,10,0 turbulence=light fault=none engine=aimc"
B = "pid wind=6,10,0 turbulence=light fault=none engine=aimc"
STRAY = "mrac wind=0,0,0 turbulence=none fault=none engine=aimc"
C = "imc wind=sampled turbulence=severe fault=elevator engine=aimc"


def cell(label):
    controller, wind, turbulence, fault, engine = (p.split("=")[-1] for p in label.split())
    return {"label": label, "controller": controller, "wind": wind, "turbulence": turbulence,
            "fault": fault, "engine": engine}


def rows(label, landing, sink, touched, bounced, on_runway, x=None, y=None):
    """The columns of a results file for the landings ``landing`` of the cell ``label``."""
    n = len(landing)
    c = cell(label)
    x = np.linspace(-20.0, 30.0, n) if x is None else np.asarray(x, float)
    y = np.linspace(-2.0, 1.0, n) if y is None else np.asarray(y, float)
    cols = {k: [c[k if k != "cell" else "label"]] * n
            for k in ("cell", "controller", "wind", "turbulence", "fault", "engine")}
    cols.update(wind_n=np.full(n, 6.0), wind_e=np.full(n, 10.0), wind_d=np.zeros(n),
                landing=np.asarray(landing, np.int64),
                seed=1000 + np.asarray(landing, np.int64),
                x=x, y=y, sink_rate=np.asarray(sink, float))
    for k in ("drift_velocity", "crab_deg", "airspeed", "ground_speed", "pitch_deg",
              "bank_deg", "heading_deg", "time", "flare_height", "model_gain", "true_gain",
              "lambda", "rollout_distance", "max_wheel_offset", "q_rms_error"):
        cols[k] = np.full(n, math.nan)
    cols.update(touched_down=np.asarray(touched, bool), on_runway=np.asarray(on_runway, bool),
                bounced=np.asarray(bounced, bool))
    for k in ("stopped", "stopped_on_runway", "wing_strike", "tipped_over"):
        cols[k] = np.zeros(n, bool)
    return cols


def write_parquet(path, cols):
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(cols), path)


def write_campaign(d, cells, landings, name="hand"):
    d.mkdir(parents=True, exist_ok=True)
    (d / "campaign.json").write_text(json.dumps(
        {"name": name, "landings": landings, "cells": [cell(c) for c in cells]}))


# Cell A: 12 expected, 10 flown over two chunks; landing 9 never touched down.
A_SINK = [0.2, 0.5, 1.0, 1.0001, 1.83, 1.8301, 2.5, 0.7, 0.4, math.nan]
A_TOUCHED = [True] * 9 + [False]
A_BOUNCED = [True, False, True, False, True, False, True, False, True, False]
A_ON_RUNWAY = [True] * 8 + [False, False]
A_X = [-3.0, 1.0, 40.0, -12.0, 5.0, 7.5, -0.5, 22.0, 3.0, math.nan]
A_Y = [0.1, -0.4, 0.3, 1.6, -2.7, 0.0, 0.9, -1.1, 0.5, math.nan]


def a_rows(sl):
    return rows(A, list(range(10))[sl], A_SINK[sl], A_TOUCHED[sl], A_BOUNCED[sl],
                A_ON_RUNWAY[sl], A_X[sl], A_Y[sl])


@pytest.fixture
def campaign(tmp_path):
    """Cells A (10 of 12 landings), B (no rows) and C (10 landings, none touched down)."""
    d = tmp_path / "camp"
    write_campaign(d, [A, B, C], landings=12)
    res = d / "results"
    write_parquet(res / "chunk-000.parquet", a_rows(slice(0, 6)))
    write_parquet(res / "chunk-001.parquet", a_rows(slice(6, 10)))
    write_parquet(res / "chunk-002.parquet",
                  rows(C, range(10), [math.nan] * 10, [False] * 10, [False] * 10,
                       [False] * 10, [math.nan] * 10, [math.nan] * 10))
    # Partial and hidden files that must be ignored: they would give B rows and A 5 bounces.
    junk = rows(B, range(5), [3.0] * 5, [True] * 5, [True] * 5, [True] * 5)
    write_parquet(res / ".chunk-x.parquet.tmp", junk)
    write_parquet(res / ".hidden.parquet", junk)
    write_parquet(res / "chunk-003.parquet.tmp", junk)
    fails = d / "failures"
    fails.mkdir()
    (fails / "cleared.json").write_text(json.dumps(
        {"cell": A, "landings": [8, 9], "seeds": [1008, 1009], "error": "cleared boom",
         "attempts": 3}))
    (fails / "partly.json").write_text(json.dumps(
        {"cell": A, "landings": [9, 10, 11], "seeds": [1009, 1010, 1011],
         "error": "partly boom\nTraceback ...", "attempts": 2}))
    (fails / "b.json").write_text(json.dumps(
        {"cell": B, "landings": [0, 1, 2], "seeds": [1, 2, 3], "error": "b boom",
         "attempts": 1}))
    (fails / ".writing.json").write_text("{not json")
    return d


def wilson(k, n, z=1.959963984540054):
    """The Wilson score interval from its closed form, written out independently."""
    p = k / n
    root = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    return ((p + z**2 / (2 * n) - root) / (1 + z**2 / n),
            (p + z**2 / (2 * n) + root) / (1 + z**2 / n))


def by_label(summary):
    return {c["label"]: c for c in summary["cells"]}


def test_wilson_values_by_hand():
    # Published values: 0 of 10 → (0, 0.2775), 5 of 10 → (0.2366, 0.7634).
    assert wilson(0, 10)[1] == pytest.approx(0.2775, abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)


def test_counts_rates_and_intervals(campaign):
    s = cr.summarise(campaign)
    assert [c["label"] for c in s["cells"]] == [A, B, C]  # campaign.json's order
    a = by_label(s)[A]
    assert (a["landings"], a["expected"], a["touched_down"]) == (10, 12, 9)
    assert (a["controller"], a["wind"], a["turbulence"]) == ("aimc", "6,10,0", "light")
    # bounce 5 of 10; firm: 1.0001, 1.83, 1.8301, 2.5 (1.0 is not > 1.0) → 4; hard: 1.8301,
    # 2.5 (1.83 is not > 1.83) → 2; off runway: 8 and the no-touchdown 9 → 2.
    for name, k in (("bounce", 5), ("firm", 4), ("hard", 2), ("off_runway", 2)):
        assert a[name] == pytest.approx(k / 10), name
        assert (a[f"{name}_low"], a[f"{name}_high"]) == pytest.approx(wilson(k, 10)), name
    assert (a["bounce_low"], a["bounce_high"]) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert s["landings"] == 20 and s["name"] == "hand" and s["duplicate_rows"] == 0


def test_zero_of_n_has_lower_bound_zero(campaign):
    c = by_label(cr.summarise(campaign))[C]
    assert (c["landings"], c["touched_down"]) == (10, 0)
    assert c["bounce"] == 0.0 and c["bounce_low"] == 0.0
    assert c["bounce_high"] == pytest.approx(0.2775, abs=1e-4)
    assert c["off_runway"] == 1.0  # never touching down is not a landing on the runway
    assert c["off_runway_high"] == 1.0
    assert c["off_runway_low"] == pytest.approx(wilson(10, 10)[0])
    for key in ("sink_p50", "sink_p95", "sink_p99", "abs_x_p95", "abs_y_max"):
        assert c[key] is None, key


def test_percentiles_over_touchdowns_against_numpy(campaign):
    a = by_label(cr.summarise(campaign))[A]
    sink = np.array(A_SINK[:9])
    for q in (50, 95, 99):
        assert a[f"sink_p{q}"] == pytest.approx(np.percentile(sink, q), rel=1e-12)
    assert a["sink_p50"] == 1.0  # the fifth of the nine sorted, by hand
    assert a["sink_p95"] == pytest.approx(1.8301 + 0.6 * (2.5 - 1.8301))  # rank 7.6 of 0..8
    assert a["abs_x_p95"] == pytest.approx(np.percentile(np.abs(A_X[:9]), 95), rel=1e-12)
    assert a["abs_y_max"] == 2.7


def test_cell_without_rows(campaign):
    b = by_label(cr.summarise(campaign))[B]
    assert (b["landings"], b["expected"], b["touched_down"]) == (0, 12, 0)
    assert all(b[k] is None for k in cr.CELL_KEYS if k.startswith(tuple(cr.RATES)))
    assert b["sink_p99"] is None


def test_outstanding_failures_only(campaign):
    fails = {f["file"]: f for f in cr.summarise(campaign)["failures"]}
    assert sorted(fails) == ["b.json", "partly.json"]  # cleared.json's 8 and 9 were flown
    assert fails["partly.json"]["missing"] == [10, 11]
    assert fails["b.json"]["missing"] == [0, 1, 2]
    assert fails["b.json"]["error"] == "b boom" and fails["b.json"]["attempts"] == 1


def test_thresholds_are_strict_and_cite_the_limits():
    assert (cr.FIRM_SINK, cr.HARD_SINK) == (1.0, 1.83)
    assert cr.HARD_SINK == pytest.approx(6 * 0.3048, abs=2e-3)  # 6 ft/s


def test_threshold_edges(tmp_path):
    d = tmp_path / "edges"
    write_campaign(d, [A], landings=4)
    sink = [1.0, np.nextafter(1.0, 2.0), 1.83, np.nextafter(1.83, 2.0)]
    write_parquet(d / "results" / "c.parquet",
                  rows(A, range(4), sink, [True] * 4, [False] * 4, [True] * 4))
    a = cr.summarise(d)["cells"][0]
    assert (a["firm"], a["hard"], a["off_runway"]) == (0.75, 0.25, 0.0)


def test_only_finished_chunk_files_are_read(campaign):
    cols = cr.load_results(campaign)
    assert cols["cell"].size == 20
    assert B not in set(cols["cell"])
    assert cols["sink_rate"].dtype == np.float64 and cols["touched_down"].dtype == bool
    assert cols["landing"].dtype == np.int64
    np.testing.assert_array_equal(cols["landing"][:10], np.arange(10))  # file-name order


def test_load_results_empty_and_not_a_campaign(tmp_path):
    d = tmp_path / "fresh"
    write_campaign(d, [A, B], landings=3)
    cols = cr.load_results(d)
    assert cols["x"].size == 0 and cols["x"].dtype == np.float64
    assert cols["bounced"].dtype == bool and set(cr.REQUIRED_COLUMNS) <= set(cols)
    s = cr.summarise(d)
    assert [c["landings"] for c in s["cells"]] == [0, 0] and s["failures"] == []
    with pytest.raises(ValueError, match="nowhere"):
        cr.load_results(tmp_path / "nowhere")
    with pytest.raises(ValueError, match=r"campaign\.json"):
        cr.summarise(tmp_path)


def test_duplicate_rows_count_once(campaign):
    write_parquet(campaign / "results" / "chunk-004.parquet", a_rows(slice(0, 2)))
    s = cr.summarise(campaign)
    a = by_label(s)[A]
    assert s["duplicate_rows"] == 2 and s["landings"] == 20
    assert (a["landings"], a["bounce"]) == (10, 0.5)


def test_rows_of_an_unknown_cell_are_refused(campaign):
    write_parquet(campaign / "results" / "stray.parquet",
                  rows(STRAY, [0], [0.3], [True], [False], [True]))
    with pytest.raises(ValueError, match="mrac"):
        cr.summarise(campaign)


def test_bad_campaign_json_is_named(tmp_path):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "campaign.json").write_text(json.dumps({"name": "n", "landings": -1, "cells": []}))
    with pytest.raises(ValueError, match="landings"):
        cr.summarise(d)


def test_statistics_use_every_row_of_a_large_cell(tmp_path):
    n = 25_000
    d = tmp_path / "large"
    write_campaign(d, [A], landings=n)
    sink = np.full(n, 0.3)
    sink[12_345] = 2.0  # the one hard landing
    write_parquet(d / "results" / "c.parquet",
                  rows(A, range(n), sink, np.ones(n, bool), np.zeros(n, bool), np.ones(n, bool)))
    a = cr.write_report(d)["cells"][0]
    assert (a["landings"], a["hard"]) == (n, 1 / n)
    k = cr.sample_indices(n, cr.SCATTER_POINTS)
    assert k.size == cr.SCATTER_POINTS and np.unique(k).size == k.size
    assert np.all(np.diff(k) > 0) and k[-1] < n
    np.testing.assert_array_equal(k, cr.sample_indices(n, cr.SCATTER_POINTS))  # deterministic
    np.testing.assert_array_equal(cr.sample_indices(7, 10), np.arange(7))


def test_written_files(campaign):
    out = cr.write_report(campaign)
    paths = out["paths"]
    assert set(paths) == {"csv", "markdown", "touchdowns", "sink_cdf"}
    for key in ("touchdowns", "sink_cdf"):
        with open(paths[key], "rb") as fh:
            assert fh.read(8) == PNG, key
    with open(campaign / "summary.csv", newline="", encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert [r["label"] for r in table] == [A, B, C]
    assert list(table[0]) == list(cr.CELL_KEYS)
    for row, cell_ in zip(table, out["cells"], strict=True):
        for key in cr.CELL_KEYS:
            value = cell_[key]
            if value is None:
                assert row[key] == "", key
            elif isinstance(value, str):
                assert row[key] == value, key
            else:
                assert float(row[key]) == value, key
    md = (campaign / "summary.md").read_text(encoding="utf-8")
    for label in (A, B, C):
        assert label in md
    assert "| 50.0 % [23.7, 76.3] |" in md  # A's bounce rate, 5 of 10
    assert "| 0.0 % [0.0, 27.8] |" in md  # C's bounce rate, 0 of 10
    assert "partly boom" in md and "b boom" in md and "cleared boom" not in md
    for line in md.splitlines():
        if line.startswith("|"):
            assert line.count("|") == 13, line  # 12 columns: no "|" inside a cell


def test_summary_is_plain_json(campaign):
    out = cr.write_report(campaign)
    assert json.loads(json.dumps(out, allow_nan=False)) == out
    assert json.loads(json.dumps(cr.summarise(campaign), allow_nan=False)) is not None


def test_figures_without_touchdowns(tmp_path):
    d = tmp_path / "none"
    write_campaign(d, [A, B], landings=2)
    write_parquet(d / "results" / "c.parquet",
                  rows(A, range(2), [math.nan] * 2, [False] * 2, [False] * 2, [False] * 2))
    out = cr.write_report(d)
    for key in ("touchdowns", "sink_cdf"):
        with open(out["paths"][key], "rb") as fh:
            assert fh.read(8) == PNG
    assert "## Outstanding" not in (d / "summary.md").read_text(encoding="utf-8")


def test_a_label_with_a_bar_keeps_the_table(tmp_path):
    d = tmp_path / "bar"
    label = "aimc|x wind=0,0,0 turbulence=none fault=none engine=aimc"
    write_campaign(d, [label], landings=1)
    cr.write_report(d)
    rows_ = [r for r in (d / "summary.md").read_text(encoding="utf-8").splitlines()
             if r.startswith("|")]
    assert rows_ and all(r.count("|") == 13 for r in rows_)
