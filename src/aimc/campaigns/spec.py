"""A campaign's spec: the TOML file that says which landings to fly.

::

    [campaign]
    name = "light-turbulence"
    landings = 1000            # per cell
    seed = 1
    aircraft = "uav200"        # the shipped file, or a path to an aircraft TOML
    flare = true
    # jsbsim_aircraft = "c172x"  # optional: what the jsbsim engine flies (default: the export
    #                            # of `aircraft`)

    [grid]                     # cells = the Cartesian product of these lists
    controller = ["imc", "aimc", "pid"]
    wind = [[0, 0, 0], [6, 10, 0], [-6, -10, 0]]
    turbulence = ["light", "moderate"]
    fault = ["none", "elevator=0.5@h=30", "elevator=0.5@h=30+gyro-bias=0.01@t=40"]

``[campaign]``: ``name`` and ``landings`` (per cell, 1 to 10⁹) are required; ``seed`` (0 to
2⁶³ − 1, default 0), ``aircraft`` (default ``"uav200"``, the shipped file; a path is taken
relative to the spec's folder), ``flare`` (default true) and ``jsbsim_aircraft`` are optional:
the last names what cells of the ``jsbsim`` engine fly — a model shipped with JSBSim or the
directory of an exported aircraft (relative to the spec's folder), designed on JSBSim's own
trim and linearisation and flown on its default track; without it they fly the export of
``aircraft`` with ``aircraft``'s design, so that the two engines fly the same aircraft and
autopilot. ``[grid]``: lists of
``controller`` (``imc``, ``aimc``, ``pid``; default ``["aimc"]``), ``wind`` (NED m/s; default
calm), ``turbulence`` (``none``, ``light``, ``moderate``, ``severe``; default ``["none"]``),
``fault`` (the ``aimc landing --fault`` grammar, ``+`` joining several, ``none``; default
``["none"]``) and ``engine`` (``aimc``, our flight model, or ``jsbsim``; default ``["aimc"]``;
the JSBSim engine flies sensor faults only). The cells
are the product in that key order. ``[sample]`` draws each landing's mean wind instead of
listing it (then ``[grid] wind`` must be absent): the speed from a Weibull distribution of
``wind_scale`` (m/s, required) and ``wind_shape`` (default 2, the Rayleigh case usual for surface
winds), redrawn above ``wind_max`` (m/s, default 12, a little above the paper's 11.7 m/s: a
tailwind past about 14 m/s leaves the 45 m/s approach too slow to trim); the direction uniform;
no vertical wind.

Every key is checked when the spec is read, before any landing flies: an unknown or missing key,
a wrong type, a value out of range, a repeated grid value or a wind the aircraft cannot trim in
is refused with a message naming ``[table] key``.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..autoland.autopilot import INNER
from ..autoland.landing import initial_state
from ..autoland.track import StandardTrack
from ..uav.faults import SensorFault, check_faults, check_mass_changes, number_text, parse_faults
from ..uav.params import DEFAULT_FILE, AircraftParams, parse_params
from ..uav.wind import W20

#: The flight-dynamics engines a cell may name.
ENGINES = ("aimc", "jsbsim")
#: The most landings a cell may ask for.
MAX_LANDINGS = 10**9
SHIPPED = "uav200"

_CAMPAIGN_KEYS = ("name", "landings", "seed", "aircraft", "flare", "jsbsim_aircraft")
_GRID_KEYS = ("controller", "wind", "turbulence", "fault", "engine")
_SAMPLE_KEYS = ("wind_scale", "wind_shape", "wind_max")


@dataclass(frozen=True)
class Cell:
    """One cell of the grid: a controller, a mean wind (NED m/s; None when it is drawn per
    landing), a turbulence level, the faults (canonical text, ``none`` for none) and an engine."""

    controller: str
    wind: tuple[float, float, float] | None
    turbulence: str
    fault: str
    engine: str

    @property
    def wind_text(self) -> str:
        """``"6,10,0"``, or ``"sampled"``."""
        if self.wind is None:
            return "sampled"
        return ",".join(number_text(w) for w in self.wind)

    @property
    def label(self) -> str:
        """The cell in words, unique within a campaign."""
        return (f"{self.controller} wind={self.wind_text} turbulence={self.turbulence} "
                f"fault={self.fault} engine={self.engine}")

    @property
    def conditions(self) -> str:
        """The cell's values other than the controller: what its landings' seeds come from, so
        that every controller flies the same gusts and noise."""
        return (f"wind={self.wind_text} turbulence={self.turbulence} fault={self.fault} "
                f"engine={self.engine}")

    @property
    def ident(self) -> str:
        """A short name for files: 16 hex digits of the label's BLAKE2b hash."""
        return hashlib.blake2b(self.label.encode(), digest_size=8).hexdigest()

    def as_dict(self) -> dict:
        return {"label": self.label, "controller": self.controller, "wind": self.wind_text,
                "turbulence": self.turbulence, "fault": self.fault, "engine": self.engine}


