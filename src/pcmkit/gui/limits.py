"""Limit flags of one solution for the live view: strain, joint tilt, parasitic angle,
stroke ends and stability (an equilibrium that is not a minimum of the energy).

The trajectory solve checks a whole path (:func:`pcmkit.analysis.trajectory.check_limits`);
these are the same design limits for the single pose on the page, so that a converged pose
over a limit never shows as plain "converged".

Examples
--------
>>> import pcmkit
>>> from pcmkit.gui.limits import solution_flags
>>> robot = pcmkit.load_design("keops-delta")
>>> solution_flags(robot, robot.forward(robot.home_inputs))
[]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Parasitic-angle limit of the position designs, deg (the paper's; the workspace analysis
#: uses the same value as its default ``max_parasitic``).
PARASITIC_LIMIT_DEG = 10.0
#: An input within this fraction of its stroke from an end is flagged "at a stroke end".
STROKE_END_FRACTION = 0.01


@dataclass(frozen=True)
class Flag:
    """One limit a pose reaches or exceeds.

    Attributes
    ----------
    check : str
        ``"strain"``, ``"joint_tilt"``, ``"parasitic"``, ``"stroke_end"`` or ``"stability"``.
    text : str
        One line for the page.
    rod : int or None
        0-based rod concerned (strain, joint tilt).
    axis : int or None
        0-based input concerned (stroke end).

    Examples
    --------
    >>> Flag("strain", "rod 1: strain 5 % over its limit 4 %", rod=0).check
    'strain'
    """

    check: str
    text: str
    rod: int | None = None
    axis: int | None = None


def stability_flag(sol: Any) -> Flag | None:
    """A flag if the solution is not a stable equilibrium (its ``stable`` is False).

    Reads ``sol.stable`` (pcmkit.Solution computes it on first access: the elastic
    stability with the inputs held, :mod:`pcmkit.analysis.stability`) and names the reason
    from ``sol.stability`` when there is one; an object without ``stable`` gives no flag.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> stability_flag(SimpleNamespace(stable=False)).check, stability_flag(object())
    ('stability', None)
    """
    stable = getattr(sol, "stable", None)
    if stable is None or bool(stable):
        return None
    st = getattr(sol, "stability", None)
    why = getattr(st, "message", "") if st is not None else ""
    return Flag("stability", "not a stable equilibrium" + (f" ({why})" if why else
                                                           " (the solver's stability check)"))


def solution_flags(robot: Any, sol: Any,
                   parasitic_limit_deg: float = PARASITIC_LIMIT_DEG) -> list[Flag]:
    """Every design limit a converged solution exceeds or reaches.

    Parameters
    ----------
    robot : Robot
    sol : Solution
    parasitic_limit_deg : float
        Flag a parasitic angle above this on ``"position"`` designs (on ``"pose"`` designs
        the orientation is commanded, not parasitic).

    Returns
    -------
    list of Flag
        Rod strains over ``material.strain_limit``, joint tilts over ``tilt_limit``, the
        parasitic angle, inputs at a stroke end (within :data:`STROKE_END_FRACTION` of the
        stroke), and the stability hook (:func:`stability_flag`), in that order.

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = robot.forward([0.6, 0.3, 0.3])
    >>> [f.text for f in solution_flags(robot, sol) if f.check == "stroke_end"]
    ['guide 1 at the upper end of its stroke (600.0 of [0.0, 600.0] mm)']
    """
    flags: list[Flag] = []
    design = robot.design
    strain = np.asarray(sol.max_strain, dtype=float)
    for r, rod in enumerate(design.rods):
        lim = rod.material.strain_limit
        if lim is not None and r < strain.size and strain[r] > lim:
            flags.append(Flag("strain", f"rod {r + 1}: bending strain {100 * strain[r]:.2f} % "
                                        f"over its limit {100 * lim:.2f} %", rod=r))
    tilt = np.asarray(sol.joint_tilt, dtype=float)
    for r, rod in enumerate(design.rods):
        lim = rod.tilt_limit
        if lim is not None and r < tilt.size and tilt[r] > lim:
            flags.append(Flag("joint_tilt", f"rod {r + 1}: joint tilt "
                                            f"{math.degrees(tilt[r]):.1f} deg over its limit "
                                            f"{math.degrees(lim):.1f} deg", rod=r))
    angle = math.degrees(float(sol.parasitic_angle))
    if design.principal == "position" and angle > parasitic_limit_deg:
        flags.append(Flag("parasitic", f"parasitic angle {angle:.1f} deg over "
                                       f"{parasitic_limit_deg:g} deg"))
    for i, (act, v) in enumerate(zip(design.actuators, sol.inputs, strict=True)):
        lo, hi = act.limits
        margin = STROKE_END_FRACTION * (hi - lo)
        end = "lower" if v <= lo + margin else "upper" if v >= hi - margin else None
        if end is not None:
            f, u = (math.degrees(1.0), "deg") if act.kind == "rotary_arm" else (1000.0, "mm")
            flags.append(Flag("stroke_end", f"{act.name} at the {end} end of its stroke "
                                            f"({v * f:.1f} of [{lo * f:.1f}, {hi * f:.1f}] {u})",
                              axis=i))
    unstable = stability_flag(sol)
    if unstable is not None:
        flags.append(unstable)
        # rods that are unstable on their own (the platform held) are marked on the view
        rod_index = getattr(getattr(sol, "stability", None), "rod_index", ())
        for r, n in enumerate(rod_index):
            if n > 0:
                flags.append(Flag("stability", f"rod {r + 1}: {int(n)} unstable "
                                               "direction(s) with the platform held", rod=r))
    return flags
