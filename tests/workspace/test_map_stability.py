"""Stability per point and bisected steps in the workspace wavefront (issue 18, item 5).

* ``stability="fast"`` (the default: the reduced stiffness from the exact Jacobian and the
  rods condensed on the solver's segments) stops at the same points as the full check of
  every point (``Solution.stability``), and every point it accepts is stable by that check;
* the compiled wavefront and the reference path agree with the new stop reason and with
  bisected steps;
* with bisected steps a 20 mm map reaches what a 10 mm map reaches on its nodes.
"""

from __future__ import annotations

import importlib.resources

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis import workspace as W
from pcmkit.analysis.workspace import STOP_REASONS, LoadCase, WavefrontOptions, solve_plane
from pcmkit.design import loads_design
from pcmkit.robot import Robot

UNSTABLE = STOP_REASONS.index("unstable")


def _thin(radius: float) -> Robot:
    text = (importlib.resources.files("pcmkit.design") / "builtin"
            / "keops-delta.toml").read_text()
    line = "radius = 0.001               # m"
    assert line in text
    return Robot(loads_design(text.replace(line, f"radius = {radius}   # m")))


def _reached(plane) -> set[tuple[int, int]]:
    return {(int(i), int(j)) for i, j, r in zip(plane["i"], plane["j"], plane["stop_reason"],
                                                 strict=True) if r == 0}


@pytest.mark.parametrize("design,force,z", [
    # keops-delta at the top of its plane range under 10 N: rods go into compression at the
    # edge; stewart-gough unloaded: its rods buckle in pairs, both bending planes at once
    ("keops-delta", (0.0, 0.0, 10.0), 0.40),
    ("stewart-gough", (0.0, 0.0, 0.0), 0.48),
])
def test_fast_check_stops_where_the_full_check_does(design, force, z):
    robot = pcmkit.load_design(design)
    load = LoadCase.from_wrench(force)
    kw = {"limits": ("actuator_range",), "max_radius": 0.14}
    fast = solve_plane(robot, z, load, WavefrontOptions(0.02, **kw))
    full = solve_plane(robot, z, load, WavefrontOptions(0.02, stability="full", **kw))
    assert (fast["stop_reason"] == UNSTABLE).sum() >= 4
    for name in ("i", "j", "stop_reason", "parent_di", "parent_dj"):
        np.testing.assert_array_equal(fast[name], full[name], err_msg=name)
    ok = fast["stop_reason"] == 0
    np.testing.assert_array_equal(fast["rod_index"][ok], 0)
    if design == "stewart-gough":
        # a rod that buckles in both planes within one step (a check of the determinant's
        # sign against the parent would not see it)
        assert (fast["rod_index"][fast["stop_reason"] == UNSTABLE] == 2).any()
    assert np.all(fast["stiffness_min_eigenvalue"][ok] > 0)
    # the paper's rule keeps them
    off = solve_plane(robot, z, load, WavefrontOptions(0.02, stability="off", **kw))
    assert not (off["stop_reason"] == UNSTABLE).any()
    assert _reached(off) > _reached(fast)


def test_accepted_points_are_stable_and_stopped_ones_are_not(monkeypatch):
    """The reference path's solutions checked one by one with the full check."""
    robot = pcmkit.load_design("keops-delta")
    seen = []
    assess = W._assess

    def recording(robot, sol, parent, opts, handover=False):
        out = assess(robot, sol, parent, opts, handover)
        if sol.converged and out[0] in ("reachable", "unstable"):
            seen.append((out[0], sol.stability.stable, sol.stability.index))
        return out

    monkeypatch.setattr(W, "_COMPILED", False)
    monkeypatch.setattr(W, "_assess", recording)
    solve_plane(robot, 0.40, LoadCase.from_wrench([0, 0, 10]),
                WavefrontOptions(0.02, limits=("actuator_range",)))
    assert sum(r == "unstable" for r, _, _ in seen) >= 4
    for reason, stable, index in seen:
        assert stable == (reason == "reachable"), (reason, index)


@pytest.mark.parametrize("robot_of,force,z,step,loose", [
    (lambda: pcmkit.load_design("keops-delta"), (0.0, 0.0, 10.0), 0.40, 0.02, 1e-6),
    # 1.5 mm rods: most 20 mm steps need one or two bisections under 50 N; their IK Jacobian's
    # condition number of ~1e12 carries rounding differences of the states to 1e-4
    (lambda: _thin(0.00075), (0.0, 0.0, 50.0), 0.46, 0.02, 1e-4),
])
def test_compiled_path_is_the_reference_path_with_stability_and_bisections(
        robot_of, force, z, step, loose, monkeypatch):
    from tests.workspace.test_compiled_path import EXACT, LOOSE

    robot = robot_of()
    load = LoadCase.from_wrench(force)
    opts = WavefrontOptions(step, limits=("actuator_range",))
    monkeypatch.setattr(W, "_COMPILED", False)
    ref = solve_plane(robot, z, load, opts)
    monkeypatch.setattr(W, "_COMPILED", True)
    got = solve_plane(robot, z, load, opts)
    assert set(got) == set(ref)
    for name in EXACT:
        np.testing.assert_array_equal(got[name], ref[name], err_msg=name)
    for name in ("inputs", "quaternion", "parasitic_angle", "tilt", "max_strain", "joint_tilt",
                 *LOOSE):
        rtol = loose if name in LOOSE else 1e-9
        np.testing.assert_allclose(got[name], ref[name], rtol=rtol, atol=1e-13, err_msg=name)
    for name in ("solves", "rod_index"):
        np.testing.assert_array_equal(got[name], ref[name], err_msg=name)
    np.testing.assert_allclose(got["stiffness_min_eigenvalue"], ref["stiffness_min_eigenvalue"],
                               rtol=1e-6, atol=1e-9)
    assert (got["solves"] > 1).any()


