"""The workspace tab: open a saved NetCDF map, or compute planes in a child process.

The computation (:class:`pcmkit.gui.jobs.WorkspaceJob`) holds no robot of the server, so
every page's moves go on while it runs; the tab polls it, and *cancel* ends it at once.

Examples
--------
>>> from pcmkit.gui.panels.workspace import workspace_tab
>>> workspace_tab().value
'tab-ws'
"""

from __future__ import annotations

import base64
from typing import Any

import dash
import numpy as np
from dash import Input, Output, State, ctx, dcc, html, no_update

from .. import figures
from ..jobs import WorkspaceJob
from ..state import get_robot, session
from .common import EMPTY, LOADS, msg_box, with_temp_file

__all__ = ["register_workspace_callbacks", "workspace_tab"]


def workspace_tab() -> dcc.Tab:
    """The "workspace" tab: open a map, the parasitic-angle limit, compute / cancel, the plot.

    Returns
    -------
    dash.dcc.Tab

    Examples
    --------
    >>> workspace_tab().label
    'workspace'
    """
    cfg = figures.GRAPH_CONFIG
    return dcc.Tab(label="workspace", value="tab-ws", children=[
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
        ])])


def register_workspace_callbacks(app: dash.Dash) -> None:
    """The workspace tab's callbacks: open, compute and poll, redraw at a new limit, cancel.

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_workspace_callbacks(app)
    >>> len(app.callback_map)
    2
    """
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
            return msg_box("no workspace computation is running", "ok")
        return msg_box(_cancelled_text(job), "warn")


def _workspace_view(contents, threshold, filename, zs, step, radius, *rest):
    loads, sid, key = rest[:6], rest[6], rest[7]
    s = session(sid)
    trig = ctx.triggered_id
    try:
        from pcmkit.io.results import read_netcdf
    except Exception as exc:  # noqa: BLE001
        return msg_box(f"workspace maps need the workspace extra (pip install "
                    f"'pcmkit[workspace]'): {exc}"), no_update, True
    job = s.ws_job
    if trig == "ws-upload":
        if not contents:
            return no_update, no_update, no_update
        try:
            data = base64.b64decode(contents.split(",", 1)[1])
            ds = with_temp_file(filename, data, lambda p: read_netcdf(p).load())
            _workspace_figure(ds, threshold or 10)  # checks the variables
        except Exception as exc:  # noqa: BLE001
            return msg_box(f"workspace not shown:\n{exc}"), no_update, no_update
        s.ws, s.ws_label = ds, filename
    elif trig == "ws-compute":
        if job is not None and job.running:
            return msg_box("a workspace computation is running (cancel it first)",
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
            return msg_box(f"workspace not computed: {exc}"), no_update, no_update
        return msg_box(f"computing {len(z)} plane(s)...", "warn"), no_update, False
    elif trig == "ws-interval":
        if job is None:
            return no_update, no_update, True
        st = dict(job.status)
        if job.running:
            return (msg_box(f"computing {job.label}: plane {st.get('done', 0)} of "
                         f"{st.get('total', '?')} done (in a separate process: the "
                         "page's solves do not wait; cancel stops it)", "warn"),
                    no_update, False)
        if st.get("state") == "failed":
            s.ws_job = None
            return msg_box(f"workspace not computed: {st.get('error')}"), no_update, True
        if st.get("state") == "cancelled":
            s.ws_job = None
            return msg_box(_cancelled_text(job), "warn"), no_update, True
        if st.get("state") != "done":
            return no_update, no_update, True
        s.ws, s.ws_label, s.ws_job = job.result, f"computed {job.label}", None
    if s.ws is None:
        return no_update, no_update, no_update
    try:
        fig, text = _workspace_figure(s.ws, threshold or 10)
    except Exception as exc:  # noqa: BLE001
        return msg_box(f"workspace not shown:\n{exc}"), no_update, no_update
    return msg_box(f"{s.ws_label}: {text}", "ok"), fig, True


def _cancelled_text(job: Any) -> str:
    st = job.status
    return (f"workspace computation of {job.label} cancelled ({st.get('done', 0)} of "
            f"{st.get('total', '?')} planes were done)")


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
