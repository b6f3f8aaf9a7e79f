"""The command line under bad input: every option checked before the work, ``--out`` checked
and created before it, one line on standard error for every failure, exit codes as documented
in docs/cli.md, files already in the output folder left alone.

The studies are replaced by cheap stand-ins that record that they ran and write one figure
under ``--out`` (so a test can tell "refused before the work" from "failed after it"). The first
part tests each rule on its own; the second fuzzes every command's options with hypothesis.
"""

import contextlib
import functools
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import aimc
import aimc.autoland
import aimc.cli
from aimc.autoland.landing import LandingResult
from aimc.cli import build_parser, main
from aimc.experiments import aircraft_report, design_demo, fault_study, process_scenarios, rls_demo

SENTINEL = b"\x00user data\xff"
#: The figure each stand-in writes under --out (reproduce: its one section's Markdown file).
FIGURE = {"design": "design_sensitivity.png", "rls-demo": "fig4_rls.png",
          "processes": "process_a.png", "landing": "landing_aimc.png", "reproduce": "one.md",
          "faults": "faults.csv"}
OUT_COMMANDS = tuple(FIGURE)


def _write(path: Path) -> Path:
    path.write_bytes(b"figure")
    return path


def landing_result(controller="aimc", wind=(0.0, 0.0, 0.0), touched=True, stopped=True):
    """What ``fly`` returns for one aircraft, recorded for 2 s."""
    nan = math.nan
    if touched:
        m = {"touched_down": True, "x": -1.5, "y": 0.02, "sink_rate": 0.46, "airspeed": 44.9,
             "ground_speed": 44.9, "pitch_deg": 2.4, "bank_deg": 0.1, "time": 79.0,
             "heading_deg": 0.0, "drift_velocity": 0.0, "crab_deg": 0.0, "on_runway": True,
             "flare_height": 1.0, "bounced": False, "stopped": stopped,
             "rollout_distance": 335.0 if stopped else nan, "stopped_on_runway": stopped,
             "max_wheel_offset": 0.9, "wing_strike": False, "tipped_over": False,
             "q_rms_error": 0.01}
    else:
        m = {"touched_down": False, "time": nan, "bounced": False, "on_runway": False,
             "rollout_distance": nan, "stopped": False, "stopped_on_runway": False,
             "max_wheel_offset": nan, "wing_strike": False, "tipped_over": False,
             "flare_height": nan, "q_rms_error": 0.01}
    t = np.arange(1, 101) * 0.02
    series = {k: np.zeros((100, 1)) for k in ("height", "airspeed", "sink_rate", "pitch")}
    return LandingResult(metrics=[m], t=t, series=series, controller=controller,
                         wind=tuple(float(w) for w in wind))


class StandIns:
    """Cheap stand-ins for every study. ``calls`` lists (name, arguments) of the ones that ran;
    ``fail`` (an exception) is raised by the work instead of computing."""

    def __init__(self, mp: pytest.MonkeyPatch, touched=True, stopped=True, fail=None,
                 real_landing_figure=True):
        self.calls: list[tuple[str, object]] = []
        self.fail = fail
        mp.setattr(design_demo, "run", lambda cases=None: self._work("design", cases) or {
            "rows": [{"process": "p", "rule": "imc (exact)", "kp": math.nan, "Ms": 1.4}],
            "robust": [{"process": "p", "robust_lambda": 0.5}]})
        mp.setattr(design_demo, "figure", lambda cases, out: _write(out / FIGURE["design"]))
        mp.setattr(rls_demo, "run", lambda **kw: self._work("rls-demo", kw) or {
            "theta_true": [1.5, 0.6, 2.0, -1.4], "theta_final": [1.5, 0.6, 2.0, -1.4],
            "converged_step": 3, "error_rls": 0.0, "options": kw, "history": [[0.0] * 4]})
        mp.setattr(rls_demo, "figures", lambda result, out: [_write(out / FIGURE["rls-demo"])])
        mp.setattr(process_scenarios, "run", lambda seed=0: self._work("processes", seed) or (
            [{"scenario": "a", "controller": "imc", "iae": 1.0}], {"a": ("sc", {})}))
        mp.setattr(process_scenarios, "figure",
                   lambda sc, series, out: _write(out / FIGURE["processes"]))
        mp.setattr(aircraft_report, "report",
                   lambda params=None: self._work("aircraft", params) or {"mass": 200.0})
        mp.setattr(aircraft_report, "text", lambda r: "aircraft of 200 kg")

        def fly(controller="aimc", wind=(0.0, 0.0, 0.0), turbulence="none", seed=0, **kw):
            self._work("landing", (controller, tuple(wind), turbulence, seed,
                                   kw.get("engine", "aimc"), kw.get("aircraft")))
            return landing_result(controller, wind, touched, stopped)

        mp.setattr(aimc.autoland, "fly", fly)
        if not real_landing_figure:
            mp.setattr(aimc.cli, "_landing_figure",
                       lambda res, out, flown_by="": _write(out / f"landing_{res.controller}.png"))

        def fault_rows(faults=(), n=200, seed=1, **kw):
            self._work("faults", (tuple(faults), n, seed, kw.get("target_n")))
            return [{**dict.fromkeys(fault_study.COLUMNS, 1.0), "fault": f, "controller": c,
                     "safe %": 99.0, "safe low": 95.0, "safe high": 99.9}
                    for f in faults for c in ("IMC", "AIMC")]

        def fault_figure(spec, path, **kw):
            path.parent.mkdir(parents=True, exist_ok=True)
            return _write(path)

        mp.setattr(fault_study, "run", fault_rows)
        mp.setattr(fault_study, "engine_out_glide", lambda *a, **kw: {"lift to drag": 10.5})
        mp.setattr(fault_study, "figure", fault_figure)

        def study(args):
            self._work("reproduce", args.landings)
            return aimc.cli._Section("## One\n\nbody", lambda out: [_write(out / "one.png")])

        mp.setattr(aimc.cli, "STUDIES", (("one", study),))

    def _work(self, name, arguments):
        self.calls.append((name, arguments))
        if self.fail is not None:
            raise self.fail

    @property
    def ran(self) -> bool:
        return bool(self.calls)


