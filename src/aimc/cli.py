"""The ``aimc`` command line. ``aimc --help`` lists the subcommands; docs/cli.md documents every
option, its allowed range and the exit codes.

Exit codes: 0 success; 1 the command ran but failed (no touchdown, results that could not be
written, an internal error); 2 a usage error, reported before any work is done where possible
(an option out of range, an unusable ``--out``, an input the library refuses); 130 interrupted
(Ctrl-C, or SIGTERM during ``aimc campaign run``). A closed standard output
(``aimc design | head -1``) ends the command quietly with 0.
Every failure is one line on standard error, ``aimc COMMAND: error: ...``, never a traceback
(``AIMC_TRACEBACK=1`` shows the traceback of an internal error).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .experiments.report import markdown_table

# -- exit codes -------------------------------------------------------------------------------

OK = 0
FAILED = 1  # the command ran and failed: no touchdown, results not written, internal error
USAGE = 2  # an option out of range, an unusable --out, an input the library refuses
INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)

SEED_LIMIT = 2**63  # seeds are 0 <= seed < 2**63 (numpy's and our int64 seed arithmetic)
MAX_STEPS = 10**5
MAX_LANDINGS = 10**5
#: The fault kinds of ``--fault`` (:data:`aimc.uav.faults.KINDS`).
FAULT_KINDS = ("elevator", "elevator-rate", "cg", "mass", "icing", "engine", "gyro-bias",
               "gyro-dropout", "altimeter-bias", "altimeter-dropout")
MAX_NOISE = 1e6
F0_RANGE = (1e-6, 1e12)
FOPTD_GAIN = (1e-6, 1e6)  # |K|
FOPTD_TIME = (1e-6, 1e6)  # T and θ, s
MAX_WIND = 100.0  # m/s, per NED component
MAX_WORKERS = 1024
MAX_CHUNK = 2047  # aimc.campaigns.chunk.MAX_CHUNK (a test keeps them equal)
DEFAULT_CHUNK = 500  # aimc.campaigns.runner.DEFAULT_CHUNK
#: The flight-dynamics engines of ``aimc landing --engine`` (:data:`aimc.autoland.landing.ENGINES`).
ENGINES = ("aimc", "jsbsim")
#: ``--name``: the name of an exported JSBSim aircraft (:func:`aimc.jsbsim.export_jsbsim`'s rule).
JSBSIM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class CommandError(Exception):
    """A failure the command reports as one line ``aimc COMMAND: error: MESSAGE``."""

    def __init__(self, message: str, code: int = USAGE):
        super().__init__(message)
        self.code = code


def _one_line(text: str, limit: int = 400) -> str:
    """``text`` on one line (control characters escaped, runs of white space collapsed) and
    at most ``limit`` characters long."""
    text = re.sub(r"\s*\n\s*", " ", str(text).strip())
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _say_error(prog: str, message: str) -> None:
    print(f"{prog}: error: {_one_line(message)}", file=sys.stderr)


# -- JSON -------------------------------------------------------------------------------------


def _plain(obj):
    """``obj`` as plain JSON values: numpy arrays and scalars unpacked, tuples as lists and
    every non-finite float (nan, ±inf) as None, so that it prints as ``null``."""
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        obj = obj.tolist()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def _print_json(obj) -> None:
    """Print ``obj`` as standard JSON (RFC 8259: no NaN or Infinity tokens)."""
    print(json.dumps(_plain(obj), allow_nan=False, indent=2))


# -- option types: each parses one command-line string or raises ArgumentTypeError -------------


#: A number as the docs write one: decimal ASCII digits, a sign, a point and an exponent (or
#: inf and nan, which the ranges then refuse); Python's float() and int() also read other
#: scripts' digits and underscores between digits.
_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity|nan)",
                      re.IGNORECASE | re.ASCII)
_INTEGER = re.compile(r"[+-]?\d+", re.ASCII)


def _number(text: str) -> float:
    t = text.strip()
    if not _DECIMAL.fullmatch(t):
        raise argparse.ArgumentTypeError(f"expected a number; got {t!r}")
    return float(t)


def _integer(text: str, what: str) -> int:
    t = text.strip()
    try:
        if _INTEGER.fullmatch(t):
            return int(t)
    except ValueError:  # more digits than Python converts (sys.get_int_max_str_digits)
        pass
    raise argparse.ArgumentTypeError(f"must be {what}; got {t[:40]!r}"
                                     + (" (shortened)" if len(t) > 40 else ""))


def int_range(low: int, high: int, what: str | None = None) -> Callable[[str], int]:
    """An option type: an integer with ``low <= value <= high``."""
    what = what or f"an integer from {low} to {high}"

    def parse(text: str) -> int:
        k = _integer(text, what)
        if not low <= k <= high:
            raise argparse.ArgumentTypeError(f"must be {what}; got {text.strip()!r}")
        return k

    parse.__name__ = "integer"
    return parse


def float_range(low: float, high: float) -> Callable[[str], float]:
    """An option type: a finite number with ``low <= value <= high``."""

    def parse(text: str) -> float:
        x = _number(text)
        if not low <= x <= high:  # also refuses nan
            raise argparse.ArgumentTypeError(
                f"must be a finite number from {low:g} to {high:g}; got {text.strip()!r}")
        return x

    parse.__name__ = "number"
    return parse


seed = int_range(0, SEED_LIMIT - 1, f"an integer with 0 <= seed < 2**63 (= {SEED_LIMIT})")


def wind(text: str) -> tuple[float, float, float]:
    """``N,E,D``: three finite numbers (m/s), each within ±MAX_WIND."""
    parts = text.strip().split(",")
    form = f"N,E,D: three numbers in m/s, each from {-MAX_WIND:g} to {MAX_WIND:g}"
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"must be {form}; got {text.strip()!r}")
    if not all(_DECIMAL.fullmatch(p.strip()) for p in parts):
        raise argparse.ArgumentTypeError(f"must be {form}; got {text.strip()!r}")
    values = tuple(float(p) for p in parts)
    if not all(-MAX_WIND <= v <= MAX_WIND for v in values):
        raise argparse.ArgumentTypeError(f"must be {form}; got {text.strip()!r}")
    return values


def fault_spec(text: str) -> tuple:
    """``KIND=VALUE@t=SECONDS`` or ``KIND=VALUE@h=METRES``, several joined by ``+``
    (:func:`aimc.uav.faults.parse_faults`): a tuple of faults."""
    from .uav.faults import parse_faults

    try:
        faults = tuple(parse_faults(text))
    except (ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if not faults:
        raise argparse.ArgumentTypeError(f"expected a fault, e.g. elevator=0.5@h=30; got "
                                         f"{text!r}")
    return faults


def choice(text: str) -> str:
    """Choices compare without surrounding white space."""
    return text.strip()


class OutDir:
    """The directory named by ``--out``.

    Parsing checks what can be checked without touching the file system: the name is not
    empty, neither it nor a parent is an existing file. :meth:`prepare`, called before the work,
    creates the directory and a temporary file in it (then removes the file);
    :meth:`rollback` removes the directories it created, if they are still empty.
    """

    def __init__(self, text: str):
        if text == "":
            raise argparse.ArgumentTypeError("must name a directory; got an empty string")
        if "\0" in text:
            raise argparse.ArgumentTypeError(f"must not contain a NUL character; got {text!r}")
        self.path = Path(text)
        self._created: list[Path] = []
        try:
            for p in (self.path, *self.path.parents):
                if p.is_dir():
                    break
                if p.exists() or p.is_symlink():
                    raise argparse.ArgumentTypeError(
                        f"{str(p)!r} is a file, not a directory" if p == self.path else
                        f"{str(p)!r} is a file, so the directory {text!r} cannot be created")
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"cannot use {text!r}: {_reason(exc)}") from None

    def __repr__(self) -> str:
        return f"OutDir({str(self.path)!r})"

    def prepare(self) -> None:
        """Create the directory and check that a file can be written in it, or raise
        :class:`CommandError` (and leave nothing behind)."""
        try:
            for p in reversed((self.path, *self.path.parents)):  # the root first
                if not p.is_dir():
                    p.mkdir()
                    self._created.append(p)
            fd, probe = tempfile.mkstemp(dir=self.path, prefix=".aimc-write-test-")
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            self.rollback()
            raise CommandError(f"argument --out: cannot write in {str(self.path)!r}: "
                               f"{_reason(exc)}") from None

    def rollback(self) -> None:
        """Remove the directories :meth:`prepare` created, deepest first, if still empty."""
        while self._created:
            try:
                self._created.pop().rmdir()
            except OSError:
                break  # not empty: something was written; keep it and its parents


def out_dir(text: str) -> OutDir:
    return OutDir(text)


out_dir.__name__ = "directory"


def params_file(text: str) -> Path:
    """An existing, readable TOML file."""
    if text == "":
        raise argparse.ArgumentTypeError("must name a TOML file; got an empty string")
    path = Path(text)
    try:
        if not path.is_file():
            what = "is a directory" if path.is_dir() else "does not exist"
            raise argparse.ArgumentTypeError(f"{text!r} {what}; expected a TOML file")
        tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"cannot read {text!r}: {_reason(exc)}") from None
    except UnicodeDecodeError:
        raise argparse.ArgumentTypeError(f"{text!r} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is not valid TOML: {exc}") from None
    except ValueError as exc:  # e.g. a NUL character in the name
        raise argparse.ArgumentTypeError(f"cannot use {text!r}: {exc}") from None
    return path


def jsbsim_aircraft(text: str) -> str:
    """``--aircraft``: a JSBSim model name or a directory, not empty and without a NUL character
    (what it names is checked by :func:`_locate_aircraft` once ``--engine`` is known)."""
    if text == "":
        raise argparse.ArgumentTypeError("must name a model shipped with JSBSim or an exported "
                                         "aircraft directory; got an empty string")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"must not contain a NUL character; got {text!r}")
    return text


jsbsim_aircraft.__name__ = "aircraft"


def export_directory(text: str) -> Path:
    """``--export-jsbsim``: a directory name, not empty and without a NUL character (the export
    checks that it is, or can be made, a writable directory)."""
    if text == "":
        raise argparse.ArgumentTypeError("must name a directory; got an empty string")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"must not contain a NUL character; got {text!r}")
    return Path(text)


export_directory.__name__ = "directory"


def jsbsim_name(text: str) -> str:
    """``--name``: a simple identifier (ASCII letters, digits and underscores, not starting with
    a digit), the exported aircraft's folder and file name."""
    from .jsbsim.export import MAX_NAME

    if not JSBSIM_NAME.fullmatch(text) or len(text) > MAX_NAME:
        raise argparse.ArgumentTypeError(f"must be a simple identifier (ASCII letters, digits and "
                                         f"underscores, not starting with a digit) of at most "
                                         f"{MAX_NAME} characters; got {text!r}")
    return text


