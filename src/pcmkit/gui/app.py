"""The Dash app: layout and callbacks (see ``docs/gui.md``).

Panels: design, move (FK sliders / IK fields, loads, reset to home), ellipsoids, trajectory
(built-in or uploaded path, play / pause / scrub, time series, driver buttons: simulator or
dryve D1 controllers with an uploaded hardware file), experiment (IMU log vs model),
workspace (saved NetCDF map, or computed in a child process), export. Every solve is
warm-started from the session's last valid solution and, if that fails, solved again from
the unloaded home pose; a failed solve or a bad file shows a message and leaves the previous
state on screen, with every field showing the pose on screen. Drivers belong to the server's
registry (:mod:`pcmkit.gui.state`), not to a page.

Examples
--------
>>> from pcmkit.gui.app import create_app
>>> app = create_app("keops-delta")
>>> type(app).__name__
'Dash'
"""

from __future__ import annotations

import base64
import dataclasses
import json
import math
import pathlib
import tempfile
import threading
import time
import uuid
from typing import Any

import dash
import numpy as np
from dash import ALL, Input, Output, State, ctx, dcc, html, no_update

import pcmkit
from pcmkit.errors import PcmkitError
from pcmkit.rotations import (
    matrix_from_quaternion,
    matrix_from_rotation_vector,
    quaternion_from_matrix,
    rotation_vector_from_matrix,
)

from . import figures
from .jobs import WorkspaceJob, running_jobs
from .limits import solution_flags
from .state import (
    display_scale,
    driver_slot,
    driver_slots,
    get_robot,
    job_robot,
    load_uploaded_design,
    session,
    solve_lock,
    stop_all,
)

PATHS = {"line-x": "line along x", "line-y": "line along y", "line-z": "line along z",
         "circle": "circle (xy)"}
LOADS = ("fx", "fy", "fz", "mx", "my", "mz")
IK_FIELDS = ("ik-x", "ik-y", "ik-z", "ik-rx", "ik-ry", "ik-rz")
DRIVERS = {"sim": "simulator", "dryve": "dryve D1 (hardware)"}
GRAPH_STYLE = {"height": "560px", "width": "100%"}
PANEL = {"border": "1px solid #ddd", "borderRadius": "6px", "padding": "8px",
         "marginBottom": "8px"}
RATE_RANGE = (1, 1000)  # Hz, the trajectory rate field's range
POLL_BUSY_MS, POLL_IDLE_MS = 250, 1000  # driver status polling while busy / idle


# ---------------------------------------------------------------------------------- helpers
def _msg(text: str, kind: str = "error") -> html.Div:
    colour = {"error": "#b00020", "ok": "#1b5e20", "warn": "#8a6d00"}[kind]
    return html.Div(text, className=f"msg-{kind}", style={"color": colour,
                                                          "whiteSpace": "pre-wrap",
                                                          "maxHeight": "240px",
                                                          "overflowY": "auto"})


def _decode_upload(contents: str, filename: str = "upload") -> str:
    """Text of a dcc.Upload's ``contents`` (data URL, base64); a binary file is an error
    naming the file, not a codec message."""
    _, data = contents.split(",", 1)
    raw = base64.b64decode(data)
    try:
        return raw.decode("utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{filename}: not a text file (byte {exc.start} is not UTF-8 text); "
                         "upload the TOML text file") from None


class UploadError(PcmkitError):
    """An uploaded file could not be read; the message names the file as uploaded."""


def _with_temp_file(name: str, data: bytes, read: Any) -> Any:
    """Call ``read(path)`` on a temporary file named like the upload; errors name the
    upload, never the server's temporary folder."""
    safe = pathlib.Path(name or "upload").name or "upload"
    with tempfile.TemporaryDirectory(prefix="pcmkit-gui-") as d:
        path = pathlib.Path(d) / safe
        path.write_bytes(data)
        try:
            return read(path)
        except Exception as exc:  # noqa: BLE001 - re-raised with the upload's name
            text = str(exc).replace(str(path), safe).replace(str(d) + "/", "")
            raise UploadError(text.replace(str(d), "")) from exc


def _scales(robot: Any) -> list[tuple[float, str]]:
    return [display_scale(u) for u in robot.input_units]


def _display_limits(robot: Any, i: int) -> tuple[float, float]:
    """Stroke of input i in page units, rounded so that e.g. -30 deg reads -30."""
    f, _ = display_scale(robot.input_units[i])
    lo, hi = robot.design.actuators[i].limits
    return round(lo * f, 6), round(hi * f, 6)


def _model_inputs(robot: Any, values: Any) -> np.ndarray:
    """Page values (mm, deg) to inputs (m, rad); a value at a displayed stroke end is put
    exactly on the end (the display rounds it)."""
    out = []
    for i, v in enumerate(values):
        f, _ = display_scale(robot.input_units[i])
        lo, hi = robot.design.actuators[i].limits
        x = float(v) / f
        tol = 1e-6 / f  # the display's rounding of the limits
        if lo - tol <= x < lo:
            x = lo
        elif hi < x <= hi + tol:
            x = hi
        out.append(x)
    return np.array(out)


def _page_values(robot: Any, inputs: Any) -> list[float]:
    """Inputs (m, rad) as slider / field values (mm, deg), within the displayed limits."""
    out = []
    for i, v in enumerate(inputs):
        f, _ = display_scale(robot.input_units[i])
        lo, hi = _display_limits(robot, i)
        out.append(min(max(round(float(v) * f, 3), lo), hi))
    return out


def _loads_of(sol: Any) -> list[float]:
    """The load of a solution as the six load fields (N, N m)."""
    out = []
    for v in (*sol.force, *sol.moment):
        x = round(float(v), 6)
        out.append(0 if x == 0 else (int(x) if x == int(x) else x))
    return out


def _readout(robot: Any, sol: Any, flags: list) -> html.Table:
    sc = _scales(robot)
    inputs = ", ".join(f"{v * s:.2f} {u}" for v, (s, u) in zip(sol.inputs, sc, strict=True))
    f, m = _loads_of(sol)[:3], _loads_of(sol)[3:]
    load = (f"F {', '.join(f'{v:g}' for v in f)} N; M {', '.join(f'{v:g}' for v in m)} N m")
    rows = [
        ("status", "converged" if sol.converged else f"not converged: {sol.message}"),
        ("inputs", inputs),
        ("position (mm)", ", ".join(f"{v * 1000:.2f}" for v in sol.position)),
        ("quaternion e0..e3", ", ".join(f"{v:.5f}" for v in sol.quaternion)),
        ("parasitic angle", f"{math.degrees(sol.parasitic_angle):.3f} deg"),
        ("tilt", f"{math.degrees(sol.tilt):.3f} deg"),
        ("max strain", f"{100 * float(np.max(sol.max_strain)):.3f} %"),
        ("load", load),
        ("limits", "; ".join(fl.text for fl in flags) if flags else "none reached"),
    ]
    warn = {fl.check for fl in flags}
    hot = {"inputs": "stroke_end" in warn, "parasitic angle": "parasitic" in warn,
           "max strain": "strain" in warn, "limits": bool(flags)}
    return html.Table([html.Tr([html.Th(k, style={"textAlign": "left", "paddingRight": "8px"}),
                                html.Td(v, id=f"readout-{i}",
                                        className="limit-flag" if hot.get(k) else "",
                                        style={"color": "#b00020", "fontWeight": "bold"}
                                        if hot.get(k) else {})])
                       for i, (k, v) in enumerate(rows)], id="readout-table")


