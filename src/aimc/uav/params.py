"""The aircraft's parameters: one TOML file, checked key by key, packed for the kernels.

:func:`load_params` reads a file (default: the paper's 200 kg UAV shipped with the package),
refuses missing, unknown, badly shaped or non-physical values with a message naming the key and
its allowed range, derives the inertia tensor from the radii of gyration and returns an
:class:`AircraftParams`. Its :meth:`~AircraftParams.vector` is the flat float array the compiled
dynamics read, with the index constants ``P_*`` below.

Every key has an allowed range (:data:`RANGES`, written beside each key in the shipped file):
the physical constraint (masses, lengths, time constants > 0, surface limits in (0, 90]°,
friction coefficients ≥ 0, …) and generous bounds on magnitude, an order of magnitude or more
beyond any published aircraft (masses from 1 g to 1,000 t, lengths from 1 cm to 100 m), so that
a typo such as a limit in the wrong unit is caught and the forces cannot overflow. Signs that
are unusual but physical stay allowed (an unstable Cmα > 0, a positive Cmq). Checks of values
derived from several keys name all of them:

* the principal moments of inertia are positive and obey the triangle inequalities
  I1 ≤ I2 + I3 (a rigid body's) — ``[mass] Rx, Ry, Rz, Ixz, fuselage_length`` and
  ``[geometry] span``;
* the aspect ratio b²/S lies in [0.5, 60] and the mean aerodynamic chord c within
  [0.5, 2] × S/b (a tapered wing's is 1 to 4/3 of it) — ``[geometry]``;
* the stall blend's exponent M α0 is at most 300, so that it stays finite in floating point —
  ``[aero] stall_sharpness, alpha_stall_deg``;
* the nose wheel is ahead of the centre of gravity, the left main wheel on the left (y < 0),
  the right one on the right, and the centre of gravity above the triangle of the three
  wheels (the aircraft stands on its gear) — ``[gear] nose, left_main, right_main``;
* the tail point is behind the main wheels (x below both of theirs) — ``[gear] tail`` (and,
  when it takes its default, ``[mass] fuselage_length`` and ``[gear] left_main, right_main``).

Most keys are required; the few of :data:`OPTIONAL` may be left out and then take their
defaults, so that files written before those keys existed load with the same values as before:

* ``[gear] tail`` (m, body axes, like the wheels): the tail-strike point, where the tail skid or
  the aft fuselage's lower line meets the runway when the nose is raised too far. Default
  ``[-0.6 L, 0, 0.2 z_main]`` with L the ``[mass] fuselage_length`` and z_main the mean z of the
  two main wheels: the aft end of a fuselage whose centre of gravity sits at 40 % of its length
  from the nose, its lower line a fifth of the main gear's height below the centre of gravity
  (``[-2.4, 0, 0.11]`` for the shipped aircraft);
* ``[sensors] altimeter_noise`` (m, default 0.02), ``altimeter_bias`` (m, default 0) and
  ``altimeter_range`` (m, default 40): the radar or laser altimeter of
  :mod:`~aimc.uav.sensors`.

After loading every optional key is present in :attr:`AircraftParams.values`. A key left to
its default stays a default in :meth:`AircraftParams.with_values`: the tail follows the fuselage
length and the main wheels it is derived from, unless it is given.
"""

from __future__ import annotations

import math
import numbers
import os
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .atmosphere import G0

DEFAULT_FILE = "uav200.toml"


class Range:
    """An interval of allowed values written as in mathematics, ``Range("(0, 90]")``: above 0,
    at most 90."""

    def __init__(self, text: str):
        lo, hi = text[1:-1].split(",")
        self.text = text
        self.low, self.high = float(lo), float(hi)
        self.low_open, self.high_open = text[0] == "(", text[-1] == ")"

    def __contains__(self, x: float) -> bool:
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return above and below

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Range({self.text!r})"