jsbsim_name.__name__ = "name"


def scheduler_address(text: str) -> str:
    """A Dask scheduler's address, ``tcp://host:port`` (or another protocol Dask speaks)."""
    text = text.strip()
    m = re.fullmatch(r"[a-z][a-z0-9+.-]*://[^\s/:@?#\[\]]+(?::(\d{1,5}))?/?", text)
    if not m or (m.group(1) is not None and not 1 <= int(m.group(1)) <= 65535):
        raise argparse.ArgumentTypeError(f"must be a scheduler address PROTOCOL://HOST[:PORT] "
                                         f"(port 1 to 65535) such as tcp://host:8786; got "
                                         f"{text!r}")
    return text


def campaign_directory(text: str) -> Path:
    """An existing directory holding a campaign (its ``campaign.json``)."""
    if text == "":
        raise argparse.ArgumentTypeError("must name a campaign directory; got an empty string")
    path = Path(text)
    try:
        if not (path / "campaign.json").is_file():
            what = "does not exist" if not path.exists() else "has no campaign.json"
            raise argparse.ArgumentTypeError(f"{text!r} {what}; expected a campaign directory "
                                             "(aimc campaign run --out)")
    except (OSError, ValueError) as exc:
        raise argparse.ArgumentTypeError(f"cannot use {text!r}: {exc}") from None
    return path


class _FOPTD(argparse.Action):
    """``--foptd K T THETA``: 1e-6 <= |K| <= 1e6, 1e-6 <= T, THETA <= 1e6 (s)."""

    def __call__(self, parser, namespace, values, option_string=None):
        rules = (("K", *FOPTD_GAIN, True), ("T", *FOPTD_TIME, False),
                 ("THETA", *FOPTD_TIME, False))
        out = []
        for text, (name, low, high, signed) in zip(values, rules, strict=True):
            try:
                x = _number(text)
            except argparse.ArgumentTypeError:
                x = math.nan
            if not low <= (abs(x) if signed else x) <= high:
                allowed = (f"{low:g} <= |K| <= {high:g}" if signed else
                           f"{low:g} <= {name} <= {high:g} s")
                raise argparse.ArgumentError(self, f"{name} must be a number with {allowed}; "
                                                   f"got {text.strip()!r}")
            out.append(x)
        setattr(namespace, self.dest, out)


# -- the parser -------------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """argparse that reports an error as one line: ``PROG: error: MESSAGE``."""

    def error(self, message):
        self.exit(USAGE, f"{self.prog}: error: {_one_line(message)}\n")