def _ik_fields(robot: Any, sol: Any) -> list:
    """Values of the IK fields for a solution: x, y, z in mm; on pose designs also the
    rotation from the home orientation as a rotation vector in deg (else unchanged)."""
    out: list = [round(float(v) * 1000, 3) for v in sol.position]
    if robot.design.principal == "pose":
        r_home = matrix_from_quaternion(robot.design.home_orientation)
        rv = rotation_vector_from_matrix(np.asarray(sol.rotation_matrix) @ r_home.T)
        out += [round(float(v), 3) for v in np.degrees(rv)]
    else:
        out += [no_update] * 3
    return out


def _limit_problem(robot: Any, inputs: Any) -> str | None:
    sc = _scales(robot)
    for i, (act, v) in enumerate(zip(robot.design.actuators, inputs, strict=True)):
        lo, hi = act.limits
        if not (lo - 1e-9 <= v <= hi + 1e-9):
            s, u = sc[i]
            return (f"{act.name} would need {v * s:.1f} {u}, outside its stroke "
                    f"[{lo * s:.1f}, {hi * s:.1f}] {u}")
    return None


def _fk_controls(robot: Any, values: Any) -> list:
    rows = []
    for i, (act, v) in enumerate(zip(robot.design.actuators, _page_values(robot, values),
                                     strict=True)):
        _, u = display_scale(robot.input_units[i])
        lo, hi = _display_limits(robot, i)
        rows.append(html.Div([
            html.Label(f"{act.name} ({u})", style={"width": "110px", "display": "inline-block"}),
            html.Div(dcc.Slider(id={"type": "fk-slider", "index": i}, min=lo, max=hi,
                                value=v, step=(hi - lo) / 1000,
                                updatemode="drag", marks=None, allow_direct_input=False),
                     style={"width": "55%", "display": "inline-block",
                            "verticalAlign": "middle"}),
            dcc.Input(id={"type": "fk-value", "index": i}, type="number", min=lo, max=hi,
                      value=v, debounce=True, style={"width": "90px"}),
        ], style={"marginBottom": "4px"}))
    return rows


def _view_parts(robot: Any, sol: Any, force: Any, ell_opts: list[str],
                flags: list) -> tuple[Any, str]:
    ell = None
    note = ""
    if ell_opts:
        from pcmkit.analysis import motion_ellipsoids, sensitivities

        try:
            tr, rot = motion_ellipsoids(sensitivities(robot, sol))
            ell = (tr if "translational" in ell_opts else None,
                   rot if "rotational" in ell_opts else None)
            note = (f"ellipsoids: translational semi-axes "
                    f"{', '.join(f'{a:.3g}' for a in tr.semi_axes)} {tr.unit}; rotational "
                    f"{', '.join(f'{a:.3g}' for a in rot.semi_axes)} {rot.unit}")
        except Exception as exc:  # noqa: BLE001 - shown in the page
            note = f"ellipsoids not available here: {exc}"
    traces = figures.solution_traces(robot, sol, force, None, flags)
    if ell is not None:
        p = np.asarray(sol.position, dtype=float)
        for key, e, name in (("ellipsoid_t", ell[0], "translational"),
                             ("ellipsoid_r", ell[1], "rotational")):
            if e is not None:
                x, y, z, scale = figures.ellipsoid_surface(p, e)
                traces[figures.IDX[key]] = {
                    "x": x, "y": y, "z": z, "visible": True,
                    "name": f"{name} ellipsoid ({e.unit}, x{scale:.3g})"}
    return traces, note


def _solve_with_retry(solve: Any, warm: Any, accept: Any) -> tuple[Any, str]:
    """``solve(guess)`` warm from ``warm``; if that fails, once more from the unloaded home
    pose (``guess=None``: the solver continues from home in inputs and load), which finds
    the near branch where a warm start from a far-deflected pose cannot.

    Returns the solution (the warm one if both fail) and a note when the cold one was used.
    """
    sol = solve(warm)
    if accept(sol):
        return sol, ""
    cold = solve(None)
    if accept(cold):
        return cold, ("the warm start from the previous pose did not converge; solved again "
                      "from the home pose")
    return sol, ""


