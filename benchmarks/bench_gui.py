"""Server time of the GUI's slider-move callback on keops-delta, vs a plain warm FK solve.

The callback is called through Dash's own dispatch (Flask's test client POSTing to
``/_dash-update-component``, exactly the request a browser sends when a slider moves), so the
time includes the warm-started solve, the rod shapes, the readouts, the partial figure update
(``dash.Patch``) and the JSON encoding: everything the server does for a move, not the network
or the browser's drawing. The same sequence of inputs (a random walk of guide 1, steps of
0.5-3 mm, like a drag) is then solved with ``robot.forward(..., guess=previous)`` alone in the
same run. Prints medians, 90th percentiles and the ratio.

    python benchmarks/bench_gui.py [--moves 200] [--quick] [--ellipsoids]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np


def _payload(app, spec_key: str, values_mm, loads, sid: str, key: str,
             ellipsoids: list[str]) -> dict:
    cb = app.callback_map[spec_key]
    n = len(values_mm)
    inputs = []
    for dep in cb["inputs"]:
        cid, prop = dep["id"], dep["property"]
        if "fk-slider" in cid or "fk-value" in cid:
            typ = "fk-slider" if "fk-slider" in cid else "fk-value"
            inputs.append([{"id": {"type": typ, "index": i}, "property": prop,
                            "value": float(values_mm[i])} for i in range(n)])
            continue
        value = {"ik-x": None, "ik-y": None, "ik-z": None, "ik-go": 0, "ellipsoids": ellipsoids,
                 "traj-slider": 0, "traj-store": None}.get(cid)
        if cid.startswith("load-"):
            value = loads[cid[5:]]
        inputs.append({"id": cid, "property": prop, "value": value})
    known = {"session": sid, "design-store": key, "mode": "fk"}
    state = [{"id": dep["id"], "property": dep["property"], "value": known.get(dep["id"])}
             for dep in cb["state"]]
    outputs = []
    for part in spec_key.strip(".").split("..."):
        cid, prop = part.rsplit(".", 1)
        if cid.startswith("{"):
            typ = json.loads(cid)["type"]
            outputs.append([{"id": {"type": typ, "index": i}, "property": prop}
                            for i in range(n)])
        else:
            outputs.append({"id": cid, "property": prop})
    return {"output": spec_key, "outputs": outputs, "inputs": inputs, "state": state,
            "changedPropIds": [json.dumps({"index": 0, "type": "fk-slider"},
                                          separators=(",", ":")) + ".value"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=200)
    parser.add_argument("--quick", action="store_true", help="60 moves")
    parser.add_argument("--force", default="0,0,50", help="load Fx,Fy,Fz, N (default 0,0,50)")
    parser.add_argument("--ellipsoids", action="store_true",
                        help="with both motion ellipsoids shown (adds the sensitivities)")
    args = parser.parse_args(argv)
    moves = 60 if args.quick else args.moves
    force = [float(v) for v in args.force.split(",")]

    import pcmkit
    from pcmkit.gui.app import create_app

    key = "keops-delta"
    app = create_app(key)
    client = app.server.test_client()
    spec = next(k for k in app.callback_map if k.startswith("..view.figure"))
    loads = dict(zip(("fx", "fy", "fz", "mx", "my", "mz"), [*force, 0, 0, 0], strict=True))
    sid = "bench"
    ell = ["translational", "rotational"] if args.ellipsoids else []

    rng = np.random.default_rng(1)
    walk = 300 + np.cumsum(rng.uniform(0.5, 3.0, moves) * rng.choice([-1, 1], moves))
    walk = np.clip(walk, 250, 350)
    seq = [np.array([w, 300.0, 300.0]) for w in walk]

    def post(values_mm):
        r = client.post("/_dash-update-component",
                        json=_payload(app, spec, values_mm, loads, sid, key, ell))
        if r.status_code != 200:
            raise SystemExit(f"callback failed: {r.status_code} {r.get_data(as_text=True)[:300]}")
        return r

    post(np.array([300.0, 300.0, 300.0]))  # first: full figure, solves the load; warms up
    post(np.array([300.0, 300.0, 300.0]))
    t_cb = []
    patch_bytes = 0
    for v in seq:
        t0 = time.perf_counter()
        r = post(v)
        t_cb.append(time.perf_counter() - t0)
        patch_bytes = max(patch_bytes, len(r.get_data()))

    robot = pcmkit.load_design(key)
    prev = robot.forward([0.3, 0.3, 0.3], force=force)
    t_fk = []
    for v in seq:
        t0 = time.perf_counter()
        sol = robot.forward(v / 1000, force=force, guess=prev)
        t_fk.append(time.perf_counter() - t0)
        if sol.converged:
            prev = sol

    def row(name: str, t: list[float]) -> str:
        t_ms = np.array(t) * 1000
        return (f"{name:<44s} median {np.median(t_ms):7.2f} ms   p90 "
                f"{np.percentile(t_ms, 90):7.2f} ms   max {t_ms.max():7.2f} ms")

    print(f"keops-delta, load {force} N, {moves} slider moves of guide 1 "
          f"(random walk, 0.5-3 mm steps)"
          + (", both ellipsoids shown" if args.ellipsoids else ""))
    print(row("GUI slider callback (Dash dispatch, Patch)", t_cb))
    print(row("plain warm FK solve (robot.forward)", t_fk))
    print(f"ratio callback / FK (medians): {statistics.median(t_cb) / statistics.median(t_fk):.2f}"
          f"; largest response {patch_bytes / 1024:.1f} kB; target <= 100 ms server time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
