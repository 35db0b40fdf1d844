"""Renamed public names: the new ones work silently, the old ones still work but warn."""

from __future__ import annotations

import importlib
import warnings

import pytest

import pcmkit


def test_read_design_is_the_design_reader_and_does_not_warn():
    from pcmkit.design import Design, read_design

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        design = read_design("keops-delta")
        robot = pcmkit.load_design("keops-delta")  # the Robot builder keeps its name
    assert isinstance(design, Design) and design == robot.design
    assert "read_design" in pcmkit.design.__all__
    assert "load_design" not in pcmkit.design.__all__  # star imports get the new name only


@pytest.mark.parametrize("module", ["pcmkit.design", "pcmkit.design.io"])
def test_old_load_design_warns_and_returns_the_same_design(module):
    old = importlib.import_module(module).load_design
    with pytest.warns(DeprecationWarning, match=r"pcmkit\.design\.read_design") as caught:
        design = old("keops-delta")
    assert design == pcmkit.design.read_design("keops-delta")
    assert caught[0].filename == __file__  # the warning points at the caller


def test_old_load_design_keeps_raising_design_error():
    from pcmkit.design import load_design

    with pytest.warns(DeprecationWarning), pytest.raises(pcmkit.DesignError):
        load_design("no-such-robot")


def test_workspace_map_is_exported_and_the_module_keeps_its_name():
    import pcmkit.analysis
    from pcmkit.analysis import workspace as W
    from pcmkit.analysis import workspace_map

    assert W.__name__ == "pcmkit.analysis.workspace"  # the attribute is still the module
    assert pcmkit.analysis.workspace is W
    assert workspace_map is W.workspace_map and workspace_map.__name__ == "workspace_map"
    assert "workspace_map" in W.__all__ and "workspace" not in W.__all__
    assert "workspace_map" in pcmkit.analysis.__all__


def test_old_workspace_function_warns_and_is_workspace_map():
    from pcmkit.analysis import workspace as W

    with pytest.warns(DeprecationWarning, match=r"workspace\.workspace_map") as caught:
        from pcmkit.analysis.workspace import workspace
    assert workspace is W.workspace_map
    assert caught[0].filename == __file__
    with pytest.warns(DeprecationWarning):
        assert W.workspace is W.workspace_map
    with pytest.raises(AttributeError, match="no_such_name"):
        W.no_such_name  # noqa: B018 - other names still fail as usual


def test_old_workspace_function_still_computes_a_map():
    pytest.importorskip("xarray")
    from pcmkit.analysis import workspace as W

    robot = pcmkit.load_design("keops-delta")
    kw = {"limits": ["actuator_range"], "max_radius": 0.05}
    with pytest.warns(DeprecationWarning):
        old = W.workspace(robot, [0.46], 0.04, **kw)
    new = W.workspace_map(robot, [0.46], 0.04, **kw)
    assert int(old["reachable"].sum()) == int(new["reachable"].sum()) == 5
