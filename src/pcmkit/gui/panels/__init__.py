"""The GUI's panels: each module holds one panel's layout and its callbacks.

=================  ===================================================================
module             panel
=================  ===================================================================
``design``         the design menu and upload
``move``           FK sliders / IK fields, loads, ellipsoids, readout, the 3D view
``trajectory``     path, rate, solve, play / scrub, set-points; the "trajectory plots" tab
``driver``         the driver box inside the trajectory panel, "stop all drivers"
``experiment``     the "experiment (IMU)" tab
``workspace``      the "workspace" tab
``common``         what they share: messages, uploads, units, the load fields
=================  ===================================================================

:func:`pcmkit.gui.app.create_app` puts the panels on the page and registers their callbacks.

Examples
--------
>>> from pcmkit.gui import panels
>>> panels.PANELS[0]
'design'
"""

from __future__ import annotations

__all__ = ["PANELS"]

#: The panel modules, in the order the page registers their callbacks.
PANELS = ("design", "move", "trajectory", "driver", "experiment", "workspace")
