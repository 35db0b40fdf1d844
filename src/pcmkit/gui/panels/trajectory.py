"""The trajectory panel: solve a built-in or uploaded path, play it, download its set-points.

The driver box sits inside this panel (it runs the trajectory) but has its own module,
:mod:`pcmkit.gui.panels.driver`. The time series are in the "trajectory plots" tab.

Examples
--------
>>> from pcmkit.gui.panels.trajectory import PATHS
>>> PATHS["circle"]
'circle (xy)'
"""

from __future__ import annotations

import base64
import pathlib
import tempfile
import uuid
from typing import Any

import dash
import numpy as np
from dash import Input, Output, State, ctx, dcc, html, no_update

from .. import figures
from ..state import job_robot, session
from .common import EMPTY, LOADS, PANEL, input_scales, msg_box, with_temp_file

__all__ = ["PATHS", "RATE_RANGE", "plots_tab", "register_trajectory_callbacks", "time_marker",
           "trajectory_panel"]

PATHS = {"line-x": "line along x", "line-y": "line along y", "line-z": "line along z",
         "circle": "circle (xy)"}
RATE_RANGE = (1, 1000)  # Hz, the trajectory rate field's range


def trajectory_panel(driver: html.Div) -> html.Div:
    """The trajectory panel: path, rate, solve, upload, play / scrub, driver, set-points.

    Parameters
    ----------
    driver : dash.html.Div
        The driver box (:func:`pcmkit.gui.panels.driver.driver_box`), shown under the player:
        passed in, so that the driver module may use this one's :func:`time_marker`.

    Returns
    -------
    dash.html.Div

    Examples
    --------
    >>> from dash import html
    >>> trajectory_panel(html.Div(id="driver")).children[0].children
    'Trajectory '
    """
    return html.Div([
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
        driver,
        html.Button("set-points CSV", id="dl-traj-btn"),
        html.Div(id="dl-traj-msg"),
        dcc.Download(id="dl-traj"),
    ], style=PANEL)


def plots_tab() -> dcc.Tab:
    """The "trajectory plots" tab: the inputs and the pose over time, with the instant marker.

    Returns
    -------
    dash.dcc.Tab

    Examples
    --------
    >>> plots_tab().value
    'tab-traj'
    """
    cfg = figures.GRAPH_CONFIG
    return dcc.Tab(label="trajectory plots", value="tab-traj", children=[
        dcc.Graph(id="traj-plots", style={"height": "520px"}, config=cfg,
                  figure=figures.empty_figure(EMPTY["traj"]))])


def register_trajectory_callbacks(app: dash.Dash) -> None:
    """The trajectory panel's callbacks: solve, scrub, play / pause, download.

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_trajectory_callbacks(app)
    >>> len(app.callback_map)
    5
    """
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
            return no_update, msg_box(f"rate: enter a number of Hz from {RATE_RANGE[0]} to "
                                   f"{RATE_RANGE[1]}"), *fail
        if any(v is None for v in loads):
            return no_update, msg_box("load: enter numbers"), *fail
        robot, lock = job_robot(key)
        try:
            if ctx.triggered_id == "traj-upload":
                data = base64.b64decode(contents.split(",", 1)[1])
                path = with_temp_file(filename, data, lambda p: read_path_csv(
                    p, input_units=robot.input_units, principal=robot.design.principal))
                label = filename
            else:
                c = workspace_centre(robot)
                path = (circle(c, radius=0.02) if source == "circle"
                        else line(c, source[-1], amplitude=0.02))
                label = PATHS[source]
        except Exception as exc:  # noqa: BLE001 - FileFormatError etc., shown
            return no_update, msg_box(f"path not loaded:\n{exc}"), *fail
        try:
            with lock:  # the job robot: the page's interactive solves do not wait for this
                traj = solve_trajectory(robot, path, force=loads[:3], moment=loads[3:],
                                        rate=rate, keep_solutions=True)
        except Exception as exc:  # noqa: BLE001 - e.g. a path for another design
            return no_update, msg_box(f"trajectory not solved: {exc}"), *fail
        s = session(sid)
        lines, kind = _traj_report(label, traj, rate)
        if traj.failures:
            old = (f"the previous trajectory ({s.traj_label}) is kept"
                   if s.traj is not None and s.traj_key == key else "no trajectory in use")
            lines.append(f"not used: {old}")
            return no_update, msg_box("\n".join(lines), kind), *fail
        with s.lock:
            s.traj, s.traj_solutions, s.traj_key = traj, tuple(traj.solutions), key
            s.traj_label = label
        sc = input_scales(robot)
        labels = [f"{a.name} ({u})" for a, (_, u) in zip(robot.design.actuators, sc,
                                                          strict=True)]
        fig = figures.timeseries_figure(traj, labels, [f for f, _ in sc])
        ver = uuid.uuid4().hex[:8]
        return ({"version": ver, "n": traj.n_points}, msg_box("\n".join(lines), kind), fig,
                traj.n_points - 1, 0, None)

    @app.callback(Output("traj-plots", "figure", allow_duplicate=True),
                  Output("traj-time", "children"),
                  Input("traj-slider", "value"), State("session", "data"),
                  prevent_initial_call=True)
    def mark_instant(k, sid):
        s = session(sid)
        if s.traj is None or k is None:
            return no_update, no_update
        return time_marker(s.traj, k)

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
            return no_update, msg_box("no set-points to download: solve a trajectory (or "
                                   "upload a path) for this design first")
        try:
            with tempfile.TemporaryDirectory() as d:
                p = pathlib.Path(d) / "setpoints.csv"
                s.traj.write_csv(p)
                content = p.read_text()
        except Exception as exc:  # noqa: BLE001 - shown, never a bare server error
            return no_update, msg_box(f"set-points not written: {exc}")
        text = f"setpoints.csv: {s.traj.n_points} set-points of {s.traj_label}"
        motion = [v for v in s.traj.violations if v.check in ("stroke", "speed",
                                                                "acceleration")]
        if motion:
            return ({"content": content, "filename": "setpoints.csv"},
                    msg_box(f"{text}; a run of them will be refused: {motion[0]}"
                         + (f" (and {len(motion) - 1} more)" if len(motion) > 1 else ""),
                         "warn"))
        return {"content": content, "filename": "setpoints.csv"}, msg_box(text, "ok")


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


def time_marker(traj: Any, k: int) -> tuple[Any, str]:
    """The instant marker of the trajectory plots and the time text at set-point ``k``.

    Parameters
    ----------
    traj : pcmkit.analysis.Trajectory
    k : int
        Set-point index (clipped to the trajectory).

    Returns
    -------
    (dash.Patch, str)
        The patch moving the three plots' marker lines, and ``" t = <time> s"``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> time_marker(SimpleNamespace(t=[0.0, 0.5], n_points=2), 5)[1]
    ' t = 0.50 s'
    """
    k = int(min(max(k, 0), traj.n_points - 1))
    t = float(traj.t[k])
    patch = dash.Patch()
    for i in range(3):
        patch["layout"]["shapes"][i]["x0"] = t
        patch["layout"]["shapes"][i]["x1"] = t
    return patch, f" t = {t:.2f} s"
