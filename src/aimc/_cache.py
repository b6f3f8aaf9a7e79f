"""Keeping numba's on-disk cache consistent with the package's sources (checked when ``aimc``
is imported, before any kernel module loads its cache).

numba keys a cached function on its own source file only: when a kernel changes, a cached
function in another file that calls or inlines it (the compiled landing loop inlines dozens)
keeps running the old code, and its results silently differ from the object path's. So at
import the package hashes its own ``.py`` files and, when the hash differs from the one stamped
beside the cache, deletes its cache files (numba compiles afresh and caches again). A fresh
clone or a new install starts without a stamp and has nothing to delete.

Where the cache lives is numba's rule: beside the sources, in each folder's ``__pycache__``;
or, when numba's ``CACHE_DIR`` is set (the environment's ``NUMBA_CACHE_DIR``), in one folder
per source folder under it, named ``<folder>_<SHA-1 of the folder's absolute path>``
(:func:`cache_folder`). The stamp then lives in the package's own folder there, and only the
package's folders are cleared: other packages' caches in the same directory are left alone.
The tree's own cache is checked as well, since numba falls back to it when that directory
cannot be written to.
A cache that cannot be written to is left as it is (an installed package without
``NUMBA_CACHE_DIR``, whose files change only on reinstall, which renews every file's time stamp
and with it every cache entry).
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


def cache_folder(cache_dir: Path, folder: Path) -> Path:
    """Where numba keeps the cache of the sources in ``folder`` when its ``CACHE_DIR`` is
    ``cache_dir``: ``<folder's name>_<SHA-1 of its absolute path>`` under it (numba's
    ``UserProvidedCacheLocator``)."""
    path = os.path.abspath(folder)
    digest = hashlib.sha1(path.encode()).hexdigest()
    return Path(cache_dir) / f"{os.path.basename(path)}_{digest}"


def _cache_folders(root: Path, cache_dir: Path | None) -> list[Path]:
    """The folders that hold the cache of the sources under ``root``: each ``__pycache__`` in
    the tree, or with ``cache_dir`` the folder :func:`cache_folder` names for each source
    folder."""
    if cache_dir is None:
        return sorted(root.rglob("__pycache__"))
    sources = sorted({p.parent for p in root.rglob("*.py")} | {root})
    return [cache_folder(cache_dir, d) for d in sources]


def invalidate_stale(root: Path, cache_dir: Path | None = None) -> int:
    """Delete the numba cache files of the sources under ``root`` if they changed since the
    stamp: those in the tree, or with ``cache_dir`` (numba's ``CACHE_DIR``) those numba keeps
    there for this tree. Returns how many were deleted (0 as well when nothing had changed or
    the cache cannot be written to)."""
    root = Path(root)
    home = root / "__pycache__" if cache_dir is None else cache_folder(cache_dir, root)
    stamp = home / STAMP
    try:
        digest = sources_digest(root)
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return 0
        removed = 0
        for cache in _cache_folders(root, cache_dir):
            if not cache.is_dir():
                continue
            for f in cache.iterdir():
                if f.suffix in CACHE_SUFFIXES:
                    f.unlink(missing_ok=True)
                    removed += 1
        home.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_name(f"{STAMP}.{os.getpid()}")
        tmp.write_text(digest + "\n")
        tmp.replace(stamp)  # atomic: a concurrent import reads the old stamp or the new one
        return removed
    except OSError:
        return 0


def check() -> None:
    """:func:`invalidate_stale` on this package's tree wherever numba may keep its cache: under
    its ``CACHE_DIR`` (from ``NUMBA_CACHE_DIR``) when that is set, and in the tree, where numba
    caches without one and falls back to when that directory cannot be written to."""
    from numba.core import config

    root = Path(__file__).parent
    if config.CACHE_DIR:
        invalidate_stale(root, Path(config.CACHE_DIR))
    invalidate_stale(root)


check()