_AERO = ("CL0", "CLalpha", "CLq", "CLde", "CD0", "oswald", "CDq", "CDde", "Cm0", "Cmalpha",
         "Cmq", "Cmde", "CY0", "CYbeta", "CYp", "CYr", "CYda", "CYdr", "Cl0", "Clbeta", "Clp",
         "Clr", "Clda", "Cldr", "Cn0", "Cnbeta", "Cnp", "Cnr", "Cnda", "Cndr", "alpha_stall_deg",
         "stall_sharpness")
_SCHEMA = {
    "mass": ("mass", "fuselage_length", "Rx", "Ry", "Rz", "Ixz"),
    "geometry": ("wing_area", "span", "chord"),
    "aero": _AERO,
    "propulsion": ("static_thrust", "zero_thrust_speed", "throttle_tau"),
    "surfaces": tuple(f"{s}_{k}" for s in ("elevator", "aileron", "rudder")
                      for k in ("limit_deg", "rate_deg_s", "tau")),
    "gear": ("nose", "left_main", "right_main", "main_stiffness", "main_damping",
             "nose_stiffness", "nose_damping", "mu_roll", "mu_brake", "mu_side", "slip_speed",
             "nose_steer_limit_deg"),
    "sensors": tuple(f"{s}_{k}" for s in ("q", "attitude", "airspeed", "ground_speed",
                                          "height", "position") for k in ("noise", "bias")),
}


def _default_tail(values: dict) -> list[float]:
    """The tail point a file without ``[gear] tail`` gets: ``[-0.6 L, 0, 0.2 z_main]`` (m), L the
    fuselage length and z_main the mean z of the main wheels (the c.g. at 40 % of the fuselage
    from the nose, the fuselage's lower line a fifth of the main gear's height below it)."""
    gear = values["gear"]
    z_main = 0.5 * (gear["left_main"][2] + gear["right_main"][2])
    return [-0.6 * values["mass"]["fuselage_length"], 0.0, 0.2 * z_main]


#: The optional keys, ``{section: {key: default}}``: a key a file leaves out takes its default,
#: a number, or for ``[gear] tail`` the rule :func:`_default_tail` applied to the other values
#: (``[-0.6 × [mass] fuselage_length, 0, 0.2 × mean z of [gear] left_main, right_main]``).
#: Required keys are those of the schema; every other key is unknown and refused.
OPTIONAL = {
    "gear": {"tail": _default_tail},
    "sensors": {"altimeter_noise": 0.02, "altimeter_bias": 0.0, "altimeter_range": 40.0},
}
#: The rule of the tail's default, as the messages and the docs state it.
TAIL_DEFAULT = ("[-0.6 × [mass] fuselage_length, 0, 0.2 × mean z of [gear] left_main, "
                "right_main]")
#: The wheels: three numbers (x, y, z) in m each, body axes from the centre of gravity.
WHEELS = ("nose", "left_main", "right_main")
#: The gear's contact points: the wheels and the tail-strike point.
POINTS = (*WHEELS, "tail")
#: Allowed range of each coordinate of a contact point (z > 0: below the centre of gravity).
POINT_RANGES = {"x": Range("[-100, 100]"), "y": Range("[-100, 100]"),
                "z": Range("(0, 20]")}


