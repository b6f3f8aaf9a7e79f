"""The command line's JSBSim engine: ``aimc landing --engine jsbsim [--aircraft NAME|DIR]`` and
``aimc aircraft --export-jsbsim DIR [--name NAME]``.

Three real landings, each flown once per module: our engine's, and JSBSim's c172x and the
exported UAV flown as a directory, these two by ``python -m aimc.cli`` in a process of their own
(so that standard output is the process's: JSBSim's messages must not reach it). The refusals
use a stand-in for ``fly`` that fails the test if called: they come before any flying.
"""

import contextlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import aimc
import aimc.autoland
import aimc.cli
from aimc.cli import main

jsbsim = pytest.importorskip("jsbsim")

KG_PER_LB = 0.45359237  # exact, the international pound
SHIPPED_UAV_MASS = 200.0  # kg, docs/uav.md


def run(argv) -> tuple[int, str, str]:
    """``main(argv)``: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def run_process(argv) -> tuple[int, str, str]:
    """``python -m aimc.cli ARGV`` in a new process: (exit status, stdout, stderr)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(aimc.__file__).parents[1]), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "aimc.cli", *argv], capture_output=True,
                          text=True, env=env, timeout=600)
    return proc.returncode, proc.stdout, proc.stderr


def strict_json(text: str):
    """``json.loads`` that refuses NaN, Infinity and -Infinity."""
    def refuse(token):
        raise ValueError(f"{token} is not standard JSON")

    return json.loads(text, parse_constant=refuse)


def error_line(err: str, *names: str) -> str:
    """The one line on stderr of a refusal, naming each of ``names``."""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("aimc "), lines[0]
    for name in names:
        assert name in lines[0], (name, lines[0])
    return lines[0]


@pytest.fixture
def no_flying(monkeypatch):
    """``fly`` replaced by a stand-in that fails the test if the command gets that far."""
    def fly(*args, **kwargs):
        raise AssertionError(f"flew with {kwargs}")

    monkeypatch.setattr(aimc.autoland, "fly", fly)


@pytest.fixture(scope="module")
def our_landing():
    code, stdout, err = run(["landing", "--json"])
    assert (code, err) == (0, "")
    return strict_json(stdout)


@pytest.fixture(scope="module")
def c172x_landing():
    code, stdout, err = run_process(["landing", "--engine", "jsbsim", "--aircraft", "c172x",
                                     "--json"])
    assert (code, err) == (0, "")
    return strict_json(stdout)


@pytest.fixture(scope="module")
def export_dir(tmp_path_factory):
    """``aimc aircraft --export-jsbsim DIR --json``: (DIR, the JSON object)."""
    root = tmp_path_factory.mktemp("export") / "new" / "jsbsim"
    code, stdout, err = run(["aircraft", "--export-jsbsim", str(root), "--json"])
    assert (code, err) == (0, "")
    return root, strict_json(stdout)


# -- real landings ------------------------------------------------------------------------------


def test_the_c172x_lands_calm_within_the_targets_with_our_engine_s_keys(c172x_landing,
                                                                        our_landing):
    r = c172x_landing
    assert set(r) == set(our_landing)
    assert r["engine"] == "jsbsim" and r["aircraft"] == "c172x"
    assert our_landing["engine"] == "aimc" and our_landing["aircraft"] is None
    assert r["touched_down"] is True and r["on_runway"] is True
    assert abs(r["y"]) <= 2.0  # the project's targets for a calm landing
    assert r["sink_rate"] <= 1.0
    assert r["bounced"] is False
    # the nose wheel steers the roll-out (measured 1.7 m: the main wheels sit 1.28 m either
    # side of the aircraft, held within 0.5 m of the centreline); steered by the rudder
    # alone, with JSBSim's autopilot writing the wheel's command, the farthest ended 8.8 m out
    assert r["stopped_on_runway"] is True and r["max_wheel_offset"] <= 2.5
    assert r["true_gain"] is None  # no parameter file behind JSBSim's c172x: nan, printed null
    assert r["model_gain"] > 0


