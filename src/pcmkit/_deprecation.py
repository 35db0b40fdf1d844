"""Old public names that still work but warn (:class:`DeprecationWarning`) and name the new one.

Examples
--------
>>> import warnings
>>> from pcmkit._deprecation import warn_renamed
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     warn_renamed("pcmkit.old", "pcmkit.new")
>>> str(caught[0].message)
'pcmkit.old is deprecated: use pcmkit.new (same arguments, same result)'
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["renamed_attribute", "warn_renamed"]


def warn_renamed(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that ``old`` is now called ``new``.

    Parameters
    ----------
    old, new : str
        Dotted names, e.g. ``"pcmkit.design.load_design"``.
    stacklevel : int
        Passed to :func:`warnings.warn`; the default 3 names the caller of the function
        that calls this one (the code that still uses the old name).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_renamed("pcmkit.a", "pcmkit.b")
    >>> caught[0].category.__name__
    'DeprecationWarning'
    """
    warnings.warn(f"{old} is deprecated: use {new} (same arguments, same result)",
                  DeprecationWarning, stacklevel=stacklevel)


def renamed_attribute(module: str, name: str, renamed: Mapping[str, Callable[..., Any]]
                      ) -> Any:
    """The body of a module's ``__getattr__``: an old name warns and returns the new object.

    Parameters
    ----------
    module : str
        The module's ``__name__``.
    name : str
        The attribute asked for.
    renamed : mapping of str to callable
        Old name -> the object it now stands for (its ``__name__`` is the new name).

    Returns
    -------
    object
        ``renamed[name]``, after a :class:`DeprecationWarning` pointing at the caller.

    Raises
    ------
    AttributeError
        For any other name, as a module without ``__getattr__`` would.

    Examples
    --------
    >>> import warnings
    >>> def new():
    ...     return 1
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     renamed_attribute("pcmkit.x", "old", {"old": new})()
    1
    >>> str(caught[0].message).split(":")[0]
    'pcmkit.x.old is deprecated'
    """
    if name in renamed:
        new = renamed[name]
        # 4: past this function and the module's __getattr__, at the code using the old name
        warn_renamed(f"{module}.{name}", f"{module}.{new.__name__}", stacklevel=4)
        return new
    raise AttributeError(f"module {module!r} has no attribute {name!r}")
