"""A batch of aircraft: state, wind, sensors and the fixed-step integrator together.

``Aircraft(params, batch=N, dt=0.01, wind=Wind(...))`` holds N aircraft; ``reset(state)`` places
them (a (17,) state for all, or (N, 17)), ``step(commands)`` advances
every one by dt with RK4 under the current wind and gusts, and the properties give what a
guidance law or a test needs.

``reset`` refuses a state outside the model's envelope, naming the member and the column: a
quaternion whose norm is not 1 (within 1e-6; a zero one is no attitude, and a far from unit one
is more likely a mistake, such as Euler angles in its place, than an attitude, so it is refused
rather than normalised), a speed above :data:`~aimc.uav.dynamics.MAX_SPEED`, a body rate above
:data:`~aimc.uav.dynamics.MAX_RATE`, the centre of gravity below the runway or above the
modelled atmosphere, a surface beyond its limit, a throttle outside [0, 1]. The contact points
(the wheels and the tail) may start below the runway: their springs push them out, as they do
after a hard touchdown, so only the centre of gravity is held above it. ``step`` refuses
non-finite commands; finite ones beyond a limit saturate there, as the actuators do. The
constructor refuses a step too long for the fastest lags and gear modes (:func:`fastest_modes`).
A state that turns non-finite all the same (an aerodynamic mode too fast for the step, say)
stops the run with a ``FloatingPointError`` naming the time, the member and the state.

Each member flies with its own parameter vector, the rows of :attr:`Aircraft.P`: all the
parameter file's at reset, changed in flight by the ``faults`` (:mod:`aimc.uav.faults`), which
the aircraft trigger member by member on their own time and height, after every step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import _checks
from .._jit import atan2
from .atmosphere import H_TOP
from .dynamics import (
    MAX_RATE,
    MAX_SPEED,
    N_CMD,
    N_OBS,
    N_STATE,
    O_AIRSPEED,
    O_TAIL_HEIGHT,
    O_U_AIR,
    O_V_AIR,
    O_W_AIR,
    O_WHEEL_HEIGHT,
    O_WOW,
    RK4,
    X_AILERON,
    X_ELEVATOR,
    X_P,
    X_PD,
    X_R,
    X_RUDDER,
    X_THROTTLE,
    X_U,
    X_W,
    check_quaternions,
    observe_kernel,
)
from .faults import FaultSchedule
from .params import P_GEAR, P_LIM, AircraftParams, as_params
from .pitch_gain import pitch_rate_gain
from .sensors import N_SIGNALS, S_PHI, S_PSI, S_VD, S_VN, Sensors, true_signals
from .wind import DT_RANGE, Wind

STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r",
               "elevator", "aileron", "rudder", "throttle")
COMMAND_NAMES = ("elevator", "aileron", "rudder", "throttle", "brake", "nose_steer")
#: Tolerance on the norm of a state's quaternion.
QUATERNION_TOLERANCE = 1e-6
#: A step times the rate of the fastest mode must stay below this (RK4 is stable for
#: |λ| dt up to 2.78 on the negative real axis and 2.83 on the imaginary one).
LAG_STEPS = 2.5


class Readings:
    """What an engine's batch of aircraft gives from its noise-free ``signals`` (N,
    len(SIGNALS)), ``sensors``, ``faults`` and ``time``: the attitude, the ground velocity and
    one sample of the sensors. Shared by :class:`Aircraft` and
    :class:`aimc.jsbsim.fleet.JSBSimFleet`."""

    @property
    def euler(self) -> np.ndarray:
        """Roll, pitch, yaw (rad), shape (N, 3)."""
        return self.signals[:, S_PHI: S_PSI + 1].copy()

    @property
    def velocity_ned(self) -> np.ndarray:
        """Ground-relative velocity in NED (m/s), shape (N, 3)."""
        return self.signals[:, S_VN: S_VD + 1].copy()

    def measure(self) -> dict[str, np.ndarray]:
        """One sample of the sensors (:mod:`aimc.uav.sensors`), with the sensor faults that
        have triggered."""
        m = self.sensors.sample(self.signals)  # the state was checked by reset and step
        self.faults.measure(m, self.time)
        return m


class Aircraft(Readings):
    """N aircraft flying in one wind field (each with its own turbulence and sensor noise).

    Parameters
    ----------
    params : AircraftParams, optional
        Default: the paper's UAV (:func:`~aimc.uav.load_params`).
    batch : int, default 1
        Number of aircraft; arrays have a leading axis of this length (a single aircraft is a
        batch of one).
    dt : float, default 0.01
        Integration step (s), in [1e-6, 1] and short enough for RK4 to stay stable on the
        fastest modes of the parameter file (:func:`fastest_modes`): dt |λ| < 2.5.
    wind : Wind, optional
        The wind field: the aircraft take its settings (mean, turbulence, shear, seed, rate)
        and fly in a Wind of their own built from them for their batch and dt
        (:meth:`Wind.for_batch`, the attribute ``wind``), which they step and reset; the
        Wind passed in is left as it is. Default: calm air.
    seed : int or sequence of int, default 0
        Seed of the sensor noise (member i uses seed + i, or ``seed[i]`` given one per member).
    sensors : bool, default True
        Whether measurements carry the parameter file's noise and bias.
    faults : list of Fault, optional
        In-flight faults (:mod:`aimc.uav.faults`); ``faults.triggered_at`` says when each
        member met each trigger. A mass change must leave at least a tenth of the mass.

    Attributes
    ----------
    P : numpy.ndarray
        (N, N_PARAMS) the parameter vector of each member (:meth:`AircraftParams.vector`), the
        parameter file's at reset and changed by the faults; the flight model reads it every
        step.
    """

    def __init__(self, params: AircraftParams | None = None, *, batch: int = 1,
                 dt: float = 0.01, wind: Wind | None = None, seed: int = 0,
                 sensors: bool = True, faults=None):
        self.params = as_params(params)
        self.batch = _checks.integer("batch", batch, minimum=1)
        self.dt = _checks.in_range("dt", dt, *DT_RANGE)
        self.faults = FaultSchedule(faults, self.batch, self.dt)
        mass = self.params.mass
        lightest = self.faults.mass_factor(mass)  # within MASS_FRACTIONS, or a ValueError
        for rate, what in fastest_modes(self.params):
            if "gear" in what:  # a lighter aircraft bounces faster on the same springs
                rate = rate / lightest
                what += (f" after the mass change to {lightest * mass:.6g} kg"
                         if lightest < 1.0 else "")
            if self.dt * rate >= LAG_STEPS:
                raise ValueError(f"dt = {self.dt:g} s is too long for {what}: RK4 needs dt "
                                 f"below {LAG_STEPS:g}/{rate:.4g} = {LAG_STEPS / rate:.3g} s")
        if wind is None:
            wind = Wind()
        elif not isinstance(wind, Wind):
            raise TypeError(f"wind must be a Wind; got {type(wind).__name__}")
        self.wind = wind.for_batch(self.batch, self.dt)
        _checks.boolean("sensors", sensors)
        self.sensors = Sensors(self.params, seed=seed, enabled=sensors, batch=self.batch)
        self._P0 = self.params.vector()
        self.P = np.tile(self._P0, (self.batch, 1))
        self._rk4 = RK4(self.batch)
        self._cmd_shape = (self.batch, N_CMD)
        self._obs = np.zeros((self.batch, N_OBS))
        self._observe_kernel = observe_kernel.pick(self.batch)
        self._true = np.zeros((self.batch, N_SIGNALS))
        self._wow = None  # weight on wheels of the current state, computed when first asked
        self.X = np.zeros((self.batch, N_STATE))
        self.time = 0.0
        self._observed = False

    def reset(self, state) -> None:
        """Place the aircraft (``state`` of shape (17,), all alike, or (N, 17)), restart the
        clock, the wind and the sensors.

        Raises
        ------
        ValueError
            For a state of the wrong shape, non-finite or outside the envelope of the module
            docstring (the message names the member, the column and the range).
        """
        state = _checks.finite_array("state", state)
        if state.shape not in ((N_STATE,), (self.batch, N_STATE)):
            raise ValueError(f"state must have shape ({N_STATE},) or ({self.batch}, {N_STATE}); "
                             f"got {state.shape}")
        X = np.array(np.broadcast_to(state, (self.batch, N_STATE)), dtype=float)
        self._check_envelope(X)
        self.X = X
        self.time = 0.0
        self.P[:] = self._P0
        self.faults.reset()
        self.faults.check(0.0, self.height, self.P)
        self.wind.reset()
        self.sensors.reset()
        self._observe()

    def _check_envelope(self, X: np.ndarray) -> None:
        check_quaternions("state", X, QUATERNION_TOLERANCE)
        with np.errstate(over="ignore"):  # a speed of 1e200 is refused, not warned about
            speed = np.sqrt(np.sum(X[:, X_U: X_W + 1] ** 2, axis=1))
        _refuse(speed > MAX_SPEED, speed, "the speed |(u, v, w)|",
                f"at most {MAX_SPEED:g} m/s (the aerodynamics are incompressible)")
        rates = X[:, X_P: X_R + 1]
        _refuse(np.any(np.abs(rates) > MAX_RATE, axis=1), np.max(np.abs(rates), axis=1),
                "a body rate p, q or r", f"at most {MAX_RATE:g} rad/s in magnitude")
        height = -X[:, X_PD]
        _refuse((height < 0.0) | (height > H_TOP), height, "the height -pd",
                f"in [0, {H_TOP:g}] m (the centre of gravity above the runway, inside the "
                f"modelled atmosphere)")
        limits = self._P0[P_LIM: P_LIM + 3] * (1.0 + 1e-9)
        for col, name, lim in zip((X_ELEVATOR, X_AILERON, X_RUDDER), STATE_NAMES[13:16], limits,
                                  strict=True):
            _refuse(np.abs(X[:, col]) > lim, X[:, col], f"the {name} deflection",
                    f"within its limit ±{lim:.6g} rad ([surfaces] {name}_limit_deg)")
        thr = X[:, X_THROTTLE]
        _refuse((thr < 0.0) | (thr > 1.0), thr, "the throttle", "in [0, 1]")

    def _observe(self) -> None:
        self._observed = False
        self._wow = None
        self._observe_kernel(self.X, self.wind.ned, self.wind.gust, self.P, self._obs)

    def step(self, commands) -> None:
        """Advance dt with ``commands`` (6,) for all or (N, 6), the columns ``C_*`` of
        :mod:`~aimc.uav.dynamics`: elevator, aileron, rudder (rad), throttle (0–1), brake
        (0–1), nose-wheel steering (rad). Finite commands beyond their limits saturate.

        Raises
        ------
        ValueError
            For commands of the wrong shape or not finite (naming the member and column).
        FloatingPointError
            If a state turns non-finite all the same.
        """
        C = commands
        if not (type(C) is np.ndarray and C.dtype == np.float64 and C.shape == self._cmd_shape
                and C.flags.c_contiguous and _finite(C)):  # else convert, check and say why
            C = self._checked_commands(commands)
        self.wind.advance(self.height, self._obs[:, O_AIRSPEED])
        self._rk4.step(self.X, C, self.wind.ned, self.wind.gust, self.P, self.dt)
        self.time += self.dt
        if not _finite(self.X):
            self._raise_nonfinite()
        self.faults.check(self.time, self.height, self.P)
        self._observe()

    def _raise_nonfinite(self) -> None:
        """The FloatingPointError of a state that the step made non-finite."""
        bad = np.argwhere(~np.isfinite(self.X))
        member, col = int(bad[0, 0]), int(bad[0, 1])
        raise FloatingPointError(
            f"aircraft state became non-finite at t = {self.time:.3f} s: batch member "
            f"{member}, state {STATE_NAMES[col]!r} (members affected: "
            f"{sorted(set(bad[:, 0].tolist()))[:10]})")

    def _checked_commands(self, commands) -> np.ndarray:
        """``commands`` as the (N, 6) C-contiguous float array :meth:`step` integrates, or the
        error that names what is wrong."""
        try:
            C = np.asarray(commands, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"commands must be an array of real numbers; got "
                            f"{commands!r}") from None
        if C.shape == (N_CMD,):
            C = np.broadcast_to(C, (self.batch, N_CMD))
        if C.shape != (self.batch, N_CMD):
            raise ValueError(f"commands must have shape ({N_CMD},) or ({self.batch}, {N_CMD}), "
                             f"the columns {', '.join(COMMAND_NAMES)}; got {C.shape}")
        if not np.isfinite(C).all():  # ndarray.all: cheaper than np.all here
            k, j = (int(i) for i in np.argwhere(~np.isfinite(C))[0])
            raise ValueError(f"commands must be finite; batch member {k}, column "
                             f"{COMMAND_NAMES[j]!r} is {C[k, j]}")
        return np.ascontiguousarray(C)

    # -- what guidance and tests read ----------------------------------------------------------
    @property
    def airspeed(self) -> np.ndarray:
        """|velocity relative to the air| (m/s)."""
        return self._obs[:, O_AIRSPEED].copy()

    @property
    def alpha(self) -> np.ndarray:
        """Angle of attack (rad)."""
        return atan2(self._obs[:, O_W_AIR], self._obs[:, O_U_AIR])

    @property
    def beta(self) -> np.ndarray:
        """Sideslip (rad)."""
        va = np.maximum(self._obs[:, O_AIRSPEED], 1e-12)
        return np.arcsin(np.clip(self._obs[:, O_V_AIR] / va, -1.0, 1.0))

    @property
    def weight_on_wheels(self) -> np.ndarray:
        """True where a wheel touches the ground."""
        if self._wow is None:  # asked several times a control period: computed once a step
            self._wow = self._obs[:, O_WOW] > 0.0
        return self._wow.copy()

    @property
    def wheel_height(self) -> np.ndarray:
        """Height of the lowest wheel above the runway (m; negative when compressed)."""
        return self._obs[:, O_WHEEL_HEIGHT].copy()

    @property
    def tail_height(self) -> np.ndarray:
        """Height of the tail-strike point (``[gear] tail``) above the runway (m; negative
        when the skid is pressed into it). Not a wheel: its contact is not weight on wheels."""
        return self._obs[:, O_TAIL_HEIGHT].copy()

    @property
    def height(self) -> np.ndarray:
        """Height of the centre of gravity above the runway (m)."""
        return -self.X[:, X_PD]

    @property
    def signals(self) -> np.ndarray:
        """The noise-free sensor signals (N, len(SIGNALS)) of the current state, the columns
        ``S_*`` of :mod:`~aimc.uav.sensors`."""
        if not self._observed:
            true_signals(self.X, self._obs[:, O_AIRSPEED], self._true)
            self._observed = True
        return self._true


    @property
    def contact_points(self) -> np.ndarray:
        """(N, 4, 3) the nose, left main, right main and tail contact points of each member
        in body axes from its centre of gravity (m; a centre-of-gravity fault moves them)."""
        return self.P[:, P_GEAR: P_GEAR + 12].reshape(self.batch, 4, 3).copy()

    def pitch_gain(self, w: float) -> np.ndarray:
        """Each member's pitch-rate gain at ω = ``w`` (rad/s) at its current airspeed, angle of
        attack, height and faults (:func:`~aimc.uav.pitch_gain.pitch_rate_gain`; nan below
        0.5 m/s of airspeed)."""
        return pitch_rate_gain(self.P, self.airspeed, self.alpha, self.height, w)


@njit(cache=True)
def _finite(a) -> bool:
    """Whether every entry of the 2-D array ``a`` is finite (one pass, no temporary)."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not math.isfinite(a[i, j]):
                return False
    return True


