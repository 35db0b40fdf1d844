"""Thin rods: keops-delta with rod radii 0.5-1.5 mm converges under 0-50 N at default settings.

A 0.5 mm Nitinol rod at 8 N of tension has a bending length sqrt(EI / T) of 18 mm, so a
0.7 m rod spans 38 of them: the condensed (single-shooting) Jacobian is singular to rounding
there and the solver finishes on the whole multiple-shooting system (docs/model.md section
2.8). Every point of the grid must converge, balance the load and be stable.
"""

from __future__ import annotations

import importlib.resources

import numpy as np
import pytest

from pcmkit.design import loads_design
from pcmkit.robot import Robot

TEXT = (importlib.resources.files("pcmkit.design") / "builtin" / "keops-delta.toml").read_text()
LINE = "radius = 0.001               # m"


def _robot(radius: float) -> Robot:
    assert LINE in TEXT
    return Robot(loads_design(TEXT.replace(LINE, f"radius = {radius}   # m")))


@pytest.mark.parametrize("radius", [0.0005, 0.00075, 0.001, 0.0015])
def test_radius_by_load_grid_converges_stable(radius):
    robot = _robot(radius)
    for fz in (0.0, 10.0, 20.0, 50.0):
        sol = robot.forward(robot.home_inputs, force=[0, 0, fz])
        assert sol.converged, (radius, fz, sol.message)
        assert sol.stable, (radius, fz, sol.stability.message)
        assert np.sum(sol.tip_forces, axis=0) == pytest.approx([0, 0, fz], abs=1e-6 * max(fz, 1))
        # symmetric design and load: the platform stays level and on the axis
        assert abs(sol.position[0]) < 1e-9 and abs(sol.position[1]) < 1e-9
        assert sol.tilt < 1e-7


def test_the_thinnest_rods_at_50_n_say_how_they_were_solved():
    sol = _robot(0.0005).forward([0.3, 0.3, 0.3], force=[0, 0, 50])
    assert sol.converged and sol.stable
    assert any("uncondensed" in e for e in sol.events)
    # tension shares equally among the six rods
    assert sol.tip_forces[:, 2] == pytest.approx(np.full(6, 50 / 6), rel=1e-6)
