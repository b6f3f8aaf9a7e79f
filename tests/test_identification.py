"""ARX identification: least squares against numpy, IV against the truth under output noise."""

import numpy as np
import pytest

from aimc import ARX, ARXEstimator, InstrumentalVariableARX

PAPER = ARX(a=[1.5, 0.6], b=[2.0, -1.4], nk=1)


def excitation(T, seed=0):
    rng = np.random.default_rng(seed)
    k = np.arange(T)
    return np.where((k // 5) % 2 == 0, 1.0, -1.0) + 0.3 * rng.standard_normal(T)


def regressors_by_hand(u, y, na, nb, nk):
    """φ(k−1) for k = 1 … T−1, past values before k = 0 taken as zero."""
    def at(x, i):
        return x[i] if i >= 0 else 0.0
    rows = [[-at(y, k - i) for i in range(1, na + 1)] + [at(u, k - nk - j) for j in range(nb)]
            for k in range(1, len(y))]
    return np.array(rows), y[1:]


@pytest.mark.parametrize(("na", "nb", "nk"), [(2, 2, 1), (1, 3, 2), (3, 1, 1)])
def test_estimate_equals_batch_least_squares_on_the_same_regressors(na, nb, nk):
    u = excitation(80)
    y = ARX(a=[0.5, -0.2, 0.1][:na], b=[1.0, 0.5, -0.3][:nb], nk=nk).simulate(u)
    y = y + 0.05 * np.random.default_rng(1).standard_normal(y.size)
    est = ARXEstimator(na, nb, nk, f0=1e10)
    est.update(0.0, y[0])  # k = 0: nothing applied yet; records y(0)
    for k in range(1, y.size):
        est.update(u[k - 1], y[k])
    phi, target = regressors_by_hand(u, y, na, nb, nk)
    np.testing.assert_allclose(est.theta, np.linalg.lstsq(phi, target, rcond=None)[0],
                               rtol=1e-6, atol=1e-8)


def test_noise_free_paper_process_is_identified_exactly_and_exported():
    u = excitation(60)
    y = PAPER.simulate(u)
    est = ARXEstimator(2, 2, 1, dt=0.1, f0=1e8)
    for k in range(1, y.size):
        est.update(u[k - 1], y[k])
    np.testing.assert_allclose(est.theta, PAPER.theta, rtol=1e-6)
    m = est.model()
    assert (m.na, m.nb, m.nk, m.dt) == (2, 2, 1, 0.1)
    G = est.tf()
    assert G.dt == 0.1
    np.testing.assert_allclose(G.poles(), PAPER.poles(), rtol=1e-5)


def test_batch_estimator_equals_single_ones():
    N, T = 3, 40
    us = np.stack([excitation(T, s) for s in range(N)])
    ys = PAPER.simulate(us)
    batch = ARXEstimator(2, 2, 1, batch=N, forgetting=0.98)
    for k in range(1, T):
        batch.update(us[:, k - 1], ys[:, k])
    for i in range(N):
        single = ARXEstimator(2, 2, 1, forgetting=0.98)
        for k in range(1, T):
            single.update(us[i, k - 1], ys[i, k])
        np.testing.assert_allclose(batch.theta[i], single.theta, rtol=1e-12)
        np.testing.assert_allclose(batch.model(i).theta, single.theta, rtol=1e-12)
    with pytest.raises(ValueError, match="member"):
        batch.model()


def test_nonfinite_measurement_raises_and_keeps_state():
    est = ARXEstimator(2, 2, 1)
    est.update(1.0, 0.0)
    est.update(-1.0, 2.0)
    theta, F = est.theta, est.covariance
    with pytest.raises(ValueError, match="non-finite"):
        est.update(1.0, np.nan)
    np.testing.assert_array_equal(est.theta, theta)
    np.testing.assert_array_equal(est.covariance, F)
    # the history is unchanged too: the next good sample gives the same result as without NaN
    ref = ARXEstimator(2, 2, 1)
    ref.update(1.0, 0.0)
    ref.update(-1.0, 2.0)
    np.testing.assert_array_equal(est.update(1.0, 0.5), ref.update(1.0, 0.5))


def test_skip_mode_drops_regressions_touched_by_a_missing_sample():
    u = excitation(60)
    y = PAPER.simulate(u)
    y_missing = y.copy()
    y_missing[20] = np.nan
    est = ARXEstimator(2, 2, 1, f0=1e8, on_nonfinite="skip")
    for k in range(1, y.size):
        est.update(u[k - 1], y_missing[k])
    assert est.rls.skipped[0] == 3  # y(20) as target, then in φ for two more steps
    np.testing.assert_allclose(est.theta, PAPER.theta, rtol=1e-6)


def test_structure_checks():
    with pytest.raises(ValueError, match="nk must be an integer >= 1"):
        ARXEstimator(2, 2, 0)
    with pytest.raises(ValueError, match="nb must be"):
        ARXEstimator(2, 0, 1)
    with pytest.raises(ValueError, match="u must have shape"):
        ARXEstimator(1, 1, 1, batch=2).update(1.0, np.zeros(2))


def test_iv_is_consistent_where_least_squares_is_biased():
    T, sigma = 3000, 0.5
    err_ls, err_iv = [], []
    for seed in range(4):
        rng = np.random.default_rng(1000 + seed)  # noise independent of the input's
        u = excitation(T, seed)
        y = PAPER.simulate(u) + sigma * rng.standard_normal(T)
        ls, iv = ARXEstimator(2, 2, 1), InstrumentalVariableARX(2, 2, 1)
        for k in range(1, T):
            ls.update(u[k - 1], y[k])
            iv.update(u[k - 1], y[k])
        err_ls.append(ls.theta - PAPER.theta)
        err_iv.append(iv.theta - PAPER.theta)
    bias_ls = np.abs(np.mean(err_ls, axis=0))
    bias_iv = np.abs(np.mean(err_iv, axis=0))
    assert bias_ls[0] > 0.1  # a1 is biased by about -0.2 at this noise level
    assert np.all(bias_iv[:2] < 0.05)
    assert np.max(bias_iv) < 0.5 * np.max(bias_ls)


def test_iv_noise_free_recovers_parameters_and_refuses_nan():
    u = excitation(200)
    y = PAPER.simulate(u)
    iv = InstrumentalVariableARX(2, 2, 1, f0=1e8)
    for k in range(1, y.size):
        iv.update(u[k - 1], y[k])
    np.testing.assert_allclose(iv.theta, PAPER.theta, rtol=1e-5)
    theta = iv.theta
    with pytest.raises(ValueError, match="y must be finite"):
        iv.update(1.0, np.nan)
    np.testing.assert_array_equal(iv.theta, theta)


def test_forgetting_reconverges_after_the_arx_parameters_jump():
    before, after = PAPER, ARX(a=[1.2, 0.5], b=[1.0, -0.3], nk=1)
    u = excitation(600, seed=3)
    y = np.zeros(600)
    for k in range(600):  # simulate the switched system sample by sample
        m = before if k < 300 else after
        y[k] = (-sum(m.a[i] * y[k - 1 - i] for i in range(2) if k - 1 - i >= 0)
                + sum(m.b[j] * u[k - 1 - j] for j in range(2) if k - 1 - j >= 0))
    forget = ARXEstimator(2, 2, 1, forgetting=0.95)
    plain = ARXEstimator(2, 2, 1)
    for k in range(1, 600):
        forget.update(u[k - 1], y[k])
        plain.update(u[k - 1], y[k])
        if k == 299:
            np.testing.assert_allclose(forget.theta, before.theta, rtol=1e-6)
    np.testing.assert_allclose(forget.theta, after.theta, rtol=1e-4)  # old data weighs 0.95^300
    assert np.max(np.abs(plain.theta - after.theta)) > 0.05


def test_an_overflowing_arx_update_is_refused_and_changes_nothing():
    est = ARXEstimator(2, 2, 1)
    est.update(1.0, 0.0)
    est.update(-1.0, 2.0)
    theta, F, history = est.theta, est.covariance, (est._reg.u_past.copy(), est._reg.y_past.copy())
    with pytest.raises(ValueError, match=r"update refused.*kept as before"):
        est.update(1e160, 1e160)  # |φ| ≈ 1e160: φᵀFφ beyond the float range
    np.testing.assert_array_equal(est.theta, theta)
    np.testing.assert_array_equal(est.covariance, F)
    np.testing.assert_array_equal(est._reg.u_past, history[0])
    np.testing.assert_array_equal(est._reg.y_past, history[1])
    ref = ARXEstimator(2, 2, 1)  # the next good sample: as if the bad one never came
    ref.update(1.0, 0.0)
    ref.update(-1.0, 2.0)
    np.testing.assert_array_equal(est.update(1.0, 0.5), ref.update(1.0, 0.5))


def test_skip_mode_counts_an_overflowing_arx_update_and_stays_finite():
    est = ARXEstimator(1, 1, 1, batch=2, on_nonfinite="skip")
    est.update(np.array([1.0, 1.0]), np.array([0.5, 0.5]))
    est.update(np.array([1e160, 1.0]), np.array([1.0, 0.7]))
    assert est.rls.skipped.tolist() == [1, 0]
    assert np.all(np.isfinite(est.theta)) and np.all(np.isfinite(est.covariance))


def test_an_overflowing_iv_update_is_refused_and_changes_nothing():
    u = excitation(40)
    y = PAPER.simulate(u)
    iv = InstrumentalVariableARX(2, 2, 1, n_init=10)
    for k in range(1, 30):
        iv.update(u[k - 1], y[k])
    saved = (iv.theta, iv.covariance, iv._x_past.copy(), iv._aux.copy(), iv._reg.u_past.copy(),
             iv._reg.y_past.copy(), iv.n_updates, iv.prediction_error)
    for bad in ((1e200, 1.0), (-1e160, 1e160), (1e155, 0.0)):
        with pytest.raises(ValueError, match=r"update refused.*kept as before"):
            iv.update(*bad)
        now = (iv.theta, iv.covariance, iv._x_past, iv._aux, iv._reg.u_past, iv._reg.y_past,
               iv.n_updates, iv.prediction_error)
        for a, b in zip(saved, now, strict=True):
            np.testing.assert_array_equal(a, b)
    ref = InstrumentalVariableARX(2, 2, 1, n_init=10)
    for k in range(1, 30):
        ref.update(u[k - 1], y[k])
    np.testing.assert_array_equal(iv.update(u[29], y[30]), ref.update(u[29], y[30]))
