"""Plotly figures of the GUI: the robot in 3D and the trajectory time series.

The 3D figure of a design has a fixed list of traces (see :data:`TRACES`), so that a new
solution only replaces the coordinates of some traces (a :class:`dash.Patch`) and the
camera (``uirevision``) never resets.

Examples
--------
>>> from pcmkit.gui.figures import TRACES
>>> TRACES[:3]
('bounds', 'guides', 'clamps')
"""

from __future__ import annotations

from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray
from plotly.subplots import make_subplots

#: The traces of the 3D view, in order (one index each).
TRACES = ("bounds", "guides", "clamps", "rods", "platform", "axis_x", "axis_y", "axis_z",
          "load", "ellipsoid_t", "ellipsoid_r", "path", "target", "over_limit", "stroke_end")
IDX = {name: i for i, name in enumerate(TRACES)}
ELLIPSOID_SIZE = 0.1  # m: the largest semi-axis drawn (each ellipsoid scaled to it)
FRAME_SIZE = 0.05  # m: length of the platform's frame axes
LOAD_SIZE = 0.08  # m: length of the load arrow at the largest load
#: dcc.Graph config of every plot: PNG export; no "Share chart" (an upload to a cloud service)
GRAPH_CONFIG = {"toImageButtonOptions": {"format": "png", "filename": "pcmkit"},
                "showSendToCloud": False, "showEditInChartStudio": False,
                "modeBarButtonsToRemove": ["sendChartToCloud", "sendDataToCloud",
                                           "editInChartStudio"]}


def _nan_join(lines: list[NDArray[np.float64]]) -> tuple[list, list, list]:
    """Join polylines into one trace with None gaps (one trace, many segments)."""
    xs: list = []
    ys: list = []
    zs: list = []
    for p in lines:
        p = np.asarray(p, dtype=float).reshape(-1, 3)
        xs += p[:, 0].tolist() + [None]
        ys += p[:, 1].tolist() + [None]
        zs += p[:, 2].tolist() + [None]
    return xs, ys, zs


def z_down(robot: Any) -> bool:
    """True when the design's frame has z pointing down (the Delta designs)."""
    g = np.asarray(getattr(robot.design, "gravity", (0.0, 0.0, 9.81)), dtype=float)
    if np.linalg.norm(g) > 0:
        return bool(g[2] > 0)
    return robot.design.principal == "position"


def static_geometry(robot: Any) -> list[NDArray[np.float64]]:
    """Polylines of the actuators that do not move: guide rails (full stroke)."""
    lines = []
    for act in robot.design.actuators:
        if act.kind == "linear_guide":
            o = np.asarray(act.origin, dtype=float)
            d = np.asarray(act.direction, dtype=float)
            lines.append(np.array([o + act.limits[0] * d, o + act.limits[1] * d]))
    return lines


def moving_geometry(robot: Any, inputs: NDArray[np.float64]) -> dict[str, Any]:
    """Clamp points and arm polylines at the given inputs."""
    pos = robot.base_frames(np.asarray(inputs, dtype=float))[0]
    arms = []
    for act, rho in zip(robot.design.actuators, inputs, strict=True):
        if act.kind == "rotary_arm":
            c = np.asarray(act.axis_point, dtype=float)
            arms.append(np.array([c, np.asarray(act.moving_point(float(rho)), dtype=float)]))
    return {"clamps": np.asarray(pos), "arms": arms}


def bounds(robot: Any, home: Any) -> NDArray[np.float64]:
    """Two corners of a cube holding the robot at home (fixes the 3D axes' ranges)."""
    pts = [robot.base_frames(robot.home_inputs)[0], home.position[None, :]]
    pts += [r.position for r in home.rods]
    for act in robot.design.actuators:
        for attr in ("origin", "axis_point"):
            if hasattr(act, attr):
                pts.append(np.asarray(getattr(act, attr), dtype=float)[None, :])
    pts += static_geometry(robot)
    p = np.vstack(pts)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = (lo + hi) / 2
    half = 0.6 * float(np.max(hi - lo)) + 0.02
    return np.array([centre - half, centre + half])


def platform_outline(robot: Any, sol: Any) -> NDArray[np.float64]:
    """Closed polygon through the platform attachments (platform frame -> global)."""
    r = np.array([rod.attachment for rod in robot.design.rods], dtype=float)
    # unique attachments, ordered by angle around the platform centre
    r = np.unique(np.round(r, 12), axis=0)
    order = np.argsort(np.arctan2(r[:, 1], r[:, 0]))
    r = r[order]
    pts = sol.position[None, :] + r @ np.asarray(sol.rotation_matrix).T
    return np.vstack([pts, pts[:1]])