#: Options whose values are numbers, and how many values each takes.
_NUMERIC_OPTIONS = {"--foptd": 3, "--noise-std": 1, "--output-noise-std": 1, "--seed": 1,
                    "--steps": 1, "--period": 1, "--f0": 1, "--wind": 1, "--landings": 1,
                    "--target-landings": 1, "--workers": 1, "--chunk": 1}
_NUMBER_LIKE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _protect_negative_numbers(argv: list[str]) -> list[str]:
    """Let the values of numeric options start with a minus sign: ``--wind -6,-10,0``,
    ``--foptd -2 10 1``, ``--noise-std -1e-3`` (refused as out of range, not as a missing
    value). argparse would take such a token for an option unless it is a plain decimal; with a
    leading space it is a value (the numeric option types strip it)."""
    out, pending = [], 0
    for a in argv:
        if pending:
            out.append(f" {a}" if _NUMBER_LIKE.match(a) else a)
            pending -= 1
        else:
            out.append(a)
            pending = _NUMERIC_OPTIONS.get(a, 0)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="aimc",
        description="Adaptive internal model control: design, adaptation and the paper's "
                    "studies. Exit codes: 0 success, 1 failure (no touchdown, results not "
                    "written), 2 usage error, 130 interrupted.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    seed_help = "0 <= N < 2**63"

    d = sub.add_parser("design", help="IMC, IMC-PID and baseline tuning rules with their margins")
    d.add_argument("--foptd", nargs=3, action=_FOPTD, metavar=("K", "T", "THETA"),
                   help="design for this FOPTD process instead of the five demonstration ones "
                        f"({FOPTD_GAIN[0]:g} <= |K| <= {FOPTD_GAIN[1]:g}; T and THETA from "
                        f"{FOPTD_TIME[0]:g} to {FOPTD_TIME[1]:g} s)")
    d.add_argument("--out", type=out_dir, metavar="DIR",
                   help="directory for the |S(jω)| figure (default: no figure)")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=cmd_design)

    q = sub.add_parser("rls-demo", help="the paper's §3.1 experiment (Figure 4): RLS on an ARX "
                       "process; with output noise, least squares beside instrumental variables")
    q.add_argument("--noise-std", type=float_range(0.0, MAX_NOISE), default=0.1, metavar="X",
                   help="std of the white noise added to the square-wave input, "
                        f"0 <= X <= {MAX_NOISE:g} (default 0.1)")
    q.add_argument("--output-noise-std", type=float_range(0.0, MAX_NOISE), default=0.0,
                   metavar="X", help="std of white measurement noise on the output, "
                                     f"0 <= X <= {MAX_NOISE:g} (default 0)")
    q.add_argument("--seed", type=seed, default=0, metavar="N",
                   help=f"random seed, {seed_help} (default 0)")
    q.add_argument("--steps", type=int_range(1, MAX_STEPS), default=50, metavar="N",
                   help=f"number of updates, 1 <= N <= {MAX_STEPS} (default 50)")
    q.add_argument("--period", type=int_range(2, MAX_STEPS), default=10, metavar="N",
                   help=f"square-wave period in samples, 2 <= N <= {MAX_STEPS} (default 10)")
    q.add_argument("--f0", type=float_range(*F0_RANGE), default=1000.0, metavar="X",
                   help=f"initial covariance F0 = X·I, {F0_RANGE[0]:g} <= X <= "
                        f"{F0_RANGE[1]:g} (default 1000)")
    q.add_argument("--out", type=out_dir, metavar="DIR",
                   help="directory for the figures (default: out; with --json: no figures)")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.add_argument("--history", action="store_true",
                   help="with --json: include the estimates of every step")
    q.set_defaults(func=cmd_rls_demo, default_out="out")

    pr = sub.add_parser("processes", help="process-control scenarios: ZN-PID, SIMC PI, IMC-PID, "
                        "IMC, AIMC and AIMC+MRAC on drift, jumps, delay mismatch, load and noise, "
                        "and a right-half-plane zero")
    pr.add_argument("--seed", type=seed, default=0, metavar="N",
                    help=f"noise seed, {seed_help} (default 0)")
    pr.add_argument("--out", type=out_dir, metavar="DIR",
                    help="directory for the figures (default: out; with --json: no figures)")
    pr.add_argument("--json", action="store_true", help="print a JSON list of rows")
    pr.set_defaults(func=cmd_processes, default_out="out")

    ac = sub.add_parser("aircraft", help="the UAV model: trim at landing and cruise, linear "
                        "models (eq. 34), modes, stall speed, q/δe")
    ac.add_argument("--params", type=params_file, metavar="FILE",
                    help="aircraft parameter file (TOML; default: the paper's UAV)")
    ac.add_argument("--export-jsbsim", type=export_directory, metavar="DIR",
                    help="also write the aircraft as a JSBSim model, DIR/aircraft/NAME/NAME.xml "
                         "(DIR is created; aimc landing flies it with its jsbsim engine)")
    ac.add_argument("--name", type=jsbsim_name, metavar="NAME",
                    help="with --export-jsbsim: the JSBSim aircraft's name, ASCII letters, digits "
                         "and underscores, not starting with a digit (default uav200)")
    ac.add_argument("--json", action="store_true", help="print one JSON object")
    ac.set_defaults(func=cmd_aircraft)

    la = sub.add_parser("landing", help="one autonomous landing of the UAV on the standard track")
    la.add_argument("--controller", type=choice, choices=("imc", "aimc", "pid"), default="aimc",
                    help="pitch-rate loop (default aimc)")
    la.add_argument("--wind", type=wind, default=(0.0, 0.0, 0.0), metavar="N,E,D",
                    help=f"NED wind in m/s, each component from {-MAX_WIND:g} to {MAX_WIND:g}, "
                         "e.g. 6,10,0 (default calm)")
    la.add_argument("--turbulence", type=choice,
                    choices=("none", "light", "moderate", "severe"),
                    default="none", help="Dryden turbulence (default none)")
    la.add_argument("--seed", type=seed, default=0, metavar="N",
                    help=f"turbulence and sensor-noise seed, {seed_help} (default 0)")
    la.add_argument("--out", type=out_dir, metavar="DIR",
                    help="directory for a figure of the landing (default: no figure)")
    fl = la.add_mutually_exclusive_group()
    fl.add_argument("--flare", dest="flare", action="store_true", default=True,
                    help="flare before touchdown (the default)")
    fl.add_argument("--no-flare", dest="flare", action="store_false",
                    help="fly Table 2's track exactly, as the paper (no flare)")
    aw = la.add_mutually_exclusive_group()
    aw.add_argument("--anti-windup", dest="anti_windup", action="store_true", default=True,
                    help="the cascade anti-windup: the pitch and height PIs track what was "
                         "flown while the elevator is on a stop (the default)")
    aw.add_argument("--no-anti-windup", dest="anti_windup", action="store_false",
                    help="let the pitch and height PIs wind up while the elevator is on a stop, "
                         "as the paper's PIs do")
    la.add_argument("--fault", type=fault_spec, action="append", default=[],
                    metavar="KIND=VALUE@t=S|@h=M",
                    help="an in-flight fault at a time (s) or a height (m), repeatable or "
                         "joined by +, e.g. elevator=0.5@h=30; kinds: " + ", ".join(FAULT_KINDS)
                         + " (with --engine jsbsim the sensor faults only: the gyro-* and "
                           "altimeter-* kinds)")
    la.add_argument("--engine", type=choice, choices=ENGINES, default="aimc",
                    help="flight-dynamics engine: aimc (our 6-DOF model of the paper's UAV) or "
                         "jsbsim (default aimc)")
    la.add_argument("--aircraft", type=jsbsim_aircraft, metavar="NAME|DIR",
                    help="with --engine jsbsim: a model shipped with JSBSim (e.g. c172x) or an "
                         "exported aircraft directory (default: the export of the paper's UAV)")
    la.add_argument("--json", action="store_true", help="print the touchdown metrics as JSON")
    la.set_defaults(func=cmd_landing)

    fa = sub.add_parser("faults", help="the in-flight fault study: each fault with IMC, AIMC "
                                       "and PID in light turbulence, the same seeds")
    fa.add_argument("--landings", type=int_range(1, MAX_LANDINGS), default=200, metavar="N",
                    help=f"landings per cell, 1 <= N <= {MAX_LANDINGS} (default 200)")
    fa.add_argument("--target-landings", type=int_range(1, MAX_LANDINGS), default=1000,
                    metavar="N", help="landings in the cells of the target fault "
                                      "elevator=0.5@h=30 (default 1000)")
    fa.add_argument("--fault", type=fault_spec, action="append", default=[],
                    metavar="KIND=VALUE@t=S|@h=M",
                    help="study these faults instead of the default ten, repeatable: one "
                         "cell each (faults joined by + fly together)")
    fa.add_argument("--seed", type=seed, default=1, metavar="N",
                    help=f"seed of the first landing of every cell, {seed_help} (default 1)")
    fa.add_argument("--out", type=out_dir, metavar="DIR",
                    help="directory for faults.csv, faults.md and a figure per fault "
                         "(default: none)")
    fa.add_argument("--json", action="store_true", help="print a JSON list of rows")
    fa.set_defaults(func=cmd_faults)

    ca = sub.add_parser("campaign", help="landing campaigns on Dask: run a spec's grid of "
                                         "landings, resumable; report their statistics")
    csub = ca.add_subparsers(dest="action", metavar="ACTION", required=True)
    cr = csub.add_parser("run", help="fly the landings of SPEC not yet finished in --out")
    cr.add_argument("spec", type=params_file, metavar="SPEC",
                    help="campaign spec (TOML; docs/campaigns.md)")
    cr.add_argument("--out", type=out_dir, required=True, metavar="DIR",
                    help="the campaign directory (created; run again on it to resume or, with "
                         "more landings in SPEC, to extend)")
    cr.add_argument("--scheduler", type=scheduler_address, metavar="ADDRESS",
                    help="a running Dask scheduler, e.g. tcp://host:8786 (default: a local "
                         "cluster)")
    cr.add_argument("--workers", type=int_range(1, MAX_WORKERS), metavar="N",
                    help=f"local worker processes, 1 <= N <= {MAX_WORKERS} (default: one per "
                         "core)")
    cr.add_argument("--chunk", type=int_range(1, MAX_CHUNK), default=DEFAULT_CHUNK,
                    metavar="N", help=f"landings per chunk, 1 <= N <= {MAX_CHUNK} (default "
                                      f"{DEFAULT_CHUNK})")
    cr.add_argument("--quiet", action="store_true", help="no progress output")
    cr.set_defaults(func=cmd_campaign_run)
    cp = csub.add_parser("report", help="per-cell statistics of a campaign directory: "
                                        "summary.csv, summary.md and figures in it")
    cp.add_argument("directory", type=campaign_directory, metavar="DIR",
                    help="a campaign directory (aimc campaign run --out)")
    cp.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    cp.set_defaults(func=cmd_campaign_report)

    r = sub.add_parser("reproduce", help="the main job: every study, tables and figures in --out")
    r.add_argument("--out", type=out_dir, default="out", metavar="DIR",
                   help="output directory (default: out)")
    r.add_argument("--landings", type=int_range(1, MAX_LANDINGS), default=200, metavar="N",
                   help="landings per cell of the turbulence Monte Carlo, "
                        f"1 <= N <= {MAX_LANDINGS} (default 200)")
    r.set_defaults(func=cmd_reproduce)
    return p


