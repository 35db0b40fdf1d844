"""The driver box: connect, home, run and stop the simulator or the dryve D1 controllers.

Drivers belong to the server's registry (:func:`pcmkit.gui.state.driver_slot`), not to a
page: every page on a design and kind sees the same driver, its status is polled, and
"stop all drivers" in the header reaches every one of them.

Examples
--------
>>> from pcmkit.gui.panels.driver import DRIVERS
>>> sorted(DRIVERS)
['dryve', 'sim']
"""

from __future__ import annotations

import dataclasses
import time
import uuid
from typing import Any

import dash
import numpy as np
from dash import Input, Output, State, ctx, dcc, html, no_update

from ..jobs import running_jobs
from ..state import display_scale, driver_slot, driver_slots, get_robot, session, stop_all
from .common import decode_upload, input_scales, msg_box
from .trajectory import time_marker

__all__ = ["DRIVERS", "POLL_BUSY_MS", "POLL_IDLE_MS", "driver_box",
           "register_driver_callbacks"]

DRIVERS = {"sim": "simulator", "dryve": "dryve D1 (hardware)"}
POLL_BUSY_MS, POLL_IDLE_MS = 250, 1000  # driver status polling while busy / idle


def driver_box() -> html.Div:
    """The driver box: kind, connect / home / run / stop, controller hosts, hardware file.

    Returns
    -------
    dash.html.Div

    Examples
    --------
    >>> driver_box().children[0].children
    'Driver '
    """
    return html.Div([
        html.B("Driver "),
        dcc.RadioItems(id="drv-kind", options=[
            {"label": f" {v}", "value": k} for k, v in DRIVERS.items()],
            value="sim", inline=True, persistence=True,
            persistence_type="session",
            style={"display": "inline-block", "marginRight": "8px"}),
        html.Button("connect", id="drv-connect", n_clicks=0),
        html.Button("home", id="drv-home", n_clicks=0),
        html.Button("run", id="drv-run", n_clicks=0),
        html.Button("stop", id="drv-stop", n_clicks=0,
                    style={"color": "#b00020"}),
        html.Div([
            html.Div("controller hosts: IP[:port], one per axis, in "
                     "the design's order (empty: the hardware "
                     "file's)"),
            dcc.Input(id="drv-hosts", type="text", value="",
                      placeholder="192.168.1.11, 192.168.1.12, "
                                  "192.168.1.13",
                      style={"width": "280px"}),
            dcc.Upload(id="drv-hw-upload",
                       children=html.Button("upload hardware TOML"),
                       style={"display": "inline-block",
                              "marginLeft": "6px"}),
            html.Div(id="drv-hw-msg", children="no hardware file"),
        ], id="drv-hw-box", style={"display": "none"}),
        html.Div(id="drv-status", children="disconnected"),
        dcc.Interval(id="drv-interval", interval=POLL_IDLE_MS),
    ], style={"marginTop": "6px"})


