"""Argument parsing shared by every ``pcmkit`` command module.

One place for what the commands parse alike: the usage error and the parser that raises it,
numbers (:func:`number`, :func:`parse_numbers`, :class:`Range`), the bounds of the vector
options, and the joining of ``--opt -1,2,3`` into ``--opt=-1,2,3``. This module imports
nothing of pcmkit, so any command module may import it.

Examples
--------
>>> parse_numbers("--force", "0, 0,50", 3)
[0.0, 0.0, 50.0]
>>> Range("--rate", 0, 1000, "Hz", lower_open=True)("100")
100.0
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Iterable

from ..errors import PcmkitError

__all__ = [
    "DEFAULT_DESIGN",
    "NEGATIVE_VALUE",
    "PROG",
    "VALUE_OPTIONS",
    "VECTOR_BOUNDS",
    "NumberError",
    "Parser",
    "Range",
    "UsageError",
    "bound_text",
    "join_negative_values",
    "number",
    "one_line",
    "parse_numbers",
]

#: The program name used in messages.
PROG = "pcmkit"
#: Design used when a command is given no DESIGN argument.
DEFAULT_DESIGN = "keops-delta"

#: Options taking a value that may start with "-" (a negative number): argparse would read
#: "--force -1,0,0" as a missing value, so such pairs are joined into "--force=-1,0,0".
VALUE_OPTIONS = frozenset(
    {
        "--inputs",
        "--inputs-deg",
        "--force",
        "--moment",
        "--position",
        "--orientation",
        "--tip-force",
        "--tip-moment",
        "--length",
        "--radius",
        "--youngs",
        "--poisson",
        "--steps",
        # options of the analysis commands (trajectory, compare, path) taking vectors
        "--mount",
        "--offset",
        "--center",
        "--to",
        "--z",
    }
)
#: A token that is a negative number (or -inf, -nan), not an option.
NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

#: Largest magnitude of each component of a vector option, and its unit: a sane range, far
#: beyond any load or pose of these robots, so that a typo (1e308) is refused at once.
VECTOR_BOUNDS = {
    "--force": (1e6, "N"),
    "--moment": (1e5, "N m"),
    "--tip-force": (1e6, "N"),
    "--tip-moment": (1e5, "N m"),
    "--gravity": (1e3, "m/s^2"),
    "--position": (10.0, "m"),
    "--center": (10.0, "m"),
    "--to": (10.0, "m"),
    "--inputs": (1e3, "m or rad"),
    "--inputs-deg": (1e5, "deg"),
    "--orientation": (10.0, ""),
    "--mount": (10.0, ""),
}


class UsageError(PcmkitError):
    """A bad command-line argument or design; the CLI prints it and exits with status 2."""


class NumberError(PcmkitError, ValueError):
    """A text that is not the number asked for; ``reason`` says why.

    Attributes
    ----------
    reason : {"empty", "not_a_number", "not_finite"}
    text : str
        The text, stripped.
    """

    def __init__(self, reason: str, text: str) -> None:
        self.reason = reason
        self.text = text
        super().__init__(f"{text!r}: {reason.replace('_', ' ')}")


def one_line(text: str) -> str:
    """Collapse a (possibly multi-line) message into one line.

    Examples
    --------
    >>> one_line("a\\n  b\\n")
    'a; b'
    """
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


def bound_text(option: str) -> str:
    """The bound of a vector option for help texts, e.g. ``"each within +-1e+06 N"``.

    Examples
    --------
    >>> bound_text("--moment")
    'each within +-100000 N m'
    """
    limit, unit = VECTOR_BOUNDS[option]
    return f"each within +-{limit:g}" + (f" {unit}" if unit else "")


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and raised (not printed and exited)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Raise :class:`UsageError` with a one-line message naming the help command.

        Parameters
        ----------
        message : str
            argparse's description of the problem.
        """
        raise UsageError(f"{one_line(message)} (see '{self.prog} --help')")


def number(text: str, *, finite: bool = True) -> float:
    """The number in ``text`` (spaces around it allowed): the one number parser of the CLI.

    Parameters
    ----------
    text : str
    finite : bool
        Refuse NaN and the infinities.

    Returns
    -------
    float

    Raises
    ------
    NumberError
        With ``reason`` ``"empty"``, ``"not_a_number"`` or ``"not_finite"``; each caller
        words the message for its option.

    Examples
    --------
    >>> number(" 0.5 ")
    0.5
    >>> number("nan")
    Traceback (most recent call last):
    ...
    pcmkit.cli.args.NumberError: 'nan': not finite
    """
    s = text.strip()
    if not s:
        raise NumberError("empty", s)
    try:
        value = float(s)
    except ValueError:
        raise NumberError("not_a_number", s) from None
    if finite and not math.isfinite(value):
        raise NumberError("not_finite", s)
    return value