def ellipsoid_surface(centre: NDArray, ell: Any, n: int = 14) -> tuple[list, list, list, float]:
    """x, y, z grids of an ellipsoid scaled so that its largest semi-axis is ELLIPSOID_SIZE."""
    a = np.asarray(ell.semi_axes, dtype=float)
    scale = ELLIPSOID_SIZE / a.max() if a.max() > 0 else 1.0
    u = np.linspace(0, 2 * np.pi, 2 * n)
    v = np.linspace(0, np.pi, n)
    sphere = np.stack([np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)),
                       np.outer(np.ones_like(u), np.cos(v))], axis=-1)
    pts = centre + (sphere * (a * scale)) @ np.asarray(ell.axes, dtype=float).T
    return pts[..., 0].tolist(), pts[..., 1].tolist(), pts[..., 2].tolist(), float(scale)


def empty_figure(text: str, height: int | None = None) -> go.Figure:
    """A placeholder plot: the text in the middle, no axes (nothing to show yet).

    Examples
    --------
    >>> fig = empty_figure("solve a trajectory")
    >>> fig.layout.annotations[0].text, fig.layout.xaxis.visible
    ('solve a trajectory', False)
    """
    fig = go.Figure()
    fig.update_layout(
        xaxis={"visible": False}, yaxis={"visible": False}, plot_bgcolor="white",
        margin={"l": 10, "r": 10, "t": 10, "b": 10},
        annotations=[{"text": text, "xref": "paper", "yref": "paper", "x": 0.5, "y": 0.5,
                      "showarrow": False, "font": {"size": 14, "color": "#777"}}])
    if height is not None:
        fig.update_layout(height=height)
    return fig


def solution_traces(robot: Any, sol: Any, force: NDArray, ellipsoids: Any = None,
                    flags: Any = ()) -> dict[int, dict[str, Any]]:
    """Coordinates of every moving trace for a solution: ``{trace index: {prop: value}}``.

    ``flags`` (:func:`pcmkit.gui.limits.solution_flags`) draw the rods over a strain or
    joint-tilt limit again in red and mark the clamps of inputs at a stroke end.
    """
    out: dict[int, dict[str, Any]] = {}
    geo = moving_geometry(robot, sol.inputs)
    c = geo["clamps"]
    out[IDX["clamps"]] = {"x": c[:, 0].tolist(), "y": c[:, 1].tolist(), "z": c[:, 2].tolist()}
    if geo["arms"]:
        xs, ys, zs = _nan_join(static_geometry(robot) + geo["arms"])
        out[IDX["guides"]] = {"x": xs, "y": ys, "z": zs}
    xs, ys, zs = _nan_join([r.position for r in sol.rods])
    out[IDX["rods"]] = {"x": xs, "y": ys, "z": zs}
    poly = platform_outline(robot, sol)
    out[IDX["platform"]] = {"x": poly[:, 0].tolist(), "y": poly[:, 1].tolist(),
                            "z": poly[:, 2].tolist()}
    p = np.asarray(sol.position, dtype=float)
    rot = np.asarray(sol.rotation_matrix, dtype=float)
    for k, name in enumerate(("axis_x", "axis_y", "axis_z")):
        tip = p + FRAME_SIZE * rot[:, k]
        out[IDX[name]] = {"x": [p[0], tip[0]], "y": [p[1], tip[1]], "z": [p[2], tip[2]]}
    f = np.asarray(force, dtype=float)
    fn = float(np.linalg.norm(f))
    if fn > 0:
        tip = p + LOAD_SIZE * f / fn
        out[IDX["load"]] = {"x": [p[0], tip[0]], "y": [p[1], tip[1]], "z": [p[2], tip[2]],
                            "visible": True, "name": f"load {fn:.3g} N"}
    else:
        out[IDX["load"]] = {"x": [], "y": [], "z": [], "visible": False}
    for key, name in (("ellipsoid_t", "translational"), ("ellipsoid_r", "rotational")):
        if ellipsoids is not None:
            ell = ellipsoids[0] if key == "ellipsoid_t" else ellipsoids[1]
            x, y, z, scale = ellipsoid_surface(p, ell)
            out[IDX[key]] = {"x": x, "y": y, "z": z, "visible": True,
                             "name": f"{name} ellipsoid ({ell.unit}, x{scale:.3g} m)"}
        else:
            out[IDX[key]] = {"visible": False}
    bad_rods = sorted({f.rod for f in flags if f.rod is not None})
    if bad_rods:
        xs, ys, zs = _nan_join([sol.rods[r].position for r in bad_rods])
        out[IDX["over_limit"]] = {"x": xs, "y": ys, "z": zs, "visible": True,
                                  "name": "over a limit: rod "
                                          + ", ".join(str(r + 1) for r in bad_rods)}
    else:
        out[IDX["over_limit"]] = {"x": [], "y": [], "z": [], "visible": False}
    ends = sorted({f.axis for f in flags if f.axis is not None})
    rods_of = [[r for r, rod in enumerate(robot.design.rods) if rod.actuator == i] for i in ends]
    pts = [c[r] for rs in rods_of for r in rs]
    if pts:
        p3 = np.asarray(pts)
        out[IDX["stroke_end"]] = {"x": p3[:, 0].tolist(), "y": p3[:, 1].tolist(),
                                  "z": p3[:, 2].tolist(), "visible": True,
                                  "name": "at a stroke end: "
                                          + ", ".join(robot.design.actuators[i].name
                                                      for i in ends)}
    else:
        out[IDX["stroke_end"]] = {"x": [], "y": [], "z": [], "visible": False}
    return out


