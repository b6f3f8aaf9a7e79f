"""N JSBSim instances behind the step-by-step interface of :class:`aimc.uav.Aircraft`.

:class:`JSBSimFleet` is what :func:`aimc.autoland.fly` flies when ``engine="jsbsim"``: one
``jsbsim.FGFDMExec`` per member, each stepping the same dt, read back after every step into the
17-number state of :mod:`aimc.uav.dynamics` (north and east from JSBSim's latitude and
longitude about the aim point at (0°, 0°), the height of the centre of gravity above the
terrain, the ground-relative body velocity, the attitude, the body rates, the surfaces'
deflections through the command mapping of :mod:`aimc.jsbsim.model` and the throttle), so the
autopilot, the sensors and the touchdown watch do not know which engine flies.

* ``reset(state)`` places each member with JSBSim's initial conditions (position, heading,
  roll, airspeed and flight-path angle from the state's velocity less the mean wind), trims it
  there with JSBSim's own trim (``do_trim(1)``, which trims in still air) and starts it again
  moving with the mean wind, so a landing starts in steady flight on JSBSim's model rather
  than on ours;
* ``step(commands)`` maps the six commands (elevator, aileron, rudder in rad, throttle 0–1,
  brake 0–1, nose-wheel steering in rad) to JSBSim's normalised ones and runs one step. A
  surface whose actuator has hysteresis (:class:`~aimc.jsbsim.model.SurfaceMap`) is commanded
  through the backlash inverse: half the width is added in the direction the command last
  moved, so the hysteresis's output, which lags its input by that half width, is the
  deflection commanded;
* the wind is the steady mean wind (``atmosphere/wind-*-fps``) plus JSBSim's own MIL-F-8785C
  turbulence (``atmosphere/turb-type`` 3, Dryden, with ``windspeed_at_20ft_AGL`` = W20 of the
  level: 15, 30, 45 kt and the probability-of-exceedance curves 3, 4 and 6, the 10⁻², 10⁻³ and
  10⁻⁵ of the specification); member i's JSBSim random seed is its seed (``simulation/
  randomseed``), so a member's gusts depend on its seed only. ``wind.gust`` is the turbulence
  in body axes, read back from ``atmosphere/total-wind-*-fps``;
* weight on wheels is JSBSim's ``gear/unit[i]/WOW`` of the three wheels; the wheel and tail
  heights are computed from the state and the contact points as for our model;
* the sensors are :class:`aimc.uav.sensors.Sensors` of a parameter file's ``[sensors]`` (the
  model's ``sensor_params``), and the sensor faults of :mod:`aimc.uav.faults` apply; faults that
  change the airframe do not (they change our model's parameters, which JSBSim does not read)
  and are refused.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from ..uav.aircraft import Readings
from ..uav.dynamics import (
    C_AILERON,
    C_BRAKE,
    C_ELEVATOR,
    C_NOSE_STEER,
    C_RUDDER,
    C_THROTTLE,
    N_CMD,
    N_STATE,
    X_AILERON,
    X_ELEVATOR,
    X_P,
    X_PD,
    X_PE,
    X_PN,
    X_Q,
    X_Q0,
    X_Q3,
    X_R,
    X_RUDDER,
    X_THROTTLE,
    X_U,
    X_V,
    X_W,
    dcm,
    euler_to_quaternion,
    quaternion_to_euler,
    rotation_matrices,
)
from ..uav.faults import FaultSchedule, SensorFault
from ..uav.params import N_PARAMS
from ..uav.pitch_gain import pitch_rate_gain
from ..uav.sensors import N_SIGNALS, Sensors, true_signals
from ..uav.wind import DT_RANGE, KT, Wind, member_seeds
from .model import COMMANDS, FT, do_trim, quiet

#: JSBSim's MIL-F-8785C probability-of-exceedance curve of each turbulence level.
SEVERITY = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
W20_KT = {"none": 0.0, "light": 15.0, "moderate": 30.0, "severe": 45.0}
_READ = ("velocities/u-fps", "velocities/v-fps", "velocities/w-fps", "attitude/phi-rad",
         "attitude/theta-rad", "attitude/psi-rad", "velocities/p-rad_sec",
         "velocities/q-rad_sec", "velocities/r-rad_sec", "position/lat-geod-rad",
         "position/long-gc-rad", "position/h-agl-ft", "velocities/vt-fps",
         "velocities/u-aero-fps", "velocities/v-aero-fps", "velocities/w-aero-fps",
         "atmosphere/total-wind-north-fps", "atmosphere/total-wind-east-fps",
         "atmosphere/total-wind-down-fps")


class JSBSimFleet(Readings):
    """N JSBSim aircraft flying the same model (the module docstring).

    Parameters
    ----------
    model : JSBSimModel
        The aircraft.
    batch : int, default 1
    dt : float, default 0.01
        JSBSim's step (s).
    wind : Wind, optional
        Mean wind (one for all or one per member), turbulence level and seeds; its shear is
        not flown (JSBSim's turbulence has its own height profile). Default calm.
    seed : int or sequence of int
        Sensor noise seeds (as :class:`aimc.uav.Aircraft`).
    sensors : bool, default True
    faults : list of SensorFault, optional
    """

    def __init__(self, model, *, batch: int = 1, dt: float = 0.01, wind: Wind | None = None,
                 seed=0, sensors: bool = True, faults=None):
        self.model = model
        self.batch = _checks.integer("batch", batch, minimum=1)
        self.dt = _checks.in_range("dt", dt, *DT_RANGE)
        wind = Wind() if wind is None else wind
        if not isinstance(wind, Wind):
            raise TypeError(f"wind must be a Wind; got {type(wind).__name__}")
        self.faults = FaultSchedule(faults, self.batch, self.dt)
        airframe_faults = [f.spec for f in self.faults.faults if not isinstance(f, SensorFault)]
        if airframe_faults:
            raise ValueError(f"faults: the jsbsim engine flies sensor faults only (gyro-bias, "
                             f"gyro-dropout, altimeter-bias, altimeter-dropout); "
                             f"{', '.join(airframe_faults)} change our flight model's "
                             f"parameters, which JSBSim does not read")
        self._P_dummy = np.zeros((self.batch, N_PARAMS))
        self.wind = wind.for_batch(self.batch, self.dt)
        self._wind_seeds = member_seeds(wind.seed, self.batch)
        self.sensors = Sensors(model.sensor_params, seed=seed, enabled=sensors,
                               batch=self.batch)
        self._fdms = [model.new_fdm(self.dt) for _ in range(self.batch)]
        self._maps = [model.surfaces[s] for s in ("elevator", "aileron", "rudder")]
        self._points = np.asarray(model.airframe.points)
        self._P_own = None if model.params is None else model.params.vector()
        self._held = None  # the last commands and their JSBSim values
        self._direction = np.zeros((3, self.batch))  # last move of each surface command
        self._last = np.zeros((3, self.batch))
        self.X = np.zeros((self.batch, N_STATE))
        self._R = np.zeros((self.batch, 3, 3))
        self._radii = model.radii
        self._throttle_property = ("aimc/throttle" if model.has_property("aimc/throttle")
                                   else "fcs/throttle-pos-norm")
        self._air = np.zeros((self.batch, 4))  # airspeed, u, v, w relative to the air (m/s)
        self._wow = np.zeros(self.batch, dtype=bool)
        self._true = np.zeros((self.batch, N_SIGNALS))
        self.time = 0.0

    # -- placing and stepping ---------------------------------------------------------------
    def reset(self, state) -> None:
        """Place and trim the members (``state`` (17,) for all or (N, 17)): JSBSim's initial
        condition at the state's position, heading, airspeed relative to the mean wind and
        flight-path angle, its full trim there (in still air), then the trimmed member moving
        with the mean wind.

        Raises
        ------
        ValueError
            For a state of the wrong shape or not finite, or where JSBSim cannot trim.
        """
        state = _checks.finite_array("state", state)
        if state.shape not in ((N_STATE,), (self.batch, N_STATE)):
            raise ValueError(f"state must have shape ({N_STATE},) or ({self.batch}, {N_STATE}); "
                             f"got {state.shape}")
        X = np.array(np.broadcast_to(state, (self.batch, N_STATE)), dtype=float)
        self.wind.reset()
        mean = self.wind.ned
        turb = self.wind.turbulence
        for k, fdm in enumerate(self._fdms):
            R = rotation_matrices(X[k, X_Q0: X_Q3 + 1])
            v_air = R @ X[k, X_U: X_W + 1] - mean[k]  # NED velocity relative to the air
            va = float(np.linalg.norm(v_air))
            gamma = -math.asin(max(-1.0, min(1.0, v_air[2] / va)))
            phi, _, psi = quaternion_to_euler(X[k, X_Q0: X_Q3 + 1])
            fdm["simulation/randomseed"] = int(self._wind_seeds[k] % (2**31 - 1))
            fdm["ic/lat-geod-rad"] = X[k, X_PN] / self._radii[0]
            fdm["ic/long-gc-rad"] = X[k, X_PE] / self._radii[1]
            fdm["ic/terrain-elevation-ft"] = 0.0
            fdm["ic/h-agl-ft"] = -X[k, X_PD] / FT
            fdm["ic/vt-fps"] = va / FT
            fdm["ic/gamma-deg"] = math.degrees(gamma)
            fdm["ic/psi-true-deg"] = math.degrees(psi) % 360.0
            fdm["ic/phi-deg"] = math.degrees(phi)
            fdm["ic/beta-deg"] = 0.0
            for name, value in self.model.initial_controls(X[k]).items():
                fdm[name] = value
            for trim_cmd in ("pitch", "roll", "yaw"):
                fdm[f"fcs/{trim_cmd}-trim-cmd-norm"] = 0.0
            fdm["propulsion/set-running"] = -1
            with quiet():
                fdm.run_ic()
            do_trim(fdm, f"state: JSBSim cannot trim {self.model.model} at member {k}'s start "
                         f"({va:.4g} m/s through the air, height {-X[k, X_PD]:.4g} m)")
            # the trim's controls become the commands; the trimmed air-relative state starts
            # again moving with the wind (JSBSim trims in still air, and its initial
            # condition's wind does not hold): the ground-relative body velocity is the
            # trimmed one plus the wind, in body axes
            self._fold_trim(fdm)
            self._move_with_the_wind(fdm, mean[k])
            for axis, w in zip(("north", "east", "down"), mean[k], strict=True):
                fdm[f"atmosphere/wind-{axis}-fps"] = w / FT
            fdm["atmosphere/turb-type"] = 3 if turb != "none" else 0
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = (
                W20_KT[turb] * KT / FT)
            fdm["atmosphere/turbulence/milspec/severity"] = SEVERITY[turb]
        self.time = 0.0
        self._last[:] = X[:, [X_ELEVATOR, X_AILERON, X_RUDDER]].T
        self._direction[:] = 0.0
        self._held = None
        self.faults.reset()
        self.sensors.reset()
        self._read()
        self.faults.check(0.0, self.height, self._P_dummy)

    @staticmethod
    def _move_with_the_wind(fdm, wind: np.ndarray) -> None:
        """Re-initialise ``fdm`` at its trimmed attitude, position and air-relative velocity,
        with the ground-relative velocity that the mean ``wind`` (NED m/s) adds."""
        if not np.any(wind):
            return
        phi, theta, psi = (fdm[f"attitude/{a}-rad"] for a in ("phi", "theta", "psi"))
        lat, lon, agl = (fdm[p] for p in ("position/lat-geod-rad", "position/long-gc-rad",
                                          "position/h-agl-ft"))
        uvw = np.array([fdm[f"velocities/{c}-fps"] for c in "uvw"])
        R = np.reshape(dcm(*euler_to_quaternion(phi, theta, psi)), (3, 3))
        ground = R.T @ (R @ uvw + np.asarray(wind) / FT)
        fdm["ic/lat-geod-rad"], fdm["ic/long-gc-rad"], fdm["ic/h-agl-ft"] = lat, lon, agl
        fdm["ic/phi-rad"], fdm["ic/theta-rad"], fdm["ic/psi-true-rad"] = phi, theta, psi
        fdm["ic/u-fps"], fdm["ic/v-fps"], fdm["ic/w-fps"] = (float(x) for x in ground)
        for rate in ("p", "q", "r"):
            fdm[f"ic/{rate}-rad_sec"] = 0.0
        with quiet():
            fdm.run_ic()

    def _fold_trim(self, fdm) -> None:
        """Move the trim's pitch, roll and yaw trim commands into the primary commands (which
        the autopilot will command), so the surfaces stay where the trim put them."""
        for axis, cmd in (("pitch", "fcs/elevator-cmd-norm"), ("roll", "fcs/aileron-cmd-norm"),
                          ("yaw", "fcs/rudder-cmd-norm")):
            t = fdm[f"fcs/{axis}-trim-cmd-norm"]
            if t != 0.0:
                fdm[cmd] = max(-1.0, min(1.0, fdm[cmd] + t))
                fdm[f"fcs/{axis}-trim-cmd-norm"] = 0.0

    def step(self, commands) -> None:
        """Advance dt with ``commands`` (6,) or (N, 6) (the columns of
        :class:`aimc.uav.Aircraft.step`); finite commands beyond a stop saturate there.

        Raises
        ------
        ValueError
            For commands of the wrong shape or not finite.
        FloatingPointError
            If JSBSim's state turns non-finite.
        """
        C = np.asarray(commands, dtype=float)
        if C.shape == (N_CMD,):
            C = np.broadcast_to(C, (self.batch, N_CMD))
        if C.shape != (self.batch, N_CMD):
            raise ValueError(f"commands must have shape ({N_CMD},) or ({self.batch}, {N_CMD}); "
                             f"got {C.shape}")
        if not np.isfinite(C).all():
            k, j = (int(i) for i in np.argwhere(~np.isfinite(C))[0])
            raise ValueError(f"commands must be finite; batch member {k}, column {j} is "
                             f"{C[k, j]}")
        if self._held is None or not np.array_equal(C, self._held[0]):
            # mapped once per new command: the autopilot holds its commands over the steps of
            # a control period (and the backlash inverse sees no move while they are held)
            norms = [m.to_norm(self._backlash_inverse(i, m, np.clip(C[:, col], m.lo, m.hi)),
                               within_stops=False) for i, (m, col) in
                     enumerate(zip(self._maps, (C_ELEVATOR, C_AILERON, C_RUDDER), strict=True))]
            brake = np.clip(C[:, C_BRAKE], 0.0, 1.0)
            values = np.column_stack(
                [*norms, np.clip(C[:, C_THROTTLE], 0.0, 1.0), brake, brake,
                 np.clip(C[:, C_NOSE_STEER] / self.model.steer_limit, -1.0, 1.0)]).tolist()
            self._held = (C.copy(), values)
        for fdm, row in zip(self._fdms, self._held[1], strict=True):
            for name, value in zip(COMMANDS, row, strict=True):
                fdm[name] = value
            fdm.run()
        self.time += self.dt
        self._read()
        if not np.isfinite(self.X).all():
            member = int(np.argwhere(~np.isfinite(self.X))[0, 0])
            raise FloatingPointError(f"JSBSim's state became non-finite at t = "
                                     f"{self.time:.3f} s: batch member {member}")
        self.faults.check(self.time, self.height, self._P_dummy)

    def _backlash_inverse(self, i: int, surface, deflection: np.ndarray) -> np.ndarray:
        """The command of surface i that puts its hysteresis's output at ``deflection`` (within
        the stops): half the width beyond it in the direction it last moved, which may lie
        past a stop (the actuator's clip then holds the surface on it)."""
        if surface.hysteresis == 0.0:
            return deflection
        moved = deflection - self._last[i]
        self._direction[i] = np.where(moved > 0.0, 1.0, np.where(moved < 0.0, -1.0,
                                                                   self._direction[i]))
        self._last[i] = deflection
        return deflection + 0.5 * surface.hysteresis * self._direction[i]

    def _read(self) -> None:
        """The 17-number states, air data, gusts and weight on wheels from JSBSim (member by
        member in scalar arithmetic: JSBSim is stepped one member at a time anyway)."""
        X, R, air, gust, mean = self.X, self._R, self._air, self.wind.gust, self.wind.ned
        positions = [m.position for m in self._maps]
        throttle = self._throttle_property
        for k, fdm in enumerate(self._fdms):
            (u, v, w, phi, theta, psi, p, q, r, lat, lon, agl, vt, ua, va, wa, wn, we,
             wd) = [fdm[name] for name in _READ]
            X[k, X_PN] = lat * self._radii[0]
            X[k, X_PE] = lon * self._radii[1]
            X[k, X_PD] = -agl * FT
            X[k, X_U], X[k, X_V], X[k, X_W] = u * FT, v * FT, w * FT
            X[k, X_P], X[k, X_Q], X[k, X_R] = p, q, r
            X[k, X_ELEVATOR] = fdm[positions[0]]
            X[k, X_AILERON] = fdm[positions[1]]
            X[k, X_RUDDER] = fdm[positions[2]]
            X[k, X_THROTTLE] = fdm[throttle]
            cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
            ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
            cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
            q0 = cf * ct * cp + sf * st * sp
            q1 = sf * ct * cp - cf * st * sp
            q2 = cf * st * cp + sf * ct * sp
            q3 = cf * ct * sp - sf * st * cp
            X[k, X_Q0], X[k, X_Q0 + 1], X[k, X_Q0 + 2], X[k, X_Q3] = q0, q1, q2, q3
            Rk = dcm(q0, q1, q2, q3)
            R[k] = np.reshape(Rk, (3, 3))
            air[k] = vt * FT, ua * FT, va * FT, wa * FT
            dn, de, dd = wn * FT - mean[k, 0], we * FT - mean[k, 1], wd * FT - mean[k, 2]
            gust[k] = (Rk[0] * dn + Rk[3] * de + Rk[6] * dd, Rk[1] * dn + Rk[4] * de + Rk[7] * dd,
                       Rk[2] * dn + Rk[5] * de + Rk[8] * dd)
            self._wow[k] = (fdm["gear/unit[0]/WOW"] > 0.0 or fdm["gear/unit[1]/WOW"] > 0.0
                            or fdm["gear/unit[2]/WOW"] > 0.0)
        self._observed = False

    # -- what guidance and tests read (as aimc.uav.Aircraft) ----------------------------------
    @property
    def airspeed(self) -> np.ndarray:
        """|velocity relative to the air| (m/s)."""
        return self._air[:, 0].copy()

    @property
    def alpha(self) -> np.ndarray:
        """Angle of attack (rad)."""
        return np.arctan2(self._air[:, 3], self._air[:, 1])

    @property
    def weight_on_wheels(self) -> np.ndarray:
        """True where JSBSim has weight on one of the three wheels."""
        return self._wow.copy()

    def _point_heights(self, rows: slice) -> np.ndarray:
        z = self.X[:, None, X_PD] + np.einsum("kj,pj->kp", self._R[:, 2, :], self._points[rows])
        return -z

    @property
    def wheel_height(self) -> np.ndarray:
        """Height of the lowest wheel above the runway (m; negative when compressed)."""
        return np.min(self._point_heights(slice(0, 3)), axis=1)

    @property
    def tail_height(self) -> np.ndarray:
        """Height of the tail-strike point above the runway (m)."""
        return self._point_heights(slice(3, 4))[:, 0]

    @property
    def height(self) -> np.ndarray:
        """Height of the centre of gravity above the runway (m)."""
        return -self.X[:, X_PD]

    @property
    def signals(self) -> np.ndarray:
        """The noise-free sensor signals (N, len(SIGNALS))."""
        if not self._observed:
            true_signals(self.X, self._air[:, 0].copy(), self._true)
            self._observed = True
        return self._true

    @property
    def contact_points(self) -> np.ndarray:
        """(N, 4, 3) the nose, left main, right main and tail contact points (m, body axes)."""
        return np.broadcast_to(self._points, (self.batch, 4, 3)).copy()

    def pitch_gain(self, w: float) -> np.ndarray:
        """The aircraft's pitch-rate gain at ω = ``w``: that of our model of the parameter file
        an exported aircraft came from (:func:`~aimc.uav.pitch_gain.pitch_rate_gain`), nan for
        another JSBSim aircraft."""
        if self._P_own is None:
            return np.full(self.batch, np.nan)
        return pitch_rate_gain(self._P_own, self.airspeed, self.alpha, self.height, w)
