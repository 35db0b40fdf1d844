"""Deprecated alias of :mod:`pcmkit.cli.analysis`: the path, trajectory and compare commands.

Import from :mod:`pcmkit.cli.analysis` instead; this module warns once when imported.
"""

from __future__ import annotations

import warnings
from typing import Any

from ..cli import analysis as _new
from ..cli.analysis import *  # noqa: F403
from ..cli.analysis import __all__  # noqa: F401

warnings.warn("pcmkit.analysis.cli is deprecated: use pcmkit.cli.analysis", DeprecationWarning,
              stacklevel=2)


def __getattr__(name: str) -> Any:
    # the private names too, for code written against the old module
    return getattr(_new, name)