def robot_figure(robot: Any, sol: Any, home: Any, force: NDArray, ellipsoids: Any = None,
                 revision: str = "robot", height: int = 560) -> go.Figure:
    """The full 3D figure of a robot at a solution (see :data:`TRACES` for the traces)."""
    down = z_down(robot)
    b = bounds(robot, home)
    fig = go.Figure()
    fig.add_scatter3d(x=b[:, 0], y=b[:, 1], z=b[:, 2], mode="markers", name="bounds",
                      marker={"size": 1, "opacity": 0}, hoverinfo="skip", showlegend=False)
    xs, ys, zs = _nan_join(static_geometry(robot))
    fig.add_scatter3d(x=xs, y=ys, z=zs, mode="lines", name="actuators",
                      line={"color": "#888", "width": 8})
    fig.add_scatter3d(mode="markers", name="clamps",
                      marker={"size": 5, "color": "#333", "symbol": "square"})
    fig.add_scatter3d(mode="lines", name="rods", line={"color": "#1f77b4", "width": 5})
    fig.add_scatter3d(mode="lines", name="platform", surfaceaxis=-1,
                      line={"color": "#d62728", "width": 7})
    for name, colour in (("axis_x", "red"), ("axis_y", "green"), ("axis_z", "blue")):
        fig.add_scatter3d(mode="lines", name=f"platform {name[-1]}", showlegend=False,
                          line={"color": colour, "width": 6})
    fig.add_scatter3d(mode="lines", name="load", line={"color": "#9467bd", "width": 6})
    fig.add_surface(name="translational ellipsoid", showscale=False, opacity=0.35,
                    colorscale=[[0, "#2ca02c"], [1, "#2ca02c"]], showlegend=True,
                    visible=False)
    fig.add_surface(name="rotational ellipsoid", showscale=False, opacity=0.35,
                    colorscale=[[0, "#ff7f0e"], [1, "#ff7f0e"]], showlegend=True,
                    visible=False)
    fig.add_scatter3d(mode="lines", name="path", line={"color": "#17becf", "width": 3},
                      x=[], y=[], z=[])
    fig.add_scatter3d(mode="markers", name="target", x=[], y=[], z=[],
                      marker={"size": 4, "color": "#e377c2", "symbol": "x"})
    fig.add_scatter3d(mode="lines", name="over a limit", x=[], y=[], z=[], visible=False,
                      line={"color": "#d50000", "width": 9})
    fig.add_scatter3d(mode="markers", name="at a stroke end", x=[], y=[], z=[],
                      visible=False,
                      marker={"size": 9, "color": "#ff6d00", "symbol": "diamond"})
    apply_traces(fig, solution_traces(robot, sol, force, ellipsoids))
    zaxis: dict[str, Any] = {"title": {"text": "z (m, pointing down)" if down else "z (m)"}}
    if down:
        zaxis["autorange"] = "reversed"
    fig.update_layout(
        uirevision=revision, height=height, margin={"l": 0, "r": 0, "t": 30, "b": 0},
        title={"text": robot.design.name, "x": 0.02, "font": {"size": 14}},
        legend={"x": 0.0, "y": 0.95, "bgcolor": "rgba(255,255,255,0.6)"},
        scene={"aspectmode": "cube", "xaxis": {"title": {"text": "x (m)"}},
               "yaxis": {"title": {"text": "y (m)"}}, "zaxis": zaxis,
               "camera": {"eye": {"x": 1.3, "y": 1.3, "z": -0.8 if down else 0.8},
                          "up": {"x": 0, "y": 0, "z": -1 if down else 1}}},
    )
    return fig


