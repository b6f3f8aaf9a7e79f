"""What :func:`aimc.autoland.fly` watches every step and period (compiled in
:mod:`aimc.autoland.landing`): the roll-out's wheel offsets, wing tips, tip-over and stop
against rotations built here from Euler angles, the bounce bookkeeping and the pitch-rate
error by hand."""

import math

import numpy as np

from aimc.autoland.landing import STOP_SPEED, _after_step, _pitch_rate_error, _rollout
from aimc.uav.dynamics import X_PD, X_PE, X_PN, X_Q0, X_Q3, euler_to_quaternion

N_STATE = 17


def _euler_rotation(phi, theta, psi):
    """Body → NED from 3-2-1 Euler angles, R = Rz(ψ) Ry(θ) Rx(φ), written out here."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    return rz @ ry @ rx


def test_rollout_against_rotations_from_euler_angles():
    rng = np.random.default_rng(7)
    N = 40
    angles = np.column_stack([rng.uniform(-0.8, 0.8, N), rng.uniform(-0.2, 0.2, N),
                              rng.uniform(-0.5, 0.5, N)])
    X = np.zeros((N, N_STATE))
    X[:, X_Q0: X_Q3 + 1] = euler_to_quaternion(*angles.T)
    X[:, X_PN] = rng.uniform(0.0, 500.0, N)
    X[:, X_PE] = rng.uniform(-6.0, 6.0, N)
    X[:, X_PD] = -rng.uniform(0.2, 0.6, N)
    points = rng.uniform(-1.5, 1.5, (N, 4, 3))
    tips = np.array([[0.0, -3.0, 0.0], [0.0, 3.0, 0.0]])
    speed = rng.uniform(0.0, 2.0, N)
    touched = rng.uniform(size=N) < 0.8
    stopped_at = np.where(rng.uniform(size=N) < 0.2, 100.0, np.nan)
    offset0 = rng.uniform(0.0, 3.0, N)
    out = [offset0.copy(), np.zeros(N, bool), np.zeros(N, bool), np.zeros(N, bool)]
    tip_angle = 0.5
    X_stop, points_stop = np.full((N, N_STATE), np.nan), np.full((N, 4, 3), np.nan)
    n = _rollout(X, speed, points, tips, tip_angle, touched, stopped_at.copy(), out[0], out[1],
                 out[2], out[3], X_stop, points_stop)
    expected_stops = 0
    for i in range(N):
        rolling = touched[i] and np.isnan(stopped_at[i])
        R = _euler_rotation(*angles[i])
        wheels = X[i, X_PN: X_PD + 1] + points[i, :3] @ R.T
        offset = np.max(np.abs(wheels[:, 1]))
        tips_down = X[i, X_PD] + (tips @ R.T)[:, 2]
        if not rolling:
            assert out[0][i] == offset0[i] and not (out[1][i] or out[2][i] or out[3][i])
            continue
        assert math.isclose(out[0][i], max(offset0[i], offset), rel_tol=1e-12, abs_tol=1e-12)
        assert out[1][i] == bool(np.max(tips_down) >= 0.0)
        assert out[2][i] == (abs(angles[i, 0]) >= tip_angle)
        assert out[3][i] == (speed[i] < STOP_SPEED)
        expected_stops += speed[i] < STOP_SPEED
        if out[3][i]:  # where it stopped is kept for the runway's verdict
            np.testing.assert_array_equal(X_stop[i], X[i])
            np.testing.assert_array_equal(points_stop[i], points[i])
        else:
            assert np.isnan(X_stop[i]).all() and np.isnan(points_stop[i]).all()
    assert n == expected_stops > 0
    # both outcomes occur among the members rolling
    assert 0 < out[1].sum() < N and 0 < out[2].sum() < N


def test_after_step_by_hand():
    """Member 0 touches down in this step (a first contact: no lift counted yet), 1 rolls and
    lifts 8 cm, 2 rolls with a wheel height of nan (which np.maximum would keep), 3 is still in
    the air, 4 has stopped (its lift no longer watched)."""
    touched = np.array([False, True, True, False, True])
    wow = np.array([True, False, False, False, False])
    height = np.array([-0.01, 0.08, np.nan, 3.0, 0.2])
    stopped_at = np.array([np.nan, np.nan, np.nan, np.nan, 50.0])
    max_lift = np.array([0.0, 0.02, 0.01, 0.0, 0.0])
    new = np.zeros(5, dtype=bool)
    n = _after_step(touched, wow, height, stopped_at, max_lift, new)
    assert n == 1
    assert new.tolist() == [True, False, False, False, False]
    assert touched.tolist() == [True, True, True, False, True]
    np.testing.assert_array_equal(max_lift, [0.0, 0.08, np.nan, 0.0, 0.0])
    # the next step: member 0 now rolling, its wheel 3 cm up; 1 comes back down
    wow[:] = [False, True, False, True, False]
    height[:] = [0.03, -0.01, 0.0, -0.005, 0.5]
    assert _after_step(touched, wow, height, stopped_at, max_lift, new) == 1
    assert new.tolist() == [False, False, False, True, False]
    np.testing.assert_array_equal(max_lift, [0.03, 0.08, np.nan, 0.0, 0.0])


def test_pitch_rate_error_counts_the_airborne_only():
    touched = np.array([False, True, False])
    q, q_cmd = np.array([0.1, 0.5, -0.2]), np.array([0.05, 0.0, 0.1])
    q_sq, n_air = np.array([1.0, 2.0, 0.0]), np.array([4.0, 7.0, 0.0])
    _pitch_rate_error(touched, q, q_cmd, q_sq, n_air)
    np.testing.assert_allclose(q_sq, [1.0 + 0.05**2, 2.0, 0.3**2], rtol=1e-15)
    np.testing.assert_array_equal(n_air, [5.0, 7.0, 1.0])