def _ranges() -> dict[str, Range]:
    """The allowed range of every scalar key (units as in the shipped file)."""
    r = {
        # [mass]: kg, m, non-dimensional radii of gyration, kg m²
        "mass": "[0.001, 1e6]", "fuselage_length": "[0.01, 100]", "Rx": "[0.01, 1]",
        "Ry": "[0.01, 1]", "Rz": "[0.01, 1]", "Ixz": "(-inf, inf)",
        # [geometry]: m², m, m
        "wing_area": "[0.0001, 1000]", "span": "[0.01, 100]", "chord": "[0.001, 20]",
        # [aero]: the polar's CD0 and Oswald factor, the stall blend (deg, 1/rad)
        "CL0": "[-2, 2]", "CLalpha": "(0, 20]", "CD0": "[0, 2]", "oswald": "[0.1, 1.5]",
        "Cm0": "[-2, 2]", "Cmalpha": "[-20, 20]", "alpha_stall_deg": "(0, 90)",
        "stall_sharpness": "(0, 1000]",
        # [propulsion]: N, m/s, s
        "static_thrust": "(0, 1e7]", "zero_thrust_speed": "[1, 1000]",
        "throttle_tau": "[0.0001, 100]",
        # [gear]: N/m, N s/m, friction coefficients, m/s, deg
        "main_stiffness": "(0, 1e9]", "main_damping": "[0, 1e8]",
        "nose_stiffness": "(0, 1e9]", "nose_damping": "[0, 1e8]", "mu_roll": "[0, 1]",
        "mu_brake": "[0, 2]", "mu_side": "[0, 2]", "slip_speed": "[0.001, 10]",
        "nose_steer_limit_deg": "(0, 90]",
    }
    for pre in ("CY", "Cl", "Cn"):  # side force, rolling and yawing moment
        r.update({f"{pre}0": "[-2, 2]", f"{pre}beta": "[-20, 20]", f"{pre}p": "[-500, 500]",
                  f"{pre}r": "[-500, 500]", f"{pre}da": "[-10, 10]", f"{pre}dr": "[-10, 10]"})
    r.update({"CLq": "[-500, 500]", "CLde": "[-10, 10]", "CDq": "[-500, 500]",
              "CDde": "[-10, 10]", "Cmq": "[-500, 500]", "Cmde": "[-10, 10]"})
    for s in ("elevator", "aileron", "rudder"):  # deg, deg/s, s
        r.update({f"{s}_limit_deg": "(0, 90]", f"{s}_rate_deg_s": "(0, 1e4]",
                  f"{s}_tau": "[0.0001, 10]"})
    bounds = {"q": "10", "attitude": "1", "airspeed": "100", "ground_speed": "100",
              "height": "1000", "position": "1e4"}  # rad/s, rad, m/s, m/s, m, m
    for s, b in bounds.items():
        r.update({f"{s}_noise": f"[0, {b}]", f"{s}_bias": f"[-{b}, {b}]"})
    # the altimeter (optional keys): m, m, m
    r.update({"altimeter_noise": "[0, 1000]", "altimeter_bias": "[-1000, 1000]",
              "altimeter_range": "(0, 1e4]"})
    return {k: Range(v) for k, v in r.items()}


#: Allowed range of every scalar key.
RANGES = _ranges()
#: Bounds of the derived checks (see the module docstring).
ASPECT_RATIO = Range("[0.5, 60]")
CHORD_RATIO = Range("[0.5, 2]")
STALL_EXPONENT_MAX = 300.0

# Layout of the packed parameter vector.
(P_MASS, P_S, P_B, P_C, P_IXX, P_IYY, P_IZZ, P_IXZ) = range(8)
P_IINV = 8  # 9 entries, row-major inverse inertia
(P_CL0, P_CLA, P_CLQ, P_CLDE, P_CD0, P_E, P_CDQ, P_CDDE, P_CM0, P_CMA, P_CMQ, P_CMDE,
 P_CY0, P_CYB, P_CYP, P_CYR, P_CYDA, P_CYDR, P_CLL0, P_CLLB, P_CLLP, P_CLLR, P_CLLDA, P_CLLDR,
 P_CN0, P_CNB, P_CNP, P_CNR, P_CNDA, P_CNDR, P_ASTALL, P_MSTALL) = range(17, 17 + 32)
(P_AR, P_T0, P_VMAX, P_TAU_T) = range(49, 53)
P_LIM = 53  # elevator, aileron, rudder limits (3), then rates (3), then lags (3)
P_RATE = 56
P_TAU = 59
P_GEAR = 62  # nose, left main, right main, tail positions (12)
(P_KMAIN, P_CMAIN, P_KNOSE, P_CNOSE, P_MU_ROLL, P_MU_BRAKE, P_MU_SIDE, P_SLIP) = range(74, 82)
(P_GRAVITY, P_AERO_ON, P_THRUST_ON, P_GEAR_ON) = range(82, 86)
P_STEER = 86
#: How far (m, body x, + aft) the centre of gravity sits behind the point about which the
#: aerodynamic moments are given (0 for a parameter file; a centre-of-gravity fault moves it).
P_XCG = 87
N_PARAMS = 88


