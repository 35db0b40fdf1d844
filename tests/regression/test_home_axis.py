"""The home mounting axis of a Delta rod (``joint_axis = "home"``) against the closed-form
elastica cantilever of :mod:`elastica` (elliptic integrals, independent of pcmkit)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from pcmkit.design._home_axis import MAX_TIP_ANGLE, home_joint_axis, home_tip_angle


def _load_reference():
    # loaded by path: works with both the default and the importlib import modes
    name = "_pcmkit_regression_elastica"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name("elastica.py"))
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


cantilever_tip = _load_reference().cantilever_tip


@pytest.mark.parametrize("load", [1e-3, 0.5, 1.0, 3.0, 7.0])  # tip angles 0.03 to 76 deg
def test_tip_angle_is_the_elastica_tip_angle(load):
    # a transverse tip force, no tip moment: the home rod's loads (docs/model.md section 2.3)
    x_tip, _, theta_tip = cantilever_tip(load)
    assert home_tip_angle(x_tip) == pytest.approx(theta_tip, rel=1e-12, abs=1e-15)


def test_axis_points_along_the_offset_and_is_unit():
    base, tip = np.array([0.2, -0.1, -0.3]), np.array([0.05, 0.02, 0.35])
    axis = home_joint_axis(base, tip, 0.7)
    w = (tip - base)[:2]
    assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(axis[:2] / np.linalg.norm(axis[:2]), w / np.linalg.norm(w),
                               rtol=1e-14)
    assert math.atan2(np.linalg.norm(axis[:2]), axis[2]) == pytest.approx(
        home_tip_angle(np.linalg.norm(w) / 0.7), rel=1e-14)
    np.testing.assert_array_equal(home_joint_axis(base, base + [0, 0, 0.7], 0.7), [0, 0, 1])


def test_an_offset_beyond_the_largest_tip_angle_is_an_error():
    x_tip, _, theta_tip = cantilever_tip(10.0)
    assert theta_tip > MAX_TIP_ANGLE
    with pytest.raises(ValueError, match="tip angle above 80 deg"):
        home_tip_angle(x_tip)