def register_driver_callbacks(app: dash.Dash) -> None:
    """The driver box's callbacks, "stop all drivers", and the status poll (with the header).

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_driver_callbacks(app)
    >>> len(app.callback_map)
    5
    """
    @app.callback(Output("drv-hw-box", "style"), Input("drv-kind", "value"))
    def show_hardware_fields(kind):
        return {"marginTop": "4px"} if kind == "dryve" else {"display": "none"}

    @app.callback(Output("drv-hw-msg", "children"), Output("drv-hw-upload", "contents"),
                  Input("drv-hw-upload", "contents"),
                  State("drv-hw-upload", "filename"), State("session", "data"),
                  State("design-store", "data"), prevent_initial_call=True)
    def upload_hardware(contents, filename, sid, key):
        if not contents:
            return no_update, no_update
        s = session(sid)
        name = filename or "hardware.toml"
        try:
            hw = _load_hardware(contents, name, key)
        except Exception as exc:  # noqa: BLE001 - HardwareError and friends, shown
            s.hardware, s.hardware_label = None, ""
            return msg_box(f"hardware file not loaded:\n{exc}\nno hardware file in use"), None
        s.hardware, s.hardware_label = hw, name
        return msg_box(_hardware_summary(hw, name, key), "ok"), None

    @app.callback(Output("drv-status", "children"), Output("drv-interval", "interval"),
                  Output("drv-shown", "data"),
                  Input("drv-connect", "n_clicks"), Input("drv-home", "n_clicks"),
                  Input("drv-run", "n_clicks"), Input("drv-stop", "n_clicks"),
                  State("session", "data"), State("design-store", "data"),
                  State("drv-kind", "value"), State("drv-hosts", "value"),
                  prevent_initial_call=True)
    def driver_action(_c, _h, _r, _s, sid, key, kind, hosts):
        from pcmkit.drivers import SafetyError

        s = session(sid)
        slot = driver_slot(key, kind or "sim")
        action = ctx.triggered_id
        s.drv_note = None
        try:
            text = _driver_action(slot, s, key, action, kind or "sim", hosts or "")
        except SafetyError as exc:  # the driver's own refusal: nothing was sent
            error = f"{action[4:]} refused: {exc}\nnothing was sent to the axes"
        except Exception as exc:  # noqa: BLE001 - shown in the page
            verb = "connect failed" if action == "drv-connect" else action[4:]
            error = f"{verb}: {exc}"
        else:
            return text, POLL_BUSY_MS, _shown_key(slot, slot.status, None)
        # the poll shows this until the driver's status changes
        s.drv_note = {"slot": [slot.design_key, slot.kind], "version": slot.version,
                      "text": error, "id": uuid.uuid4().hex[:8]}
        return msg_box(error), POLL_BUSY_MS, _shown_key(slot, slot.status, s.drv_note)

    @app.callback(Output("stop-all-msg", "children"), Input("stop-all", "n_clicks"),
                  prevent_initial_call=True)
    def stop_all_drivers(_n):
        done = stop_all()
        return (msg_box("; ".join(done), "warn") if done
                else msg_box("no driver is connected on this server", "ok"))

    @app.callback(Output("drv-status", "children", allow_duplicate=True),
                  Output("drv-interval", "interval", allow_duplicate=True),
                  Output("drv-shown", "data", allow_duplicate=True),
                  Output("drv-pose", "data"),
                  Output("traj-plots", "figure", allow_duplicate=True),
                  Output("traj-time", "children", allow_duplicate=True),
                  Output("busy", "children"),
                  Input("drv-interval", "n_intervals"), State("session", "data"),
                  State("design-store", "data"), State("drv-kind", "value"),
                  State("drv-pose", "data"), State("drv-shown", "data"),
                  prevent_initial_call=True)
    def driver_poll(_n, sid, key, kind, pose, shown_before):
        s = session(sid)
        slot = driver_slot(key, kind or "sim")
        st = dict(slot.status)
        drv = slot.driver
        if drv is not None and not slot.busy:
            try:  # idle: the axes' positions now (after a stop they were still braking)
                st["positions"] = drv.positions().tolist()
            except Exception:  # noqa: BLE001 - the last known ones stay
                pass
        new_pose = no_update
        pos = st.get("positions")
        if drv is not None and pos is not None:
            old = (pose or {}).get("positions") if (pose or {}).get("key") == key else None
            if old is None or len(old) != len(pos) or np.max(np.abs(
                    np.subtract(old, pos))) > 1e-9:
                new_pose = {"key": key, "positions": pos, "ver": uuid.uuid4().hex[:8]}
        marker = (no_update, no_update)
        if (slot.busy and st.get("k") is not None and s.traj is not None
                and s.traj_key == key):
            marker = time_marker(s.traj, st["k"])
        busy = _busy_text()
        interval = POLL_BUSY_MS if busy else POLL_IDLE_MS
        note = s.drv_note
        if note is not None and (note["slot"] != [slot.design_key, slot.kind]
                                 or note["version"] != slot.version):
            note = None  # the driver moved on: its status replaces the old message
        shown = _shown_key(slot, st, note)
        if shown == shown_before:
            return no_update, interval, no_update, new_pose, *marker, busy
        text = msg_box(note["text"]) if note is not None else _driver_text(slot, st)
        return text, interval, shown, new_pose, *marker, busy


