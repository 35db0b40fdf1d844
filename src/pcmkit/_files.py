"""Atomic file publication and output-path checks shared by every writer (private).

Writers create a temporary file next to the target (``tempfile.mkstemp``, mode 0600) and then
call :func:`publish`, which gives it the permissions a normal ``open(path, "w")`` would have
(0666 minus the umask) and moves it over the target with :func:`os.replace`.
"""

from __future__ import annotations

import os


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def publish(tmp: str | os.PathLike, target: str | os.PathLike) -> None:
    """Give ``tmp`` the usual permissions and atomically move it to ``target``.

    Examples
    --------
    >>> import os, stat, tempfile
    >>> d = tempfile.mkdtemp()
    >>> fd, tmp = tempfile.mkstemp(dir=d)
    >>> os.close(fd)
    >>> publish(tmp, os.path.join(d, "out.txt"))
    >>> stat.S_IMODE(os.stat(os.path.join(d, "out.txt")).st_mode) == _default_mode()
    True
    """
    os.chmod(tmp, _default_mode())
    os.replace(tmp, target)


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """True if two paths name the same file (existing: the same inode; else the same path).

    Examples
    --------
    >>> same_file("a/../b.csv", "b.csv"), same_file("a.csv", "b.csv")
    (True, False)
    """
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def output_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot be written as an output file, or None if it can.

    Checks what a later write needs, before any work is done: a path that is not empty or
    a folder, an existing folder, and that a file can be created in it (a temporary file is
    made and removed: permission bits alone do not tell, e.g. under /proc or on a
    read-only mount).

    Examples
    --------
    >>> import tempfile
    >>> output_problem(tempfile.mkdtemp() + "/out.csv") is None
    True
    >>> output_problem("/no/such/folder/out.csv")
    "folder '/no/such/folder' does not exist"
    """
    import tempfile

    text = os.fspath(path)
    if not text.strip():
        return "empty file name"
    if os.path.isdir(text):
        return f"{text!r} is a folder"
    folder = os.path.dirname(text) or "."
    if not os.path.isdir(folder):
        return f"folder {folder!r} does not exist"
    if os.path.exists(text) and not os.access(text, os.W_OK):
        return f"{text!r} is not writable"
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pcmkit-probe.", suffix=".tmp")
    except OSError as exc:
        return f"cannot create a file in {folder!r} ({exc.strerror or exc})"
    os.close(fd)
    try:
        os.unlink(probe)
    except OSError:
        pass
    return None
