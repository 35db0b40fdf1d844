"""Spherical joints mounted along the home rods: the joint-tilt limit no longer ends the home
plane of the built-in Delta designs at once (issue 17, item 2).

Each built-in Delta's home plane on a 20 mm grid, unloaded: the points the wavefront reaches
with the design's default limits (actuator range, joint tilt, strain) against those it reaches
with the actuator range alone. With the tilt measured from the platform normal, as before the
mounting axes existed, the joints already sit at 22-30 deg at home and most of the plane is
lost; that case is checked too, so the comparison can fail.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest

import pcmkit
from pcmkit.analysis.workspace import STOP_REASONS, LoadCase, WavefrontOptions, solve_plane

REACHABLE = STOP_REASONS.index("reachable")
KEEP = 0.8  # of the actuator-limited points
DELTAS = ["keops-delta", "vertical-delta", "horizontal-delta", "rotational-delta"]

VERTICAL = pytest.param(
    "vertical-delta",
    marks=pytest.mark.xfail(
        strict=True,
        reason="about 56 %: away from the centre its platform turns by up to ~48 deg and the "
        "joints tilt beyond the assumed 30 deg; the assumed geometry is issue 17, item 3"))


def _reached(robot, z: float, limits: tuple[str, ...] | None) -> int:
    opts = WavefrontOptions(0.02) if limits is None else WavefrontOptions(0.02, limits=limits)
    plane = solve_plane(robot, z, LoadCase("no_load"), opts)
    return int((plane["stop_reason"] == REACHABLE).sum())


@functools.cache
def _counts(name: str) -> tuple[int, int, int]:
    """Reachable points: actuator range only, default limits, default limits with the tilt
    measured from the platform normal."""
    robot = pcmkit.load_design(name)
    assert "joint_tilt" in WavefrontOptions(0.02).limits  # the default limits check the tilt
    z = float(robot.home_solution().position[2])
    normal = pcmkit.Robot(dataclasses.replace(robot.design, rods=tuple(
        dataclasses.replace(rod, joint_axis=(0.0, 0.0, 1.0)) for rod in robot.design.rods)))
    return (_reached(robot, z, ("actuator_range",)), _reached(robot, z, None),
            _reached(normal, z, None))


@pytest.mark.parametrize("name", ["keops-delta", VERTICAL, "horizontal-delta",
                                  "rotational-delta"])
def test_home_plane_keeps_most_actuator_limited_points(name):
    actuator, default, _ = _counts(name)
    assert actuator > 50, name
    assert default >= KEEP * actuator, f"{name}: {default} of {actuator} points"


@pytest.mark.parametrize("name", DELTAS)
def test_tilt_from_the_platform_normal_loses_the_plane(name):
    actuator, _, normal = _counts(name)
    assert normal < KEEP * actuator, f"{name}: {normal} of {actuator} points"