# ----------------------------------------------------------------------------------- layout
def _layout(default: str) -> Any:
    def layout() -> html.Div:
        designs = pcmkit.builtin_designs()
        options = [{"label": n, "value": n} for n in designs]
        if default not in designs:
            options.append({"label": pathlib.Path(default).name, "value": default})
        load_fields = []
        for name in LOADS:
            unit = "N" if name[0] == "f" else "N m"
            load_fields.append(html.Span([
                html.Label(f"{name.upper()} ({unit})", style={"marginRight": "3px"}),
                dcc.Input(id=f"load-{name}", type="number", value=0, debounce=True,
                          style={"width": "60px", "marginRight": "8px"})]))
        cfg = figures.GRAPH_CONFIG
        return html.Div([
            dcc.Store(id="session", data=uuid.uuid4().hex),
            dcc.Store(id="design-store", data=default),
            dcc.Store(id="traj-store", data=None),
            dcc.Store(id="drv-pose", data=None),
            dcc.Store(id="upload-reset", data=None),
            dcc.Store(id="drv-shown", data=None),  # what the driver status line shows
            html.Div([
                html.H3("pcmkit: parallel continuum robots",
                        style={"margin": "4px 12px 4px 0", "display": "inline-block"}),
                html.Button("stop all drivers", id="stop-all", n_clicks=0,
                            title="stop() every driver of this server (all pages, designs)",
                            style={"color": "white", "background": "#b00020",
                                   "fontWeight": "bold"}),
                html.Span(id="stop-all-msg", style={"marginLeft": "8px"}),
                html.Div(id="busy", style={"color": "#8a6d00", "fontWeight": "bold"}),
            ]),
            html.Div([
                # ------------------------------------------------------------- left column
                html.Div([
                    html.Div([
                        html.B("Design "),
                        dcc.Dropdown(id="design-select", options=options, value=default,
                                     clearable=False, persistence=True,
                                     persistence_type="session",  # a reload keeps it
                                     style={"width": "220px",
                                                             "display": "inline-block",
                                                             "verticalAlign": "middle"}),
                        dcc.Upload(id="design-upload", children=html.Button("upload TOML"),
                                   style={"display": "inline-block", "marginLeft": "6px"}),
                        html.Div(id="design-msg"),
                    ], style=PANEL),
                    html.Div([
                        html.B("Move "),
                        dcc.RadioItems(id="mode", options=[
                            {"label": " by actuators (FK)", "value": "fk"},
                            {"label": " to a platform position (IK)", "value": "ik"}],
                            value="fk", inline=True, style={"display": "inline-block"}),
                        html.Button("reset to home", id="home-reset", n_clicks=0,
                                    title="the unloaded home pose: home inputs, loads 0",
                                    style={"marginLeft": "10px"}),
                        html.Div(id="fk-controls"),
                        html.Div([html.Span("target (mm) "),
                                  *[dcc.Input(id=f"ik-{c}", type="number",
                                              placeholder=c, style={"width": "80px"})
                                    for c in "xyz"],
                                  html.Button("go", id="ik-go", n_clicks=0),
                                  html.Span(" (Enter or go)")],
                                 style={"marginTop": "4px"}),
                        html.Div([html.Span("rotation from home (deg, rotation vector) "),
                                  *[dcc.Input(id=f"ik-r{c}", type="number",
                                              value=0, placeholder=f"r{c}",
                                              style={"width": "70px"}) for c in "xyz"]],
                                 id="ik-rot-box", style={"display": "none"}),
                        html.Div(load_fields, style={"marginTop": "6px"}),
                        dcc.Checklist(id="ellipsoids", options=[
                            {"label": " translational ellipsoid", "value": "translational"},
                            {"label": " rotational ellipsoid", "value": "rotational"}],
                            value=[], inline=True, style={"marginTop": "6px"}),
                        html.Span(id="solve-busy", style={"color": "#8a6d00"}),
                        html.Div(id="message"),
                        html.Div(id="readout"),
                        html.Button("solution JSON", id="dl-solution-btn"),
                        dcc.Download(id="dl-solution"),
                    ], style=PANEL),
                    html.Div([
                        html.B("Trajectory "),
                        dcc.Dropdown(id="traj-source", options=[
                            {"label": v, "value": k} for k, v in PATHS.items()],
                            value="line-x", clearable=False,
                            style={"width": "170px", "display": "inline-block",
                                   "verticalAlign": "middle"}),
                        html.Label(" rate (Hz) "),
                        dcc.Input(id="traj-rate", type="number", value=20, min=RATE_RANGE[0],
                                  max=RATE_RANGE[1], style={"width": "60px"}),
                        html.Button("solve", id="traj-solve", n_clicks=0),
                        dcc.Upload(id="traj-upload", children=html.Button("upload path CSV"),
                                   style={"display": "inline-block", "marginLeft": "6px"}),
                        html.Span(id="traj-busy", style={"color": "#8a6d00",
                                                         "marginLeft": "6px"}),
                        html.Div(id="traj-msg"),
                        html.Div([
                            html.Button("play", id="traj-play", n_clicks=0,
                                        style={"width": "52px"}),
                            html.Div(dcc.Slider(id="traj-slider", min=0, max=0, step=1,
                                                value=0, updatemode="drag", marks=None,
                                                allow_direct_input=False),
                                     style={"width": "70%", "display": "inline-block",
                                            "verticalAlign": "middle",
                                            "marginLeft": "16px"}),
                            html.Span(id="traj-time"),
                        ]),
                        dcc.Interval(id="traj-interval", interval=100, disabled=True),
                        html.Div([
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
                        ], style={"marginTop": "6px"}),
                        html.Button("set-points CSV", id="dl-traj-btn"),
                        html.Div(id="dl-traj-msg"),
                        dcc.Download(id="dl-traj"),
                    ], style=PANEL),
                ], style={"width": "44%", "display": "inline-block", "verticalAlign": "top",
                          "paddingRight": "8px"}),
                # ------------------------------------------------------------ right column
                html.Div([
                    dcc.Graph(id="view", style=GRAPH_STYLE, config=cfg),
                ], style={"width": "54%", "display": "inline-block", "verticalAlign": "top"}),
            ]),
            dcc.Tabs(id="tabs", value="tab-traj", children=[
                dcc.Tab(label="trajectory plots", value="tab-traj", children=[
                    dcc.Graph(id="traj-plots", style={"height": "520px"}, config=cfg,
                              figure=figures.empty_figure(EMPTY["traj"]))]),
                dcc.Tab(label="experiment (IMU)", value="tab-imu", children=[
                    html.Div([
                        dcc.Upload(id="imu-upload", children=html.Button("upload IMU log")),
                        html.Label(" offset (s) "),
                        dcc.Input(id="imu-offset", type="number", value=0, debounce=True,
                                  style={"width": "70px"}),
                        dcc.Checklist(id="imu-find", options=[
                            {"label": " search the offset", "value": "find"}],
                            value=["find"], inline=True),
                        html.Div(id="imu-msg"), html.Div(id="imu-table"),
                        dcc.Graph(id="imu-plot", style={"height": "480px"}, config=cfg,
                                  figure=figures.empty_figure(EMPTY["imu"])),
                    ])]),
                dcc.Tab(label="workspace", value="tab-ws", children=[
                    html.Div([
                        dcc.Upload(id="ws-upload",
                                   children=html.Button("open workspace NetCDF")),
                        html.Label(" parasitic angle limit (deg) "),
                        html.Div(dcc.Slider(id="ws-threshold", min=1, max=20, step=0.5,
                                            value=10, marks={5: "5", 10: "10", 15: "15"},
                                            allow_direct_input=False),
                                 style={"width": "300px", "display": "inline-block",
                                        "verticalAlign": "middle"}),
                        html.Div([
                            html.Span("or compute planes z (mm) "),
                            dcc.Input(id="ws-z", type="text", value="",
                                      style={"width": "120px"}),
                            html.Span(" step (mm) "),
                            dcc.Input(id="ws-step", type="number", value=20, min=1, max=50,
                                      style={"width": "50px"}),
                            html.Span(" radius (mm) "),
                            dcc.Input(id="ws-radius", type="number", value=100, min=1,
                                      style={"width": "60px"}),
                            html.Button("compute", id="ws-compute", n_clicks=0),
                            html.Button("cancel", id="ws-cancel", n_clicks=0),
                            html.Span(" (with the current load, in a separate process)"),
                        ], style={"marginTop": "4px"}),
                        dcc.Interval(id="ws-interval", interval=300, disabled=True),
                        html.Div(id="ws-msg"),
                        dcc.Graph(id="ws-plot", style={"height": "520px"}, config=cfg,
                                  figure=figures.empty_figure(EMPTY["ws"])),
                    ])]),
            ]),
        ], style={"fontFamily": "sans-serif", "fontSize": "13px", "margin": "6px"})
    return layout


EMPTY = {"traj": "no trajectory: solve one or upload a path CSV",
         "imu": "no IMU log compared: upload one after solving the experiment's trajectory",
         "ws": "no workspace: open a NetCDF map or compute planes"}


