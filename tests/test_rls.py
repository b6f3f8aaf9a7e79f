"""Recursive least squares against batch least squares in closed form, and its invariants."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aimc import RecursiveLeastSquares


def data(n, T, seed=0, noise=0.1):
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((T, n))
    theta = rng.uniform(-2, 2, n)
    return phi, phi @ theta + noise * rng.standard_normal(T), theta


@pytest.mark.parametrize("n", [1, 2, 4, 8, 16])
def test_large_f0_no_forgetting_equals_numpy_lstsq(n):
    phi, y, _ = data(n, 5 * n + 20)
    rls = RecursiveLeastSquares(n, f0=1e10)
    for p, yk in zip(phi, y, strict=True):
        rls.update(p, yk)
    np.testing.assert_allclose(rls.theta, np.linalg.lstsq(phi, y, rcond=None)[0], rtol=1e-6,
                               atol=1e-8)


def test_any_f0_equals_regularised_least_squares_exactly():
    # θ_t = (F0⁻¹ + Σφφᵀ)⁻¹ (F0⁻¹ θ0 + Σ φ y),  F_t = (F0⁻¹ + Σφφᵀ)⁻¹
    n = 4
    phi, y, _ = data(n, 30, seed=1)
    F0 = np.diag([0.5, 2.0, 10.0, 1.0])
    theta0 = np.array([0.3, -0.2, 0.1, 0.0])
    rls = RecursiveLeastSquares(n, theta0=theta0, f0=F0)
    for p, yk in zip(phi, y, strict=True):
        rls.update(p, yk)
    info = np.linalg.inv(F0) + phi.T @ phi
    np.testing.assert_allclose(rls.covariance, np.linalg.inv(info), rtol=1e-10, atol=1e-13)
    expected = np.linalg.solve(info, np.linalg.inv(F0) @ theta0 + phi.T @ y)
    np.testing.assert_allclose(rls.theta, expected, rtol=1e-10)


def test_forgetting_equals_exponentially_weighted_least_squares():
    n, T, lam = 3, 40, 0.9
    phi, y, _ = data(n, T, seed=2)
    F0 = 5.0 * np.eye(n)
    rls = RecursiveLeastSquares(n, f0=F0, forgetting=lam, trace_max=1e12)
    for p, yk in zip(phi, y, strict=True):
        rls.update(p, yk)
    w = lam ** np.arange(T - 1, -1, -1)
    info = lam**T * np.linalg.inv(F0) + (phi * w[:, None]).T @ phi
    np.testing.assert_allclose(rls.theta, np.linalg.solve(info, (phi * w[:, None]).T @ y),
                               rtol=1e-9)
    np.testing.assert_allclose(rls.covariance, np.linalg.inv(info), rtol=1e-9)


def test_variable_forgetting_follows_its_recursion():
    rls = RecursiveLeastSquares(2, forgetting=0.9, forgetting_rate=0.95)
    rng = np.random.default_rng(3)
    for _ in range(20):
        rls.update(rng.standard_normal(2), 1.0)
    assert rls.forgetting_factor == pytest.approx(1 - 0.1 * 0.95**20, rel=1e-12)


def test_forgetting_tracks_a_parameter_jump_and_plain_rls_does_not():
    rng = np.random.default_rng(4)
    phi = rng.standard_normal((400, 2))
    th1, th2 = np.array([1.0, -1.0]), np.array([2.0, 0.5])
    y = np.where(np.arange(400)[:, None] < 200, phi @ th1[:, None], phi @ th2[:, None])[:, 0]
    forget = RecursiveLeastSquares(2, forgetting=0.9)
    plain = RecursiveLeastSquares(2)
    for p, yk in zip(phi, y, strict=True):
        forget.update(p, yk)
        plain.update(p, yk)
    np.testing.assert_allclose(forget.theta, th2, atol=1e-6)
    assert np.max(np.abs(plain.theta - th2)) > 0.3


def test_trace_max_stops_windup_without_excitation():
    rls = RecursiveLeastSquares(3, f0=10.0, forgetting=0.8)  # trace_max defaults to trace(F0)
    for _ in range(5000):
        rls.update(np.zeros(3), 0.0)
    assert np.trace(rls.covariance) <= 30.0 * (1 + 1e-12)
    assert np.all(np.isfinite(rls.covariance))


def test_trace_min_keeps_adaptation_alive():
    rng = np.random.default_rng(5)
    rls = RecursiveLeastSquares(2, f0=1.0, trace_min=0.5)
    for _ in range(1000):
        rls.update(rng.standard_normal(2), 0.0)
    assert np.trace(rls.covariance) == pytest.approx(0.5)


def test_covariance_resetting():
    rng = np.random.default_rng(6)
    rls = RecursiveLeastSquares(2, f0=1.0, reset_threshold=0.1, reset_covariance=4.0)
    traces = []
    for _ in range(200):
        rls.update(rng.standard_normal(2), 0.0)
        traces.append(np.trace(rls.covariance))
    assert min(traces) >= 0.1
    assert max(traces[1:]) == pytest.approx(8.0)  # reset to 4 I at least once


def test_projection_keeps_estimate_in_bounds():
    phi, y, theta = data(2, 50, seed=7, noise=0.0)
    lower, upper = theta - 0.1, theta + 0.1
    rls = RecursiveLeastSquares(2, theta0=theta, bounds=(lower, upper), f0=1e4)
    for p, yk in zip(phi, 10 * y, strict=True):  # data far outside the box
        est = rls.update(p, yk)
        assert np.all(est >= lower) and np.all(est <= upper)


def test_dead_zone_ignores_small_errors():
    rls = RecursiveLeastSquares(2, theta0=[1.0, 1.0], dead_zone=0.5)
    before = rls.covariance
    rls.update([1.0, 0.0], 1.3)  # ε⁰ = 0.3
    np.testing.assert_array_equal(rls.theta, [1.0, 1.0])
    np.testing.assert_array_equal(rls.covariance, before)
    rls.update([1.0, 0.0], 2.0)  # ε⁰ = 1
    assert rls.theta[0] > 1.0


def test_nonfinite_input_raises_and_keeps_state():
    rls = RecursiveLeastSquares(2)
    rls.update([1.0, 2.0], 3.0)
    theta, F, n = rls.theta, rls.covariance, rls.n_updates
    for phi, y in (([np.nan, 1.0], 1.0), ([1.0, 1.0], np.inf)):
        with pytest.raises(ValueError, match="non-finite"):
            rls.update(phi, y)
        np.testing.assert_array_equal(rls.theta, theta)
        np.testing.assert_array_equal(rls.covariance, F)
        assert rls.n_updates == n


def test_batch_skip_mode_updates_only_finite_members():
    phi, y, _ = data(3, 20, seed=8)
    batch = RecursiveLeastSquares(3, batch=4, on_nonfinite="skip")
    singles = [RecursiveLeastSquares(3) for _ in range(4)]
    for k, (p, yk) in enumerate(zip(phi, y, strict=True)):
        P = np.tile(p, (4, 1)) * np.arange(1, 5)[:, None]
        Y = yk * np.arange(1, 5)
        if k == 5:
            Y[2] = np.nan
        batch.update(P, Y)
        for i, s in enumerate(singles):
            if not (k == 5 and i == 2):
                s.update(P[i], Y[i])
    np.testing.assert_allclose(batch.theta, np.array([s.theta for s in singles]), rtol=1e-12)
    assert batch.skipped.tolist() == [0, 0, 1, 0]
    strict = RecursiveLeastSquares(3, batch=4)
    with pytest.raises(ValueError, match=r"batch members \[1\]"):
        strict.update(np.ones((4, 3)), np.array([1.0, np.nan, 1.0, 1.0]))


@pytest.mark.parametrize("N", [1, 5, 3000])  # 3000 runs the multi-threaded kernel
def test_batch_equals_independent_single_estimators(N):
    rng = np.random.default_rng(9)
    T, n = 30, 4
    phi = rng.standard_normal((T, N, n))
    y = rng.standard_normal((T, N))
    batch = RecursiveLeastSquares(n, batch=N, forgetting=0.95)
    for k in range(T):
        batch.update(phi[k], y[k])
    for i in sorted({0, N // 2, N - 1}):
        single = RecursiveLeastSquares(n, forgetting=0.95)
        for k in range(T):
            single.update(phi[k, i], y[k, i])
        np.testing.assert_allclose(batch.theta[i], single.theta, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(batch.covariance[i], single.covariance, rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"forgetting": 0.0}, r"forgetting must lie in \(0.0, 1.0\]"),
        ({"forgetting": 1.5}, "forgetting must lie"),
        ({"f0": -1.0}, "positive definite"),
        ({"f0": [[1.0, 2.0], [2.0, 1.0]]}, "positive definite"),
        ({"f0": [[1.0, 0.5], [0.0, 1.0]]}, "symmetric"),
        ({"f0": np.nan}, "finite"),
        ({"theta0": [1.0, 2.0, 3.0]}, "theta0 must have shape"),
        ({"bounds": ([1.0, 1.0], [0.0, 0.0])}, "lower"),
        ({"forgetting_rate": 1.0}, "forgetting_rate"),
        ({"trace_min": 10.0, "trace_max": 1.0}, "trace_min"),
    ],
)
def test_bad_configuration(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RecursiveLeastSquares(2, **kwargs)


def test_wrong_regressor_length():
    with pytest.raises(ValueError, match=r"phi must have shape \(2,\)"):
        RecursiveLeastSquares(2).update([1.0, 2.0, 3.0], 1.0)


def test_reset_returns_to_initial_state():
    rls = RecursiveLeastSquares(2, theta0=[0.5, 0.5], f0=3.0)
    rls.update([1.0, 1.0], 5.0)
    rls.reset()
    np.testing.assert_array_equal(rls.theta, [0.5, 0.5])
    np.testing.assert_allclose(rls.covariance, 3.0 * np.eye(2))


regressors = st.lists(
    st.one_of(
        st.lists(st.floats(-1e3, 1e3), min_size=4, max_size=4),  # random
        st.just([0.0, 0.0, 0.0, 0.0]),  # no excitation
        st.floats(-10, 10).map(lambda x: [x, 2 * x, 0.0, -x]),  # one direction only
    ),
    min_size=1, max_size=400,
)


@settings(max_examples=60, deadline=None)
@given(seq=regressors, lam=st.floats(0.7, 1.0), bound=st.booleans(),
       zeros=st.integers(0, 3000))
def test_property_covariance_stays_spd_and_bounded(seq, lam, bound, zeros):
    trace_max = 50.0 if bound else None
    rls = RecursiveLeastSquares(4, f0=10.0, forgetting=lam, trace_max=trace_max)
    rng = np.random.default_rng(0)
    for p in seq + [[0.0] * 4] * zeros:
        rls.update(p, float(rng.standard_normal()))
    F = rls.covariance
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(rls.theta))
    np.testing.assert_allclose(F, F.T, rtol=0, atol=1e-12 * np.max(np.abs(F)))
    assert np.all(rls._D > 0)  # the U-D factors: F = U D Uᵀ with D > 0 is SPD
    assert np.min(np.linalg.eigvalsh(F)) > -1e-9 * np.trace(F)
    # bounded: trace_max; unbounded: forgetting defaults trace_max to trace(F0) = 40, and
    # without forgetting the trace can only fall from 40.
    assert np.trace(F) <= (50.0 if bound else 40.0) * (1 + 1e-9)


# -- updates that would overflow the state are refused, the state kept bit for bit -----------

HUGE = np.array([1e153, 1e153])  # φᵀFφ = 2e309 with f0 = 1000: beyond the float range


def state(rls):
    U, D = rls.factors
    return [a.copy() for a in (U, D, rls.theta_view, rls._lam, rls.prediction_error_view)]


def assert_same_state(before, after):
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("phi", [HUGE, np.array([5e152, 0.0]), np.array([1e200, -1e200])])
def test_an_update_that_would_overflow_is_refused_and_the_state_kept(phi):
    rls = RecursiveLeastSquares(2)
    rls.update([1.0, 2.0], 3.0)
    before, n = state(rls), rls.n_updates
    with pytest.raises(ValueError, match=r"update refused.*kept as before"):
        rls.update(phi, 1.0)
    assert_same_state(before, state(rls))
    assert rls.n_updates == n
    assert np.all(np.isfinite(rls.covariance))
    # a later good update works and equals one on an estimator that never saw the bad sample
    ref = RecursiveLeastSquares(2)
    ref.update([1.0, 2.0], 3.0)
    np.testing.assert_array_equal(rls.update([0.5, -1.0], 1.0), ref.update([0.5, -1.0], 1.0))
    np.testing.assert_array_equal(rls.covariance, ref.covariance)


def test_without_the_check_the_same_data_would_have_made_f_nan():
    # the ground truth the refusal guards against: eq. 32 in plain numpy overflows
    F = 1000.0 * np.eye(2)
    with np.errstate(over="ignore", invalid="ignore"):
        Fphi = F @ HUGE
        F_new = F - np.outer(Fphi, Fphi) / (1.0 + HUGE @ Fphi)
    assert not np.all(np.isfinite(F_new))


def test_a_refused_member_is_skipped_and_counted_in_a_batch():
    rls = RecursiveLeastSquares(2, batch=3, on_nonfinite="skip")
    ok = np.array([[1.0, 2.0], [0.5, 0.1], [1.0, -1.0]])
    rls.update(ok, np.array([1.0, 2.0, 3.0]))
    before = state(rls)
    phi = ok.copy()
    phi[1] = HUGE
    rls.update(phi, np.array([1.0, 1.0, 1.0]))
    after = state(rls)
    assert rls.skipped.tolist() == [0, 1, 0]
    assert rls.status_view.tolist() == [2, 3, 2]  # UPDATED, REFUSED, UPDATED
    for a, b in zip(before, after, strict=True):  # member 1 bit for bit
        np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(before[2][[0, 2]], after[2][[0, 2]])  # the others moved
    assert np.all(np.isfinite(rls.theta)) and np.all(np.isfinite(rls.covariance))
    single = RecursiveLeastSquares(2)
    single.update(ok[0], 1.0)
    single.update(ok[0], 1.0)
    np.testing.assert_array_equal(rls.theta[0], single.theta)


def test_a_single_estimator_in_skip_mode_counts_the_refusal():
    rls = RecursiveLeastSquares(2, on_nonfinite="skip")
    rls.update([1.0, 2.0], 3.0)
    before = state(rls)
    rls.update(HUGE, 1.0)
    assert_same_state(before, state(rls))
    assert rls.skipped.tolist() == [1]
    assert np.all(np.isfinite(rls.update([1.0, 0.0], 1.0)))


def test_raise_mode_in_a_batch_changes_no_member():
    rls = RecursiveLeastSquares(2, batch=3, forgetting=0.9, forgetting_rate=0.9, dead_zone=0.01)
    rls.update(np.ones((3, 2)), np.ones(3))
    before = state(rls)
    phi = np.array([[1.0, 0.0], [1e153, -2e153], [0.0, 1.0]])  # member 1 overflows
    y = np.array([2.0, 1.0, rls.theta[2, 1] + 1e-3])  # member 2 inside the dead zone
    with pytest.raises(ValueError, match=r"update refused for batch members \[1\]"):
        rls.update(phi, y)
    assert_same_state(before, state(rls))
    assert rls.skipped.tolist() == [0, 0, 0]
    assert rls.status_view.tolist() == [2, 3, 1]  # what would have happened


@pytest.mark.parametrize("N", [1, 3000])  # 3000 runs the multi-threaded kernel
def test_refusal_in_the_serial_and_parallel_kernels(N):
    rng = np.random.default_rng(11)
    rls = RecursiveLeastSquares(2, batch=N, on_nonfinite="skip")
    phi = rng.standard_normal((N, 2))
    phi[::7] = HUGE
    rls.update(phi, rng.standard_normal(N))
    assert rls.skipped.sum() == len(range(0, N, 7))
    assert np.all(np.isfinite(rls.theta)) and np.all(np.isfinite(rls.covariance))
    np.testing.assert_array_equal(rls.theta[::7], 0.0)


def test_a_huge_error_with_finite_data_is_refused():
    rls = RecursiveLeastSquares(1, theta0=[1e300])
    with pytest.raises(ValueError, match="update refused"):
        rls.update([1e300], -1e300)  # ε⁰ = −1e300 − 1e600 overflows
    assert rls.theta.tolist() == [1e300]


def test_a_covariance_that_underflows_to_zero_is_refused_not_divided_by():
    rls = RecursiveLeastSquares(1, f0=1e-300, trace_min=0.5, on_nonfinite="skip")
    rls.update([1e165], 1.0)  # d' = 1e-300/1e30 underflows to 0: trace_min/0 used to raise
    assert rls.skipped.tolist() == [1]
    assert rls.covariance.tolist() == [[1e-300]]


@settings(max_examples=60, deadline=None)
@given(scale=st.floats(1e-300, 1e300), f0=st.floats(1e-300, 1e300), lam=st.floats(0.5, 1.0),
       signs=st.lists(st.sampled_from([-1.0, 0.0, 1.0]), min_size=3, max_size=3),
       options=st.sampled_from([{}, {"trace_min": 0.5, "trace_max": 1e300}, {"trace_max": 10.0},
                                {"reset_threshold": 1e-3, "reset_covariance": 1.0},
                                {"forgetting_rate": 0.9}, {"bounds": (-1e3, 1e3)},
                                {"dead_zone": 1e-3}]))
def test_property_finite_data_never_leave_a_nonfinite_state(scale, f0, lam, signs, options):
    rls = RecursiveLeastSquares(3, f0=f0, forgetting=lam, on_nonfinite="skip", **options)
    for k in range(5):
        rls.update(np.array(signs) * scale * (k + 1), scale)
        U, D = rls.factors
        assert np.all(np.isfinite(rls.theta)) and np.all(np.isfinite(rls.covariance))
        assert np.all(D > 0) and np.all(np.isfinite(U))


def test_an_f0_whose_trace_overflows_is_refused_at_construction():
    # every update would be refused (trace(F) = inf): say so when the estimator is made
    with pytest.raises(ValueError, match="f0 has a trace beyond the float range"):
        RecursiveLeastSquares(2, f0=1e308)