def test_export_writes_a_jsbsim_aircraft_jsbsim_loads(export_dir):
    root, r = export_dir
    xml = root / "aircraft" / "uav200" / "uav200.xml"
    assert r["jsbsim_xml"] == str(xml) and xml.is_file()
    assert r["mass"] == SHIPPED_UAV_MASS  # the report is still all there
    assert {"trim", "modes", "stall_speed", "q_over_de"} <= set(r)
    fdm = jsbsim.FGFDMExec(str(root))
    fdm.set_debug_level(0)
    assert fdm.load_model("uav200")
    assert fdm["inertia/weight-lbs"] * KG_PER_LB == pytest.approx(SHIPPED_UAV_MASS, rel=1e-9)


def test_the_exported_directory_flies_with_our_engine_s_keys(export_dir, our_landing):
    root, _ = export_dir
    code, stdout, err = run_process(["landing", "--engine", "jsbsim", "--aircraft", str(root),
                                     "--json", "--no-flare"])
    assert (code, err) == (0, "")
    r = strict_json(stdout)
    assert set(r) == set(our_landing)
    assert r["engine"] == "jsbsim" and r["aircraft"] == str(root) and r["flare"] is False
    assert r["touched_down"] is True and r["on_runway"] is True


def test_the_fleet_s_own_refusal_of_an_airframe_fault_is_exit_2(monkeypatch):
    """Past the command line's check, JSBSimFleet refuses an airframe fault itself (a
    ValueError, raised before it reads its model): one line and exit 2, no traceback."""
    from aimc.jsbsim.fleet import JSBSimFleet

    def fly(*args, faults=None, **kwargs):
        JSBSimFleet(object(), faults=faults)  # what fly does once the aircraft is loaded
        raise AssertionError("the fleet took an airframe fault")

    monkeypatch.setattr(aimc.cli, "_check_jsbsim_faults", lambda faults: None)
    monkeypatch.setattr(aimc.autoland, "fly", fly)
    code, stdout, err = run(["landing", "--engine", "jsbsim", "--aircraft", "c172x",
                             "--fault", "mass=20@t=1", "--json"])
    assert code == 2 and stdout == ""
    error_line(err, "faults: the jsbsim engine flies sensor faults only", "mass=20@t=1")


# -- the export's options ----------------------------------------------------------------------


def test_export_text_names_the_xml_and_takes_a_name(tmp_path):
    code, stdout, err = run(["aircraft", "--export-jsbsim", str(tmp_path), "--name", "plane_2"])
    xml = tmp_path / "aircraft" / "plane_2" / "plane_2.xml"
    assert (code, err) == (0, "") and xml.is_file()
    assert stdout.startswith("Aircraft: ")  # the report as before
    assert stdout.endswith(f"wrote the JSBSim aircraft {xml}\n")
    fdm = jsbsim.FGFDMExec(str(tmp_path))
    fdm.set_debug_level(0)
    assert fdm.load_model("plane_2")


def test_export_of_a_params_file(tmp_path):
    shipped = Path(aimc.__file__).parent / "data" / "uav200.toml"
    text = shipped.read_text(encoding="utf-8")
    assert text.count("\nmass = 200.0 ") == 1
    params = tmp_path / "heavy.toml"
    params.write_text(text.replace("\nmass = 200.0 ", "\nmass = 250.0 "), encoding="utf-8")
    code, stdout, err = run(["aircraft", "--params", str(params), "--export-jsbsim",
                             str(tmp_path / "j"), "--json"])
    assert (code, err) == (0, "")
    assert strict_json(stdout)["mass"] == 250.0
    fdm = jsbsim.FGFDMExec(str(tmp_path / "j"))
    fdm.set_debug_level(0)
    assert fdm.load_model("uav200")
    assert fdm["inertia/weight-lbs"] * KG_PER_LB == pytest.approx(250.0, rel=1e-9)