def test_bisected_steps_make_the_coarse_map_reach_what_the_fine_one_does():
    """1.5 mm rods under 50 N (the issue's case: 1 / 29 / 106 points at 20 / 10 / 5 mm with
    one solve per point): on the 20 mm nodes the 20 mm map reaches at least 80 % of what
    the 10 mm map reaches there, and without bisections it does not."""
    robot = _thin(0.00075)
    load = LoadCase.from_wrench([0, 0, 50])

    def nodes20(step, bisections):
        plane = solve_plane(robot, 0.46, load, WavefrontOptions(
            step, limits=("actuator_range",), max_bisections=bisections))
        k = round(0.02 / step)
        return {(i // k, j // k) for i, j in _reached(plane) if i % k == 0 and j % k == 0}

    fine = nodes20(0.01, 2)
    assert len(fine) >= 5
    assert len(nodes20(0.02, 2) & fine) >= 0.8 * len(fine)
    assert len(nodes20(0.02, 0) & fine) < 0.5 * len(fine)


def test_options_are_checked_by_name():
    with pytest.raises(ValueError, match="stability must be one of fast, full, off"):
        WavefrontOptions(0.01, stability="yes")
    with pytest.raises(ValueError, match=r"max_bisections must be an integer in \[0, 10\]"):
        WavefrontOptions(0.01, max_bisections=11)
    with pytest.raises(ValueError, match="max_bisections"):
        WavefrontOptions(0.01, max_bisections=1.5)


def test_lateral_load_plane_is_seeded_from_the_loaded_home_pose():
    """Fy = 10 N (Figure 8c): the centre of no plane is accepted (the rods are slack and the
    platform swings out); the plane through the loaded home pose starts at the grid node
    under it, reached by continuation from that pose, and holds a map."""
    robot = pcmkit.load_design("keops-delta")
    load = LoadCase.from_wrench([0, 10, 0])
    home = W.loaded_home(robot, load)
    assert home.converged and home.stable
    assert np.sum(home.tip_forces, axis=0) == pytest.approx([0, 10, 0], abs=1e-5)
    assert home.position[1] > 0.4  # swung out by almost half a metre
    h = 0.02
    plane = solve_plane(robot, float(home.position[2]), load,
                        WavefrontOptions(h, limits=("actuator_range",)))
    seed = (int(plane["i"][0]), int(plane["j"][0]))
    assert seed == (round(home.position[0] / h), round(home.position[1] / h))
    assert plane["stop_reason"][0] == 0 and len(_reached(plane)) >= 15
    centre = np.flatnonzero((plane["i"] == 0) & (plane["j"] == 0))
    assert len(centre) == 1 and plane["stop_reason"][centre[0]] != 0
    # the plane's heights follow that line, not the axis
    zs = W.plane_heights(robot, 0.05, [load], WavefrontOptions(h, limits=("actuator_range",)))
    assert abs(zs["Fy10"] - home.position[2]).min() <= 0.025


def test_workspace_with_planes_per_load_case():
    robot = pcmkit.load_design("keops-delta")
    cases = [LoadCase("no_load"), LoadCase("Fz10", (0.0, 0.0, 10.0))]
    ds = W.workspace_map(robot, {"no_load": [0.46], "Fz10": [0.44, 0.46]}, 0.04, load_cases=cases,
                         max_radius=0.05)
    np.testing.assert_array_equal(ds["z"].values, [0.44, 0.46])
    np.testing.assert_array_equal(ds["plane_computed"].values, [[False, True], [True, True]])
    assert not ds["reachable"].sel(load_case="no_load", z=0.44).any()
    assert ds["reachable"].sel(load_case="Fz10", z=0.44).any()
    with pytest.raises(ValueError, match="z: heights per load case must name the load cases"):
        W.workspace_map(robot, {"no_load": [0.46]}, 0.04, load_cases=cases, max_radius=0.05)
    with pytest.raises(ValueError, match="z: heights per load case need load_cases"):
        W.workspace_map(robot, {"no_load": [0.46]}, 0.04, max_radius=0.05)
