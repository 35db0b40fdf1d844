"""Deprecated alias of :mod:`pcmkit.cli.run`: the run command.

Import from :mod:`pcmkit.cli.run` instead; this module warns once when imported.
"""

from __future__ import annotations

import warnings
from typing import Any

from ..cli import run as _new
from ..cli.run import *  # noqa: F403
from ..cli.run import __all__  # noqa: F401

warnings.warn("pcmkit.drivers.cli is deprecated: use pcmkit.cli.run", DeprecationWarning,
              stacklevel=2)


def __getattr__(name: str) -> Any:
    # the private names too, for code written against the old module
    return getattr(_new, name)
