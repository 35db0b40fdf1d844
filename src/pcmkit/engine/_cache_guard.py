"""Keep numba's on-disk cache of the kernels consistent with their sources, across files.

numba keys a cached function on the modification time and size of the file that defines
it, not of the files its callees live in: after an edit of ``state.py`` alone, the cached
``newton_solve`` (``newton.py``) still holds the old ``_integrate_batch`` compiled into it.
A fresh install starts with an empty cache, but an editable install updated by ``git pull``
or a developer's edit does not. So, before any kernel runs, this module hashes the sources
of every module with cached kernels and, when the hash differs from the one recorded beside
them, deletes those modules' entries from numba's cache (in the directory numba's own cache
locators choose for each file: ``__pycache__``, ``NUMBA_CACHE_DIR`` or the user's cache):
numba compiles the kernels once more (with the compile notice). Where the record cannot be
written (a read-only install), nothing is done: such an install is replaced whole.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from pathlib import Path

STAMP = "pcmkit-kernels.sha256"


def kernel_sources() -> list[Path]:
    """The source files of the modules that hold cached kernels.

    Examples
    --------
    >>> sorted(p.name for p in kernel_sources())[:3]
    ['__init__.py', '_base.py', '_wavefront.py']
    """
    pkg = Path(__file__).resolve().parent
    return sorted(pkg.joinpath("kernels").glob("*.py")) + [
        pkg.parent / "analysis" / "_wavefront.py"]


def sources_digest(paths: Sequence[Path]) -> str:
    """SHA-256 over the files' names and contents, in the given order.

    Examples
    --------
    >>> len(sources_digest(kernel_sources()))
    64
    """
    h = hashlib.sha256()
    for p in paths:
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cache_dir(path: Path) -> Path | None:
    """Where numba caches the kernels of the source file ``path`` (its locators' choice).

    Examples
    --------
    >>> cache_dir(kernel_sources()[0]).name in ("__pycache__", "kernels")
    True
    """
    try:
        from numba.core.caching import CacheImpl
    except ImportError:  # pragma: no cover - numba's layout changed: nothing to clear
        return None
    for cls in CacheImpl._locator_classes:
        loc = cls.from_function(refresh, str(path))
        if loc is not None:
            return Path(loc.get_cache_path())
    return None


def cached_files(path: Path) -> list[Path]:
    """numba's index and data files of the kernels defined in ``path``.

    Examples
    --------
    >>> all(f.suffix in (".nbi", ".nbc") for f in cached_files(kernel_sources()[1]))
    True
    """
    d = cache_dir(path)
    if d is None or not d.is_dir():
        return []
    return sorted(f for ext in ("nbi", "nbc") for f in d.glob(f"{path.stem}.*.{ext}"))


def refresh(paths: Sequence[Path] | None = None, stamp: Path | None = None) -> bool:
    """Drop numba's cache of every kernel source if any of them changed since the last call.

    Parameters
    ----------
    paths : sequence of Path, optional
        The sources (default :func:`kernel_sources`).
    stamp : Path, optional
        Where the digest is kept (default ``__pycache__/pcmkit-kernels.sha256`` beside the
        kernels).

    Returns
    -------
    bool
        True if the sources had changed (their kernels' cache entries were deleted).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     a, b = pathlib.Path(d, "a.py"), pathlib.Path(d, "b.py")
    ...     _ = a.write_text("x = 1"); _ = b.write_text("y = 2")
    ...     s = pathlib.Path(d, "stamp")
    ...     first = refresh([a, b], s)   # no record yet: the cache is dropped, the digest kept
    ...     same = refresh([a, b], s)
    ...     _ = b.write_text("y = 3")
    ...     changed = refresh([a, b], s)
    >>> first, same, changed
    (True, False, True)
    """
    paths = list(kernel_sources() if paths is None else paths)
    if stamp is None:
        stamp = paths[0].parent / "__pycache__" / STAMP
    try:
        digest = sources_digest(paths)
        old = stamp.read_text().strip() if stamp.exists() else None
        if old == digest:
            return False
        # the record is written first (a place that cannot keep it would recompile every
        # run) and put in place after the deletion (a run stopped between them deletes again)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        for p in paths:  # also without a record: a cache from before the guard may be stale
            for f in cached_files(p):
                f.unlink(missing_ok=True)
        os.replace(tmp, stamp)
        return True
    except OSError:  # read-only or vanished: numba's own checks are all there is
        return False