@pytest.fixture(autouse=True)
def in_a_scratch_folder(tmp_path, monkeypatch):
    """Every test runs in its own folder: a default ``out`` is made there, not in the project."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def stand_ins(monkeypatch):
    return StandIns(monkeypatch)


def run(argv) -> tuple[int, str, str]:
    """``main(argv)``: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def one_error_line(err: str, *names: str) -> str:
    """The single stderr line of a failure; it names one of ``names``."""
    assert "Traceback" not in err
    assert err.endswith("\n") and "\n" not in err[:-1] and "\r" not in err, repr(err)
    lines = err.splitlines()
    assert re.match(r"aimc( [a-z-]+){0,2}: error: ", lines[0]), lines[0]
    assert any(n in lines[0] for n in names), (names, lines[0])
    return lines[0]


def tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture
def target(tmp_path):
    """An output folder holding a user's file."""
    folder = tmp_path / "target"
    folder.mkdir()
    (folder / "sentinel.bin").write_bytes(SENTINEL)
    return folder


# -- --out is checked before the work -----------------------------------------------------------

BAD_OUT = {
    "existing file": ("sentinel.bin", "is a file, not a directory"),
    "under a file": ("sentinel.bin/sub", "is a file, so the directory"),
    "empty": (None, "must name a directory; got an empty string"),
}


@pytest.mark.parametrize("command", OUT_COMMANDS)
@pytest.mark.parametrize("case", BAD_OUT)
def test_a_bad_out_is_refused_before_the_work(command, case, stand_ins, target):
    name, message = BAD_OUT[case]
    out = "" if name is None else str(target / name)
    before = tree(target.parent)
    code, stdout, err = run([command, "--out", out])
    assert code == 2 and stdout == ""
    assert message in one_error_line(err, "argument --out")
    assert not stand_ins.ran  # refused at once, not after the work
    assert tree(target.parent) == before
    assert (target / "sentinel.bin").read_bytes() == SENTINEL


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_an_unwritable_out_is_refused_before_the_work_and_left_as_it_was(
        command, stand_ins, target, monkeypatch):
    # tests may run as root, for whom no directory is read-only: refuse the probe file instead
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(kwargs.get("dir")))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    before = tree(target.parent)
    code, _, err = run([command, "--out", str(target / "new" / "deeper")])
    assert code == 2
    line = one_error_line(err, "argument --out")
    assert "cannot write in" in line and "Permission denied" in line
    assert not stand_ins.ran
    assert tree(target.parent) == before  # the directories it created are gone again


