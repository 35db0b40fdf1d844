"""The design panel: choose a built-in design or upload a TOML file.

A new design rebuilds the move panel's controls and clears what belonged to the old one (its
trajectory, IMU comparison and workspace map; a running workspace computation is cancelled).

Examples
--------
>>> from pcmkit.gui.panels.design import design_panel
>>> design_panel("keops-delta").children[1].value
'keops-delta'
"""

from __future__ import annotations

import pathlib

import dash
from dash import Input, Output, State, ctx, dcc, html, no_update

import pcmkit

from .. import figures
from ..state import get_robot, load_uploaded_design, session
from .common import EMPTY, PANEL, decode_upload, msg_box
from .move import fk_controls

__all__ = ["design_panel", "register_design_callbacks"]


def design_panel(default: str) -> html.Div:
    """The design panel: the design menu (built-in names, ``default``) and the upload button.

    Parameters
    ----------
    default : str
        The design shown first: a built-in name or a design file path (then added to the
        menu under its file name).

    Returns
    -------
    dash.html.Div

    Examples
    --------
    >>> menu = design_panel("my/robot.toml").children[1]
    >>> menu.options[-1]
    {'label': 'robot.toml', 'value': 'my/robot.toml'}
    """
    designs = pcmkit.builtin_designs()
    options = [{"label": n, "value": n} for n in designs]
    if default not in designs:
        options.append({"label": pathlib.Path(default).name, "value": default})
    return html.Div([
        html.B("Design "),
        dcc.Dropdown(id="design-select", options=options, value=default,
                     clearable=False, persistence=True,
                     persistence_type="session",  # a reload keeps it
                     style={"width": "220px", "display": "inline-block",
                            "verticalAlign": "middle"}),
        dcc.Upload(id="design-upload", children=html.Button("upload TOML"),
                   style={"display": "inline-block", "marginLeft": "6px"}),
        html.Div(id="design-msg"),
    ], style=PANEL)


def register_design_callbacks(app: dash.Dash) -> None:
    """The design panel's callbacks: choose or upload a design, build its controls, clear.

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_design_callbacks(app)
    >>> len(app.callback_map)
    3
    """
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
                return current, msg_box(f"design not loaded:\n{exc}"), no_update, current
            if name not in [o["value"] for o in options]:
                options = [*options, {"label": f"{robot.design.name} (uploaded)",
                                      "value": name}]
            return name, "", options, no_update
        if ctx.triggered_id == "design-upload" and contents:
            try:
                text = decode_upload(contents, filename or "upload.toml")
                key = load_uploaded_design(text, filename or "upload.toml")
            except Exception as exc:  # noqa: BLE001 - DesignError and friends, shown
                return no_update, msg_box(f"design not loaded:\n{exc}"), no_update, no_update
            opts = [o for o in options if o["value"] != key]
            opts.append({"label": f"{filename} (uploaded)", "value": key})
            return key, msg_box(f"loaded {filename}", "ok"), opts, key
        try:
            get_robot(name)
        except Exception as exc:  # noqa: BLE001
            return no_update, msg_box(f"design not loaded:\n{exc}"), no_update, no_update
        return name, "", no_update, no_update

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
        return fk_controls(robot, home.inputs), planes, rot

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
                  Output("modes-list", "children", allow_duplicate=True),
                  Output("modes-pick", "options", allow_duplicate=True),
                  Output("modes-pick", "value", allow_duplicate=True),
                  Output("modes-pick", "style", allow_duplicate=True),
                  Output("mode-view", "style", allow_duplicate=True),
                  Input("design-select", "value"), State("session", "data"),
                  prevent_initial_call=True)  # not on page load: a reload has nothing to clear
    def clear_on_design_switch(_name, sid):
        # a trajectory, an IMU comparison, a workspace and modes belong to one design
        s = session(sid)
        with s.lock:
            s.modes = None
            s.traj, s.traj_solutions, s.traj_key, s.traj_label = None, (), None, ""
            s.imu_log, s.imu_label = None, ""
            s.ws, s.ws_label = None, ""
            if s.ws_job is not None:
                s.ws_job.cancel()  # its map would be shown for the wrong design
                s.ws_job = None
        return (None, "", figures.empty_figure(EMPTY["traj"]), 0, 0, "", "",
                figures.empty_figure(EMPTY["imu"]), "", "", figures.empty_figure(EMPTY["ws"]),
                "", "", [], None, {"display": "none"}, {"display": "none"})
