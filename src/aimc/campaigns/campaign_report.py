"""The report of a landing campaign: touchdown statistics per cell from its Parquet results.

A campaign directory holds

- ``campaign.json``: ``"cells"`` (the grid in order, each ``{"label", "controller", "wind",
  "turbulence", "fault", "engine"}``), ``"landings"`` (per cell) and ``"name"``;
- ``results/*.parquet``: one file per finished chunk, one row per landing (the cell's label
  in ``cell``, the index within the cell in ``landing``, the touchdown metrics). Files whose
  name starts with ``.`` or does not end in ``.parquet`` are chunks still being written and are
  ignored;
- ``failures/*.json``: one object per failed chunk ``{"cell", "landings", "seeds", "error",
  "attempts"}``. A failure is *outstanding* while some of its landings are missing from
  ``results/`` (a later run may have flown them).

:func:`load_results` reads the finished chunks, :func:`summarise` computes the statistics of
every cell (rates with their Wilson 95 % intervals, sink-rate percentiles, touchdown
dispersion) and the outstanding failures, :func:`write_report` writes them as ``summary.csv``
and ``summary.md`` with two figures, ``touchdowns.png`` and ``sink_cdf.png``.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..autoland import runway
from .statistics import wilson_interval
from .store import (
    BOOL_COLUMNS,
    FLOAT_COLUMNS,
    INT_COLUMNS,
    STRING_COLUMNS,
    campaign_dir,
    finished_files,
    load_campaign,
)

#: Touchdown sink rate (m/s) above which a landing is *firm*: firm above 1.0 m/s, hard above
#: 1.83 m/s (6 ft/s), structural limit 3.05 m/s (10 ft/s, 14 CFR 25.473). The same value as
#: :data:`aimc.autoland.runway.FIRM_SINK`, where the runway's definitions live.
FIRM_SINK: float = runway.FIRM_SINK
#: Touchdown sink rate (m/s) above which a landing is *hard*: 1.83 m/s (6 ft/s); firm above
#: 1.0 m/s, structural limit 3.05 m/s (10 ft/s, 14 CFR 25.473). The same value as
#: :data:`aimc.autoland.runway.HARD_SINK`.
HARD_SINK: float = runway.HARD_SINK
#: At most this many touchdowns per cell are drawn in ``touchdowns.png`` (a deterministic
#: subsample; the statistics always use every landing).
SCATTER_POINTS = 20_000
#: At most this many points per cell trace the empirical CDF in ``sink_cdf.png``.
CDF_POINTS = 5_000

#: The columns :func:`summarise` reads (every results file must have them).
REQUIRED_COLUMNS = ("cell", "landing", "touched_down", "on_runway", "bounced", "sink_rate",
                    "x", "y")
#: The rates of a cell, each over every landing present: name → what counts.
RATES = {
    "bounce": "bounced",
    "firm": f"touched down with a sink rate above {FIRM_SINK} m/s",
    "hard": f"touched down with a sink rate above {HARD_SINK} m/s",
    "off_runway": "not on the runway (a landing that never touched down counts)",
}
#: The columns of a cell's row, in the order of ``summary.csv``.
CELL_KEYS = ("label", "controller", "wind", "turbulence", "fault", "engine", "landings",
             "expected", "touched_down",
             *(f"{r}{s}" for r in RATES for s in ("", "_low", "_high")),
             "sink_p50", "sink_p95", "sink_p99", "abs_x_p95", "abs_y_max")
_CELL_FIELDS = ("label", "controller", "wind", "turbulence", "fault", "engine")


def _dtype(column: str):
    if column in STRING_COLUMNS:
        return object
    if column in INT_COLUMNS:
        return np.int64
    if column in BOOL_COLUMNS:
        return bool
    return np.float64


def load_results(directory, columns=None) -> dict[str, np.ndarray]:
    """Every finished chunk of the campaign ``directory`` (``results/*.parquet``, without the
    files whose name starts with ``.``), concatenated in file-name order: column name → numpy
    array, one entry per row (strings as object arrays).

    ``columns`` (a sequence of names, default all) reads only those. With no finished chunk the
    columns asked for (default: the layout's, see :data:`FLOAT_COLUMNS` and the others) are
    empty arrays of their type. Raises ``ValueError`` if ``directory`` holds no
    ``campaign.json`` or a results file lacks a column asked for (or one of
    :data:`REQUIRED_COLUMNS`, when reading all).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = campaign_dir(directory)
    wanted = None if columns is None else list(dict.fromkeys(columns))
    if wanted is not None and not all(isinstance(c, str) for c in wanted):
        raise TypeError(f"columns must be a sequence of column names; got {columns!r}")
    files = finished_files(path / "results", ".parquet")
    if not files:
        names = wanted or [*STRING_COLUMNS, *INT_COLUMNS, *FLOAT_COLUMNS, *BOOL_COLUMNS]
        return {c: np.empty(0, dtype=_dtype(c)) for c in names}
    tables = []
    for f in files:
        try:
            present = pq.read_schema(f).names
            missing = [c for c in (wanted or REQUIRED_COLUMNS) if c not in present]
            if not missing:
                tables.append(pq.read_table(f, columns=wanted))
        except (OSError, ValueError) as exc:  # pyarrow's errors derive from these
            raise ValueError(f"results file {f} cannot be read: {exc}") from None
        if missing:
            raise ValueError(f"results file {f} lacks the column(s) {missing}")
    table = pa.concat_tables(tables, promote_options="default")
    return {name: table.column(name).to_numpy() for name in table.column_names}


def _plain(value):
    """``value`` as a plain Python number for JSON: NaN and infinities become ``None``."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    value = float(value)
    return value if math.isfinite(value) else None


def _failures(path: Path, present: dict[str, np.ndarray]) -> list[dict]:
    """The outstanding failures of ``failures/*.json``: each object as written, plus ``file``
    (its name) and ``missing`` (its landings not in ``present``, the landing indices found per
    cell)."""
    out = []
    for f in finished_files(path / "failures", ".json"):
        try:
            failure = json.loads(f.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"failure file {f} must hold a JSON object: {exc}") from exc
        if (not isinstance(failure, dict) or not isinstance(failure.get("cell"), str)
                or not isinstance(failure.get("landings"), list)):
            raise ValueError(f"failure file {f} must hold an object with 'cell' (a label) and "
                             f"'landings' (a list of indices); got {failure!r}")
        wanted = np.asarray(failure["landings"], dtype=np.int64)
        have = present.get(failure["cell"], np.empty(0, dtype=np.int64))
        missing = wanted[~np.isin(wanted, have)]
        if missing.size:
            out.append({**failure, "file": f.name, "missing": [int(i) for i in missing]})
    return out


def _grouped(path: Path, spec: dict) -> tuple[list[dict[str, np.ndarray]], int]:
    """The rows of :data:`REQUIRED_COLUMNS` of each cell of ``spec`` (in its order), one per
    landing index (the first read), and the number of duplicate rows dropped."""
    cols = load_results(path, columns=REQUIRED_COLUMNS)
    labels = [c["label"] for c in spec["cells"]]
    position = {label: i for i, label in enumerate(labels)}
    names, inverse = np.unique(cols["cell"].astype(str), return_inverse=True)
    unknown = [str(u) for u in names if u not in position]
    if unknown:
        raise ValueError(f"results of {str(path)!r} hold rows of cells that campaign.json "
                         f"does not list: {unknown}")
    landing = cols["landing"].astype(np.int64)
    if landing.size and landing.min() < 0:
        raise ValueError(f"results of {str(path)!r} hold negative landing indices "
                         f"(minimum {int(landing.min())})")
    code = np.array([position[u] for u in names], dtype=np.int64)[inverse.reshape(-1)]
    # One row per (cell, landing): np.unique keeps the first row of each key and sorts the
    # keys, so the rows kept come grouped by cell in the grid's order.
    key = code * (int(landing.max(initial=0)) + 1) + landing
    _, keep = np.unique(key, return_index=True)
    bounds = np.searchsorted(code[keep], np.arange(len(labels) + 1))
    groups = [{name: cols[name][keep[bounds[i]:bounds[i + 1]]] for name in REQUIRED_COLUMNS}
              for i in range(len(labels))]
    return groups, int(landing.size - keep.size)


def _summary(path: Path) -> tuple[dict, list[dict[str, np.ndarray]]]:
    spec = load_campaign(path)
    groups, duplicates = _grouped(path, spec)
    pairs = list(zip(spec["cells"], groups, strict=True))
    rows = [_cell_row(c, g, spec["landings"]) for c, g in pairs]
    present = {c["label"]: g["landing"] for c, g in pairs}
    summary = {"name": spec["name"], "landings": sum(r["landings"] for r in rows),
               "duplicate_rows": duplicates, "cells": rows,
               "failures": _failures(path, present)}
    return summary, groups


def summarise(directory) -> dict:
    """The statistics of every cell of the campaign ``directory`` and its outstanding failures.

    Returns a dict of plain Python values (``json.dumps(..., allow_nan=False)`` accepts it):
    ``name``; ``landings`` (rows present in all); ``duplicate_rows`` (rows repeating a cell's
    landing index already read, e.g. a chunk written twice — they are counted once);
    ``cells``, one dict per cell in ``campaign.json``'s order (a cell without rows has 0
    landings) with the keys of :data:`CELL_KEYS`:

    - ``label`` … ``engine`` as in ``campaign.json``; ``landings`` (present), ``expected``
      (``campaign.json``'s ``landings``) and ``touched_down`` (counts);
    - the rates of :data:`RATES` over every landing present, each with its Wilson 95 % interval
      (``_low``, ``_high``): ``bounce`` (bounced), ``firm`` (touched down with a sink rate
      > :data:`FIRM_SINK`), ``hard`` (touched down with a sink rate > :data:`HARD_SINK`) and
      ``off_runway`` (not ``on_runway``, which includes every landing that did not touch down);
    - over the landings that touched down: ``sink_p50``, ``sink_p95``, ``sink_p99`` (m/s,
      percentiles with numpy's linear interpolation), ``abs_x_p95`` (m, the 95th percentile of
      |x|) and ``abs_y_max`` (m, the largest |y|).

    A statistic without data (a rate of a cell without rows, a percentile of a cell without a
    touchdown) is ``None``. ``failures``: the outstanding failures, each the failure's JSON
    object plus ``file`` and ``missing`` (its landings absent from the results).

    Raises ``ValueError`` if ``directory`` is not a campaign directory or its results hold
    rows of a cell that ``campaign.json`` does not list.
    """
    return _summary(campaign_dir(directory))[0]


def _cell_row(cell: dict, g: dict[str, np.ndarray], expected: int) -> dict:
    """One cell's row of :func:`summarise` from its rows ``g`` (one per landing)."""
    n = int(g["landing"].size)
    down = g["touched_down"].astype(bool)
    sink = g["sink_rate"].astype(np.float64)
    flags = {"bounce": g["bounced"].astype(bool),
             "firm": down & (sink > FIRM_SINK),
             "hard": down & (sink > HARD_SINK),
             "off_runway": ~g["on_runway"].astype(bool)}
    row = {k: (str(cell[k]) if isinstance(cell.get(k), str) else None) for k in _CELL_FIELDS}
    row.update(landings=n, expected=expected, touched_down=int(down.sum()))
    for name, flag in flags.items():
        k = int(flag.sum())
        low, high = wilson_interval(k, n) if n else (math.nan, math.nan)
        row.update({name: _plain(k / n if n else math.nan),
                    f"{name}_low": _plain(low), f"{name}_high": _plain(high)})
    td_sink = sink[down]
    if td_sink.size:
        p50, p95, p99 = np.percentile(td_sink, [50, 95, 99])
        x95 = np.percentile(np.abs(g["x"][down]), 95)
        ymax = np.max(np.abs(g["y"][down]))
    else:
        p50 = p95 = p99 = x95 = ymax = math.nan
    row.update(sink_p50=_plain(p50), sink_p95=_plain(p95), sink_p99=_plain(p99),
               abs_x_p95=_plain(x95), abs_y_max=_plain(ymax))
    return row


def _rate_text(row: dict, name: str) -> str:
    """A rate and its interval in % for the markdown table, e.g. ``1.2 % [0.7, 2.0]``: one
    number of decimals for the three, at least one and enough to show the first significant
    digit of the smallest non-zero value."""
    if row[name] is None:
        return "—"
    values = [100.0 * row[k] for k in (name, f"{name}_low", f"{name}_high")]
    smallest = min((v for v in values if v > 0.0), default=1.0)
    digits = min(9, max(1, -math.floor(math.log10(smallest))))
    rate, low, high = (f"{v:.{digits}f}" for v in values)
    return f"{rate} % [{low}, {high}]"


def _number(value, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _cell_text(text: str) -> str:
    """``text`` made safe for a markdown table cell (no ``|``, no line break)."""
    return " ".join(str(text).split()).replace("|", "/")


def _markdown(summary: dict) -> str:
    cells = summary["cells"]
    expected = sum(c["expected"] for c in cells)
    lines = [f"# Campaign {_cell_text(summary['name'])}", "",
             f"{summary['landings']:,} landings of {expected:,} expected in {len(cells)} "
             f"cells; rates in % with their Wilson 95 % intervals. Firm: touched down with a "
             f"sink rate above {FIRM_SINK} m/s; hard: above {HARD_SINK} m/s (6 ft/s); off "
             f"runway includes the landings that never touched down. Sink and dispersion "
             f"statistics are over the landings that touched down.", ""]
    if summary["duplicate_rows"]:
        lines += [f"{summary['duplicate_rows']} duplicate rows (a landing written twice) were "
                  f"counted once.", ""]
    header = ("cell", "landings", "touched down", "bounce", "firm", "hard", "off runway",
              "sink p50 (m/s)", "sink p95 (m/s)", "sink p99 (m/s)", "p95 abs x (m)",
              "max abs y (m)")
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|")
    for c in cells:
        values = (_cell_text(c["label"]), f"{c['landings']:,} / {c['expected']:,}",
                  f"{c['touched_down']:,}", *(_rate_text(c, r) for r in RATES),
                  _number(c["sink_p50"]), _number(c["sink_p95"]), _number(c["sink_p99"]),
                  _number(c["abs_x_p95"], 1), _number(c["abs_y_max"], 2))
        lines.append("| " + " | ".join(values) + " |")
    failures = summary["failures"]
    if failures:
        lines += ["", f"## Outstanding failures ({len(failures)})", ""]
        for f in failures:
            error = str(f.get("error", "")).strip().splitlines()
            first = error[0][:300] if error else "(no error message)"
            lines.append(f"- `{f['file']}`, cell {f['cell']}: {len(f['missing'])} of "
                         f"{len(f['landings'])} landings missing, {f.get('attempts', '?')} "
                         f"attempt(s): {first}")
    return "\n".join(lines) + "\n"


def _write_csv(rows: list[dict], path: Path) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(CELL_KEYS))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in CELL_KEYS})
    return path


def sample_indices(n: int, limit: int) -> np.ndarray:
    """At most ``limit`` of the indices 0 … n−1, sorted: all of them when ``n`` <= ``limit``,
    otherwise a uniform random subset drawn from a fixed seed (the same for every call)."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
        raise ValueError(f"n must be an integer >= 0; got {n!r}")
    if isinstance(limit, bool) or not isinstance(limit, int | np.integer) or limit < 1:
        raise ValueError(f"limit must be an integer >= 1; got {limit!r}")
    if n <= limit:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).choice(int(n), size=int(limit), replace=False))


def _touchdowns(groups: list[dict[str, np.ndarray]], labels: list[str]) -> dict:
    """x, y and sink rate of the touchdowns of each cell (label → columns)."""
    out = {}
    for label, g in zip(labels, groups, strict=True):
        down = g["touched_down"].astype(bool)
        out[label] = {k: g[k][down].astype(np.float64) for k in ("x", "y", "sink_rate")}
    return out


def _figure():
    """A figure and its axes drawn by the Agg canvas, without pyplot (no global backend, no
    figure to close; safe in worker threads)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 5))
    return fig, fig.subplots()


def _colours(n: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def _note_empty(ax) -> None:
    ax.text(0.5, 0.5, "no landing has touched down yet", transform=ax.transAxes,
            ha="center", va="center", color="0.4")


def _save(fig, ax, path: Path) -> Path:
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def _scatter_figure(points: dict, path: Path, name: str) -> Path:
    fig, ax = _figure()
    drawn = 0
    for (label, p), colour in zip(points.items(), _colours(len(points)), strict=True):
        if not p["x"].size:
            continue
        k = sample_indices(p["x"].size, SCATTER_POINTS)
        shown = "" if k.size == p["x"].size else f" ({k.size:,} of {p['x'].size:,} shown)"
        ax.scatter(p["x"][k], p["y"][k], s=4, alpha=0.4, color=colour, linewidths=0,
                   label=label + shown)
        drawn += 1
    half = runway.WIDTH / 2
    for edge in (-half, half):
        ax.axhline(edge, color="k", lw=0.8, ls="--")
    ax.plot([], [], color="k", lw=0.8, ls="--", label=f"runway edges (y = ±{half:g} m)")
    if not drawn:
        _note_empty(ax)
    ax.set_xlabel("touchdown x from the aim point, along the runway (m)")
    ax.set_ylabel("touchdown y, across the runway (m)")
    ax.set_title(f"Touchdowns\n{name}", fontsize=10)
    ax.legend(fontsize=6, markerscale=3, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, ax, path)


def _cdf_figure(points: dict, path: Path, name: str) -> Path:
    fig, ax = _figure()
    drawn = 0
    for (label, p), colour in zip(points.items(), _colours(len(points)), strict=True):
        sink = np.sort(p["sink_rate"])
        n = sink.size
        if not n:
            continue
        prob = np.arange(1, n + 1) / n
        # Evenly spaced ranks of the sorted values (the first and last among them) trace the
        # whole CDF with at most CDF_POINTS steps.
        k = np.unique(np.linspace(0, n - 1, min(n, CDF_POINTS)).round().astype(np.int64))
        ax.step(sink[k], prob[k], where="post", color=colour, lw=1.0, label=label)
        drawn += 1
    for value, text in ((FIRM_SINK, "firm"), (HARD_SINK, "hard (6 ft/s)")):
        ax.axvline(value, color="k", lw=0.8, ls=":")
        ax.text(value, 0.02, f" {text} {value:g} m/s", rotation=90, va="bottom", fontsize=7)
    if not drawn:
        _note_empty(ax)
    ax.set_ylim(0.0, 1.0)
    ax.set_xlabel("sink rate at touchdown (m/s)")
    ax.set_ylabel("fraction of touchdowns at or below")
    ax.set_title(f"Touchdown sink rate, empirical CDF\n{name}", fontsize=10)
    if drawn:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, ax, path)


def write_report(directory) -> dict:
    """Write the report of the campaign ``directory`` into it and return :func:`summarise`'s
    dict with ``paths`` added (name → the written file, as a string):

    - ``csv``: ``summary.csv``, one row per cell with the columns of :data:`CELL_KEYS` (rates
      as fractions, intervals in ``_low`` / ``_high``; a missing statistic is empty);
    - ``markdown``: ``summary.md``, a table of the cells (rates in % with their intervals,
      e.g. ``1.2 % [0.7, 2.0]``) and the outstanding failures, if any;
    - ``touchdowns``: ``touchdowns.png``, touchdown x against y per cell (at most
      :data:`SCATTER_POINTS` per cell, a deterministic subsample) with the runway's edges;
    - ``sink_cdf``: ``sink_cdf.png``, the empirical CDF of the touchdown sink rate per cell
      (every touchdown; at most :data:`CDF_POINTS` steps drawn) with :data:`FIRM_SINK` and
      :data:`HARD_SINK` marked.

    The figures are written (with a note) even when no landing has touched down yet. The
    figures are drawn without pyplot, so the caller's matplotlib backend is left alone.
    Raises ``ValueError`` as :func:`summarise` does.
    """
    path = campaign_dir(directory)
    summary, groups = _summary(path)
    points = _touchdowns(groups, [c["label"] for c in summary["cells"]])
    paths = {
        "csv": _write_csv(summary["cells"], path / "summary.csv"),
        "markdown": path / "summary.md",
        "touchdowns": _scatter_figure(points, path / "touchdowns.png", summary["name"]),
        "sink_cdf": _cdf_figure(points, path / "sink_cdf.png", summary["name"]),
    }
    paths["markdown"].write_text(_markdown(summary), encoding="utf-8")
    return {**summary, "paths": {k: str(v) for k, v in paths.items()}}