#: Largest displacement of a drawn mode, as a fraction of the longest rod (a mode has no size).
MODE_AMPLITUDE = 0.08
#: Frames per period of an animated mode, and periods one "play" runs through.
MODE_FRAMES, MODE_PERIODS = 16, 3


def mode_figure(robot: Any, sol: Any, found: Any, k: int, height: int = 420) -> go.Figure:
    """The k-th vibration mode of ``found`` (:func:`pcmkit.analysis.modes` at ``sol``) drawn
    over the equilibrium and animated through its period ("play"; the slider picks a phase).

    The displacement is the mode shape scaled so that its largest point moves
    :data:`MODE_AMPLITUDE` of the longest rod; the platform moves rigidly with the mode's
    platform motion (dp, dphi).

    Examples
    --------
    >>> import pcmkit
    >>> from pcmkit.analysis import modes
    >>> robot = pcmkit.load_design("keops-delta")
    >>> sol = robot.home_solution()
    >>> fig = mode_figure(robot, sol, modes(robot, sol, count=2), 0)
    >>> len(fig.frames) == MODE_FRAMES * MODE_PERIODS, [t.name for t in fig.data]
    (True, ['equilibrium', 'rods', 'platform'])
    """
    if not 0 <= k < len(found.frequencies_hz):
        raise ValueError(f"mode must be in 0..{len(found.frequencies_hz) - 1}, got {k!r}")
    rods = [np.asarray(r.position, dtype=float) for r in sol.rods]
    dr = [np.asarray(found.shapes[k, i, :, 0:3], dtype=float) for i in range(len(rods))]
    poly = platform_outline(robot, sol)
    p = np.asarray(sol.position, dtype=float)
    dp, dphi = np.asarray(found.platform[k, 0:3]), np.asarray(found.platform[k, 3:6])
    dpoly = dp[None, :] + np.cross(dphi[None, :], poly - p[None, :])
    biggest = max(max(float(np.linalg.norm(d, axis=1).max()) for d in dr),
                  float(np.linalg.norm(dpoly, axis=1).max()))
    length = float(max(r.s[-1] for r in sol.rods))
    scale = MODE_AMPLITUDE * length / biggest if biggest > 0 else 0.0

    def moving(a: float) -> list[dict[str, Any]]:
        xs, ys, zs = _nan_join([r + a * d for r, d in zip(rods, dr, strict=True)])
        q = poly + a * dpoly
        return [{"x": xs, "y": ys, "z": zs},
                {"x": q[:, 0].tolist(), "y": q[:, 1].tolist(), "z": q[:, 2].tolist()}]

    fig = go.Figure()
    xs, ys, zs = _nan_join(rods)
    fig.add_scatter3d(x=xs, y=ys, z=zs, mode="lines", name="equilibrium",
                      line={"color": "#bbb", "width": 3})
    start = moving(0.0)
    fig.add_scatter3d(**start[0], mode="lines", name="rods",
                      line={"color": "#1f77b4", "width": 5})
    fig.add_scatter3d(**start[1], mode="lines", name="platform",
                      line={"color": "#d62728", "width": 7})
    n = MODE_FRAMES * MODE_PERIODS
    names = [f"{j}" for j in range(n)]
    fig.frames = [go.Frame(name=names[j], traces=[1, 2],
                           data=[go.Scatter3d(**d) for d in
                                 moving(scale * np.sin(2 * np.pi * j / MODE_FRAMES))])
                  for j in range(n)]
    step_ms = max(20, int(1000 / MODE_FRAMES))
    play = {"frame": {"duration": step_ms, "redraw": True}, "fromcurrent": True,
            "transition": {"duration": 0}, "mode": "immediate"}
    down = z_down(robot)
    b = bounds(robot, sol)
    pad = MODE_AMPLITUDE * length
    rng = [[float(b[:, j].min() - pad), float(b[:, j].max() + pad)] for j in range(3)]
    zaxis: dict[str, Any] = {"title": {"text": "z (m, pointing down)" if down else "z (m)"},
                             "range": rng[2][::-1] if down else rng[2]}
    f = float(found.frequencies_hz[k])
    fig.update_layout(
        height=height, margin={"l": 0, "r": 0, "t": 30, "b": 0},
        title={"text": f"mode {k + 1}: {f:.4g} Hz ({found.kinds[k]}), drawn x{scale:.3g}",
               "x": 0.02, "font": {"size": 13}},
        showlegend=False,
        scene={"aspectmode": "cube", "xaxis": {"title": {"text": "x (m)"}, "range": rng[0]},
               "yaxis": {"title": {"text": "y (m)"}, "range": rng[1]}, "zaxis": zaxis,
               "camera": {"eye": {"x": 1.3, "y": 1.3, "z": -0.8 if down else 0.8},
                          "up": {"x": 0, "y": 0, "z": -1 if down else 1}}},
        updatemenus=[{"type": "buttons", "showactive": False, "x": 0.02, "y": 0.02,
                      "xanchor": "left", "yanchor": "bottom",
                      "buttons": [{"label": "play", "method": "animate",
                                   "args": [None, play]},
                                  {"label": "pause", "method": "animate",
                                   "args": [[None], {"frame": {"duration": 0, "redraw": False},
                                                     "mode": "immediate"}]}]}],
        sliders=[{"x": 0.2, "len": 0.78, "y": 0.02, "currentvalue": {"visible": False},
                  "steps": [{"label": "", "method": "animate",
                             "args": [[nm], {"frame": {"duration": 0, "redraw": True},
                                             "mode": "immediate"}]} for nm in names]}],
    )
    return fig