@pytest.mark.parametrize(("where", "message"), [
    ("a_file", "exists and is not a directory"),
    ("a_file/sub", "cannot be created"),
])
def test_an_unwritable_export_directory_is_exit_2_with_the_export_s_message(tmp_path, where,
                                                                           message):
    (tmp_path / "a_file").write_text("user data")
    code, stdout, err = run(["aircraft", "--export-jsbsim", str(tmp_path / where), "--json"])
    assert code == 2 and stdout == ""
    error_line(err, "argument --export-jsbsim", message)
    assert (tmp_path / "a_file").read_text() == "user data"


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes in a read-only directory")
def test_a_read_only_export_directory_is_exit_2(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        code, _, err = run(["aircraft", "--export-jsbsim", str(locked)])
    finally:
        locked.chmod(0o700)
    assert code == 2
    error_line(err, "argument --export-jsbsim", "is not writable")


def test_export_options_are_checked_when_read(tmp_path):
    for argv, names in [
        (["--export-jsbsim", ""], ["argument --export-jsbsim", "empty string"]),
        (["--export-jsbsim", "a\x00b"], ["argument --export-jsbsim", "NUL"]),
        (["--export-jsbsim", str(tmp_path / "x"), "--name", "1uav"], ["argument --name",
                                                                      "'1uav'"]),
        (["--export-jsbsim", str(tmp_path / "x"), "--name", "uav-1"], ["argument --name"]),
        (["--export-jsbsim", str(tmp_path / "x"), "--name", ""], ["argument --name"]),
        (["--name", "plane"], ["argument --name", "only with --export-jsbsim"]),
    ]:
        code, stdout, err = run(["aircraft", *argv])
        assert code == 2 and stdout == "", argv
        error_line(err, *names)
    assert not (tmp_path / "x").exists()


# -- landing's options, checked before any flying -----------------------------------------------


@pytest.mark.parametrize("engine", [[], ["--engine", "aimc"]], ids=["default", "aimc"])
def test_aircraft_needs_the_jsbsim_engine(engine, no_flying):
    code, _, err = run(["landing", *engine, "--aircraft", "c172x"])
    assert code == 2
    error_line(err, "argument --aircraft", "only with --engine jsbsim")


def test_a_bad_aircraft_name_is_exit_2_naming_the_argument(no_flying, tmp_path):
    code, _, err = run(["landing", "--engine", "jsbsim", "--aircraft", "c172y", "--out",
                        str(tmp_path / "new")])
    assert code == 2
    error_line(err, "argument --aircraft", "'c172y'", "shipped with JSBSim")
    assert not (tmp_path / "new").exists()  # refused before --out was made


@pytest.mark.parametrize("content", ["empty", "two aircraft", "a file"])
def test_a_bad_aircraft_directory_is_exit_2_naming_the_argument(content, no_flying, tmp_path):
    d = tmp_path / "dir"
    d.mkdir()
    if content == "two aircraft":
        for name in ("a", "b"):
            (d / "aircraft" / name).mkdir(parents=True)
            (d / "aircraft" / name / f"{name}.xml").write_text("<fdm_config/>")
    elif content == "a file":
        d = tmp_path / "file.xml"
        d.write_text("<fdm_config/>")
    code, _, err = run(["landing", "--engine", "jsbsim", "--aircraft", str(d)])
    assert code == 2
    line = error_line(err, "argument --aircraft", str(d))
    if content != "a file":
        assert "exactly one aircraft/NAME/NAME.xml" in line


def test_aircraft_strings_that_name_nothing_are_exit_2(no_flying):
    for text in ("", " c172x", "C172X", "c172x/", "aircraft/c172x", "x" * 300, "a\x00b"):
        code, _, err = run(["landing", "--engine", "jsbsim", "--aircraft", text])
        assert code == 2, text
        error_line(err, "argument --aircraft")


def test_an_airframe_fault_with_the_jsbsim_engine_is_exit_2(no_flying):
    code, _, err = run(["landing", "--engine", "jsbsim", "--fault", "gyro-bias=0.01@t=5",
                        "--fault", "elevator=0.5@h=30", "--json"])
    assert code == 2
    line = error_line(err, "argument --fault", "sensor faults only", "elevator=0.5@h=30")
    assert "gyro-bias=0.01@t=5" not in line  # the sensor fault is not the one refused


def test_the_engine_and_aircraft_reach_fly_and_the_text_names_them(monkeypatch):
    import numpy as np

    from aimc.autoland.landing import LandingResult

    calls = []

    def fly(controller="aimc", wind=(0.0, 0.0, 0.0), turbulence="none", seed=0, **kw):
        calls.append(kw)
        m = {"touched_down": True, "x": -1.5, "y": 0.02, "sink_rate": 0.46, "airspeed": 44.9,
             "ground_speed": 44.9, "pitch_deg": 2.4, "bank_deg": 0.1, "time": 79.0,
             "heading_deg": 0.0, "drift_velocity": 0.0, "crab_deg": 0.0, "on_runway": True,
             "flare_height": 1.0, "bounced": False, "stopped": True, "rollout_distance": 335.0,
             "stopped_on_runway": True, "max_wheel_offset": 0.9, "wing_strike": False,
             "tipped_over": False, "q_rms_error": 0.01, "model_gain": 2.6,
             "true_gain": float("nan"), "lambda": 0.5}
        return LandingResult(metrics=[m], t=np.arange(1, 11) * 0.02, controller=controller,
                             wind=tuple(wind), faults=(), fault_times=np.zeros((0, 1)))

    monkeypatch.setattr(aimc.autoland, "fly", fly)
    root = Path(jsbsim.get_default_root_dir())
    for argv, engine, aircraft, line in [
        ([], "aimc", None, "engine aimc: our 6-DOF model of the paper's UAV"),
        (["--engine", " jsbsim "], "jsbsim", None,
         "engine jsbsim: the paper's UAV exported to JSBSim"),
        (["--engine", "jsbsim", "--aircraft", "c172x"], "jsbsim", "c172x",
         f"engine jsbsim: c172x ({root / 'aircraft' / 'c172x' / 'c172x.xml'})"),
        (["--engine", "jsbsim", "--fault", "altimeter-dropout=2@h=20"], "jsbsim", None,
         "engine jsbsim: the paper's UAV exported to JSBSim"),
    ]:
        code, stdout, err = run(["landing", *argv])
        assert (code, err) == (0, ""), argv
        assert (calls[-1]["engine"], calls[-1]["aircraft"]) == (engine, aircraft)
        lines = stdout.splitlines()
        assert lines[0] == line
        assert lines[-1] == ("internal model's gain at 1/λ0 at touchdown 2.600, the aircraft's "
                             "unknown (a JSBSim model without its parameter file)")


def test_the_engines_are_the_library_s():
    from aimc.autoland.landing import ENGINES

    assert aimc.cli.ENGINES == ENGINES


def test_an_aircraft_file_jsbsim_cannot_parse_is_exit_2_naming_it(tmp_path):
    # not a stand-in: JSBSim itself reads the file and refuses it
    (tmp_path / "aircraft" / "foo").mkdir(parents=True)
    (tmp_path / "aircraft" / "foo" / "foo.xml").write_text("garbage")
    code, _, err = run(["landing", "--engine", "jsbsim", "--aircraft", str(tmp_path)])
    assert code == 2
    line = error_line(err, "JSBSim could not load 'foo'", str(tmp_path), "XML parse error")
    assert "internal error" not in line


def test_fly_names_an_aircraft_that_is_not_a_name_or_a_directory():
    with pytest.raises(TypeError, match="aircraft must be a JSBSim model's name, a directory"):
        aimc.autoland.fly(engine="jsbsim", aircraft=123)
