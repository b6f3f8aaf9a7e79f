"""Dryden turbulence: sample variances and spectra against MIL-F-8785C, shear, reproducibility."""

import math

import numpy as np
import pytest
from scipy import signal

from aimc.uav.wind import FT, KT, Wind, dryden_scales, shear_factor


def sample(turbulence, h, V, dt, n, seed=1, members=1):
    """Gusts (n, members, 3) of independent members seeded seed, seed + 1, …"""
    w = Wind(turbulence=turbulence, seed=seed, rate=1.0 / dt, batch=members, dt=dt)
    out = np.empty((n, members, 3))
    hh, vv = np.full(members, h), np.full(members, V)
    for k in range(n):
        w.step(hh, vv)
        out[k] = w.gust
    return out


def dryden_psd(omega, L, sigma, V, axis):
    """One-sided Dryden PSDs in rad/s (∫0^∞ Φ dω = σ²)."""
    x = L * omega / V
    if axis == 0:
        return sigma**2 * 2 * L / (math.pi * V) / (1 + x**2)
    return sigma**2 * L / (math.pi * V) * (1 + 3 * x**2) / (1 + x**2) ** 2


def test_low_altitude_scales_by_hand():
    h = 50.0 / FT  # ft
    d = 0.177 + 0.000823 * h
    lu, lv, lw, su, _, sw = dryden_scales(50.0, 30 * KT)
    assert lw == pytest.approx(50.0)
    assert lu == pytest.approx(h / d**1.2 * FT) and lv == lu
    assert sw == pytest.approx(3 * KT) and su == pytest.approx(3 * KT / d**0.4)


@pytest.mark.parametrize("turbulence", ["light", "severe"])
def test_variances_and_spectra_match_the_specification(turbulence):
    # 64 independent members × 2^15 samples at 25 Hz: about 18,000 correlation times of the
    # slowest (u) gust, so the sample variance is good to about 1 %.
    h, V, dt, n = 50.0, 45.0, 0.04, 2**15
    g = sample(turbulence, h, V, dt, n, members=64)
    L = dryden_scales(h, {"light": 15, "severe": 45}[turbulence] * KT)
    for axis in range(3):
        sigma = L[3 + axis]
        assert np.mean(g[:, :, axis] ** 2) == pytest.approx(sigma**2, rel=0.05)
        f, pxx = signal.welch(g[:, :, axis], fs=1 / dt, nperseg=4096, axis=0)
        pxx = pxx.mean(axis=1)
        band = (f > 0.02) & (f < 3.0)  # well below the 12.5 Hz Nyquist
        expected = 2 * math.pi * dryden_psd(2 * math.pi * f[band], L[axis], sigma, V, axis)
        ratio = pxx[band] / expected
        assert np.median(ratio) == pytest.approx(1.0, rel=0.05)
        assert np.all((ratio > 0.8) & (ratio < 1.25))


def test_turbulence_off_and_reproducible_per_member():
    assert np.all(sample("none", 50.0, 45.0, 0.04, 100) == 0.0)
    w = Wind(turbulence="moderate", seed=10, batch=4, dt=0.04)
    for _ in range(50):
        w.step(np.full(4, 40.0), np.full(4, 45.0))
    alone = sample("moderate", 40.0, 45.0, 0.04, 50, seed=12)
    np.testing.assert_allclose(w.gust[2], alone[-1, 0], rtol=1e-12)


def test_per_member_means_and_seeds_draw_what_single_winds_draw():
    means = np.array([[6.0, 10.0, 0.0], [0.0, 0.0, 0.0], [-3.0, 4.0, 1.0]])
    seeds = [2**63 - 1, 0, 123456789012345]
    w = Wind(means, "moderate", shear=True, seed=seeds, batch=3, dt=0.02)
    heights, speeds = np.array([30.0, 5.0, 60.0]), np.array([45.0, 40.0, 50.0])
    alone = [Wind(means[k], "moderate", shear=True, seed=seeds[k], dt=0.02) for k in range(3)]
    for _ in range(40):
        w.step(heights, speeds)
        for k, a in enumerate(alone):
            a.step(heights[k], speeds[k])
    for k, a in enumerate(alone):
        assert np.array_equal(w.gust[k], a.gust) and np.array_equal(w.ned[k], a.ned)
    assert w.for_batch(3, 0.01).seed.tolist() == seeds


def test_per_member_seeds_and_means_are_checked_naming_them():
    cases = [
        (dict(seed=[1, 2], batch=3), ValueError, r"seed must be an integer or one integer per "
                                                 r"member, shape \(3,\); got shape \(2,\)"),
        (dict(seed=[1, -2, 3], batch=3), ValueError, r"seed must be an integer >= 0"),
        (dict(seed=[1, 2**63, 3], batch=3), ValueError,
         r"seed must hold integers in \[0, 2\*\*63 - 1\]; got 9223372036854775808"),
        (dict(seed=[1.0, 2.0, 3.0], batch=3), TypeError, r"seed must be an integer; got 1.0"),
        (dict(seed=[True, False, True], batch=3), TypeError, r"seed must be an integer; got "
                                                            r"True"),
        (dict(seed=[[1], [2, 3]], batch=2), ValueError, r"got shape ragged"),
        (dict(mean=np.zeros((2, 3)), batch=3), ValueError,
         r"mean must be a NED vector of 3 numbers or \(3, 3\), one per member"),
        (dict(mean=np.zeros((1, 3))), ValueError, r"mean must be a NED vector of 3 numbers; got "
                                                  r"shape \(1, 3\)"),
        (dict(mean=[[0, 0, 0], [0, 200, 0]], batch=2), ValueError,
         r"mean must be a wind of at most 150 m/s; got a member's wind \(200 m/s\)"),
    ]
    for kwargs, error, match in cases:
        with pytest.raises(error, match=match):
            Wind(**kwargs)