def _shown_key(slot: Any, st: dict[str, Any], note: dict[str, Any] | None) -> list:
    """What a driver status line shows: the slot, its status version, the positions and
    the action message (kept in the page, so that it describes what the page has drawn)."""
    pos = st.get("positions")
    return [slot.design_key, slot.kind, slot.version,
            None if pos is None else [round(float(v), 7) for v in pos],
            None if note is None else note["id"]]


def _busy_text() -> str:
    """What runs on the server now (every page's jobs and drivers), for the header."""
    parts = []
    for job in running_jobs():
        st = job.status
        parts.append(f"workspace of {job.label}: plane {st.get('done', 0)} of "
                     f"{st.get('total', '?')} done")
    for slot in driver_slots():
        if slot.busy:
            parts.append(f"driver {slot.kind} of {slot.design_key}: "
                         f"{slot.status.get('state', '')}")
    return ("busy: " + "; ".join(parts)) if parts else ""


def _driver_text(slot: Any, st: dict[str, Any]) -> Any:
    text = st.get("state", "")
    if "k" in st and "n" in st:
        text += f": set-point {st['k'] + 1} of {st['n']}"
    if st.get("positions") is not None:
        try:
            sc = input_scales(get_robot(slot.design_key)[0])
        except Exception:  # noqa: BLE001 - the design left the cache: raw values
            sc = None
        if sc is not None and len(sc) == len(st["positions"]):
            text += " | positions " + ", ".join(
                f"{v * f:.2f} {u}" for v, (f, u) in zip(st["positions"], sc, strict=True))
        else:
            text += " | positions " + ", ".join(f"{v:.4g}" for v in st["positions"])
    if st.get("error"):
        return msg_box(f"{text}\n{st['error']}")
    return html.Span(text)


def _load_hardware(contents: str, filename: str, key: str) -> Any:
    """Validate an uploaded hardware TOML against the current design (raises with the
    file, field and problem)."""
    from pcmkit.drivers import axis_limits
    from pcmkit.hardware import loads_hardware

    robot, _ = get_robot(key)
    hw = loads_hardware(decode_upload(contents, filename), filename)
    hw.check_design(robot.design)
    axis_limits(robot, hw)  # a design without speed limits needs them in the file
    return hw


def _hardware_summary(hw: Any, name: str, key: str) -> str:
    from pcmkit.drivers import axis_limits

    robot, _ = get_robot(key)
    lines = [f"{name}: {len(hw.axes)} axes ({hw.controller}, reply timeout {hw.timeout_s:g} s)"]
    for i, (cal, ax) in enumerate(zip(hw.axes, axis_limits(robot, hw), strict=True)):
        f, u = display_scale(ax.unit)
        host = cal.host if cal.host else "no host (give it above)"
        lines.append(f"axis {i + 1} ({ax.name}): {host}, limits [{ax.lower * f:.1f}, "
                     f"{ax.upper * f:.1f}] {u}, max speed {ax.max_speed * f:.4g} {u}/s")
    return "\n".join(lines)


def _parse_hosts(text: str, n: int) -> list[str] | None:
    """The hosts field: IP[:port] per axis, separated by commas, semicolons or blanks
    (None if empty: the hardware file's hosts are used)."""
    from pcmkit.drivers.dryve import parse_host

    hosts = [h for h in text.replace(",", " ").replace(";", " ").split() if h]
    if not hosts:
        return None
    if len(hosts) != n:
        raise ValueError(f"controller hosts: expected {n} addresses (one per axis), got "
                         f"{len(hosts)}")
    for i, h in enumerate(hosts):
        try:
            parse_host(h)
        except ValueError as exc:
            raise ValueError(f"controller hosts: address of axis {i + 1}: {exc}") from None
    return hosts


def _open(s: Any, robot: Any, kind: str, hosts_text: str) -> tuple[Any, str]:
    """A connected, enabled driver of this kind, and its description."""
    from pcmkit.drivers import open_driver

    if kind == "sim":
        drv = open_driver("sim", robot, realtime=True)
        label = "simulator"
    elif kind == "dryve":
        if s.hardware is None:
            raise RuntimeError("upload a hardware TOML file first (the calibration and "
                               "limits of the axes)")
        hosts = _parse_hosts(hosts_text, robot.n_inputs)
        drv = open_driver("dryve", robot, s.hardware, hosts=hosts)
        label = (f"dryve D1, {s.hardware_label}: "
                 + ", ".join(f"{h}:{p}" for h, p in drv.addresses))
    else:
        raise ValueError(f"unknown driver {kind!r}")
    try:
        drv.connect()
        drv.enable()
    except BaseException:
        try:
            drv.disconnect()
        except Exception:  # noqa: BLE001 - the connect error is what is shown
            pass
        raise
    return drv, label


