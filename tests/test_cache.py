"""numba's on-disk cache dropped when the package's sources change (:mod:`aimc._cache`), on a
throw-away tree: the files deleted and kept are checked on the file system, the stamp against
a SHA-256 computed here, and where the cache lives under ``NUMBA_CACHE_DIR`` against where
numba itself writes it."""

import hashlib
import os
import subprocess
import sys
from pathlib import Path

from aimc import _cache


def _tree(root: Path) -> dict:
    (root / "sub" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "a.py").write_text("x = 1\n")
    (root / "sub" / "b.py").write_text("y = 2\n")
    files = {"index": root / "__pycache__" / "a.f-3.py311.nbi",
             "data": root / "__pycache__" / "a.f-3.py311.1.nbc",
             "sub": root / "sub" / "__pycache__" / "b.g-1.py311.nbi",
             "bytecode": root / "__pycache__" / "a.cpython-311.pyc"}
    for f in files.values():
        f.write_bytes(b"cached")
    return files


def test_the_digest_covers_every_source_file_and_its_path(tmp_path):
    _tree(tmp_path)
    h = hashlib.sha256()
    for rel, text in (("a.py", "x = 1\n"), ("sub/b.py", "y = 2\n")):
        h.update(rel.encode() + b"\0" + text.encode())
    assert _cache.sources_digest(tmp_path) == h.hexdigest()
    (tmp_path / "sub" / "b.py").rename(tmp_path / "sub" / "c.py")  # same text, new path
    assert _cache.sources_digest(tmp_path) != h.hexdigest()


def test_caches_go_when_a_source_changes_and_stay_while_none_does(tmp_path):
    files = _tree(tmp_path)
    # no stamp yet: whatever is cached may be stale
    assert _cache.invalidate_stale(tmp_path) == 3
    assert [n for n, f in files.items() if f.exists()] == ["bytecode"]
    stamp = tmp_path / "__pycache__" / _cache.STAMP
    assert stamp.read_text().strip() == _cache.sources_digest(tmp_path)
    # the sources as stamped: new cache entries are kept
    files["index"].write_bytes(b"cached")
    assert _cache.invalidate_stale(tmp_path) == 0 and files["index"].exists()
    # a kernel's file edited: every cache entry in the tree goes, the stamp follows
    files["sub"].write_bytes(b"cached")
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert _cache.invalidate_stale(tmp_path) == 2
    assert not files["index"].exists() and not files["sub"].exists()
    assert stamp.read_text().strip() == _cache.sources_digest(tmp_path)


def test_a_tree_that_cannot_be_written_is_left_as_it_is(tmp_path, monkeypatch):
    files = _tree(tmp_path)

    def refuse(self, missing_ok=False):
        raise PermissionError(f"read-only: {self}")

    monkeypatch.setattr(Path, "unlink", refuse)
    assert _cache.invalidate_stale(tmp_path) == 0
    assert all(f.exists() for f in files.values())


def test_check_clears_the_cache_where_numba_keeps_it(monkeypatch):
    from numba.core import config

    calls = []
    monkeypatch.setattr(_cache, "invalidate_stale", lambda *a: calls.append(a))
    monkeypatch.setattr(config, "CACHE_DIR", "/somewhere/else")
    _cache.check()
    root = Path(_cache.__file__).parent
    # there, and in the tree, numba's fallback when that directory cannot be written to
    assert calls == [(root, Path("/somewhere/else")), (root,)]
    monkeypatch.setattr(config, "CACHE_DIR", "")
    _cache.check()
    assert calls[2:] == [(root,)]


def test_a_cache_under_numba_cache_dir_goes_when_a_source_changes(tmp_path):
    pkg, cache = tmp_path / "pkg", tmp_path / "cache"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    ours = [_cache.cache_folder(cache, pkg) / "a.f-3.py311.nbi",
            _cache.cache_folder(cache, pkg / "sub") / "b.g-1.py311.1.nbc"]
    theirs = cache / "other_0123456789abcdef" / "c.h-1.py311.nbi"  # another package's
    for f in (*ours, theirs):
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(b"cached")
    assert _cache.invalidate_stale(pkg, cache) == 2
    assert not any(f.exists() for f in ours) and theirs.exists()
    stamp = _cache.cache_folder(cache, pkg) / _cache.STAMP
    assert stamp.read_text().strip() == _cache.sources_digest(pkg)
    assert not (pkg / "__pycache__").exists()  # nothing written into the tree
    ours[0].write_bytes(b"cached")
    assert _cache.invalidate_stale(pkg, cache) == 0 and ours[0].exists()
    (pkg / "sub" / "b.py").write_text("y = 3\n")
    assert _cache.invalidate_stale(pkg, cache) == 1
    assert not ours[0].exists() and theirs.exists()


def test_the_cache_folder_is_where_numba_writes_the_cache(tmp_path):
    # the ground truth: numba itself, in a fresh interpreter, caching a function of a module
    # in a folder of our making under a NUMBA_CACHE_DIR of our making
    mod, cache = tmp_path / "mod", tmp_path / "cache"
    mod.mkdir()
    (mod / "m.py").write_text("from numba import njit\n\n\n@njit(cache=True)\n"
                              "def f(x):\n    return x + 1\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    subprocess.run([sys.executable, "-c", "import m; assert m.f(1) == 2"], cwd=mod, env=env,
                   check=True, timeout=300)
    written = {p.parent for p in cache.rglob("*.nbi")}
    assert written == {_cache.cache_folder(cache, mod)}
