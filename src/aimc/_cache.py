"""Keeping numba's on-disk cache consistent with the package's sources (checked when ``aimc``
is imported, before any kernel module loads its cache).

numba keys a cached function on its own source file only: when a kernel changes, a cached
function in another file that calls or inlines it (the compiled landing loop inlines dozens)
keeps running the old code, and its results silently differ from the object path's. So at
import the package hashes its own ``.py`` files and, when the hash differs from the one stamped
beside the cache, deletes the cache files in its tree (numba compiles afresh and caches again).
A fresh clone or a new install starts without a stamp and has nothing to delete. Caches that
``NUMBA_CACHE_DIR`` moves outside the tree are left alone (delete them after an edit), as is
a tree that cannot be written to (an installed package, whose files change only on reinstall,
which renews every file's time stamp and with it every cache entry).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: The stamp's file, in the package's own ``__pycache__``.
STAMP = "numba-sources.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_digest(root: Path) -> str:
    """SHA-256 of every ``.py`` file under ``root``, with its path relative to ``root``."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def invalidate_stale(root: Path) -> int:
    """Delete the numba cache files under ``root`` if its sources changed since the stamp;
    returns how many were deleted (0 as well when nothing had changed or the tree cannot be
    written to)."""
    root = Path(root)
    stamp = root / "__pycache__" / STAMP
    try:
        digest = sources_digest(root)
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return 0
        removed = 0
        for cache in root.rglob("__pycache__"):
            for f in cache.iterdir():
                if f.suffix in CACHE_SUFFIXES:
                    f.unlink(missing_ok=True)
                    removed += 1
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{STAMP}.{os.getpid()}")
        tmp.write_text(digest + "\n")
        tmp.replace(stamp)  # atomic: a concurrent import reads the old stamp or the new one
        return removed
    except OSError:
        return 0


def check() -> None:
    """:func:`invalidate_stale` on this package's tree, unless ``NUMBA_CACHE_DIR`` moves the
    cache elsewhere."""
    if not os.environ.get("NUMBA_CACHE_DIR"):
        invalidate_stale(Path(__file__).parent)


check()
