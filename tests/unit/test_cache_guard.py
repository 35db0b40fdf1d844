"""The guard against numba caches that outlive a callee's source (pcmkit.engine._cache_guard)."""

from __future__ import annotations

import re
from pathlib import Path

from pcmkit.engine import _cache_guard as guard

SRC = Path(__file__).resolve().parents[2] / "src" / "pcmkit"


def test_every_module_with_cached_kernels_is_watched():
    cached = {p.resolve() for p in SRC.rglob("*.py")
              if re.search(r"cache\s*=\s*True|\*\*_JIT", p.read_text())}
    watched = {p.resolve() for p in guard.kernel_sources()}
    assert cached <= watched, sorted(str(p) for p in cached - watched)


def _cache_entries(src: Path) -> list[Path]:
    """Index and data files as numba names them, where numba would keep them for ``src``."""
    d = guard.cache_dir(src)
    d.mkdir(parents=True, exist_ok=True)
    files = [d / f"{src.stem}.kernel-12.py311.nbi", d / f"{src.stem}.kernel-12.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"cached")
    return files


def test_a_changed_source_drops_the_cache_of_every_source(tmp_path):
    files = [tmp_path / f"{n}.py" for n in "abc"]
    for f in files:
        f.write_text(f"# {f.name}\n")
    stamp = tmp_path / "record" / guard.STAMP
    assert guard.refresh(files, stamp)  # the first time: no record of what was compiled
    entries = [e for f in files for e in _cache_entries(f)]
    other = entries[0].with_name("other.kernel-3.py311.nbi")  # another module's: kept
    other.write_bytes(b"cached")
    assert not guard.refresh(files, stamp)
    assert all(e.exists() for e in entries)  # unchanged sources: the cache is kept
    files[2].write_text("# changed\n")
    assert guard.refresh(files, stamp)
    assert not any(e.exists() for e in entries)  # a's and b's too: they may call into c
    assert other.exists()
    assert not guard.refresh(files, stamp)


def test_a_place_that_cannot_keep_the_record_is_left_alone(tmp_path):
    f = tmp_path / "a.py"
    f.write_text("x = 1\n")
    entries = _cache_entries(f)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert not guard.refresh([f], blocker / "stamp")  # its directory cannot be made
    assert all(e.exists() for e in entries)  # not dropped: it would recompile every run