@dataclass(frozen=True)
class WindSample:
    """The ``[sample]`` table: Weibull wind speeds (m/s) of ``scale`` and ``shape``, redrawn
    above ``maximum``; the direction uniform."""

    scale: float
    shape: float = 2.0
    maximum: float = 12.0


@dataclass(frozen=True)
class CampaignSpec:
    """A checked campaign spec (:func:`load_spec`). ``aircraft`` names the file (``uav200`` or
    the path as written), ``aircraft_text`` is its TOML, which workers parse, so that they need
    aimc but not the file."""

    name: str
    landings: int
    seed: int
    aircraft: str
    aircraft_text: str
    flare: bool
    cells: tuple[Cell, ...]
    sample: WindSample | None = None
    jsbsim_aircraft: str | None = None

    def params(self) -> AircraftParams:
        """The aircraft's parameters."""
        return parse_params(self.aircraft_text, self.aircraft)

    def identity(self) -> dict:
        """Everything that decides the landings except their number: two specs with the same
        identity fly the same landing i in every cell. The aircraft enters by its text's hash,
        so a moved file is the same aircraft and an edited one is not."""
        sample = None if self.sample is None else {
            "wind_scale": self.sample.scale, "wind_shape": self.sample.shape,
            "wind_max": self.sample.maximum}
        out = {"name": self.name, "seed": self.seed, "flare": self.flare,
               "aircraft_sha256": hashlib.sha256(self.aircraft_text.encode()).hexdigest(),
               "cells": [c.label for c in self.cells], "sample": sample}
        if self.jsbsim_aircraft is not None:  # absent otherwise: earlier campaigns stay equal
            out["jsbsim_aircraft"] = self.jsbsim_aircraft
        return out

    def to_json(self) -> dict:
        """The spec as the campaign directory keeps it (``campaign.json``)."""
        return {"name": self.name, "landings": self.landings, "seed": self.seed,
                "aircraft": self.aircraft, "jsbsim_aircraft": self.jsbsim_aircraft,
                "flare": self.flare, "identity": self.identity(),
                "cells": [c.as_dict() for c in self.cells]}