# -------------------------------------------------------------------------------- callbacks
def _register(app: dash.Dash) -> None:  # noqa: C901 - one place for the callbacks
    @app.callback(Output("design-store", "data"), Output("design-msg", "children"),
                  Output("design-select", "options"), Output("design-select", "value"),
                  Input("design-select", "value"), Input("design-upload", "contents"),
                  State("design-upload", "filename"), State("design-select", "options"),
                  State("design-store", "data"))
    def choose_design(name, contents, filename, options, current):
        if ctx.triggered_id is None:
            # page load: the dropdown may hold the design of before a reload (persistence);
            # the store is always set, since the controls are built from it
            if name == current:
                return current, no_update, no_update, no_update
            try:
                robot, _ = get_robot(name)
            except Exception as exc:  # noqa: BLE001 - e.g. an upload the server forgot
                return current, _msg(f"design not loaded:\n{exc}"), no_update, current
            if name not in [o["value"] for o in options]:
                options = [*options, {"label": f"{robot.design.name} (uploaded)",
                                      "value": name}]
            return name, "", options, no_update
        if ctx.triggered_id == "design-upload" and contents:
            try:
                text = _decode_upload(contents, filename or "upload.toml")
                key = load_uploaded_design(text, filename or "upload.toml")
            except Exception as exc:  # noqa: BLE001 - DesignError and friends, shown
                return no_update, _msg(f"design not loaded:\n{exc}"), no_update, no_update
            opts = [o for o in options if o["value"] != key]
            opts.append({"label": f"{filename} (uploaded)", "value": key})
            return key, _msg(f"loaded {filename}", "ok"), opts, key
        try:
            get_robot(name)
        except Exception as exc:  # noqa: BLE001
            return no_update, _msg(f"design not loaded:\n{exc}"), no_update, no_update
        return name, "", no_update, no_update

    # a file input keeps its file: choosing the same file again would not fire, so every
    # upload empties the inputs once read
    app.clientside_callback(
        "function() { document.querySelectorAll('input[type=file]').forEach("
        "function(e) { e.value = ''; }); return window.dash_clientside.no_update; }",
        Output("upload-reset", "data"),
        *[Input(u, "contents") for u in ("design-upload", "traj-upload", "drv-hw-upload",
                                          "imu-upload", "ws-upload")],
        prevent_initial_call=True)

    @app.callback(Output("fk-controls", "children"), Output("ws-z", "value"),
                  Output("ik-rot-box", "style"),
                  Input("design-store", "data"), State("session", "data"),
                  prevent_initial_call=True)  # choose_design sets the store on page load
    def build_controls(key, sid):
        robot, home = get_robot(key)
        s = session(sid)
        with s.lock:
            # the page's sliders start at the home inputs: so does the session
            s.design_key, s.last, s.shown, s.figure_key = key, home, home, None
        z = home.position[2] * 1000
        planes = ", ".join(f"{v:.0f}" for v in (z - 20, z, z + 20))
        rot = {"marginTop": "4px"} if robot.design.principal == "pose" else {"display": "none"}
        return _fk_controls(robot, home.inputs), planes, rot

    @app.callback(Output("traj-store", "data", allow_duplicate=True),
                  Output("traj-msg", "children", allow_duplicate=True),
                  Output("traj-plots", "figure", allow_duplicate=True),
                  Output("traj-slider", "max", allow_duplicate=True),
                  Output("traj-slider", "value", allow_duplicate=True),
                  Output("traj-time", "children", allow_duplicate=True),
                  Output("imu-msg", "children", allow_duplicate=True),
                  Output("imu-plot", "figure", allow_duplicate=True),
                  Output("imu-table", "children", allow_duplicate=True),
                  Output("ws-msg", "children", allow_duplicate=True),
                  Output("ws-plot", "figure", allow_duplicate=True),
                  Output("dl-traj-msg", "children", allow_duplicate=True),
                  Input("design-select", "value"), State("session", "data"),
                  prevent_initial_call=True)  # not on page load: a reload has nothing to clear
    def clear_on_design_switch(_name, sid):
        # a trajectory, an IMU comparison and a workspace belong to one design
        s = session(sid)
        with s.lock:
            s.traj, s.traj_solutions, s.traj_key, s.traj_label = None, (), None, ""
            s.imu_log, s.imu_label = None, ""
            s.ws, s.ws_label = None, ""
            if s.ws_job is not None:
                s.ws_job.cancel()  # its map would be shown for the wrong design
                s.ws_job = None
        return (None, "", figures.empty_figure(EMPTY["traj"]), 0, 0, "", "",
                figures.empty_figure(EMPTY["imu"]), "", "", figures.empty_figure(EMPTY["ws"]),
                "")

    @app.callback(
        Output("view", "figure"), Output("readout", "children"), Output("message", "children"),
        Output({"type": "fk-slider", "index": ALL}, "value"),
        Output({"type": "fk-value", "index": ALL}, "value"),
        *[Output(f, "value") for f in IK_FIELDS],
        *[Output(f"load-{n}", "value") for n in LOADS],
        Input({"type": "fk-slider", "index": ALL}, "value"),
        Input({"type": "fk-value", "index": ALL}, "value"),
        Input("ik-go", "n_clicks"), *[Input(f, "n_submit") for f in IK_FIELDS],
        *[Input(f"load-{n}", "value") for n in LOADS],
        Input("ellipsoids", "value"), Input("traj-slider", "value"),
        Input("traj-store", "data"), Input("home-reset", "n_clicks"),
        Input("drv-pose", "data"),
        *[State(f, "value") for f in IK_FIELDS],
        State("session", "data"), State("design-store", "data"), State("mode", "value"),
        running=[(Output("solve-busy", "children"), "solving...", "")])
    def update_view(*args):
        try:
            out = list(_update_view(*args))
        except Exception as exc:  # noqa: BLE001 - keep serving; the previous state stays
            out = [no_update, no_update, _msg(f"could not update the robot: {exc}"),
                   *(no_update,) * 14]
        for j in (3, 4):  # wildcard outputs want one value per component
            if out[j] is no_update:
                out[j] = [no_update] * len(ctx.outputs_list[j])
        return tuple(out)

    def _fields(robot: Any, sol: Any, skip: str | None) -> tuple[Any, Any, list, list]:
        """The sliders, value fields, IK fields and load fields of a pose (the triggering
        control ``skip`` keeps what the user set: it is being dragged or typed)."""
        vals = _page_values(robot, sol.inputs)
        sliders = no_update if skip == "fk-slider" else vals
        values = no_update if skip == "fk-value" else vals
        loads = [no_update if skip == f"load-{n}" else v
                 for n, v in zip(LOADS, _loads_of(sol), strict=True)]
        return sliders, values, _ik_fields(robot, sol), loads

    def _update_view(sliders, values, _go, *rest):
        loads = rest[6:12]
        ell_opts, k_traj, _traj_ver, _reset, pose = rest[12:17]
        ik = rest[17:23]
        sid, key, mode = rest[23:26]
        s = session(sid)
        trig = ctx.triggered_id
        trig_type = trig.get("type") if isinstance(trig, dict) else trig
        nothing = (no_update,) * 17
        if not sliders or key is None:
            return nothing
        robot, home = get_robot(key)
        with s.lock, solve_lock(robot):
            notes = []
            if s.restored:
                s.restored = False
                s.figure_key = None
                notes.append("this page's state on the server had been forgotten (many "
                             "pages were opened since): it starts again from the home pose")
            if s.design_key != key or s.last is None:
                s.design_key, s.last, s.shown, s.figure_key = key, home, home, None
            if s.shown is None:
                s.shown = s.last
            if len(sliders) != robot.n_inputs:
                return nothing

            def keep(text: str) -> tuple:
                """The previous pose stays, and so do the fields that show it."""
                sl, va, ikf, lo = _fields(robot, s.shown, None)
                return (no_update, no_update, _msg(text), sl, va, *ikf, *lo)

            ik_trig = trig_type in ("ik-go", *IK_FIELDS) or (
                mode == "ik" and trig_type in {f"load-{n}" for n in LOADS})
            bad = [i for i, v in enumerate(loads) if v is None]
            if bad and trig_type not in ("home-reset", "traj-slider"):
                return (*(no_update,) * 2, _msg(
                    f"load {LOADS[bad[0]].upper()}: enter a number"), *(no_update,) * 14)
            force = np.array([v or 0 for v in loads[:3]], float)
            moment = np.array([v or 0 for v in loads[3:]], float)
            target = None
            skip = trig_type if trig_type in ("fk-slider", "fk-value", *(
                f"load-{n}" for n in LOADS)) else None
            keep_warm = True  # the pose becomes the warm start of the next solve
            if trig_type == "home-reset":
                sol = home
                skip = None
                notes.append("reset to the unloaded home pose")
            elif trig_type == "traj-slider":
                if s.traj_key != key or not s.traj_solutions:
                    return nothing
                k = int(min(max(k_traj or 0, 0), len(s.traj_solutions) - 1))
                sol = s.traj_solutions[k]
                if sol is None:
                    return keep(f"trajectory point {k} did not converge")
                keep_warm = False
            elif trig_type in ("ellipsoids", "traj-store"):
                sol = s.shown
                keep_warm = False
                skip = "all"
            elif trig_type == "drv-pose":
                if not pose or pose.get("key") != key or not pose.get("positions"):
                    return nothing
                inputs = np.array(pose["positions"], float)
                if len(inputs) != robot.n_inputs:
                    return nothing
                lo, hi = robot.input_limits.T
                inputs = np.clip(inputs, lo, hi)  # reported a hair past an end
                sol, note = _solve_with_retry(
                    lambda g: robot.forward(inputs, force=force, moment=moment, guess=g),
                    s.last, lambda x: x.converged)
                if not sol.converged:
                    return keep(f"no equilibrium found at the axes' reported positions "
                                f"({sol.status}: {sol.message}); the previous pose is kept")
                notes += [note, "showing the axes' reported positions"]
            elif ik_trig:
                if None in ik[:3]:
                    return keep("IK target: enter x, y and z in mm")
                ix, iy, iz = ik[:3]
                target = np.array([ix, iy, iz], float) / 1000
                orientation = None
                if robot.design.principal == "pose":
                    rv = np.radians([v or 0.0 for v in ik[3:]])
                    orientation = quaternion_from_matrix(
                        matrix_from_rotation_vector(rv)
                        @ matrix_from_quaternion(robot.design.home_orientation))
                sol, note = _solve_with_retry(
                    lambda g: robot.inverse(target, orientation=orientation, force=force,
                                            moment=moment, guess=g),
                    s.last, lambda x: x.converged and _limit_problem(robot, x.inputs) is None)
                if not sol.converged:
                    return keep(f"target {ix}, {iy}, {iz} mm not reached (solver: "
                                f"{sol.status}: {sol.message}); the previous pose is kept")
                problem = _limit_problem(robot, sol.inputs)
                if problem:
                    return keep(f"target {ix}, {iy}, {iz} mm is unreachable: {problem}; the "
                                "previous pose is kept")
                notes.append(note)
                skip = None
            else:
                use = values if trig_type == "fk-value" else sliders
                for i, v in enumerate(use):
                    if v is None:
                        act = robot.design.actuators[i]
                        lo, hi = _display_limits(robot, i)
                        return keep(f"{act.name}: enter a number in [{lo:g}, {hi:g}] "
                                    f"{_scales(robot)[i][1]}")
                inputs = _model_inputs(robot, use)
                problem = _limit_problem(robot, inputs)
                if problem:
                    return keep(problem)
                sol, note = _solve_with_retry(
                    lambda g: robot.forward(inputs, force=force, moment=moment, guess=g),
                    s.last, lambda x: x.converged)
                if not sol.converged:
                    return keep(f"no equilibrium found for these inputs ({sol.status}: "
                                f"{sol.message}), neither from the previous pose nor from "
                                "home; the previous pose is kept")
                notes.append(note)
            if keep_warm:
                s.last = sol
            s.shown = sol
            flags = solution_flags(robot, sol)
            traces, ell_note = _view_parts(robot, sol, sol.force, ell_opts or [], flags)
            notes.append(ell_note)
            if target is not None:
                traces[figures.IDX["target"]] = {"x": [target[0]], "y": [target[1]],
                                                 "z": [target[2]]}
            elif skip != "all":  # a pose not from an IK target: the old marker goes
                traces[figures.IDX["target"]] = {"x": [], "y": [], "z": []}
            if s.traj_key == key and s.traj is not None:
                p = np.asarray(s.traj.position)
                traces[figures.IDX["path"]] = {"x": p[:, 0].tolist(), "y": p[:, 1].tolist(),
                                               "z": p[:, 2].tolist()}
            else:
                traces[figures.IDX["path"]] = {"x": [], "y": [], "z": []}
            if s.figure_key != key:
                fig = figures.robot_figure(robot, sol, home, sol.force, revision=key)
                figures.apply_traces(fig, traces)
                s.figure_key = key
            else:
                fig = figures.apply_traces(dash.Patch(), traces)
            text = "\n".join(n for n in notes if n)
            msg = _msg(text, "warn" if flags else "ok") if text else ""
            if skip == "all":
                fields = (no_update, no_update, [no_update] * 6, [no_update] * 6)
            else:
                fields = _fields(robot, sol, skip)
            return (fig, _readout(robot, sol, flags), msg, fields[0], fields[1], *fields[2],
                    *fields[3])

    @app.callback(Output("dl-solution", "data"), Input("dl-solution-btn", "n_clicks"),
                  State("session", "data"), prevent_initial_call=True)
    def download_solution(_n, sid):
        s = session(sid)
        sol = s.shown if s.shown is not None else s.last
        if sol is None:
            return no_update
        return {"content": json.dumps(sol.to_dict(), indent=1, default=float),
                "filename": "solution.json"}

    # ------------------------------------------------------------------------- trajectory
    @app.callback(
        Output("traj-store", "data"), Output("traj-msg", "children"),
        Output("traj-plots", "figure"), Output("traj-slider", "max"),
        Output("traj-slider", "value"), Output("traj-upload", "contents"),
        Input("traj-solve", "n_clicks"), Input("traj-upload", "contents"),
        State("traj-upload", "filename"), State("traj-source", "value"),
        State("traj-rate", "value"), *[State(f"load-{n}", "value") for n in LOADS],
        State("session", "data"), State("design-store", "data"), prevent_initial_call=True,
        running=[(Output("traj-solve", "disabled"), True, False),
                 (Output("traj-busy", "children"), "solving the trajectory...", "")])
    def solve_traj(_n, contents, filename, source, rate, *rest):
        from pcmkit.analysis import circle, line, solve_trajectory, workspace_centre
        from pcmkit.io import read_path_csv

        loads, sid, key = rest[:6], rest[6], rest[7]
        fail = (no_update,) * 3 + (None,)  # the upload is cleared: the same file can come again
        if ctx.triggered_id == "traj-upload" and not contents:
            return (no_update,) * 6
        if rate is None or not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
            return no_update, _msg(f"rate: enter a number of Hz from {RATE_RANGE[0]} to "
                                   f"{RATE_RANGE[1]}"), *fail
        if any(v is None for v in loads):
            return no_update, _msg("load: enter numbers"), *fail
        robot, lock = job_robot(key)
        try:
            if ctx.triggered_id == "traj-upload":
                data = base64.b64decode(contents.split(",", 1)[1])
                path = _with_temp_file(filename, data, lambda p: read_path_csv(
                    p, input_units=robot.input_units, principal=robot.design.principal))
                label = filename
            else:
                c = workspace_centre(robot)
                path = (circle(c, radius=0.02) if source == "circle"
                        else line(c, source[-1], amplitude=0.02))
                label = PATHS[source]
        except Exception as exc:  # noqa: BLE001 - FileFormatError etc., shown
            return no_update, _msg(f"path not loaded:\n{exc}"), *fail
        try:
            with lock:  # the job robot: the page's interactive solves do not wait for this
                traj = solve_trajectory(robot, path, force=loads[:3], moment=loads[3:],
                                        rate=rate, keep_solutions=True)
        except Exception as exc:  # noqa: BLE001 - e.g. a path for another design
            return no_update, _msg(f"trajectory not solved: {exc}"), *fail
        s = session(sid)
        lines, kind = _traj_report(label, traj, rate)
        if traj.failures:
            old = (f"the previous trajectory ({s.traj_label}) is kept"
                   if s.traj is not None and s.traj_key == key else "no trajectory in use")
            lines.append(f"not used: {old}")
            return no_update, _msg("\n".join(lines), kind), *fail
        with s.lock:
            s.traj, s.traj_solutions, s.traj_key = traj, tuple(traj.solutions), key
            s.traj_label = label
        sc = _scales(robot)
        labels = [f"{a.name} ({u})" for a, (_, u) in zip(robot.design.actuators, sc,
                                                          strict=True)]
        fig = figures.timeseries_figure(traj, labels, [f for f, _ in sc])
        ver = uuid.uuid4().hex[:8]
        return ({"version": ver, "n": traj.n_points}, _msg("\n".join(lines), kind), fig,
                traj.n_points - 1, 0, None)

    @app.callback(Output("traj-plots", "figure", allow_duplicate=True),
                  Output("traj-time", "children"),
                  Input("traj-slider", "value"), State("session", "data"),
                  prevent_initial_call=True)
    def mark_instant(k, sid):
        s = session(sid)
        if s.traj is None or k is None:
            return no_update, no_update
        return _time_marker(s.traj, k)

    @app.callback(Output("traj-interval", "disabled"), Output("traj-play", "children"),
                  Input("traj-play", "n_clicks"), State("traj-interval", "disabled"),
                  prevent_initial_call=True)
    def play_pause(_n, disabled):
        return (False, "pause") if disabled else (True, "play")

    @app.callback(Output("traj-slider", "value", allow_duplicate=True),
                  Output("traj-interval", "disabled", allow_duplicate=True),
                  Output("traj-play", "children", allow_duplicate=True),
                  Input("traj-interval", "n_intervals"), State("traj-slider", "value"),
                  State("traj-slider", "max"), State("traj-rate", "value"),
                  prevent_initial_call=True)
    def advance(_n, k, kmax, rate):
        if not kmax:
            return no_update, True, "play"
        step = max(1, round((rate or 10) * 0.1))
        k = (k or 0) + step
        if k >= kmax:
            return kmax, True, "play"
        return k, no_update, no_update

    @app.callback(Output("dl-traj", "data"), Output("dl-traj-msg", "children"),
                  Input("dl-traj-btn", "n_clicks"), State("session", "data"),
                  State("design-store", "data"), prevent_initial_call=True)
    def download_traj(_n, sid, key):
        s = session(sid)
        if s.traj is None or s.traj_key != key:
            return no_update, _msg("no set-points to download: solve a trajectory (or "
                                   "upload a path) for this design first")
        try:
            with tempfile.TemporaryDirectory() as d:
                p = pathlib.Path(d) / "setpoints.csv"
                s.traj.write_csv(p)
                content = p.read_text()
        except Exception as exc:  # noqa: BLE001 - shown, never a bare server error
            return no_update, _msg(f"set-points not written: {exc}")
        text = f"setpoints.csv: {s.traj.n_points} set-points of {s.traj_label}"
        motion = [v for v in s.traj.violations if v.check in ("stroke", "speed",
                                                                "acceleration")]
        if motion:
            return ({"content": content, "filename": "setpoints.csv"},
                    _msg(f"{text}; a run of them will be refused: {motion[0]}"
                         + (f" (and {len(motion) - 1} more)" if len(motion) > 1 else ""),
                         "warn"))
        return {"content": content, "filename": "setpoints.csv"}, _msg(text, "ok")

    # ----------------------------------------------------------------------------- driver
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
            return _msg(f"hardware file not loaded:\n{exc}\nno hardware file in use"), None
        s.hardware, s.hardware_label = hw, name
        return _msg(_hardware_summary(hw, name, key), "ok"), None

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
        return _msg(error), POLL_BUSY_MS, _shown_key(slot, slot.status, s.drv_note)

    @app.callback(Output("stop-all-msg", "children"), Input("stop-all", "n_clicks"),
                  prevent_initial_call=True)
    def stop_all_drivers(_n):
        done = stop_all()
        return (_msg("; ".join(done), "warn") if done
                else _msg("no driver is connected on this server", "ok"))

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
            marker = _time_marker(s.traj, st["k"])
        busy = _busy_text()
        interval = POLL_BUSY_MS if busy else POLL_IDLE_MS
        note = s.drv_note
        if note is not None and (note["slot"] != [slot.design_key, slot.kind]
                                 or note["version"] != slot.version):
            note = None  # the driver moved on: its status replaces the old message
        shown = _shown_key(slot, st, note)
        if shown == shown_before:
            return no_update, interval, no_update, new_pose, *marker, busy
        text = _msg(note["text"]) if note is not None else _driver_text(slot, st)
        return text, interval, shown, new_pose, *marker, busy

    # ------------------------------------------------------------------------- experiment
    @app.callback(Output("imu-msg", "children"), Output("imu-plot", "figure"),
                  Output("imu-table", "children"), Output("imu-upload", "contents"),
                  Input("imu-upload", "contents"), Input("imu-offset", "value"),
                  Input("imu-find", "value"),
                  State("imu-upload", "filename"), State("session", "data"),
                  State("design-store", "data"), prevent_initial_call=True)
    def experiment(contents, offset, find, filename, sid, key):
        from pcmkit.analysis import compare_orientation
        from pcmkit.io import read_imu

        s = session(sid)
        trig = ctx.triggered_id
        if trig == "imu-upload":
            if not contents:
                return (no_update,) * 4
            if s.traj is None or s.traj_key != key:
                return (_msg("solve or upload the trajectory of the experiment first"),
                        no_update, no_update, None)
            try:
                data = base64.b64decode(contents.split(",", 1)[1])
                log = _with_temp_file(filename, data, read_imu)
            except Exception as exc:  # noqa: BLE001
                return _msg(f"IMU log not compared:\n{exc}"), no_update, no_update, None
            s.imu_log, s.imu_label = log, filename
        elif s.imu_log is None:
            return (no_update,) * 4  # an offset change before any log: nothing to compare
        if s.traj is None or s.traj_key != key:
            return (_msg("solve or upload the trajectory of the experiment first"),
                    no_update, no_update, None)
        if offset is None and not find:
            return _msg("offset: enter a number of seconds"), no_update, no_update, None
        robot, lock = job_robot(key)
        try:
            with lock:
                cmp = compare_orientation(robot, s.traj, s.imu_log, offset=float(offset or 0),
                                          find_offset=bool(find))
        except Exception as exc:  # noqa: BLE001
            return (_msg(f"IMU log {s.imu_label} not compared:\n{exc}"), no_update,
                    no_update, None)
        head = html.Tr([html.Th(h) for h in ("signal", "mean", "mean |e|", "RMS", "max |e|")])
        rows = [head] + [html.Tr([html.Td(f"{name}")] + [
            html.Td(f"{getattr(st, a):.4g}") for a in ("mean", "mean_abs", "rms", "max_abs")])
            for name, st in cmp.summary.items()]
        how = (f"offset {cmp.offset:.3f} s ({cmp.offset_method}"
               + (f", correlation {cmp.correlation:.3f})" if cmp.correlation is not None
                  else ")"))
        return (_msg(f"{s.imu_label}: {len(cmp.t)} samples compared, {how}", "ok"),
                figures.comparison_figure(cmp), html.Table(rows, id="imu-errors"), None)

    # -------------------------------------------------------------------------- workspace
    @app.callback(Output("ws-msg", "children"), Output("ws-plot", "figure"),
                  Output("ws-interval", "disabled"), Output("ws-upload", "contents"),
                  Input("ws-upload", "contents"), Input("ws-threshold", "value"),
                  Input("ws-compute", "n_clicks"), Input("ws-interval", "n_intervals"),
                  State("ws-upload", "filename"), State("ws-z", "value"),
                  State("ws-step", "value"), State("ws-radius", "value"),
                  *[State(f"load-{n}", "value") for n in LOADS],
                  State("session", "data"), State("design-store", "data"),
                  prevent_initial_call=True)
    def workspace_view(contents, threshold, _compute, _tick, filename, zs, step,
                       radius, *rest):
        out = _workspace_view(contents, threshold, filename, zs, step, radius, *rest)
        return (*out, None if ctx.triggered_id == "ws-upload" else no_update)

    # its own callback: a poll of workspace_view must not supersede (and drop) the cancel
    @app.callback(Output("ws-msg", "children", allow_duplicate=True),
                  Input("ws-cancel", "n_clicks"), State("session", "data"),
                  prevent_initial_call=True)
    def workspace_cancel(_n, sid):
        job = session(sid).ws_job
        if job is None or not job.cancel():
            return _msg("no workspace computation is running", "ok")
        return _msg(_cancelled_text(job), "warn")

    def _workspace_view(contents, threshold, filename, zs, step, radius, *rest):
        loads, sid, key = rest[:6], rest[6], rest[7]
        s = session(sid)
        trig = ctx.triggered_id
        try:
            from pcmkit.io.results import read_netcdf
        except Exception as exc:  # noqa: BLE001
            return _msg(f"workspace maps need the workspace extra (pip install "
                        f"'pcmkit[workspace]'): {exc}"), no_update, True
        job = s.ws_job
        if trig == "ws-upload":
            if not contents:
                return no_update, no_update, no_update
            try:
                data = base64.b64decode(contents.split(",", 1)[1])
                ds = _with_temp_file(filename, data, lambda p: read_netcdf(p).load())
                _workspace_figure(ds, threshold or 10)  # checks the variables
            except Exception as exc:  # noqa: BLE001
                return _msg(f"workspace not shown:\n{exc}"), no_update, no_update
            s.ws, s.ws_label = ds, filename
        elif trig == "ws-compute":
            if job is not None and job.running:
                return _msg("a workspace computation is running (cancel it first)",
                            "warn"), no_update, False
            try:
                z = [float(v) / 1000 for v in str(zs or "").replace(";", ",").split(",")
                     if v.strip()]
                if not z or step is None or radius is None or not step > 0:
                    raise ValueError("give plane heights (mm, comma-separated), a step and "
                                     "a radius (mm)")
                if any(v is None for v in loads):
                    raise ValueError("load: enter numbers")
                robot, _ = get_robot(key)
                s.ws_job = WorkspaceJob(robot.design, robot.design.name, z=z,
                                        step=step / 1000, force=list(loads[:3]),
                                        moment=list(loads[3:]), max_radius=radius / 1000)
            except Exception as exc:  # noqa: BLE001
                return _msg(f"workspace not computed: {exc}"), no_update, no_update
            return _msg(f"computing {len(z)} plane(s)...", "warn"), no_update, False
        elif trig == "ws-interval":
            if job is None:
                return no_update, no_update, True
            st = dict(job.status)
            if job.running:
                return (_msg(f"computing {job.label}: plane {st.get('done', 0)} of "
                             f"{st.get('total', '?')} done (in a separate process: the "
                             "page's solves do not wait; cancel stops it)", "warn"),
                        no_update, False)
            if st.get("state") == "failed":
                s.ws_job = None
                return _msg(f"workspace not computed: {st.get('error')}"), no_update, True
            if st.get("state") == "cancelled":
                s.ws_job = None
                return _msg(_cancelled_text(job), "warn"), no_update, True
            if st.get("state") != "done":
                return no_update, no_update, True
            s.ws, s.ws_label, s.ws_job = job.result, f"computed {job.label}", None
        if s.ws is None:
            return no_update, no_update, no_update
        try:
            fig, text = _workspace_figure(s.ws, threshold or 10)
        except Exception as exc:  # noqa: BLE001
            return _msg(f"workspace not shown:\n{exc}"), no_update, no_update
        return _msg(f"{s.ws_label}: {text}", "ok"), fig, True