def test_unbatched_wind_is_member_zero_and_reset_restarts_it():
    batched = Wind((6.0, 10.0, 0.0), "moderate", shear=True, seed=4, batch=3, dt=0.02)
    single = Wind((6.0, 10.0, 0.0), "moderate", shear=True, seed=4, dt=0.02)
    assert single.ned.shape == single.gust.shape == (3,)
    first = []
    for k in range(60):
        h = 30.0 - 0.4 * k
        batched.step(np.full(3, h), np.full(3, 45.0))
        single.step(h, 45.0)
        np.testing.assert_array_equal(single.gust, batched.gust[0])
        np.testing.assert_array_equal(single.ned, batched.ned[0])
        first.append(single.gust.copy())
    assert np.ptp(np.array(first), axis=0).min() > 0.0  # the gusts did change
    single.reset()
    np.testing.assert_array_equal(single.ned, [6.0, 10.0, 0.0])
    np.testing.assert_array_equal(single.gust, 0.0)
    for k in range(60):
        single.step(30.0 - 0.4 * k, 45.0)
        np.testing.assert_array_equal(single.gust, first[k])


def test_turbulence_updates_at_its_rate_whatever_the_step():
    # 25 Hz filters under a 100 Hz step: a new gust every fourth step, the same as at 25 Hz
    fine = Wind(turbulence="light", seed=2, dt=0.01)
    coarse = Wind(turbulence="light", seed=2, dt=0.04)
    for k in range(40):
        fine.step(50.0, 45.0)
        if k % 4 == 0:
            coarse.step(50.0, 45.0)
        np.testing.assert_array_equal(fine.gust, coarse.gust)


def test_shear_profile():
    f = shear_factor(np.array([20 * FT, 0.01, 100.0]))
    assert f[0] == pytest.approx(1.0)
    assert f[1] == 0.0
    assert f[2] == pytest.approx(math.log(100 / FT / 0.15) / math.log(20 / 0.15))
    w = Wind((6.0, 10.0, 0.0), shear=True, batch=1)
    w.step(np.array([20 * FT]), np.array([45.0]))
    np.testing.assert_allclose(w.ned[0], [6.0, 10.0, 0.0])


def test_bad_wind_arguments():
    with pytest.raises(ValueError, match="turbulence must be one of"):
        Wind(turbulence="hurricane")
    with pytest.raises(ValueError, match="mean must be a NED vector"):
        Wind(mean=(1.0, 2.0))
    with pytest.raises(ValueError, match="batch"):
        Wind(batch=0)
    with pytest.raises(ValueError, match=r"dt must lie in \[1e-06, 1.0\]; got 0.0"):
        Wind(dt=0.0)


def test_odd_wind_arguments_are_refused_naming_them():
    cases = [
        (dict(mean=(200.0, 0.0, 0.0)), ValueError, r"mean must be a wind of at most 150 m/s"),
        (dict(mean=(1e300, 0.0, 0.0)), ValueError, r"mean must be a wind of at most 150 m/s"),
        (dict(mean=(math.nan, 0.0, 0.0)), ValueError, r"mean must contain only finite"),
        (dict(turbulence=3), TypeError, r"turbulence must be one of 'none'"),
        (dict(turbulence=np.array([1, 2])), TypeError, r"turbulence must be one of"),
        (dict(shear="yes"), TypeError, r"shear must be True or False"),
        (dict(seed=2**64), ValueError, r"seed must be an integer in \[0, 2\*\*63 - 1\]"),
        (dict(seed=-1), ValueError, r"seed must be an integer >= 0"),
        (dict(rate=1e-320), ValueError, r"rate must lie in \[0.01, 10000.0\]"),
        (dict(dt=1e-320), ValueError, r"dt must lie in \[1e-06, 1.0\]"),
    ]
    for kwargs, error, match in cases:
        with pytest.raises(error, match=match):
            Wind(**kwargs)
    assert Wind(seed=2**63 - 3, batch=3).seed == 2**63 - 3
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*63 - 4\]"):
        Wind(seed=2**63 - 3, batch=4)


def test_wind_step_checks_heights_and_airspeeds():
    w = Wind(turbulence="moderate", batch=2)
    for height, airspeed, match in [
            (np.array([10.0, np.nan]), np.full(2, 40.0), "height must be finite"),
            (np.full(2, 10.0), np.array([40.0, np.inf]), "airspeed must be finite"),
            (np.full(2, 10.0), np.array([40.0, -1.0]), "airspeed must be >= 0"),
            (np.full(3, 10.0), np.full(2, 40.0), r"height must be shape \(2,\)")]:
        with pytest.raises(ValueError, match=match):
            w.step(height, airspeed)
    with pytest.raises(TypeError, match="height must be a number or an array"):
        w.step("low", np.full(2, 40.0))
    single = Wind(turbulence="severe")
    single.step(1e9, 0.0)  # far above the model's heights and at rest: still finite gusts
    single.step(-50.0, 300.0)
    assert np.all(np.isfinite(single.gust))
    with pytest.raises(ValueError, match=r"height must be a number \(batch=None\)"):
        single.step(np.zeros(2), 40.0)
