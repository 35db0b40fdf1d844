"""Where the first solve's compile time goes: CPU seconds per kernel on an empty numba cache.

Runs one job (default the README's main job, keops-delta FK at 50 N) in this process with an
empty temporary ``NUMBA_CACHE_DIR`` and listens to numba's compile events. For every kernel
it prints the CPU time of its own compilation ("exclusive": typing, lowering and LLVM
optimisation of its module, the callees it links in included, their own compilation
excluded) and including its callees' compilation ("inclusive"), largest first.

A caller's module is optimised again with the IR of every callee compiled in the same
process linked in, so big callees cost at each level of the call chain they sit under
(docs/solver.md "Compile time"); a callee loaded from the cache links as machine code.

    python benchmarks/bench_compile_profile.py
    python benchmarks/bench_compile_profile.py --job workspace --top 30

Not a test: it asserts nothing. Run it alone: the machine's 2 cores are shared.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
import time


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--job", choices=("fk", "workspace"), default="fk",
                    help="fk: keops-delta FK at 50 N (the README's main job); workspace: "
                    "one compiled plane")
    ap.add_argument("--top", type=int, default=20, help="kernels to print (20)")
    args = ap.parse_args(argv)
    if "numba" in sys.modules:  # pragma: no cover - the cache directory is read at import
        raise SystemExit("run it as a script: numba is already imported")
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="pcmkit-compile-")
    os.environ["PCMKIT_COMPILE_NOTICE"] = "0"
    from numba.core import event

    stack: list[list] = []
    inclusive: dict[str, float] = collections.defaultdict(float)
    exclusive: dict[str, float] = collections.defaultdict(float)

    class Listener(event.Listener):
        def on_start(self, ev):  # noqa: D102 - numba's Listener API
            disp = ev.data.get("dispatcher")
            name = disp.py_func.__qualname__ if disp is not None else "?"
            stack.append([name, time.process_time(), 0.0])

        def on_end(self, ev):  # noqa: D102
            name, t0, children = stack.pop()
            d = time.process_time() - t0
            inclusive[name] += d
            exclusive[name] += d - children
            if stack:
                stack[-1][2] += d

    event.register("numba:compile", Listener())
    import pcmkit

    t = time.process_time()
    robot = pcmkit.load_design("keops-delta")
    if args.job == "fk":
        robot.forward([0.3, 0.3, 0.3], force=[0, 0, 50])
    else:
        from pcmkit.analysis.workspace import LoadCase, WavefrontOptions, solve_plane

        solve_plane(robot, 0.46, LoadCase("Fz50", (0.0, 0.0, 50.0)), WavefrontOptions(0.02))
    total = time.process_time() - t
    print(f"job {args.job}: {total:.1f} s of CPU on an empty cache, "
          f"{sum(exclusive.values()):.1f} s of it compiling {len(exclusive)} kernels")
    print(f"{'exclusive':>10} {'inclusive':>10}  kernel")
    for name, v in sorted(exclusive.items(), key=lambda kv: -kv[1])[:args.top]:
        print(f"{v:9.2f}s {inclusive[name]:9.2f}s  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
