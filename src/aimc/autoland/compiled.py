"""The landing loop of :func:`~aimc.autoland.fly` in one compiled call (``fly(...,
compiled=True)``).

The object path steps the aircraft, the sensors, the autopilot and its pitch-rate controller,
the faults and the touchdown watch one Python call at a time, each running its compiled
kernels; a control period costs about a hundred microseconds of calls. Here the same kernels
run in the same order inside one compiled loop (:func:`_run`) over the control periods:

* the sensors (:func:`aimc.uav.sensors._sample`, the signals the autopilot reads:
  :data:`AUTOPILOT_SIGNALS`) and the sensor faults
  (:func:`aimc.uav.faults._sensor_fault`);
* the autopilot's two kernels and, between them, the pitch-rate controller: IMC
  (:func:`aimc.controllers.imc.imc_kernel`), the PID
  (:func:`aimc.controllers.pid._pid_kernel`) or AIMC's six steps (regressor, U-D RLS update,
  supervisor, redesign, IMC, the adaptive λ of eq. 17, the MRAC compensation; with its change
  detector, the detection armed by the autopilot and the probe);
* each integration step: the Dryden gusts, RK4 (:func:`aimc.uav.dynamics.integrate`), the
  fault triggers (:func:`aimc.uav.faults._trigger_faults`), the air data and ground contact,
  the first contacts kept for the touchdown metrics;
* the roll-out watch and, with ``record=True``, the recorder's row, the model's coefficients
  and the true gain.

Each equation stays written once: this module only sequences the kernels the objects call, and
the objects' state is their arrays, which the loop updates in place. What the object path does
in Python the loop mirrors: the counters (samples, gust updates, the clock), the lazily computed
signals, the flare's decay e^{−t/τ_f} and AIMC's e^{−dt/λ}, the course and the angle of attack
(the object path computes these with :func:`aimc._jit.exp` and :func:`aimc._jit.atan2`, compiled
like this loop's exp and atan2, so that both round alike). The first control period runs on
the object path (it primes the loops); the touchdown metrics are computed from the kept
contacts by the same code (:meth:`_Touchdowns.results`). ``tests/test_compiled.py`` holds the
two paths to the same touchdown metrics and series, bit for bit.

Errors behave as on the object path: a non-finite command or state stops the loop where it
arose and the object path raises its error there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..adaptation.filter_law import law_kernel
from ..adaptation.rls import REFUSED, _flag_nonfinite, _ud_update
from ..controllers.aimc import _compensate, change_kernel, regressor_kernel, supervise_kernel
from ..controllers.imc import imc_kernel
from ..controllers.mrac import mrac_kernel
from ..controllers.pid import _pid_kernel
from ..design.discrete import design_kernel
from ..uav.aircraft import _finite
from ..uav.dynamics import (
    O_AIRSPEED,
    O_U_AIR,
    O_W_AIR,
    O_WHEEL_HEIGHT,
    O_WOW,
    X_PD,
    X_Q,
    integrate,
    observe_kernel,
)
from ..uav.faults import SensorFault, _sensor_fault, _trigger_faults
from ..uav.params import P_GEAR
from ..uav.pitch_gain import _gain_kernel
from ..uav.sensors import (
    N_SIGNALS,
    S_AGL,
    S_AIRSPEED,
    S_EAST,
    S_GROUND_SPEED,
    S_HEIGHT,
    S_NORTH,
    S_PHI,
    S_PSI,
    S_Q,
    S_R,
    S_THETA,
    S_VD,
    S_VE,
    S_VN,
    SIGNALS,
    _sample,
    true_signals,
)
from ..uav.wind import dryden_kernel
from .autopilot import REIDENTIFY_ABOVE, _commands, _longitudinal, arm_detector
from .landing import _after_step, _pitch_rate_error, _record_row, _rollout

# the serial builds, which the loop calls
_sample_s = _sample.serial
_dryden_s = dryden_kernel.serial
_integrate_s = integrate.serial
_observe_s = observe_kernel.serial
_gain_s = _gain_kernel.serial
_imc_s = imc_kernel.serial
_pid_s = _pid_kernel.serial
_regressor_s = regressor_kernel.serial
_ud_s = _ud_update.serial
_supervise_s = supervise_kernel.serial
_design_s = design_kernel.serial
_law_s = law_kernel.serial
_mrac_s = mrac_kernel.serial
_change_s = change_kernel.serial

#: The signals the autopilot reads (:meth:`Autopilot.step`): all but the roll rate p, which
#: the loop therefore does not sample (:func:`aimc.uav.sensors._sample`'s ``wanted``; no other
#: signal's noise changes).
AUTOPILOT_SIGNALS = np.array([name != "p" for name in SIGNALS])

# the loop's counters (``ints``) and clock (``flts``), read from the objects and written back
(_I_SENSOR_STEP, _I_WIND_STEP, _I_WIND_CALLS, _I_OBSERVED, _I_ALL_TOUCHED, _I_ANY_TOUCHED,
 _I_N_STOPPED, _I_N_FLARING, _I_RLS_UPDATES, _I_PERIODS) = range(10)
_N_INTS = 10
_F_TIME = 0
# how the loop ended
DONE, BAD_COMMAND, BAD_STATE = 0, 1, 2
# the pitch-rate controllers
_IMC, _AIMC, _PID = 0, 1, 2


@njit(cache=True)
def _signals(X, obs, airspeed, true, ints):
    """The noise-free signals of the current state into ``true``, once a state
    (:attr:`Aircraft.signals`)."""
    if ints[_I_OBSERVED] == 0:
        for i in range(X.shape[0]):
            airspeed[i] = obs[i, O_AIRSPEED]
        true_signals(X, airspeed, true)
        ints[_I_OBSERVED] = 1


@njit(cache=True)
def _gear_points(P, i, out):
    """Member i's contact points (4, 3) from its parameter vector
    (:attr:`Aircraft.contact_points`)."""
    for j in range(4):
        for c in range(3):
            out[j, c] = P[i, P_GEAR + 3 * j + c]


@njit(cache=True)
def _inner(kind, r, y, imc, pid, est, sup, des, law, mrac, chg, sc, ints):
    """One sample of the pitch-rate controller (:meth:`IMC.advance`, :meth:`PID.advance`,
    :meth:`AIMC.advance`); returns its output array."""
    (a, b, q_num, q_den, ym_hist, u_hist, v_hist, uq_hist, u, ym, dh) = imc
    nk, lo, hi, rate_dt = int(sc[0]), sc[1], sc[2], sc[3]
    if kind == _PID:
        S, prm, u_pid = pid
        _pid_s(S, prm, r, y, u_pid)
        return u_pid
    if kind == _IMC:
        _imc_s(a, b, nk, q_num, q_den, ym_hist, u_hist, v_hist, uq_hist, r, y, lo, hi, rate_dt,
               u, ym, dh)
        return u
    # AIMC: 1. regressor and RLS
    (hp, lp, last, uf_hist, y_hist, phi, y_data, U, D, theta, lam_rls, bad, cfg, lower, upper,
     U_reset, D_reset, err, work, rls_status, skipped) = est
    filtered, hp_pole, lp_pole = sc[4] > 0.0, sc[5], sc[6]
    _regressor_s(u_hist, y, filtered, nk, hp_pole, lp_pole, hp, lp, last, uf_hist, y_hist, phi,
                 y_data)
    n_bad = _flag_nonfinite(phi, y_data, bad)
    n_refused = _ud_s(U, D, theta, lam_rls, phi, y_data, bad, cfg, lower, upper, U_reset,
                      D_reset, err, work, rls_status)
    if n_refused or n_bad:
        for k in range(skipped.shape[0]):
            if rls_status[k] == REFUSED:
                skipped[k] += 1
            if bad[k]:
                skipped[k] += 1
    ints[_I_RLS_UPDATES] += 1
    # a change of the plant: reset F, probe the reference
    S_chg, cfg_chg, armed, probe, changes, r_probed = chg
    if sc[27] > 0.0:
        _change_s(err, S_chg, cfg_chg, armed, U, D, probe, changes)
        for k in range(r.shape[0]):
            r_probed[k] = r[k] + probe[k]
        r = r_probed
    # 2. supervisor, 3. redesign
    J, Xs, status, counts = sup
    _supervise_s(theta, err, phi, y_data, J, sc[7], sc[8], int(sc[9]), sc[10], sc[11], sc[12],
                 sc[13], sc[14], sc[15], sc[16], sc[17], sc[18] > 0.0, Xs, a, b, rls_status,
                 status, counts)
    alpha, g_plus, zr, zi, inv, dwork = des
    _design_s(a, b, nk, alpha, int(sc[19]), sc[20], sc[21], q_num, q_den, g_plus, zr, zi, inv,
              dwork)
    # 4. IMC
    _imc_s(a, b, nk, q_num, q_den, ym_hist, u_hist, v_hist, uq_hist, r, y, lo, hi, rate_dt,
           u, ym, dh)
    # 5. adaptive λ (used by the next design)
    S_law, cfg_law, lam_law, lam = law
    if sc[22] > 0.0:
        _law_s(S_law, r, y, ym, sc[23], cfg_law, lam_law)
        for k in range(lam.shape[0]):
            lam[k] = lam_law[k]
            alpha[k] = np.exp(-sc[23] / lam[k])
    # 6. MRAC compensation
    if sc[24] > 0.0:
        (theta_m, num, den, uc_hist, ymm_hist, lower_m, upper_m, use, u_m, ym_m, e_m) = mrac
        _mrac_s(theta_m, num, den, uc_hist, ymm_hist, r, y, sc[25], lower_m, upper_m, use, u_m,
                ym_m, e_m)
        _compensate(u, u_m, lo, hi, u_hist)
    return u


@njit(cache=True, nogil=True)
def _run(periods, sub, h, kind, ac, wind, sensors, faults, ap, lon_pids, lat_pids, imc, pid,
         est, sup, des, law, mrac, chg, sc, watch, rec, w_loop, ints, flts, until_stopped):
    """The control periods of :func:`~aimc.autoland.fly` from the second on (the module
    docstring), ending early once every member has stopped if ``until_stopped``; returns
    :data:`DONE` or where it stopped with an error. Releases the GIL: batches may fly in
    threads of their own."""
    X, P, obs, true, K, height, airspeed = ac
    wS, ned, gust, w_seeds, w_cfg = wind
    s_seeds, noise, bias, s_cfg, rows = sensors
    (f_codes, f_values, f_times, f_heights, f_trig, f_seen, f_last, f_signal, f_holds,
     f_dt) = faults
    (lon, track, st, flaring, on_ground, wow_or, decay, cmdc, commands, course, t_flare,
     q_cmd, theta_cmd, sink_cmd, fl_cfg) = ap
    (touched, max_lift, stopped_at, q_sq, n_air, new, stop, X_before, h_before, points, tips,
     tip_angle, X_stop, points_stop, max_offset, wing_strike, tipped, c_X0, c_X1, c_h0, c_h1,
     c_t, c_gust, c_points, c_flare, c_gain, c_lam, c_a, c_b, flare_height, alpha_scratch,
     gain_scratch) = watch
    recording, rec_rows, rec_a, rec_b = rec
    N = X.shape[0]
    every, w20, gust_dt = int(w_cfg[0]), w_cfg[1], w_cfg[2]
    noisy, alt_range = s_cfg[0] > 0.0, s_cfg[1]
    adaptive = kind == _AIMC
    has_model = kind != _PID
    a_model, b_model = imc[0], imc[1]
    for _ in range(periods):
        # the sensors (Aircraft.measure)
        _signals(X, obs, airspeed, true, ints)
        _sample_s(true, s_seeds, ints[_I_SENSOR_STEP], noisy, noise, bias, alt_range,
                  AUTOPILOT_SIGNALS, rows)
        ints[_I_SENSOR_STEP] += 1
        time = flts[_F_TIME]
        for i in range(f_codes.shape[0]):
            if f_signal[i] >= 0:
                _sensor_fault(rows[f_signal[i]], f_holds[i], f_values[i], f_trig[i], f_seen[i],
                             f_last[i], time)
        # the autopilot (Autopilot.step)
        for i in range(N):
            wow_or[i] = obs[i, O_WOW] > 0.0 or touched[i]
        if fl_cfg[0] > 0.0 and ints[_I_N_FLARING]:
            for i in range(N):
                decay[i] = np.exp(-((t_flare[i] + fl_cfg[1]) - fl_cfg[1]) / fl_cfg[2])
        else:
            decay[:] = 1.0
        ints[_I_N_FLARING] = _longitudinal(
            lon, track, st, flaring, on_ground, wow_or, rows[S_NORTH], rows[S_HEIGHT],
            rows[S_AGL], rows[S_THETA], rows[S_PHI], rows[S_VD], rows[S_GROUND_SPEED],
            rows[S_AIRSPEED], rows[S_Q], rows[S_R], decay, lon_pids)
        if sc[27] > 0.0:
            arm_detector(chg[2], on_ground, flaring, rows[S_HEIGHT], REIDENTIFY_ABOVE)
        u = _inner(kind, q_cmd, rows[S_Q], imc, pid, est, sup, des, law, mrac, chg, sc, ints)
        for i in range(N):
            course[i] = math.atan2(rows[S_VE, i], rows[S_VN, i])
        _commands(cmdc, st, on_ground, u, rows[S_THETA], rows[S_VD], rows[S_Q], course,
                  rows[S_EAST], rows[S_PHI], rows[S_PSI], rows[S_R], rows[S_HEIGHT],
                  rows[S_AIRSPEED], lon_pids, lat_pids, commands)
        if ints[_I_ALL_TOUCHED] == 0:
            _pitch_rate_error(touched, X[:, X_Q], q_cmd, q_sq, n_air)
        # the integration steps (_Touchdowns.step, Aircraft.step)
        for _s in range(sub):
            if ints[_I_ALL_TOUCHED] == 0:
                X_before[:] = X
                for i in range(N):
                    h_before[i] = obs[i, O_WHEEL_HEIGHT]
            if not _finite(commands):
                return BAD_COMMAND
            for i in range(N):
                height[i] = -X[i, X_PD]
                airspeed[i] = obs[i, O_AIRSPEED]
            if w20 > 0.0 and ints[_I_WIND_CALLS] % every == 0:
                _dryden_s(wS, height, airspeed, w_seeds, ints[_I_WIND_STEP], gust_dt, w20, gust)
                ints[_I_WIND_STEP] += 1
            ints[_I_WIND_CALLS] += 1
            _integrate_s(X, commands, ned, gust, P, h, 4, K)
            flts[_F_TIME] += h
            if not _finite(X):
                return BAD_STATE
            if f_codes.shape[0]:
                for i in range(N):
                    height[i] = -X[i, X_PD]
                _trigger_faults(f_codes, f_values, f_times, f_heights, f_dt, flts[_F_TIME],
                               height, f_trig, P)
            ints[_I_OBSERVED] = 0
            _observe_s(X, ned, gust, P, obs)
            n_new = _after_step(touched, obs[:, O_WOW] > 0.0, obs[:, O_WHEEL_HEIGHT],
                                stopped_at, max_lift, new)
            if n_new:
                for i in range(N):
                    if not new[i]:
                        continue
                    c_X0[i] = X_before[i]
                    c_X1[i] = X[i]
                    c_h0[i] = h_before[i]
                    c_h1[i] = obs[i, O_WHEEL_HEIGHT]
                    c_t[i] = flts[_F_TIME]
                    c_gust[i] = gust[i]
                    _gear_points(P, i, c_points[i])
                    c_flare[i] = flare_height[i]
                    if adaptive:
                        c_a[i] = a_model[i]
                        c_b[i] = b_model[i]
                        c_lam[i] = law[3][i]
                        alpha_scratch[0] = math.atan2(obs[i, O_W_AIR], obs[i, O_U_AIR])
                        _gain_s(P[i: i + 1], obs[i: i + 1, O_AIRSPEED], alpha_scratch[:1],
                                -X[i: i + 1, X_PD], w_loop, gain_scratch[:1])
                        c_gain[i] = gain_scratch[0]
                ints[_I_ANY_TOUCHED] = 1
                ints[_I_ALL_TOUCHED] = touched.all()
        # the roll-out watch (_Touchdowns.ground) and the recorder read the signals
        _signals(X, obs, airspeed, true, ints)
        if ints[_I_ANY_TOUCHED]:
            for i in range(N):
                _gear_points(P, i, points[i])
            ints[_I_N_STOPPED] += _rollout(X, true[:, S_GROUND_SPEED], points, tips, tip_angle,
                                           touched, stopped_at, max_offset, wing_strike,
                                           tipped, stop, X_stop, points_stop)
        # the recorder (_Recorder.sample)
        if recording:
            k = ints[_I_PERIODS]
            row = rec_rows[k]
            for i in range(N):
                airspeed[i] = obs[i, O_AIRSPEED]
            _record_row(X, true, commands, obs[:, O_WHEEL_HEIGHT], airspeed, obs[:, O_WOW] > 0.0,
                        rows[S_Q], q_cmd, theta_cmd, sink_cmd, flaring, row)
            for i in range(N):
                alpha_scratch[i] = math.atan2(obs[i, O_W_AIR], obs[i, O_U_AIR])
                height[i] = -X[i, X_PD]
            _gain_s(P, airspeed, alpha_scratch, height, w_loop, gain_scratch)
            row[row.shape[0] - 1] = gain_scratch
            if has_model:
                for i in range(N):
                    m = i if a_model.shape[0] == N else 0
                    rec_a[k, i] = a_model[m]
                    rec_b[k, i] = b_model[m]
        ints[_I_PERIODS] += 1
        if until_stopped and ints[_I_N_STOPPED] == N:
            break
    return DONE


def _zeros(*shape, dtype=float) -> np.ndarray:
    return np.zeros(shape, dtype=dtype)


def _controller(inner, n: int) -> tuple:
    """(kind, the imc, pid, est, sup, des, law, mrac and chg tuples, the scalars) of the
    pitch-rate controller ``inner`` of ``n`` members; the parts it does not have are empty
    arrays of the types the loop takes."""
    from ..controllers import AIMC, IMC

    sc = np.zeros(28)
    imc = (_zeros(n, 1), _zeros(n, 1), _zeros(n, 1), _zeros(n, 1), _zeros(n, 1), _zeros(n, 1),
           _zeros(n, 1), _zeros(n, 1), _zeros(n), _zeros(n), _zeros(n))
    pid = (_zeros(n, 8), _zeros(12), _zeros(n))
    est = (_zeros(2, n), _zeros(2, 2, n), _zeros(2, n), _zeros(n, 1), _zeros(n, 1),
           _zeros(n, 1), _zeros(n), _zeros(n, 1, 1), _zeros(n, 1), _zeros(n, 1), _zeros(n),
           _zeros(n, dtype=np.bool_), _zeros(7), _zeros(1), _zeros(1), _zeros(1, 1), _zeros(1),
           _zeros(n), _zeros(n, 8, 1), _zeros(n, dtype=np.int8), _zeros(n, dtype=np.int64))
    sup = (_zeros(n, 2), _zeros(n, 2, 1), _zeros(n, dtype=np.int64), _zeros(5, dtype=np.int64))
    des = (_zeros(n), _zeros(n, 1), _zeros(n, 1), _zeros(n, 1), _zeros(n, 1, dtype=np.bool_),
           _zeros(n, 2, 1))
    law = (_zeros(n, 7), _zeros(9), _zeros(n), _zeros(n))
    mrac = (_zeros(n, 3), _zeros(1), _zeros(1), _zeros(n, 1), _zeros(n, 1), _zeros(3),
            _zeros(3), _zeros(3, dtype=np.bool_), _zeros(n), _zeros(n), _zeros(n))
    chg = (_zeros(n, 4), _zeros(9), _zeros(n, dtype=np.bool_), _zeros(n),
           _zeros(n, dtype=np.int64), _zeros(n))
    if isinstance(inner, IMC):
        imc = (inner._a, inner._b, inner._q_num, inner._q_den, inner._ym_hist, inner._u_hist,
               inner._v_hist, inner._uq_hist, inner._u, inner._ym, inner._dh)
        lo, hi = inner.limits
        sc[:4] = [inner.model.nk, lo, hi, inner.rate_dt]
    if isinstance(inner, AIMC):
        kind = _AIMC
        rls = inner.rls
        if rls.on_nonfinite != "skip":
            raise ValueError("the compiled loop runs AIMC's estimator with on_nonfinite='skip'")
        est = (inner._hp, inner._lp, inner._last, inner._uf_hist, inner._y_hist,
               inner._phi, inner._y_data, rls._U, rls._D, rls._theta,
               rls._lam, rls._bad, rls._cfg, rls._lower, rls._upper, rls._U_reset,
               rls._D_reset, rls._err, rls._work, rls._status, rls.skipped)
        sup = (inner._J, inner._X, inner._status, inner._counts)
        des = (inner._alpha, inner._g_plus, inner._zr, inner._zi, inner._inv,
               inner._work)
        s = inner.supervisor
        sc[4:22] = [float(inner.prefilter is not None),
                    0.0 if inner._hp_pole is None else inner._hp_pole,
                    -1.0 if inner._lp_pole is None else inner._lp_pole,
                    inner.forgetting, s.margin, inner.model.na, s.pole_limit, inner.gain0,
                    s.gain_range[0], s.gain_range[1], inner._zc.real, inner._zc.imag,
                    inner._gainc, s.outlier_limit or 0.0, float(s.criterion == "simulation"),
                    inner.n, inner.zero_radius, inner.ringing_distance]
        sc[23] = inner.dt
        if inner.law is not None:
            law = (inner.law._S, inner.law._cfg, inner.law._lam, inner._lam)
            sc[22], sc[26] = 1.0, inner.law.dt
        else:
            law = (*law[:3], inner._lam)
        m = inner.mrac
        if m is not None:
            mrac = (m.theta, m.num, m.den, m._uc_hist, m._ym_hist, m._lower, m._upper,
                    m._use, m._u, m._ym, m._e)
            sc[24], sc[25] = 1.0, m.gamma * m.dt * m.sign
        if inner.change is not None:
            chg = (inner._chg, inner._chg_cfg, inner.armed, inner._probe, inner._changes,
                   inner._r_probed)
            sc[27] = 1.0
    elif isinstance(inner, IMC):
        kind = _IMC
    else:
        kind = _PID
        pid = (inner._S, inner._prm, inner._u)
    return kind, imc, pid, est, sup, des, law, mrac, chg, sc


def _run_loop(ac, ap, watch, rec, sub: int, periods: int, until_stopped: bool = True) -> int:
    """Up to ``periods`` control periods of :func:`~aimc.autoland.fly` (after its first, on
    the object path) in one call of :func:`_run`, on the arrays of the aircraft ``ac`` (an
    :class:`~aimc.uav.Aircraft`), the autopilot ``ap``, the touchdown watch and the recorder
    (or None), with ``sub`` integration steps a period, fewer once every member has stopped if
    ``until_stopped``; the objects are left as the object path leaves them. Returns the
    periods flown."""
    N = ac.batch
    w = ac.wind
    if w.shear:
        raise ValueError("the compiled loop flies without wind shear")
    s, f = ac.sensors, ac.faults
    kind, imc, pid, est, sup, des, law, mrac, chg, sc = _controller(ap.inner, N)
    sensor_col = np.array([SIGNALS.index(x.signal) if isinstance(x, SensorFault) else -1
                           for x in f.faults], dtype=np.int64)
    holds = np.array([isinstance(x, SensorFault) and x.holds for x in f.faults],
                     dtype=np.bool_)
    fl = ap.flare
    time_law = fl is not None and fl.law == "time"
    c = watch.contact
    adaptive = kind == _AIMC
    c_a, c_b = (c["a"], c["b"]) if adaptive else (_zeros(N, 1), _zeros(N, 1))
    has_rec = rec is not None
    rec_a, rec_b = ((rec.a, rec.b) if has_rec and rec._model
                    else (_zeros(1, N, 1), _zeros(1, N, 1)))
    rec_rows = rec.rows if has_rec else _zeros(1, 18, N)
    ints = np.zeros(_N_INTS, dtype=np.int64)
    ints[[_I_SENSOR_STEP, _I_WIND_STEP, _I_WIND_CALLS, _I_OBSERVED, _I_ALL_TOUCHED,
          _I_ANY_TOUCHED, _I_N_STOPPED, _I_N_FLARING]] = [
        s._step, w._step, w._calls, ac._observed, watch._all_touched, watch._any_touched,
        watch._n_stopped, ap._n_flaring]
    ints[_I_RLS_UPDATES] = ap.inner.rls.n_updates if adaptive else 0
    ints[_I_PERIODS] = start = rec.n if has_rec else 0
    flts = np.array([ac.time])
    code = _run(
        periods, sub, ac.dt, kind,
        (ac.X, ac.P, ac._obs, ac._true, ac._rk4._K, _zeros(N), _zeros(N)),
        (w._S, w._ned, w._gust, w._seeds, np.array([w._every, w.w20, w._every * w.dt])),
        (s._seeds, s.noise, s.bias, np.array([float(s._noisy), s.altimeter_range]),
         _zeros(N_SIGNALS, N)),
        (f.codes, f.values, f._times, f._heights, f.triggered_at, f._seen, f._last, sensor_col,
         holds, float(f.dt)),
        (ap._lon, ap._track, ap._state, ap.flaring, ap.on_ground, _zeros(N, dtype=np.bool_),
         _zeros(N), ap._cmd, ap.commands, _zeros(N), ap.t_flare, ap.q_cmd, ap.theta_cmd,
         ap.sink_cmd, np.array([float(time_law), ap.dt, fl.time_constant if fl else 1.0])),
        (ap.height.arrays, ap.pitch.arrays, ap.sink.arrays, ap.speed.arrays),
        (ap.cross.arrays, ap.course.arrays, ap.roll.arrays, ap.roll_ground.arrays),
        imc, pid, est, sup, des, law, mrac, chg, sc,
        (watch.touched, watch.max_lift, watch.stopped_at, watch.q_sq, watch.n_air, watch._new,
         watch._stop, _zeros(N, 17), _zeros(N), _zeros(N, 4, 3), watch.tips, watch.tip_angle,
         watch.X_stop, watch.points_stop, watch.max_offset, watch.wing_strike, watch.tipped,
         c["X_before"], c["X"], c["h_before"], c["h"], c["t"], c["gust"], c["points"],
         c["flare_height"], c["true_gain"], c["lambda"], c_a, c_b, ap.flare_height, _zeros(N),
         _zeros(N)),
        (has_rec, rec_rows, rec_a, rec_b), float(watch.w_loop), ints, flts,
        bool(until_stopped))
    # the counters back into the objects
    s._step, w._step, w._calls = (int(ints[i]) for i in (_I_SENSOR_STEP, _I_WIND_STEP,
                                                        _I_WIND_CALLS))
    ac._observed, ac._wow = bool(ints[_I_OBSERVED]), None
    ac.time = float(flts[_F_TIME])
    watch._all_touched = bool(ints[_I_ALL_TOUCHED])
    watch._any_touched = bool(ints[_I_ANY_TOUCHED])
    watch._n_stopped = int(ints[_I_N_STOPPED])
    ap._n_flaring = int(ints[_I_N_FLARING])
    if adaptive:
        ap.inner.rls.n_updates = int(ints[_I_RLS_UPDATES])
    if has_rec:
        rec.n = int(ints[_I_PERIODS])
    c["wind"][:] = w.ned
    if code == BAD_COMMAND:
        ac.step(ap.commands)  # raises the object path's error for these commands
    elif code == BAD_STATE:
        ac._raise_nonfinite()
    return int(ints[_I_PERIODS]) - start
