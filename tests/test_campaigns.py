"""Landing campaigns: the spec's checks, common random numbers, results that do not depend on
chunks or workers, resume after SIGTERM, extension, a killed worker, a chunk that raises, and the
CLI's report. The campaigns are small (a few landings a cell) and run on LocalClusters here."""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy import stats

from aimc import cli
from aimc.autoland import design_autopilot, fly
from aimc.campaigns import chunk as chunk_module
from aimc.campaigns import load_results, load_spec, parse_spec, run_campaign, summarise
from aimc.campaigns.chunk import MAX_CHUNK, fly_chunk
from aimc.campaigns.runner import DEFAULT_CHUNK, missing, plan
from aimc.campaigns.seeds import landing_seeds, sampled_winds
from aimc.campaigns.spec import WindSample
from aimc.campaigns.store import COLUMNS, CampaignDir
from aimc.uav.faults import parse_faults

SPEC = """
[campaign]
name = "test"
landings = {landings}
seed = {seed}
flare = true

[grid]
controller = ["aimc", "pid"]
wind = [[6, 10, 0]]
turbulence = ["light"]
fault = ["elevator=0.5@h=30"]
"""


def write_spec(folder: Path, landings: int = 6, seed: int = 3, name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(SPEC.format(landings=landings, seed=seed))
    return path


def rows(directory) -> dict:
    """The results as {(cell, landing): row dict}, checking that no landing is there twice."""
    r = load_results(directory)
    keys = list(zip(r["cell"].tolist(), r["landing"].tolist(), strict=True))
    assert len(keys) == len(set(keys)), "a landing written twice"
    return {k: {c: r[c][i] for c in r} for i, k in enumerate(keys)}


def same_rows(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        for c, v in a[k].items():
            w = b[k][c]
            assert v == w or (isinstance(v, float) and math.isnan(v) and math.isnan(w)), (k, c)


@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes, as the runner starts by default."""
    from distributed import Client, LocalCluster

    lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(lc)
    yield client
    client.close()
    lc.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cluster):
    """The test campaign on two workers with chunks of 4."""
    folder = tmp_path_factory.mktemp("reference")
    spec = load_spec(write_spec(folder))
    summary = run_campaign(spec, folder / "out", client=cluster, chunk=4, quiet=True)
    return spec, folder / "out", summary


# -- the spec ----------------------------------------------------------------------------------
def base() -> dict:
    return {"campaign": {"name": "x", "landings": 10, "seed": 1},
            "grid": {"controller": ["aimc", "pid"], "wind": [[0, 0, 0], [6, 10, 0]],
                     "turbulence": ["light"], "fault": ["none", "elevator=0.5@h=30"]}}


BAD_SPECS = [
    (lambda s: s.pop("grid"), r"missing table \[grid\]"),
    (lambda s: s.update(extra={}), r"unknown table \[extra\]"),
    (lambda s: s["campaign"].pop("name"), r"missing key \[campaign\] name"),
    (lambda s: s["campaign"].pop("landings"), r"missing key \[campaign\] landings"),
    (lambda s: s["campaign"].update(colour="red"), r"unknown key \[campaign\] colour"),
    (lambda s: s["campaign"].update(name=""), r"\[campaign\] name must be a non-empty line"),
    (lambda s: s["campaign"].update(name="a\nb"), r"\[campaign\] name must be"),
    (lambda s: s["campaign"].update(landings=0), r"\[campaign\] landings must be an integer in "
                                                 r"\[1, 1000000000\]; got 0"),
    (lambda s: s["campaign"].update(landings=2.0), r"\[campaign\] landings must be an integer"),
    (lambda s: s["campaign"].update(landings=True), r"\[campaign\] landings must be an integer"),
    (lambda s: s["campaign"].update(seed=-1), r"\[campaign\] seed must be an integer in "
                                              r"\[0, 9223372036854775807\]"),
    (lambda s: s["campaign"].update(seed=2**63), r"\[campaign\] seed must be an integer"),
    (lambda s: s["campaign"].update(flare="yes"), r"\[campaign\] flare must be true or false"),
    (lambda s: s["campaign"].update(aircraft=3), r"\[campaign\] aircraft must be 'uav200' or"),
    (lambda s: s["campaign"].update(aircraft="missing.toml"),
     r"\[campaign\] aircraft 'missing.toml' cannot be read"),
    (lambda s: s["campaign"].update(aircraft="/dev/zero"),
     r"\[campaign\] aircraft '/dev/zero' cannot be read as a text file .*not a file"),
    (lambda s: s["campaign"].update(aircraft="a\0b"), r"\[campaign\] aircraft 'a\\x00b'"),
    (lambda s: s["grid"].update(wind=[[10**400, 0, 0]]), r"\[grid\] wind must be a number in "
                                                         r"\[-25, 25\]"),
    (lambda s: s["grid"].update(speed=[1]), r"unknown key \[grid\] speed"),
    (lambda s: s["grid"].update(controller=[]), r"\[grid\] controller must be a non-empty list"),
    (lambda s: s["grid"].update(controller="aimc"), r"\[grid\] controller must be a non-empty "
                                                    r"list"),
    (lambda s: s["grid"].update(controller=["lqr"]), r"\[grid\] controller must hold imc, aimc, "
                                                     r"pid; got 'lqr'"),
    (lambda s: s["grid"].update(controller=["aimc", "aimc"]), r"\[grid\] controller lists "
                                                              r"'aimc' twice"),
    (lambda s: s["grid"].update(turbulence=["gale"]), r"\[grid\] turbulence must hold none, "
                                                      r"light"),
    (lambda s: s["grid"].update(turbulence=[1]), r"\[grid\] turbulence must be a list of "
                                                 r"strings"),
    (lambda s: s["grid"].update(fault=["elevator=0@h=30"]), r"\[grid\] fault: fault "
                                                            r"'elevator=0@h=30'"),
    (lambda s: s["grid"].update(fault=["wings=1@t=0"]), r"\[grid\] fault: .*unknown kind"),
    (lambda s: s["grid"].update(fault=["elevator=0.5@h=30", "elevator=0.50@h=30.0"]),
     r"\[grid\] fault lists 'elevator=0.5@h=30' twice"),
    (lambda s: s["grid"].update(engine=["xplane"]), r"\[grid\] engine must hold aimc, jsbsim"),
    (lambda s: s["grid"].update(engine=["jsbsim"]), r"\[grid\] fault 'elevator=0.5@h=30' with "
                                                    r"engine jsbsim: .*sensor faults only"),
    (lambda s: s["campaign"].update(jsbsim_aircraft="c172x"),
     r"\[campaign\] jsbsim_aircraft is set but \[grid\] engine has no jsbsim"),
    (lambda s: (s["grid"].update(engine=["jsbsim"], fault=["none"]),
                s["campaign"].update(jsbsim_aircraft="no_such_plane")),
     r"\[campaign\] jsbsim_aircraft: aircraft 'no_such_plane' is neither a directory"),
    (lambda s: (s["grid"].update(engine=["jsbsim"], fault=["none"]),
                s["campaign"].update(jsbsim_aircraft=7)),
     r"\[campaign\] jsbsim_aircraft must be the name of a model shipped with JSBSim"),
    (lambda s: s["grid"].update(wind=[[1, 2]]), r"\[grid\] wind must be a list of NED winds"),
    (lambda s: s["grid"].update(wind=[1, 2, 3]), r"\[grid\] wind must be a list of NED winds"),
    (lambda s: s["grid"].update(wind=[[0, 0, "a"]]), r"\[grid\] wind must be a number in "
                                                     r"\[-25, 25\]"),
    (lambda s: s["grid"].update(wind=[[0, 0, math.nan]]), r"\[grid\] wind must be a number"),
    (lambda s: s["grid"].update(wind=[[20, 20, 0]]), r"\[grid\] wind must be at most 25 m/s"),
    (lambda s: s["grid"].update(wind=[[1, 1, 0], [1, 1, 0]]), r"\[grid\] wind lists"),
    (lambda s: s.update(sample={"wind_scale": 4.0}), r"\[grid\] wind and \[sample\] both"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={})), r"missing key \[sample\] "
                                                             r"wind_scale"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 0})),
     r"\[sample\] wind_scale must be a number in \(0, 25\]"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 4, "wind_shape": 0})),
     r"\[sample\] wind_shape must be a number in \[0.1, 20\]"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 4, "wind_max": 30})),
     r"\[sample\] wind_max must be a number in \(0, 25\]"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 20, "wind_max": 0.5})),
     r"\[sample\] wind_max = 0.5 m/s keeps .* it must keep at least 1 %"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 10**400})),
     r"\[sample\] wind_scale must be a number in \(0, 25\]"),
    (lambda s: (s["grid"].pop("wind"), s.update(sample={"wind_scale": 4, "gusts": 1})),
     r"unknown key \[sample\] gusts"),
]


@pytest.mark.parametrize(("change", "message"), BAD_SPECS)
def test_a_bad_spec_is_refused_naming_the_key(change, message):
    raw = base()
    change(raw)
    with pytest.raises(ValueError, match=message):
        parse_spec(raw, "spec.toml")


def test_a_spec_file_reads_with_its_defaults(tmp_path):
    spec = load_spec(write_spec(tmp_path))
    assert (spec.name, spec.landings, spec.seed, spec.flare) == ("test", 6, 3, True)
    assert [c.label for c in spec.cells] == [
        "aimc wind=6,10,0 turbulence=light fault=elevator=0.5@h=30 engine=aimc",
        "pid wind=6,10,0 turbulence=light fault=elevator=0.5@h=30 engine=aimc"]
    minimal = parse_spec({"campaign": {"name": "m", "landings": 1}, "grid": {}})
    assert minimal.seed == 0 and minimal.flare and minimal.aircraft == "uav200"
    assert [c.label for c in minimal.cells] == [
        "aimc wind=0,0,0 turbulence=none fault=none engine=aimc"]
    (tmp_path / "plane.toml").write_text(minimal.aircraft_text)
    moved = parse_spec({"campaign": {"name": "m", "landings": 1, "aircraft": "plane.toml"},
                        "grid": {}}, folder=tmp_path)
    assert moved.identity()["aircraft_sha256"] == minimal.identity()["aircraft_sha256"]
    (tmp_path / "bad.toml").write_text("[campaign\n")
    with pytest.raises(ValueError, match="is not valid TOML"):
        load_spec(tmp_path / "bad.toml")
    (tmp_path / "plane.toml").write_text(minimal.aircraft_text.replace("[mass]", "[mass]\nx=1"))
    with pytest.raises(ValueError, match=r"\[campaign\] aircraft 'plane.toml': unknown key"):
        parse_spec({"campaign": {"name": "m", "landings": 1, "aircraft": "plane.toml"},
                    "grid": {}}, folder=tmp_path)


def test_the_grid_is_the_cartesian_product_in_key_order():
    spec = parse_spec(base())
    assert len(spec.cells) == 2 * 2 * 1 * 2
    assert [(c.controller, c.wind, c.fault) for c in spec.cells[:4]] == [
        ("aimc", (0.0, 0.0, 0.0), "none"), ("aimc", (0.0, 0.0, 0.0), "elevator=0.5@h=30"),
        ("aimc", (6.0, 10.0, 0.0), "none"), ("aimc", (6.0, 10.0, 0.0), "elevator=0.5@h=30")]
    assert len({c.ident for c in spec.cells}) == len(spec.cells)


# -- common random numbers ---------------------------------------------------------------------
def test_seeds_are_shared_by_controllers_and_kept_when_the_grid_grows():
    spec = parse_spec(base())
    aimc, pid = spec.cells[3], spec.cells[7]
    assert aimc.conditions == pid.conditions and aimc.controller != pid.controller
    idx = np.arange(50)
    assert np.array_equal(landing_seeds(1, aimc, idx), landing_seeds(1, pid, idx))
    grown = base()
    grown["grid"]["controller"].insert(0, "imc")
    grown["grid"]["wind"].insert(1, [-6, -10, 0])
    grown["grid"]["turbulence"].append("moderate")
    old = {c.label: landing_seeds(1, c, idx) for c in spec.cells}
    new = {c.label: landing_seeds(1, c, idx) for c in parse_spec(grown).cells}
    assert len(new) == 3 * 3 * 2 * 2
    for label, seeds in old.items():
        assert np.array_equal(new[label], seeds)
    # distinct per landing, per condition and per campaign seed; in [0, 2**63)
    every = np.concatenate([landing_seeds(s, c, idx) for s in (1, 2) for c in spec.cells[:4]])
    assert len(set(every.tolist())) == every.size and every.min() >= 0
    # the documented formula, by hand
    digest = hashlib.blake2b(f"aimc campaign|1|{aimc.conditions}|7".encode(),
                             digest_size=8).digest()
    assert landing_seeds(1, aimc, [7])[0] == int.from_bytes(digest, "little") & (2**63 - 1)


def test_sampled_winds_follow_the_truncated_weibull_and_a_uniform_direction():
    sample = WindSample(scale=5.0, shape=2.0, maximum=9.0)
    cell = parse_spec({"campaign": {"name": "s", "landings": 1}, "grid": {},
                       "sample": {"wind_scale": 5.0, "wind_max": 9.0}}).cells[0]
    assert cell.wind is None and cell.wind_text == "sampled"
    seeds = landing_seeds(4, cell, np.arange(4000))
    w = sampled_winds(sample, seeds)
    speed = np.hypot(w[:, 0], w[:, 1])
    assert np.all(w[:, 2] == 0.0) and speed.max() <= 9.0
    weibull = stats.weibull_min(2.0, scale=5.0)
    assert stats.kstest(speed, lambda x: weibull.cdf(x) / weibull.cdf(9.0)).pvalue > 1e-3
    direction = np.mod(np.arctan2(w[:, 1], w[:, 0]), 2 * np.pi)
    assert stats.kstest(direction, stats.uniform(0, 2 * np.pi).cdf).pvalue > 1e-3
    assert np.array_equal(sampled_winds(sample, seeds[:10]), w[:10])  # per landing


def test_a_chunk_flies_each_landing_as_fly_does_alone():
    spec = parse_spec({"campaign": {"name": "c", "landings": 3, "seed": 9},
                       "grid": {"controller": ["imc"], "turbulence": ["light"],
                                "fault": ["gyro-bias=0.01@t=40"]},
                       "sample": {"wind_scale": 6.0}})
    cell = spec.cells[0]
    table = fly_chunk(spec, cell, [2, 0])
    assert table.column_names == list(COLUMNS) and table.num_rows == 2
    seed = int(landing_seeds(9, cell, [0])[0])
    wind = sampled_winds(spec.sample, [seed])[0]
    alone = fly("imc", wind, "light", seed=seed, design=design_autopilot(), record=False,
                faults=parse_faults("gyro-bias=0.01@t=40")).metrics[0]
    row = table.slice(1, 1).to_pylist()[0]
    assert row["landing"] == 0 and row["seed"] == seed and row["wind"] == "sampled"
    assert [row["wind_n"], row["wind_e"], row["wind_d"]] == wind.tolist()
    for key, value in alone.items():
        assert row[key] == value or (math.isnan(value) and math.isnan(row[key])), key
    assert math.isnan(row["model_gain"])  # not AIMC
    with pytest.raises(ValueError, match=f"a chunk holds 1 to {MAX_CHUNK} landings; got 0"):
        fly_chunk(spec, cell, [])


def test_a_chunk_flies_as_one_group_on_its_workers_core(monkeypatch):
    import numba

    import aimc.autoland.landing as landing

    def split(*args):
        raise AssertionError("a chunk must not split over threads")

    monkeypatch.setattr(landing, "_fly_groups", split)
    spec = parse_spec({"campaign": {"name": "c", "landings": landing.SPLIT_BATCH, "seed": 2},
                       "grid": {"controller": ["pid"]}})
    before = numba.get_num_threads()
    table = fly_chunk(spec, spec.cells[0], range(landing.SPLIT_BATCH))
    assert table.num_rows == landing.SPLIT_BATCH
    assert numba.get_num_threads() == before  # the caller's count is given back


def test_a_jsbsim_cell_flies_as_fly_does_on_jsbsim():
    # the spec's aircraft exported to JSBSim, our design of it; sensor faults fly there
    spec = parse_spec({"campaign": {"name": "j", "landings": 2, "seed": 4, "flare": False},
                       "grid": {"controller": ["aimc"], "engine": ["aimc", "jsbsim"],
                                "fault": ["altimeter-bias=0.5@t=0"]}})
    assert [c.engine for c in spec.cells] == ["aimc", "jsbsim"]
    assert "jsbsim_aircraft" not in spec.identity()
    cell = spec.cells[1]
    row = fly_chunk(spec, cell, [1]).to_pylist()[0]
    seed = int(landing_seeds(4, cell, [1])[0])
    alone = fly("aimc", seed=seed, design=design_autopilot(), record=False, flare=False,
                faults=parse_faults("altimeter-bias=0.5@t=0"), engine="jsbsim").metrics[0]
    assert row["engine"] == "jsbsim" and row["touched_down"]
    for key, value in alone.items():
        assert row[key] == value or (math.isnan(value) and math.isnan(row[key])), key
    named = parse_spec({"campaign": {"name": "j", "landings": 2, "jsbsim_aircraft": "c172x"},
                        "grid": {"engine": ["jsbsim"]}})
    assert named.identity()["jsbsim_aircraft"] == "c172x"


# -- runs --------------------------------------------------------------------------------------
def test_results_do_not_depend_on_chunks_or_workers(tmp_path, reference):
    spec, out, summary = reference
    assert (summary.wanted, summary.already, summary.flown, summary.failed) == (12, 0, 12, 0)
    assert summary.workers == 2
    ref = rows(out)
    assert len(ref) == 12
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as lc, Client(lc) as one:
        again = run_campaign(spec, tmp_path / "one", client=one, chunk=5, quiet=True)
    assert again.workers == 1
    same_rows(ref, rows(tmp_path / "one"))
    # every controller flew the same seeds and winds
    for i in range(6):
        a, p = (ref[(c.label, i)] for c in spec.cells)
        assert a["seed"] == p["seed"] and a["wind_e"] == p["wind_e"] == 10.0
    assert len(list((tmp_path / "one" / "results").glob("*.parquet"))) == 4  # 5 + 1 a cell


def test_raising_landings_extends_and_other_changes_are_refused(tmp_path, reference, cluster):
    spec, out, _ = reference
    folder = tmp_path / "copy"
    folder.mkdir()
    import shutil

    shutil.copytree(out, folder / "out")
    before = {p.name: p.read_bytes() for p in (folder / "out" / "results").iterdir()}
    more = load_spec(write_spec(tmp_path, landings=8))
    summary = run_campaign(more, folder / "out", client=cluster, chunk=3, quiet=True)
    assert (summary.wanted, summary.already, summary.flown) == (16, 12, 4)
    after = {p.name: p.read_bytes() for p in (folder / "out" / "results").iterdir()}
    assert all(after[name] == data for name, data in before.items())  # untouched
    got = rows(folder / "out")
    assert len(got) == 16
    same_rows(rows(out), {k: v for k, v in got.items() if k[1] < 6})
    assert json.loads((folder / "out" / "campaign.json").read_text())["landings"] == 8
    nothing = run_campaign(more, folder / "out", client=cluster, quiet=True)
    assert (nothing.flown, nothing.already) == (0, 16)
    with pytest.raises(ValueError, match=r"its spec differs in \[campaign\] seed"):
        run_campaign(load_spec(write_spec(tmp_path, landings=8, seed=4)), folder / "out",
                     client=cluster)
    with pytest.raises(ValueError, match=r"holds 8 landings per cell; .* landings = 6 would drop"):
        run_campaign(spec, folder / "out", client=cluster)


def test_a_killed_worker_loses_nothing_and_writes_nothing_twice(tmp_path, cluster):
    spec = load_spec(write_spec(tmp_path, landings=4, seed=11))
    result = {}
    run = threading.Thread(target=lambda: result.update(
        s=run_campaign(spec, tmp_path / "out", client=cluster, chunk=2, quiet=True)))
    run.start()
    deadline = time.time() + 120
    while time.time() < deadline and not any(cluster.processing().values()):
        time.sleep(0.05)
    busy = next(addr for addr, tasks in cluster.processing().items() if tasks)
    pid = cluster.run(os.getpid, workers=[busy])[busy]
    time.sleep(0.5)
    os.kill(pid, signal.SIGKILL)
    run.join(timeout=300)
    assert not run.is_alive()
    s = result["s"]
    assert (s.flown, s.failed) == (8, 0)
    got = rows(tmp_path / "out")
    assert sorted(got) == sorted((c.label, i) for c in spec.cells for i in range(4))
    cluster.wait_for_workers(2, timeout=60)


def test_a_chunk_that_raises_is_retried_once_then_recorded(tmp_path, monkeypatch):
    """With threads in this process, so that the patched fly is the workers' fly."""
    from distributed import Client, LocalCluster

    spec = load_spec(write_spec(tmp_path, landings=4))
    bad = spec.cells[1]
    bad_seed = int(landing_seeds(spec.seed, bad, [2])[0])
    real, calls = chunk_module.fly, []

    def flaky(controller, wind, turbulence, seed, batch, **kw):
        calls.append(list(seed))
        if controller == "pid" and bad_seed in list(seed):  # the seed is aimc's landing 2 too
            raise RuntimeError("the flight model diverged")
        return real(controller, wind, "none", seed=seed, batch=batch, **{**kw, "t_max": 1.0})

    monkeypatch.setattr(chunk_module, "fly", flaky)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as lc, Client(lc) as client:
        s = run_campaign(spec, tmp_path / "out", client=client, chunk=2, quiet=True)
    assert (s.flown, s.failed) == (6, 2)
    assert sum(bad_seed in c for c in calls) == 3  # aimc's once; pid's tried, retried once
    (label, landings, error), = s.failures
    assert label == bad.label and landings == [2, 3] and "the flight model diverged" in error
    record = json.loads(next((tmp_path / "out" / "failures").glob("*.json")).read_text())
    assert record["landings"] == [2, 3] and record["attempts"] == 2
    assert record["seeds"] == landing_seeds(spec.seed, bad, [2, 3]).tolist()
    report = summarise(tmp_path / "out")
    assert [f["cell"] for f in report["failures"]] == [bad.label]
    assert [c["landings"] for c in report["cells"]] == [4, 2]
    assert list(plan(spec, CampaignDir(tmp_path / "out").finished(), 10)) == [(bad, [2, 3])]
    monkeypatch.setattr(chunk_module, "fly", lambda *a, **kw: real(*a, **{**kw, "t_max": 1.0}))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as lc, Client(lc) as client:
        again = run_campaign(spec, tmp_path / "out", client=client, chunk=2, quiet=True)
    assert (again.flown, again.failed, again.already) == (2, 0, 6)
    assert not list((tmp_path / "out" / "failures").glob("*.json"))  # cleared
    assert summarise(tmp_path / "out")["failures"] == []


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("how", ["SIGTERM", "Ctrl-C", "lost machine"])
def test_an_interrupted_run_keeps_every_finished_landing_and_a_rerun_completes(tmp_path,
                                                                              reference, how):
    """SIGTERM to ``aimc campaign run``, or SIGKILL to it and its workers at once (a machine
    lost): the finished chunks stay, a second run flies the rest, every landing once."""
    _, ref_out, _ = reference
    path = write_spec(tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "import sys; from aimc.cli import main; sys.exit(main())",
           "campaign", "run", str(path), "--out", str(out), "--workers", "1", "--chunk", "2",
           "--quiet"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    # SIGINT at its default in the run, as for a program in a terminal's foreground: a job a
    # non-interactive shell starts in the background (a CI runner's test suite, say) inherits
    # SIGINT ignored, and a Python program keeps ignoring it
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None and not any(
            (out / "results").glob("*.parquet") if (out / "results").is_dir() else []):
        time.sleep(0.1)
    if how != "lost machine":
        if how == "SIGTERM":
            proc.send_signal(signal.SIGTERM)
        else:  # a terminal's Ctrl-C reaches the whole process group, the workers too
            os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == cli.INTERRUPTED, err
        assert "interrupted; the finished chunks are kept" in err
        assert "Traceback" not in err and "ERROR" not in err, err
    else:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=120)
        assert proc.returncode == -signal.SIGKILL
    partial = rows(out)
    assert 0 < len(partial) < 12
    if how != "lost machine":
        assert not [p for p in (out / "results").iterdir() if not p.name.endswith(".parquet")]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == cli.OK, done.stderr
    same_rows(rows(ref_out), rows(out))


def test_report_cli_writes_the_tables_and_figures_and_prints_json(tmp_path, reference,
                                                                  capsys):
    spec, out, _ = reference
    assert cli.main(["campaign", "report", str(out), "--json"]) == cli.OK
    summary = json.loads(capsys.readouterr().out)
    assert [c["label"] for c in summary["cells"]] == [c.label for c in spec.cells]
    ref = rows(out)
    for cell in summary["cells"]:
        sinks = [r["sink_rate"] for k, r in ref.items() if k[0] == cell["label"]]
        assert cell["landings"] == 6 and cell["expected"] == 6
        assert cell["sink_p50"] == pytest.approx(float(np.percentile(sinks, 50)))
    for name in ("summary.csv", "summary.md", "touchdowns.png", "sink_cdf.png"):
        assert (out / name).stat().st_size > 0
    assert (out / "touchdowns.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main(["campaign", "report", str(tmp_path)]) == cli.USAGE
    assert "has no campaign.json" in capsys.readouterr().err


def test_run_cli_refuses_bad_options_before_any_work(tmp_path, capsys):
    path = write_spec(tmp_path)
    cases = [
        (["--chunk", "0"], "argument --chunk: must be an integer from 1 to 2047"),
        (["--chunk", "-3"], "argument --chunk: must be an integer from 1 to 2047"),
        (["--workers", "0"], "argument --workers: must be an integer from 1 to 1024"),
        (["--scheduler", "host"], "argument --scheduler: must be a scheduler address"),
        (["--scheduler", "tcp://h:1", "--workers", "2"], "--workers: only for the local"),
    ]
    for extra, message in cases:
        code = cli.main(["campaign", "run", str(path), "--out", str(tmp_path / "o"), *extra])
        assert code == cli.USAGE and message in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.format(landings=0, seed=1))
    assert cli.main(["campaign", "run", str(bad), "--out", str(tmp_path / "o")]) == cli.USAGE
    assert "[campaign] landings must be an integer in [1, 1000000000]" in \
        capsys.readouterr().err
    assert not (tmp_path / "o" / "campaign.json").exists()
    assert (cli.MAX_CHUNK, cli.DEFAULT_CHUNK) == (MAX_CHUNK, DEFAULT_CHUNK)


def test_the_store_never_takes_a_partial_file_as_finished(tmp_path, reference):
    _, out, _ = reference
    import shutil

    shutil.copytree(out, tmp_path / "out")
    results = tmp_path / "out" / "results"
    first = sorted(results.glob("*.parquet"))[0]
    (results / f".{first.name}.123.tmp").write_bytes(first.read_bytes()[:100])  # torn write
    shutil.copy(first, results / (first.name + ".part"))
    done = CampaignDir(tmp_path / "out").finished()
    assert sum(len(v) for v in done.values()) == 12
    assert pq.read_table(first).num_rows == 4


def test_progress_without_a_terminal_is_a_line_at_every_tenth():
    import io

    from aimc.campaigns.runner import _Progress

    stream = io.StringIO()
    p = _Progress(total=40, initial=8, quiet=False, stream=stream)
    for n in (1, 3, 12, 16):
        p.update(n)
    p.close()
    lines = stream.getvalue().splitlines()
    assert [line.split("%")[0].strip() for line in lines] == ["30", "60", "100"]
    assert lines[-1].startswith("100 % 40/40 landings,") and "landings/s, ETA 0 s" in lines[-1]
    quiet = io.StringIO()
    q = _Progress(total=40, initial=0, quiet=True, stream=quiet)
    q.update(40)
    assert quiet.getvalue() == ""


def test_a_second_run_on_a_directory_in_use_is_refused(tmp_path):
    store = CampaignDir(tmp_path / "busy")
    with store.locked():
        probe = subprocess.run(
            [sys.executable, "-c", "import sys; from aimc.cli import main; sys.exit(main())",
             "campaign", "run", str(write_spec(tmp_path)), "--out", str(tmp_path / "busy")],
            capture_output=True, text=True, timeout=120)
        assert probe.returncode == cli.USAGE
        assert "is in use by another aimc campaign run" in probe.stderr
    with store.locked():  # free again once the holder is done
        pass
    assert not (tmp_path / "busy" / "campaign.json").exists()


def test_plan_flies_the_gaps_in_chunks_whatever_was_finished_before():
    spec = parse_spec({"campaign": {"name": "p", "landings": 23}, "grid": {}})
    cell = spec.cells[0]
    done = np.array([0, 1, 2, 5, 6, 7, 8, 9, 15, 22, 40])  # 40: beyond landings, ignored
    chunks = list(plan(spec, {cell.label: done}, 4))
    expected = [i for i in range(23) if i not in set(done.tolist())]
    assert [i for _, part in chunks for i in part] == expected
    assert [len(p) for _, p in chunks] == [4, 4, 4, 1] and all(c is cell for c, _ in chunks)
    assert missing(spec, {cell.label: done}) == len(expected)
    assert list(plan(spec, {}, 10))[-1] == (cell, list(range(20, 23)))


def test_a_cluster_without_workers_or_without_aimc_is_refused_before_anything_is_written(
        tmp_path, monkeypatch):
    from distributed import Client, LocalCluster

    from aimc.campaigns import runner

    spec = load_spec(write_spec(tmp_path, landings=2))
    monkeypatch.setattr(runner, "WORKER_WAIT", 1.0)
    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as lc, \
            Client(lc) as client:
        with pytest.raises(ValueError, match=r"has no workers after 1 s; start some"):
            run_campaign(spec, tmp_path / "none", client=client, quiet=True)
    assert not (tmp_path / "none" / "campaign.json").exists()
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as lc, \
            Client(lc) as client:
        def missing_aimc():
            raise Exception('ModuleNotFoundError("No module named \'aimc\'")')

        monkeypatch.setattr(runner, "_worker_check", missing_aimc)
        with pytest.raises(ValueError, match=r"cannot import aimc .*install aimc on every"):
            run_campaign(spec, tmp_path / "bare", client=client, quiet=True)
        monkeypatch.setattr(runner, "_worker_check", lambda: "0.0.0")
        with pytest.raises(ValueError, match=r"has aimc 0.0.0, this process .* the same "
                                             r"version"):
            run_campaign(spec, tmp_path / "old", client=client, quiet=True)
    for name in ("bare", "old"):
        assert not (tmp_path / name / "campaign.json").exists()


def test_a_lost_cluster_stops_the_run_without_recording_false_failures(tmp_path):
    from distributed import Client, LocalCluster

    from aimc.campaigns.runner import ClusterLost

    spec = parse_spec({"campaign": {"name": "l", "landings": 12},
                       "grid": {"controller": ["aimc", "pid"]}})
    out = tmp_path / "out"
    lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None)
    client = Client(lc)
    result = {}

    def go():
        try:
            result["summary"] = run_campaign(spec, out, client=client, chunk=1, quiet=True)
        except BaseException as exc:
            result["error"] = exc

    run = threading.Thread(target=go, daemon=True)
    run.start()
    deadline = time.time() + 180
    while time.time() < deadline and not list(out.glob("results/*.parquet")):
        time.sleep(0.05)
    lc.close()
    run.join(timeout=120)
    client.close()
    assert isinstance(result.get("error"), ClusterLost), result
    assert not list(out.glob("failures/*.json"))
    assert 1 <= len(rows(out)) < 24


@pytest.mark.parametrize("name", ["campaign.toml", "windward.toml", "c172x.toml"])
def test_the_example_specs_load(name):
    spec = load_spec(Path(__file__).resolve().parents[1] / "examples" / name)
    assert spec.cells and spec.landings >= 300
