"""The reference backend is NumPy all the way: it calls no compiled kernel.

It is the readable twin of the compiled engine (docs/architecture.md "Backends"); a solve on
it that reached a numba kernel would compare the compiled code with itself.
"""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import pcmkit
from pcmkit.analysis.jacobian import sensitivities
from pcmkit.engine import kernels


def _compiled_entry_points():
    """Every (module, name) of a numba dispatcher in the kernel package."""
    mods = [kernels] + [importlib.import_module(f"{kernels.__name__}.{m.name}")
                        for m in pkgutil.iter_modules(kernels.__path__)]
    for mod in mods:
        for name, value in vars(mod).items():
            if isinstance(value, CPUDispatcher):
                yield mod, name


@pytest.fixture
def no_compiled_kernels(monkeypatch):
    calls: list[str] = []

    def forbid(name):
        def call(*args, **kwargs):
            calls.append(name)
            raise AssertionError(f"the reference backend called the compiled {name}")
        return call

    n = 0
    for mod, name in _compiled_entry_points():
        monkeypatch.setattr(mod, name, forbid(name))
        n += 1
    assert n > 50  # the patch reached the kernels
    return calls


def test_reference_solves_call_no_compiled_kernel(no_compiled_kernels):
    robot = pcmkit.load_design("keops-delta", backend="reference", steps_per_segment=4)
    fk = robot.forward(robot.home_inputs + [0.01, 0.0, 0.0], force=[0.0, 0.0, 20.0])
    assert fk.converged
    ik = robot.inverse(fk.position + [0.002, 0.0, 0.0], force=[0.0, 0.0, 20.0], guess=fk)
    assert ik.converged
    sens = sensitivities(robot, ik)
    assert np.all(np.isfinite(sens.J_T))
    assert ik.stable
    assert len(ik.rods) == robot.n_rods
    assert no_compiled_kernels == []


def test_the_patch_sees_a_compiled_call(no_compiled_kernels):
    """The fixture is able to fail: the numba backend's solve is caught."""
    robot = pcmkit.load_design("keops-delta", steps_per_segment=4)
    with pytest.raises(AssertionError, match="compiled"):
        robot.forward(robot.home_inputs)
    assert no_compiled_kernels
