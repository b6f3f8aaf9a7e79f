"""Skogestad's half rule, checked against his worked numbers."""

import control
import pytest

from aimc import SOPTD, DelayedTF
from aimc.models.reduction import half_rule


def test_half_rule_soptd():
    fo = half_rule(SOPTD(2.0, 10.0, 3.0, 1.0))
    assert (fo.K, fo.T, fo.theta) == (2.0, pytest.approx(11.5), pytest.approx(2.5))


def test_half_rule_skogestad_example_e1():
    # Skogestad (2003) Example E1: (−0.3s+1)(0.08s+1)... here without the LHP zero:
    # 1/((2s+1)(s+1)(0.4s+1)(0.2s+1)) e^{-0.1s}: T = 2 + 0.5, θ = 0.1 + 0.5 + 0.4 + 0.2.
    den = [2.0, 1.0]
    for t in (1.0, 0.4, 0.2):
        den = list(__import__("numpy").polymul(den, [t, 1.0]))
    fo = half_rule(DelayedTF(control.tf([1.0], den), 0.1))
    assert fo.T == pytest.approx(2.5) and fo.theta == pytest.approx(1.2)


def test_half_rule_rhp_zero_goes_to_delay():
    fo = half_rule(DelayedTF(control.tf([-2.0, 1.0], [20.0, 12.0, 1.0]), 1.0))
    assert fo.T == pytest.approx(11.0) and fo.theta == pytest.approx(1.0 + 1.0 + 2.0)


def test_half_rule_refuses_what_it_does_not_cover():
    with pytest.raises(ValueError, match="real pole"):
        half_rule(DelayedTF(control.tf([1.0], [1.0, 0.2, 1.0])))
    with pytest.raises(ValueError, match="left-half-plane zeros"):
        half_rule(DelayedTF(control.tf([1.0, 1.0], [1.0, 3.0, 2.0])))
