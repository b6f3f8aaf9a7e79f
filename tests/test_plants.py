"""Simulated plants against analytic responses and the ARX/discretisation they must match."""

import control
import numpy as np
import pytest

from aimc import ARX, FOPTD, SOPTD, DelayedTF
from aimc.sim.plants import ARXPlant, NonlinearPlant, StateSpacePlant, as_plant


def run(plant, u):
    """Outputs (n,) of a single plant, or (n, N) of a batch, driven by u (n,) or (n, N)."""
    plant.reset()
    y = []
    for uk in u:
        y.append(plant.output())
        plant.step(uk, 0.0)
    return np.array(y)


@pytest.mark.parametrize("theta", [0.0, 0.3, 1.0, 1.37])
def test_foptd_plant_step_equals_the_analytic_response(theta):
    K, T, dt = 2.0, 3.0, 0.25
    y = run(as_plant(FOPTD(K, T, theta), dt), np.ones(60))
    t = np.arange(60) * dt
    np.testing.assert_allclose(y, np.where(t > theta, K * (1 - np.exp(-np.clip(t - theta, 0, None)
                                                                    / T)), 0.0), atol=1e-12)


def test_soptd_and_general_tf_plants_match_their_discretisation():
    u = np.random.default_rng(0).standard_normal(80)
    for model in (SOPTD(1.5, 4.0, 1.0, 0.7),
                  DelayedTF(control.tf([-1.0, 1.0], [2.0, 3.0, 1.0]), 0.45)):
        y = run(as_plant(model, 0.2), u)
        np.testing.assert_allclose(y, model.discretize(0.2).simulate(u), atol=1e-10)


def test_arx_and_state_space_plants():
    m = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)
    u = np.random.default_rng(1).standard_normal(50)
    np.testing.assert_allclose(run(ARXPlant(m, 1.0), u), m.simulate(u), atol=1e-12)
    np.testing.assert_allclose(run(StateSpacePlant(m.to_tf(), 1.0), u), m.simulate(u),
                               atol=1e-10)


def test_time_varying_gain_acts_on_the_physical_state():
    # K jumps from 1 to 3 at t = 5 with the state at its steady value 1: y then rises to 3.
    dt = 0.1
    plant = as_plant(FOPTD(K=lambda t: 1.0 if t < 5.0 else 3.0, T=1.0), dt)
    plant.reset()
    ys = []
    for k in range(200):
        ys.append(plant.output())
        plant.step(1.0, k * dt)
    ys = np.array(ys)
    t = np.arange(200) * dt
    before = t[(t > 4.5) & (t <= 5.0)]
    assert np.allclose(ys[(t > 4.5) & (t <= 5.0)], 1 - np.exp(-before), atol=1e-12)
    assert ys[-1] == pytest.approx(3.0, rel=1e-3)


def test_nonlinear_rk4_plant_matches_the_linear_solution():
    # dx/dt = -x + u: with u = 1, x(t) = 1 - e^{-t}; RK4 error O(dt^4).
    plant = NonlinearPlant(lambda x, u, t: -x + u[:, None], x0=[0.0], dt=0.1)
    y = run(plant, np.ones(50))
    np.testing.assert_allclose(y, 1 - np.exp(-np.arange(50) * 0.1), atol=1e-6)


def test_batch_plant_equals_single_ones():
    u = np.random.default_rng(2).standard_normal((40, 3))
    Y = run(as_plant(FOPTD(1.0, 2.0, 0.55), 0.2, batch=3), u)
    assert Y.shape == (40, 3)
    for i in range(3):
        single = run(as_plant(FOPTD(1.0, 2.0, 0.55), 0.2), u[:, i])
        np.testing.assert_allclose(Y[:, i], single)


def test_plant_errors():
    with pytest.raises(ValueError, match="straight to its output"):
        as_plant(DelayedTF(control.tf([1.0, 1.0], [1.0, 2.0])), 0.1)
    with pytest.raises(ValueError, match="sample time"):
        ARXPlant(ARX(a=[0.5], b=[1.0], dt=0.5), 0.1)
    with pytest.raises(TypeError, match="plant must be"):
        as_plant("tank", 0.1)
    plant = as_plant(FOPTD(K=1.0, T=lambda t: 1.0 if t < 1 else -1.0), 0.5)
    plant.reset()
    plant.step(1.0, 0.0)
    with pytest.raises(ValueError, match="plant parameter T became -1"):
        plant.step(1.0, 1.0)
    with pytest.raises(ValueError, match=r"u must have shape \(\)"):
        as_plant(FOPTD(1.0, 1.0), 0.5).step(np.ones(2), 0.0)
    with pytest.raises(ValueError, match="needs batch=2"):
        NonlinearPlant(lambda x, u, t: -x, x0=np.zeros((2, 1)), dt=0.1)
