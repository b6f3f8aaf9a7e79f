"""Figures and tables of a landing: :func:`plot` and :func:`to_pandas`.

Both take a :class:`~aimc.autoland.landing.LandingResult` as their first argument. Its
``series`` (recorded by ``fly(..., record=True)``, the default) hold one row per control period
and one column per aircraft, shape (n, N), at the times ``result.t`` (n,).

``plot`` draws four panels: the height of the wheels against the distance north of the aim
point with the standard track, and over time the airspeed and ground speed, the sink rate (with
the track's) and the pitch (with the pitch command).

``to_pandas`` returns one row per landing from ``result.metrics`` (index ``member``), or, with
``series=True``, the time series of one member: a column ``t`` and one column per recorded
series (``north, east, height, airspeed, ground_speed, sink_rate, pitch, bank, heading, q,
q_cmd, theta_cmd, elevator, throttle, wow, sink_cmd, flaring``). pandas is optional
(``pip install aimc[pandas]``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..sim.result_plot import require_pandas
from .track import StandardTrack

if TYPE_CHECKING:  # pragma: no cover
    import matplotlib.figure
    import pandas

    from .landing import LandingResult

PLOTTED = ("north", "height", "airspeed", "ground_speed", "sink_rate", "pitch", "theta_cmd")


def _series(result, keys=()) -> tuple[np.ndarray, dict]:
    """The time axis and the (n, N) series, or a ValueError if the landing was not recorded."""
    if result.t is None or not result.series:
        raise ValueError("this landing has no time series; fly it with record=True")
    t = np.asarray(result.t)
    missing = [k for k in keys if k not in result.series]
    if missing:
        raise ValueError(f"the landing's series lack {missing}; fly it with record=True")
    out = {}
    for name, value in result.series.items():
        a = np.asarray(value)
        if a.ndim == 1 and a.shape[0] == t.shape[0]:
            a = a[:, None]
        if a.ndim == 2 and a.shape[0] == t.shape[0]:
            out[name] = a
    return t, out


def plot(result: LandingResult, *, members: int = 10,
         track: StandardTrack | None = None) -> matplotlib.figure.Figure:
    """The landing's height profile against the track, its speeds, sink rate and pitch.

    Parameters
    ----------
    result : LandingResult
        Flown with ``record=True``.
    members : int
        For a batch, how many aircraft to draw (the first ones; default 10).
    track : StandardTrack, optional
        The track flown (default: Table 2's), drawn moved back by the result's
        ``glide_path_shift`` when the landing flared.

    Returns
    -------
    matplotlib.figure.Figure
        Four axes, in order: height (m) against north (m), speeds (m/s), sink rate (m/s) and
        pitch (°) against time (s). Each line's gid names the series and member, e.g.
        ``"height[0]"``; the track's lines have the gids ``"track"`` and ``"track_sink[0]"``.

    Raises
    ------
    ValueError
        If the landing has no time series (fly it with ``record=True``).
    """
    members = int(members)
    if members < 1:
        raise ValueError(f"members must be at least 1; got {members}")
    t, s = _series(result, PLOTTED)
    track = track or StandardTrack()
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), layout="constrained")
    ax_h, ax_v, ax_sink, ax_pitch = axes.ravel()
    n = s["north"].shape[1]
    shown = min(n, members)
    thin = {} if n == 1 else {"lw": 0.8, "alpha": 0.7}
    for i in range(shown):
        hide = "" if i == 0 else "_"
        ax_h.plot(s["north"][:, i], s["height"][:, i], color="C0", label=hide + "flown",
                  gid=f"height[{i}]", **thin)
        ax_v.plot(t, s["airspeed"][:, i], color="C0", label=hide + "airspeed",
                  gid=f"airspeed[{i}]", **thin)
        ax_v.plot(t, s["ground_speed"][:, i], color="C1", label=hide + "ground speed",
                  gid=f"ground_speed[{i}]", **thin)
        ax_sink.plot(t, track.sink_rate(s["north"][:, i] + result.glide_path_shift), "k--",
                     lw=1.0,
                     label=hide + "track", gid=f"track_sink[{i}]")
        ax_sink.plot(t, s["sink_rate"][:, i], color="C0", label=hide + "sink rate",
                     gid=f"sink_rate[{i}]", **thin)
        ax_pitch.plot(t, s["theta_cmd"][:, i], "k--", lw=1.0, label=hide + "command",
                      gid=f"theta_cmd[{i}]")
        ax_pitch.plot(t, s["pitch"][:, i], color="C0", label=hide + "pitch",
                      gid=f"pitch[{i}]", **thin)
    north = s["north"][:, :shown]
    x = np.linspace(north.min(), north.max(), 400)
    shift = result.glide_path_shift  # the flare's (0 on Table 2's track)
    ax_h.plot(x, track.height(x + shift), "k--", lw=1.0, label="track", gid="track")
    ax_h.set(xlabel="north of the aim point (m)", ylabel="height (m)")
    ax_v.set(xlabel="time (s)", ylabel="speed (m/s)")
    ax_sink.set(xlabel="time (s)", ylabel="sink rate (m/s)")
    ax_pitch.set(xlabel="time (s)", ylabel="pitch (°)")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    title = result.controller.upper() if result.controller else "landing"
    if n > 1:
        title += f", batch of {n}" + ("" if shown == n else f", first {shown} shown")
    fig.suptitle(title)
    return fig


def to_pandas(result: LandingResult, series: bool = False, member: int = 0) -> pandas.DataFrame:
    """The landings as a table, or one landing's time series.

    Parameters
    ----------
    result : LandingResult
    series : bool
        False (default): one row per landing, the columns of ``result.metrics`` (a landing that
        did not touch down has nan where it lacks a metric), index ``member``. True: the time
        series of aircraft ``member``, one row per control period.
    member : int
        Which aircraft's time series (with ``series=True``).

    Raises
    ------
    ValueError
        With ``series=True``, if the landing has no time series or ``member`` is out of range.
    ImportError
        If pandas is not installed (``pip install aimc[pandas]``).
    """
    pd = require_pandas()
    if not series:
        df = pd.DataFrame.from_records(list(result.metrics))
        df.index.name = "member"
        return df
    t, s = _series(result)
    n = next(iter(s.values())).shape[1] if s else 0
    if not 0 <= member < n:
        raise ValueError(f"member must be in 0 … {n - 1}; got {member}")
    return pd.DataFrame({"t": t, **{name: a[:, member] for name, a in s.items()}})