def _check_combinations(args) -> None:
    """What one option's type cannot see: how options go together."""
    if getattr(args, "history", False) and not args.json:
        raise CommandError("argument --history: only with --json (the text output has no "
                           "history)")
    if getattr(args, "workers", None) is not None and args.scheduler is not None:
        raise CommandError("argument --workers: only for the local cluster, not with "
                           "--scheduler (the cluster has its own workers)")
    if getattr(args, "name", None) is not None and args.export_jsbsim is None:
        raise CommandError("argument --name: only with --export-jsbsim (it names the exported "
                           "JSBSim aircraft)")
    if getattr(args, "fault", None) is not None:
        if args.command == "landing":  # one flight: the faults of every --fault together
            args.fault = [f for cell in args.fault for f in cell]
    if getattr(args, "engine", None) is not None:
        _check_engine(args)
    if getattr(args, "fault", None) is not None:
        _check_faults(args)
    if getattr(args, "engine", None) == "aimc":
        _check_wind(args.wind)
    if getattr(args, "default_out", None) and args.out is None and not args.json:
        try:
            args.out = out_dir(args.default_out)
        except argparse.ArgumentTypeError as exc:
            raise CommandError(f"argument --out (default {args.default_out}): {exc}") from None


def _check_faults(args) -> None:
    """``--fault``: for ``aimc landing`` the faults of every ``--fault`` together (flattened
    into one list by :func:`_check_combinations`), for ``aimc faults`` one study cell each,
    none given twice; either way what the faults of one flight do together
    (:func:`aimc.uav.faults.check_faults`: the composed factors, shifts and biases within their
    kinds' ranges; :func:`~aimc.uav.faults.check_mass_changes` on the shipped aircraft) before
    anything flies."""
    from .uav.faults import check_mass_changes
    from .uav.params import load_params

    if args.command == "faults":
        cells = [tuple(c) for c in args.fault]
        specs = ["+".join(f.spec for f in c) for c in cells]
        same = [tuple(sorted(f.spec for f in c)) for c in cells]  # a+b flies as b+a
        twice = sorted({x for x, k in zip(specs, same, strict=True) if same.count(k) > 1})
        if twice:
            raise CommandError(f"argument --fault: {', '.join(twice)} given twice (each "
                               f"--fault is one cell of the study)")
    else:
        cells = [tuple(args.fault)]
    with_mass = any(f.kind == "mass" for cell in cells for f in cell)
    mass = load_params().mass if with_mass else 1.0  # the shipped aircraft's, if needed
    for cell in cells:
        try:
            check_mass_changes(cell, mass)  # check_faults first, then the mass changes
        except ValueError as exc:
            raise CommandError(f"argument --fault: {exc}") from None