def load_spec(path) -> CampaignSpec:
    """Read and check a campaign spec file (the module docstring's form).

    Raises
    ------
    ValueError
        For a file that is missing or not TOML, and for any key that is wrong, naming
        ``[table] key`` and what is allowed.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"campaign spec {str(path)!r} is not a file")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"campaign spec {str(path)!r} is not valid TOML: {exc}") from None
    return parse_spec(raw, str(path), path.parent)


def parse_spec(raw: dict, source: str = "<spec>", folder=".") -> CampaignSpec:
    """:func:`load_spec` of the parsed TOML ``raw`` (``folder``: where an aircraft path is
    relative to)."""
    if not isinstance(raw, dict):
        raise TypeError(f"a campaign spec must be a table; got {type(raw).__name__}")
    _only(raw, ("campaign", "grid", "sample"), "", source)
    for table in ("campaign", "grid"):
        if table not in raw:
            raise ValueError(f"{source}: missing table [{table}]")
    for table in raw:
        if not isinstance(raw[table], dict):
            raise ValueError(f"{source}: [{table}] must be a table of keys")
    camp, grid, sample = raw["campaign"], raw["grid"], raw.get("sample")
    _only(camp, _CAMPAIGN_KEYS, "[campaign] ", source)
    _only(grid, _GRID_KEYS, "[grid] ", source)
    for key in ("name", "landings"):
        if key not in camp:
            raise ValueError(f"{source}: missing key [campaign] {key}")
    name = camp["name"]
    if not isinstance(name, str) or not name.strip() or len(name) > 200 or not name.isprintable():
        raise ValueError(f"{source}: [campaign] name must be a non-empty line of at most 200 "
                         f"printable characters; got {name!r}")
    landings = _integer(camp["landings"], "[campaign] landings", 1, MAX_LANDINGS, source)
    seed = _integer(camp.get("seed", 0), "[campaign] seed", 0, 2**63 - 1, source)
    flare = camp.get("flare", True)
    if not isinstance(flare, bool):
        raise ValueError(f"{source}: [campaign] flare must be true or false; got {flare!r}")
    aircraft, text = _aircraft(camp.get("aircraft", SHIPPED), source, Path(folder))
    try:
        params = parse_params(text, aircraft)
    except ValueError as exc:
        raise ValueError(f"{source}: [campaign] aircraft {aircraft!r}: {exc}") from None

    controllers = _values(grid, "controller", ["aimc"], source)
    for c in controllers:
        if c not in INNER:
            raise ValueError(f"{source}: [grid] controller must hold {', '.join(INNER)}; got "
                             f"{c!r}")
    turbulences = _values(grid, "turbulence", ["none"], source)
    for t in turbulences:
        if t not in W20:
            raise ValueError(f"{source}: [grid] turbulence must hold {', '.join(W20)}; got "
                             f"{t!r}")
    faults = [_fault(f, source, params.mass) for f in _values(grid, "fault", ["none"], source)]
    _unique(faults, "fault", source)
    engines = _values(grid, "engine", ["aimc"], source)
    for e in engines:
        if e not in ENGINES:
            raise ValueError(f"{source}: [grid] engine must hold {', '.join(ENGINES)} (the "
                             f"engines aimc has); got {e!r}")
    jsbsim_aircraft = _jsbsim_aircraft(camp.get("jsbsim_aircraft"), Path(folder), source)
    if "jsbsim" in engines:
        for f in faults:
            airframe = [x.spec for x in parse_faults(f) if not isinstance(x, SensorFault)]
            if airframe:
                raise ValueError(f"{source}: [grid] fault {f!r} with engine jsbsim: the JSBSim "
                                 f"engine flies sensor faults only; {', '.join(airframe)} "
                                 f"change our flight model's parameters")
    elif jsbsim_aircraft is not None:
        raise ValueError(f"{source}: [campaign] jsbsim_aircraft is set but [grid] engine has "
                         f"no jsbsim")
    if sample is not None:
        if "wind" in grid:
            raise ValueError(f"{source}: [grid] wind and [sample] both set the mean wind; keep "
                             f"one")
        sample = _sample(sample, source)
        winds = [None]
        extremes = [(sample.maximum, 0.0, 0.0), (-sample.maximum, 0.0, 0.0),
                    (0.0, sample.maximum, 0.0)]
        if jsbsim_aircraft is None or "aimc" in engines:
            _trimmable(params, extremes, "[sample] wind_max", source)
    else:
        winds = [_wind(w, source) for w in _values(grid, "wind", [[0.0, 0.0, 0.0]], source)]
        _unique(winds, "wind", source)
        if jsbsim_aircraft is None or "aimc" in engines:  # a JSBSim model trims when it flies
            _trimmable(params, winds, "[grid] wind", source)
    cells = tuple(Cell(c, w, t, f, e) for c, w, t, f, e in
                  itertools.product(controllers, winds, turbulences, faults, engines))
    return CampaignSpec(name=name, landings=landings, seed=seed, aircraft=aircraft,
                        aircraft_text=text, flare=flare, cells=cells, sample=sample,
                        jsbsim_aircraft=jsbsim_aircraft)


def _jsbsim_aircraft(value, folder: Path, source: str) -> str | None:
    """``[campaign] jsbsim_aircraft``: a JSBSim model name or an exported directory (as an
    absolute path), checked with :func:`aimc.jsbsim.locate`."""
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise ValueError(f"{source}: [campaign] jsbsim_aircraft must be the name of a model "
                         f"shipped with JSBSim or the directory of an exported aircraft; got "
                         f"{value!r}")
    from ..jsbsim.model import locate

    path = Path(value) if Path(value).is_absolute() else folder / value
    target = str(path.resolve()) if path.is_dir() else value
    try:
        locate(target)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: [campaign] jsbsim_aircraft: {exc}") from None
    return target


def _only(table: dict, keys: tuple, prefix: str, source: str) -> None:
    for key in table:
        if key not in keys:
            what = "table" if not prefix else "key"
            shown = f"[{key}]" if not prefix else f"{prefix}{key}"
            allowed = ", ".join(f"[{k}]" if not prefix else k for k in keys)
            raise ValueError(f"{source}: unknown {what} {shown}; expected {allowed}")


def _integer(value, name: str, low: int, high: int, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{source}: {name} must be an integer in [{low}, {high}]; got "
                         f"{value!r}")
    return value


def _number(value, name: str, source: str, low: float, high: float, open_low=False) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok:
        try:
            value = float(value)
        except OverflowError:  # an integer of hundreds of digits
            value, ok = math.inf, False
        ok = ok and math.isfinite(value) and (low < value if open_low else low <= value) and (
            value <= high)
    if not ok:
        bracket = "(" if open_low else "["
        raise ValueError(f"{source}: {name} must be a number in {bracket}{low:g}, {high:g}]; "
                         f"got {value!r}")
    return value


def _values(grid: dict, key: str, default: list, source: str) -> list:
    values = grid.get(key, default)
    if not isinstance(values, list) or not values:
        raise ValueError(f"{source}: [grid] {key} must be a non-empty list; got {values!r}")
    if key != "wind":
        for v in values:
            if not isinstance(v, str):
                raise ValueError(f"{source}: [grid] {key} must be a list of strings; got "
                                 f"{v!r}")
        _unique(values, key, source)
    return values


def _unique(values: list, key: str, source: str) -> None:
    seen = set()
    for v in values:
        if v in seen:
            raise ValueError(f"{source}: [grid] {key} lists {v!r} twice")
        seen.add(v)


def _fault(text: str, source: str, mass: float) -> str:
    """A cell's faults in canonical text, checked as they fly together on an aircraft of
    ``mass`` (kg): the composed factors, shifts and biases, and the mass changes."""
    try:
        faults = check_faults(parse_faults(text))
        check_mass_changes(faults, mass)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{source}: [grid] fault: {exc}") from None
    return "+".join(f.spec for f in faults) or "none"


#: The strongest mean wind a campaign may fly (m/s): twice the paper's 11.7 m/s and then some;
#: past it the 45 m/s approach is no longer a landing the autopilot is designed for.
MAX_CAMPAIGN_WIND = 25.0


def _wind(value, source: str) -> tuple[float, float, float]:
    if not (isinstance(value, list) and len(value) == 3):
        raise ValueError(f"{source}: [grid] wind must be a list of NED winds [n, e, d] (m/s); "
                         f"got {value!r}")
    w = tuple(_number(v, "[grid] wind", source, -MAX_CAMPAIGN_WIND, MAX_CAMPAIGN_WIND)
              for v in value)
    if math.hypot(*w) > MAX_CAMPAIGN_WIND:
        raise ValueError(f"{source}: [grid] wind must be at most {MAX_CAMPAIGN_WIND:g} m/s; got "
                         f"{list(w)} ({math.hypot(*w):.4g} m/s)")
    return w


def _sample(table: dict, source: str) -> WindSample:
    _only(table, _SAMPLE_KEYS, "[sample] ", source)
    if "wind_scale" not in table:
        raise ValueError(f"{source}: missing key [sample] wind_scale (m/s, the Weibull scale)")
    scale = _number(table["wind_scale"], "[sample] wind_scale", source, 0.0,
                    MAX_CAMPAIGN_WIND, open_low=True)
    shape = _number(table.get("wind_shape", 2.0), "[sample] wind_shape", source, 0.1, 20.0)
    maximum = _number(table.get("wind_max", 12.0), "[sample] wind_max", source, 0.0,
                      MAX_CAMPAIGN_WIND, open_low=True)
    try:
        kept = 1.0 - math.exp(-((maximum / scale) ** shape))
    except OverflowError:  # the maximum is far in the tail: it keeps all
        kept = 1.0
    if kept < 0.01:
        raise ValueError(f"{source}: [sample] wind_max = {maximum:g} m/s keeps {kept:.2%} of the "
                         f"Weibull({scale:g}, {shape:g}) speeds; it must keep at least 1 %")
    return WindSample(scale=scale, shape=shape, maximum=maximum)


def _aircraft(value, source: str, folder: Path) -> tuple[str, str]:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{source}: [campaign] aircraft must be {SHIPPED!r} or the path of an "
                         f"aircraft TOML; got {value!r}")
    if value == SHIPPED:
        return value, resources.files("aimc.data").joinpath(DEFAULT_FILE).read_text()
    try:
        path = Path(value) if Path(value).is_absolute() else folder / value
        if not path.is_file():
            raise OSError("not a file")
        return value, path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{source}: [campaign] aircraft {value!r} cannot be read as a text "
                         f"file ({path}): {exc}") from None


def _trimmable(params: AircraftParams, winds, key: str, source: str) -> None:
    track = StandardTrack()
    for w in winds:
        try:
            initial_state(params, w, track)
        except (ValueError, RuntimeError) as exc:
            raise ValueError(f"{source}: {key} {list(w)}: the aircraft cannot start the "
                             f"approach trimmed in it: {exc}") from None
