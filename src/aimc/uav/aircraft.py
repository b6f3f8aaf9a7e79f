"""A batch of aircraft: state, wind, sensors and the fixed-step integrator together.

``Aircraft(params, batch=N, dt=0.01, wind=Wind(...))`` holds N aircraft; ``reset(state)`` places
them (a (17,) state for all, or (N, 17)), ``step(commands)`` advances
every one by dt with RK4 under the current wind and gusts, and the properties give what a
guidance law or a test needs. A state that turns non-finite stops the run with an error naming
the time, the member and the state.
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from .dynamics import (
    N_CMD,
    N_OBS,
    N_STATE,
    O_AIRSPEED,
    O_U_AIR,
    O_V_AIR,
    O_W_AIR,
    O_WHEEL_HEIGHT,
    O_WOW,
    RK4,
    X_PD,
    observe_kernel,
)
from .params import AircraftParams, load_params
from .sensors import N_SIGNALS, S_PHI, S_PSI, S_VD, S_VN, Sensors, true_signals
from .wind import Wind

STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "q0", "q1", "q2", "q3", "p", "q", "r",
               "elevator", "aileron", "rudder", "throttle")
COMMAND_NAMES = ("elevator", "aileron", "rudder", "throttle", "brake", "nose_steer")


class Aircraft:
    """N aircraft flying in one wind field (each with its own turbulence and sensor noise).

    Parameters
    ----------
    params : AircraftParams, optional
        Default: the paper's UAV (:func:`~aimc.uav.load_params`).
    batch : int, default 1
        Number of aircraft; arrays have a leading axis of this length (a single aircraft is a
        batch of one).
    dt : float, default 0.01
        Integration step (s).
    wind : Wind, optional
        The wind field: the aircraft take its settings (mean, turbulence, shear, seed, rate)
        and fly in a Wind of their own built from them for their batch and dt
        (:meth:`Wind.for_batch`, the attribute ``wind``), which they step and reset; the
        Wind passed in is left as it is. Default: calm air.
    seed : int, default 0
        Seed of the sensor noise (member i uses seed + i).
    sensors : bool, default True
        Whether measurements carry the parameter file's noise and bias.
    """

    def __init__(self, params: AircraftParams | None = None, *, batch: int = 1,
                 dt: float = 0.01, wind: Wind | None = None, seed: int = 0,
                 sensors: bool = True):
        self.params = params or load_params()
        self.batch = _checks.integer("batch", batch, minimum=1)
        self.dt = _checks.positive("dt", dt)
        if wind is None:
            wind = Wind()
        elif not isinstance(wind, Wind):
            raise TypeError(f"wind must be a Wind; got {type(wind).__name__}")
        self.wind = wind.for_batch(self.batch, self.dt)
        self.sensors = Sensors(self.params, seed=seed, enabled=sensors, batch=self.batch)
        self._P = self.params.vector()
        self._rk4 = RK4(self.batch)
        self._obs = np.zeros((self.batch, N_OBS))
        self._observe_kernel = observe_kernel.pick(self.batch)
        self._true = np.zeros((self.batch, N_SIGNALS))
        self.X = np.zeros((self.batch, N_STATE))
        self.time = 0.0
        self._observed = False

    def reset(self, state) -> None:
        """Place the aircraft (``state`` of shape (17,), all alike, or (N, 17)), restart the
        clock, the wind and the sensors."""
        state = _checks.finite_array("state", state)
        if state.shape not in ((N_STATE,), (self.batch, N_STATE)):
            raise ValueError(f"state must have shape ({N_STATE},) or ({self.batch}, {N_STATE}); "
                             f"got {state.shape}")
        self.X = np.array(np.broadcast_to(state, (self.batch, N_STATE)), dtype=float)
        self.time = 0.0
        self.wind.reset()
        self.sensors.reset()
        self._observe()

    def _observe(self) -> None:
        self._observed = False
        self._observe_kernel(self.X, self.wind.ned, self.wind.gust, self._P, self._obs)

    def step(self, commands) -> None:
        """Advance dt with ``commands`` (6,) for all or (N, 6), the columns ``C_*`` of
        :mod:`~aimc.uav.dynamics`: elevator, aileron, rudder (rad), throttle (0–1), brake
        (0–1), nose-wheel steering (rad)."""
        C = np.asarray(commands, dtype=float)
        if C.shape == (N_CMD,):
            C = np.broadcast_to(C, (self.batch, N_CMD))
        if C.shape != (self.batch, N_CMD):
            raise ValueError(f"commands must have shape ({N_CMD},) or ({self.batch}, {N_CMD}), "
                             f"the columns {', '.join(COMMAND_NAMES)}; got {C.shape}")
        C = np.ascontiguousarray(C)
        self.wind.step(self.height, self._obs[:, O_AIRSPEED])
        self._rk4.step(self.X, C, self.wind.ned, self.wind.gust, self._P, self.dt)
        self.time += self.dt
        if not np.all(np.isfinite(self.X)):
            bad = np.argwhere(~np.isfinite(self.X))
            member, col = int(bad[0, 0]), int(bad[0, 1])
            raise FloatingPointError(
                f"aircraft state became non-finite at t = {self.time:.3f} s: batch member "
                f"{member}, state {STATE_NAMES[col]!r} (members affected: "
                f"{sorted(set(bad[:, 0].tolist()))[:10]})")
        self._observe()

    # -- what guidance and tests read ----------------------------------------------------------
    @property
    def airspeed(self) -> np.ndarray:
        """|velocity relative to the air| (m/s)."""
        return self._obs[:, O_AIRSPEED].copy()

    @property
    def alpha(self) -> np.ndarray:
        """Angle of attack (rad)."""
        return np.arctan2(self._obs[:, O_W_AIR], self._obs[:, O_U_AIR])

    @property
    def beta(self) -> np.ndarray:
        """Sideslip (rad)."""
        va = np.maximum(self._obs[:, O_AIRSPEED], 1e-12)
        return np.arcsin(np.clip(self._obs[:, O_V_AIR] / va, -1.0, 1.0))

    @property
    def weight_on_wheels(self) -> np.ndarray:
        """True where a wheel touches the ground."""
        return self._obs[:, O_WOW] > 0.0

    @property
    def wheel_height(self) -> np.ndarray:
        """Height of the lowest wheel above the runway (m; negative when compressed)."""
        return self._obs[:, O_WHEEL_HEIGHT].copy()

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
    def euler(self) -> np.ndarray:
        """Roll, pitch, yaw (rad), shape (N, 3)."""
        return self.signals[:, S_PHI: S_PSI + 1].copy()

    @property
    def velocity_ned(self) -> np.ndarray:
        """Ground-relative velocity in NED (m/s), shape (N, 3)."""
        return self.signals[:, S_VN: S_VD + 1].copy()

    def measure(self) -> dict[str, np.ndarray]:
        """One sample of the sensors (:mod:`aimc.uav.sensors`)."""
        return self.sensors.measure(self.signals)
