"""Argument converters shared by the command-line modules (private)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def finite(option: str) -> Callable[[str], float]:
    """An argparse ``type`` accepting one finite number (errors name ``option``).

    Examples
    --------
    >>> finite("--length")("0.7")
    0.7
    """

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        return value

    convert.__name__ = option
    return convert


def positive(option: str) -> Callable[[str], float]:
    """An argparse ``type`` accepting one finite number > 0 (errors name ``option``).

    Examples
    --------
    >>> positive("--rate")("100")
    100.0
    """

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
        return value

    convert.__name__ = option
    return convert


def one_line(text: str) -> str:
    """Collapse a (possibly multi-line) message into one line.

    Examples
    --------
    >>> one_line("a\\n  b\\n")
    'a; b'
    """
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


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
            value: float = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind}") from None
        if not self.contains(value):
            raise argparse.ArgumentTypeError(f"must be in {self.interval}, got {text!r}")
        if self.integer:
            if value != int(value):
                raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
            return int(value)
        return value
