"""numba's on-disk cache dropped when the package's sources change (:mod:`aimc._cache`), on a
throw-away tree: the files deleted and kept are checked on the file system, the stamp against
a SHA-256 computed here."""

import hashlib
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


def test_a_cache_moved_out_of_the_tree_is_not_touched(monkeypatch):
    calls = []
    monkeypatch.setattr(_cache, "invalidate_stale", calls.append)
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/somewhere/else")
    _cache.check()
    assert calls == []
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    _cache.check()
    assert calls == [Path(_cache.__file__).parent]
