"""Check an exported aircraft (:func:`~aimc.jsbsim.export_jsbsim`) in JSBSim against our engine.

* :func:`load_exported` loads the exported aircraft into a ``jsbsim.FGFDMExec`` with the time
  step and integrators of the comparison;
* trims and linearisations are :class:`~aimc.jsbsim.JSBSimModel`'s (JSBSim's ``do_trim(1)``
  and ``FGLinearization`` in our variables and units), so that :func:`aimc.uav.modes` finds
  JSBSim's modes exactly as it finds ours;
* :func:`doublets` flies an elevator doublet (q, α) and an aileron doublet (p, φ) from trim in
  both engines and gives each signal's rms difference as a fraction of its rms;
* :func:`compare` puts the three side by side with our :func:`~aimc.uav.trim`,
  :func:`~aimc.uav.linearize` and :class:`~aimc.uav.Aircraft`.

Heights. Our model reads its height as geopotential (the ISA's); JSBSim's initial height
``ic/h-sl-ft`` is geometric, and its atmosphere converts it with the earth radius of the 1976
standard (:data:`aimc.uav.atmosphere.R_EARTH`). A height h of ours is given to JSBSim as the
geometric height r0 h/(r0 − h) whose geopotential height is h (4,002.5 m for 4,000 m,
:func:`~aimc.jsbsim.model.geometric_height`), so that both fly in the same air.

Time steps. Both engines take the same step ``dt`` with the commands held over it, and a command
given before a step acts within it in both (JSBSim's flight-control system runs before its
forces). JSBSim's integrators are set by :data:`~aimc.jsbsim.model.INTEGRATORS` (Adams–Bashforth
of 4th order for the rates and positions; its defaults, Euler for the rotational ones, double
the doublets' differences); ours is RK4. What remains of the doublets' differences (2–3 % of q
at dt = 0.01 s, halving with dt) is JSBSim's actuator: its trapezoidal lag averages the command
of the step with the one before and so lags ours by half a step (our model with its commands
half a step late agrees with JSBSim to 0.1 %). The actuators' lag coefficients are computed from
the time step when the aircraft loads, so :func:`load_exported` sets it before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np

from .. import _checks
from ..uav import Aircraft, TrimPoint, linearize, modes, trim
from ..uav.atmosphere import check_height
from ..uav.dynamics import C_AILERON, C_ELEVATOR, C_THROTTLE, N_CMD, X_P, X_Q
from ..uav.params import AircraftParams, as_params
from .model import JSBSimModel, load_fdm

#: The targets of the comparison: relative difference of trim values and of (ωn, ζ) and the
#: roll time constant, absolute difference of the spiral eigenvalue (1/s), rms difference of
#: a doublet's signal as a fraction of its rms.
TOLERANCES = {"trim": 0.02, "modes": 0.03, "spiral": 0.01, "doublet": 0.05}


def load_exported(directory, name: str = "uav200", dt: float = 0.01) -> jsbsim.FGFDMExec:
    """The exported aircraft ``directory/aircraft/NAME`` in a new JSBSim executive with time
    step ``dt`` (s) and the integrators of :data:`~aimc.jsbsim.model.INTEGRATORS`, its
    messages silenced (:func:`~aimc.jsbsim.model.load_fdm`).

    Raises
    ------
    ValueError
        If ``directory`` holds no aircraft ``name`` or JSBSim cannot load it, or for a ``dt``
        outside (0, 1] s.
    """
    dt = _checks.in_range("dt", dt, 0.0, 1.0, low_open=True)
    if not isinstance(name, str):
        raise TypeError(f"name must be a str; got {type(name).__name__}")
    path = Path(directory) / "aircraft" / name / f"{name}.xml"
    if not path.is_file():
        raise ValueError(f"directory {str(directory)!r} holds no aircraft {name!r} (no {path}); "
                         f"write it with export_jsbsim")
    return load_fdm(directory, name, dt)


def _condition(airspeed, gamma, altitude) -> tuple[float, float, float]:
    V = _checks.positive("airspeed", airspeed)
    gamma = _checks.in_range("gamma", gamma, -math.pi / 4, math.pi / 4)
    h = check_height("altitude", altitude)
    return V, gamma, h


@dataclass(frozen=True)
class Doublet:
    """One doublet flown in both engines.

    Attributes
    ----------
    surface : str
        ``"elevator"`` or ``"aileron"``.
    time : numpy.ndarray
        (n,) s, from the trim at 0.
    command : numpy.ndarray
        (n,) the doublet added to the trim command (rad) over the step that starts there.
    ours, jsbsim : dict of str to numpy.ndarray
        Each signal's departure from trim (n,) in rad or rad/s: ``q`` and ``alpha`` for the
        elevator, ``p`` and ``phi`` for the aileron.
    rms_fraction : dict of str to float
        rms(ours − jsbsim)/rms(ours) of each signal.
    """

    surface: str
    time: np.ndarray
    command: np.ndarray
    ours: dict
    jsbsim: dict
    rms_fraction: dict


def doublet_command(t, amplitude: float, start: float = 1.0, width: float = 1.0):
    """``amplitude`` over [start, start + width), −``amplitude`` over the next width, 0 else."""
    t = np.asarray(t, dtype=float)
    return np.where((t >= start) & (t < start + width), amplitude,
                    np.where((t >= start + width) & (t < start + 2 * width), -amplitude, 0.0))


def _fly_ours(params, point: TrimPoint, surface: str, command: np.ndarray, dt: float):
    ac = Aircraft(params, batch=1, dt=dt, sensors=False)
    ac.reset(point.state)
    n = command.size
    out = {k: np.zeros(n + 1) for k in ("q", "alpha", "p", "phi")}

    def record(i):
        out["q"][i], out["p"][i] = ac.X[0, X_Q], ac.X[0, X_P]
        out["alpha"][i], out["phi"][i] = ac.alpha[0], ac.euler[0, 0]

    record(0)
    C = np.zeros((1, N_CMD))
    C[0, C_ELEVATOR], C[0, C_THROTTLE] = point.elevator, point.throttle
    col = C_ELEVATOR if surface == "elevator" else C_AILERON
    base = C[0, col]
    for i in range(n):
        C[0, col] = base + command[i]
        ac.step(C)
        record(i + 1)
    return out


def _fly_jsbsim(fdm, params, surface: str, command: np.ndarray):
    """The doublet in ``fdm`` (at its trim): before each ``run()`` the command of the step."""
    limit = math.radians(params["surfaces"][f"{surface}_limit_deg"])
    prop = f"fcs/{surface}-cmd-norm"
    base = fdm[prop]
    n = command.size
    out = {k: np.zeros(n + 1) for k in ("q", "alpha", "p", "phi")}

    def record(i):
        out["q"][i], out["p"][i] = fdm["velocities/q-rad_sec"], fdm["velocities/p-rad_sec"]
        out["alpha"][i], out["phi"][i] = fdm["aero/alpha-rad"], fdm["attitude/phi-rad"]

    record(0)
    for i in range(n):
        fdm[prop] = base + command[i] / limit
        fdm.run()
        record(i + 1)
    return out


def doublets(params: AircraftParams, directory, airspeed: float, gamma: float = 0.0,
             altitude: float = 0.0, *, name: str = "uav200", dt: float = 0.01,
             duration: float = 10.0, amplitude_deg: float = 1.0) -> dict[str, Doublet]:
    """An elevator and an aileron doublet from trim, ``duration`` s each, flown in our
    :class:`~aimc.uav.Aircraft` (from our trim) and in JSBSim (from its trim), both with step
    ``dt`` (s): the surface at its trim plus ``amplitude_deg`` for 1 s from t = 1 s, minus it
    for the next second, the throttle held at trim. At the default 1° the rate limits do not
    bind (the 2° step asks 40°/s of the shipped surfaces' 60°/s); at 3° they do, and JSBSim's
    actuator, which rate-limits its lag's output, lags ours further (6 % of q).

    Returns
    -------
    dict
        ``{"elevator": Doublet, "aileron": Doublet}`` (:class:`Doublet`): q and α after the
        elevator doublet, p and φ after the aileron one, each signal's departure from trim.
    """
    params = as_params(params)
    V, gamma, h = _condition(airspeed, gamma, altitude)
    dt = _checks.in_range("dt", dt, 0.0, 1.0, low_open=True)
    duration = _checks.in_range("duration", duration, 3.0, 600.0)
    amp = math.radians(_checks.in_range("amplitude_deg", amplitude_deg, 0.0, 10.0,
                                        low_open=True))
    point = trim(params, V, gamma, h)
    n = round(duration / dt)
    t = np.arange(n + 1) * dt
    command = doublet_command(t[:-1], amp)
    result = {}
    model = JSBSimModel(directory, params=params)
    for surface, signals in (("elevator", ("q", "alpha")), ("aileron", ("p", "phi"))):
        fdm = load_exported(directory, name, dt)
        model.trim(V, gamma, h, fdm=fdm)
        ours = _fly_ours(params, point, surface, command, dt)
        theirs = _fly_jsbsim(fdm, params, surface, command)
        ours = {k: ours[k] - ours[k][0] for k in signals}
        theirs = {k: theirs[k] - theirs[k][0] for k in signals}
        frac = {k: _rms(ours[k] - theirs[k]) / _rms(ours[k]) for k in signals}
        result[surface] = Doublet(surface, t, command, ours, theirs, frac)
    return result


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2)))


def _rel(a: float, b: float) -> float:
    return abs(b - a) / abs(a) if a != 0 else abs(b - a)


def compare(params: AircraftParams, directory, airspeed: float, gamma: float = 0.0,
            altitude: float = 0.0, *, name: str = "uav200", dt: float = 0.01,
            with_doublets: bool = True) -> list[dict]:
    """Ours against JSBSim at one condition: trim (α, δe, δT), the modes (short period,
    phugoid, Dutch roll ωn and ζ, roll time constant, spiral eigenvalue) and, with
    ``with_doublets``, the doublets' rms fractions (:func:`doublets`).

    Returns
    -------
    list of dict
        One row per quantity: ``quantity``, ``ours``, ``jsbsim`` (for a doublet's signal its
        rms in each engine), ``difference`` (relative; absolute for the spiral eigenvalue
        (1/s); for a doublet rms(ours − jsbsim)/rms(ours)), ``absolute`` (whether the
        difference is not relative), ``tolerance`` (:data:`TOLERANCES`) and ``met``.
    """
    params = as_params(params)
    V, gamma, h = _condition(airspeed, gamma, altitude)
    ours_pt = trim(params, V, gamma, h)
    model = JSBSimModel(directory, params=params)
    theirs_pt = model.trim(V, gamma, h)
    ours_m = modes(linearize(ours_pt, params))
    theirs_m = modes(model.linearize(theirs_pt))
    rows = []

    def row(quantity, a, b, kind, diff=None):
        absolute = kind in ("spiral", "doublet")
        if diff is None:
            diff = abs(b - a) if kind == "spiral" else _rel(a, b)
        rows.append({"quantity": quantity, "ours": a, "jsbsim": b, "difference": diff,
                     "absolute": absolute, "tolerance": TOLERANCES[kind],
                     "met": bool(diff <= TOLERANCES[kind])})

    for q in ("alpha", "elevator", "throttle"):
        row(f"trim {q}", getattr(ours_pt, q), getattr(theirs_pt, q), "trim")
    for mode in ("short_period", "phugoid", "dutch_roll"):
        for k in ("wn", "zeta"):
            row(f"{mode} {k}", ours_m[mode][k], theirs_m[mode][k], "modes")
    row("roll tau", ours_m["roll"]["tau"], theirs_m["roll"]["tau"], "modes")
    row("spiral eigenvalue", ours_m["spiral"]["eigenvalue"], theirs_m["spiral"]["eigenvalue"],
        "spiral")
    if with_doublets:
        for surface, d in doublets(params, directory, V, gamma, h, name=name, dt=dt).items():
            for k, frac in d.rms_fraction.items():
                row(f"{surface} doublet {k} (rms)", _rms(d.ours[k]), _rms(d.jsbsim[k]),
                    "doublet", frac)
    return rows