def _check_wind(wind) -> None:
    """``aimc landing``'s ``--wind`` on our engine: one the shipped aircraft can start the
    approach trimmed in (the track's 45 m/s are over the ground: a headwind beyond about 14 m/s
    needs more than full power, one beyond about 15 m/s from behind leaves too little airspeed to
    trim)."""
    from .autoland.landing import initial_state
    from .autoland.track import StandardTrack
    from .uav.params import load_params

    try:
        initial_state(load_params(), wind, StandardTrack())
    except (ValueError, RuntimeError) as exc:
        raise CommandError(f"argument --wind: the aircraft cannot start the approach trimmed "
                           f"in {','.join(f'{w:g}' for w in wind)}: {exc}") from None


def _check_engine(args) -> None:
    """``aimc landing``'s ``--engine``, ``--aircraft`` and ``--fault`` together: JSBSim is
    importable, the aircraft exists (``args.jsbsim``: its JSBSim root and model name), the
    faults are ones the JSBSim engine flies."""
    args.jsbsim = None
    if args.engine != "jsbsim":
        if args.aircraft is not None:
            raise CommandError("argument --aircraft: only with --engine jsbsim (our engine flies "
                               "the paper's UAV)")
        return
    try:
        import jsbsim  # noqa: F401
    except ImportError:
        raise CommandError("argument --engine: the jsbsim engine needs the jsbsim package "
                           "(pip install 'jsbsim>=1.2')") from None
    if args.aircraft is not None:
        args.jsbsim = _locate_aircraft(args.aircraft)
    _check_jsbsim_faults(args.fault)


def _check_jsbsim_faults(faults) -> None:
    """Refuse the faults that change the airframe: the JSBSim engine flies sensor faults only
    (:class:`~aimc.jsbsim.fleet.JSBSimFleet` refuses the others too, but only once the aircraft
    is loaded and the autopilot designed)."""
    from .uav.faults import KINDS, SensorFault

    airframe = [f.spec for f in faults if not isinstance(f, SensorFault)]
    if airframe:
        sensor = [kind for kind, cls in KINDS.items() if issubclass(cls, SensorFault)]
        raise CommandError(f"argument --fault: the jsbsim engine flies sensor faults only "
                           f"({', '.join(sensor)}); {', '.join(airframe)} change our flight "
                           f"model's parameters, which JSBSim does not read")


def _locate_aircraft(text: str) -> tuple[Path, str]:
    """(JSBSim root, model name) of ``--aircraft`` (:func:`aimc.jsbsim.model.locate`), or
    :class:`CommandError` naming the argument."""
    from .jsbsim.model import locate

    try:
        return locate(text)
    except (ValueError, TypeError) as exc:
        raise CommandError(f"argument --aircraft: {exc}") from None
    except OSError as exc:  # e.g. a name too long for the file system
        raise CommandError(f"argument --aircraft: cannot use {text!r}: {_reason(exc)}") from None


# -- writing ----------------------------------------------------------------------------------


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc) or type(exc).__name__


def _write_failed(args, exc: OSError) -> int:
    """Report a write that failed after the work was done (its result printed above)."""
    out = str(args.out.path)
    path = str(exc.filename or out)
    _say_error(f"aimc {args.command}", f"cannot write {path!r} in --out {out!r}: "
                                       f"{_reason(exc)}; the results above were not saved")
    return FAILED


# -- commands ---------------------------------------------------------------------------------


def cmd_design(args) -> int:
    from .experiments import design_demo
    from .models.process import FOPTD

    cases = None
    if args.foptd:
        K, T, theta = args.foptd
        cases = [design_demo.Case(f"FOPTD K={K:g} T={T:g} θ={theta:g}", FOPTD(K, T, theta))]
    result = design_demo.run(cases)
    failure = None
    if args.out:
        try:
            result["figure"] = str(
                design_demo.figure(cases or design_demo.default_cases(), args.out.path))
        except OSError as exc:
            failure = exc
    if args.json:
        _print_json(result)
    else:
        print("Controller parameters and robustness on the true model (delay exact), λ = θ,")
        print("derivative filtered at td/10:\n")
        print(markdown_table(result["rows"]))
        print("\nRobust λ for ±20 % gain and ±30 % delay uncertainty (condition after eq. 12):\n")
        print(markdown_table(result["robust"]))
        if "figure" in result:
            print(f"\nfigure: {result['figure']}")
    return _write_failed(args, failure) if failure else OK


def cmd_rls_demo(args) -> int:
    from .experiments import rls_demo

    result = rls_demo.run(noise_std=args.noise_std, output_noise_std=args.output_noise_std,
                          seed=args.seed, steps=args.steps, period=args.period, f0=args.f0)
    failure = None
    if args.out:
        try:
            result["figures"] = [str(p) for p in rls_demo.figures(result, args.out.path)]
        except OSError as exc:
            failure = exc
    if not args.history:
        result = {k: v for k, v in result.items() if not k.startswith("history")}
    if args.json:
        _print_json(result)
    else:
        print(f"true θ:        {result['theta_true']}")
        print(f"estimated θ:   {[round(x, 4) for x in result['theta_final']]}")
        step = result["converged_step"]
        print(f"converged at step {step} (paper: about 7)" if step is not None else
              "not converged within the steps run (paper: about 7)")
        if "theta_final_iv" in result:
            print(f"IV estimate:   {[round(x, 4) for x in result['theta_final_iv']]}")
            print(f"largest relative error: least squares {result['error_rls']:.3%}, "
                  f"IV {result['error_iv']:.3%}")
        if "figures" in result:
            print("figures: " + ", ".join(result["figures"]))
    return _write_failed(args, failure) if failure else OK


PROCESS_COLUMNS = ["scenario", "controller", "iae", "overshoot", "overshoot_late",
                   "settling_time", "model_following_iae", "stable", "control_effort"]


