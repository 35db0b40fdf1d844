"""The Dash app: layout and callbacks (see ``docs/gui.md``).

Panels: design, move (FK sliders / IK fields, loads), ellipsoids, trajectory (built-in or
uploaded path, play / pause / scrub, time series, driver buttons: simulator or dryve D1
controllers with an uploaded hardware file), experiment (IMU
log vs model), workspace (saved NetCDF map), export. Every solve is warm-started from the
session's last valid solution; a failed solve or a bad file shows a message and leaves the
previous state on screen.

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
from pcmkit.rotations import (
    matrix_from_quaternion,
    matrix_from_rotation_vector,
    quaternion_from_matrix,
    rotation_vector_from_matrix,
)

from . import figures
from .state import display_scale, get_robot, load_uploaded_design, session, solve_lock

PATHS = {"line-x": "line along x", "line-y": "line along y", "line-z": "line along z",
         "circle": "circle (xy)"}
LOADS = ("fx", "fy", "fz", "mx", "my", "mz")
DRIVERS = {"sim": "simulator", "dryve": "dryve D1 (hardware)"}
GRAPH_STYLE = {"height": "560px", "width": "100%"}
PANEL = {"border": "1px solid #ddd", "borderRadius": "6px", "padding": "8px",
         "marginBottom": "8px"}


# ---------------------------------------------------------------------------------- helpers
def _msg(text: str, kind: str = "error") -> html.Div:
    colour = {"error": "#b00020", "ok": "#1b5e20", "warn": "#8a6d00"}[kind]
    return html.Div(text, className=f"msg-{kind}", style={"color": colour,
                                                          "whiteSpace": "pre-wrap"})


def _decode_upload(contents: str) -> str:
    """Text of a dcc.Upload's ``contents`` (data URL, base64)."""
    _, data = contents.split(",", 1)
    return base64.b64decode(data).decode("utf-8", errors="strict")


def _with_temp_file(name: str, data: bytes, read: Any) -> Any:
    """Call ``read(path)`` on a temporary file named like the upload (messages name it)."""
    safe = pathlib.Path(name or "upload").name or "upload"
    with tempfile.TemporaryDirectory(prefix="pcmkit-gui-") as d:
        path = pathlib.Path(d) / safe
        path.write_bytes(data)
        return read(path)


def _scales(robot: Any) -> list[tuple[float, str]]:
    return [display_scale(u) for u in robot.input_units]