@dataclass(frozen=True)
class AircraftParams:
    """Checked aircraft parameters (the sections of the TOML file) and derived quantities.

    Attributes
    ----------
    values : dict
        ``{section: {key: value}}`` as read.
    inertia : numpy.ndarray, shape (3, 3)
        Inertia tensor about the centre of gravity in body axes (kg m²).
    source : str
        Where the values came from.
    switches : dict
        Which parts of the model are on (:meth:`with_switches`).
    defaulted : frozenset of (section, key)
        The optional keys (:data:`OPTIONAL`) that took their defaults.
    """

    values: dict
    inertia: np.ndarray
    source: str = ""
    switches: dict = field(default_factory=lambda: {"gravity": True, "aero": True,
                                                    "thrust": True, "gear": True})
    defaulted: frozenset = frozenset()

    def __getitem__(self, section: str) -> dict:
        return self.values[section]

    @property
    def mass(self) -> float:
        """Mass (kg)."""
        return self.values["mass"]["mass"]

    @property
    def weight(self) -> float:
        """Weight at standard gravity (N)."""
        return self.mass * G0

    def with_switches(self, **switches: bool) -> AircraftParams:
        """A copy with parts of the model switched off (``gravity``, ``aero``, ``thrust``,
        ``gear``), for tests of the rigid-body equations."""
        unknown = set(switches) - set(self.switches)
        if unknown:
            raise ValueError(f"unknown switches {sorted(unknown)}; use {sorted(self.switches)}")
        return _replace_switches(self, {**self.switches, **switches})

    def with_values(self, **sections: dict) -> AircraftParams:
        """A checked copy with some values changed, e.g.
        ``params.with_values(aero={"Cmde": -0.5, "CLde": 0.065})`` for a weaker elevator.

        An optional key that took its default and is not given here takes it again from the
        changed values (the tail follows the fuselage length and the main wheels)."""
        values = {sec: dict(keys) for sec, keys in self.values.items()}
        changed = []
        for section, changes in sections.items():
            if section not in values:
                raise ValueError(f"unknown section [{section}]; expected {', '.join(values)}")
            if not isinstance(changes, dict):
                raise TypeError(f"[{section}] must be a dict of keys and values; got "
                                f"{_show(changes)}")
            for key, value in changes.items():
                if key not in values[section]:
                    raise ValueError(f"unknown key [{section}] {key}")
                values[section][key] = _check(section, key, value)
                changed.append((section, key))
        names = ", ".join(f"{section}.{key}" for section, key in changed)
        source = f"{self.source} with {names}" if changed else self.source
        defaulted = self.defaulted - set(changed)  # given here: no longer a default
        return _replace_switches(_build(values, source, defaulted), self.switches)

    def vector(self) -> np.ndarray:
        """The packed parameter vector for the compiled dynamics."""
        v = np.zeros(N_PARAMS)
        g, m, a = self.values["geometry"], self.values["mass"], self.values["aero"]
        v[P_MASS], v[P_S], v[P_B], v[P_C] = m["mass"], g["wing_area"], g["span"], g["chord"]
        inertia = self.inertia
        v[P_IXX], v[P_IYY], v[P_IZZ] = inertia[0, 0], inertia[1, 1], inertia[2, 2]
        v[P_IXZ] = -inertia[0, 2]
        v[P_IINV: P_IINV + 9] = np.linalg.inv(inertia).ravel()
        for i, key in enumerate(_AERO):
            v[P_CL0 + i] = a[key]
        v[P_ASTALL] = math.radians(a["alpha_stall_deg"])
        v[P_AR] = g["span"] ** 2 / g["wing_area"]
        p = self.values["propulsion"]
        v[P_T0], v[P_VMAX], v[P_TAU_T] = (p["static_thrust"], p["zero_thrust_speed"],
                                          p["throttle_tau"])
        s = self.values["surfaces"]
        for i, name in enumerate(("elevator", "aileron", "rudder")):
            v[P_LIM + i] = math.radians(s[f"{name}_limit_deg"])
            v[P_RATE + i] = math.radians(s[f"{name}_rate_deg_s"])
            v[P_TAU + i] = s[f"{name}_tau"]
        gear = self.values["gear"]
        for i, name in enumerate(POINTS):
            v[P_GEAR + 3 * i: P_GEAR + 3 * i + 3] = gear[name]
        v[P_KMAIN], v[P_CMAIN] = gear["main_stiffness"], gear["main_damping"]
        v[P_KNOSE], v[P_CNOSE] = gear["nose_stiffness"], gear["nose_damping"]
        v[P_MU_ROLL], v[P_MU_BRAKE] = gear["mu_roll"], gear["mu_brake"]
        v[P_MU_SIDE], v[P_SLIP] = gear["mu_side"], gear["slip_speed"]
        v[P_STEER] = math.radians(gear["nose_steer_limit_deg"])
        sw = self.switches
        v[P_GRAVITY], v[P_AERO_ON] = float(sw["gravity"]), float(sw["aero"])
        v[P_THRUST_ON], v[P_GEAR_ON] = float(sw["thrust"]), float(sw["gear"])
        return v


