"""Figures of workspace maps (the paper's Figures 6-8). Needs matplotlib (imported lazily).

* :func:`plot_workspace` — 3D cloud of the reachable points coloured by the parasitic angle;
  ``view="actuators"`` shows every reachable point (Figures 6a, 7a), ``view="parasitic"`` only
  those within the parasitic limit (6b, 7b).
* :func:`plot_planes` — one heat map of the parasitic angle per plane, with the points where
  the wavefront stopped marked by reason.
* :func:`plot_load_cases` — 2 x 2 comparison of load cases on one colour scale (Figure 8).

The colour scale runs from red (smallest angle) to blue (largest), as in the paper, and
stops at twice the parasitic limit (20 deg by default; larger angles share its colour). Delta
designs have z pointing down; their figures draw z increasing downwards, so the robot's
top is at the top of the figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["plot_load_cases", "plot_planes", "plot_workspace"]

_CMAP = "jet_r"
_REASON_COLOURS = {
    "not_converged": "0.35", "singular_det": "magenta", "singular_condition": "purple",
    "singular_jt": "black", "actuator_range": "tab:orange", "joint_tilt": "tab:brown",
    "strain_limit": "tab:olive", "grid_limit": "0.8", "unstable": "tab:red",
}


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        try:
            matplotlib.use("Agg", force=False)
        except Exception:  # pragma: no cover - backend already fixed by the user
            pass
    import matplotlib.pyplot as plt

    return plt


def _case(ds: Any, load_case: str | None) -> tuple[Any, str]:
    if "load_case" in ds.dims:
        names = [str(v) for v in ds["load_case"].values]
        if load_case is None:
            load_case = names[0]
        if load_case not in names:
            raise ValueError(f"load_case {load_case!r} not in the Dataset ({', '.join(names)})")
        sub = ds.sel(load_case=load_case)
        return sub, str(sub["load_label"].values)
    if load_case is not None and load_case != ds.attrs.get("load_case"):
        raise ValueError(f"load_case {load_case!r} not in the Dataset "
                         f"({ds.attrs.get('load_case')})")
    return ds, str(ds.attrs.get("load_label", ""))


def _z_down(ds: Any) -> bool:
    return str(ds.attrs.get("frame", "")).startswith("z down")


def _points(sub: Any, view: str, limit: float):
    reach = np.asarray(sub["reachable"].values, dtype=bool)
    par = np.degrees(sub["parasitic_angle"].values)
    if view == "parasitic":
        with np.errstate(invalid="ignore"):
            reach = reach & (par <= limit)
    elif view != "actuators":
        raise ValueError(f"view must be 'actuators' or 'parasitic', got {view!r}")
    kk, jj, ii = np.nonzero(reach)
    return (sub["x"].values[ii], sub["y"].values[jj], sub["z"].values[kk], par[kk, jj, ii])


def _colour_max(limit: float, view: str, values) -> float:
    """Top of the colour scale: the limit (parasitic view), else the data's largest angle
    but at most twice the limit (larger angles share the last colour), so that the
    quasi-translational zone keeps its shades."""
    if view == "parasitic" or not np.size(values):
        return limit
    return float(min(max(limit, np.max(values)), 2.0 * limit))


def _cloud(ax, sub: Any, view: str, limit: float, vmax: float, z_down: bool, size: float):
    x, y, z, c = _points(sub, view, limit)
    sc = ax.scatter(x * 1e3, y * 1e3, z * 1e3, c=c, cmap=_CMAP, vmin=0.0, vmax=vmax, s=size,
                    depthshade=False, linewidths=0)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    if len(z) and z_down:
        ax.invert_zaxis()
    if not len(z):
        what = "reachable point" if view == "actuators" else "point within the limit"
        ax.text2D(0.5, 0.5, f"no {what}\n(the wavefront found none\nfrom the plane centres)",
                  transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.3")
    return sc


def plot_workspace(ds: Any, load_case: str | None = None, view: str = "actuators",
                   max_parasitic_deg: float | None = None, title: str | None = None,
                   path: Any = None) -> Any:
    """3D point cloud of a workspace coloured by the parasitic angle (Figures 6 and 7).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`pcmkit.analysis.workspace.workspace_map`.
    load_case : str, optional
        Which case of a multi-case Dataset (default the first).
    view : {"actuators", "parasitic"}
        All reachable points, or only those with parasitic angle <= the limit.
    max_parasitic_deg : float, optional
        The limit (default the Dataset's ``max_parasitic_deg``).
    title : str, optional
    path : path-like, optional
        Write the figure there (PNG, PDF or SVG by the suffix), atomically.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> ds = xr.Dataset({"reachable": (("z", "y", "x"), np.ones((1, 2, 2), bool)),
    ...     "parasitic_angle": (("z", "y", "x"), np.full((1, 2, 2), 0.01))},
    ...     coords={"z": [0.4], "y": [0.0, 0.01], "x": [0.0, 0.01]},
    ...     attrs={"max_parasitic_deg": 10.0, "design": "demo"})
    >>> len(plot_workspace(ds).axes)
    2
    """
    plt = _pyplot()
    sub, label = _case(ds, load_case)
    limit = float(ds.attrs.get("max_parasitic_deg", 10.0) if max_parasitic_deg is None
                  else max_parasitic_deg)
    _, _, _, c = _points(sub, view, limit)
    vmax = _colour_max(limit, view, c)
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    sc = _cloud(ax, sub, view, limit, vmax, _z_down(ds), 6.0)
    fig.colorbar(sc, ax=ax, shrink=0.7, pad=0.1, label="parasitic angle [deg]",
                 extend="max" if c.size and c.max() > vmax else "neither")
    what = ("limited by the actuators" if view == "actuators"
            else f"parasitic angle <= {limit:g} deg")
    ax.set_title(title or f"{ds.attrs.get('design', '')} workspace{', ' + label if label else ''}"
                 f"\n{what}", fontsize=10)
    if path is not None:
        from .ellipsoids import save_figure

        save_figure(fig, path)
    return fig


def plot_planes(ds: Any, load_case: str | None = None, planes: Sequence[int] | None = None,
                max_planes: int = 12, path: Any = None) -> Any:
    """Heat maps of the parasitic angle, one per plane, with the wavefront's stop points.

    Parameters
    ----------
    ds : xarray.Dataset
    load_case : str, optional
    planes : sequence of int, optional
        Plane indices (default: up to ``max_planes`` evenly spread).
    max_planes : int
    path : path-like, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> ds = xr.Dataset({"reachable": (("z", "y", "x"), np.ones((2, 2, 2), bool)),
    ...     "stop_reason": (("z", "y", "x"), np.zeros((2, 2, 2), np.int8)),
    ...     "parasitic_angle": (("z", "y", "x"), np.full((2, 2, 2), 0.01))},
    ...     coords={"z": [0.4, 0.41], "y": [0.0, 0.01], "x": [0.0, 0.01]},
    ...     attrs={"max_parasitic_deg": 10.0, "stop_reasons": "reachable not_converged"})
    >>> len(plot_planes(ds).axes)
    3
    """
    plt = _pyplot()
    sub, label = _case(ds, load_case)
    nz = sub.sizes["z"]
    if planes is None:
        count = min(nz, max_planes)
        planes = sorted({int(round(v)) for v in np.linspace(0, nz - 1, count)})
    planes = list(planes)
    cols = min(4, len(planes))
    rows = int(math.ceil(len(planes) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols + 1.2, 3.0 * rows + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    x, y = sub["x"].values * 1e3, sub["y"].values * 1e3
    par = np.degrees(sub["parasitic_angle"].values)
    finite = par[np.isfinite(par)]
    vmax = max(_colour_max(float(ds.attrs.get("max_parasitic_deg", 10.0)), "actuators",
                           finite), 1e-3)
    reasons = str(ds.attrs.get("stop_reasons", "")).split()
    code = np.asarray(sub["stop_reason"].values)
    extent = (x[0] - 0.5 * (x[1] - x[0] if len(x) > 1 else 1), x[-1] + 0.5 * (
        x[1] - x[0] if len(x) > 1 else 1), y[0] - 0.5 * (y[1] - y[0] if len(y) > 1 else 1),
        y[-1] + 0.5 * (y[1] - y[0] if len(y) > 1 else 1))
    im = None
    used: set[str] = set()
    for n, k in enumerate(planes):
        ax = axes[n // cols][n % cols]
        im = ax.imshow(par[k], origin="lower", extent=extent, cmap=_CMAP, vmin=0, vmax=vmax,
                       interpolation="nearest")
        for c, name in enumerate(reasons):
            if name in _REASON_COLOURS:
                jj, ii = np.nonzero(code[k] == c)
                if len(ii):
                    used.add(name)
                    ax.plot(x[ii], y[jj], "s", ms=2.5, color=_REASON_COLOURS[name],
                            label=name.replace("_", " "))
        ax.set_title(f"z = {float(sub['z'].values[k]) * 1e3:.0f} mm", fontsize=9)
        ax.set_aspect("equal")
    for n in range(len(planes), rows * cols):
        axes[n // cols][n % cols].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("x [mm]")
    for row in axes:
        row[0].set_ylabel("y [mm]")
    handles = {}
    for ax in fig.axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    if handles:
        # room below the x labels, so that the legend does not overlap them (before the
        # colour bar takes its share of the axes' room)
        fig.subplots_adjust(bottom=0.1 + 0.12 / rows)
        fig.legend(list(handles.values()), list(handles.keys()), loc="lower center",
                   bbox_to_anchor=(0.5, 0.0), ncol=min(4, len(handles)), fontsize=8,
                   title="wavefront stopped:", title_fontsize=8, frameon=False)
    if im is not None:
        fig.colorbar(im, ax=axes, shrink=0.8, label="parasitic angle [deg]")
    fig.suptitle(f"{ds.attrs.get('design', '')} workspace planes"
                 f"{', ' + label if label else ''}", fontsize=10)
    if path is not None:
        from .ellipsoids import save_figure

        save_figure(fig, path)
    return fig


def plot_load_cases(ds: Any, cases: Sequence[str] | None = None, view: str = "actuators",
                    max_parasitic_deg: float | None = None, path: Any = None) -> Any:
    """2 x 2 (or fewer) 3D clouds of several load cases on one colour scale (Figure 8).

    Parameters
    ----------
    ds : xarray.Dataset
        With a ``load_case`` dimension.
    cases : sequence of str, optional
        Up to four names (default: the paper's Figure 8 cases that are present, else the
        first four).
    view : {"actuators", "parasitic"}
    max_parasitic_deg : float, optional
    path : path-like, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    if "load_case" not in ds.dims:
        raise ValueError("plot_load_cases needs a Dataset with a load_case dimension")
    names = [str(v) for v in ds["load_case"].values]
    if cases is None:
        paper = [n for n in ("Fz10", "Fz50", "Fy10", "Fx10_Fz50") if n in names]
        cases = paper if len(paper) >= 2 else names[:4]
    cases = list(cases)[:4]
    limit = float(ds.attrs.get("max_parasitic_deg", 10.0) if max_parasitic_deg is None
                  else max_parasitic_deg)
    top = 0.0
    for name in cases:
        _, _, _, c = _points(ds.sel(load_case=name), view, limit)
        if c.size:
            top = max(top, float(np.max(c)))
    vmax = _colour_max(limit, view, np.array([top]))
    cols = 2 if len(cases) > 1 else 1
    rows = int(math.ceil(len(cases) / cols))
    fig = plt.figure(figsize=(6.0 * cols, 5.2 * rows))
    sc = None
    for n, name in enumerate(cases):
        ax = fig.add_subplot(rows, cols, n + 1, projection="3d")
        sub = ds.sel(load_case=name)
        sc = _cloud(ax, sub, view, limit, vmax, _z_down(ds), 3.0)
        ax.set_title(f"({'abcd'[n]}) {sub['load_label'].values}", fontsize=10)
    if sc is not None:
        fig.colorbar(sc, ax=fig.axes, shrink=0.6, label="parasitic angle [deg]",
                     extend="max" if top > vmax else "neither")
    fig.suptitle(f"{ds.attrs.get('design', '')}: load influence on the workspace", fontsize=11)
    if path is not None:
        from .ellipsoids import save_figure

        save_figure(fig, path)
    return fig
