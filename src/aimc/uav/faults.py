"""In-flight faults: one-time changes of the aircraft or its sensors, at a time or a height.

Each fault is a small frozen object with a ``value`` and one trigger, ``at_time`` (s from the
aircraft's reset) or ``at_height`` (m, the centre of gravity's true height above the runway, the
first time it is at or below it). An :class:`~aimc.uav.Aircraft` built with ``faults=[...]``
checks the triggers member by member after every integration step (and at reset, so that
``at_time=0`` acts from the first step): each member of a batch triggers on its own state,
once. Faults compose: two that change the same quantity multiply (or add) their effects.

============================  ===========================================================
class (CLI kind)              effect from the trigger on
============================  ===========================================================
ElevatorEffectiveness         Cmδe, CLδe, CDδe × k (``elevator``, k > 0)
(``elevator``)
ElevatorRate                  elevator rate limit × k (``elevator-rate``, k > 0)
(``elevator-rate``)
CGShift (``cg``)              centre of gravity Δx/c aft (c the mean chord): the
                              aerodynamic moments are taken about the new centre of
                              gravity, the gear points move with it (they stay on the
                              airframe); inertia unchanged
MassChange (``mass``)         mass + Δm (kg; − a release), the inertia scaled with the mass
                              (the released mass distributed like the airframe's)
Icing (``icing``)             severity s in [0, 1]: CLα, the stall angle, CD0 and Cmδe
                              × 1 + s (F − 1), with F of :data:`ICING_FACTORS`
EngineThrust (``engine``)     thrust × k in [0, 1] (0: an engine failure)
GyroBias (``gyro-bias``)      rad/s added to the pitch-rate measurement ``q``
GyroDropout (``gyro-dropout``)  ``q`` holds its last value for the given seconds
AltimeterBias                 m added to the altimeter's ``agl`` (the flare's height)
(``altimeter-bias``)
AltimeterDropout              ``agl`` holds its last value for the given seconds
(``altimeter-dropout``)
============================  ===========================================================

:func:`parse_fault` reads the command-line form ``KIND=VALUE@t=SECONDS`` or
``KIND=VALUE@h=METRES``; :func:`parse_faults` several joined by ``+``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from .. import _checks
from .params import (
    P_ASTALL,
    P_C,
    P_CD0,
    P_CDDE,
    P_CLA,
    P_CLDE,
    P_CMDE,
    P_GEAR,
    P_IINV,
    P_IXX,
    P_IXZ,
    P_IYY,
    P_IZZ,
    P_MASS,
    P_RATE,
    P_T0,
    P_XCG,
)

#: Factors F at icing severity 1 (:class:`Icing`), from work on the NASA DHC-6 Twin Otter:
#:
#: * CLα × 0.90 and CD0 × 1.44 — the icing model C_iced = (1 + η k′) C of Bragg, Hutchison,
#:   Merret, Oltman & Pokhariyal, "Effect of ice accretion on aircraft flight dynamics", AIAA
#:   2000-0360, with the Twin Otter coefficients k′ of the University of Illinois implementation
#:   at its measured icing case (the reference η inferred, docs/faults.md);
#: * Cmδe × 0.88 — Ratvasky & Ranaudo, "Icing effects on aircraft stability and control
#:   determined from flight data", AIAA 93-0398 (artificial ice: elevator effectiveness −12 %);
#: * stall angle × 0.78 — derived: a 30 % loss of the maximum lift coefficient ("not unusual",
#:   FAA pilot guidance on flight in icing) with the lift slope × 0.90 and a zero-lift angle
#:   near 0 puts the stall at 0.70/0.90 of its angle.
ICING_FACTORS = {"CLalpha": 0.90, "alpha_stall_deg": 0.78, "CD0": 1.44, "Cmde": 0.88}
#: Range of a trigger time (s) and height (m).
TIME_RANGE = (0.0, 1.0e5)
HEIGHT_RANGE = (0.0, 2.0e4)
# The fault kinds' codes (:attr:`Fault.code`) in the compiled functions below, which change the
# parameters and the measurements for the object path (:class:`FaultSchedule`) and the compiled
# landing loop (:mod:`aimc.autoland.compiled`) alike.
(ELEVATOR, ELEVATOR_RATE, CG, MASS, ICING, ENGINE, BIAS, DROPOUT) = range(8)
_ICE_CLA, _ICE_ASTALL, _ICE_CD0, _ICE_CMDE = (ICING_FACTORS[k] for k in
                                              ("CLalpha", "alpha_stall_deg", "CD0", "Cmde"))


@njit(cache=True)
def _apply_fault(code, value, P, k):
    """The parameter change of a fault of kind ``code`` with ``value`` on row ``k`` of the
    parameter vectors P (the effects of the module docstring; a sensor fault changes none)."""
    if code == ELEVATOR:
        P[k, P_CMDE] *= value
        P[k, P_CLDE] *= value
        P[k, P_CDDE] *= value
    elif code == ELEVATOR_RATE:
        P[k, P_RATE] *= value
    elif code == CG:
        d = value * P[k, P_C]
        P[k, P_XCG] += d
        for i in range(4):
            P[k, P_GEAR + 3 * i] += d
    elif code == MASS:
        f = (P[k, P_MASS] + value) / P[k, P_MASS]
        P[k, P_MASS] *= f
        for col in (P_IXX, P_IYY, P_IZZ, P_IXZ):
            P[k, col] *= f
        for col in range(P_IINV, P_IINV + 9):
            P[k, col] /= f
    elif code == ICING:
        P[k, P_CLA] *= 1.0 + value * (_ICE_CLA - 1.0)
        P[k, P_ASTALL] *= 1.0 + value * (_ICE_ASTALL - 1.0)
        P[k, P_CD0] *= 1.0 + value * (_ICE_CD0 - 1.0)
        P[k, P_CMDE] *= 1.0 + value * (_ICE_CMDE - 1.0)
    elif code == ENGINE:
        P[k, P_T0] *= value


@njit(cache=True)
def _trigger_faults(codes, values, times, heights, dt, time, height, triggered_at, P):
    """Trigger every fault a member meets now for the first time (time ≥ its time less a
    thousandth of a step ``dt``, or ``height`` (N,) ≤ its height), in the order of the faults:
    its time into ``triggered_at`` (len(faults), N) and its change into the member's row of P
    (:func:`_apply_fault`). Returns how many triggered."""
    n = 0
    for i in range(codes.shape[0]):
        for k in range(height.shape[0]):
            if ((time >= times[i] - 1e-3 * dt) or (height[k] <= heights[i])) and \
                    math.isnan(triggered_at[i, k]):
                triggered_at[i, k] = time
                _apply_fault(codes[i], values[i], P, k)
                n += 1
    return n


@njit(cache=True)
def _sensor_fault(col, holds, value, triggered_at, seen, last, time):
    """One sensor fault on one sample of its signal ``col`` (N,), in place: ``value`` added
    from the trigger on, or (``holds``) the value of the last sample before the trigger (nan
    included) held for ``value`` s — a dropout from the first sample on holds that first
    sample. ``triggered_at``, ``seen`` and ``last`` (N,) are the fault's rows of
    :class:`FaultSchedule`."""
    for k in range(col.shape[0]):
        on = not math.isnan(triggered_at[k])
        if holds:
            hold = on and time < triggered_at[k] + value - 1e-9 and seen[k]
            if hold:
                col[k] = last[k]
            else:
                last[k] = col[k]
            seen[k] = True
        elif on:
            col[k] += value


@dataclass(frozen=True)
class Fault:
    """A change of the aircraft or its sensors, once, at ``at_time`` (s) or ``at_height`` (m:
    the centre of gravity's height above the runway, at or below), exactly one of the two."""

    value: float
    at_time: float | None = None
    at_height: float | None = None
    #: The command-line name and the allowed range of the value (for messages).
    kind: ClassVar[str] = ""
    allowed: ClassVar[str] = "finite"

    def __post_init__(self):
        name = f"{type(self).__name__}.value"
        object.__setattr__(self, "value", _checks.real(name, self.value))
        if not self._valid(self.value):
            raise ValueError(f"{name} ({self.kind}) must be {self.allowed}; got {self.value:g}")
        if (self.at_time is None) == (self.at_height is None):
            raise ValueError(f"{type(self).__name__} needs exactly one trigger, at_time (s) or "
                             f"at_height (m); got at_time={self.at_time!r}, "
                             f"at_height={self.at_height!r}")
        if self.at_time is not None:
            object.__setattr__(self, "at_time", _checks.in_range(
                "at_time", self.at_time, *TIME_RANGE))
        else:
            object.__setattr__(self, "at_height", _checks.in_range(
                "at_height", self.at_height, *HEIGHT_RANGE))

    def _valid(self, x: float) -> bool:
        return True

    @property
    def spec(self) -> str:
        """The fault in the command-line grammar, e.g. ``elevator=0.5@h=30``."""
        when = (f"t={number_text(self.at_time)}" if self.at_time is not None
                else f"h={number_text(self.at_height)}")
        return f"{self.kind}={number_text(self.value)}@{when}"

    #: The kind's code in the compiled functions (:func:`_apply_fault`; -1: none).
    code: ClassVar[int] = -1

    def apply(self, P: np.ndarray) -> None:
        """Change the parameter rows P (m, N_PARAMS) in place (sensor faults change none)."""
        for k in range(P.shape[0]):
            _apply_fault(self.code, self.value, P, k)


def number_text(x: float) -> str:
    """``x`` short (``:g``) where that reads back exactly, else in full (``repr``): how a
    fault's spec, and a campaign cell's wind, spell their numbers."""
    short = f"{x:g}"
    return short if float(short) == x else repr(x)


class _Factor(Fault):
    allowed: ClassVar[str] = "a factor in (0, 100]"

    def _valid(self, x: float) -> bool:
        return 0.0 < x <= 100.0


@dataclass(frozen=True)
class ElevatorEffectiveness(_Factor):
    """Cmδe, CLδe and CDδe × ``value`` (a damaged surface for k < 1, a larger one for k > 1)."""

    kind: ClassVar[str] = "elevator"

    code: ClassVar[int] = ELEVATOR


@dataclass(frozen=True)
class ElevatorRate(_Factor):
    """The elevator's rate limit × ``value`` (a weak or jammed-slow actuator for k < 1)."""

    kind: ClassVar[str] = "elevator-rate"

    code: ClassVar[int] = ELEVATOR_RATE


@dataclass(frozen=True)
class CGShift(Fault):
    """The centre of gravity moves ``value`` × the mean chord aft (− forward): the aerodynamic
    moments are taken about the new centre of gravity (``P_XCG``) and the contact points, fixed
    on the airframe, are that much further forward of it. The inertia is kept."""

    kind: ClassVar[str] = "cg"
    allowed: ClassVar[str] = "in [-0.5, 0.5] chords (+ aft)"

    def _valid(self, x):
        return -0.5 <= x <= 0.5

    code: ClassVar[int] = CG


@dataclass(frozen=True)
class MassChange(Fault):
    """The mass changes by ``value`` kg (− for a release) and the inertia with it in
    proportion; the aircraft must keep at least a tenth of its mass and become at most ten times
    as heavy (:data:`MASS_FRACTIONS`, checked by the :class:`~aimc.uav.Aircraft` that flies
    it: :func:`check_mass_changes`)."""

    kind: ClassVar[str] = "mass"
    allowed: ClassVar[str] = "finite (kg)"

    code: ClassVar[int] = MASS


@dataclass(frozen=True)
class Icing(Fault):
    """Airframe ice of severity ``value`` in [0, 1]: CLα, the stall angle, CD0 and Cmδe each ×
    1 + s (F − 1), F from :data:`ICING_FACTORS` (published icing studies, cited there)."""

    kind: ClassVar[str] = "icing"
    allowed: ClassVar[str] = "a severity in [0, 1]"

    def _valid(self, x):
        return 0.0 <= x <= 1.0

    code: ClassVar[int] = ICING


@dataclass(frozen=True)
class EngineThrust(Fault):
    """The engine's thrust × ``value`` in [0, 1] (0: an engine failure)."""

    kind: ClassVar[str] = "engine"
    allowed: ClassVar[str] = "a thrust factor in [0, 1]"

    def _valid(self, x):
        return 0.0 <= x <= 1.0

    code: ClassVar[int] = ENGINE


class SensorFault(Fault):
    """A fault of one measured signal (``signal``, a name of :data:`aimc.uav.sensors.SIGNALS`)."""

    signal: ClassVar[str] = ""
    #: True: the signal holds its last value for ``value`` seconds; False: ``value`` is added.
    holds: ClassVar[bool] = False
    code: ClassVar[int] = BIAS


class _Bias(SensorFault):
    """``value`` added to the signal from the trigger on, at most ``limit`` in magnitude."""

    limit: ClassVar[float] = 0.0

    def _valid(self, x):
        return abs(x) <= self.limit


class _Dropout(SensorFault):
    """The signal holds its last value for ``value`` seconds."""

    allowed: ClassVar[str] = "a duration in (0, 1000] s"
    holds: ClassVar[bool] = True
    code: ClassVar[int] = DROPOUT

    def _valid(self, x):
        return 0.0 < x <= 1000.0


@dataclass(frozen=True)
class GyroBias(_Bias):
    """``value`` rad/s added to the pitch-rate measurement from the trigger on."""

    kind: ClassVar[str] = "gyro-bias"
    allowed: ClassVar[str] = "in [-1, 1] rad/s"
    signal: ClassVar[str] = "q"
    limit: ClassVar[float] = 1.0


@dataclass(frozen=True)
class GyroDropout(_Dropout):
    """The pitch-rate measurement holds its last value for ``value`` seconds."""

    kind: ClassVar[str] = "gyro-dropout"
    signal: ClassVar[str] = "q"


@dataclass(frozen=True)
class AltimeterBias(_Bias):
    """``value`` m added to the altimeter's height above ground from the trigger on."""

    kind: ClassVar[str] = "altimeter-bias"
    allowed: ClassVar[str] = "in [-100, 100] m"
    signal: ClassVar[str] = "agl"
    limit: ClassVar[float] = 100.0


@dataclass(frozen=True)
class AltimeterDropout(_Dropout):
    """The altimeter holds its last value for ``value`` seconds."""

    kind: ClassVar[str] = "altimeter-dropout"
    signal: ClassVar[str] = "agl"


#: The fault classes by their command-line kind.
KINDS = {cls.kind: cls for cls in (ElevatorEffectiveness, ElevatorRate, CGShift, MassChange,
                                    Icing, EngineThrust, GyroBias, GyroDropout, AltimeterBias,
                                    AltimeterDropout)}


def _float(text: str) -> float | None:
    """``text`` as Python's float() reads it, or None."""
    try:
        return float(text)
    except ValueError:
        return None

_SPEC = re.compile(r"^(?P<kind>[a-z-]+)=(?P<value>[^@]*)@(?P<when>[th])=(?P<at>.*)$")


def parse_fault(spec: str) -> Fault:
    """The fault of ``KIND=VALUE@t=SECONDS`` or ``KIND=VALUE@h=METRES`` (KIND one of
    :data:`KINDS`), e.g. ``elevator=0.5@h=30``.

    Raises
    ------
    ValueError
        Naming the part of the spec that is wrong (the kind, the value, the trigger) and what
        it may be.
    """
    if not isinstance(spec, str):
        raise TypeError(f"a fault spec must be a string; got {spec!r}")
    text = spec.strip()
    form = ("KIND=VALUE@t=SECONDS or KIND=VALUE@h=METRES, e.g. elevator=0.5@h=30 (kinds: "
            f"{', '.join(KINDS)})")
    what, at_sign, trigger = text.partition("@")
    kind, eq, value = what.partition("=")
    if not (at_sign and eq):
        raise ValueError(f"fault {spec!r}: expected {form}")
    kind = kind.strip()
    if kind not in KINDS:
        raise ValueError(f"fault {spec!r}: unknown kind {kind!r}; kinds: {', '.join(KINDS)}")
    cls = KINDS[kind]
    x = _float(value)
    if x is None:
        raise ValueError(f"fault {spec!r}: the value {value.strip()!r} of {kind} is not a "
                         f"number (it must be {cls.allowed})")
    when, eq, at = trigger.partition("=")
    if when.strip() not in ("t", "h") or not eq:
        raise ValueError(f"fault {spec!r}: the trigger {trigger.strip()!r} must be "
                         "t=SECONDS (a time) or h=METRES (a height)")
    y = _float(at)
    if y is None:
        name = "time t (s)" if when.strip() == "t" else "height h (m)"
        raise ValueError(f"fault {spec!r}: the trigger {name} {at.strip()!r} is not a number")
    trigger_arg = {"at_time" if when.strip() == "t" else "at_height": y}
    try:
        return cls(x, **trigger_arg)
    except ValueError as err:
        raise ValueError(f"fault {spec!r}: {err}") from None


def parse_faults(spec: str) -> list[Fault]:
    """Several faults joined by ``+`` (``elevator=0.5@h=30+gyro-bias=0.01@t=40``); ``none``
    or an empty string for none."""
    if not isinstance(spec, str):
        raise TypeError(f"a fault spec must be a string; got {spec!r}")
    if spec.strip() in ("", "none"):
        return []
    return [parse_fault(part) for part in re.split(r"\+(?=[a-z])", spec.strip())]


def check_faults(faults) -> tuple[Fault, ...]:
    """``faults`` (None or an iterable of :class:`Fault`) as a tuple, or a TypeError naming
    the entry that is not a fault."""
    if faults is None:
        return ()
    if isinstance(faults, Fault):
        faults = [faults]
    try:
        out = None if isinstance(faults, str | bytes) else tuple(faults)
    except TypeError:
        out = None
    if out is None:
        raise TypeError("faults must be a list of Fault objects (parse_faults reads the "
                        f"command-line form); got {faults!r}")
    for i, f in enumerate(out):
        if not isinstance(f, Fault):
            raise TypeError(f"faults[{i}] must be a Fault (e.g. ElevatorEffectiveness(0.5, "
                            f"at_height=30.0)); got {f!r}")
    for cls, how in _COMPOSED.items():
        same = [f for f in out if type(f) is cls]
        if len(same) < 2:
            continue
        values = [f.value for f in same]
        for extreme in _extremes(how, values):
            if not same[0]._valid(extreme):
                raise ValueError(f"faults {' + '.join(f.spec for f in same)}: together they can "
                                 f"make {cls.kind} {extreme:g} (the {how} of "
                                 f"{_EXTREME_WORDS[how]}); it must be {cls.allowed}")
    icing = [f for f in out if isinstance(f, Icing)]
    if len(icing) > 1:
        for name, factor in ICING_FACTORS.items():
            combined = math.prod(1.0 + f.value * (factor - 1.0) for f in icing)
            if not min(1.0, factor) - 1e-12 <= combined <= max(1.0, factor) + 1e-12:
                raise ValueError(
                    f"faults {' + '.join(f.spec for f in icing)}: together they scale {name} "
                    f"by {combined:.6g}, beyond the {factor:g} of the worst ice (severity 1)")
    return out


def _extremes(how: str, values: list[float]) -> tuple[float, float]:
    """The two most extreme values of ``how`` ("product" or "sum") over the faults of one kind
    that may have triggered at some moment (any subset of them: the triggers come at their own
    times and heights): the product of the factors below 1 and of those above, or the sum of
    the negative values and of the positive ones."""
    if how == "product":
        return (math.prod(v for v in values if v < 1.0), math.prod(v for v in values if v > 1.0))
    return (math.fsum(v for v in values if v < 0.0), math.fsum(v for v in values if v > 0.0))


#: How the faults of one kind compose (their effects multiply or add), held by
#: :func:`check_faults` to the kind's own range at every moment: whichever of them have
#: triggered (:func:`_extremes`). Icing composes as its factors do (each coefficient within the
#: worst ice's factor), a mass change is held to :data:`MASS_FRACTIONS` of the aircraft's mass
#: (:func:`check_mass_changes`), and thrust factors in [0, 1] and drop-outs cannot leave their
#: ranges.
_COMPOSED = {ElevatorEffectiveness: "product", ElevatorRate: "product", CGShift: "sum",
             GyroBias: "sum", AltimeterBias: "sum"}
_EXTREME_WORDS = {"product": "the factors below 1 or of those above",
                  "sum": "the negative values or of the positive ones"}

#: The lightest and the heaviest an aircraft may be made by its mass changes, as fractions of
#: its mass.
MASS_FRACTIONS = (0.1, 10.0)


def check_mass_changes(faults, mass: float) -> tuple[float, float]:
    """The lightest and the heaviest (as fractions of ``mass``, kg) that the
    :class:`MassChange` faults of ``faults`` can make the aircraft: every release applied and
    no addition, every addition and no release. Raises ValueError if either lies outside
    :data:`MASS_FRACTIONS`."""
    changes = [f.value for f in check_faults(faults) if isinstance(f, MassChange)]
    released, added = _extremes("sum", changes)
    lightest, heaviest = (mass + released) / mass, (mass + added) / mass
    lo, hi = MASS_FRACTIONS
    if lightest < lo:
        raise ValueError(f"faults: the mass changes leave {lightest * mass:.6g} kg of the "
                         f"{mass:g} kg aircraft; they must leave at least {lo:g} of it")
    if heaviest > hi:
        raise ValueError(f"faults: the mass changes make the {mass:g} kg aircraft "
                         f"{heaviest * mass:.6g} kg; they may make it at most {hi:g} times "
                         f"as heavy")
    return lightest, heaviest


class FaultSchedule:
    """The faults of a batch of N aircraft: which member has met which trigger, the parameter
    changes to apply and the sensor faults on the measurements. Used by
    :class:`~aimc.uav.Aircraft`; ``triggered_at`` (len(faults), N) holds the time (s) each
    member met each trigger (nan before)."""

    def __init__(self, faults, batch: int, dt: float):
        self.faults = check_faults(faults)
        self.batch, self.dt = batch, dt
        self._times = np.array([math.inf if f.at_time is None else f.at_time
                                for f in self.faults])
        self._heights = np.array([-math.inf if f.at_height is None else f.at_height
                                  for f in self.faults])
        #: The faults' kinds (:attr:`Fault.code`) and values, as the compiled functions take
        #: them.
        self.codes = np.array([f.code for f in self.faults], dtype=np.int64)
        self.values = np.array([f.value for f in self.faults], dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget every trigger."""
        n = len(self.faults)
        self.triggered_at = np.full((n, self.batch), np.nan)
        self._seen = np.zeros((n, self.batch), dtype=bool)
        self._last = np.full((n, self.batch), np.nan)

    def mass_factor(self, mass: float) -> float:
        """The smallest mass, as a fraction of ``mass`` (kg), that the mass changes can leave
        (every release applied, no addition; :func:`check_mass_changes`, which also holds both
        extremes to :data:`MASS_FRACTIONS`)."""
        return check_mass_changes(self.faults, mass)[0]

    def check(self, time: float, height: np.ndarray, P: np.ndarray) -> None:
        """Trigger every fault whose condition a member meets now for the first time (time
        ≥ at_time less a thousandth of a step, or height ≤ at_height), applying the parameter
        faults to that member's row of P (N, N_PARAMS) (:func:`_trigger_faults`)."""
        if self.faults:
            _trigger_faults(self.codes, self.values, self._times, self._heights, self.dt,
                           float(time), np.ascontiguousarray(height, dtype=float),
                           self.triggered_at, P)

    def measure(self, m: dict, time: float) -> None:
        """The sensor faults on one sample ``m`` (the dict of
        :meth:`~aimc.uav.Aircraft.measure`, (N,) arrays), in place: a bias added from the
        trigger on, a dropout holding the last value before it for its duration
        (:func:`_sensor_fault`)."""
        for i, f in enumerate(self.faults):
            if isinstance(f, SensorFault):
                _sensor_fault(m[f.signal], f.holds, f.value, self.triggered_at[i], self._seen[i],
                             self._last[i], float(time))
