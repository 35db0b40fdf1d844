"""benchmarks/bench_point_costs.py runs and prints every kernel's cost (a smoke test: its
numbers are not checked, timed assertions are not allowed)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_point_costs.py"


def test_bench_point_costs_prints_every_kernel():
    out = subprocess.run([sys.executable, str(SCRIPT), "--loops", "8"], capture_output=True,
                         text=True, check=True, timeout=600).stdout
    lines = [ln for ln in out.splitlines() if " us  (" in ln]
    assert len(lines) == 8, out
    assert "1.00 x the chord evaluation" in lines[0]
    for ln in lines:
        assert float(ln.split(":")[-1].split("us")[0]) > 0, ln
