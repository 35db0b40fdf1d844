"""Benchmark of the first solve on an empty compile cache, and of ``pcmkit warmup``.

Each measurement runs a command in a fresh process with its own empty numba cache directory
(``NUMBA_CACHE_DIR``), so nothing compiled before is reused, and reads the CPU time the
process used (user + system, from the operating system: the machine may be shared). It
also checks what the user sees: the compile notice on stderr before the result on a cold
cache, and no notice on a warm one.

Measured:

* the README's main job, ``pcmkit fk keops-delta --inputs 0.3,0.3,0.3 --force 0,0,50``, on
  an empty cache (cold), then again on the cache it filled (warm: the baseline of the same
  run, the ratio says what compiling costs);
* per entry kernel, the CPU seconds the notice reports (``pcmkit:   <kernel>, ... N s``);
* ``pcmkit warmup`` on an empty cache (skip with ``--no-warmup``).

    python benchmarks/bench_cold_start.py
    python benchmarks/bench_cold_start.py --repeat 2 --no-warmup
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

FK = ["fk", "keops-delta", "--inputs", "0.3,0.3,0.3", "--force", "0,0,50"]
CLI = [sys.executable, "-m", "pcmkit"]


def run(args: list[str], cache: str) -> tuple[float, float, str]:
    """(CPU s, wall s, stderr) of ``pcmkit ARGS`` with numba's cache in ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([*CLI, *args], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"pcmkit {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, proc.stderr


def kernels(stderr: str) -> list[tuple[str, float]]:
    """The (kernel, CPU s) lines of the compile notice."""
    return [(m.group(1), float(m.group(2)))
            for m in re.finditer(r"pcmkit:   (.+?)(?:, about \d+ s of CPU)? \.* ?(\d+) s$",
                                 stderr, re.M)]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold/warm pairs (default 1)")
    ap.add_argument("--no-warmup", action="store_true", help="skip pcmkit warmup")
    args = ap.parse_args(argv)
    cold_cpu = []
    for k in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="pcmkit-numba-") as cache:
            cpu, wall, err = run(FK, cache)
            if "compiling the solver kernels once" not in err.splitlines()[0:1][0]:
                sys.exit(f"no compile notice as the first line of stderr:\n{err}")
            wcpu, wwall, werr = run(FK, cache)
            if "compiling" in werr:
                sys.exit(f"the warm run printed a compile notice:\n{werr}")
        cold_cpu.append(cpu)
        print(f"run {k + 1}: pcmkit {' '.join(FK)}")
        print(f"  empty cache: {cpu:6.1f} s CPU ({wall:6.1f} s wall)")
        print(f"  warm cache:  {wcpu:6.1f} s CPU ({wwall:6.1f} s wall)  "
              f"-> cold / warm = {cpu / wcpu:.0f} x")
        for name, s in kernels(err):
            print(f"    compiled {name:40s} {s:5.0f} s CPU")
    if args.repeat > 1:
        print(f"empty-cache CPU over {args.repeat} runs: min {min(cold_cpu):.1f} s, "
              f"max {max(cold_cpu):.1f} s")
    if not args.no_warmup:
        with tempfile.TemporaryDirectory(prefix="pcmkit-numba-") as cache:
            cpu, wall, err = run(["warmup"], cache)
            fcpu, _, ferr = run(FK, cache)
        print(f"pcmkit warmup, empty cache: {cpu:6.1f} s CPU ({wall:6.1f} s wall); the main "
              f"job after it: {fcpu:.1f} s CPU{', compiled again!' if 'compiling' in ferr else ''}")
        for name, s in kernels(err):
            print(f"    compiled {name:40s} {s:5.0f} s CPU")


if __name__ == "__main__":
    main()
