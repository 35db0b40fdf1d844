"""The paper's qualitative findings (Section 3.1, Figures 6-8) on coarse grids.

Actuator limits only, as in the paper's figures. The numbers behind each statement (on a
10 mm grid) are in docs/workspace.md, "Results on the built-in designs"; these tests check
the same statements on grids coarse enough for CI.
"""

from __future__ import annotations

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.workspace import LoadCase, workspace_map, workspace_summary

pytest.importorskip("xarray")

CASES = (
    LoadCase("no_load", label="no load"),
    LoadCase("Fz50", (0.0, 0.0, 50.0), label="Fz = 50 N"),
    LoadCase("Fy10", (0.0, 10.0, 0.0), label="Fy = 10 N"),
    LoadCase("Fx10", (10.0, 0.0, 0.0), label="Fx = 10 N"),
    LoadCase("Fx10_Fz50", (10.0, 0.0, 50.0), label="Fx = 10 N, Fz = 50 N"),
)

# design -> (planes, grid step, max radius)
GRIDS = {
    "keops-delta": ([0.45, 0.50], 0.015, None),
    "rotational-delta": ([0.76, 0.83], 0.025, 0.25),
}


@pytest.fixture(scope="module", params=sorted(GRIDS))
def summary(request):
    name = request.param
    z, step, radius = GRIDS[name]
    ds = workspace_map(pcmkit.load_design(name), z, step, load_cases=CASES,
                       limits=("actuator_range",), max_radius=radius, jobs=2)
    rows = {r["load_case"]: r for r in workspace_summary(ds)}
    return name, step, rows


def test_central_zone_below_5_deg(summary):
    name, step, rows = summary
    for case in ("no_load", "Fz50"):
        r = rows[case]
        assert r["planes"] == 2, (name, case)
        assert r["axis_parasitic_deg_max"] < 1e-6
        assert r["central_parasitic_deg_mean"] < 5.0
        assert r["low_zone_connected"], (name, case)        # one central region
        assert r["low_zone_axis_radius"] >= 2 * step - 1e-12


def test_fz50_changes_the_periphery_not_the_centre(summary):
    name, _, rows = summary
    free, loaded = rows["no_load"], rows["Fz50"]
    assert abs(loaded["central_parasitic_deg_mean"] - free["central_parasitic_deg_mean"]) < 1.0
    assert loaded["volume_reachable"] < 0.8 * free["volume_reachable"], name


def test_fy10_shrinks_the_low_angle_zone(summary):
    name, _, rows = summary
    assert rows["Fy10"]["volume_low_parasitic"] < 0.5 * rows["no_load"]["volume_low_parasitic"]


def test_fz50_with_fx10_levels_the_platform(summary):
    name, _, rows = summary
    lateral, both = rows["Fx10"], rows["Fx10_Fz50"]
    assert both["volume_low_parasitic"] > 0.0, name
    assert both["volume_low_parasitic"] > lateral["volume_low_parasitic"]
    if lateral["points"]:
        assert both["parasitic_deg_mean"] < lateral["parasitic_deg_mean"]
    assert np.isfinite(both["parasitic_deg_mean"])