def _cancelled_text(job: Any) -> str:
    st = job.status
    return (f"workspace computation of {job.label} cancelled ({st.get('done', 0)} of "
            f"{st.get('total', '?')} planes were done)")


def _traj_report(label: str, traj: Any, rate: float) -> tuple[list[str], str]:
    """Lines of the trajectory message: the summary, every failed point (time, reason) and
    every limit violation; and the message kind."""
    ok = np.asarray(traj.converged, bool)
    n = traj.n_points
    lines = [f"{label}: {n} set-points at {rate:g} Hz, {traj.t[-1] - traj.t[0]:.2f} s, "
             f"{int(ok.sum())} converged"]
    kind = "ok"
    if traj.failures:
        lines[0] += f", {n - int(ok.sum())} did not"
        lines += [f"failed at {f}" for f in traj.failures]
        kind = "error" if not ok.any() else "warn"
    if traj.violations:
        lines.append(f"{len(traj.violations)} limit violation(s):")
        lines += [str(v) for v in traj.violations]
        kind = "error" if kind == "error" else "warn"
    return lines, kind


def _time_marker(traj: Any, k: int) -> tuple[Any, str]:
    """The instant marker of the trajectory plots and the time text at set-point k."""
    k = int(min(max(k, 0), traj.n_points - 1))
    t = float(traj.t[k])
    patch = dash.Patch()
    for i in range(3):
        patch["layout"]["shapes"][i]["x0"] = t
        patch["layout"]["shapes"][i]["x1"] = t
    return patch, f" t = {t:.2f} s"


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


