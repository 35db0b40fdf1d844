"""Every command that needs an optional extra says which one and exits 2 when it is missing.

Each command runs in a fresh interpreter in which the extra's module cannot be imported
(``sys.modules[name] = None`` makes any import of it fail, as if it were not installed).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

BLOCKER = """
import sys
for name in sys.argv[1].split(","):
    sys.modules[name] = None
from pcmkit.cli import main
sys.exit(main(sys.argv[2:]))
"""

IMU = "imu_export.txt"


def run_without(tmp_path, modules: str, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCKER, modules, *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)


def assert_names_the_extra(proc: subprocess.CompletedProcess, module: str, extra: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("pcmkit: error: "), lines[0]
    assert module in lines[0], lines[0]
    assert f'pip install "pcmkit[{extra}]"' in lines[0], lines[0]


# (command line, blocked modules, module the message must name, extra it must name)
CASES = {
    "ellipsoids --plot": (["ellipsoids", "keops-delta", "--inputs", "0.3,0.3,0.3",
                           "--plot", "e.png"], "matplotlib", "matplotlib", "plot"),
    "trajectory --plot": (["trajectory", "keops-delta", "path.csv", "--out", "sp.csv",
                           "--plot", "t.png"], "matplotlib", "matplotlib", "plot"),
    "compare --plot": (["compare", "keops-delta", "sp.csv", IMU, "--plot", "c.png"],
                       "matplotlib", "matplotlib", "plot"),
    "workspace": (["workspace", "keops-delta", "--z", "0.46", "--step", "0.02", "--out",
                   "ws.nc"], "xarray", "xarray", "workspace"),
    "workspace (pandas under xarray)": (["workspace", "keops-delta", "--z", "0.46", "--step",
                                         "0.02", "--out", "ws.nc"], "pandas", "pandas",
                                        "workspace"),
    "workspace --points .parquet": (["workspace", "keops-delta", "--z", "0.46", "--step",
                                     "0.02", "--out", "ws.nc", "--points", "p.parquet"],
                                    "pyarrow", "pyarrow", "workspace"),
    "workspace-plot": (["workspace-plot", "ws.nc", "--out", "ws.png"], "matplotlib",
                       "matplotlib", "plot"),
    "workspace-plot (xarray)": (["workspace-plot", "ws.nc"], "h5netcdf", "h5netcdf",
                                "workspace"),
    "reproduce": (["reproduce", "--quick", "--out", "repro"], "matplotlib", "matplotlib",
                  "plot"),
    "gui": (["gui", "keops-delta", "--port", "8999"], "dash", "dash", "gui"),
}


@pytest.mark.parametrize("case", CASES)
def test_missing_extra_is_named_with_exit_2(tmp_path, case):
    argv, blocked, module, extra = CASES[case]
    proc = run_without(tmp_path, blocked, *argv)
    assert_names_the_extra(proc, module, extra)
    assert not any(tmp_path.iterdir()), "nothing is written when an extra is missing"


def test_the_same_commands_get_past_the_check_with_the_extra(tmp_path):
    # the blocker is what makes the command fail: with nothing blocked the same ellipsoids
    # command writes its figure
    pytest.importorskip("matplotlib")
    argv = CASES["ellipsoids --plot"][0]
    proc = run_without(tmp_path, "no_such_module_blocked", *argv)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "e.png").stat().st_size > 1000