def _run_summary(robot: Any, res: Any, seconds: float) -> str:
    n = res.n_setpoints
    if not res.completed:
        return f"run not completed: {res.commanded} of {n} set-points commanded"
    err = np.abs(np.asarray(res.tracking_error, float))
    parts = []
    for i, (f, u) in enumerate(input_scales(robot)):
        col = err[:, i][np.isfinite(err[:, i])]
        parts.append(f"{col.max() * f:.3g} {u}" if col.size else "n/a")
    return (f"run completed: {res.commanded} of {n} set-points in {seconds:.1f} s; "
            f"max tracking error per axis {', '.join(parts)}")


def _driver_action(slot: Any, s: Any, key: str, action: str, kind: str = "sim",
                   hosts: str = "") -> Any:
    """Connect, home, run or stop the registry's driver of this design and kind (``slot``);
    ``s`` is the page's session (its trajectory and hardware file)."""
    from pcmkit.drivers import check_setpoints, setpoints_from_arrays

    robot, _ = get_robot(key)
    with slot.lock:
        if action == "drv-stop":
            # marked before the stop is sent: the worker's "aborted" comes after and stays
            slot.mark_stop_requested()
            if slot.driver is not None:
                slot.driver.stop()  # thread-safe: takes the driver's lock; a run aborts
            return _driver_text(slot, slot.status)
        if slot.busy:
            raise RuntimeError("the driver is busy; press stop first")
        if action == "drv-connect":
            old, slot.driver, slot.label = slot.driver, None, ""
            slot.status = {"state": "disconnected"}
            if old is not None:
                try:
                    old.disconnect()
                except Exception:  # noqa: BLE001
                    pass
            drv, label = _open(s, robot, kind, hosts)
            slot.driver, slot.label = drv, label
            slot.status = {"state": f"connected ({label})",
                           "positions": drv.positions().tolist()}
            return _driver_text(slot, slot.status)
        if slot.driver is None:
            raise RuntimeError("connect first")
        drv = slot.driver

        if action == "drv-home":
            def work() -> dict[str, Any]:
                drv.home()
                return {"state": "homed", "positions": drv.positions().tolist()}
            slot.status = {"state": "homing"}
        else:
            if s.traj is None or s.traj_key != key:
                raise RuntimeError("solve a trajectory first")
            if not bool(np.all(s.traj.converged)):
                raise RuntimeError("the trajectory has points that did not converge")
            if not drv.homed:
                raise RuntimeError("home the axes first")
            sp = dataclasses.replace(setpoints_from_arrays(s.traj.t, s.traj.inputs, robot),
                                     source="trajectory")
            check_setpoints(sp, drv.axes)  # SafetyError (shown): refused before anything moves
            n = len(s.traj.t)
            # Driver.run first moves to set-point 1 at the approach speed, from where the
            # axes are: the page says so until the first set-point is streamed
            slot.status = {"state": "approaching the first set-point", "k": 0, "n": n,
                           "positions": drv.positions().tolist()}

            def on_progress(k: int, n: int, pos: Any) -> None:
                slot.status = {"state": "running", "k": int(k), "n": int(n),
                               "positions": np.asarray(pos).tolist()}

            def work() -> dict[str, Any]:
                start = time.perf_counter()
                res = drv.run(sp, on_progress=on_progress)
                return {"state": _run_summary(robot, res, time.perf_counter() - start),
                        "positions": drv.positions().tolist()}

        def guarded() -> dict[str, Any]:
            try:
                return work()
            except Exception as exc:  # noqa: BLE001 - reported in the page
                try:
                    pos = drv.positions().tolist()
                except Exception:  # noqa: BLE001
                    pos = None
                return {"state": "aborted", "error": str(exc), "positions": pos}

        slot.start(guarded)
        return _driver_text(slot, slot.status)