def _replace_switches(params: AircraftParams, switches: dict) -> AircraftParams:
    return AircraftParams(params.values, params.inertia, params.source, dict(switches),
                          params.defaulted)


def _show(value) -> str:
    """repr of a value as read, shortened for a message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _number(name: str, value, what: str = "a number") -> float:
    """``value`` as a finite float, or a ValueError naming ``name``."""
    if not _is_number(value):
        raise ValueError(f"{name} must be {what}; got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise ValueError(f"{name} must be {what} of floating-point size; "
                         f"got {_show(value)}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite; got {_show(value)}")
    return x


def _check(section: str, key: str, value):
    """One value checked against its type and range: a float, or for a contact point of the
    gear a list of three floats."""
    name = f"[{section}] {key}"
    if key in POINTS:
        if not isinstance(value, list | tuple) or len(value) != 3 or not all(
                _is_number(v) for v in value):
            raise ValueError(f"{name} must be a list of three numbers (x, y, z in m); "
                             f"got {_show(value)}")
        point = [_number(name, v) for v in value]
        for (axis, allowed), x in zip(POINT_RANGES.items(), point, strict=True):
            if x not in allowed:
                where = " (below the centre of gravity)" if axis == "z" else ""
                raise ValueError(f"{name}: {axis} must lie in {allowed} m{where}; "
                                 f"got {_show(value)}")
        return point
    x = _number(name, value)
    allowed = RANGES[key]
    if x not in allowed:
        raise ValueError(f"{name} must lie in {allowed}; got {x:g}")
    return x


def _read(path) -> tuple[str, str]:
    """(text, source) of the parameter file ``path`` (None: the shipped one)."""
    if path is None:
        return (resources.files("aimc.data").joinpath(DEFAULT_FILE).read_text(),
                f"aimc/data/{DEFAULT_FILE}")
    if not isinstance(path, str | os.PathLike):
        raise TypeError(f"path must be a file name (str or pathlib.Path); got {_show(path)}")
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"params file {str(path)!r} is a directory, not a TOML file")
    if not path.exists():
        raise ValueError(f"params file {str(path)!r} does not exist")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except UnicodeDecodeError:
        raise ValueError(f"params file {str(path)!r} is not a UTF-8 text file") from None
    except OSError as exc:
        raise ValueError(f"params file {str(path)!r} cannot be read: {exc.strerror}") from None


def load_params(path: str | Path | None = None) -> AircraftParams:
    """Read and check an aircraft parameter file (default: the paper's 200 kg UAV).

    Raises
    ------
    ValueError
        For a file that is missing, a directory or not TOML; a missing or unknown section or
        key (the keys of :data:`OPTIONAL` may be missing: they take their defaults); a value
        of the wrong type or shape or outside its range (:data:`RANGES`); or values that
        together are not physical (the checks of the module docstring). The message names
        ``[section] key`` (every key a derived value comes from) and what is allowed.
    TypeError
        If ``path`` is not a file name.
    """
    return parse_params(*_read(path))


def parse_params(text: str, source: str = "<text>") -> AircraftParams:
    """:func:`load_params` of a parameter file's text (``source`` names it in the messages),
    for a machine that has the text but not the file: a campaign's workers."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a str (the TOML of a parameter file); got {_show(text)}")
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source} is not valid TOML: {exc}") from None
    for section in raw:
        if section not in _SCHEMA:
            raise ValueError(f"unknown section [{section}] in {source}; expected "
                             f"{', '.join(_SCHEMA)}")
    values, defaulted = {}, set()
    for section, keys in _SCHEMA.items():
        if section not in raw:
            raise ValueError(f"missing section [{section}] in {source}")
        got = raw[section]
        if not isinstance(got, dict):
            raise ValueError(f"[{section}] in {source} must be a table of keys "
                             f"({', '.join(keys)}); got {section} = {_show(got)}")
        optional = OPTIONAL.get(section, {})
        for key in got:
            if key not in keys and key not in optional:
                raise ValueError(f"unknown key [{section}] {key} in {source}")
        for key in keys:
            if key not in got:
                raise ValueError(f"missing key [{section}] {key} in {source}")
        values[section] = {key: _check(section, key, got[key]) for key in keys}
        for key in optional:  # after the required keys, in the order of OPTIONAL
            if key in got:
                values[section][key] = _check(section, key, got[key])
            else:
                values[section][key] = None  # its place; _build writes the default
                defaulted.add((section, key))
    return _build(values, source, frozenset(defaulted))


