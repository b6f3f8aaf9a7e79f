"""Argument checks shared by every module.

Each check raises ``ValueError`` (or ``TypeError``) with a message that names the argument, the
value it received and what is allowed, so a user never has to read our code to fix a call.
Nothing is clipped silently: a value outside its range is refused.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


class SimulationError(ValueError):
    """A simulation produced a non-finite signal; ``step``, ``time`` and ``members`` say where.

    Raised by :func:`aimc.simulate` and :meth:`aimc.ARX.simulate` (defined here so that every
    layer shares it; importable as ``aimc.SimulationError``).
    """

    def __init__(self, message: str, step: int, time: float, members: list[int]):
        super().__init__(message)
        self.step, self.time, self.members = step, time, members


def real(name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``."""
    if type(value) is float and math.isfinite(value):  # the common case, without the ABC checks
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number; got {value!r} ({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite; got {x}")
    return x


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float > 0, or raise naming ``name``."""
    x = real(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0; got {x}")
    return x


def filter_lambda(value: object, theta: float) -> float:
    """Return the IMC filter time constant λ (argument ``lam``) as a float > 0; a λ <= 0 for a
    process without dead time (``theta`` = 0) says that the common choice λ = θ is 0 there."""
    x = real("lam", value)
    if x <= 0.0:
        hint = ("; the process has no dead time (theta = 0), so the 'tight' choice λ = θ is 0 "
                "too: give λ > 0 explicitly (for example a fraction of the time constant)"
                if theta == 0.0 else "")
        raise ValueError(f"lam must be > 0; got {x}{hint}")
    return x


def nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float >= 0, or raise naming ``name``."""
    x = real(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0; got {x}")
    return x


def in_range(
    name: str, value: object, low: float, high: float, *, low_open=False, high_open=False
) -> float:
    """Return ``value`` as a float in the interval [low, high] (ends open on request)."""
    x = real(name, value)
    bad_low = x <= low if low_open else x < low
    bad_high = x >= high if high_open else x > high
    if bad_low or bad_high:
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        raise ValueError(f"{name} must lie in {lo}{low}, {high}{hi}; got {x}")
    return x


def integer(name: str, value: object, minimum: int | None = None) -> int:
    """Return ``value`` as an int (at least ``minimum``), or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral | np.integer):
        raise TypeError(f"{name} must be an integer; got {value!r} ({type(value).__name__})")
    k = int(value)
    if minimum is not None and k < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {k}")
    return k


def float_array(name: str, value: object) -> np.ndarray:
    """Return ``value`` as a float array (entries may be non-finite), or raise naming ``name``
    if it is not made of real numbers."""
    kind = type(value)
    if (kind is np.ndarray and value.dtype == np.float64) or kind is float:  # the fast path
        return np.asarray(value)
    if isinstance(value, str | bytes) or value is None:
        raise TypeError(f"{name} must be a real number or an array of them; got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise TypeError(f"{name} must be a real number or an array of them; got {value!r}"
                        ) from exc
    return arr


def finite_array(name: str, value: object, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array with only finite entries (of ``ndim`` dimensions)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise TypeError(f"{name} must be an array of real numbers; got {value!r}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values; got {arr}")
    return arr


def choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``allowed``, or raise naming ``name``."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return str(value)


def limits(name: str, value: object) -> tuple[float, float]:
    """Return ``value`` as a pair (low, high) with low < high (either end may be infinite;
    ``None`` means no limits), or raise naming ``name``."""
    if value is None:
        return -math.inf, math.inf
    try:
        low, high = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pair (low, high) of numbers; got {value!r}") from None
    if math.isnan(low) or math.isnan(high) or not low < high:
        raise ValueError(f"{name} must be (low, high) with low < high; got {value!r}")
    return low, high


def batch(name: str, value: object) -> int | None:
    """Return ``value`` as a batch size (an int >= 1, or ``None`` for a single unbatched
    element), or raise naming ``name``."""
    return None if value is None else integer(name, value, minimum=1)


def bounds(name: str, value: object, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Return ``value`` = (lower, upper) as two finite (n,) arrays (scalars broadcast) with
    lower <= upper, or raise naming ``name``."""
    try:
        lower, upper = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a pair (lower, upper) of numbers or arrays of {n}; got "
                        f"{value!r}") from None
    out = []
    for part, v in (("lower", lower), ("upper", upper)):
        arr = finite_array(f"{name} {part}", v)
        if arr.shape not in ((), (n,)):
            raise ValueError(f"{name} {part} must be a number or have shape ({n},); got shape "
                             f"{arr.shape}")
        out.append(np.broadcast_to(arr, (n,)).astype(float))
    if np.any(out[0] > out[1]):
        raise ValueError(f"{name}: lower {out[0]} must not exceed upper {out[1]}")
    return out[0], out[1]


def has_methods(name: str, value: object, methods: tuple[str, ...], what: str) -> None:
    """Raise ``TypeError`` naming ``name`` unless ``value`` has every one of ``methods``."""
    missing = [m for m in methods if not callable(getattr(value, m, None))]
    if missing:
        raise TypeError(f"{name} must be {what}; got {value!r} ({type(value).__name__}), which "
                        f"lacks {', '.join(m + '()' for m in missing)}")


def boolean(name: str, value: object) -> bool:
    """Return ``value`` as a bool if it is one (Python's or numpy's), or raise naming ``name``."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False; got {value!r}")
    return bool(value)
