"""Every exception pcmkit raises on purpose is a PcmkitError and keeps its builtin base."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import warnings

import pytest

import pcmkit
from pcmkit import PcmkitError

# Public exception classes that are deliberately not PcmkitErrors, and why.
NOT_ERRORS = {
    # SIGTERM/SIGHUP handled like Ctrl-C: a KeyboardInterrupt, so `except Exception` must not
    # catch it (a PcmkitError is an Exception)
    "pcmkit.cli.run.StopSignal",
}
# Private ones that never leave their module (caught and turned into a public error there).
PRIVATE = {
    "pcmkit.cli.analysis._Fail",       # printed by cli.analysis._run, exit status 1
    "pcmkit.drivers.dryve._CommError",  # becomes an AxisError in _Axis.call
}


def _package_modules() -> list:
    modules = []
    for info in pkgutil.walk_packages(pcmkit.__path__, "pcmkit."):
        try:
            with warnings.catch_warnings():  # the old module paths warn when imported
                warnings.simplefilter("ignore", DeprecationWarning)
                modules.append(importlib.import_module(info.name))
        except ModuleNotFoundError as exc:  # an optional extra that is not installed
            if (exc.name or "").startswith("pcmkit"):
                raise
    return modules


def _exception_classes() -> dict[str, type]:
    found = {}
    for module in _package_modules():
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, BaseException) and obj.__module__ == module.__name__:
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found


def test_every_public_exception_class_is_a_pcmkit_error():
    classes = _exception_classes()
    assert len(classes) >= 14  # the walk did reach the modules (drivers, gui, cli, io, ...)
    public = {name: cls for name, cls in classes.items()
              if not cls.__name__.startswith("_") and not issubclass(cls, Warning)}
    missing = sorted(name for name, cls in public.items()
                     if not issubclass(cls, PcmkitError) and name not in NOT_ERRORS)
    assert not missing, f"exception classes that are not pcmkit.PcmkitError: {missing}"
    assert NOT_ERRORS <= set(public), "an exempted class is gone: update NOT_ERRORS"
    assert PRIVATE <= set(classes), "a private class is gone: update PRIVATE"
    private = {name for name in classes if name.rsplit(".", 1)[1].startswith("_")}
    assert private <= PRIVATE, f"new private exception classes (say why here): {private}"


@pytest.mark.parametrize(("name", "builtin"), [
    ("pcmkit.design.schema.DesignError", ValueError),
    ("pcmkit.hardware.config.HardwareError", ValueError),
    ("pcmkit.cli.args.UsageError", Exception),
    ("pcmkit.cli.args.NumberError", ValueError),
    ("pcmkit.drivers.base.DriverError", RuntimeError),
    ("pcmkit.drivers.base.SafetyError", RuntimeError),
    ("pcmkit.drivers.base.AxisError", RuntimeError),
    ("pcmkit.drivers.base.RunAborted", RuntimeError),
    ("pcmkit.drivers.setpoints.SetPointError", ValueError),
    ("pcmkit.io.paths.FileFormatError", ValueError),
    ("pcmkit.io.results.StoreMismatchError", ValueError),
    ("pcmkit.analysis.compare.ComparisonError", ValueError),
    ("pcmkit.gui.app.UploadError", Exception),
])
def test_each_error_keeps_its_builtin_base(name, builtin):
    module, cls_name = name.rsplit(".", 1)
    try:
        cls = getattr(importlib.import_module(module), cls_name)
    except ModuleNotFoundError as exc:
        pytest.skip(f"optional dependency missing: {exc.name}")
    assert issubclass(cls, PcmkitError) and issubclass(cls, builtin)


def test_a_bad_design_is_caught_as_pcmkit_error_and_as_value_error():
    with pytest.raises(PcmkitError) as err:
        pcmkit.load_design("no-such-robot")
    assert isinstance(err.value, ValueError) and isinstance(err.value, pcmkit.DesignError)
    assert pcmkit.PcmkitError is pcmkit.errors.PcmkitError
    assert "PcmkitError" in pcmkit.__all__
