"""Helpers shared by the command modules: loading a design, calling the API, JSON output.

Everything here turns a problem into :class:`~pcmkit.cli.args.UsageError` (exit status 2)
and imports the solver only when called, so that importing it stays cheap.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from typing import Any

from .args import UsageError, one_line

__all__ = ["call_api", "check_design_name", "jsonable", "load_robot", "print_json",
           "read_design"]


def check_design_name(name_or_path: str) -> None:
    """Refuse an empty DESIGN argument.

    Examples
    --------
    >>> check_design_name(" ")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pcmkit.cli.args.UsageError: DESIGN: empty; give a built-in design name (pcmkit designs) ...
    """
    if not str(name_or_path).strip():
        raise UsageError("DESIGN: empty; give a built-in design name (pcmkit designs) or a "
                         "TOML file path")


def load_robot(name_or_path: str) -> Any:
    """Load a design as a Robot; a bad name or file becomes a :class:`UsageError`."""
    import pcmkit

    check_design_name(name_or_path)
    try:
        return pcmkit.load_design(name_or_path)
    except pcmkit.DesignError as exc:
        raise UsageError(one_line(str(exc))) from None


def read_design(name_or_path: str) -> Any:
    """Read and validate a Design without building a Robot (so numba is not imported)."""
    from ..design import DesignError
    from ..design import read_design as read

    check_design_name(name_or_path)
    try:
        return read(name_or_path)
    except DesignError as exc:
        raise UsageError(one_line(str(exc))) from None


def call_api(options: dict[str, str], func: Callable[..., Any], *args: Any,
             **kwargs: Any) -> Any:
    """Call an API function; its ValueError becomes a UsageError naming the CLI option.

    Parameters
    ----------
    options : dict
        The API's argument names (as its messages start) -> the CLI option.
    func : callable
    *args, **kwargs
        Passed to ``func``.

    Returns
    -------
    Any
        What ``func`` returns.

    Examples
    --------
    >>> def f(step):
    ...     raise ValueError("step must be positive")
    >>> call_api({"step": "--step"}, f, -1)
    Traceback (most recent call last):
    ...
    pcmkit.cli.args.UsageError: --step: step must be positive
    """
    try:
        return func(*args, **kwargs)
    except ValueError as exc:
        message = one_line(str(exc))
        name = re.match(r"\w+", message)
        option = options.get(name.group(0)) if name else None
        if option is None and "controls the position only" in message:
            option = options.get("orientation")
        raise UsageError(f"{option}: {message}" if option else message) from None


def jsonable(value: Any) -> Any:
    """Turn NumPy values, tuples and non-finite floats (-> None) into plain JSON values.

    Examples
    --------
    >>> jsonable({"a": (1.0, float("nan"))})
    {'a': [1.0, None]}
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):  # NumPy array / scalar
        return jsonable(value.tolist())
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return str(value)


def print_json(obj: dict[str, Any]) -> None:
    """Print ``obj`` as one line of strict JSON (NaN as null)."""
    print(json.dumps(jsonable(obj), allow_nan=False))
