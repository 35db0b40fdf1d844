"""Commands that solve nothing start without numba (and so without the compiled kernels).

Each command runs in a fresh interpreter through :func:`pcmkit.cli.main`; the wrapper then
reports which of the solver's modules the command imported. This is a test about imports,
not about timing (``python benchmarks/bench_startup.py`` times the same commands).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pcmkit.cli import build_parser

# the solver's heavy modules: numba itself and pcmkit's kernel modules
HEAVY = ("numba", "pcmkit.engine.kernels", "pcmkit.robot", "pcmkit.solve")

# runs each command line of a JSON list in turn, then reports the exit codes and the heavy
# modules loaded after each (cumulative, so the first offender is the first one listed)
WRAPPER = """
import contextlib, io, json, sys
from pcmkit.cli import main
report = []
for argv in json.loads(sys.argv[1]):
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    report.append({{"code": code, "heavy": [m for m in {heavy!r} if m in sys.modules]}})
print(json.dumps(report), file=sys.stderr)
"""


def _subcommands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if getattr(a, "choices", None))
    return sorted(sub.choices)


def _imports_of(*commands: list[str]) -> list[dict]:
    proc = subprocess.run([sys.executable, "-c", WRAPPER.format(heavy=HEAVY),
                           json.dumps(commands)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [("designs",), ("show", "keops-delta"),
                                  ("show", "stewart-gough", "--json"), ("--help",),
                                  ("--version",)], ids=" ".join)
def test_commands_that_solve_nothing_do_not_import_numba(argv):
    (report,) = _imports_of(list(argv))
    assert report["code"] == 0
    assert report["heavy"] == [], f"pcmkit {' '.join(argv)} imported {report['heavy']}"


def test_help_of_every_subcommand_does_not_import_numba():
    names = _subcommands()
    assert len(names) > 10
    reports = _imports_of(*[[name, "--help"] for name in names])
    for name, report in zip(names, reports, strict=True):
        assert report["code"] == 0, name
        assert report["heavy"] == [], f"'pcmkit {name} --help' imported {report['heavy']}"


def test_the_check_sees_numba_when_a_command_solves():
    # the wrapper must be able to fail: a solve does import the kernels
    (report,) = _imports_of(["rod", "--length", "0.7", "--radius", "0.001", "--youngs",
                             "58e9", "--poisson", "0.33", "--tip-force", "0.1,0,0"])
    assert report["code"] == 0
    assert "numba" in report["heavy"]
