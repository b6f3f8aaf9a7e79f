"""A JSBSim aircraft as a flight model: trim, linearisation, surfaces, gear and stall speed.

:class:`JSBSimModel` loads an aircraft into JSBSim (a model shipped with JSBSim's wheel, such
as ``"c172x"``, or a directory written by :func:`aimc.jsbsim.export_jsbsim`) and gives what the
autopilot's design (:func:`aimc.autoland.design_autopilot`) and a landing
(:func:`aimc.autoland.fly`) need, all from JSBSim and in SI units:

* ``trim(airspeed, gamma, altitude)``: JSBSim's full trim (``do_trim(1)``) of a wings-level
  glide at a true airspeed (m/s), flight-path angle (rad) and height (m, above the runway at
  sea level), as a :class:`~aimc.uav.TrimPoint`;
* ``linearize(point)``: ``jsbsim.FGLinearization`` at that trim, converted to our variables
  ``z = [V, α, β, p, q, r, φ, θ, ψ, h]`` (m/s, rad, m) and inputs ``[δe, δa, δr, δT]`` (rad and
  0–1) through the command mapping below, as a :class:`~aimc.uav.LinearModel` (the engine's
  rotational speed, a state of JSBSim's model, is left out, as our model has none);
* ``airframe``: the surfaces' travel, the nose-wheel steering limit, the gear's contact points
  (from the aircraft's XML, relative to JSBSim's centre of gravity), the span and the stall
  speed (:class:`~aimc.uav.airframe.Airframe`);
* ``elevator_tau`` and ``engine_tau``: the elevator's and the thrust's time constants (s),
  measured as the 63 % times of small steps flown in JSBSim;
* ``nominal``: the internal model's condition, 100 kt at 5,000 ft in level flight (flaps as
  the aircraft starts), or the parameter file's when the model is an export of one.

The command mapping (:class:`SurfaceMap`)
-----------------------------------------
The autopilot commands deflections in radians; JSBSim aircraft take normalised commands
(``fcs/elevator-cmd-norm`` and friends, −1 to 1) and turn them into deflections through their
own flight-control system, often with unequal travel each way (the c172x's elevator 28° up and
23° down before its actuator's ±0.34 rad stop). The mapping is measured, not read from the XML:
each command is swept slowly from 0 to 1, back through 0 to −1 and back, and the deflection
the aircraft's aerodynamics reads (``fcs/elevator-pos-rad``; the aileron's
``fcs/effective-aileron-pos`` where the aircraft defines one, else ``fcs/left-aileron-pos-rad``;
``fcs/rudder-pos-rad``) is recorded going up and coming down, whose mean removes an actuator's
hysteresis. That gives each side's slope (rad per unit command) and end stop: a deflection δ
maps to ``(δ − bias)/slope₊`` above the bias, ``(δ − bias)/slope₋`` below, clipped to [−1, 1],
so a command beyond a stop saturates there as our actuators do. The sweep also measures the
actuator's hysteresis, the deflection coming down less the one going up at the same command
(0.05 rad, 2.9°, on the c172x's elevator, modelling its cable stretch); the fleet cancels it
with the classical backlash inverse (:class:`~aimc.jsbsim.fleet.JSBSimFleet`), without which
the c172x's pitch loop falls into a limit cycle (its sink swinging between −1.1 and 2.5 m/s,
a touchdown at 1.8 m/s).
The autopilot flies the elevator within its two stops and the aileron and rudder within the
smaller of theirs.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _checks
from ..uav.airframe import Airframe
from ..uav.atmosphere import R_EARTH, check_height
from ..uav.dynamics import X_AILERON, X_ELEVATOR, X_PD, X_RUDDER, X_THROTTLE
from ..uav.trim import LinearModel, TrimPoint, full_state

FT = 0.3048  # m per ft
INCH = 0.0254  # m per in
KT = 1852.0 / 3600.0  # m/s per kt
#: The internal model's condition of a JSBSim aircraft: 100 kt at 5,000 ft, level.
JSBSIM_NOMINAL = {"airspeed": 100.0 * KT, "gamma": 0.0, "altitude": 5000.0 * FT}
#: JSBSim's integrators (``simulation/integrator/...``) for every aircraft aimc loads: 5 is
#: Adams–Bashforth of 4th order (JSBSim's codes: 0 none, 1 rectangular Euler, 2 trapezoidal,
#: 3–5 Adams–Bashforth 2–4); JSBSim's default, Euler for the rotational ones, doubles the
#: exported aircraft's doublet differences from our RK4 (:mod:`aimc.jsbsim.validate`).
INTEGRATORS = {"simulation/integrator/rate/rotational": 5,
               "simulation/integrator/rate/translational": 5,
               "simulation/integrator/position/rotational": 5,
               "simulation/integrator/position/translational": 5}
#: Approach speed per stall speed, and the steep segment's glide slope (deg), of a JSBSim
#: aircraft's default track.
APPROACH_FACTOR = 1.3
GLIDE_SLOPE_DEG = 3.0
#: JSBSim's integration step for the probes and trims (s).
PROBE_DT = 0.01
_LENGTH = {"IN": INCH, "FT": FT, "M": 1.0}
#: The command and the deflection properties (first existing one) of each surface.
SURFACES = {
    "elevator": ("fcs/elevator-cmd-norm", ("fcs/elevator-pos-rad",)),
    "aileron": ("fcs/aileron-cmd-norm", ("fcs/effective-aileron-pos",
                                         "fcs/left-aileron-pos-rad")),
    "rudder": ("fcs/rudder-cmd-norm", ("fcs/rudder-pos-rad",)),
}
#: The normalised commands the fleet writes each frame, in its order (the three surfaces of
#: :data:`SURFACES`, throttle, left and right brake, steering;
#: :class:`~aimc.jsbsim.fleet.JSBSimFleet`): aimc's autopilot owns them, so a system of the
#: aircraft that writes one of them too is taken out of that output (:func:`_command_owner_copy`).
COMMANDS = (*(cmd for cmd, _ in SURFACES.values()), "fcs/throttle-cmd-norm",
            "fcs/left-brake-cmd-norm", "fcs/right-brake-cmd-norm", "fcs/steer-cmd-norm")
#: Our linearisation variables z in JSBSim's FGLinearization names, and their unit to SI.
_Z_JSBSIM = (("Vt", FT), ("Alpha", 1.0), ("Beta", 1.0), ("P", 1.0), ("Q", 1.0), ("R", 1.0),
             ("Phi", 1.0), ("Theta", 1.0), ("Psi", 1.0), ("Alt", FT))
_U_JSBSIM = ("DeCmd", "DaCmd", "DrCmd", "ThtlCmd")


def _jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # a dependency, but say what is missing
        raise ImportError("the jsbsim engine needs the jsbsim package (pip install "
                          "'jsbsim>=1.2')") from exc
    return jsbsim


def geometric_height(h: float) -> float:
    """The geometric height (m) whose geopotential height is ``h`` (m): r0 h/(r0 − h). Our
    heights are geopotential (the ISA's); JSBSim's ``ic/h-sl-ft`` is geometric (4,002.5 m for
    4,000 m; 1.6 mm at 100 m)."""
    return R_EARTH * h / (R_EARTH - h)


def load_fdm(root, model: str, dt: float = PROBE_DT, output_path=None, aircraft_path=None):
    """A new ``jsbsim.FGFDMExec`` at ``root`` with ``model`` loaded, quiet, stepping ``dt`` (s)
    with the integrators of :data:`INTEGRATORS`. The step is set before the model loads: JSBSim
    computes its actuators' lag coefficients from it then. ``aircraft_path``: the folder the
    model is read from instead of ``root/aircraft`` (the engines and shared systems still come
    from ``root``)."""
    jsbsim = _jsbsim()
    with quiet():
        fdm = jsbsim.FGFDMExec(str(root))
        fdm.set_debug_level(0)
        if output_path is not None:
            fdm.set_output_path(str(output_path))  # aircraft that log to a file log there
        if aircraft_path is not None:
            fdm.set_aircraft_path(str(aircraft_path))
        fdm.set_dt(dt)
        try:
            loaded = fdm.load_model(model)
        except getattr(jsbsim, "BaseError", RuntimeError) as exc:  # a file it cannot parse
            raise ValueError(f"JSBSim could not load {model!r} from {str(root)!r}: "
                             f"{exc}") from None
        fdm.disable_output()
    if not loaded:
        raise ValueError(f"JSBSim could not load {model!r} from {str(root)!r}")
    for prop, value in INTEGRATORS.items():
        fdm[prop] = value
    return fdm


def _system_file(root: Path, model: str, name: str) -> Path | None:
    """The file JSBSim reads for ``<system file="name">`` of ``model``: the aircraft's folder,
    then its ``Systems/``, then ``root/systems`` (JSBSim's ``FGFCS::FindFullPathName``), with
    ``.xml`` added to a name without it; None where none exists."""
    name = name if name.endswith(".xml") else f"{name}.xml"
    folder = root / "aircraft" / model
    for path in (folder / name, folder / "Systems" / name, root / "systems" / name):
        if path.is_file():
            return path
    return None


def _command_writers(root: Path, model: str) -> dict[Path, set[str]]:
    """The files of ``model`` (its XML and the system, autopilot and flight-control files it
    names, recursively) with an ``<output>`` that writes one of :data:`COMMANDS`, and those
    commands. Comments are not read (ElementTree drops them); a file that is not XML is left
    for JSBSim to refuse. Of the models shipped with JSBSim 1.3, seven write
    ``fcs/steer-cmd-norm``: the c172x and global5000 (the shared Autopilot), the c310 (its
    autopilot), the F4N and f104 (a nose-wheel steering system) and the Concorde and fokker50
    (a steering law from the rudder pedals in their own file)."""
    writers: dict[Path, set[str]] = {}
    seen: set[Path] = set()
    todo = [root / "aircraft" / model / f"{model}.xml"]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        try:
            tree = ET.parse(path).getroot()
        except ET.ParseError:  # JSBSim reports a file it cannot read when it loads the model
            continue
        written = {(o.text or "").strip() for o in tree.iter("output")} & set(COMMANDS)
        if written:
            writers[path] = written
        for el in tree.iter():
            if el.tag in ("system", "autopilot", "flight_control") and el.get("file"):
                found = _system_file(root, model, el.get("file"))
                if found is not None:
                    todo.append(found)
    return writers


def _command_owner_copy(root, model: str, into) -> Path | None:
    """A copy of ``model``'s folder under ``into/aircraft`` in which no system writes one of
    :data:`COMMANDS`, or None if none does (the aircraft is then read from ``root`` as it is).

    JSBSim's shared ``systems/Autopilot.xml``, which the c172x loads, ends its roll channel
    with a switch (``ap/roll-command-selector-steering``) whose output is
    ``fcs/steer-cmd-norm``: it writes the nose wheel's command every frame, over the one the
    fleet sets, so the wheel never steers. The copy has that ``<output>`` element removed (the
    switch still computes its value) in a copy of the file where JSBSim looks first: a system
    file of the aircraft's own folder is rewritten there, a shared one is written to the
    copy's ``Systems/``. The rest is the aircraft's files unchanged. Returns the copy's
    ``aircraft`` folder (for ``FGFDMExec.set_aircraft_path``)."""
    root = Path(root)
    writers = _command_writers(root, model)
    if not writers:
        return None
    source = root / "aircraft" / model
    target = Path(into) / "aircraft" / model
    shutil.copytree(source, target, dirs_exist_ok=True)
    for path, written in writers.items():
        text = path.read_text()
        for prop in written:
            text = re.sub(rf"[ \t]*<output>\s*{re.escape(prop)}\s*</output>[ \t]*\n?", "", text)
        if path.is_relative_to(source):
            out = target / path.relative_to(source)
        else:
            out = target / "Systems" / path.name
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    return target.parent


def do_trim(fdm, failure: str) -> None:
    """JSBSim's full trim (``do_trim(1)``) of ``fdm``, quiet; a ValueError of ``failure`` if it
    fails."""
    jsbsim = _jsbsim()
    try:
        with quiet():
            fdm.do_trim(1)
    except jsbsim.TrimFailureError:
        raise ValueError(failure) from None


@contextlib.contextmanager
def quiet():
    """Silence JSBSim's own messages (it prints to the process's standard output and error: a
    log file it cannot reopen at each ``run_ic``, a failed trim), so that ``aimc landing
    --json`` prints JSON only; its failures still reach Python as exceptions."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:  # the process's descriptors, and Python's streams where they are replaced
        with (open(os.devnull, "w") as null, contextlib.redirect_stdout(null),
              contextlib.redirect_stderr(null)):
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


@dataclass(frozen=True)
class SurfaceMap:
    """A surface's measured deflection (rad) per normalised command: ``bias`` at 0, ``slope_lo``
    and ``slope_hi`` (rad per unit command) below and above it, end stops ``lo`` < 0 < ``hi``
    (rad), and the width (rad) of the actuator's hysteresis (the deflection coming down less
    the one going up at the same command; 0 for none); ``command`` and ``position`` are the
    JSBSim properties."""

    command: str
    position: str
    bias: float
    slope_lo: float
    slope_hi: float
    lo: float
    hi: float
    hysteresis: float = 0.0

    def to_norm(self, deflection, within_stops: bool = True) -> np.ndarray:
        """The normalised command (−1 to 1) of a deflection (rad), clipped to the stops first
        (``within_stops``; False for a command past a stop, such as the backlash inverse's
        half width beyond it)."""
        d = np.asarray(deflection, dtype=float)
        if within_stops:
            d = np.clip(d, self.lo, self.hi)
        d = d - self.bias
        return np.clip(np.where(d >= 0.0, d / self.slope_hi, d / self.slope_lo), -1.0, 1.0)

    def slope_at(self, deflection: float) -> float:
        """Deflection per unit command (rad) on the side of ``deflection``."""
        return self.slope_hi if deflection >= self.bias else self.slope_lo


def locate(aircraft) -> tuple[Path, str]:
    """(JSBSim root directory, model name) of ``aircraft``: the name of a model shipped with
    JSBSim, or a directory holding ``aircraft/NAME/NAME.xml`` (an export).

    Raises
    ------
    TypeError
        If ``aircraft`` is not a str or path.
    ValueError
        If no such shipped model or exported directory exists (naming a few shipped ones).
    """
    jsbsim = _jsbsim()
    if not isinstance(aircraft, (str, Path)):
        raise TypeError(f"aircraft must be a JSBSim model name or a directory; got "
                        f"{type(aircraft).__name__}")
    path = Path(aircraft)
    try:
        is_dir = path.is_dir()
    except (OSError, ValueError) as exc:  # a name too long for the file system, a NUL
        raise ValueError(f"aircraft {str(aircraft)!r} cannot be a directory or a model name: "
                         f"{exc}") from None
    if is_dir:
        models = sorted(p.parent.name for p in path.glob("aircraft/*/*.xml")
                        if p.stem == p.parent.name)
        if len(models) != 1:
            raise ValueError(f"aircraft directory {str(path)!r} must hold exactly one "
                             f"aircraft/NAME/NAME.xml (as `aimc aircraft --export-jsbsim` "
                             f"writes); found {models or 'none'}")
        return path, models[0]
    root = Path(jsbsim.get_default_root_dir())
    name = str(aircraft)
    if "/" not in name and (root / "aircraft" / name / f"{name}.xml").is_file():
        return root, name
    shipped = sorted(p.parent.name for p in root.glob("aircraft/*/*.xml")
                     if p.stem == p.parent.name)
    raise ValueError(f"aircraft {name!r} is neither a directory with aircraft/NAME/NAME.xml "
                     f"nor a model shipped with JSBSim ({len(shipped)} of them, e.g. "
                     f"{', '.join(shipped[:8])}, …)")


class JSBSimModel:
    """A JSBSim aircraft as a flight model (the module docstring).

    Parameters
    ----------
    aircraft : str or path, default "c172x"
        A model shipped with JSBSim, or a directory written by
        :func:`~aimc.jsbsim.export_jsbsim`.
    params : AircraftParams, optional
        The parameter file an exported aircraft came from: a landing flown on it is then
        designed on our model of that file, and its sensors take that file's noise (default:
        the export's own ``aimc.toml`` where there is one, else none: the design is JSBSim's
        and the sensors the shipped UAV's).

    Attributes
    ----------
    aircraft_path : Path or None
        The ``aircraft`` folder of the copy the model is read from when one of its systems
        writes a command the fleet owns (:data:`COMMANDS`; the c172x's shared autopilot writes
        the nose wheel's), in the model's temporary folder; None: read from ``root`` as it is.
    """

    def __init__(self, aircraft="c172x", *, params=None):
        from ..uav.params import AircraftParams, load_params

        if params is not None and not isinstance(params, AircraftParams):
            raise TypeError(f"params must be an AircraftParams; got {type(params).__name__}")
        self.root, self.model = locate(aircraft)
        if params is None:
            params = exported_params(self.root, self.model)
        self.name = f"jsbsim:{self.model}"
        self.params = params
        self.sensor_params = params or load_params()
        self.nominal = dict(JSBSIM_NOMINAL)
        if params is not None:
            from ..autoland.loop_design import NOMINAL
            self.nominal = dict(NOMINAL)
        self._outdir = tempfile.TemporaryDirectory(prefix="aimc-jsbsim-")
        self.aircraft_path = _command_owner_copy(self.root, self.model, self._outdir.name)
        self._fdm = self.new_fdm(PROBE_DT)
        self.xml_path = self.root / "aircraft" / self.model / f"{self.model}.xml"
        self.radii = planet_radii(self.xml_path)
        self.surfaces = {name: self._sweep(name) for name in SURFACES}
        self.steer_limit = self._steer_limit()
        self.elevator_tau = self._step_time("elevator")
        self.engine_tau = self._step_time("throttle")
        self._stall = None
        self._linear = {}
        self.airframe = Airframe(
            name=self.name,
            elevator_limits=(self.surfaces["elevator"].lo, self.surfaces["elevator"].hi),
            aileron_limit=min(-self.surfaces["aileron"].lo, self.surfaces["aileron"].hi),
            rudder_limit=min(-self.surfaces["rudder"].lo, self.surfaces["rudder"].hi),
            steer_limit=self.steer_limit, points=self._contact_points(),
            span=self._fdm["metrics/bw-ft"] * FT, stall_speed=self.stall_speed())

    def __repr__(self) -> str:
        return f"JSBSimModel({self.model!r}, root={str(self.root)!r})"

    # -- JSBSim instances -------------------------------------------------------------------
    def new_fdm(self, dt: float = PROBE_DT):
        """A fresh ``jsbsim.FGFDMExec`` with the aircraft loaded, quiet, stepping ``dt`` (s)."""
        return load_fdm(self.root, self.model, dt, self._outdir.name, self.aircraft_path)

    def set_condition(self, fdm, airspeed: float, gamma: float, altitude: float,
                      heading: float = 0.0, north: float = 0.0, east: float = 0.0) -> None:
        """The initial condition of a wings-level glide (m/s, rad, m, rad; position in m from
        the aim point at latitude and longitude 0), engines running, then ``run_ic``."""
        fdm["ic/lat-geod-rad"] = north / self.radii[0]
        fdm["ic/long-gc-rad"] = east / self.radii[1]
        fdm["ic/terrain-elevation-ft"] = 0.0
        fdm["ic/h-sl-ft"] = geometric_height(altitude) / FT
        fdm["ic/vt-fps"] = airspeed / FT
        fdm["ic/alpha-rad"] = 0.0  # the trim's first guess, the same whatever came before
        fdm["ic/gamma-deg"] = math.degrees(gamma)
        fdm["ic/psi-true-deg"] = math.degrees(heading)
        fdm["ic/phi-deg"] = 0.0
        fdm["ic/beta-deg"] = 0.0
        for rate in ("p", "q", "r"):
            fdm[f"ic/{rate}-rad_sec"] = 0.0
        fdm["propulsion/set-running"] = -1
        with quiet():
            fdm.run_ic()

    # -- trim and linearisation ------------------------------------------------------------
    def trim(self, airspeed: float, gamma: float, altitude: float, fdm=None) -> TrimPoint:
        """JSBSim's full trim at a true airspeed (m/s), flight-path angle (rad) and height
        (m, geopotential as ours) in still air, heading north, every command at 0 first; in a
        fresh JSBSim instance (so that no trim depends on what came before: JSBSim's trim
        converges from the state it finds, and an actuator's hysteresis and the engine
        remember) or in ``fdm`` (one of :meth:`new_fdm`), which is left at the trim. ``ctrl``
        holds the deflections JSBSim trimmed to (rad) and the throttle command; ``residual``
        the largest of JSBSim's remaining |u̇|, |ẇ| (m/s²) and |q̇| (rad/s²).

        Raises
        ------
        ValueError
            For a condition outside its range (airspeed > 0, |γ| ≤ 45°, a height in the
            modelled atmosphere), or if JSBSim's trim fails there.
        """
        airspeed = _checks.positive("airspeed", airspeed)
        gamma = _checks.in_range("gamma", gamma, -math.pi / 4, math.pi / 4)
        altitude = check_height("altitude", altitude)
        return self._trim(self.new_fdm() if fdm is None else fdm, airspeed, gamma, altitude)

    def _trim(self, fdm, airspeed, gamma, altitude) -> TrimPoint:
        # every model reset first (actuators, their hysteresis, the integrators' history), so
        # that a trim does not depend on what the instance flew before
        with quiet():
            fdm.reset_to_initial_conditions(0)
        for prop, value in INTEGRATORS.items():  # the reset restores JSBSim's defaults
            fdm[prop] = value
        for axis in ("north", "east", "down"):
            fdm[f"atmosphere/wind-{axis}-fps"] = 0.0
        for cmd in ("elevator", "aileron", "rudder", "throttle", "pitch-trim", "roll-trim",
                    "yaw-trim", "steer", "left-brake", "right-brake"):
            fdm[f"fcs/{cmd}-cmd-norm"] = 0.0
        self.set_condition(fdm, airspeed, gamma, altitude)
        do_trim(fdm, f"no trim of {self.model} at {airspeed:g} m/s, γ = "
                     f"{math.degrees(gamma):.2f}°, height {altitude:g} m: JSBSim's trim failed")
        alpha, theta = fdm["aero/alpha-rad"], fdm["attitude/theta-rad"]
        ctrl = np.array([fdm[self.surfaces[s].position] for s in SURFACES]
                        + [fdm["fcs/throttle-cmd-norm"]])
        z = np.array([fdm["velocities/vt-fps"] * FT, alpha, fdm["aero/beta-rad"], 0.0, 0.0,
                      0.0, fdm["attitude/phi-rad"], theta, 0.0, altitude])
        state = full_state(z, ctrl)
        state[X_PD] = -altitude
        residual = max(abs(fdm["accelerations/udot-ft_sec2"] * FT),
                       abs(fdm["accelerations/wdot-ft_sec2"] * FT),
                       abs(fdm["accelerations/qdot-rad_sec2"]))
        return TrimPoint(airspeed, gamma, altitude, float(alpha), float(theta),
                         float(ctrl[0]), float(ctrl[3]), z, ctrl, state, float(residual))

    def linearize(self, point: TrimPoint) -> LinearModel:
        """``jsbsim.FGLinearization`` at ``point`` (trimmed again first), in our variables and
        SI units, the inputs in radians through the command mapping at the trim deflections."""
        jsbsim = _jsbsim()
        if not isinstance(point, TrimPoint):
            raise TypeError(f"point must be a TrimPoint (from trim); got "
                            f"{type(point).__name__}")
        key = (point.airspeed, point.gamma, point.altitude)
        if key in self._linear:  # FGLinearization takes seconds: once per condition
            return LinearModel(point, *self._linear[key])
        fdm = self.new_fdm()
        self._trim(fdm, point.airspeed, point.gamma, point.altitude)
        lin = jsbsim.FGLinearization(fdm)
        A_js, B_js = np.asarray(lin.system_matrix), np.asarray(lin.input_matrix)
        names, inputs = list(lin.x_names), list(lin.u_names)
        rows = [names.index(n) for n, _ in _Z_JSBSIM]
        scale = np.array([s for _, s in _Z_JSBSIM])
        A = A_js[np.ix_(rows, rows)] * scale[:, None] / scale[None, :]
        B = np.zeros((10, 4))
        for j, (u, surface) in enumerate(zip(_U_JSBSIM, (*SURFACES, None), strict=True)):
            per_norm = B_js[rows, inputs.index(u)] * scale
            # per radian: a unit command moves the surface by slope rad on the trim's side
            B[:, j] = per_norm if surface is None else (
                per_norm / self.surfaces[surface].slope_at(point.ctrl[j]))
        self._linear[key] = (A, B)
        return LinearModel(point, A, B)

    def stall_speed(self) -> float:
        """The lowest airspeed (m/s) at which JSBSim trims level flight at 100 m, to 0.05 m/s:
        the stall speed (power on, as the trim sets the throttle)."""
        if self._stall is None:
            lo, hi = 5.0, None
            v = self.nominal["airspeed"]
            while hi is None:  # a speed that trims
                try:
                    self._trim(self.new_fdm(), v, 0.0, 100.0)
                    hi = v
                except ValueError:
                    v *= 1.5
                    if v > 400.0:
                        raise ValueError(f"{self.model}: no level trim at 100 m up to "
                                         f"400 m/s") from None
            while hi - lo > 0.05:
                mid = 0.5 * (lo + hi)
                try:
                    self._trim(self.new_fdm(), mid, 0.0, 100.0)
                    hi = mid
                except ValueError:
                    lo = mid
            self._stall = hi
        return self._stall

    # -- probes -----------------------------------------------------------------------------
    def _probe_start(self) -> None:
        fdm = self._fdm
        self.set_condition(fdm, 1.5 * 30.0, 0.0, 1000.0)
        for s in SURFACES.values():
            fdm[s[0]] = 0.0
        for trim_cmd in ("pitch", "roll", "yaw"):
            fdm[f"fcs/{trim_cmd}-trim-cmd-norm"] = 0.0

    def has_property(self, name: str) -> bool:
        """Whether the aircraft defines the JSBSim property ``name``."""
        return bool(self._fdm.get_property_manager().hasNode(name))

    def _position_property(self, name: str) -> str:
        for prop in SURFACES[name][1]:
            if self.has_property(prop):
                return prop
        raise ValueError(f"{self.model}: no {name} deflection property among "
                         f"{', '.join(SURFACES[name][1])}")

    def _sweep(self, name: str) -> SurfaceMap:
        fdm = self._fdm
        command = SURFACES[name][0]
        position = self._position_property(name)
        self._probe_start()
        levels = np.linspace(0.0, 1.0, 11)
        path = np.concatenate([levels, levels[::-1][1:], -levels[1:], -levels[::-1][1:]])
        reads = []
        for x in path:
            fdm[command] = float(x)
            for _ in range(15):
                fdm.run()
            reads.append(fdm[position])
        fdm[command] = 0.0
        reads = np.array(reads)
        hi, lo = float(reads.max()), float(reads.min())  # the stops
        readings = {}  # level -> {moving up: deflection}
        previous = None
        for x, r in zip(path, reads, strict=True):
            key = round(float(x), 6)
            up = True if previous is None or x == previous else bool(x > previous)
            readings.setdefault(key, {})[up] = r
            previous = x
        xs = np.array(sorted(readings))
        ys = np.array([np.mean(list(readings[x].values())) for x in xs])
        bias = float(ys[xs == 0.0][0])
        if not (lo < bias < hi):
            raise ValueError(f"{self.model}: the {name} does not move with {command} "
                             f"(deflections {lo:.4g} to {hi:.4g} rad)")
        # slopes from the levels whose readings both ways are off the stops
        margin = 1e-6 * (hi - lo)
        free = np.array([all(lo + margin < r < hi - margin for r in readings[x].values())
                         for x in xs])
        up, down = free & (xs > 0), free & (xs < 0)
        if not (up.any() and down.any()):
            raise ValueError(f"{self.model}: the {name} sits on a stop at every level of "
                             f"{command} but 0")
        slope_hi = float(np.sum((ys[up] - bias) * xs[up]) / np.sum(xs[up] ** 2))
        slope_lo = float(np.sum((ys[down] - bias) * xs[down]) / np.sum(xs[down] ** 2))
        gaps = [readings[round(float(x), 6)][False] - readings[round(float(x), 6)][True]
                for x in xs[up | down] if len(readings[round(float(x), 6)]) == 2]
        width = max(0.0, float(np.median(gaps))) if gaps else 0.0
        return SurfaceMap(command, position, bias, slope_lo, slope_hi, lo, hi,
                          width if width > 1e-6 else 0.0)

    def _step_time(self, name: str) -> float:
        """63 % time (s) of a small step: the elevator's deflection, or the thrust for a
        throttle step from 0.4 to 0.5 (an exported aircraft's lagged throttle ``aimc/throttle``,
        which its thrust is proportional to), flown from straight flight."""
        fdm = self._fdm
        self._probe_start()
        if name == "throttle":
            prop = ("aimc/throttle" if self.has_property("aimc/throttle")
                    else "propulsion/engine[0]/thrust-lbs")
            cmd, x0, x1 = "fcs/throttle-cmd-norm", 0.4, 0.5
        else:
            s = self.surfaces[name]
            prop, cmd, x0, x1 = s.position, s.command, 0.0, 0.2
        fdm[cmd] = x0
        for _ in range(round(5.0 / PROBE_DT)):
            fdm.run()
        y0 = fdm[prop]
        fdm[cmd] = x1
        ys = []
        for _ in range(round(5.0 / PROBE_DT)):
            fdm.run()
            ys.append(fdm[prop])
        fdm[cmd] = 0.0
        ys = np.array(ys) - y0
        final = ys[-1]
        if not abs(final) > 0:
            raise ValueError(f"{self.model}: no response of {prop} to {cmd}")
        k = int(np.argmax(ys / final >= 1.0 - math.exp(-1.0)))
        return max((k + 1) * PROBE_DT, PROBE_DT)

    def _steer_limit(self) -> float:
        root = ET.parse(self.xml_path).getroot()
        steer = [float(c.findtext("max_steer", "0")) for c in root.iter("contact")
                 if c.get("type") == "BOGEY"]
        return math.radians(max(steer)) if steer and max(steer) > 0 else math.radians(1.0)

    def _contact_points(self) -> np.ndarray:
        """Nose, left main, right main and tail contact points in body axes from the centre
        of gravity (m), from the aircraft's ``<ground_reactions>``: the BOGEY furthest forward
        is the nose wheel, the left- and rightmost of the others the mains, the STRUCTURE
        point furthest aft near the centreline the tail."""
        fdm = self._fdm
        cg = np.array([fdm["inertia/cg-x-in"], fdm["inertia/cg-y-in"], fdm["inertia/cg-z-in"]])
        bogeys, structure = [], []
        for c in ET.parse(self.xml_path).getroot().iter("contact"):
            loc = c.find("location")
            scale = _LENGTH[loc.get("unit", "IN").upper()] / INCH
            xyz = np.array([float(loc.findtext(a)) for a in "xyz"]) * scale
            body = np.array([cg[0] - xyz[0], xyz[1] - cg[1], cg[2] - xyz[2]]) * INCH
            (bogeys if c.get("type") == "BOGEY" else structure).append(body)
        if len(bogeys) < 3:
            raise ValueError(f"{self.model}: the autoland needs a nose wheel and two main "
                             f"wheels; the aircraft has {len(bogeys)} BOGEY contacts")
        bogeys.sort(key=lambda p: p[0])
        nose, others = bogeys[-1], bogeys[:-1]
        left, right = min(others, key=lambda p: p[1]), max(others, key=lambda p: p[1])
        span = fdm["metrics/bw-ft"] * FT
        tails = [p for p in structure if abs(p[1]) < 0.05 * span and p[0] < left[0]]
        if not tails:
            raise ValueError(f"{self.model}: no STRUCTURE contact behind the main wheels near "
                             f"the centreline to serve as the tail-strike point")
        tail = min(tails, key=lambda p: p[0])
        return np.array([nose, left, right, tail])

    # -- what a landing needs ------------------------------------------------------------------
    def default_track(self):
        """The track a landing of this aircraft flies by default: Table 2's for an export of a
        parameter file; otherwise Table 2's heights and shallow segment at 1.3 × the stall
        speed (rounded to 0.1 m/s) with the steep segment on a 3° glide slope, the instrument
        landing system's (a light aircraft's clean glide is too shallow for Table 2's 2 m/s at
        its approach speed: the c172x cannot trim it)."""
        from ..autoland.track import StandardTrack

        if self.params is not None:
            return StandardTrack()
        v = round(APPROACH_FACTOR * self.stall_speed(), 1)
        return StandardTrack(ground_speed=v,
                             steep_sink=round(v * math.tan(math.radians(GLIDE_SLOPE_DEG)), 3))

    def fleet(self, **kwargs):
        """A :class:`~aimc.jsbsim.fleet.JSBSimFleet` of this aircraft (its keyword arguments)."""
        from .fleet import JSBSimFleet

        return JSBSimFleet(self, **kwargs)

    def initial_controls(self, state: np.ndarray) -> dict[str, float]:
        """The normalised commands that hold a 17-number state's surfaces and throttle."""
        out = {s.command: float(s.to_norm(state[col])) for s, col in
               zip(self.surfaces.values(), (X_ELEVATOR, X_AILERON, X_RUDDER), strict=True)}
        out["fcs/throttle-cmd-norm"] = float(np.clip(state[X_THROTTLE], 0.0, 1.0))
        return out


#: JSBSim's default planet, the WGS84 ellipsoid: semi-major and semi-minor axes (m).
WGS84_AXES = (6378137.0, 6356752.314245)


def planet_radii(xml_path) -> tuple[float, float]:
    """The radii (m) that turn latitude and longitude near (0°, 0°) into north and east
    distances on the aircraft's planet (its XML's ``<planet>``, else JSBSim's WGS84 earth):
    the meridian radius of curvature at the equator, b²/a, and the equatorial radius a."""
    a, b = WGS84_AXES
    planet = ET.parse(xml_path).getroot().find("planet")
    if planet is not None:
        axes = []
        for key in ("semimajor_axis", "semiminor_axis"):
            el = planet.find(key)
            if el is None:
                break
            axes.append(float(el.text) * _LENGTH[el.get("unit", "FT").upper()])
        if len(axes) == 2:
            a, b = axes
    return b * b / a, a


def exported_params(root, model: str):
    """The parameter file :func:`~aimc.jsbsim.export_jsbsim` wrote beside an exported aircraft
    (``aircraft/NAME/aimc.toml``), or None for an aircraft without one (a JSBSim model)."""
    from ..uav.params import parse_params
    from .export import PARAMS_FILE

    path = Path(root) / "aircraft" / model / PARAMS_FILE
    if not path.is_file():
        return None
    try:
        return parse_params(path.read_text(encoding="utf-8"), str(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{str(path)!r} cannot be read: {exc}") from None


_MODELS: dict = {}
_EXPORTS: dict = {}


def open_model(aircraft=None, params=None) -> JSBSimModel:
    """The :class:`JSBSimModel` of ``aircraft`` (a JSBSimModel is taken as it is; a shipped
    name or an exported directory is loaded once per process and kept), or, with ``aircraft``
    None, of ``params`` (default the shipped UAV) exported to a temporary directory
    (:func:`~aimc.jsbsim.export_jsbsim`)."""
    from ..uav.params import AircraftParams, load_params

    if isinstance(aircraft, JSBSimModel):
        return aircraft
    if aircraft is not None and not isinstance(aircraft, str | os.PathLike):
        raise TypeError(f"aircraft must be a JSBSim model's name, a directory or a "
                        f"JSBSimModel; got {type(aircraft).__name__}")
    if params is not None and not isinstance(params, AircraftParams):
        raise TypeError(f"params must be an AircraftParams; got {type(params).__name__}")
    if aircraft is None:
        from .export import export_jsbsim

        params = params or load_params()
        key = (params.source, params.vector().tobytes())
        if key not in _EXPORTS:
            directory = tempfile.TemporaryDirectory(prefix="aimc-export-")
            export_jsbsim(params, directory.name)
            _EXPORTS[key] = directory  # kept (and removed) with the process
        aircraft = _EXPORTS[key].name
    key = (str(Path(aircraft).resolve()) if Path(aircraft).is_dir() else str(aircraft),
           None if params is None else (params.source, params.vector().tobytes()))
    if key not in _MODELS:
        _MODELS[key] = JSBSimModel(aircraft, params=params)
    return _MODELS[key]
