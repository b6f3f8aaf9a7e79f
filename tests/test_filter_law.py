"""Adaptive filter time constant (paper eq. 17)."""

import numpy as np
import pytest

from aimc import AdaptiveFilterLaw


def run(law, r, y, ym):
    return np.array([law.step(ri, yi, mi) for ri, yi, mi in zip(r, y, ym, strict=True)])


def test_matches_hand_quadrature_of_eq17_over_the_window():
    dt = 0.01
    t = np.arange(0, 20, dt)
    y = 1 - np.exp(-t) * np.cos(2 * t)  # overshoots: reaches 1 at t = π/4
    ym = 0.8 * y + 0.01  # a model with a 20 % gain error
    law = AdaptiveFilterLaw(lam0=0.5, dt=dt, lam_max=100.0)
    lam = run(law, np.ones_like(t), y, ym)
    e = 1 - y
    k_r = int(np.argmax(e <= 0))  # first sample with e <= 0
    inside = np.abs(e) <= 0.02
    k_s = next(k for k in range(k_r, t.size) if inside[k])
    integrand = np.abs(e) * np.abs(y - ym) / np.maximum(np.abs(ym), 0.01)
    expected = 0.5 * (1 + np.sum(integrand[k_r: k_s + 1]) * dt)
    assert lam[-1] == pytest.approx(expected, rel=1e-12)
    assert np.all(lam[:k_r] == 0.5)  # nothing before t_r
    assert np.all(lam[k_s:] == lam[-1])  # nothing after t_s


def test_perfect_model_keeps_lambda0():
    t = np.arange(0, 10, 0.05)
    y = 1 - np.exp(-t) * np.cos(3 * t)
    law = AdaptiveFilterLaw(lam0=2.0, dt=0.05)
    assert np.all(run(law, np.ones_like(t), y, y) == 2.0)


def test_lambda_is_bounded():
    t = np.arange(0, 10, 0.05)
    y = 1 - np.exp(-t) * np.cos(3 * t)
    law = AdaptiveFilterLaw(lam0=1.0, dt=0.05, lam_max=3.0)
    assert run(law, np.ones_like(t), y, 0.05 * y).max() == 3.0


def test_model_output_at_zero_is_floored():
    law = AdaptiveFilterLaw(lam0=1.0, dt=0.1, lam_max=1e9)
    law.step(1.0, 0.0, 0.0)
    lam = law.step(1.0, 1.5, 0.0)  # reached, |y - ym|/floor = 1.5/0.01
    assert lam == pytest.approx(1.0 * (1 + 0.5 * 150.0 * 0.1))


def test_episode_and_cumulative_memory():
    def transient(law, r0, r1):
        lam = []
        for y in (r0, r0 + 1.2 * (r1 - r0), r1):
            lam.append(law.step(r1, y, 0.5 * y))
        return lam

    episode = AdaptiveFilterLaw(lam0=1.0, dt=0.1)
    cumulative = AdaptiveFilterLaw(lam0=1.0, dt=0.1, memory="cumulative")
    for law in (episode, cumulative):
        law.step(0.0, 0.0, 0.0)
    first = [transient(law, 0.0, 1.0)[-1] for law in (episode, cumulative)]
    second = [transient(law, 1.0, 2.0)[-1] for law in (episode, cumulative)]
    assert first[0] == first[1] > 1.0
    assert second[1] > second[0]  # cumulative keeps the first transient's integral


def test_batch_equals_single_laws():
    t = np.arange(0, 8, 0.05)
    ys = np.stack([1 - np.exp(-t * a) * np.cos(2 * t) for a in (0.5, 1.0, 2.0)])
    batch = AdaptiveFilterLaw(lam0=1.0, dt=0.05, batch=3)
    lam_b = np.array([batch.step(np.ones(3), ys[:, k], 0.7 * ys[:, k] + 0.01)
                      for k in range(t.size)])
    for i in range(3):
        single = AdaptiveFilterLaw(lam0=1.0, dt=0.05)
        lam_s = run(single, np.ones(t.size), ys[i], 0.7 * ys[i] + 0.01)
        np.testing.assert_array_equal(lam_b[:, i], lam_s)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"lam0": 0.0}, "lam0 must be > 0"), ({"lam0": 1.0, "lam_max": 0.5}, "lam_min <= lam0"),
     ({"lam0": 1.0, "settle_band": 1.5}, "settle_band"), ({"lam0": 1.0, "memory": "x"}, "memory"),
     ({"lam0": 1.0, "dt": 0.0}, "dt must be > 0"), ({"lam0": 1.0, "batch": 0}, "batch")],
)
def test_bad_configuration(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AdaptiveFilterLaw(**{"dt": 0.1, **kwargs})


def test_bad_step_input():
    law = AdaptiveFilterLaw(1.0, 0.1)
    with pytest.raises(ValueError, match="y must be finite"):
        law.step(1.0, np.nan, 0.0)
    with pytest.raises(ValueError, match=r"r must have shape \(\)"):
        law.step(np.ones(2), 1.0, 1.0)
    batch = AdaptiveFilterLaw(1.0, 0.1, batch=3)
    with pytest.raises(ValueError, match=r"r must have shape \(3,\)"):
        batch.step(np.ones(2), np.ones(3), np.ones(3))
    assert law.lam == 1.0  # refused steps change nothing


@pytest.mark.parametrize("kappa", [0.0, 1.0])
@pytest.mark.parametrize("memory", ["episode", "cumulative"])
def test_an_overflowing_integral_never_makes_lambda_nan(kappa, memory):
    # |y − ym| = 2e308 overflows to inf; with e = 0 or kappa = 0 the product used to be NaN
    law = AdaptiveFilterLaw(1.0, 0.1, kappa=kappa, memory=memory)
    lams = [law.step(1.0, 0.0, 0.0), law.step(1.0, 2.0, 1e-300),
            law.step(1.0, 1e308, -1e308), law.step(1e308, 1e308, -1e308)]
    assert all(np.isfinite(lams))
    assert lams[-2] == (1.0 if kappa == 0.0 else 10.0)  # λ0, or lam_max once the integral is inf
