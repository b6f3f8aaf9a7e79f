"""The flare's complementary filters (aimc.autoland.fusion) against hand-worked steps, scipy's
steady-state Kalman filter and the statistics of white noise."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc.autoland.flare import Flare
from aimc.autoland.fusion import blend_height, blend_pitch
from aimc.uav import load_params

DT = 0.02


def run_height(h, vd, agl, gain, dt=DT):
    """The filter over a whole record: the height now and the sink rate at every sample."""
    prior, last = math.nan, math.nan
    out_h, out_s = np.empty(len(h)), np.empty(len(h))
    for k in range(len(h)):
        out_h[k], out_s[k], prior = blend_height(prior, agl[k], last, vd[k], gain, dt)
        last = agl[k]
    return out_h, out_s


def test_one_step_by_hand():
    # prior 10, reading 10.2, vd 0.5, k 5, dt 0.02: innovation 0.2, sink 0.5 − 1 = −0.5
    h, sink, nxt = blend_height(10.0, 10.2, 10.1, 0.5, 5.0, 0.02)
    assert sink == pytest.approx(-0.5)
    assert h == pytest.approx(10.0 + 0.02 * 5.0 * 0.2)
    assert nxt == pytest.approx(10.0 + 0.02 * 0.5)
    # a first reading starts the estimate there
    assert blend_height(math.nan, 3.0, math.nan, 0.4, 5.0, 0.02) == pytest.approx(
        (3.0, 0.4, 3.0 - 0.02 * 0.4))
    # no gain: the raw reading and vertical velocity
    h, sink, nxt = blend_height(7.0, 3.0, 2.0, 0.4, 0.0, 0.02)
    assert (h, sink) == (3.0, 0.4) and math.isnan(nxt)


@pytest.mark.parametrize("reading", [2.5, math.nan])
def test_a_held_or_missing_reading_dead_reckons_on_the_vertical_velocity(reading):
    """A repeated reading (a drop-out's held value) or none carries nothing new."""
    last = 2.5 if math.isfinite(reading) else 1.0
    h, sink, nxt = blend_height(2.4, reading, last, 0.5, 5.0, 0.02)
    assert (h, sink, nxt) == pytest.approx((2.4, 0.5, 2.4 - 0.02 * 0.5))
    # and without an estimate yet there is none to give
    h, sink, nxt = blend_height(math.nan, reading, last, 0.5, 5.0, 0.02)
    assert math.isnan(h) and sink == 0.5 and math.isnan(nxt)


def test_the_true_signal_passes_unchanged():
    """Exact readings of a descending, oscillating height: the estimate and the sink follow
    them to the Euler step's error, O(dt) after the start."""
    t = np.arange(0.0, 20.0, DT)
    h = 30.0 - 0.5 * t + 0.3 * np.sin(1.3 * t)
    vd = 0.5 - 0.39 * np.cos(1.3 * t)  # −dh/dt
    est, sink = run_height(h, vd, h, 5.0)
    assert np.max(np.abs(est - h)) < 2e-3
    assert np.max(np.abs(sink[50:] - vd[50:])) < 0.02


def test_an_altimeter_bias_leaves_the_sink_unbiased():
    t = np.arange(0.0, 20.0, DT)
    h = 30.0 - 0.5 * t
    _, sink = run_height(h, np.full(t.size, 0.5), h + 0.7, 5.0)
    assert np.max(np.abs(sink[1:] - 0.5)) < 1e-9


def test_the_default_crossover_is_the_steady_state_kalman_gain_of_the_shipped_sensors():
    """The height filter is the Kalman filter of h_{k+1} = h_k − dt·vd_meas (process noise
    (dt σ_vd)²) measured with variance σ_agl²: scipy's discrete Riccati solution gives its
    gain, which k·dt matches within 6 % at the shipped sensors' noise; and the filter's error
    over 100,000 noisy samples has about the Kalman filter's variance."""
    s = load_params()["sensors"]
    sv, sh = s["ground_speed_noise"], s["altimeter_noise"]
    q, r = (DT * sv) ** 2, sh ** 2
    p = scipy.linalg.solve_discrete_are(np.eye(1), np.eye(1), np.array([[q]]),
                                        np.array([[r]]))[0, 0]
    kalman = p / (p + r)
    gain = Flare().altimeter_blend
    assert gain == pytest.approx(sv / sh)
    assert gain * DT == pytest.approx(kalman, rel=0.06)
    rng = np.random.default_rng(7)
    n = 100_000
    t = np.arange(n) * DT
    h = 1e4 - 0.5 * t
    vd = 0.5 + sv * rng.standard_normal(n)
    est, sink = run_height(h, vd, h + sh * rng.standard_normal(n), gain)
    posterior = p * r / (p + r)
    assert np.std(est[100:] - h[100:]) == pytest.approx(math.sqrt(posterior), rel=0.1)
    # the sink has the vertical velocity's noise at high frequency and much less below k:
    # averaged over 4 s (the flare's time scale) it is several times quieter than vd alone
    window = round(4.0 / DT)

    def window_std(x):
        x = x[100:]
        return np.std(x[: x.size // window * window].reshape(-1, window).mean(axis=1))

    assert window_std(sink - 0.5) < 0.4 * window_std(vd - 0.5)


def test_pitch_step_by_hand_and_its_kalman_gain():
    # θ' = q cos φ − r sin φ + k (θ_meas − θ̂)
    th = blend_pitch(0.05, 0.06, 0.1, 0.09, 0.2, 0.3, 1.0, 0.02)
    assert th == pytest.approx(0.05 + 0.02 * (0.1 * math.cos(0.3) - 0.2 * math.sin(0.3)
                                              + 1.0 * 0.01))
    assert blend_pitch(math.nan, 0.06, 0.1, 0.09, 0.2, 0.3, 1.0, 0.02) == 0.06
    assert blend_pitch(0.05, 0.06, 0.1, 0.09, 0.2, 0.3, 0.0, 0.02) == 0.06
    # a held gyro (the same reading again) gives the measured pitch
    assert blend_pitch(0.05, 0.06, 0.1, 0.1, 0.2, 0.3, 1.0, 0.02) == 0.06
    s = load_params()["sensors"]
    assert Flare().attitude_blend == pytest.approx(s["q_noise"] / s["attitude_noise"])


def test_pitch_filter_follows_a_banked_manoeuvre():
    """Exact gyros of a pitch and bank history: θ̇ = q cos φ − r sin φ, so the estimate keeps
    to the true pitch (Euler's error only) while the measurement is offset."""
    t = np.arange(0.0, 10.0, DT)
    phi = 0.3 * np.sin(0.5 * t)
    theta = 0.05 + 0.04 * np.sin(0.8 * t)
    theta_dot = 0.032 * np.cos(0.8 * t)
    r = 0.1 * np.cos(0.2 * t)
    q = (theta_dot + r * np.sin(phi)) / np.cos(phi)
    est, last = math.nan, math.nan
    errs = []
    for k in range(t.size):
        est = blend_pitch(est, theta[k], q[k], last, r[k], phi[k], 1.0, DT)
        last = q[k]
        errs.append(est - theta[k])
    assert np.max(np.abs(errs)) < 1e-3


@settings(max_examples=200, deadline=None)
@given(prior=st.floats(-1e4, 1e4) | st.just(math.nan),
       agl=st.floats(-1e4, 1e4) | st.just(math.nan),
       last=st.floats(-1e4, 1e4) | st.just(math.nan),
       vd=st.floats(-300.0, 300.0), gain=st.floats(0.0, 50.0), dt=st.floats(1e-4, 0.02))
def test_height_filter_outputs_are_finite_or_nan_only_without_a_reading(prior, agl, last, vd,
                                                                        gain, dt):
    h, sink, nxt = blend_height(prior, agl, last, vd, gain, dt)
    assert math.isfinite(sink)
    if gain > 0.0 and (math.isfinite(prior) or (math.isfinite(agl) and agl != last)):
        assert math.isfinite(h) and math.isfinite(nxt)


@settings(max_examples=200, deadline=None)
@given(est=st.floats(-1.6, 1.6) | st.just(math.nan), theta=st.floats(-1.6, 1.6),
       q=st.floats(-10.0, 10.0) | st.just(math.nan), last=st.floats(-10.0, 10.0),
       r=st.floats(-10.0, 10.0), phi=st.floats(-3.2, 3.2), gain=st.floats(0.0, 50.0),
       dt=st.floats(1e-4, 0.02))
def test_pitch_filter_output_is_finite(est, theta, q, last, r, phi, gain, dt):
    assert math.isfinite(blend_pitch(est, theta, q, last, r, phi, gain, dt))