def parse_numbers(option: str, text: str | None, count: int | None = None,
                  context: str = "", hint: str = "") -> list[float] | None:
    """Parse a comma-separated list of finite numbers given to ``option``.

    Parameters
    ----------
    option : str
        The option name, used in the error messages; a name in :data:`VECTOR_BOUNDS` also
        bounds each number.
    text : str or None
        The value; None (option not given) gives None.
    count : int, optional
        The required number of values.
    context : str
        Inserted in the count message, e.g. ``" for keops-delta"``.
    hint : str
        Appended to the count message, e.g. ``" (inputs in m, m, m)"``.

    Returns
    -------
    list of float or None

    Raises
    ------
    UsageError
        For a wrong count, an empty item, a non-number, NaN, an infinity or a number out of
        the option's bound.

    Examples
    --------
    >>> parse_numbers("--force", "0,0", 3)
    Traceback (most recent call last):
    ...
    pcmkit.cli.args.UsageError: --force: expected 3 numbers, got 2: '0,0'
    """
    if text is None:
        return None
    items = text.split(",")
    if count is not None and len(items) != count:
        raise UsageError(
            f"{option}: expected {count} numbers{context}, got {len(items)}: {text!r}{hint}"
        )
    values: list[float] = []
    for k, item in enumerate(items, start=1):
        try:
            value = number(item)
        except NumberError as exc:
            if exc.reason == "empty":
                raise UsageError(f"{option}: number {k} is missing in {text!r}") from None
            if exc.reason == "not_a_number":
                raise UsageError(
                    f"{option}: {exc.text!r} is not a number (item {k} of {text!r})"
                ) from None
            raise UsageError(
                f"{option}: item {k} must be a finite number, got {exc.text!r}"
            ) from None
        if option in VECTOR_BOUNDS and abs(value) > VECTOR_BOUNDS[option][0]:
            raise UsageError(f"{option}: item {k} must be "
                             f"{bound_text(option).removeprefix('each ')}, got {item.strip()!r}")
        values.append(value)
    return values


class Range:
    """An argparse ``type`` for one number within a documented range (errors name the option).

    Parameters
    ----------
    option : str
        The option, as the user types it (``"--rate"``).
    lower, upper : float
        The allowed range.
    unit : str
        Shown after the range (``"Hz"``).
    lower_open : bool
        Exclude ``lower`` itself (``(0, 1]`` rather than ``[0, 1]``).
    integer : bool
        Accept whole numbers only (returns an int).

    Attributes
    ----------
    text : str
        The range for help texts and messages, e.g. ``"range (0, 1000] Hz"``.

    Examples
    --------
    >>> rate = Range("--rate", 0, 1000, "Hz", lower_open=True)
    >>> rate("100"), rate.text
    (100.0, 'range (0, 1000] Hz')
    >>> rate("1e308")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be in (0, 1000] Hz, got '1e308'
    >>> Range("--steps", 1, 100000, integer=True)("200")
    200
    """

    def __init__(self, option: str, lower: float, upper: float, unit: str = "", *,
                 lower_open: bool = False, integer: bool = False) -> None:
        self.option = option
        self.lower = lower
        self.upper = upper
        self.unit = unit
        self.lower_open = lower_open
        self.integer = integer
        self.__name__ = option  # argparse names the option in its message from this
        left = "(" if lower_open else "["
        self.interval = f"{left}{lower:g}, {upper:g}]" + (f" {unit}" if unit else "")
        self.text = f"range {self.interval}"

    def check(self, value: float) -> float:
        """Return ``value`` if it lies in the range, else raise ``ValueError`` naming it.

        Examples
        --------
        >>> Range("--dwell", 0, 60, "s").check(61)
        Traceback (most recent call last):
        ...
        ValueError: --dwell: must be in [0, 60] s, got 61
        """
        if not self.contains(value):
            raise ValueError(f"{self.option}: must be in {self.interval}, got {value:g}")
        return value

    def contains(self, value: float) -> bool:
        """True if ``value`` lies in the range (NaN never does)."""
        above = value > self.lower if self.lower_open else value >= self.lower
        return bool(above and value <= self.upper)

    def __call__(self, text: str) -> float:
        kind = "whole number" if self.integer else "number"
        try:
            value = number(text, finite=False)  # an infinity is out of range, said so below
        except NumberError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind}") from None
        if not self.contains(value):
            raise argparse.ArgumentTypeError(f"must be in {self.interval}, got {text!r}")
        if self.integer:
            if value != int(value):
                raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
            return int(value)
        return value


def join_negative_values(argv: Iterable[str],
                         options: frozenset[str] = VALUE_OPTIONS) -> list[str]:
    """Join ``--opt -1,2,3`` into ``--opt=-1,2,3`` so argparse takes it as the value.

    Parameters
    ----------
    argv : iterable of str
    options : frozenset of str
        The options whose value may be negative (default :data:`VALUE_OPTIONS`).

    Returns
    -------
    list of str

    Raises
    ------
    UsageError
        ``--opt=--``: argparse would hand the option an empty list.

    Examples
    --------
    >>> join_negative_values(["fk", "--force", "-1,0,0", "--json"])
    ['fk', '--force=-1,0,0', '--json']
    >>> join_negative_values(["fk", "--force", "--json"])
    ['fk', '--force', '--json']
    >>> join_negative_values(["rod", "--length=--"])
    Traceback (most recent call last):
    ...
    pcmkit.cli.args.UsageError: --length: '--' is not a value
    """
    argv = list(argv)
    out: list[str] = []
    i = 0
    while i < len(argv):
        token = argv[i]
        if token == "--":
            out.extend(argv[i:])
            break
        if token.startswith("--") and token.endswith("=--"):
            raise UsageError(f"{token[:-3]}: '--' is not a value")
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if token in options and nxt is not None and NEGATIVE_VALUE.match(nxt):
            out.append(f"{token}={nxt}")
            i += 2
        else:
            out.append(token)
            i += 1
    return out