def apply_traces(fig: Any, traces: dict[int, dict[str, Any]]) -> Any:
    """Set trace properties on a figure or a :class:`dash.Patch` (same keys)."""
    for i, props in traces.items():
        for key, value in props.items():
            if isinstance(fig, go.Figure):
                fig.data[i][key] = value
            else:
                fig["data"][i][key] = value
    return fig


def timeseries_figure(traj: Any, input_labels: list[str], input_scale: list[float],
                      revision: str = "traj") -> go.Figure:
    """Inputs, quaternion and parasitic angle / tilt over time, with an instant marker."""
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.06,
                        subplot_titles=("inputs", "quaternion e0..e3",
                                        "parasitic angle and tilt (deg)"))
    t = np.asarray(traj.t, dtype=float)
    for i, (label, s) in enumerate(zip(input_labels, input_scale, strict=True)):
        fig.add_scatter(x=t, y=np.asarray(traj.inputs)[:, i] * s, name=label, row=1, col=1)
    q = np.asarray(traj.quaternion)
    for k in range(4):
        fig.add_scatter(x=t, y=q[:, k], name=f"e{k}", row=2, col=1)
    fig.add_scatter(x=t, y=np.degrees(np.asarray(traj.parasitic_angle)), name="parasitic",
                    row=3, col=1)
    fig.add_scatter(x=t, y=np.degrees(np.asarray(traj.tilt)), name="tilt", row=3, col=1)
    t0 = float(t[0])
    for row in (1, 2, 3):
        fig.add_vline(x=t0, line={"color": "black", "dash": "dot", "width": 1}, row=row, col=1)
    fig.update_xaxes(title_text="t (s)", row=3, col=1)
    fig.update_layout(height=520, uirevision=revision, margin={"l": 50, "r": 10, "t": 30,
                                                              "b": 40})
    return fig


def comparison_figure(cmp: Any) -> go.Figure:
    """Theory (red) vs measured (blue): quaternion components, Euler angle and tilt."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("quaternion e0..e3", "Euler angle and tilt (deg)"))
    t = np.asarray(cmp.t, dtype=float)
    for k in range(4):
        fig.add_scatter(x=t, y=cmp.model_quaternion[:, k], name=f"e{k} theory", row=1, col=1,
                        line={"color": "red", "dash": ["solid", "dash", "dot", "dashdot"][k]})
        fig.add_scatter(x=t, y=cmp.measured_quaternion[:, k], name=f"e{k} measured", row=1,
                        col=1, line={"color": "blue",
                                     "dash": ["solid", "dash", "dot", "dashdot"][k]})
    for name, m, s, dash in (("Euler angle", cmp.model_euler_angle, cmp.measured_euler_angle,
                              "solid"), ("tilt", cmp.model_tilt, cmp.measured_tilt, "dash")):
        fig.add_scatter(x=t, y=np.degrees(m), name=f"{name} theory", row=2, col=1,
                        line={"color": "red", "dash": dash})
        fig.add_scatter(x=t, y=np.degrees(s), name=f"{name} measured", row=2, col=1,
                        line={"color": "blue", "dash": dash})
    fig.update_xaxes(title_text="trajectory time (s)", row=2, col=1)
    fig.update_layout(height=480, margin={"l": 50, "r": 10, "t": 30, "b": 40})
    return fig
