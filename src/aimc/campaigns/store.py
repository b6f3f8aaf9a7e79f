"""A campaign's directory: the spec it was started with, the finished landings, the failures.

- ``campaign.json``: the spec (:meth:`CampaignSpec.to_json`): its name, landings per cell,
  identity and cells in grid order. A run on an existing directory must have the same identity
  (:meth:`CampaignSpec.identity`); only ``landings`` may rise, which extends the campaign.
- ``results/*.parquet``: one file per finished chunk, one row per landing (:data:`COLUMNS`).
  A chunk is written to a dot-file first, flushed to disk and renamed into place
  (``os.replace``, atomic on POSIX), so a file with the final name is complete and a partial one
  (a dot-file, or one not ending in ``.parquet``) is never read. A chunk's name comes from its
  cell and landings, so flying the same chunk again replaces the file instead of adding rows.
- ``failures/*.json``: one object per chunk that raised twice: its cell, landings, seeds,
  error and attempts. Its landings stay unfinished, so the next run flies them again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from .spec import CampaignSpec, Cell

#: The columns of a results file by type.
STRING_COLUMNS = ("cell", "controller", "wind", "turbulence", "fault", "engine")
INT_COLUMNS = ("landing", "seed")
#: The landing's mean wind (NED, m/s).
WIND_COLUMNS = ("wind_n", "wind_e", "wind_d")
#: The touchdown metrics (``aimc landing --json``'s names; NaN where a landing has none, e.g.
#: no touchdown, or ``model_gain`` without AIMC), then the true-or-false ones.
METRIC_COLUMNS = ("x", "y", "sink_rate", "drift_velocity", "crab_deg", "airspeed",
                  "ground_speed", "pitch_deg", "bank_deg", "heading_deg", "time", "flare_height",
                  "model_gain", "true_gain", "lambda", "rollout_distance", "max_wheel_offset",
                  "q_rms_error")
FLOAT_COLUMNS = WIND_COLUMNS + METRIC_COLUMNS
BOOL_COLUMNS = ("touched_down", "on_runway", "bounced", "stopped", "stopped_on_runway",
                "wing_strike", "tipped_over")
COLUMNS = STRING_COLUMNS + INT_COLUMNS + FLOAT_COLUMNS + BOOL_COLUMNS
SCHEMA = pa.schema([(c, pa.string()) for c in STRING_COLUMNS]
                   + [(c, pa.int64()) for c in INT_COLUMNS]
                   + [(c, pa.float64()) for c in FLOAT_COLUMNS]
                   + [(c, pa.bool_()) for c in BOOL_COLUMNS])

SPEC_FILE = "campaign.json"
#: The spec's keys behind each entry of :meth:`CampaignSpec.identity`, for messages.
_IDENTITY_KEYS = {"name": "[campaign] name", "seed": "[campaign] seed",
                  "flare": "[campaign] flare",
                  "aircraft_sha256": "[campaign] aircraft (the file's contents)",
                  "cells": "[grid] (its cells)", "sample": "[sample]"}


def finished_files(folder: Path, suffix: str) -> list[Path]:
    """The complete files of ``folder`` ending in ``suffix`` (no dot-files), sorted by name."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir()
                  if p.name.endswith(suffix) and not p.name.startswith(".") and p.is_file())


def campaign_dir(directory) -> Path:
    path = Path(directory)
    if not (path / SPEC_FILE).is_file():
        raise ValueError(f"directory must be a campaign directory (holding campaign.json); "
                         f"{str(path)!r} has no campaign.json")
    return path


def load_campaign(directory) -> dict:
    """The parsed ``campaign.json`` of the campaign ``directory``, checked: ``cells`` is a list
    of objects with distinct string labels, ``landings`` an integer >= 0 and ``name`` a
    string. Raises ``ValueError`` naming the file and the key at fault."""
    path = campaign_dir(directory) / SPEC_FILE
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} must hold a JSON object: {exc}") from exc
    if not isinstance(spec, dict):
        raise ValueError(f"{path} must hold a JSON object; got {type(spec).__name__}")
    cells = spec.get("cells")
    if not isinstance(cells, list):
        raise ValueError(f"{path}: 'cells' must be a list of cells; got {cells!r}")
    labels = []
    for i, cell in enumerate(cells):
        if not isinstance(cell, dict) or not isinstance(cell.get("label"), str):
            raise ValueError(f"{path}: cells[{i}] must be an object with a string 'label'; "
                             f"got {cell!r}")
        labels.append(cell["label"])
    repeated = sorted({lab for lab in labels if labels.count(lab) > 1})
    if repeated:
        raise ValueError(f"{path}: cell labels must be distinct; repeated: {repeated}")
    landings = spec.get("landings")
    if isinstance(landings, bool) or not isinstance(landings, int) or landings < 0:
        raise ValueError(f"{path}: 'landings' must be an integer >= 0; got {landings!r}")
    if not isinstance(spec.get("name"), str):
        raise ValueError(f"{path}: 'name' must be a string; got {spec.get('name')!r}")
    return spec


