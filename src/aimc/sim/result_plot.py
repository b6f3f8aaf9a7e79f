"""Figures and tables of a closed-loop run: :func:`plot` and :func:`to_pandas`.

Both take a :class:`~aimc.sim.engine.SimulationResult` as their first argument. A single run has
time series of shape (n,); a batch of N members has (n, N) (axis 0 is time, as everywhere in
:mod:`aimc.sim`).

``plot`` draws the reference and the output over time on one axes and the applied input on a
second; a batch is drawn member by member in thin lines (the first ``members`` of them).

``to_pandas`` returns one row per sample with the columns ``t, r, y, y_meas, u`` and every
controller signal that has one value per sample (``ym``, ``lam``, ``status`` …; vector signals
such as AIMC's ``theta`` stay in ``result.signals``). A batch comes in long format: a leading
``member`` column (0 … N−1), the samples of member 0 first, then member 1, and so on, so
``df[df.member == i]`` is member i's run and ``df.pivot(index="t", columns="member",
values="y")`` gives back the (n, N) array. pandas is optional (``pip install aimc[pandas]``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import matplotlib.figure
    import pandas

    from .engine import SimulationResult

BASE = ("r", "y", "y_meas", "u")


def _n_members(result) -> int | None:
    """None for a single run, N for a batch."""
    y = np.asarray(result.y)
    return None if y.ndim == 1 else y.shape[1]


def plot(result: SimulationResult, ax=None, *, members: int = 10) -> matplotlib.figure.Figure:
    """Reference, output and input of a run against time.

    Parameters
    ----------
    result : SimulationResult
        A single run or a batch.
    ax : sequence of two matplotlib Axes, optional
        Where to draw the output (with the reference) and the input. Default: a new figure with
        two stacked axes sharing the time axis.
    members : int
        For a batch, how many members to draw (the first ones; default 10).

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes. Each line's label is ``reference``, ``output`` or ``input``
        (for a batch, member 0's; later members' labels start with ``_`` so legends skip them),
        and its gid names the array and member: ``"r"``, ``"y"``, ``"u"``, or ``"y[3]"``.
    """
    members = int(members)
    if members < 1:
        raise ValueError(f"members must be at least 1; got {members}")
    if ax is None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
    else:
        axes = list(np.ravel(ax)) if not hasattr(ax, "plot") else [ax]
        if len(axes) != 2:
            raise ValueError(f"ax must be two Axes (output, input); got {len(axes)}")
        fig = axes[0].figure
    ax_y, ax_u = axes
    t = np.asarray(result.t)
    n = _n_members(result)
    cols = [None] if n is None else range(min(n, members))
    thin = {} if n is None else {"lw": 0.8, "alpha": 0.7}
    for j, i in enumerate(cols):
        def pick(a, i=i):
            a = np.asarray(a)
            return a if i is None else a[:, i]

        suffix = "" if i is None else f"[{i}]"
        hidden = "" if j == 0 else "_"
        ax_y.plot(t, pick(result.r), "k--", lw=1.0, label=hidden + "reference",
                  gid="r" + suffix)
        ax_y.plot(t, pick(result.y), color="C0", label=hidden + "output", gid="y" + suffix,
                  **thin)
        ax_u.plot(t, pick(result.u), color="C1", label=hidden + "input", gid="u" + suffix,
                  **thin)
    ax_y.set_ylabel("output y, reference r")
    ax_u.set_ylabel("input u")
    ax_u.set_xlabel("time (s)")
    if n is not None:
        shown = min(n, members)
        ax_y.set_title(f"batch of {n}" + ("" if shown == n else f", first {shown} shown"))
    ax_y.legend(loc="best")
    ax_y.grid(True, alpha=0.3)
    ax_u.grid(True, alpha=0.3)
    return fig


def require_pandas():
    """pandas, or an ImportError that names the extra to install."""
    try:
        import pandas
    except ImportError as exc:
        raise ImportError(
            "to_pandas needs pandas, an optional dependency: pip install aimc[pandas]"
        ) from exc
    return pandas


def to_pandas(result: SimulationResult) -> pandas.DataFrame:
    """The run as a table: one row per sample (a batch: per member and sample).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    pandas.DataFrame
        Columns ``t, r, y, y_meas, u`` and the controller signals with one value per sample, in
        the order of ``result.signals``. For a batch, a leading ``member`` column and n·N rows,
        member by member (see the module docstring).

    Raises
    ------
    ImportError
        If pandas is not installed (``pip install aimc[pandas]``).

    Examples
    --------
    >>> import aimc
    >>> from aimc.sim.result_plot import to_pandas
    >>> pid = aimc.PID(aimc.PIDGains(kp=1.0, ti=1.0), 0.05)
    >>> res = aimc.simulate(aimc.FOPTD(1.0, 1.0, 0.2), pid, 1.0, 0.05)
    >>> df = to_pandas(res)
    >>> df.columns.tolist(), len(df)
    (['t', 'r', 'y', 'y_meas', 'u'], 21)
    """
    pd = require_pandas()
    t = np.asarray(result.t)
    n_t = t.shape[0]
    n = _n_members(result)
    shape = (n_t,) if n is None else (n_t, n)
    columns = {name: np.asarray(getattr(result, name)) for name in BASE}
    for name, value in result.signals.items():
        if name in columns or name == "t":
            continue
        a = np.asarray(value)
        if a.shape == shape:
            columns[name] = a
    if n is None:
        return pd.DataFrame({"t": t, **columns})
    data = {"member": np.repeat(np.arange(n), n_t), "t": np.tile(t, n)}
    # column-major ravel: all samples of member 0, then member 1, ...
    data.update({name: a.ravel(order="F") for name, a in columns.items()})
    return pd.DataFrame(data)