def _workspace_figure(ds: Any, threshold: float) -> tuple[Any, str]:
    import plotly.graph_objects as go

    ds = ds.load()
    if "load_case" in ds.dims:
        ds = ds.isel(load_case=0)
    reach = np.asarray(ds["reachable"].values, bool)
    ang = np.degrees(np.asarray(ds["parasitic_angle"].values, float))
    dims = ds["reachable"].dims
    grids = np.meshgrid(*[np.asarray(ds[d].values, float) for d in dims], indexing="ij")
    coords = {d: g[reach] for d, g in zip(dims, grids, strict=True)}
    a = ang[reach]
    inside = a <= threshold
    fig = go.Figure()
    for mask, name, colour in ((inside, f"parasitic <= {threshold:g} deg", None),
                               (~inside, f"parasitic > {threshold:g} deg", "#cccccc")):
        marker = {"size": 3}
        if colour is None:
            marker.update(color=a[mask], colorscale="Viridis", cmin=0, cmax=threshold,
                          colorbar={"title": {"text": "deg"}})
        else:
            marker.update(color=colour, opacity=0.3)
        fig.add_scatter3d(x=coords["x"][mask], y=coords["y"][mask], z=coords["z"][mask],
                          mode="markers", marker=marker, name=name)
    down = str(ds.attrs.get("frame", "z down")).startswith("z down")
    zaxis: dict[str, Any] = {"title": {"text": "z (m, pointing down)" if down else "z (m)"}}
    if down:
        zaxis["autorange"] = "reversed"
    fig.update_layout(uirevision="ws", scene={
        "aspectmode": "data", "xaxis": {"title": {"text": "x (m)"}},
        "yaxis": {"title": {"text": "y (m)"}}, "zaxis": zaxis},
        margin={"l": 0, "r": 0, "t": 20, "b": 0})
    return fig, (f"{int(reach.sum())} reachable points, {int(inside.sum())} within "
                 f"{threshold:g} deg of parasitic rotation")


