"""ARX models against hand recursion and python-control."""

import control
import numpy as np
import pytest

from aimc import ARX, SimulationError

PAPER = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)


def hand_recursion(u):
    y = np.zeros(u.size)
    for k in range(u.size):
        y1 = y[k - 1] if k >= 1 else 0.0
        y2 = y[k - 2] if k >= 2 else 0.0
        u1 = u[k - 1] if k >= 1 else 0.0
        u2 = u[k - 2] if k >= 2 else 0.0
        y[k] = -1.5 * y1 - 0.6 * y2 + 2 * u1 - 1.4 * u2
    return y


def test_paper_model_simulates_like_its_difference_equation():
    u = np.random.default_rng(0).normal(size=60)
    np.testing.assert_allclose(PAPER.simulate(u), hand_recursion(u), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(PAPER.theta, [1.5, 0.6, 2.0, -1.4])


def test_to_tf_forced_response_equals_simulate():
    u = np.random.default_rng(1).normal(size=50)
    G = PAPER.to_tf()
    resp = control.forced_response(G, T=np.arange(50), U=u)
    np.testing.assert_allclose(resp.outputs, PAPER.simulate(u), atol=1e-10)


@pytest.mark.parametrize("nk", [0, 1, 3])
def test_tf_round_trip(nk):
    m = ARX(a=[-0.9, 0.2], b=[0.5, 0.25, -0.1], nk=nk, dt=0.1)
    back = ARX.from_tf(m.to_tf())
    assert back.nk == nk and back.dt == 0.1
    np.testing.assert_allclose(back.a, m.a)
    np.testing.assert_allclose(back.b, m.b)


def test_frequency_response_and_dcgain_match_python_control():
    m = ARX(a=[-0.7], b=[0.3, 0.1], nk=2, dt=0.5)
    w = np.linspace(0.01, np.pi / 0.5, 30)
    G = m.to_tf()
    np.testing.assert_allclose(m.frequency_response(w), np.asarray(G(np.exp(1j * w * 0.5))).ravel())
    assert m.dcgain() == pytest.approx(float(np.real(G.dcgain())))


def test_batch_simulation_along_last_axis():
    u = np.random.default_rng(2).normal(size=(3, 40))
    y = PAPER.simulate(u)
    for i in range(3):
        np.testing.assert_allclose(y[i], hand_recursion(u[i]), atol=1e-12)


def test_equation_noise_enters_through_one_over_a():
    e = np.random.default_rng(3).normal(size=30)
    y = PAPER.simulate(np.zeros(30), e=e)
    # y(k) + 1.5 y(k-1) + 0.6 y(k-2) = e(k)
    resid = y.copy()
    resid[1:] += 1.5 * y[:-1]
    resid[2:] += 0.6 * y[:-2]
    np.testing.assert_allclose(resid, e, atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="b must"):
        ARX(a=[0.5], b=[])
    with pytest.raises(ValueError, match="nk must be"):
        ARX(a=[0.5], b=[1.0], nk=-1)
    with pytest.raises(ValueError, match="dt must be > 0"):
        ARX(a=[0.5], b=[1.0], dt=0.0)
    with pytest.raises(ValueError, match="finite"):
        ARX(a=[np.nan], b=[1.0])
    with pytest.raises(ValueError, match="theta must have"):
        ARX.from_theta([1.0, 2.0, 3.0], na=2, nb=2)
    with pytest.raises(ValueError, match="discrete"):
        ARX.from_tf(control.tf([1.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="causal"):
        ARX.from_tf(control.tf([1.0, 0.0, 0.0], [1.0, 0.5], 1.0))


def test_simulating_an_unstable_model_into_overflow_names_the_sample():
    m = ARX(a=[-2.0], b=[1.0], nk=1, dt=0.5)  # y(k) = 2 y(k−1) + u(k−1): pole at 2
    y = m.simulate(np.ones(100))  # growing, but finite: returned
    assert y[-1] == 2.0**99 - 1
    with pytest.raises(SimulationError, match=r"non-finite at sample (\d+) .*unstable") as info:
        m.simulate(np.ones(2000))
    # y(k) = 2^k − 1: y(1023) ≈ 2^1023 is the last finite double of this sequence
    assert info.value.step == 1024 and info.value.time == 512.0
    assert isinstance(info.value, ValueError)
    batch = np.ones((3, 2000))
    batch[1] = 0.0  # member 1 stays at rest
    with pytest.raises(SimulationError, match=r"batch members \[0, 2\]"):
        m.simulate(batch)


def test_inputs_beyond_the_float_range_are_refused_for_a_stable_model():
    with pytest.raises(SimulationError, match=r"sample 1 .*too large"):
        ARX(a=[0.5], b=[10.0]).simulate(np.full(5, 1e308))