def _refuse(bad: np.ndarray, value: np.ndarray, what: str, allowed: str) -> None:
    """A ValueError naming ``state``, the first member where ``bad`` holds and its value."""
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"state: {what} of member {k} is {value[k]:.6g}; it must be {allowed}")


def fastest_modes(params: AircraftParams) -> list[tuple[float, str]]:
    """The rates |λ| (1/s) of the aircraft's fastest fixed modes, each with the keys it comes
    from: the lag 1/τ of each surface and of the engine, and for the landing gear (when it is
    switched on) the bounce, pitch and roll of the aircraft on its struts, ω + c/m with
    ω² = Σk/m (heave), Σk x²/Iyy (pitch), Σk y²/Ixx (roll) and c/m the damping's rate alike,
    standing on its three wheels and then on its mains and tail skid (the main gear's spring
    and damper at ``[gear] tail``)."""
    out = [(1.0 / params["surfaces"][f"{s}_tau"], f"[surfaces] {s}_tau = "
            f"{params['surfaces'][f'{s}_tau']:g} s") for s in ("elevator", "aileron", "rudder")]
    tau = params["propulsion"]["throttle_tau"]
    out.append((1.0 / tau, f"[propulsion] throttle_tau = {tau:g} s"))
    if params.switches["gear"]:
        g = params["gear"]
        mains = [(np.array(g["left_main"]), g["main_stiffness"], g["main_damping"]),
                 (np.array(g["right_main"]), g["main_stiffness"], g["main_damping"])]
        stances = {  # the legs on the ground, and the keys they come from
            "on its struts": ([(np.array(g["nose"]), g["nose_stiffness"], g["nose_damping"]),
                               *mains], "main_stiffness, main_damping, nose_stiffness, "
                                        "nose_damping and the wheel positions"),
            "on its main wheels and tail skid": (
                [*mains, (np.array(g["tail"]), g["main_stiffness"], g["main_damping"])],
                "main_stiffness, main_damping, left_main, right_main and tail")}
        modes = {"heave": (params.mass, None), "pitch": (params.inertia[1, 1], 0),
                 "roll": (params.inertia[0, 0], 1)}  # (inertia, axis of the lever arm)
        for stance, (legs, keys) in stances.items():
            for mode, (m, axis) in modes.items():
                arm2 = [1.0 if axis is None else r[axis] ** 2 for r, _, _ in legs]
                k = sum(a * kk for a, (_, kk, _) in zip(arm2, legs, strict=True)) / m
                c = sum(a * cc for a, (_, _, cc) in zip(arm2, legs, strict=True)) / m
                out.append((math.sqrt(k) + c, f"the landing gear's {mode} {stance} "
                            f"({math.sqrt(k):.4g} rad/s, damped at {c:.4g} 1/s: [gear] {keys}, "
                            f"with the [mass] section)"))
    return out
