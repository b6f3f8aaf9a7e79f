"""The scripts in examples/ run as a user would run them."""

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(name, capsys, monkeypatch, *args):
    monkeypatch.setattr(sys, "argv", [name, *args])
    runpy.run_path(str(EXAMPLES / name), run_name="__main__")
    return capsys.readouterr().out


def test_design_your_plant(capsys, monkeypatch):
    out = run("design_your_plant.py", capsys, monkeypatch)
    # half rule by hand: T = 8 + 2/2 = 9 s, θ = 1.5 + 2/2 = 2.5 s
    assert "K = 2, T = 9 s, θ = 2.5 s" in out
    # eq. 16 by hand: kp = (2T + θ)/(K(2λ + θ)) = 20.5/15, ti = T + θ/2, td = Tθ/(2T + θ)
    assert f"kp = {20.5 / 15:.3g}, ti = {9 + 1.25:.3g} s, td = {9 * 2.5 / 20.5:.3g} s" in out
    assert out.count("step: IAE") == 2


def test_adapt_to_drift(capsys, monkeypatch):
    out = run("adapt_to_drift.py", capsys, monkeypatch)
    iae = {line.split()[0]: float(line.split()[-1]) for line in out.splitlines()
           if "IAE after the drift" in line}
    assert iae["AIMC"] < iae["IMC"]
    gain = float(out.split("model gain at the end: ")[1].split()[0])
    assert gain == pytest.approx(0.4, rel=0.05)  # the plant's gain after the drift


def test_fly_a_landing(capsys, monkeypatch, tmp_path):
    figure = tmp_path / "landing.png"
    out = run("fly_a_landing.py", capsys, monkeypatch, str(figure))
    assert "touchdown at x =" in out and f"wrote {figure}" in out
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
