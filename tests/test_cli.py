"""The command line: subcommands, JSON schema, errors."""

import functools
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import aimc
import aimc.autoland
from aimc import imc_pid
from aimc.cli import _print_json, main


def _refuse(token):
    raise ValueError(f"{token} is not standard JSON")


def strict_json(text: str):
    """``json.loads`` that fails on the NaN, Infinity and -Infinity tokens."""
    return json.loads(text, parse_constant=_refuse)


def test_help_lists_subcommands(capsys):
    assert main(["--help"]) == 0  # main returns the exit status; it does not raise SystemExit
    out = capsys.readouterr().out
    for sub in ("design", "reproduce"):
        assert sub in out


def test_design_json_for_a_user_process(capsys):
    assert main(["design", "--foptd", "2", "10", "1", "--json"]) == 0
    result = strict_json(capsys.readouterr().out)
    rows = {r["rule"]: r for r in result["rows"]}
    assert set(rows) >= {"imc (exact)", "imc-pid eq.16", "simc-pi", "amigo-pid", "zn-pid"}
    expected = imc_pid(2.0, 10.0, 1.0, 1.0)
    assert rows["imc-pid eq.16"]["kp"] == pytest.approx(expected.kp)
    assert all(r["Ms"] >= 1.0 for r in result["rows"])
    assert result["robust"][0]["robust_lambda"] > 0


def test_design_bad_process_is_an_error_not_a_traceback(capsys):
    assert main(["design", "--foptd", "1", "-5", "1"]) == 2
    assert capsys.readouterr().err == ("aimc design: error: argument --foptd: T must be a number "
                                       "with 1e-06 <= T <= 1e+06 s; got '-5'\n")


def test_design_negative_gain_in_exponent_form_is_a_value_not_an_option(capsys):
    # argparse takes "-1e3" for an option unless the CLI protects it
    assert main(["design", "--foptd", "-1e3", "10", "1", "--json"]) == 0
    rows = {r["rule"]: r for r in strict_json(capsys.readouterr().out)["rows"]}
    assert rows["imc-pid eq.16"]["kp"] == pytest.approx(imc_pid(-1e3, 10.0, 1.0, 1.0).kp)


def test_rls_demo_json_reproduces_figure_4(capsys, tmp_path):
    assert main(["rls-demo", "--json", "--out", str(tmp_path)]) == 0
    result = strict_json(capsys.readouterr().out)
    assert result["theta_true"] == [1.5, 0.6, 2.0, -1.4]
    assert result["converged_step"] is not None and result["converged_step"] <= 7  # paper: ~7
    for est, true in zip(result["theta_final"], result["theta_true"], strict=True):
        assert est == pytest.approx(true, rel=0.01)
    assert result["options"]["steps"] == 50 and result["options"]["seed"] == 0
    assert (tmp_path / "fig4_rls.png").stat().st_size > 10_000


def test_rls_demo_with_output_noise_shows_the_bias(capsys, tmp_path):
    args = ["rls-demo", "--json", "--output-noise-std", "0.5", "--steps", "2000",
            "--out", str(tmp_path)]
    assert main(args) == 0
    result = strict_json(capsys.readouterr().out)
    assert result["error_iv"] < 0.5 * result["error_rls"]
    assert (tmp_path / "rls_bias.png").exists()


def test_processes_json_rows(capsys, tmp_path):
    assert main(["processes", "--json", "--out", str(tmp_path)]) == 0
    rows = strict_json(capsys.readouterr().out)
    names = {"zn-pid", "simc-pi", "imc-pid", "imc", "aimc", "aimc-mrac"}
    scenarios = {r["scenario"] for r in rows}
    assert {"drift", "gain-drop", "gain-rise", "delay+30%", "delay-30%", "load+noise",
            "rhp-zero"} <= scenarios
    for sc in scenarios:
        assert {r["controller"] for r in rows if r["scenario"] == sc} == names
    for r in rows:
        assert {"iae", "overshoot", "settling_time", "stable", "model_following_iae"} <= set(r)
    by = {(r["scenario"], r["controller"]): r for r in rows}
    # the designed IMC response is restored by adaptation after the gain changes
    for sc in ("drift", "gain-drop", "gain-rise"):
        assert by[sc, "aimc"]["model_following_iae"] < 0.5 * by[sc, "imc"]["model_following_iae"]
    assert len(list(tmp_path.glob("process_*.png"))) == len(scenarios)


