"""Deprecated alias of :mod:`pcmkit.cli.workspace`: the workspace and workspace-plot commands.

Import from :mod:`pcmkit.cli.workspace` instead; this module warns once when imported.
"""

from __future__ import annotations

import warnings
from typing import Any

from ..cli import workspace as _new
from ..cli.workspace import *  # noqa: F403
from ..cli.workspace import __all__  # noqa: F401

if __name__ == "__main__":  # ``python -m pcmkit.analysis.workspace_cli`` as before
    raise SystemExit(_new.main())

warnings.warn("pcmkit.analysis.workspace_cli is deprecated: use pcmkit.cli.workspace",
              DeprecationWarning, stacklevel=2)


def __getattr__(name: str) -> Any:
    # the private names too, for code written against the old module
    return getattr(_new, name)
