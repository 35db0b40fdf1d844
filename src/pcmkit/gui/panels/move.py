"""The move panel: the robot by its actuators (FK) or to a platform pose (IK), under a load.

Every solve is warm-started from the session's last valid solution and, if that fails, solved
again from the unloaded home pose; a failed solve leaves the previous pose on screen, with
every field showing it. The 3D view, the readout and the solution download are this panel's.

Examples
--------
>>> import pcmkit
>>> from pcmkit.gui.panels.move import fk_controls
>>> robot = pcmkit.load_design("keops-delta")
>>> len(fk_controls(robot, robot.home_inputs))
3
"""

from __future__ import annotations

import json
import math
from typing import Any

import dash
import numpy as np
from dash import ALL, Input, Output, State, ctx, dcc, html, no_update

from pcmkit.rotations import (
    matrix_from_quaternion,
    matrix_from_rotation_vector,
    quaternion_from_matrix,
    rotation_vector_from_matrix,
)

from .. import figures
from ..limits import solution_flags
from ..state import display_scale, get_robot, session, solve_lock
from .common import LOADS, PANEL, input_scales, msg_box

__all__ = ["IK_FIELDS", "fk_controls", "move_panel", "register_move_callbacks"]

IK_FIELDS = ("ik-x", "ik-y", "ik-z", "ik-rx", "ik-ry", "ik-rz")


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
    sc = input_scales(robot)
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
    sc = input_scales(robot)
    for i, (act, v) in enumerate(zip(robot.design.actuators, inputs, strict=True)):
        lo, hi = act.limits
        if not (lo - 1e-9 <= v <= hi + 1e-9):
            s, u = sc[i]
            return (f"{act.name} would need {v * s:.1f} {u}, outside its stroke "
                    f"[{lo * s:.1f}, {hi * s:.1f}] {u}")
    return None


def fk_controls(robot: Any, values: Any) -> list:
    """One slider and one number field per actuator, at ``values`` (m, rad).

    Parameters
    ----------
    robot : pcmkit.Robot
    values : array_like
        The inputs to show, in the model's units.

    Returns
    -------
    list of dash.html.Div
        The rows of the ``fk-controls`` box (ids ``{"type": "fk-slider", "index": i}`` and
        ``{"type": "fk-value", "index": i}``).

    Examples
    --------
    >>> import pcmkit
    >>> robot = pcmkit.load_design("keops-delta")
    >>> fk_controls(robot, robot.home_inputs)[0].children[2].value
    300.0
    """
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


def move_panel() -> html.Div:
    """The move panel: FK / IK mode, sliders, IK target, loads, ellipsoids, readout.

    Returns
    -------
    dash.html.Div

    Examples
    --------
    >>> move_panel().children[0].children
    'Move '
    """
    load_fields = []
    for name in LOADS:
        unit = "N" if name[0] == "f" else "N m"
        load_fields.append(html.Span([
            html.Label(f"{name.upper()} ({unit})", style={"marginRight": "3px"}),
            dcc.Input(id=f"load-{name}", type="number", value=0, debounce=True,
                      style={"width": "60px", "marginRight": "8px"})]))
    return html.Div([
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
        html.Button("vibration modes", id="modes-btn", n_clicks=0,
                    title="natural frequencies about the pose shown, the inputs held "
                    "(rod and platform masses; pcmkit.analysis.modes)"),
        html.Div(id="modes-list"),
        dcc.RadioItems(id="modes-pick", options=[], value=None, inline=True,
                       style={"display": "none"}),
        dcc.Graph(id="mode-view", style={"display": "none"},
                  config=figures.GRAPH_CONFIG),
    ], style=PANEL)


def register_move_callbacks(app: dash.Dash) -> None:
    """The move panel's callbacks: every solve and redraw, and the solution download.

    Parameters
    ----------
    app : dash.Dash

    Examples
    --------
    >>> import dash
    >>> app = dash.Dash(__name__)
    >>> register_move_callbacks(app)
    >>> len(app.callback_map)
    4
    """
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
            out = [no_update, no_update, msg_box(f"could not update the robot: {exc}"),
                   *(no_update,) * 14]
        for j in (3, 4):  # wildcard outputs want one value per component
            if out[j] is no_update:
                out[j] = [no_update] * len(ctx.outputs_list[j])
        return tuple(out)

    @app.callback(Output("modes-list", "children"), Output("modes-pick", "options"),
                  Output("modes-pick", "value"), Output("modes-pick", "style"),
                  Input("modes-btn", "n_clicks"),
                  State("session", "data"), prevent_initial_call=True,
                  running=[(Output("modes-btn", "disabled"), True, False)])
    def show_modes(_n, sid):
        from ...analysis.vibration import modes

        s = session(sid)
        s.modes = None
        hidden = ([], None, {"display": "none"})
        sol = s.shown if s.shown is not None else s.last
        key = s.design_key  # the design of that pose
        if sol is None or key is None or not sol.converged:
            return "no converged pose to vibrate about", *hidden
        robot, _ = get_robot(key)
        try:
            with solve_lock(robot):
                found = modes(robot, sol, count=6)
        except ValueError as exc:  # e.g. a massless robot
            return f"no modes: {exc}", *hidden
        if not found.converged:
            return f"no modes: {found.message}", *hidden
        s.modes = (key, sol, found)
        rows = [html.Li(f"{f:.4g} Hz ({kind})", className="mode-row")
                for f, kind in zip(found.frequencies_hz, found.kinds, strict=True)]
        head = ("" if found.stable else "unstable equilibrium: ") + found.message
        options = [{"label": f" mode {k + 1}", "value": k} for k in range(len(rows))]
        return ([html.Div(head), html.Ul(rows), html.Div("animate:")], options, None,
                {"display": "block"})

    @app.callback(Output("mode-view", "figure"), Output("mode-view", "style"),
                  Input("modes-pick", "value"), State("session", "data"),
                  prevent_initial_call=True)
    def animate_mode(k, sid):
        s = session(sid)
        if k is None or s.modes is None:
            return no_update, {"display": "none"}
        key, sol, found = s.modes
        robot, _ = get_robot(key)
        return figures.mode_figure(robot, sol, found, int(k)), {"display": "block"}

    @app.callback(Output("dl-solution", "data"), Input("dl-solution-btn", "n_clicks"),
                  State("session", "data"), prevent_initial_call=True)
    def download_solution(_n, sid):
        s = session(sid)
        sol = s.shown if s.shown is not None else s.last
        if sol is None:
            return no_update
        return {"content": json.dumps(sol.to_dict(), indent=1, default=float),
                "filename": "solution.json"}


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
            return (no_update, no_update, msg_box(text), sl, va, *ikf, *lo)

        ik_trig = trig_type in ("ik-go", *IK_FIELDS) or (
            mode == "ik" and trig_type in {f"load-{n}" for n in LOADS})
        bad = [i for i, v in enumerate(loads) if v is None]
        if bad and trig_type not in ("home-reset", "traj-slider"):
            return (*(no_update,) * 2, msg_box(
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
                                f"{input_scales(robot)[i][1]}")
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
        msg = msg_box(text, "warn" if flags else "ok") if text else ""
        if skip == "all":
            fields = (no_update, no_update, [no_update] * 6, [no_update] * 6)
        else:
            fields = _fields(robot, sol, skip)
        return (fig, _readout(robot, sol, flags), msg, fields[0], fields[1], *fields[2],
                *fields[3])
