"""The base of every exception pcmkit raises on purpose.

Each pcmkit exception also keeps its builtin base (a :class:`~pcmkit.DesignError` is a
:class:`ValueError`, a :class:`~pcmkit.drivers.DriverError` a :class:`RuntimeError`), so
``except PcmkitError`` catches whatever the package refuses or fails at, while
``except ValueError`` goes on working as before.

Examples
--------
>>> import pcmkit
>>> try:
...     pcmkit.load_design("no-such-robot")
... except pcmkit.PcmkitError as exc:
...     type(exc).__name__, isinstance(exc, ValueError)
('DesignError', True)
"""

from __future__ import annotations

__all__ = ["PcmkitError"]


class PcmkitError(Exception):
    """Base class of the errors pcmkit raises on purpose (bad input, refused command, ...).

    Not raised itself: each subclass names what went wrong, e.g. :class:`pcmkit.DesignError`,
    :class:`pcmkit.io.FileFormatError`, :class:`pcmkit.drivers.DriverError`.

    Examples
    --------
    >>> from pcmkit.errors import PcmkitError
    >>> from pcmkit.io import FileFormatError
    >>> issubclass(FileFormatError, PcmkitError) and issubclass(FileFormatError, ValueError)
    True
    """
