"""The wavefront: symmetry on the axis, aspects (no crossing of a detected singularity),
limits, the fold under Fz = 50 N, and option checks."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.workspace import (
    STOP_REASONS,
    LoadCase,
    WavefrontOptions,
    axis_range,
    solve_plane,
    workspace_map,
    workspace_summary,
)

pytest.importorskip("xarray")

CODE = {name: k for k, name in enumerate(STOP_REASONS)}


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


@pytest.fixture(scope="module")
def keops_fz50(keops):
    """The home plane of keops-delta under Fz = 50 N, 10 mm grid, actuator limits only."""
    return workspace_map(keops, [0.46], 0.01, force=[0, 0, 50], limits=("actuator_range",))


@pytest.mark.parametrize("name", ["keops-delta", "rotational-delta", "vertical-delta",
                                  "horizontal-delta"])
def test_axis_parasitic_angle_vanishes_under_vertical_loads(name):
    robot = pcmkit.load_design(name)
    z0 = float(robot.home_solution().position[2])
    cases = [LoadCase.from_wrench([0, 0, f]) for f in (0.0, 10.0, 50.0)]
    # max_radius below one step: only the centre of each plane is solved
    ds = workspace_map(robot, [z0 - 0.02, z0], 0.02, load_cases=cases, max_radius=0.01,
                       limits=("actuator_range",))
    centre = ds.sel(x=0.0, y=0.0)
    assert bool(centre["reachable"].all()), centre["stop_reason"].values
    assert float(np.degrees(centre["parasitic_angle"]).max()) < 1e-6


def _parent_checks(plane):
    """Every accepted point except the seed came from an accepted 4-neighbour."""
    reach = plane["reachable"].values
    pdx, pdy = plane["parent_dx"].values, plane["parent_dy"].values
    reason = plane["stop_reason"].values
    det = plane["ik_det_sign"].values
    jj, ii = np.nonzero(reason >= 0)
    seeds = 0
    for j, i in zip(jj, ii, strict=True):
        dx, dy = int(pdx[j, i]), int(pdy[j, i])
        if dx == 0 and dy == 0:
            seeds += int(reach[j, i])
            continue
        assert abs(dx) + abs(dy) == 1
        assert reach[j + dy, i + dx], "a point was solved from a neighbour the front stopped at"
    assert seeds == 1
    # one aspect: the determinant sign is the same everywhere in it
    assert len(np.unique(det[reach])) == 1


def test_wavefront_is_an_aspect(keops_fz50):
    plane = keops_fz50.isel(z=0)
    _parent_checks(plane)
    # points stopped at a detected singularity never served as a parent
    stopped = np.isin(plane["stop_reason"].values,
                      [CODE["singular_det"], CODE["singular_condition"], CODE["singular_jt"],
                       CODE["not_converged"]])
    pdx, pdy = plane["parent_dx"].values, plane["parent_dy"].values
    jj, ii = np.nonzero(plane["reachable"].values)
    parents = {(j + int(pdy[j, i]), i + int(pdx[j, i])) for j, i in zip(jj, ii, strict=True)}
    assert not any(stopped[p] for p in parents)


def test_fold_under_fz50_stops_the_front_along_plus_x(keops_fz50):
    """Under Fz = 50 N the position map folds about 42 mm out along +x (J_T loses rank):
    the front must stop there, while along -x it goes much further."""
    row = keops_fz50.isel(z=0).sel(y=0.0)
    x = row["x"].values
    reach = row["reachable"].values
    reason = row["stop_reason"].values
    plus = x[(x > 0) & ~reach]
    first_stop = plus.min()
    assert 0.035 <= first_stop <= 0.055, first_stop
    k = int(np.argmin(np.abs(x - first_stop)))
    assert STOP_REASONS[reason[k]] in ("not_converged", "singular_det", "singular_jt")
    assert x[reach].min() < -0.06
    # the parasitic angle grows fast towards the fold
    par = np.degrees(row["parasitic_angle"].values)
    assert par[np.argmin(np.abs(x - 0.04))] > 2.0
    assert par[np.argmin(np.abs(x + 0.04))] < 1.0


def test_a_low_condition_threshold_stops_the_front(keops):
    centre = solve_plane(keops, 0.46, LoadCase("no_load"),
                         WavefrontOptions(0.02, limits=(), max_radius=0.01))
    threshold = 1.02 * float(centre["ik_condition_number"][0])
    opts = WavefrontOptions(0.02, limits=(), max_condition=threshold)
    plane = solve_plane(keops, 0.46, LoadCase("no_load"), opts)
    reason = plane["stop_reason"]
    assert (reason == CODE["singular_condition"]).any()
    reach = reason == CODE["reachable"]
    assert np.all(plane["ik_condition_number"][reach] <= threshold)
    ij = {(int(i), int(j)): k for k, (i, j) in enumerate(zip(plane["i"], plane["j"],
                                                              strict=True))}
    for k in np.nonzero(reach)[0]:
        parent = (int(plane["i"][k] + plane["parent_di"][k]),
                  int(plane["j"][k] + plane["parent_dj"][k]))
        assert reason[ij[parent]] == CODE["reachable"]


def test_design_limits_stop_the_front(keops):
    # keops-delta's home plane stays within its 30 deg tilt limit (the joints are mounted
    # along the home rods); with 15 deg the tilt stops the front
    strict = pcmkit.Robot(dataclasses.replace(keops.design, rods=tuple(
        dataclasses.replace(r, tilt_limit=math.radians(15.0)) for r in keops.design.rods)))
    ds = workspace_map(strict, [0.46], 0.02)   # all limits: actuator range, joint tilt, strain
    plane = ds.isel(z=0)
    reach = plane["reachable"].values
    assert (plane["stop_reason"].values == CODE["joint_tilt"]).any()
    tilt_limit = max(r.tilt_limit for r in strict.design.rods)
    assert float(plane["joint_tilt"].values[reach].max()) <= tilt_limit
    lim = keops.input_limits
    inputs = plane["inputs"].values[reach]
    assert np.all(inputs >= lim[:, 0]) and np.all(inputs <= lim[:, 1])
    # the actuator-only map is larger and contains it
    wide = workspace_map(keops, [0.46], 0.02, limits=("actuator_range",)).isel(z=0)
    both = wide["reachable"].reindex_like(plane["reachable"], fill_value=False).values
    assert np.all(both[reach])
    assert int(wide["reachable"].sum()) > int(reach.sum())


def test_parasitic_flag_does_not_stop_the_front(keops):
    ds = workspace_map(keops, [0.46], 0.02, limits=("actuator_range",),
                       max_parasitic=math.radians(1.0))
    plane = ds.isel(z=0)
    par = np.degrees(plane["parasitic_angle"].values)
    reach = plane["reachable"].values
    within = plane["within_parasitic_limit"].values
    assert (reach & ~within).any()                # above 1 deg: kept, flagged
    assert np.all(par[within] <= 1.0)
    assert np.array_equal(within, reach & (par <= 1.0))
    row = workspace_summary(ds)[0]
    assert row["volume_max_parasitic"] < row["volume_reachable"]


@pytest.mark.parametrize("kwargs, name", [
    ({"step": 0.2}, "step"), ({"step": 0.01, "limits": ("tilt",)}, "limits"),
    ({"step": 0.01, "jt_drop_ratio": 1.5}, "jt_drop_ratio"),
    ({"step": 0.01, "max_iterations": 0}, "max_iterations"),
    ({"step": 0.01, "max_jacobians": 0}, "max_jacobians"),
    ({"step": 0.01, "max_jacobians": "a"}, "max_jacobians"),
    ({"step": 0.01, "stall_limit": -1}, "stall_limit"),
    ({"step": 0.01, "stall_limit": 1.5}, "stall_limit"),
    ({"step": 0.01, "stall_limit": True}, "stall_limit"),
    ({"step": 0.01, "max_iterations": float("nan")}, "max_iterations"),
    ({"step": 0.01, "seed_search": -1.0}, "seed_search"),
])
def test_options_are_checked(kwargs, name):
    with pytest.raises(ValueError, match=name):
        WavefrontOptions(**kwargs)


def test_bad_arguments(keops):
    with pytest.raises(ValueError, match="z"):
        workspace_map(keops, [], 0.01)
    with pytest.raises(ValueError, match="force"):
        workspace_map(keops, [0.46], 0.01, force=[0, 0, 50], load_cases=[LoadCase("a")])
    with pytest.raises(ValueError, match="orientation"):
        workspace_map(keops, [0.46], 0.01, orientation=[1, 0, 0, 0])


def test_seed_candidates_start_at_the_centre():
    from pcmkit.analysis.workspace import _seed_candidates

    assert _seed_candidates(WavefrontOptions(0.01)) == [(0, 0)]
    ring = _seed_candidates(WavefrontOptions(0.01, seed_search=0.04))
    assert ring[:3] == [(0, 0), (2, 0), (1, 1)]
    assert len(ring) == 17 and len(set(ring)) == 17
    assert max(abs(i) + abs(j) for i, j in ring) <= 6


def test_load_case_names():
    assert LoadCase.from_wrench().name == "no_load"
    assert LoadCase.from_wrench([10, 0, 50]).name == "Fx10_Fz50"
    assert LoadCase.from_wrench(None, [0, 0, -0.5]).label == "Mz = -0.5 N m"


def test_axis_range_finds_the_reachable_heights(keops):
    opts = WavefrontOptions(0.05, limits=("actuator_range",))
    z = axis_range(keops, 0.05, opts=opts)
    np.testing.assert_allclose(np.diff(z), 0.05)
    home = float(keops.home_solution().position[2])
    assert np.isclose(z, home).any()
    # unloaded keops-delta, actuator range only: the axis is reachable from about 0.27 m
    # (rho = 0.6 m) to about 0.55 m (straight rods)
    assert 0.25 < z.min() <= 0.32 and 0.50 <= z.max() < 0.60
    # with the joints mounted along the home rods, the design's 30 deg tilt limit does not
    # shorten the axis; measured from the platform normal (22 deg at home) it did
    np.testing.assert_array_equal(axis_range(keops, 0.05), z)
    normal = pcmkit.Robot(dataclasses.replace(keops.design, rods=tuple(
        dataclasses.replace(r, joint_axis=(0.0, 0.0, 1.0)) for r in keops.design.rods)))
    assert axis_range(normal, 0.05).max() < z.max()


def test_pose_designs_map_a_constant_orientation():
    robot = pcmkit.load_design("stewart-gough")
    ds = workspace_map(robot, [0.48], 0.01, max_radius=0.015)
    assert int(ds["reachable"].sum()) == 9                 # the 3 x 3 block within 15 mm
    assert float(ds["parasitic_angle"].max()) < 1e-9      # the orientation is prescribed
    assert list(ds.attrs["orientation"]) == [1.0, 0.0, 0.0, 0.0]
    assert ds.attrs["frame"] == "design frame"              # gravity is off in this design