def _readout(robot: Any, sol: Any) -> html.Table:
    sc = _scales(robot)
    inputs = ", ".join(f"{v * s:.2f} {u}" for v, (s, u) in zip(sol.inputs, sc, strict=True))
    rows = [
        ("status", "converged" if sol.converged else f"not converged: {sol.message}"),
        ("inputs", inputs),
        ("position (mm)", ", ".join(f"{v * 1000:.2f}" for v in sol.position)),
        ("quaternion e0..e3", ", ".join(f"{v:.5f}" for v in sol.quaternion)),
        ("parasitic angle", f"{math.degrees(sol.parasitic_angle):.3f} deg"),
        ("tilt", f"{math.degrees(sol.tilt):.3f} deg"),
        ("max strain", f"{100 * float(np.max(sol.max_strain)):.3f} %"),
    ]
    return html.Table([html.Tr([html.Th(k, style={"textAlign": "left", "paddingRight": "8px"}),
                                html.Td(v, id=f"readout-{i}")])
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
    for i, (act, v) in enumerate(zip(robot.design.actuators, values, strict=True)):
        s, u = display_scale(robot.input_units[i])
        lo, hi = act.limits[0] * s, act.limits[1] * s
        rows.append(html.Div([
            html.Label(f"{act.name} ({u})", style={"width": "110px", "display": "inline-block"}),
            html.Div(dcc.Slider(id={"type": "fk-slider", "index": i}, min=lo, max=hi,
                                value=round(v * s, 3), step=(hi - lo) / 1000,
                                updatemode="drag", marks=None, allow_direct_input=False),
                     style={"width": "55%", "display": "inline-block",
                            "verticalAlign": "middle"}),
            dcc.Input(id={"type": "fk-value", "index": i}, type="number", min=lo, max=hi,
                      value=round(v * s, 3), debounce=True, style={"width": "90px"}),
        ], style={"marginBottom": "4px"}))
    return rows


def _view_parts(robot: Any, sol: Any, force: Any, ell_opts: list[str]) -> tuple[Any, str]:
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
    traces = figures.solution_traces(robot, sol, force, None)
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
        return html.Div([
            dcc.Store(id="session", data=uuid.uuid4().hex),
            dcc.Store(id="design-store", data=default),
            dcc.Store(id="traj-store", data=None),
            html.H3("pcmkit: parallel continuum robots", style={"margin": "4px 0"}),
            html.Div([
                # ------------------------------------------------------------- left column
                html.Div([
                    html.Div([
                        html.B("Design "),
                        dcc.Dropdown(id="design-select", options=options, value=default,
                                     clearable=False, style={"width": "220px",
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
                            value="fk", inline=True),
                        html.Div(id="fk-controls"),
                        html.Div([html.Span("target (mm) "),
                                  *[dcc.Input(id=f"ik-{c}", type="number", debounce=True,
                                              placeholder=c, style={"width": "80px"})
                                    for c in "xyz"],
                                  html.Button("go", id="ik-go", n_clicks=0)],
                                 style={"marginTop": "4px"}),
                        html.Div([html.Span("rotation from home (deg, rotation vector) "),
                                  *[dcc.Input(id=f"ik-r{c}", type="number", debounce=True,
                                              value=0, placeholder=f"r{c}",
                                              style={"width": "70px"}) for c in "xyz"]],
                                 id="ik-rot-box", style={"display": "none"}),
                        html.Div(load_fields, style={"marginTop": "6px"}),
                        dcc.Checklist(id="ellipsoids", options=[
                            {"label": " translational ellipsoid", "value": "translational"},
                            {"label": " rotational ellipsoid", "value": "rotational"}],
                            value=[], inline=True, style={"marginTop": "6px"}),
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
                        dcc.Input(id="traj-rate", type="number", value=20, min=1, max=1000,
                                  style={"width": "60px"}),
                        html.Button("solve", id="traj-solve", n_clicks=0),
                        dcc.Upload(id="traj-upload", children=html.Button("upload path CSV"),
                                   style={"display": "inline-block", "marginLeft": "6px"}),
                        html.Div(id="traj-msg"),
                        html.Div([
                            html.Button("play", id="traj-play", n_clicks=0),
                            html.Div(dcc.Slider(id="traj-slider", min=0, max=0, step=1,
                                                value=0, updatemode="drag", marks=None,
                                                allow_direct_input=False),
                                     style={"width": "75%", "display": "inline-block",
                                            "verticalAlign": "middle"}),
                            html.Span(id="traj-time"),
                        ]),
                        dcc.Interval(id="traj-interval", interval=100, disabled=True),
                        html.Div([
                            html.B("Driver "),
                            dcc.RadioItems(id="drv-kind", options=[
                                {"label": f" {v}", "value": k} for k, v in DRIVERS.items()],
                                value="sim", inline=True,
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
                            dcc.Interval(id="drv-interval", interval=200, disabled=True),
                        ], style={"marginTop": "6px"}),
                        html.Button("set-points CSV", id="dl-traj-btn"),
                        dcc.Download(id="dl-traj"),
                    ], style=PANEL),
                ], style={"width": "44%", "display": "inline-block", "verticalAlign": "top",
                          "paddingRight": "8px"}),
                # ------------------------------------------------------------ right column
                html.Div([
                    dcc.Graph(id="view", style=GRAPH_STYLE, config={
                        "toImageButtonOptions": {"format": "png", "filename": "pcmkit"}}),
                ], style={"width": "54%", "display": "inline-block", "verticalAlign": "top"}),
            ]),
            dcc.Tabs(id="tabs", value="tab-traj", children=[
                dcc.Tab(label="trajectory plots", value="tab-traj", children=[
                    dcc.Graph(id="traj-plots", style={"height": "520px"})]),
                dcc.Tab(label="experiment (IMU)", value="tab-imu", children=[
                    html.Div([
                        dcc.Upload(id="imu-upload", children=html.Button("upload IMU log")),
                        html.Label(" offset (s) "),
                        dcc.Input(id="imu-offset", type="number", value=0,
                                  style={"width": "70px"}),
                        dcc.Checklist(id="imu-find", options=[
                            {"label": " search the offset", "value": "find"}],
                            value=["find"], inline=True),
                        html.Div(id="imu-msg"), html.Div(id="imu-table"),
                        dcc.Graph(id="imu-plot", style={"height": "480px"}),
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
                            html.Span(" (with the current load, in the background)"),
                        ], style={"marginTop": "4px"}),
                        dcc.Interval(id="ws-interval", interval=300, disabled=True),
                        html.Div(id="ws-msg"),
                        dcc.Graph(id="ws-plot", style={"height": "520px"}),
                    ])]),
            ]),
        ], style={"fontFamily": "sans-serif", "fontSize": "13px", "margin": "6px"})
    return layout


# -------------------------------------------------------------------------------- callbacks
def _register(app: dash.Dash) -> None:  # noqa: C901 - one place for the callbacks
    @app.callback(Output("design-store", "data"), Output("design-msg", "children"),
                  Output("design-select", "options"), Output("design-select", "value"),
                  Input("design-select", "value"), Input("design-upload", "contents"),
                  State("design-upload", "filename"), State("design-select", "options"),
                  prevent_initial_call=True)
    def choose_design(name, contents, filename, options):
        if ctx.triggered_id == "design-upload" and contents:
            try:
                text = _decode_upload(contents)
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

    @app.callback(Output("fk-controls", "children"), Output("ws-z", "value"),
                  Output("ik-rot-box", "style"),
                  Input("design-store", "data"), State("session", "data"))
    def build_controls(key, sid):
        robot, home = get_robot(key)
        s = session(sid)
        with s.lock:
            # the page's sliders start at the home inputs: so does the session
            s.design_key, s.last, s.figure_key = key, home, None
        z = home.position[2] * 1000
        planes = ", ".join(f"{v:.0f}" for v in (z - 20, z, z + 20))
        rot = {"marginTop": "4px"} if robot.design.principal == "pose" else {"display": "none"}
        return _fk_controls(robot, home.inputs), planes, rot

    @app.callback(
        Output("view", "figure"), Output("readout", "children"), Output("message", "children"),
        Output({"type": "fk-slider", "index": ALL}, "value"),
        Output({"type": "fk-value", "index": ALL}, "value"),
        Output("ik-x", "value"), Output("ik-y", "value"), Output("ik-z", "value"),
        Output("ik-rx", "value"), Output("ik-ry", "value"), Output("ik-rz", "value"),
        Input({"type": "fk-slider", "index": ALL}, "value"),
        Input({"type": "fk-value", "index": ALL}, "value"),
        Input("ik-x", "value"), Input("ik-y", "value"), Input("ik-z", "value"),
        Input("ik-go", "n_clicks"),
        *[Input(f"load-{n}", "value") for n in LOADS],
        Input("ellipsoids", "value"), Input("traj-slider", "value"),
        Input("traj-store", "data"),
        Input("ik-rx", "value"), Input("ik-ry", "value"), Input("ik-rz", "value"),
        State("session", "data"), State("design-store", "data"), State("mode", "value"))
    def update_view(*args):
        try:
            out = list(_update_view(*args))
        except Exception as exc:  # noqa: BLE001 - keep serving; the previous state stays
            out = [no_update, no_update, _msg(f"could not update the robot: {exc}"),
                   *(no_update,) * 8]
        for j in (3, 4):  # wildcard outputs want one value per component
            if out[j] is no_update:
                out[j] = [no_update] * len(ctx.outputs_list[j])
        return tuple(out)

    def _update_view(sliders, values, ix, iy, iz, _go, *rest):
        loads = rest[:6]
        ell_opts, k_traj, _traj_ver, rx, ry, rz, sid, key, mode = rest[6:]
        s = session(sid)
        trig = ctx.triggered_id
        trig_type = trig.get("type") if isinstance(trig, dict) else trig
        nothing = (no_update,) * 11
        if not sliders or key is None:
            return nothing
        robot, home = get_robot(key)
        with s.lock, solve_lock(robot):
            if s.design_key != key or s.last is None:
                s.design_key, s.last, s.figure_key = key, home, None
            sc = _scales(robot)
            if len(sliders) != robot.n_inputs:
                return nothing
            bad = [i for i, v in enumerate(loads) if v is None]
            if bad:
                return (*(no_update,) * 2, _msg(
                    f"load {LOADS[bad[0]].upper()}: enter a number"), *(no_update,) * 8)
            force, moment = np.array(loads[:3], float), np.array(loads[3:], float)
            out_sliders = out_values = out_ik = no_update
            target = None
            sol = None
            if trig_type == "traj-slider" and s.traj_key == key and s.traj_solutions:
                k = int(min(max(k_traj or 0, 0), len(s.traj_solutions) - 1))
                sol = s.traj_solutions[k]
                if sol is None:
                    return (*(no_update,) * 2, _msg(f"trajectory point {k} did not converge"),
                            *(no_update,) * 8)
                force = np.asarray(s.traj.force, float)
                out_sliders = out_values = [round(v * f, 3)
                                            for v, (f, _) in zip(sol.inputs, sc, strict=True)]
                out_ik = _ik_fields(robot, sol)
            elif trig_type == "ellipsoids" or trig_type == "traj-store":
                sol = s.last
            elif (trig_type in ("ik-x", "ik-y", "ik-z", "ik-go", "ik-rx", "ik-ry", "ik-rz")
                  or (mode == "ik" and trig_type in {f"load-{n}" for n in LOADS})):
                if None in (ix, iy, iz):
                    return (*(no_update,) * 2, _msg("IK target: enter x, y and z in mm"),
                            *(no_update,) * 8)
                target = np.array([ix, iy, iz], float) / 1000
                orientation = None
                if robot.design.principal == "pose":
                    rv = np.radians([v or 0.0 for v in (rx, ry, rz)])
                    orientation = quaternion_from_matrix(
                        matrix_from_rotation_vector(rv)
                        @ matrix_from_quaternion(robot.design.home_orientation))
                sol = robot.inverse(target, orientation=orientation, force=force,
                                    moment=moment, guess=s.last)
                if not sol.converged:
                    return (*(no_update,) * 2, _msg(
                        f"target {ix}, {iy}, {iz} mm not reached (solver: {sol.status}: "
                        f"{sol.message}); the previous pose is kept"), *(no_update,) * 8)
                problem = _limit_problem(robot, sol.inputs)
                if problem:
                    return (*(no_update,) * 2, _msg(
                        f"target {ix}, {iy}, {iz} mm is unreachable: {problem}; the previous "
                        "pose is kept"), *(no_update,) * 8)
                out_sliders = out_values = [round(v * f, 3)
                                            for v, (f, _) in zip(sol.inputs, sc, strict=True)]
            else:
                use = values if trig_type == "fk-value" else sliders
                for i, v in enumerate(use):
                    if v is None:
                        act = robot.design.actuators[i]
                        f, u = sc[i]
                        return (*(no_update,) * 2, _msg(
                            f"{act.name}: enter a number in [{act.limits[0] * f:.1f}, "
                            f"{act.limits[1] * f:.1f}] {u}"), *(no_update,) * 8)
                inputs = np.array([v / f for v, (f, _) in zip(use, sc, strict=True)])
                problem = _limit_problem(robot, inputs)
                if problem:
                    return (*(no_update,) * 2, _msg(problem), *(no_update,) * 8)
                sol = robot.forward(inputs, force=force, moment=moment, guess=s.last)
                if not sol.converged:
                    return (*(no_update,) * 2, _msg(
                        f"no equilibrium found for these inputs ({sol.status}: {sol.message});"
                        " the previous pose is kept"), *(no_update,) * 8)
                if trig_type == "fk-value":
                    out_sliders = list(use)
                elif trig_type == "fk-slider":
                    out_values = list(use)
                out_ik = _ik_fields(robot, sol)
            if trig_type != "traj-slider":
                s.last = sol
            traces, note = _view_parts(robot, sol, force, ell_opts or [])
            if target is not None:
                traces[figures.IDX["target"]] = {"x": [target[0]], "y": [target[1]],
                                                 "z": [target[2]]}
            if s.traj_key == key and s.traj is not None:
                p = np.asarray(s.traj.position)
                traces[figures.IDX["path"]] = {"x": p[:, 0].tolist(), "y": p[:, 1].tolist(),
                                               "z": p[:, 2].tolist()}
            if s.figure_key != key:
                fig = figures.robot_figure(robot, sol, home, force, revision=key)
                figures.apply_traces(fig, traces)
                s.figure_key = key
            else:
                fig = figures.apply_traces(dash.Patch(), traces)
            msg = _msg(note, "ok") if note else ""
            ik = out_ik if out_ik is not no_update else [no_update] * 6
            return (fig, _readout(robot, sol), msg, out_sliders, out_values, *ik)

    @app.callback(Output("dl-solution", "data"), Input("dl-solution-btn", "n_clicks"),
                  State("session", "data"), prevent_initial_call=True)
    def download_solution(_n, sid):
        s = session(sid)
        if s.last is None:
            return no_update
        return {"content": json.dumps(s.last.to_dict(), indent=1, default=float),
                "filename": "solution.json"}

    # ------------------------------------------------------------------------- trajectory
    @app.callback(
        Output("traj-store", "data"), Output("traj-msg", "children"),
        Output("traj-plots", "figure"), Output("traj-slider", "max"),
        Output("traj-slider", "value"),
        Input("traj-solve", "n_clicks"), Input("traj-upload", "contents"),
        State("traj-upload", "filename"), State("traj-source", "value"),
        State("traj-rate", "value"), *[State(f"load-{n}", "value") for n in LOADS],
        State("session", "data"), State("design-store", "data"), prevent_initial_call=True)
    def solve_traj(_n, contents, filename, source, rate, *rest):
        from pcmkit.analysis import circle, line, solve_trajectory, workspace_centre
        from pcmkit.io import read_path_csv

        loads, sid, key = rest[:6], rest[6], rest[7]
        fail = (no_update, no_update, no_update, no_update)
        if rate is None or not rate > 0:
            return no_update, _msg("rate: enter a positive number of Hz"), *fail[:3]
        if any(v is None for v in loads):
            return no_update, _msg("load: enter numbers"), *fail[:3]
        robot, _ = get_robot(key)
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
            return no_update, _msg(f"path not loaded:\n{exc}"), *fail[:3]
        try:
            with solve_lock(robot):
                traj = solve_trajectory(robot, path, force=loads[:3], moment=loads[3:],
                                        rate=rate, keep_solutions=True)
        except Exception as exc:  # noqa: BLE001 - e.g. a path for another design
            return no_update, _msg(f"trajectory not solved: {exc}"), *fail[:3]
        ok = np.asarray(traj.converged, bool)
        if not ok.any():
            why = traj.failures[0].reason if traj.failures else "no point converged"
            return no_update, _msg(f"trajectory not solved: {why}"), *fail[:3]
        s = session(sid)
        with s.lock:
            s.traj, s.traj_solutions, s.traj_key = traj, tuple(traj.solutions), key
        lines = [f"{label}: {traj.n_points} set-points at {rate:g} Hz, "
                 f"{traj.t[-1] - traj.t[0]:.2f} s, {int(ok.sum())} converged"]
        kind = "ok"
        for f in traj.failures[:3]:
            lines.append(f"failed at t = {f.t:.3f} s: {f.reason}")
            kind = "warn"
        for v in traj.violations[:4]:
            lines.append(str(v))
            kind = "warn"
        sc = _scales(robot)
        labels = [f"{a.name} ({u})" for a, (_, u) in zip(robot.design.actuators, sc,
                                                          strict=True)]
        fig = figures.timeseries_figure(traj, labels, [f for f, _ in sc])
        ver = uuid.uuid4().hex[:8]
        return ({"version": ver, "n": traj.n_points}, _msg("\n".join(lines), kind), fig,
                traj.n_points - 1, 0)

    @app.callback(Output("traj-plots", "figure", allow_duplicate=True),
                  Output("traj-time", "children"),
                  Input("traj-slider", "value"), State("session", "data"),
                  prevent_initial_call=True)
    def mark_instant(k, sid):
        s = session(sid)
        if s.traj is None or k is None:
            return no_update, no_update
        k = int(min(max(k, 0), s.traj.n_points - 1))
        t = float(s.traj.t[k])
        patch = dash.Patch()
        for i in range(3):
            patch["layout"]["shapes"][i]["x0"] = t
            patch["layout"]["shapes"][i]["x1"] = t
        return patch, f" t = {t:.2f} s"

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

    @app.callback(Output("dl-traj", "data"), Input("dl-traj-btn", "n_clicks"),
                  State("session", "data"), prevent_initial_call=True)
    def download_traj(_n, sid):
        s = session(sid)
        if s.traj is None:
            return no_update
        with tempfile.TemporaryDirectory() as d:
            p = pathlib.Path(d) / "setpoints.csv"
            s.traj.write_csv(p)
            return {"content": p.read_text(), "filename": "setpoints.csv"}

    # ----------------------------------------------------------------------------- driver
    @app.callback(Output("drv-hw-box", "style"), Input("drv-kind", "value"))
    def show_hardware_fields(kind):
        return {"marginTop": "4px"} if kind == "dryve" else {"display": "none"}

    @app.callback(Output("drv-hw-msg", "children"), Input("drv-hw-upload", "contents"),
                  State("drv-hw-upload", "filename"), State("session", "data"),
                  State("design-store", "data"), prevent_initial_call=True)
    def upload_hardware(contents, filename, sid, key):
        s = session(sid)
        name = filename or "hardware.toml"
        try:
            hw = _load_hardware(contents, name, key)
        except Exception as exc:  # noqa: BLE001 - HardwareError and friends, shown
            s.hardware, s.hardware_label = None, ""
            return _msg(f"hardware file not loaded:\n{exc}\nno hardware file in use")
        s.hardware, s.hardware_label = hw, name
        return _msg(_hardware_summary(hw, name, key), "ok")

    @app.callback(Output("drv-status", "children"), Output("drv-interval", "disabled"),
                  Input("drv-connect", "n_clicks"), Input("drv-home", "n_clicks"),
                  Input("drv-run", "n_clicks"), Input("drv-stop", "n_clicks"),
                  State("session", "data"), State("design-store", "data"),
                  State("drv-kind", "value"), State("drv-hosts", "value"),
                  prevent_initial_call=True)
    def driver_action(_c, _h, _r, _s, sid, key, kind, hosts):
        from pcmkit.drivers import SafetyError

        s = session(sid)
        action = ctx.triggered_id
        try:
            text = _driver_action(s, key, action, kind or "sim", hosts or "")
        except SafetyError as exc:  # the driver's own refusal: nothing was sent
            return (_msg(f"{action[4:]} refused: {exc}\nnothing was sent to the axes"),
                    no_update)
        except Exception as exc:  # noqa: BLE001 - shown in the page
            verb = "connect failed" if action == "drv-connect" else action[4:]
            return _msg(f"{verb}: {exc}"), no_update
        return text, False

    @app.callback(Output("drv-status", "children", allow_duplicate=True),
                  Output("drv-interval", "disabled", allow_duplicate=True),
                  Output("traj-slider", "value", allow_duplicate=True),
                  Input("drv-interval", "n_intervals"), State("session", "data"),
                  prevent_initial_call=True)
    def driver_poll(_n, sid):
        s = session(sid)
        st = dict(s.run_status)
        busy = s.run_thread is not None and s.run_thread.is_alive()
        k = st.get("k") if st.get("state") == "running" else no_update
        return _driver_text(s, st), not busy, k if k is not None else no_update

    # ------------------------------------------------------------------------- experiment
    @app.callback(Output("imu-msg", "children"), Output("imu-plot", "figure"),
                  Output("imu-table", "children"), Input("imu-upload", "contents"),
                  State("imu-upload", "filename"), State("imu-offset", "value"),
                  State("imu-find", "value"), State("session", "data"),
                  State("design-store", "data"), prevent_initial_call=True)
    def experiment(contents, filename, offset, find, sid, key):
        from pcmkit.analysis import compare_orientation
        from pcmkit.io import read_imu

        s = session(sid)
        if s.traj is None or s.traj_key != key:
            return _msg("solve or upload the trajectory of the experiment first"), *(
                no_update,) * 2
        robot, _ = get_robot(key)
        try:
            data = base64.b64decode(contents.split(",", 1)[1])
            log = _with_temp_file(filename, data, read_imu)
            with solve_lock(robot):
                cmp = compare_orientation(robot, s.traj, log, offset=float(offset or 0),
                                          find_offset=bool(find))
        except Exception as exc:  # noqa: BLE001
            return _msg(f"IMU log not compared:\n{exc}"), no_update, no_update
        head = html.Tr([html.Th(h) for h in ("signal", "mean", "mean |e|", "RMS", "max |e|")])
        rows = [head] + [html.Tr([html.Td(f"{name}")] + [
            html.Td(f"{getattr(st, a):.4g}") for a in ("mean", "mean_abs", "rms", "max_abs")])
            for name, st in cmp.summary.items()]
        how = (f"offset {cmp.offset:.3f} s ({cmp.offset_method}"
               + (f", correlation {cmp.correlation:.3f})" if cmp.correlation is not None
                  else ")"))
        return (_msg(f"{filename}: {len(cmp.t)} samples compared, {how}", "ok"),
                figures.comparison_figure(cmp), html.Table(rows, id="imu-errors"))

    # -------------------------------------------------------------------------- workspace
    @app.callback(Output("ws-msg", "children"), Output("ws-plot", "figure"),
                  Output("ws-interval", "disabled"),
                  Input("ws-upload", "contents"), Input("ws-threshold", "value"),
                  Input("ws-compute", "n_clicks"), Input("ws-interval", "n_intervals"),
                  State("ws-upload", "filename"), State("ws-z", "value"),
                  State("ws-step", "value"), State("ws-radius", "value"),
                  *[State(f"load-{n}", "value") for n in LOADS],
                  State("session", "data"), State("design-store", "data"),
                  prevent_initial_call=True)
    def workspace_view(contents, threshold, _compute, _tick, filename, zs, step, radius,
                       *rest):
        loads, sid, key = rest[:6], rest[6], rest[7]
        s = session(sid)
        trig = ctx.triggered_id
        try:
            from pcmkit.io.results import read_netcdf
        except Exception as exc:  # noqa: BLE001
            return _msg(f"workspace maps need the workspace extra (pip install "
                        f"'pcmkit[workspace]'): {exc}"), no_update, True
        if trig == "ws-upload" and contents:
            try:
                data = base64.b64decode(contents.split(",", 1)[1])
                ds = _with_temp_file(filename, data, lambda p: read_netcdf(p).load())
                _workspace_figure(ds, threshold or 10)  # checks the variables
            except Exception as exc:  # noqa: BLE001
                return _msg(f"workspace not shown:\n{exc}"), no_update, no_update
            s.ws, s.ws_label = ds, filename
        elif trig == "ws-compute":
            busy = s.ws_thread is not None and s.ws_thread.is_alive()
            if busy:
                return _msg("a workspace computation is running", "warn"), no_update, False
            try:
                z = [float(v) / 1000 for v in str(zs or "").replace(";", ",").split(",")
                     if v.strip()]
                if not z or step is None or radius is None or not step > 0:
                    raise ValueError("give plane heights (mm, comma-separated), a step and "
                                     "a radius (mm)")
                if any(v is None for v in loads):
                    raise ValueError("load: enter numbers")
                robot, _ = get_robot(key)
                _start_workspace(s, robot, z, step / 1000, radius / 1000, loads)
            except Exception as exc:  # noqa: BLE001
                return _msg(f"workspace not computed: {exc}"), no_update, no_update
            return _msg(f"computing {len(z)} plane(s)...", "warn"), no_update, False
        elif trig == "ws-interval":
            st = dict(s.ws_status)
            if st.get("state") == "running":
                return (_msg(f"computing: plane {st.get('done', 0)} of {st.get('total', '?')}",
                             "warn"), no_update, False)
            if st.get("state") == "failed":
                s.ws_status = {}
                return _msg(f"workspace not computed: {st.get('error')}"), no_update, True
            if st.get("state") != "done":
                return no_update, no_update, True
            s.ws_status = {}
        if s.ws is None:
            return no_update, no_update, no_update
        try:
            fig, text = _workspace_figure(s.ws, threshold or 10)
        except Exception as exc:  # noqa: BLE001
            return _msg(f"workspace not shown:\n{exc}"), no_update, no_update
        return _msg(f"{s.ws_label}: {text}", "ok"), fig, True


def _start_workspace(s: Any, robot: Any, z: list[float], step: float, radius: float,
                     loads: Any) -> None:
    from pcmkit.analysis.workspace import workspace

    s.ws_status = {"state": "running", "done": 0, "total": len(z)}

    def progress(done: int, total: int) -> None:
        s.ws_status = {"state": "running", "done": int(done), "total": int(total)}

    def work() -> None:
        try:
            with solve_lock(robot):
                ds = workspace(robot, z=z, step=step, force=loads[:3], moment=loads[3:],
                               max_radius=radius, jobs=1, progress=progress)
            s.ws, s.ws_label = ds, f"computed {robot.design.name}"
            s.ws_status = {"state": "done"}
        except Exception as exc:  # noqa: BLE001 - reported in the page
            s.ws_status = {"state": "failed", "error": str(exc)}

    s.ws_thread = threading.Thread(target=work, daemon=True, name="pcmkit-gui-workspace")
    s.ws_thread.start()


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
def _driver_text(s: Any, st: dict[str, Any]) -> Any:
    text = st.get("state", "")
    if "k" in st and "n" in st:
        text += f": set-point {st['k'] + 1} of {st['n']}"
    if st.get("positions") is not None:
        try:
            sc = _scales(get_robot(s.driver_key)[0]) if s.driver_key else None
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
    hw = loads_hardware(_decode_upload(contents), filename)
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


def _driver_action(s: Any, key: str, action: str, kind: str = "sim",
                   hosts: str = "") -> Any:
    from pcmkit.drivers import check_setpoints, setpoints_from_arrays

    robot, _ = get_robot(key)
    busy = s.run_thread is not None and s.run_thread.is_alive()
    if action == "drv-stop":
        if s.driver is not None:
            s.driver.stop()  # thread-safe: takes the driver's lock; a run aborts
        s.run_status["state"] = "stop requested" if busy else s.run_status.get("state")
        return _driver_text(s, s.run_status)
    if busy:
        raise RuntimeError("the driver is busy; press stop first")
    if action == "drv-connect":
        old, s.driver, s.driver_key = s.driver, None, None
        s.run_status = {"state": "disconnected"}
        if old is not None:
            try:
                old.disconnect()
            except Exception:  # noqa: BLE001
                pass
        drv, label = _open(s, robot, kind, hosts)
        s.driver, s.driver_key = drv, key
        s.run_status = {"state": f"connected ({label})",
                        "positions": drv.positions().tolist()}
        return _driver_text(s, s.run_status)
    if s.driver is None or s.driver_key != key:
        raise RuntimeError("connect first")
    drv = s.driver

    if action == "drv-home":
        def work() -> None:
            drv.home()
            s.run_status = {"state": "homed", "positions": drv.positions().tolist()}
        s.run_status = {"state": "homing"}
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
        s.run_status = {"state": "running", "k": 0, "n": n}

        def on_progress(k: int, n: int, pos: Any) -> None:
            s.run_status = {"state": "running", "k": int(k), "n": int(n),
                            "positions": np.asarray(pos).tolist()}

        def work() -> None:
            start = time.perf_counter()
            res = drv.run(sp, on_progress=on_progress)
            s.run_status = {"state": _run_summary(robot, res, time.perf_counter() - start),
                            "positions": drv.positions().tolist()}

    def guarded() -> None:
        try:
            work()
        except Exception as exc:  # noqa: BLE001 - reported in the page
            try:
                pos = drv.positions().tolist()
            except Exception:  # noqa: BLE001
                pos = None
            s.run_status = {"state": "aborted", "error": str(exc), "positions": pos}

    s.run_thread = threading.Thread(target=guarded, daemon=True, name="pcmkit-gui-driver")
    s.run_thread.start()
    return _driver_text(s, s.run_status)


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