def _inertia(values: dict) -> np.ndarray:
    """The inertia tensor (kg m²) from the radii of gyration, checked: positive definite, with
    principal moments that obey the triangle inequalities."""
    m, g = values["mass"], values["geometry"]
    L, b = m["fuselage_length"], g["span"]
    e = (b + L) / 2.0
    inertia = np.array([
        [m["mass"] * (b * m["Rx"] / 2) ** 2, 0.0, -m["Ixz"]],
        [0.0, m["mass"] * (L * m["Ry"] / 2) ** 2, 0.0],
        [-m["Ixz"], 0.0, m["mass"] * (e * m["Rz"] / 2) ** 2],
    ])
    keys = "[mass] Rx, Ry, Rz, Ixz, mass, fuselage_length and [geometry] span"
    if not np.all(np.isfinite(inertia)):
        raise ValueError(f"{keys} give a non-finite inertia tensor {inertia.tolist()}")
    principal = np.linalg.eigvalsh(inertia)
    if np.min(principal) <= 0:
        raise ValueError(f"[mass] Ixz = {m['Ixz']} makes the inertia tensor not positive definite "
                         f"(|Ixz| must be below sqrt(Ixx Izz) = "
                         f"{math.sqrt(inertia[0, 0] * inertia[2, 2]):.4g} of {keys})")
    i1, i2, i3 = principal
    if i3 > (i1 + i2) * (1 + 1e-12):
        d = np.diag(inertia)
        raise ValueError(
            f"{keys} give principal moments of inertia {i1:.4g}, {i2:.4g}, {i3:.4g} kg m² "
            f"(Ixx, Iyy, Izz = {d[0]:.4g}, {d[1]:.4g}, {d[2]:.4g}), which break the triangle "
            f"inequality of a rigid body: the largest, {i3:.4g}, must not exceed the sum of the "
            f"other two, {i1 + i2:.4g}")
    return inertia