def test_a_default_out_that_is_a_file_is_refused_before_the_work(stand_ins, tmp_path,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("out").write_bytes(SENTINEL)
    for command in ("rls-demo", "processes", "reproduce"):
        code, _, err = run([command])
        assert code == 2
        assert "'out' is a file" in one_error_line(err, "argument --out")
    assert not stand_ins.ran and Path("out").read_bytes() == SENTINEL


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_a_write_that_fails_after_the_work_prints_the_result_then_one_line(
        command, stand_ins, target):
    (target / FIGURE[command]).mkdir()  # the figure's name is taken by a directory
    code, stdout, err = run([command, "--out", str(target)])
    assert code == 1 and stand_ins.ran
    line = one_error_line(err, "--out")
    assert f"cannot write {str(target / FIGURE[command])!r}" in line and "Is a directory" in line
    assert stdout.strip()  # the computed result is not lost
    assert (target / "sentinel.bin").read_bytes() == SENTINEL


@pytest.mark.parametrize("command", ["design", "rls-demo", "processes", "landing"])
def test_json_mode_prints_the_result_when_the_figure_cannot_be_written(command, stand_ins,
                                                                      target):
    (target / FIGURE[command]).mkdir()
    code, stdout, err = run([command, "--json", "--out", str(target)])
    assert code == 1
    one_error_line(err, "--out")
    result = json.loads(stdout)  # processes prints a list of rows, the others an object
    if isinstance(result, dict):
        assert "figure" not in result and "figures" not in result


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_a_command_that_fails_removes_only_the_folders_it_created(command, target,
                                                                 monkeypatch):
    StandIns(monkeypatch, fail=ValueError("lam must be > 0; got 0.0"))
    before = tree(target.parent)
    code, _, err = run([command, "--out", str(target / "new" / "deeper")])
    assert code == 2
    assert one_error_line(err, "lam must be > 0") == f"aimc {command}: error: lam must be > 0; " \
                                                     "got 0.0"
    assert tree(target.parent) == before
    code, _, _ = run([command, "--out", str(target)])  # an existing folder stays
    assert code == 2 and (target / "sentinel.bin").read_bytes() == SENTINEL


# -- options are checked at parse time ----------------------------------------------------------


def test_landings_are_checked_before_any_study(stand_ins):
    for bad in ("0", "-3", "1.5", "100001", "many"):
        code, _, err = run(["reproduce", "--landings", bad])
        assert code == 2
        assert "from 1 to 100000" in one_error_line(err, "argument --landings")
    assert not stand_ins.ran


def test_rls_demo_period_below_two_is_refused_not_replaced(stand_ins):
    for bad in ("0", "1", "-4"):
        code, _, err = run(["rls-demo", "--json", "--period", bad])
        assert code == 2
        assert "from 2 to 100000" in one_error_line(err, "argument --period")
    assert not stand_ins.ran
    assert run(["rls-demo", "--json", "--period", "3"])[0] == 0
    assert stand_ins.calls[-1][1]["period"] == 3


@pytest.mark.parametrize("command", ["rls-demo", "processes", "landing"])
def test_every_seed_below_two_to_the_63_works_and_the_error_says_so(command, stand_ins):
    top = 2**63 - 1
    assert run([command, "--json", "--seed", str(top)])[0] == 0
    arguments = stand_ins.calls[-1][1]
    seed_used = {"processes": lambda a: a, "rls-demo": lambda a: a["seed"],
                 "landing": lambda a: a[3]}[command](arguments)
    assert seed_used == top
    for bad in (str(2**63), str(10**30), "-1", "1.0", "x"):
        code, _, err = run([command, "--seed", bad])
        assert code == 2
        assert "0 <= seed < 2**63" in one_error_line(err, "argument --seed")
    help_text = io.StringIO()
    with contextlib.redirect_stdout(help_text):
        assert main([command, "--help"]) == 0
    assert "2**63" in help_text.getvalue()


def test_a_non_finite_number_is_one_short_line(stand_ins):
    for value in ("nan", "inf", "-inf", "1e400"):
        code, _, err = run(["rls-demo", "--noise-std", value])
        assert code == 2
        line = one_error_line(err, "argument --noise-std")
        assert len(line) < 150 and "from 0 to 1e+06" in line
    assert not stand_ins.ran


def test_negative_values_reach_the_option(stand_ins):
    for argv in (["--wind", "-6,-10,0"], ["--wind=-6,-10,0"], ["--wind", "-6e0,-1e1,-0.0"]):
        assert run(["landing", "--json", *argv])[0] == 0
        assert stand_ins.calls[-1][1][1] == (-6.0, -10.0, 0.0)
    code, _, err = run(["rls-demo", "--noise-std", "-1e-3"])  # a number, but out of range
    assert code == 2 and "got '-1e-3'" in one_error_line(err, "argument --noise-std")
    # a path is left as it is: "--out -x" is a missing value, "--out=-x" the folder -x
    code, _, err = run(["design", "--out", "-x"])
    assert code == 2 and "expected one argument" in one_error_line(err, "argument --out")
    assert run(["design", "--out=-x"])[0] == 0 and Path("-x", FIGURE["design"]).exists()
    assert run(["design", "--out", "-1e3"])[0] == 2 and not Path(" -1e3").exists()


def test_history_without_json_is_refused(stand_ins):
    code, _, err = run(["rls-demo", "--history"])
    assert code == 2 and "only with --json" in one_error_line(err, "argument --history")
    assert not stand_ins.ran


# -- Ctrl-C, closed pipes and other errors ------------------------------------------------------


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_ctrl_c_exits_130_quietly_and_removes_the_new_out(command, target, monkeypatch):
    StandIns(monkeypatch, fail=KeyboardInterrupt())
    before = tree(target.parent)
    assert run([command, "--out", str(target / "new")]) == (130, "", "")
    assert tree(target.parent) == before


def test_a_closed_pipe_ends_quietly_with_0(tmp_path):
    code = ("import sys\n"
            "import aimc.experiments.design_demo as d\n"
            "from aimc.cli import main\n"
            "d.run = lambda cases=None: {'rows': [{'rule': str(i)} for i in range(50000)],\n"
            "                            'robust': [{'x': 1}]}\n"
            "sys.exit(main(['design']))\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(aimc.__file__).parents[1]), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, cwd=tmp_path)
    first = proc.stdout.readline()
    proc.stdout.close()  # what `| head -1` does
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 0
    assert first.startswith(b"Controller parameters")
    assert err == b""  # no traceback, no "Exception ignored" at exit


def test_an_internal_error_is_one_line_with_exit_1(monkeypatch):
    StandIns(monkeypatch, fail=AttributeError("'AIMC' object has no attribute 'ensure'"))
    code, _, err = run(["landing"])
    assert code == 1
    assert "internal error: AttributeError" in one_error_line(err, "AIMC_TRACEBACK")
    monkeypatch.setenv("AIMC_TRACEBACK", "1")
    with pytest.raises(AttributeError):
        run(["landing"])


def test_an_unreadable_params_file_is_refused_at_parse_time(stand_ins, tmp_path):
    cases = {"": "empty string", str(tmp_path): "is a directory",
             str(tmp_path / "missing.toml"): "does not exist"}
    (tmp_path / "bad.toml").write_text("[mass\n")
    cases[str(tmp_path / "bad.toml")] = "not valid TOML"
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00")
    cases[str(tmp_path / "binary.toml")] = "not UTF-8"
    for path, message in cases.items():
        code, _, err = run(["aircraft", "--params", path])
        assert code == 2 and message in one_error_line(err, "argument --params")
    assert not stand_ins.ran


# -- JSON mode and landings -----------------------------------------------------------------------


@pytest.mark.parametrize("command", ["rls-demo", "processes", "design", "landing"])
def test_json_without_out_writes_no_file(command, stand_ins, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, stdout, _ = run([command, "--json"])
    assert code == 0 and json.loads(stdout)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("json_mode", [False, True], ids=["text", "json"])
def test_a_landing_without_touchdown_says_so_and_exits_1(json_mode, monkeypatch):
    StandIns(monkeypatch, touched=False)
    code, stdout, err = run(["landing", "--wind", "0,0,-10", *(["--json"] if json_mode else [])])
    assert code == 1
    assert "no touchdown within 2.0 s" in one_error_line(err, "no touchdown")
    if json_mode:
        r = json.loads(stdout)
        assert r["touched_down"] is False and r["rollout_distance"] is None
    else:
        first, second = stdout.splitlines()[:2]
        assert first == "engine aimc: our 6-DOF model of the paper's UAV"
        assert second.startswith("no touchdown within 2.0 s") and "nan" not in stdout
        assert "wheels 0.0 m up" in stdout


@pytest.mark.parametrize("json_mode", [False, True], ids=["text", "json"])
def test_a_landing_still_rolling_at_the_end_says_the_roll_out_was_not_finished(json_mode,
                                                                              monkeypatch):
    StandIns(monkeypatch, stopped=False)
    code, stdout, err = run(["landing", *(["--json"] if json_mode else [])])
    assert code == 0 and err == ""
    if json_mode:
        assert json.loads(stdout)["rollout_distance"] is None
    else:
        assert "roll-out not finished" in stdout and "nan" not in stdout


def test_a_landing_figure_is_drawn_and_named(stand_ins, target):
    code, stdout, _ = run(["landing", "--controller", "pid", "--out", str(target)])
    assert code == 0 and "roll-out 335 m" in stdout
    assert (target / "landing_pid.png").stat().st_size > 1000
    assert stdout.endswith(f"wrote {target / 'landing_pid.png'}\n")


# -- fuzzing ----------------------------------------------------------------------------------
#
# An example gives every command line option it names a value the documented rule (docs/cli.md)
# accepts, except one suspect option, whose value can be anything and is drawn together with the
# rule's verdict: a number is what Python's float() reads, inside the option's range; an integer
# what int() reads, inside its range; a choice compares without surrounding white space. One
# suspect at a time, so that a wrongly accepted value is not hidden by another one refused.

FUZZ = settings(max_examples=30, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

JUNK = st.one_of(
    st.sampled_from(["", " ", "nan", "-nan", "NaN", "inf", "-inf", "Infinity", "-Infinity",
                     "1e309", "-1e309", "1e-400", "0x10", "1_000", "٣", "--json", "-x", "--",
                     "-", "1,2", "1,2,3", ",,", "1e3", "-0", "+5", "5.", ".5", "-.5", "None",
                     "\n", "1\n2", "\r", "1\x00", "9" * 5000, "-1e5", "- 5"]),
    st.text(max_size=12),
)


def _float_or_none(text: str):
    """What float() reads, in ASCII without underscores (the CLI's numbers are decimal, as
    docs/cli.md writes them; float() also reads other scripts' digits and 1_000)."""
    if not text.isascii() or "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def _int_or_none(text: str):
    """What int() reads, in ASCII without underscores (as :func:`_float_or_none`)."""
    if not text.isascii() or "_" in text:
        return None
    try:
        return int(text)
    except ValueError:
        return None


def _library_float(text: str):
    """What float() reads: the fault grammar's numbers (:func:`aimc.uav.faults.parse_fault`)."""
    try:
        return float(text)
    except ValueError:
        return None


class Rule:
    """One option's values: ``valid`` texts it accepts; ``anything`` as (text, accepted), drawn
    from the edge cases ``special``, the texts ``other``, junk, and valid ones."""

    def __init__(self, valid, special: list[str], other, accepts):
        self.valid = valid
        self.anything = st.one_of(st.sampled_from(special), other, JUNK, valid).map(
            lambda t: (t, accepts(t)))


SPECIAL = ["nan", "inf", "-inf", "NaN", "-Infinity", "1e309", "-1e309", "1e-320", "-0.0"]


def number(low: float, high: float) -> Rule:
    inside = st.floats(low, high, allow_nan=False)
    edges = [repr(low), repr(high), repr(low - max(abs(low), 1.0) * 1e-9),
             repr(high * (1 + 1e-9)), repr(-high)]
    return Rule(st.one_of(inside.map(repr), inside.map(lambda x: f"{x:.3e}")), SPECIAL + edges,
                st.one_of(st.floats().map(repr), st.integers(-10**12, 10**12).map(str)),
                lambda t: (x := _float_or_none(t)) is not None and low <= x <= high)


def integer(low: int, high: int) -> Rule:
    return Rule(st.integers(low, high).map(str),
                [str(low - 1), str(high + 1), str(-high), str(2**63), str(2**64), f"{low}.0",
                 f"{high}e0", f" {low} ", str(low), str(high)],
                st.one_of(st.integers().map(str), st.integers(low, high).map(lambda k: f" {k} ")),
                lambda t: (k := _int_or_none(t)) is not None and low <= k <= high)


def choice(options) -> Rule:
    return Rule(st.sampled_from(options), [f" {options[0]}\t", options[0].upper(),
                                           options[0][:-1], f"{options[0]},{options[1]}"],
                st.sampled_from(options).map(lambda c: f" {c}\t"),
                lambda t: t.strip() in options)


def _wind_ok(text: str) -> bool:
    parts = [_float_or_none(p) for p in text.strip().split(",")]
    return len(parts) == 3 and all(p is not None and -100 <= p <= 100 for p in parts)


COMPONENT = st.floats(-100, 100).map(repr)
ANY_COMPONENT = st.one_of(COMPONENT, st.floats().map(repr),
                          st.sampled_from(["", "x", "-0", "1e3", "100.0001", "-100.5", " 5 ",
                                           *SPECIAL]))
WIND = Rule(st.lists(COMPONENT, min_size=3, max_size=3).map(",".join),
            ["-6,-10,0", "6,10", "6,10,0,0", "nan,0,0", "0,0,inf", "0,0,-100", "100,0,0",
             "0,100.5,0", "0,-1e3,0", "1,,2", " 1 , 2 , 3 ", "1;2;3"],
            st.one_of(st.lists(ANY_COMPONENT, min_size=3, max_size=3).map(",".join),
                      st.lists(ANY_COMPONENT, max_size=5).map(",".join)),
            _wind_ok)


def _gain_ok(text: str) -> bool:
    return (x := _float_or_none(text)) is not None and 1e-6 <= abs(x) <= 1e6


GAIN = Rule(number(1e-6, 1e6).valid.flatmap(lambda t: st.sampled_from([t, "-" + t])),
            ["0", "-0", "1e-7", "-1e-7", "1e6", "-1e6", "1.000001e6", "nan", "-inf"],
            number(-1e7, 1e7).valid, _gain_ok)

#: --out: (name under the example's folder, accepted, the write fails after the work); the
#: folder "blocked" holds a directory under every figure's name.
ODD_NAME = st.text(st.characters(blacklist_characters="/\x00", blacklist_categories=("Cs",)),
                   min_size=1, max_size=30).filter(
    lambda s: s not in (".", "..", "sentinel.bin", "blocked") and len(s.encode()) < 200)
GOOD_OUT = st.one_of(st.sampled_from(["new/deeper", "."]), ODD_NAME)
ANY_OUT = st.one_of(
    st.sampled_from([("", False, False), ("sentinel.bin", False, False),
                     ("sentinel.bin/sub", False, False), ("x" * 300, False, False),
                     ("a\x00b", False, False), ("blocked", True, True)]),
    GOOD_OUT.map(lambda name: (name, True, False)))
#: --params: (path in the example's folder, accepted).
GOOD_PARAMS = st.just("good.toml")
ANY_PARAMS = st.sampled_from([("good.toml", True), ("", False), ("missing.toml", False),
                              ("target", False), ("bad.toml", False), ("binary.toml", False),
                              ("a\x00b", False)])

#: --fault: KIND=VALUE@t=SECONDS or @h=METRES; a value and a trigger are what float() reads,
#: inside the kind's range (docs/faults.md) and the trigger's (t in [0, 1e5] s, h in
#: [0, 2e4] m).
FAULT_RANGES = {"elevator": (0.0, 100.0, False), "elevator-rate": (0.0, 100.0, False),
                "cg": (-0.5, 0.5, True), "mass": (-math.inf, math.inf, True),
                "icing": (0.0, 1.0, True), "engine": (0.0, 1.0, True),
                "gyro-bias": (-1.0, 1.0, True), "gyro-dropout": (0.0, 1000.0, False),
                "altimeter-bias": (-100.0, 100.0, True),
                "altimeter-dropout": (0.0, 1000.0, False)}


def _one_fault(text: str):
    """(kind, value) of one ``KIND=VALUE@t=S|@h=M`` inside its kind's and its trigger's range,
    else None."""
    what, at_sign, trigger = text.strip().partition("@")
    kind, eq, value = what.partition("=")
    when, eq2, at = trigger.partition("=")
    if not (at_sign and eq and eq2) or kind.strip() not in FAULT_RANGES \
            or when.strip() not in ("t", "h"):
        return None
    low, high, closed = FAULT_RANGES[kind.strip()]
    v, a = _library_float(value), _library_float(at)
    ok = (v is not None and a is not None and math.isfinite(v)
          and (low <= v if closed else low < v) and v <= high
          and 0.0 <= a <= (1e5 if when.strip() == "t" else 2e4))
    return (kind.strip(), v) if ok else None


def _faults_of(text: str):
    """The (kind, value) pairs of a --fault value (faults joined by + before a kind), or None
    if one of them is not a fault."""
    parts = [_one_fault(p) for p in re.split(r"\+(?=[a-z])", text.strip())]
    return None if any(p is None for p in parts) else parts


#: How one kind's faults compose (docs/faults.md): their values multiply or add, and whichever
#: of them have triggered must keep the kind in its range (the factors below 1, or above,
#: together; the negative values, or positive, together); icing's factors 1 + s (F − 1)
#: multiply, each within the worst ice's; the mass changes must leave between a tenth and ten
#: times the shipped aircraft's 200 kg.
COMPOSE = {"elevator": (math.prod, 1.0), "elevator-rate": (math.prod, 1.0),
           "cg": (math.fsum, 0.0), "gyro-bias": (math.fsum, 0.0),
           "altimeter-bias": (math.fsum, 0.0)}
ICING = (0.90, 0.78, 1.44, 0.88)  # docs/faults.md: CLα, the stall angle, CD0, Cmδe at severity 1
SHIPPED_MASS = 200.0


def _composes(pairs) -> bool:
    """Whether the faults (kind, value) of one flight may fly together."""
    for kind, (combine, neutral) in COMPOSE.items():
        values = [v for k, v in pairs if k == kind]
        if len(values) > 1:
            low, high, closed = FAULT_RANGES[kind]
            for x in (combine([v for v in values if v < neutral]),
                      combine([v for v in values if v > neutral])):
                if not ((low <= x if closed else low < x) and x <= high):
                    return False
    ice = [v for k, v in pairs if k == "icing"]
    if len(ice) > 1 and not all(min(1.0, F) - 1e-12 <= math.prod(1 + s * (F - 1) for s in ice)
                                <= max(1.0, F) + 1e-12 for F in ICING):
        return False
    dm = [v for k, v in pairs if k == "mass"]
    lightest = SHIPPED_MASS + math.fsum(min(v, 0.0) for v in dm)
    heaviest = SHIPPED_MASS + math.fsum(max(v, 0.0) for v in dm)
    return lightest >= 0.1 * SHIPPED_MASS and heaviest <= 10.0 * SHIPPED_MASS


def _fault_ok(text: str) -> bool:
    pairs = _faults_of(text)
    return pairs is not None and _composes(pairs)


_FAULT_VALID = st.sampled_from(list(FAULT_RANGES)).flatmap(
    lambda k: st.tuples(st.just(k), st.floats(max(FAULT_RANGES[k][0], -100.0) + 1e-3,
                                              min(FAULT_RANGES[k][1], 100.0)),
                        st.sampled_from("th"), st.floats(0.0, 2e4))).map(
    lambda p: f"{p[0]}={p[1]!r}@{p[2]}={p[3]!r}")
FAULT = Rule(_FAULT_VALID,
             ["elevator=0.5@h=30", "elevator=0@h=30", "elevatr=1@h=30", "elevator=1@x=30",
              "elevator@h=30", "elevator=1", "icing=2@t=0", "icing=1@t=-1", "mass=-40@t=20",
              "cg=0.6@t=1", "engine=nan@h=30", "gyro-dropout=0@h=5", "elevator=1@h=2e4",
              "elevator=1@h=20001", "altimeter-bias=0.5@t=0", " cg = 0.1 @ t = 20 "],
             st.text(max_size=20), _fault_ok)
SEED = integer(0, 2**63 - 1)

#: --aircraft: a model shipped with JSBSim or a directory holding exactly one
#: aircraft/NAME/NAME.xml ("export" in the example's folder; "two" holds two, "target" none).
#: Whether a text is accepted depends on the file system, so the verdict is taken in the
#: example's folder (:func:`_landing_verdict`); the Rule's own is a placeholder.
try:
    import jsbsim as _jsbsim

    JSBSIM_ROOT = Path(_jsbsim.get_default_root_dir())
except ImportError:  # the jsbsim engine is optional: every --engine jsbsim is then refused
    JSBSIM_ROOT = None
SHIPPED_AIRCRAFT = (sorted(d.name for d in (JSBSIM_ROOT / "aircraft").iterdir()
                           if (d / f"{d.name}.xml").is_file())
                    if JSBSIM_ROOT is not None else [])
AIRCRAFT = Rule(st.sampled_from(["c172x", "export", "./export/", *SHIPPED_AIRCRAFT[:5]]),
                ["c172x", " c172x", "C172X", "c172x/", "c172x.xml", "aircraft/c172x", "", ".",
                 "two", "target", "export/aircraft", "missing", "a\x00b", "x" * 300, "/",
                 *SHIPPED_AIRCRAFT[-3:]],
                st.text(max_size=12), lambda t: None)
#: The fault kinds the JSBSim engine flies (docs/faults.md: the sensor faults).
SENSOR_FAULTS = ("gyro-bias", "gyro-dropout", "altimeter-bias", "altimeter-dropout")


def _aircraft_ok(text: str) -> bool:
    """Whether ``--aircraft TEXT`` names something to fly, in the current folder."""
    if text == "" or "\x00" in text:
        return False
    if os.path.isdir(text):
        folder = os.path.join(text, "aircraft")
        try:
            names = [n for n in os.listdir(folder)
                     if os.path.isfile(os.path.join(folder, n, f"{n}.xml"))]
        except OSError:
            return False
        return len(names) == 1
    return "/" not in text and text in SHIPPED_AIRCRAFT


def _value(argv: list[str], option: str):
    """The value given to ``option`` in ``argv`` (None if absent)."""
    return argv[argv.index(option) + 1] if option in argv else None


def _landing_verdict(argv: list[str]):
    """The option ``aimc landing`` refuses once every value has parsed (None: none), in the
    order docs/cli.md gives: --aircraft without --engine jsbsim; --engine jsbsim without the
    jsbsim package; an --aircraft that names nothing; an airframe --fault with JSBSim; faults
    that do not compose (every --fault of the flight together); on our engine a --wind the
    aircraft cannot trim in."""
    engine = (_value(argv, "--engine") or "aimc").strip()
    aircraft = _value(argv, "--aircraft")
    faults = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--fault"]
    if aircraft is not None and engine != "jsbsim":
        return "--aircraft"
    if engine == "jsbsim" and JSBSIM_ROOT is None:
        return "--engine"
    if aircraft is not None and not _aircraft_ok(aircraft):
        return "--aircraft"
    pairs = [p for f in faults for p in _faults_of(f)]
    if engine == "jsbsim" and any(k not in SENSOR_FAULTS for k, _ in pairs):
        return "--fault"
    if not _composes(pairs):
        return "--fault"
    wind = _value(argv, "--wind")
    if engine == "aimc" and not _trims(tuple(_float_or_none(w) for w in wind.split(","))
                                       if wind is not None else (0.0, 0.0, 0.0)):
        return "--wind"
    return None


@functools.cache
def _trims(wind) -> bool:
    """Whether the shipped aircraft trims for the approach in ``wind`` (the library's trim:
    what it can fly is its to say; the CLI's part is to ask before flying and name --wind)."""
    from aimc.autoland.landing import initial_state
    from aimc.autoland.track import StandardTrack
    from aimc.uav.params import load_params

    try:
        initial_state(load_params(), wind, StandardTrack())
    except (ValueError, RuntimeError):
        return False
    return True


#: --export-jsbsim: (folder under the example's, accepted); the export refuses an existing
#: file, a folder under a file and a name too long for the file system.
GOOD_EXPORT = st.one_of(st.sampled_from(["jsb", ".", "target", "target/new/deeper"]),
                        ODD_NAME.map(lambda name: f"target/{name}"))
ANY_EXPORT = st.one_of(
    st.sampled_from([("", False), ("target/sentinel.bin", False),
                     ("target/sentinel.bin/sub", False), ("a\x00b", False), ("x" * 300, False)]),
    GOOD_EXPORT.map(lambda d: (d, True)))
JSBSIM_NAME = Rule(st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,15}", fullmatch=True),
                   ["uav200", "_", "a1", "1a", "", " uav", "uav ", "uav-1", "a.b", "a/b", "é",
                    "uav\n", "-uav", "Z9_"],
                   st.text(max_size=12),
                   lambda t: re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", t) is not None)
#: Command → {option: Rule}; --foptd takes three values, --out, --params and --export-jsbsim
#: are files.
OPTIONS = {
    "design": {"--foptd": None, "--out": None},
    "rls-demo": {"--noise-std": number(0, 1e6), "--output-noise-std": number(0, 1e6),
                 "--seed": SEED, "--steps": integer(1, 10**5), "--period": integer(2, 10**5),
                 "--f0": number(1e-6, 1e12), "--out": None, "--history": None},
    "processes": {"--seed": SEED, "--out": None},
    "aircraft": {"--params": None, "--export-jsbsim": None, "--name": JSBSIM_NAME},
    "landing": {"--controller": choice(("imc", "aimc", "pid")), "--wind": WIND,
                "--turbulence": choice(("none", "light", "moderate", "severe")),
                "--seed": SEED, "--out": None, "--flare": None, "--no-flare": None,
                "--anti-windup": None, "--no-anti-windup": None,
                "--fault": FAULT, "--engine": choice(("aimc", "jsbsim")),
                "--aircraft": AIRCRAFT},
    "reproduce": {"--landings": integer(1, 10**5), "--out": None},
    "faults": {"--landings": integer(1, 10**5), "--target-landings": integer(1, 10**5),
               "--fault": FAULT, "--seed": SEED, "--out": None},
}
TIME = number(1e-6, 1e6)


def draw_command_line(data, command: str, suspect: str):
    """(argv, the refused suspect option or None, the --out name or None, write fails).

    ``suspect`` is the option that may be given anything ("" for none; "--out=blocked": an
    output folder where the figure's name is taken by a directory)."""
    options = list(OPTIONS[command])
    json_mode = command != "reproduce" and data.draw(st.booleans(), label="--json")
    argv, refused, out, write_fails = [command, *(["--json"] if json_mode else [])], None, None, \
        False
    for option in data.draw(st.permutations(options), label="order"):
        if option != suspect.partition("=")[0] and not data.draw(st.booleans(),
                                                                 label=f"{option}?"):
            continue
        if option in ("--flare", "--no-flare", "--anti-windup", "--no-anti-windup"):
            # one of each pair (they exclude each other: tests/test_flare.py, test_faults.py)
            pair = {option, option.replace("--no-", "--") if "--no-" in option
                    else option.replace("--", "--no-", 1)}
            if not pair & set(argv):
                argv.append(option)
        elif option == "--history":
            argv.append("--history")
            if not json_mode:
                if suspect != "--history":
                    argv.append("--json")
                else:
                    refused = option
        elif option == "--foptd":
            texts = [data.draw(GAIN.valid), data.draw(TIME.valid), data.draw(TIME.valid)]
            if option == suspect:
                k = data.draw(st.integers(0, 2))
                texts[k], ok = data.draw((GAIN if k == 0 else TIME).anything)
                refused = None if ok else option
            argv += ["--foptd", *texts]
        elif option == "--out":
            if suspect == "--out=blocked":
                out, write_fails = "blocked", True
            elif option == suspect:
                out, ok, write_fails = data.draw(ANY_OUT)
                refused = None if ok else option
            else:
                out = data.draw(GOOD_OUT)
            argv += ["--out", "" if out == "" else str(Path("target") / out)]
        elif option == "--params":
            path, ok = data.draw(ANY_PARAMS) if option == suspect else (data.draw(GOOD_PARAMS),
                                                                         True)
            refused = refused if ok else option
            argv += ["--params", path]
        elif option == "--export-jsbsim":
            path, ok = data.draw(ANY_EXPORT) if option == suspect else (data.draw(GOOD_EXPORT),
                                                                         True)
            refused = refused if ok else option
            argv += ["--export-jsbsim", path]
        elif option == "--aircraft":  # its verdict comes later, in the example's folder
            text = (data.draw(AIRCRAFT.anything, label=option)[0] if option == suspect
                    else data.draw(AIRCRAFT.valid, label=option))
            argv += ["--aircraft", text]
        else:
            text, verdict = draw_value(data, OPTIONS[command][option], option, suspect)
            refused = verdict or refused
            argv += [option, text]
    # --aircraft is for --engine jsbsim, --name for --export-jsbsim: mostly given with them
    for needs, partner, value in (("--aircraft", "--engine", "jsbsim"),
                                  ("--name", "--export-jsbsim", "jsb")):
        if needs in argv and suspect != partner and data.draw(
                st.sampled_from([True, True, True, False]), label=f"{partner} for {needs}"):
            if partner in argv:
                argv[argv.index(partner) + 1] = value
            else:
                argv += [partner, value]
    if refused is None and "--name" in argv and "--export-jsbsim" not in argv:
        refused = "--name"
    return argv, refused, out, write_fails


def draw_value(data, rule: Rule, option: str, suspect: str):
    """(text, the option if it is the suspect and its value is refused, else None)."""
    if option != suspect:
        return data.draw(rule.valid, label=option), None
    text, ok = data.draw(rule.anything, label=option)
    return text, None if ok else option


SHIPPED_PARAMS = (Path(aimc.__file__).parent / "data" / "uav200.toml").read_text(encoding="utf-8")


def _prepare_example(root: Path) -> Path:
    """The example's folder: files for --params (good.toml a copy of the shipped aircraft's),
    JSBSim aircraft folders for --aircraft ("export" with one aircraft, "two" with two), and
    the output folder with a user's file and a folder ``blocked`` in which every figure's name
    is taken by a directory."""
    (root / "good.toml").write_text(SHIPPED_PARAMS, encoding="utf-8")
    for folder, names in (("export", ["uav200"]), ("two", ["a", "b"])):
        for name in names:
            (root / folder / "aircraft" / name).mkdir(parents=True)
            (root / folder / "aircraft" / name / f"{name}.xml").write_text("<fdm_config/>")
    (root / "bad.toml").write_text("[mass\n")
    (root / "binary.toml").write_bytes(b"\xff\xfe\x00")
    folder = root / "target"
    folder.mkdir()
    (folder / "sentinel.bin").write_bytes(SENTINEL)
    for name in set(FIGURE.values()) | {"landing_imc.png", "landing_pid.png"}:
        (folder / "blocked" / name).mkdir(parents=True)
    return folder


def check_command_line(command: str, suspect: str, data) -> None:
    argv, refused, out, write_fails = draw_command_line(data, command, suspect)
    with tempfile.TemporaryDirectory() as tmp, pytest.MonkeyPatch.context() as mp:
        root = Path(tmp)
        mp.chdir(root)
        folder = _prepare_example(root)
        stand = StandIns(mp, real_landing_figure=False)
        before = tree(root)

        if command == "landing" and refused is None:
            refused = _landing_verdict(argv)
        export = _value(argv, "--export-jsbsim") if refused is None else None

        code, stdout, err = run(argv)

        assert "Traceback" not in stdout + err
        assert (folder / "sentinel.bin").read_bytes() == SENTINEL
        if refused:
            assert code == 2, (argv, code, err)
            one_error_line(err, refused)
            assert not stand.ran and tree(root) == before  # refused before any work
        elif write_fails:
            assert code == 1, (argv, code, err)
            one_error_line(err, "--out")
            assert stand.ran and stdout
        else:
            assert (code, err) == (0, ""), (argv, code, err)
            assert stand.ran
            if command == "landing":
                engine = (_value(argv, "--engine") or "aimc").strip()
                assert stand.calls[-1][1][4:] == (engine, _value(argv, "--aircraft"))
            if export is not None:
                name = _value(argv, "--name") or "uav200"
                xml = Path(export) / "aircraft" / name / f"{name}.xml"
                assert (root / xml).is_file()
                if "--json" in argv:
                    assert json.loads(stdout)["jsbsim_xml"] == str(xml)
                else:
                    assert stdout.endswith(f"wrote the JSBSim aircraft {xml}\n")
            elif "--json" in argv:
                json.loads(stdout)
                if out is None:
                    assert tree(root) == before  # --json without --out writes nothing


@pytest.mark.parametrize(("command", "suspect"), [
    (command, suspect) for command, options in OPTIONS.items()
    for suspect in ["", *options, *(["--out=blocked"] if "--out" in options else [])]])
@FUZZ
@given(data=st.data())
def test_fuzz_every_option_of_every_command(command, suspect, data):
    check_command_line(command, suspect, data)


ALL_TOKENS = sorted({*OPTIONS, "--json", "-h", "--help", "--", "--out=", "--wind=-1,2,3",
                     *(o for opts in OPTIONS.values() for o in opts)})


@settings(max_examples=200, deadline=None, database=None)
@given(argv=st.lists(st.one_of(st.sampled_from(ALL_TOKENS), JUNK), max_size=8))
def test_fuzz_the_parser_with_any_tokens(argv):
    """Any command line: parsed, or refused with exit 2 and one line; never another exception.
    Only the parser runs (a path in argv could be anywhere)."""
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryDirectory() as tmp, pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                build_parser().parse_args(aimc.cli._protect_negative_numbers(argv))
                code = 0
            except SystemExit as exc:
                code = exc.code
    if code == 0:
        assert err.getvalue() == ""
    else:
        assert code == 2
        one_error_line(err.getvalue(), "argument", "unrecognized", "ambiguous", "aimc")


# -- aimc campaign run / report ---------------------------------------------------------------
# A stand-in campaign records its arguments; the oracle for --scheduler reads the address with
# urllib: a scheme, a host without white space, at most a port, no path.

def _scheduler_ok(text: str) -> bool:
    from urllib.parse import urlsplit

    t = text.strip()
    try:
        parts = urlsplit(t)
        port = parts.port
    except ValueError:
        return False
    scheme = t.split("://", 1)[0]
    return (bool(re.fullmatch(r"[a-z][a-z0-9+.-]*", scheme)) and "://" in t
            and bool(parts.hostname) and not re.search(r"\s", parts.netloc)
            and parts.path in ("", "/") and not parts.query and not parts.fragment
            and not re.search(r"[@\[\]?#]", t) and parts.netloc.count(":") <= 1
            and (port is not None and 1 <= port) == (":" in parts.netloc))


SCHEDULER = Rule(
    st.builds(lambda p, h, n: f"{p}://{h}:{n}", st.sampled_from(["tcp", "tls", "ucx"]),
              st.sampled_from(["localhost", "10.0.0.1", "node-1.cluster"]),
              st.integers(1, 65535)),
    ["host:8786", "tcp://", "tcp:/host", "tcp://host:123456", "tcp://ho st:1", "",
     "http://h/x/y", "TCP://h:1", "tcp://h:1/", "tcp://h", "tcp://h:1?x=2", "tcp://a@h:1",
     "tcp://h:0", "tcp://h:65535", "tcp://h:65536", "tcp://h:", "tcp://[::1]:8786",
     "tcp://h#1"],
    st.text(max_size=20), _scheduler_ok)
CAMPAIGN_RUN = {"--chunk": integer(1, 2047), "--workers": integer(1, 1024),
                "--scheduler": SCHEDULER}


@pytest.mark.parametrize("suspect", ["", *CAMPAIGN_RUN])
@FUZZ
@given(data=st.data())
def test_fuzz_campaign_run_options(suspect, data):
    import aimc.campaigns

    argv, refused, given_values = ["campaign", "run", "spec.toml", "--out", "camp"], None, {}
    for option in data.draw(st.permutations(list(CAMPAIGN_RUN)), label="order"):
        if option != suspect and not data.draw(st.booleans(), label=f"{option}?"):
            continue
        text, verdict = draw_value(data, CAMPAIGN_RUN[option], option, suspect)
        refused = verdict or refused
        argv += [option, text]
        given_values[option] = text
    if data.draw(st.booleans(), label="--quiet"):
        argv.append("--quiet")
    calls = []
    with tempfile.TemporaryDirectory() as tmp, pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp)
        Path(tmp, "spec.toml").write_text('[campaign]\nname = "f"\nlandings = 1\n[grid]\n')
        mp.setattr(aimc.campaigns, "run_campaign", lambda spec, out, **kw: calls.append(kw) or
                   aimc.campaigns.RunSummary(wanted=1, already=1))
        code, _, err = run(argv)
    both = "--workers" in given_values and "--scheduler" in given_values
    if refused:
        assert code == 2, (argv, code, err)
        one_error_line(err, refused)
        assert not calls
    elif both:
        assert code == 2 and "--workers: only for the local cluster" in err
        assert not calls
    else:
        assert (code, err) == (0, ""), (argv, code, err)
        kw, = calls
        assert kw["chunk"] == int(given_values.get("--chunk", 500))
        assert kw["workers"] == (int(given_values["--workers"]) if "--workers" in given_values
                                 else None)
        assert kw["scheduler"] == (given_values["--scheduler"].strip()
                                   if "--scheduler" in given_values else None)
        assert kw["quiet"] == ("--quiet" in argv)


@FUZZ
@given(name=st.one_of(st.sampled_from(["camp", "", "missing", "file.txt", "a\x00b", "x" * 300]),
                      ODD_NAME))
def test_fuzz_campaign_report_directory(name):
    import aimc.campaigns

    calls = []
    with tempfile.TemporaryDirectory() as tmp, pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp)
        Path(tmp, "camp").mkdir()
        Path(tmp, "camp", "campaign.json").write_text("{}")
        Path(tmp, "file.txt").write_text("x")
        mp.setattr(aimc.campaigns, "write_report", lambda d: calls.append(d) or {
            "cells": [], "paths": {}})
        code, _, err = run(["campaign", "report", name, "--json"])
    if name == "camp":
        assert code == 0 and calls == [Path("camp")]
    else:
        assert code == 2 and not calls
        one_error_line(err, "DIR", "directory")