# ------------------------------------------------------------------------------- driver ops
def _driver_text(slot: Any, st: dict[str, Any]) -> Any:
    text = st.get("state", "")
    if "k" in st and "n" in st:
        text += f": set-point {st['k'] + 1} of {st['n']}"
    if st.get("positions") is not None:
        try:
            sc = _scales(get_robot(slot.design_key)[0])
        except Exception:  # noqa: BLE001 - the design left the cache: raw values
            sc = None
        if sc is not None and len(sc) == len(st["positions"]):
            text += " | positions " + ", ".join(
                f"{v * f:.2f} {u}" for v, (f, u) in zip(st["positions"], sc, strict=True))
        else:
            text += " | positions " + ", ".join(f"{v:.4g}" for v in st["positions"])
    if st.get("error"):
        return _msg(f"{text}\n{st['error']}")
    return html.Span(text)


def _load_hardware(contents: str, filename: str, key: str) -> Any:
    """Validate an uploaded hardware TOML against the current design (raises with the
    file, field and problem)."""
    from pcmkit.drivers import axis_limits
    from pcmkit.hardware import loads_hardware

    robot, _ = get_robot(key)
    hw = loads_hardware(_decode_upload(contents, filename), filename)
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
    for i, (f, u) in enumerate(_scales(robot)):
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
        busy = slot.busy
        if action == "drv-stop":
            if slot.driver is not None:
                slot.driver.stop()  # thread-safe: takes the driver's lock; a run aborts
            if busy:
                slot.status = {**slot.status, "state": "stop requested"}
            return _driver_text(slot, slot.status)
        if busy:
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
            def work() -> None:
                drv.home()
                slot.status = {"state": "homed", "positions": drv.positions().tolist()}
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

            def work() -> None:
                start = time.perf_counter()
                res = drv.run(sp, on_progress=on_progress)
                slot.status = {"state": _run_summary(robot, res, time.perf_counter() - start),
                               "positions": drv.positions().tolist()}

        def guarded() -> None:
            try:
                work()
            except Exception as exc:  # noqa: BLE001 - reported in the page
                try:
                    pos = drv.positions().tolist()
                except Exception:  # noqa: BLE001
                    pos = None
                slot.status = {"state": "aborted", "error": str(exc), "positions": pos}

        slot.thread = threading.Thread(target=guarded, daemon=True, name="pcmkit-gui-driver")
        slot.thread.start()
        return _driver_text(slot, slot.status)


# -------------------------------------------------------------------------------- entry points
def create_app(design: str | None = None) -> dash.Dash:
    """Build the Dash app.

    Parameters
    ----------
    design : str, optional
        A built-in design name or a TOML design file path shown first (default
        ``"keops-delta"``). It is loaded (and its home pose solved) here, so a bad design
        fails at start-up.

    Returns
    -------
    dash.Dash

    Examples
    --------
    >>> app = create_app()
    >>> app.title
    'pcmkit'
    """
    default = str(design or "keops-delta")
    get_robot(default)
    app = dash.Dash(__name__, title="pcmkit", suppress_callback_exceptions=True,
                    update_title=None)
    app.layout = _layout(default)
    _register(app)
    return app


def run(design: str | None = None, host: str = "127.0.0.1", port: int = 8050,
        debug: bool = False) -> None:
    """Serve the GUI at ``http://host:port`` until interrupted (threaded Flask server)."""
    app = create_app(design)
    app.run(host=host, port=port, debug=debug, threaded=True)