def chunk_name(cell: Cell, landings) -> str:
    """``<cell>-<first>-<last>-<hash of the landings>``: the same chunk, the same name."""
    landings = [int(i) for i in landings]
    digest = hashlib.blake2b(",".join(map(str, landings)).encode(), digest_size=4).hexdigest()
    return f"{cell.ident}-{landings[0]:010d}-{landings[-1]:010d}-{digest}"


def _atomic_write(path: Path, write) -> None:
    """``write(tmp)`` to a dot-file beside ``path``, flush it to disk and rename it to
    ``path``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class CampaignDir:
    """The directory of one campaign (the module docstring's layout)."""

    def __init__(self, path):
        self.path = Path(path)
        self.results = self.path / "results"
        self.failures = self.path / "failures"

    @contextlib.contextmanager
    def locked(self):
        """Hold the directory (created if need be) for one run: a second run on it, from this
        machine or another sharing the disk, is refused while this one lasts. The lock is the
        operating system's (``flock`` on ``DIR/.lock``), so it goes with the process, however
        that ends."""
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"--out {str(self.path)!r} is a file, not a directory")
        self.path.mkdir(parents=True, exist_ok=True)
        lock = self.path / ".lock"
        with open(lock, "a") as fh:
            try:
                import fcntl
            except ImportError:  # no flock here: one run at a time is then the user's to keep
                yield
                return
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ValueError(f"{self.path} is in use by another aimc campaign run (it holds "
                                 f"{lock}); wait for it to end or stop it") from None
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)

    def check(self, spec: CampaignSpec) -> bool:
        """Check, without writing, that ``spec`` may run here: a new campaign, or the one here
        with as many landings or more; True if it extends it (more landings than before).

        Raises
        ------
        ValueError
            If the directory holds another campaign (a different name, seed, aircraft file,
            flare, grid or wind sample, or fewer landings), naming the keys that changed.
        """
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"--out {str(self.path)!r} is a file, not a directory")
        if not (self.path / SPEC_FILE).exists():
            return False
        old = self.read_spec()
        new = spec.identity()
        changed = [_IDENTITY_KEYS.get(k, k) for k in new
                   if old.get("identity", {}).get(k) != new[k]]
        if changed:
            raise ValueError(f"{self.path} holds another campaign: its spec differs in "
                             f"{', '.join(changed)}; only [campaign] landings may change "
                             f"(raised, to extend it). Use another --out directory")
        if spec.landings < old["landings"]:
            raise ValueError(f"{self.path} holds {old['landings']} landings per cell; "
                             f"[campaign] landings = {spec.landings} would drop some. It "
                             f"may only be raised (to extend the campaign)")
        return spec.landings > old["landings"]

    def start(self, spec: CampaignSpec) -> None:
        """Write ``campaign.json`` for ``spec`` (after :meth:`check`) and the folders."""
        self.path.mkdir(parents=True, exist_ok=True)
        self.results.mkdir(exist_ok=True)
        self.failures.mkdir(exist_ok=True)
        text = json.dumps(spec.to_json(), indent=2) + "\n"
        _atomic_write(self.path / SPEC_FILE, lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def read_spec(self) -> dict:
        """``campaign.json``, checked (:func:`load_campaign`)."""
        return load_campaign(self.path)

    def finished(self) -> dict[str, np.ndarray]:
        """The landings of each cell (by label) in a finished results file, sorted and unique
        (int64; 8 bytes a finished landing)."""
        parts: dict[str, list] = {}
        for f in finished_files(self.results, ".parquet"):
            try:
                t = pq.read_table(f, columns=["cell", "landing"])
            except (OSError, ValueError) as exc:  # pyarrow's errors derive from these
                raise ValueError(f"{f} is not a readable results file: {exc}") from None
            landing = t["landing"].to_numpy()
            for label in pc.unique(t["cell"]).to_pylist():
                mask = pc.equal(t["cell"], label).to_numpy(zero_copy_only=False)
                parts.setdefault(label, []).append(landing[mask])
        return {k: np.unique(np.concatenate(v)) for k, v in parts.items()}

    def write_chunk(self, cell: Cell, table: pa.Table) -> Path:
        """Write a finished chunk (rows of :data:`SCHEMA`) atomically; its path."""
        path = self.results / (chunk_name(cell, table["landing"].to_pylist()) + ".parquet")
        _atomic_write(path, lambda tmp: pq.write_table(table, tmp))
        return path

    def write_failure(self, cell: Cell, landings, seeds, error: str, attempts: int) -> Path:
        """Record a chunk that raised ``attempts`` times (the last error's text)."""
        record = {"cell": cell.label, "landings": [int(i) for i in landings],
                  "seeds": [int(s) for s in seeds], "error": error, "attempts": attempts}
        path = self.failures / (chunk_name(cell, landings) + ".json")
        text = json.dumps(record, indent=1) + "\n"
        _atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
        return path

    def clear_failures(self, done: dict[str, np.ndarray]) -> int:
        """Remove the failure records whose landings have all been flown since
        (``done``: :meth:`finished`); how many."""
        removed = 0
        for f in finished_files(self.failures, ".json"):
            record = json.loads(f.read_text(encoding="utf-8"))
            if np.all(np.isin(record["landings"], done.get(record["cell"], []))):
                f.unlink()
                removed += 1
        return removed
