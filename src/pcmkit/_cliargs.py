"""Alias of :mod:`pcmkit.cli.args` for modules that still import the argument converters here."""

from __future__ import annotations

from .cli.args import Range, one_line

__all__ = ["Range", "one_line"]
