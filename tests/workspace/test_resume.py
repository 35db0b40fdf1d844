"""Planes written as they finish; an interrupted (killed) run resumes to the same Dataset;
worker processes give the same result as one process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.workspace import PAPER_LOAD_CASES, workspace_map
from pcmkit.io.results import StoreMismatchError, read_netcdf

xr = pytest.importorskip("xarray")

Z = [0.40, 0.42, 0.44, 0.46, 0.48]
# a 10 mm grid: each plane takes ~0.1 s, so the kill lands between planes (at 20 mm the
# compiled wavefront finished a plane in ~25 ms, close to the poll interval)
ARGS = ["workspace", "keops-delta", "--z", "0.40:0.48:5", "--step", "0.01",
        "--force", "0,0,10", "--limits", "actuator_range", "--jobs", "1", "--no-progress"]


@pytest.fixture(scope="module")
def keops():
    return pcmkit.load_design("keops-delta")


@pytest.fixture(scope="module")
def reference(keops):
    """The uninterrupted result, computed in this process."""
    return workspace_map(keops, Z, 0.01, force=[0, 0, 10], limits=("actuator_range",))


def _planes(directory):
    return [p for p in directory.glob("*.npz") if not p.name.startswith(".")]


def _cli(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "pcmkit.cli.workspace", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def test_resume_after_kill_reproduces_the_result(tmp_path, reference):
    out = tmp_path / "ws.nc"
    parts = tmp_path / "ws.nc.parts"
    proc = _cli([*ARGS, "--out", str(out)])
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if parts.is_dir() and len(_planes(parts)) >= 1:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the run finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()
    done = len(_planes(parts))
    assert 1 <= done < len(Z)
    resumed = _cli([*ARGS, "--out", str(out)])
    stdout, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    assert not parts.exists()        # cleaned up after a complete run
    result = read_netcdf(out)
    xr.testing.assert_identical(result, reference)


def test_store_resumes_in_process(tmp_path, keops, reference):
    store = tmp_path / "parts"
    stats: dict = {}
    first = workspace_map(keops, Z[:2], 0.01, force=[0, 0, 10], limits=("actuator_range",),
                          store=store, stats=stats)
    assert stats["planes_computed"] == 2 and stats["planes_resumed"] == 0
    assert len(_planes(store)) == 2
    again: dict = {}
    second = workspace_map(keops, Z[:2], 0.01, force=[0, 0, 10], limits=("actuator_range",),
                           store=store, stats=again)
    assert again["planes_computed"] == 0 and again["planes_resumed"] == 2
    xr.testing.assert_identical(first, second)
    # the same planes as in the 5-plane run (whose x, y grid may be wider)
    ref = reference.isel(z=[0, 1]).reindex_like(first)
    np.testing.assert_array_equal(first["reachable"].values, ref["reachable"].values)
    np.testing.assert_array_equal(first["parasitic_angle"].values, ref["parasitic_angle"].values)


def test_store_of_another_run_is_refused(tmp_path, keops):
    store = tmp_path / "parts"
    workspace_map(keops, [0.46], 0.02, max_radius=0.03, store=store)
    with pytest.raises(StoreMismatchError):
        workspace_map(keops, [0.46], 0.02, max_radius=0.05, store=store)
    ds = workspace_map(keops, [0.46], 0.02, max_radius=0.05, store=store, fresh=True)
    assert int(ds["reachable"].sum()) > 0


def test_worker_processes_match_one_process(keops):
    cases = PAPER_LOAD_CASES[:2]
    one = workspace_map(keops, [0.42, 0.46], 0.02, load_cases=cases, jobs=1, max_radius=0.06)
    two = workspace_map(keops, [0.42, 0.46], 0.02, load_cases=cases, jobs=2, max_radius=0.06)
    xr.testing.assert_identical(one, two)
    assert one.sizes["load_case"] == 2
    assert np.array_equal(one["force"].values, [[0, 0, 0], [0, 0, 10]])