def test_aircraft_json_schema(capsys):
    assert main(["aircraft", "--json"]) == 0
    r = strict_json(capsys.readouterr().out)
    for name in ("landing", "cruise"):
        t = r["trim"][name]
        assert {"airspeed", "alpha_deg", "throttle", "elevator_deg", "gamma_deg"} <= set(t)
        assert 0.0 < t["throttle"] < 1.0
    for mode in ("short_period", "phugoid", "dutch_roll"):
        assert r["modes"][mode]["wn"] > 0 and "zeta" in r["modes"][mode]
    assert r["modes"]["roll"]["tau"] > 0 and "tau" in r["modes"]["spiral"]
    assert 20.0 < r["stall_speed"] < r["trim"]["landing"]["airspeed"]
    assert len(r["q_over_de"]["den"]) == 3 and r["q_over_de"]["dc_gain"] < 0


def test_aircraft_bad_params_file(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[mass]\nmass = -1\n")
    assert main(["aircraft", "--params", str(bad)]) == 2
    assert "error" in capsys.readouterr().err


LANDING_KEYS = {"x", "y", "sink_rate", "airspeed", "ground_speed", "pitch_deg", "bank_deg",
                "time", "bounced", "rollout_distance"}


def test_landing_json_schema(capsys, tmp_path):
    assert main(["landing", "--controller", "aimc", "--wind", "-6,-10,0", "--seed", "1",
                 "--json", "--out", str(tmp_path)]) == 0
    r = strict_json(capsys.readouterr().out)
    assert LANDING_KEYS <= set(r)
    assert r["controller"] == "aimc" and r["wind"] == [-6.0, -10.0, 0.0] and r["seed"] == 1
    for key in LANDING_KEYS - {"bounced"}:
        assert isinstance(r[key], float), key
    assert isinstance(r["bounced"], bool)
    assert abs(r["x"]) < 5.0 and r["airspeed"] == pytest.approx((51**2 + 10**2) ** 0.5, abs=1.0)
    assert (tmp_path / "landing_aimc.png").stat().st_size > 0


def test_landing_bad_wind_is_an_error_not_a_traceback(capsys):
    assert main(["landing", "--wind", "3,4"]) == 2
    assert "argument --wind: must be N,E,D" in capsys.readouterr().err
    assert main(["landing", "--turbulence", "gale"]) == 2
    assert "argument --turbulence: invalid choice" in capsys.readouterr().err


def test_strict_json_refuses_non_standard_tokens():
    for text in ("NaN", "[Infinity]", '{"a": -Infinity}'):
        with pytest.raises(ValueError, match="not standard JSON"):
            strict_json(text)


def test_json_non_finite_floats_and_numpy_values_print_as_null(capsys):
    _print_json({"nan": math.nan, "inf": math.inf, "minus_inf": -math.inf,
                 "array": np.array([1.0, np.nan, np.inf]), "scalar": np.float32("nan"),
                 "int": np.int64(3), "flag": np.bool_(True), "pair": (0.5, -np.inf)})
    assert strict_json(capsys.readouterr().out) == {
        "nan": None, "inf": None, "minus_inf": None, "array": [1.0, None, None],
        "scalar": None, "int": 3, "flag": True, "pair": [0.5, None]}


def test_design_json_has_null_for_the_exact_imc_gains(capsys):
    # the exact IMC controller is not a PID: its kp, ti and td are nan in design_demo.run
    assert main(["design", "--foptd", "1", "10", "1", "--json"]) == 0
    rows = {r["rule"]: r for r in strict_json(capsys.readouterr().out)["rows"]}
    assert rows["imc (exact)"]["kp"] is None
    assert rows["imc (exact)"]["ti"] is None and rows["imc (exact)"]["td"] is None
    assert rows["imc (exact)"]["Ms"] > 1.0


def test_landing_json_rollout_distance_is_null_when_the_run_ends_first(capsys, monkeypatch):
    # calm-air AIMC touches down at t ≈ 79 s and stops ≈ 335 m later; 85 s is too short to stop
    monkeypatch.setattr(aimc.autoland, "fly", functools.partial(aimc.autoland.fly, t_max=85.0))
    assert main(["landing", "--controller", "aimc", "--no-flare", "--json"]) == 0
    r = strict_json(capsys.readouterr().out)
    assert r["touched_down"] is True and r["stopped"] is False
    assert r["rollout_distance"] is None
    assert isinstance(r["x"], float) and abs(r["x"]) < 5.0


def test_figures_leave_the_matplotlib_backend_alone(capsys, tmp_path, monkeypatch):
    import matplotlib
    import matplotlib.pyplot as plt

    plt.close(plt.figure())  # let pyplot resolve the backend it was given
    before = matplotlib.get_backend()

    def refuse(*args, **kwargs):
        raise AssertionError(f"library code called matplotlib.use{args}")

    monkeypatch.setattr(matplotlib, "use", refuse)
    assert main(["design", "--foptd", "1", "10", "1", "--out", str(tmp_path)]) == 0
    assert main(["rls-demo", "--out", str(tmp_path)]) == 0
    assert matplotlib.get_backend() == before
    assert (tmp_path / "design_sensitivity.png").exists() and (tmp_path / "fig4_rls.png").exists()


def test_a_user_backend_survives_importing_aimc_and_drawing(tmp_path):
    # a fresh interpreter with the headless svg backend chosen by the user, not Agg
    code = ("import matplotlib, aimc; from aimc.cli import main; "
            f"main(['design', '--foptd', '1', '10', '1', '--out', {str(tmp_path)!r}]); "
            "print('backend:', matplotlib.get_backend())")
    env = {**os.environ, "MPLBACKEND": "svg",
           "PYTHONPATH": os.pathsep.join([str(Path(aimc.__file__).parents[1]),
                                          os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True)
    assert done.stdout.splitlines()[-1] == "backend: svg"
    assert (tmp_path / "design_sensitivity.png").stat().st_size > 10_000


def test_reproduce_runs_its_table_of_studies(capsys, tmp_path, monkeypatch):
    import aimc.cli

    def write_a(out):
        (out / "a.png").write_bytes(b"png")
        return [out / "a.png"]

    def first(args):
        return aimc.cli._Section("## First\n\nbody", write_a)

    def second(args):
        return aimc.cli._Section(f"## Second, {args.landings} landings",
                                 lambda out: ["3 figures in somewhere"],
                                 csv_rows=[{"k": 1, "v": 0.5}, {"k": 2, "v": 1.5}])

    monkeypatch.setattr(aimc.cli, "STUDIES", (("one", first), ("two", second)))
    assert main(["reproduce", "--out", str(tmp_path), "--landings", "7"]) == 0
    assert (tmp_path / "one.md").read_text() == "## First\n\nbody\n"
    assert (tmp_path / "two.md").read_text() == "## Second, 7 landings\n"
    assert (tmp_path / "two.csv").read_text().splitlines() == ["k,v", "1,0.5", "2,1.5"]
    assert not (tmp_path / "one.csv").exists()
    assert capsys.readouterr().out == (
        f"## First\n\nbody\n\nwrote {tmp_path / 'one.md'} and {tmp_path / 'a.png'}\n\n"
        f"## Second, 7 landings\n\nwrote {tmp_path / 'two.csv'}, {tmp_path / 'two.md'} and "
        "3 figures in somewhere\n")


def test_rls_demo_square_wave_keeps_an_odd_period():
    from aimc.experiments.rls_demo import square_wave

    assert square_wave(10, 3).tolist() == [1, 1, -1, 1, 1, -1, 1, 1, -1, 1]
    assert square_wave(8, 4).tolist() == [1, 1, -1, -1, 1, 1, -1, -1]
    assert square_wave(4, 2).tolist() == [1, -1, 1, -1]
    for bad in (0, 1, -2, 2.0):
        with pytest.raises(ValueError, match="period must be an integer >= 2"):
            square_wave(10, bad)


def test_rls_demo_json_reports_the_period_it_used(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["rls-demo", "--json", "--period", "3", "--history", "--steps", "12"]) == 0
    result = strict_json(capsys.readouterr().out)
    assert result["options"]["period"] == 3 and len(result["history"]) == 12
    assert list(tmp_path.iterdir()) == []  # --json without --out: no files


def test_rls_demo_text_mode_writes_its_figure_to_out_by_default(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["rls-demo"]) == 0
    assert f"figures: {Path('out') / 'fig4_rls.png'}" in capsys.readouterr().out
    assert (tmp_path / "out" / "fig4_rls.png").stat().st_size > 10_000


COMMANDS = ("design", "rls-demo", "processes", "aircraft", "landing", "faults", "reproduce")


def test_docs_cli_documents_every_option_of_every_command(capsys):
    text = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    for command in COMMANDS:
        assert main([command, "--help"]) == 0
        options = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", capsys.readouterr().out))
        options.discard("--help")
        section = text.split(f"## `aimc {command}`\n", 1)[1].split("\n## ", 1)[0]
        rows = {re.match(r"\| `(--[a-z0-9-]+)", line).group(1)
                for line in section.splitlines() if line.startswith("| `--")}
        assert rows == options, command


def test_the_fault_kinds_in_the_help_are_the_library_s():
    from aimc.cli import FAULT_KINDS
    from aimc.uav.faults import KINDS

    assert FAULT_KINDS == tuple(KINDS)


def _no_flying(monkeypatch):
    """``fly`` and the fault study replaced by recorders: the tests below are about what the
    command line refuses or passes on, before anything flies."""
    calls = []

    def refuse(*args, **kwargs):
        calls.append((args, kwargs))
        raise AssertionError("flew")

    monkeypatch.setattr(aimc.autoland, "fly", refuse)
    from aimc.experiments import fault_study

    monkeypatch.setattr(fault_study, "run", refuse)
    return calls


def test_faults_joined_by_plus_fly_together_in_one_landing(capsys):
    assert main(["landing", "--fault", "elevator=0.5@h=30+gyro-bias=0.01@t=40",
                 "--fault", "altimeter-bias=0.2@t=0", "--json"]) == 0
    out = strict_json(capsys.readouterr().out)
    assert [f["fault"] for f in out["faults"]] == ["elevator=0.5@h=30", "gyro-bias=0.01@t=40",
                                                  "altimeter-bias=0.2@t=0"]
    assert all(math.isfinite(f["time"]) for f in out["faults"])


@pytest.mark.parametrize(("argv", "message"), [
    (["landing", "--fault", "elevator=100@t=0", "--fault", "elevator=100@t=0"],
     "argument --fault: faults elevator=100@t=0 + elevator=100@t=0: together they can make "
     "elevator 10000"),
    (["landing", "--fault", "mass=-150@t=0+mass=-40@h=20"],
     "argument --fault: faults: the mass changes leave 10 kg of the 200 kg aircraft"),
    (["landing", "--fault", "mass=1e6@t=0"], "argument --fault: faults: the mass changes make"),
    (["landing", "--fault", "none"], "argument --fault: expected a fault"),
    (["faults", "--fault", "gyro-bias=0@t=0", "--fault", "gyro-bias=0@t=0"],
     "argument --fault: gyro-bias=0@t=0 given twice"),
    (["faults", "--fault", "gyro-bias=0@t=0+cg=0.1@t=5", "--fault", "cg=0.1@t=5+gyro-bias=0@t=0"],
     "argument --fault: cg=0.1@t=5+gyro-bias=0@t=0, gyro-bias=0@t=0+cg=0.1@t=5 given twice"),
    (["landing", "--seed", "9" * 5000], "argument --seed: must be an integer with 0 <= seed"),
    (["faults", "--fault", "gyro-bias=0@t=0", "--fault", "mass=-200@h=30"],
     "argument --fault: faults: the mass changes leave 0 kg"),
    (["landing", "--wind", "-25,0,0"],
     "argument --wind: the aircraft cannot start the approach trimmed in -25,0,0: no trim"),
    (["landing", "--seed", "\uff13"], "argument --seed: must be an integer"),
    (["landing", "--seed", "1_000"], "argument --seed: must be an integer"),
    (["landing", "--wind", "1_0,0,0"], "argument --wind: must be N,E,D"),
    (["aircraft", "--export-jsbsim", "x", "--name", "a" * 65],
     "argument --name: must be a simple identifier (ASCII letters, digits and underscores, "
     "not starting with a digit) of at most 64 characters"),
])
def test_what_cannot_fly_is_refused_naming_the_option_before_any_work(
        argv, message, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    calls = _no_flying(monkeypatch)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert calls == [] and list(tmp_path.iterdir()) == []


def test_params_that_load_badly_or_do_not_trim_name_params(capsys, tmp_path):
    from importlib import resources

    empty = tmp_path / "empty.toml"
    empty.write_text("[mass]\n")
    assert main(["aircraft", "--params", str(empty)]) == 2
    assert "aimc aircraft: error: argument --params: missing key [mass] mass" in \
        capsys.readouterr().err
    # inside the loader's ranges, but a milligram aircraft has no oscillatory short period
    light = tmp_path / "light.toml"
    shipped = resources.files("aimc.data").joinpath("uav200.toml").read_text()
    assert "mass = 200.0 " in shipped
    light.write_text(shipped.replace("mass = 200.0 ", "mass = 0.001 ", 1))
    assert main(["aircraft", "--params", str(light)]) == 2
    assert ("argument --params: the aircraft loads but its trim or linear model fails"
            in capsys.readouterr().err)


def test_rls_demo_says_when_it_did_not_converge(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["rls-demo", "--steps", "1"]) == 0
    out = capsys.readouterr().out
    assert "not converged within the steps run" in out and "step None" not in out
