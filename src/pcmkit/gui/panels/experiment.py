"""The experiment tab: an uploaded IMU log against the model along the solved trajectory.

Examples
--------
>>> from pcmkit.gui.panels.experiment import experiment_tab
>>> experiment_tab().value
'tab-imu'
"""

from __future__ import annotations

import base64

import dash
from dash import Input, Output, State, ctx, dcc, html, no_update

from .. import figures
from ..state import job_robot, session
from .common import EMPTY, msg_box, with_temp_file

__all__ = ["experiment_tab", "register_experiment_callbacks"]


def experiment_tab() -> dcc.Tab:
    """The "experiment (IMU)" tab: upload, time offset (given or searched), errors, plot.

    Returns
    -------
    dash.dcc.Tab

    Examples
    --------
    >>> experiment_tab().label
    'experiment (IMU)'
    """
    cfg = figures.GRAPH_CONFIG
    return dcc.Tab(label="experiment (IMU)", value="tab-imu", children=[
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
        ])])


def register_experiment_callbacks(app: dash.Dash) -> None:
    """The experiment tab's callback: compare the log whenever it, the offset or the search
    option changes.

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_experiment_callbacks(app)
    >>> len(app.callback_map)
    1
    """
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
                return (msg_box("solve or upload the trajectory of the experiment first"),
                        no_update, no_update, None)
            try:
                data = base64.b64decode(contents.split(",", 1)[1])
                log = with_temp_file(filename, data, read_imu)
            except Exception as exc:  # noqa: BLE001
                return msg_box(f"IMU log not compared:\n{exc}"), no_update, no_update, None
            s.imu_log, s.imu_label = log, filename
        elif s.imu_log is None:
            return (no_update,) * 4  # an offset change before any log: nothing to compare
        if s.traj is None or s.traj_key != key:
            return (msg_box("solve or upload the trajectory of the experiment first"),
                    no_update, no_update, None)
        if offset is None and not find:
            return msg_box("offset: enter a number of seconds"), no_update, no_update, None
        robot, lock = job_robot(key)
        try:
            with lock:
                cmp = compare_orientation(robot, s.traj, s.imu_log, offset=float(offset or 0),
                                          find_offset=bool(find))
        except Exception as exc:  # noqa: BLE001
            return (msg_box(f"IMU log {s.imu_label} not compared:\n{exc}"), no_update,
                    no_update, None)
        head = html.Tr([html.Th(h) for h in ("signal", "mean", "mean |e|", "RMS", "max |e|")])
        rows = [head] + [html.Tr([html.Td(f"{name}")] + [
            html.Td(f"{getattr(st, a):.4g}") for a in ("mean", "mean_abs", "rms", "max_abs")])
            for name, st in cmp.summary.items()]
        how = (f"offset {cmp.offset:.3f} s ({cmp.offset_method}"
               + (f", correlation {cmp.correlation:.3f})" if cmp.correlation is not None
                  else ")"))
        return (msg_box(f"{s.imu_label}: {len(cmp.t)} samples compared, {how}", "ok"),
                figures.comparison_figure(cmp), html.Table(rows, id="imu-errors"), None)
