"""The Dash app: the page's layout, made of the panels, and their callbacks (``docs/gui.md``).

Panels, one module each in :mod:`pcmkit.gui.panels`: design, move (FK sliders / IK fields,
loads, reset to home, ellipsoids), trajectory (built-in or uploaded path, play / pause / scrub,
time series, the driver box: simulator or dryve D1 controllers with an uploaded hardware
file), experiment (IMU log vs model), workspace (saved NetCDF map, or computed in a child
process). Every solve is warm-started from the session's last valid solution and, if that
fails, solved again from the unloaded home pose; a failed solve or a bad file shows a message
and leaves the previous state on screen, with every field showing the pose on screen. Drivers
belong to the server's registry (:mod:`pcmkit.gui.state`), not to a page.

Examples
--------
>>> from pcmkit.gui.app import create_app
>>> app = create_app("keops-delta")
>>> type(app).__name__
'Dash'
"""

from __future__ import annotations

import uuid
from typing import Any

import dash
from dash import Input, Output, dcc, html

from . import figures
from .panels.common import GRAPH_STYLE, UploadError
from .panels.design import design_panel, register_design_callbacks
from .panels.driver import driver_box, register_driver_callbacks
from .panels.experiment import experiment_tab, register_experiment_callbacks
from .panels.move import move_panel, register_move_callbacks
from .panels.trajectory import plots_tab, register_trajectory_callbacks, trajectory_panel
from .panels.workspace import register_workspace_callbacks, workspace_tab
from .state import get_robot

__all__ = ["UploadError", "create_app", "run"]

# the uploads of every panel (their file inputs are emptied once read)
UPLOADS = ("design-upload", "traj-upload", "drv-hw-upload", "imu-upload", "ws-upload")


# ----------------------------------------------------------------------------------- layout
def _layout(default: str) -> Any:
    def layout() -> html.Div:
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
                    design_panel(default),
                    move_panel(),
                    trajectory_panel(driver_box()),
                ], style={"width": "44%", "display": "inline-block", "verticalAlign": "top",
                          "paddingRight": "8px"}),
                # ------------------------------------------------------------ right column
                html.Div([
                    dcc.Graph(id="view", style=GRAPH_STYLE, config=cfg),
                ], style={"width": "54%", "display": "inline-block", "verticalAlign": "top"}),
            ]),
            dcc.Tabs(id="tabs", value="tab-traj", children=[
                plots_tab(), experiment_tab(), workspace_tab()]),
        ], style={"fontFamily": "sans-serif", "fontSize": "13px", "margin": "6px"})
    return layout


# -------------------------------------------------------------------------------- callbacks
def _register(app: dash.Dash) -> None:
    """Every panel's callbacks, then the page's own."""
    register_design_callbacks(app)
    register_move_callbacks(app)
    register_trajectory_callbacks(app)
    register_driver_callbacks(app)
    register_experiment_callbacks(app)
    register_workspace_callbacks(app)
    # a file input keeps its file: choosing the same file again would not fire, so every
    # upload empties the inputs once read
    app.clientside_callback(
        "function() { document.querySelectorAll('input[type=file]').forEach("
        "function(e) { e.value = ''; }); return window.dash_clientside.no_update; }",
        Output("upload-reset", "data"),
        *[Input(u, "contents") for u in UPLOADS],
        prevent_initial_call=True)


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