def _process_figures(runs: dict, out: Path) -> list[Path]:
    from .experiments import process_scenarios

    return [process_scenarios.figure(sc, series, out) for sc, series in runs.values()]


def cmd_processes(args) -> int:
    from .experiments import process_scenarios

    rows, runs = process_scenarios.run(seed=args.seed)
    figures, failure = [], None
    if args.out:
        try:
            figures = _process_figures(runs, args.out.path)
        except OSError as exc:
            failure = exc
    if args.json:
        _print_json(rows)
    else:
        print(markdown_table(rows, PROCESS_COLUMNS, digits=3))
        if figures:
            print("\nfigures: " + ", ".join(str(f) for f in figures))
    return _write_failed(args, failure) if failure else OK


def cmd_aircraft(args) -> int:
    from .experiments import aircraft_report
    from .uav.params import load_params

    try:
        load_params(args.params)
    except ValueError as exc:
        raise CommandError(f"argument --params: {exc}") from None
    xml = _export_jsbsim(args) if args.export_jsbsim is not None else None
    try:
        r = aircraft_report.report(args.params)
    except (ValueError, ArithmeticError) as exc:  # numpy's LinAlgError is a ValueError
        raise CommandError(f"argument --params: the aircraft loads but its trim or linear "
                           f"model fails: {exc}") from None
    if args.json:
        _print_json(r if xml is None else {**r, "jsbsim_xml": str(xml)})
        return OK
    print(aircraft_report.text(r))
    if xml is not None:
        print(f"wrote the JSBSim aircraft {xml}")
    return OK


def _export_jsbsim(args) -> Path:
    """``--export-jsbsim DIR``: the aircraft of ``--params`` written as DIR/aircraft/NAME/NAME.xml
    (:func:`aimc.jsbsim.export_jsbsim`), before the report; a DIR the export refuses or cannot
    write in is a usage error naming the argument."""
    from .jsbsim.export import export_jsbsim
    from .uav.params import load_params

    params = load_params(args.params)
    directory = args.export_jsbsim
    try:
        return export_jsbsim(params, directory, args.name or "uav200")
    except ValueError as exc:
        raise CommandError(f"argument --export-jsbsim: {exc}") from None
    except OSError as exc:
        where = exc.filename or directory
        raise CommandError(f"argument --export-jsbsim: cannot write {str(where)!r}: "
                           f"{_reason(exc)}") from None


def _flown_by(args) -> str:
    """Which engine and aircraft ``aimc landing`` flies, for the text output and the figure."""
    if args.engine == "aimc":
        return "engine aimc: our 6-DOF model of the paper's UAV"
    if getattr(args, "jsbsim", None) is None:
        return "engine jsbsim: the paper's UAV exported to JSBSim"
    root, model = args.jsbsim
    return f"engine jsbsim: {model} ({root / 'aircraft' / model / f'{model}.xml'})"


def cmd_landing(args) -> int:
    from .autoland import fly

    aircraft = None if getattr(args, "jsbsim", None) is None else args.aircraft
    res = fly(args.controller, args.wind, args.turbulence, seed=args.seed, flare=args.flare,
              faults=args.fault, engine=args.engine, aircraft=aircraft,
              anti_windup=args.anti_windup)
    m = res.metrics[0]
    faults = [{"fault": f.spec, "time": float(res.fault_times[i, 0])}
              for i, f in enumerate(res.faults)]
    out = {"controller": args.controller, "engine": args.engine, "aircraft": aircraft,
           "wind": list(res.wind), "turbulence": args.turbulence, "seed": args.seed,
           "flare": args.flare, "anti_windup": args.anti_windup, "faults": faults, **m}
    failure = None
    if args.out:
        try:
            out["figure"] = str(_landing_figure(res, args.out.path, _flown_by(args)))
        except OSError as exc:
            failure = exc
    t_end = float(res.t[-1]) if getattr(res, "t", None) is not None and len(res.t) else None
    ended = f"{t_end:.1f} s" if t_end is not None else "the run's time limit"
    if not args.json:
        print(_flown_by(args))
    if args.json:
        _print_json(out)
    elif not m["touched_down"]:
        height = getattr(res, "series", {}).get("height")
        where = f", its wheels {float(height[-1, 0]):.1f} m up" if height is not None else ""
        print(f"no touchdown within {ended}: the aircraft was still in the air when the run "
              f"ended{where}")
    else:
        flared = (f"flare from {m['flare_height']:.2f} m; "
                  if math.isfinite(m["flare_height"]) else "")
        rollout = (f"roll-out {m['rollout_distance']:.0f} m" if m.get("stopped", True)
                   else f"roll-out not finished: still rolling when the run ended at {ended}")
        print(f"touchdown at t = {m['time']:.2f} s: x = {m['x']:.2f} m, y = {m['y']:.2f} m from "
              f"the aim point, sink {m['sink_rate']:.2f} m/s, airspeed {m['airspeed']:.1f} m/s, "
              f"ground speed {m['ground_speed']:.1f} m/s, pitch {m['pitch_deg']:.2f}°, bank "
              f"{m['bank_deg']:.2f}°, crab {m['crab_deg']:.1f}°, drift "
              f"{m['drift_velocity']:.2f} m/s; {flared}bounced: {m['bounced']}; "
              f"{'on the runway' if m['on_runway'] else 'OFF THE RUNWAY'}; {rollout}")
    if not args.json:
        for f in faults:
            when = (f"at t = {f['time']:.2f} s" if math.isfinite(f["time"])
                    else "never triggered")
            print(f"fault {f['fault']}: {when}")
        if "model_gain" in m:
            truth = (f"the aircraft's {m['true_gain']:.3f}" if math.isfinite(m["true_gain"])
                     else "the aircraft's unknown (a JSBSim model without its parameter "
                          "file)")
            print(f"internal model's gain at 1/λ0 at touchdown {m['model_gain']:.3f}, {truth}")
    if "figure" in out and not args.json:
        print(f"wrote {out['figure']}")
    if failure:
        return _write_failed(args, failure)
    if not m["touched_down"]:
        _say_error("aimc landing", f"no touchdown within {ended}")
        return FAILED
    return OK