def _check_derived(values: dict, defaulted: frozenset) -> None:
    """The checks of values derived from several keys (see the module docstring)."""
    g, a, gear = values["geometry"], values["aero"], values["gear"]
    ar = g["span"] ** 2 / g["wing_area"]
    if ar not in ASPECT_RATIO:
        raise ValueError(f"[geometry] span and wing_area give an aspect ratio b²/S = {ar:.4g}; "
                         f"a wing's lies in {ASPECT_RATIO}")
    ratio = g["chord"] * g["span"] / g["wing_area"]
    if ratio not in CHORD_RATIO:
        raise ValueError(f"[geometry] chord = {g['chord']:g} m is {ratio:.4g} × the mean "
                         f"geometric chord wing_area/span = {g['wing_area'] / g['span']:.4g} m; "
                         f"a mean aerodynamic chord lies within {CHORD_RATIO} × it")
    exponent = a["stall_sharpness"] * math.radians(a["alpha_stall_deg"])
    if exponent > STALL_EXPONENT_MAX:
        raise ValueError(f"[aero] stall_sharpness × alpha_stall_deg (in rad) = {exponent:.4g} "
                         f"must be at most {STALL_EXPONENT_MAX:g} (the stall blend's "
                         f"exponential stays finite)")
    nose, left, right = (np.array(gear[k]) for k in WHEELS)
    if nose[0] <= 0:
        raise ValueError(f"[gear] nose must be ahead of the centre of gravity (x > 0); got "
                         f"{gear['nose']!r}")
    if left[1] >= 0 or right[1] <= 0:
        raise ValueError(f"[gear] left_main must lie on the left (y < 0) and right_main on the "
                         f"right (y > 0); got {gear['left_main']!r} and {gear['right_main']!r}")
    corners = [nose[:2], right[:2], left[:2]]  # each edge has the c.g. on its positive side
    for p, q in zip(corners, corners[1:] + corners[:1], strict=True):
        if (q[0] - p[0]) * (-p[1]) - (q[1] - p[1]) * (-p[0]) <= 0:
            raise ValueError(f"[gear] nose, left_main and right_main: the centre of gravity "
                             f"(x = y = 0) must lie inside the triangle of the three wheels "
                             f"seen from above, or the aircraft tips over; got "
                             f"{gear['nose']!r}, {gear['left_main']!r}, {gear['right_main']!r}")
    behind = min(left[0], right[0])
    if not gear["tail"][0] < behind:
        raise ValueError(f"[gear] tail must lie behind the main wheels (x below "
                         f"{behind:g} m, the smaller x of [gear] left_main and right_main); "
                         f"got [{', '.join(f'{x:g}' for x in gear['tail'])}]"
                         f"{_default_note(defaulted)}")


def _default_note(defaulted: frozenset) -> str:
    """What a message about the tail adds when the tail took its default."""
    if ("gear", "tail") not in defaulted:
        return ""
    return (f" ([gear] tail is not given, and its default {TAIL_DEFAULT} gives this point; "
            f"give [gear] tail)")


def _fill_defaults(values: dict, defaulted: frozenset) -> None:
    """The optional keys of ``defaulted`` set to their defaults (:data:`OPTIONAL`), checked."""
    for section, key in sorted(defaulted):
        default = OPTIONAL[section][key]
        value = default(values) if callable(default) else default
        try:
            values[section][key] = _check(section, key, value)
        except ValueError as exc:  # the tail's default, from values that do not suit it
            raise ValueError(f"{exc}{_default_note(defaulted)}") from None


def _build(values: dict, source: str, defaulted: frozenset = frozenset()) -> AircraftParams:
    """Checked values → AircraftParams: the optional keys of ``defaulted`` set to their
    defaults, the inertia tensor from the radii of gyration, the derived checks done."""
    _fill_defaults(values, defaulted)
    inertia = _inertia(values)
    _check_derived(values, defaulted)
    return AircraftParams(values=values, inertia=inertia, source=source, defaulted=defaulted)


def as_params(params) -> AircraftParams:
    """``params`` (default: the shipped aircraft), checked to be an AircraftParams."""
    if params is None:
        return load_params()
    if not isinstance(params, AircraftParams):
        raise TypeError(f"params must be an AircraftParams (from load_params); got "
                        f"{type(params).__name__}")
    return params
