"""The locks agree with pyproject.toml, and its lower bounds are the versions tested.

``requirements/lock.txt`` (the README's set-up and .ci/run) and ``requirements/lowest.txt``
(``tools/test-lowest``) come from ``tools/refresh-lock``. A range changed in pyproject.toml
without refreshing the locks, or a lower bound that the lowest-versions run does not install,
fails here.
"""

from __future__ import annotations

import pathlib
import re
import tomllib

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
LOWEST = ROOT / "requirements" / "lowest.txt"


def _direct() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return [Requirement(r) for r in [*project["dependencies"],
                                     *project["optional-dependencies"]["dev"]]]


def _pins(path: pathlib.Path) -> dict[str, Version]:
    pins = {}
    for line in path.read_text().splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            m = re.fullmatch(r"([A-Za-z0-9_.\-]+)==(\S+)", line.split(";")[0].strip())
            assert m, f"{path.name}: not an exact pin: {line!r}"
            pins[canonicalize_name(m.group(1))] = Version(m.group(2))
    return pins


@pytest.mark.parametrize("path", [LOCK, LOWEST], ids=lambda p: p.name)
def test_lock_pins_every_direct_dependency_inside_its_range(path):
    pins = _pins(path)
    assert "pcmkit" not in pins, "the project itself is installed editable, not from the lock"
    assert "refresh-lock" in path.read_text(), "the header says how to refresh the lock"
    for req in _direct():
        name = canonicalize_name(req.name)
        assert name in pins, f"{path.name} does not pin {req.name}"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"{path.name}: {req.name}=={pins[name]} is outside pyproject.toml's {req}")


def test_lower_bounds_are_the_versions_the_lowest_run_installs():
    # a bound such as numpy>=1.26 must be what tools/test-lowest tests: the lowest pin has the
    # bound's release numbers (1.26.x), not a later release pulled in by another requirement
    pins = _pins(LOWEST)
    checked = []
    for req in _direct():
        lower = [Version(s.version) for s in req.specifier if s.operator == ">="]
        if not lower:
            continue
        bound = lower[0]
        pin = pins[canonicalize_name(req.name)]
        assert pin.release[:len(bound.release)] == bound.release, (
            f"{req.name}: pyproject.toml says >={bound} but the lowest-versions run installs "
            f"{pin}; raise the bound (and say why in docs/install.md) or refresh the lock")
        checked.append(req.name)
    assert {"numba", "numpy", "pymodbus", "dash"} <= set(checked)
