"""Which optional extra a command needs, and the message when it is missing (private).

The command-line modules call :func:`missing_extra` before any work, turn its message into
their usage error (exit status 2) and so never end in an ``ImportError`` traceback.
"""

from __future__ import annotations

import importlib

#: The modules each extra of pyproject.toml provides that pcmkit imports.
EXTRAS: dict[str, tuple[str, ...]] = {
    "plot": ("matplotlib",),
    "workspace": ("xarray", "h5netcdf", "h5py", "pandas", "pyarrow", "tqdm"),
    "gui": ("dash", "plotly"),
}


def missing_extra(what: str, *modules: str) -> str | None:
    """None if every module imports, else a one-line message naming the extra to install.

    Parameters
    ----------
    what : str
        What needs the modules, as the message's subject (e.g. ``"--plot"``).
    *modules : str
        Importable module names, each one of :data:`EXTRAS`' values.

    Returns
    -------
    str or None

    Examples
    --------
    >>> missing_extra("--plot", "math") is None
    True
    >>> import sys
    >>> from unittest import mock
    >>> with mock.patch.dict(sys.modules, {"matplotlib": None}):  # as if not installed
    ...     print(missing_extra("--plot", "matplotlib"))
    --plot needs matplotlib (the plot extra): pip install "pcmkit[plot]"
    """
    missing: dict[str, None] = {}
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            # a dependency of the module may be what is missing (pandas under xarray)
            missing[module if exc.name in (None, module) else f"{module} ({exc.name})"] = None
    if not missing:
        return None
    extras = sorted({extra for m in missing for extra, mods in EXTRAS.items()
                     if m.split(" ")[0] in mods})
    names = ", ".join(missing)
    return (f"{what} needs {names} (the {' and '.join(extras)} extra"
            f"{'s' if len(extras) > 1 else ''}): pip install \"pcmkit[{','.join(extras)}]\"")
