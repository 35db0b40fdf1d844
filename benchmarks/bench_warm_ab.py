"""A/B benchmark of the warm solve paths: this tree against another git revision, CPU time.

Usage::

    python benchmarks/bench_warm_ab.py af8c81e          # this tree (A) against af8c81e (B)
    python benchmarks/bench_warm_ab.py HEAD~3 --rounds 5

The revision is checked out into a temporary git worktree; each round runs the paths once in
a fresh interpreter per tree, alternating A, B (after one unmeasured run each, which
compiles the kernels into each tree's cache). The paths: keops-delta 50 N, warm FK along a 1
mm input path and warm IK in 1 mm steps on a circle of 20 mm radius, and the stewart-gough
ICRA 2015 path (IK, +1 mm in y and z per solve, reversing every 100), and a compiled
workspace plane of keops-delta at 50 N (z = 0.46 m, 10 mm grid; CPU time per grid point
visited). Per path it prints the
median over the rounds of the mean CPU time per solve (time.process_time: the machine is
shared) and the ratio A / B. Not a test: it asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, time, numpy as np, pcmkit

def timed(fn, n):
    cpu = 0.0
    for k in range(n):
        t = time.process_time(); fn(k); cpu += time.process_time() - t
    return cpu / n

out = {}
keops = pcmkit.load_design("keops-delta")
F = [0.0, 0.0, 50.0]
state = {"fk": keops.forward(keops.home_inputs, force=F)}
def fk(k):
    x = keops.home_inputs + np.array([1e-3 * (k % 60 if k % 120 < 60 else 120 - k % 120), 0, 0])
    state["fk"] = keops.forward(x, force=F, guess=state["fk"])
    assert state["fk"].converged
out["keops FK"] = timed(fk, 600)
c = state["fk"].position.copy()
state["ik"] = keops.inverse(c, force=F)
def ik(k):
    a = 2 * np.pi * k / 126
    p = c + 0.02 * np.array([np.cos(a) - 1, np.sin(a), 0.0])
    state["ik"] = keops.inverse(p, force=F, guess=state["ik"])
    assert state["ik"].converged
out["keops IK"] = timed(ik, 600)
sg = pcmkit.load_design("stewart-gough")
q = np.array([1.0, 0.0, 0.0, 0.0])
p = {"p": np.array([0.0, 0.02, 0.48]), "step": 0.001}
state["sg"] = sg.inverse(p["p"], orientation=q)
def icra(k):
    if k and k % 100 == 0:
        p["step"] = -p["step"]
    p["p"] = p["p"] + np.array([0.0, p["step"], p["step"]])
    state["sg"] = sg.inverse(p["p"], orientation=q, guess=state["sg"])
    assert state["sg"].converged
out["stewart-gough ICRA path"] = timed(icra, 1000)
from pcmkit.analysis.workspace import LoadCase, WavefrontOptions, solve_plane
load, opts = LoadCase("Fz50", (0.0, 0.0, 50.0)), WavefrontOptions(0.01)
solve_plane(keops, 0.46, load, opts)  # its seeds and memos
t = time.process_time()
rows = solve_plane(keops, 0.46, load, opts)
out["keops 50 N plane, per point"] = (time.process_time() - t) / len(rows["i"])
print(json.dumps(out))
"""


def _run(src: Path) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(src), PCMKIT_COMPILE_NOTICE="0")
    proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                          text=True, cwd=tempfile.gettempdir())
    if proc.returncode:
        raise SystemExit(f"the paths failed with {src} on the path:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("revision", help="git revision to compare against (B)")
    ap.add_argument("--rounds", type=int, default=3, help="alternated rounds (default 3)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "b"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt),
                        args.revision], check=True, capture_output=True)
        try:
            a_src, b_src = ROOT / "src", wt / "src"
            _run(a_src), _run(b_src)  # compile each tree's cache
            runs: dict[str, list[dict[str, float]]] = {"A": [], "B": []}
            for _ in range(args.rounds):
                runs["A"].append(_run(a_src))
                runs["B"].append(_run(b_src))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                           check=False, capture_output=True)
    print(f"A = this tree, B = {args.revision}; median over {args.rounds} alternated rounds "
          "of the mean CPU time per solve")
    for path in runs["A"][0]:
        a = statistics.median(r[path] for r in runs["A"]) * 1e3
        b = statistics.median(r[path] for r in runs["B"]) * 1e3
        print(f"  {path:<26} A {a:7.4f} ms   B {b:7.4f} ms   A/B {a / b:6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
