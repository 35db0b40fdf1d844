"""Benchmark of start-up costs: ``import pcmkit``, the commands that solve nothing
(``pcmkit designs``, ``pcmkit show``, ``pcmkit --help``: they do not import numba), and the
first solve in a new process once the setup command has run and numba's on-disk cache is warm.

Each measurement runs in a fresh Python process, several times (medians printed). The
baseline measured in the same run is a bare interpreter importing numpy and numba, so the
ratios say what pcmkit adds on this (noisy) machine.

    python benchmarks/bench_startup.py            # 5 repetitions
    python benchmarks/bench_startup.py --repeat 9
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

CLI = [sys.executable, "-m", "pcmkit"]

SNIPPETS: dict[str, str | list[str]] = {
    "python -c 'import numpy, numba' (baseline)": "import numpy, numba",
    "import pcmkit": "import pcmkit",
    "CLI: pcmkit designs": [*CLI, "designs"],
    "CLI: pcmkit show keops-delta": [*CLI, "show", "keops-delta"],
    "CLI: pcmkit --help": [*CLI, "--help"],
    "CLI: pcmkit workspace --help": [*CLI, "workspace", "--help"],
    "import pcmkit + first FK (keops-delta, Fz = 50 N, cold)": (
        "import pcmkit\n"
        "r = pcmkit.load_design('keops-delta')\n"
        "s = r.forward([0.3, 0.3, 0.3], force=[0, 0, 50])\n"
        "assert s.converged, s.message\n"
    ),
    "CLI: pcmkit fk keops-delta --inputs 0.3,0.3,0.3 --force 0,0,50": [
        *CLI, "fk", "keops-delta", "--inputs", "0.3,0.3,0.3", "--force", "0,0,50"],
}


def _run(code: str | list[str]) -> float:
    cmd = code if isinstance(code, list) else [sys.executable, "-c", code]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    _run(SNIPPETS["import pcmkit + first FK (keops-delta, Fz = 50 N, cold)"])  # warm the cache
    base = None
    for name, code in SNIPPETS.items():
        t = statistics.median(_run(code) for _ in range(args.repeat))
        base = t if base is None else base
        print(f"{name:62s} median {t:6.3f} s wall ({t / base:4.2f} x baseline)")


if __name__ == "__main__":
    main()