def _landing_figure(res, out: Path, flown_by: str = "") -> Path:
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    s = res.series
    for ax, (key, label) in zip(axes, (("height", "wheel height (m)"),
                                        ("airspeed", "airspeed (m/s)"),
                                        ("sink_rate", "sink rate (m/s)"), ("pitch", "pitch (°)")),
                                strict=True):
        ax.plot(res.t, s[key][:, 0], lw=1.0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    flown_by = f"; {flown_by.partition(' (')[0]}" if flown_by else ""
    axes[0].set_title(f"{res.controller.upper()} landing, wind {res.wind}{flown_by}", fontsize=9)
    fig.tight_layout()
    path = out / f"landing_{res.controller}.png"
    try:
        fig.savefig(path, dpi=100)
    finally:
        plt.close(fig)
    return path


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def cmd_campaign_run(args) -> int:
    import signal

    out = args.out.path
    old = signal.signal(signal.SIGTERM, _raise_interrupt)  # SIGTERM as Ctrl-C from the start
    try:
        from .campaigns import load_spec, run_campaign
        from .campaigns.runner import ClusterLost

        spec = load_spec(args.spec)
        summary = run_campaign(spec, out, scheduler=args.scheduler, workers=args.workers,
                               chunk=args.chunk, quiet=args.quiet)
    except KeyboardInterrupt:
        print(f"aimc campaign: interrupted; the finished chunks are kept in {str(out)!r}: run "
              "the same command again to resume", file=sys.stderr)
        return INTERRUPTED
    except ClusterLost as exc:
        _say_error("aimc campaign", f"{exc}; the finished chunks are kept in {str(out)!r}: run "
                                    "the same command again to resume")
        return FAILED
    finally:
        signal.signal(signal.SIGTERM, old)
    if not args.quiet:
        workers = f"{summary.workers} worker{'s' * (summary.workers != 1)}"
        rate = (f" in {summary.seconds:.1f} s ({summary.working_rate:.1f} landings/s on "
                f"{workers} once the cluster was up)" if summary.flown else "")
        print(f"{spec.name}: flew {summary.flown} landings{rate}; {summary.already} were "
              f"already finished; {len(spec.cells)} cells x {spec.landings} landings in "
              f"{str(out)!r}. Statistics: aimc campaign report {out}")
    for label, landings, error in summary.failures:
        _say_error("aimc campaign", f"chunk of {len(landings)} landings ({label}, landings "
                                    f"{landings[0]}-{landings[-1]}) failed twice: {error}")
    return FAILED if summary.failures else OK


def cmd_campaign_report(args) -> int:
    from .campaigns import write_report

    summary = write_report(args.directory)
    if args.json:
        _print_json(summary)
        return OK
    print(Path(summary["paths"]["markdown"]).read_text(encoding="utf-8"), end="")
    print(f"wrote {_and(summary['paths'].values())}")
    return OK


def _fault_study(landings: int, target_landings: int, faults, seed: int, quiet: bool):
    from .experiments import fault_study

    specs = tuple("+".join(f.spec for f in cell) for cell in faults) or fault_study.DEFAULT_FAULTS

    def progress(text):
        if not quiet:
            print(text, file=sys.stderr, flush=True)

    rows = fault_study.run(specs, landings, seed, target_n=target_landings, progress=progress)
    glide = fault_study.engine_out_glide()
    md = ("## In-flight faults: IMC, AIMC and PID, light turbulence, calm mean wind, flare on, "
          f"the same seeds (from {seed}) in every cell\n\n"
          + markdown_table(rows, list(fault_study.COLUMNS), digits=3)
          + "\n\n### AIMC against fixed IMC (safe-landing rate, points)\n\n"
          + markdown_table(fault_study.comparisons(rows), digits=2)
          + "\n\n### Engine out at 30 m: the still-air glide\n\n"
          + markdown_table([glide], digits=2))
    return rows, glide, md, specs


def cmd_faults(args) -> int:
    from .experiments import fault_study

    rows, glide, md, specs = _fault_study(args.landings, args.target_landings, args.fault,
                                          args.seed, args.json)
    if args.json:
        _print_json({"rows": rows, "comparisons": fault_study.comparisons(rows),
                     "engine_out_glide": glide})
    else:
        print(md)
    if args.out:
        out = args.out.path
        try:
            written = _write_section(out, "faults", _Section(
                md, lambda o: [fault_study.figure(s, o / "faults" / fault_study.figure_name(s))
                               for s in specs], csv_rows=rows))
        except OSError as exc:
            return _write_failed(args, exc)
        if not args.json:
            print(f"wrote {_and(written)}")
    return OK


# -- reproduce --------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Section:
    """What one study of ``aimc reproduce`` computed: its Markdown section (written to
    ``NAME.md`` and printed), the table for ``NAME.csv`` if it has one, and ``figures(out)``,
    which writes its figures under the output folder and returns what it wrote (paths, or
    phrases such as "7 figures in out/processes") for the "wrote" line."""

    markdown: str
    figures: Callable[[Path], list] | None = None
    csv_rows: list[dict] | None = None


def _study_design(args) -> _Section:
    from .experiments import design_demo

    result = design_demo.run()
    return _Section("## IMC and tuning-rule designs (paper §2–2.2)\n\n"
                    + markdown_table(result["rows"])
                    + "\n\n### Robust λ (±20 % gain, ±30 % delay)\n\n"
                    + markdown_table(result["robust"]),
                    lambda out: [design_demo.figure(design_demo.default_cases(), out)])


def _study_rls(args) -> _Section:
    from .experiments import rls_demo

    fig4 = rls_demo.run()
    bias = rls_demo.run(output_noise_std=0.5, steps=2000)
    noisy = "output noise σ = 0.5, 2000 steps"
    rows = [
        {"experiment": "Figure 4 (σ_u = 0.1, 50 steps)", "estimator": "least squares",
         "theta_final": _round(fig4["theta_final"]), "converged_step": fig4["converged_step"],
         "max_rel_error": fig4["error_rls"]},
        {"experiment": noisy, "estimator": "least squares",
         "theta_final": _round(bias["theta_final"]), "converged_step": bias["converged_step"],
         "max_rel_error": bias["error_rls"]},
        {"experiment": noisy, "estimator": "instrumental variables",
         "theta_final": _round(bias["theta_final_iv"]),
         "converged_step": bias["converged_step_iv"], "max_rel_error": bias["error_iv"]},
    ]

    def figures(out: Path) -> list:
        rls_demo.figures(fig4, out)
        rls_demo.figures(bias, out / "rls_bias")
        return [out / "fig4_rls.png", out / "rls_bias"]

    return _Section("## Parameter adaptation (paper §3.1, Figure 4; true θ = [1.5, 0.6, 2, -1.4], "
                    "paper: converged in about 7 steps)\n\n" + markdown_table(rows), figures)


def _study_processes(args) -> _Section:
    from .experiments import process_scenarios

    rows, runs = process_scenarios.run()

    def figures(out: Path) -> list:
        paths = _process_figures(runs, out / "processes")
        return [f"{len(paths)} figures in {out / 'processes'}"]

    return _Section("## Process scenarios: AIMC against fixed IMC and PID\n\n"
                    + markdown_table(rows, PROCESS_COLUMNS, digits=3), figures)


def _study_table3(args) -> _Section:
    from .experiments import table3

    rows, results = table3.run()

    def figures(out: Path) -> list:
        paths = table3.figures(results, out / "landing")
        return [f"{len(paths)} figures (6–17 and the pitch-rate loop) in {out / 'landing'}"]

    return _Section("## Table 3: touchdown of the UAV under three winds (ours beside the "
                    "paper's)\n\n" + table3.markdown(rows), figures, csv_rows=rows)


def _study_monte_carlo(args) -> _Section:
    from .experiments import flare_study

    n = args.landings
    rows, points = flare_study.monte_carlo(n=n, turbulence="light")

    def figures(out: Path) -> list:
        return [flare_study.scatter_figure(points, out / "landing" / "touchdown_scatter.png"),
                flare_study.figure(out / "landing" / "flare.png")]

    return _Section(f"## Light turbulence: {n} landings per cell, IMC, AIMC and PID with and "
                    "without the flare, the same seeds in every cell\n\n"
                    + markdown_table(rows, digits=3), figures, csv_rows=rows)


def _study_elevator(args) -> _Section:
    from .experiments import elevator_mismatch

    rows = elevator_mismatch.run()

    def figures(out: Path) -> list:
        return [elevator_mismatch.figure(rows, out / "landing" / "elevator_mismatch.png"),
                elevator_mismatch.time_series_figure(out / "landing" / "elevator_0.6.png")]

    return _Section("## Landing with an elevator stronger or weaker than designed (calm air, "
                    "one seed)\n\n" + markdown_table(rows, digits=3), figures, csv_rows=rows)


def _study_faults(args) -> _Section:
    from .experiments import fault_study

    rows, _, md, specs = _fault_study(args.landings, 5 * args.landings, [], 1, True)

    def figures(out: Path) -> list:
        paths = [fault_study.figure(s, out / "faults" / fault_study.figure_name(s))
                 for s in specs]
        return [f"{len(paths)} figures in {out / 'faults'}"]

    return _Section(md, figures, csv_rows=rows)


def _study_jsbsim(args) -> _Section:
    from .experiments import jsbsim_study as js

    cv = js.cross_validation()
    cases = js.c172x_cases()
    out = args.out.path
    n = min(args.landings, js.C172X_LANDINGS)
    # a folder per count: a campaign refuses fewer landings than it holds
    turbulent, results = js.c172x_turbulence(out / "jsbsim" / f"c172x-light-{n}", n=n)
    md = ("## JSBSim: the UAV's export against our engine, and JSBSim's c172x\n\n"
          "### Trim, modes and doublets (targets 2 %, 3 %, 0.01 1/s, 5 %)\n\n"
          + markdown_table(cv["static"], digits=4)
          + "\n\n### Table 3's still-air landings on both engines (targets 3 m, 0.1 m/s "
            "without the flare)\n\n" + markdown_table(cv["landings"], digits=3)
          + "\n\n### The c172x, designed on JSBSim, flare on\n\n"
          + markdown_table(cases, digits=3)
          + f"\n\n### The c172x in light turbulence ({n} landings per controller)\n\n"
          + markdown_table(turbulent, digits=3))

    def figures(out: Path) -> list:
        return [js.figure(out / "jsbsim" / "jsbsim_c172x.png", results)]

    return _Section(md, figures, csv_rows=cases)


#: ``aimc reproduce``: (NAME, study) in the order they run; each study computes and returns a
#: :class:`_Section`, which the command then writes under the output folder.
STUDIES = (
    ("design", _study_design),
    ("rls", _study_rls),
    ("processes", _study_processes),
    ("table3", _study_table3),
    ("table3_monte_carlo", _study_monte_carlo),
    ("elevator_mismatch", _study_elevator),
    ("faults", _study_faults),
    ("jsbsim", _study_jsbsim),
)


def _write_section(out: Path, name: str, section: _Section) -> list:
    """``NAME.csv`` (if any), ``NAME.md`` and the figures; returns every path written."""
    written = []
    if section.csv_rows is not None:
        from .experiments.table3 import write_csv

        written.append(write_csv(section.csv_rows, out / f"{name}.csv"))
    md = out / f"{name}.md"
    md.write_text(section.markdown + "\n")
    written.append(md)
    if section.figures is not None:
        written += section.figures(out)
    return written


def cmd_reproduce(args) -> int:
    out = args.out.path
    for i, (name, study) in enumerate(STUDIES):
        section = study(args)
        try:
            written = _write_section(out, name, section)
        except OSError as exc:
            failure = exc
        else:
            failure = None
        if i:
            print()
        print(section.markdown + "\n")
        if failure:
            return _write_failed(args, failure)
        print(f"wrote {_and(written)}")
    return OK


def _and(items) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = [str(x) for x in items]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _round(values, digits: int = 4) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


# -- main -------------------------------------------------------------------------------------


def _quiet_stdout() -> None:
    """After a closed pipe: point standard output at devnull, so that the interpreter's final
    flush does not fail again (the recipe of Python's ``signal`` documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (e.g. captured)
        pass


def _run(args) -> int:
    """Run the command ``args`` names; map every failure to an exit code and one line."""
    prog = f"aimc {args.command}"
    out = None
    try:
        _check_combinations(args)
        out = getattr(args, "out", None)
        if out is not None:
            out.prepare()
        code = int(args.func(args) or 0)
    except CommandError as exc:
        _say_error(prog, str(exc))
        code = exc.code
    except (ValueError, TypeError, ArithmeticError) as exc:  # the library refusing an input
        _say_error(prog, str(exc) or type(exc).__name__)
        code = USAGE
    except KeyboardInterrupt:
        code = INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return OK
    except OSError as exc:
        where = f"{str(exc.filename)!r}: " if exc.filename else ""
        _say_error(prog, f"{where}{_reason(exc)}")
        code = FAILED
    except Exception as exc:
        if os.environ.get("AIMC_TRACEBACK"):
            raise
        _say_error(prog, f"internal error: {type(exc).__name__}: {exc} (AIMC_TRACEBACK=1 "
                         "shows the traceback)")
        code = FAILED
    if code != OK and out is not None:
        out.rollback()
    return code


def main(argv: list[str] | None = None) -> int:
    """Run ``aimc`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(
                _protect_negative_numbers(sys.argv[1:] if argv is None else list(argv)))
        except SystemExit as exc:  # --help, or a usage error already reported
            return exc.code if isinstance(exc.code, int) else USAGE
        if not getattr(args, "func", None):
            parser.print_help()
            return OK
        return _run(args)
    except KeyboardInterrupt:
        return INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
