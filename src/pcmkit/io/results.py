"""Result files: workspace Datasets as NetCDF, reachable points as CSV or Parquet, and the
per-plane store that lets an interrupted workspace run resume.

Every writer writes a temporary file next to its target and renames it onto the target
(:func:`os.replace`), so an interrupted run never leaves a half-written file behind.

xarray and h5netcdf (NetCDF), pandas (CSV, Parquet) and pyarrow (Parquet) come with the
``workspace`` extra; they are imported only by the functions that need them.

Examples
--------
>>> import pathlib, tempfile
>>> import numpy as np
>>> with tempfile.TemporaryDirectory() as d:
...     store = PlaneStore(pathlib.Path(d) / "parts", {"step": 0.01})
...     store.write("00_0001", {"x": np.arange(3)})
...     store.keys(), store.read("00_0001")["x"].tolist()
(['00_0001'], [0, 1, 2])
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._files import publish
from ..errors import PcmkitError

__all__ = [
    "PlaneStore",
    "StoreMismatchError",
    "points_table",
    "read_netcdf",
    "write_netcdf",
    "write_points",
]


# ---------------------------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------------------------


def _atomic_write(path: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(temporary_path)``, then rename the temporary file onto ``path``."""
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(dir=parent, prefix=f".{target.name}.",
                               suffix=f".tmp{target.suffix}")
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        publish(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return target


# ---------------------------------------------------------------------------------------------
# NetCDF
# ---------------------------------------------------------------------------------------------


def write_netcdf(ds: Any, path: str | os.PathLike, compress: bool = True) -> Path:
    """Write an xarray Dataset to a NetCDF-4 file atomically (h5netcdf engine).

    Parameters
    ----------
    ds : xarray.Dataset
    path : path-like
        The target file; replaced if it exists.
    compress : bool
        gzip-compress the numeric variables (NaN-filled maps shrink a lot).

    Returns
    -------
    pathlib.Path
        The written file.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import xarray as xr
    >>> ds = xr.Dataset({"a": ("x", [1.0, float("nan")])}, attrs={"design": "keops-delta"})
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = write_netcdf(ds, pathlib.Path(d) / "ws.nc")
    ...     back = read_netcdf(p)
    >>> back.attrs["design"], back["a"].values.tolist()[0]
    ('keops-delta', 1.0)
    """
    encoding = {}
    if compress:
        for name, var in ds.data_vars.items():
            if var.dtype.kind in "fiub" and var.ndim > 0:
                encoding[name] = {"zlib": True, "complevel": 4}

    def write(tmp: str) -> None:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)

    return _atomic_write(path, write)


def read_netcdf(path: str | os.PathLike) -> Any:
    """Read a NetCDF file fully into memory as an xarray Dataset (the file is closed after).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not a readable NetCDF/HDF5 file (the message names the file).
    """
    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    try:
        with xr.open_dataset(p, engine="h5netcdf") as ds:
            return ds.load()
    except (OSError, ValueError, TypeError, KeyError) as exc:
        raise ValueError(f"{p}: not a readable NetCDF file ({exc})") from None


# ---------------------------------------------------------------------------------------------
# tables of reachable points
# ---------------------------------------------------------------------------------------------


def points_table(ds: Any) -> Any:
    """The reachable points of a workspace Dataset as a pandas DataFrame (one row each).

    Columns: ``load_case`` (if the Dataset has several), ``x_m, y_m, z_m``, the inputs
    ``input_1 ... input_n`` (design units, named in the column: ``_m`` or ``_rad``), the
    platform quaternion ``q0 ... q3``, ``parasitic_angle_deg``, ``tilt_deg``,
    ``within_parasitic_limit``, ``JT_sv_1 ... JT_sv_3``, ``JT_condition_number``,
    ``ik_condition_number``, ``max_strain`` (largest over the rods), ``max_joint_tilt_deg`` and
    ``iterations``.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`pcmkit.analysis.workspace.workspace_map`.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    cases = list(ds["load_case"].values) if "load_case" in ds.dims else [None]
    units = str(ds.attrs.get("input_units", "")).split(",")
    frames = []
    for case in cases:
        sub = ds.sel(load_case=case) if case is not None else ds
        mask = np.asarray(sub["reachable"].values, dtype=bool)
        kk, jj, ii = np.nonzero(mask)
        cols: dict[str, NDArray] = {}
        if case is not None:
            cols["load_case"] = np.full(len(kk), str(case), dtype=object)
        cols["x_m"] = sub["x"].values[ii]
        cols["y_m"] = sub["y"].values[jj]
        cols["z_m"] = sub["z"].values[kk]
        inputs = sub["inputs"].values[kk, jj, ii]
        for n in range(inputs.shape[1]):
            unit = units[n] if n < len(units) and units[n] else "unit"
            cols[f"input_{n + 1}_{unit}"] = inputs[:, n]
        quat = sub["quaternion"].values[kk, jj, ii]
        for n in range(4):
            cols[f"q{n}"] = quat[:, n]
        cols["parasitic_angle_deg"] = np.degrees(sub["parasitic_angle"].values[kk, jj, ii])
        cols["tilt_deg"] = np.degrees(sub["tilt"].values[kk, jj, ii])
        cols["within_parasitic_limit"] = np.asarray(
            sub["within_parasitic_limit"].values[kk, jj, ii], dtype=bool)
        sv = sub["JT_singular_values"].values[kk, jj, ii]
        for n in range(sv.shape[1]):
            cols[f"JT_sv_{n + 1}"] = sv[:, n]
        cols["JT_condition_number"] = sub["JT_condition_number"].values[kk, jj, ii]
        cols["ik_condition_number"] = sub["ik_condition_number"].values[kk, jj, ii]
        cols["max_strain"] = np.nanmax(sub["max_strain"].values[kk, jj, ii], axis=-1,
                                       initial=-np.inf) if len(kk) else np.zeros(0)
        cols["max_joint_tilt_deg"] = (np.degrees(np.max(sub["joint_tilt"].values[kk, jj, ii],
                                                        axis=-1)) if len(kk) else np.zeros(0))
        cols["iterations"] = sub["iterations"].values[kk, jj, ii]
        frames.append(pd.DataFrame(cols))
    return pd.concat(frames, ignore_index=True)


def write_points(ds: Any, path: str | os.PathLike) -> Path:
    """Write the reachable points of a workspace Dataset as CSV or Parquet (by the suffix).

    Parameters
    ----------
    ds : xarray.Dataset
    path : path-like
        ``.csv`` or ``.parquet`` (Parquet needs pyarrow).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        For another suffix.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise ValueError(f"{p}: points table must be .csv or .parquet, got {p.suffix!r}")
    table = points_table(ds)
    if suffix == ".csv":
        return _atomic_write(p, lambda tmp: table.to_csv(tmp, index=False))
    return _atomic_write(p, lambda tmp: table.to_parquet(tmp, index=False))


# ---------------------------------------------------------------------------------------------
# per-plane store (resume)
# ---------------------------------------------------------------------------------------------


class StoreMismatchError(PcmkitError, ValueError):
    """A plane store exists but was written by a run with other parameters."""


class PlaneStore:
    """A directory of finished work units (one ``.npz`` file each) plus a manifest.

    A workspace run writes each finished plane here as it goes; a new run with the same
    parameters (the same manifest) reads the planes already there instead of computing them
    again. Every file is written atomically, so a killed run leaves only complete planes.

    Parameters
    ----------
    directory : path-like
        Created if missing.
    manifest : mapping
        JSON-serialisable description of the run. If the directory already holds a
        different manifest, :class:`StoreMismatchError` is raised (pass ``fresh=True`` to
        discard the old contents instead).
    fresh : bool
        Empty the directory first.
    """

    MANIFEST = "manifest.json"

    def __init__(self, directory: str | os.PathLike, manifest: Mapping[str, Any],
                 fresh: bool = False) -> None:
        self.directory = Path(directory)
        self.manifest = json.loads(json.dumps(dict(manifest), sort_keys=True))
        self.discarded: list[str] = []
        if fresh and self.directory.exists():
            self.remove()
        self.directory.mkdir(parents=True, exist_ok=True)
        mfile = self.directory / self.MANIFEST
        if mfile.exists():
            try:
                old = json.loads(mfile.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise StoreMismatchError(
                    f"{self.directory}: its {self.MANIFEST} cannot be read (damaged or "
                    f"truncated: {exc}), so its planes cannot be matched to this run") from None
            if old != self.manifest:
                raise StoreMismatchError(
                    f"{self.directory} holds planes of a run with other parameters")
            for stale in self.directory.glob(".*.tmp*"):  # left by a killed run
                stale.unlink(missing_ok=True)
        else:
            text = json.dumps(self.manifest, sort_keys=True, indent=1)
            _atomic_write(mfile, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))

    def _file(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def keys(self) -> list[str]:
        """Keys of the units stored so far, sorted."""
        return sorted(p.stem for p in self.directory.glob("*.npz")
                      if not p.name.startswith("."))

    def has(self, key: str) -> bool:
        """True if the unit ``key`` is stored."""
        return self._file(key).is_file()

    def write(self, key: str, arrays: Mapping[str, NDArray]) -> None:
        """Store one unit (a mapping of names to arrays) atomically."""
        data = {k: np.asarray(v) for k, v in arrays.items()}

        def write(tmp: str) -> None:
            with open(tmp, "wb") as fh:
                np.savez(fh, **data)

        _atomic_write(self._file(key), write)

    def read(self, key: str) -> dict[str, NDArray]:
        """Read one unit back (a dict of arrays)."""
        with np.load(self._file(key), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}

    def read_valid(self) -> dict[str, dict[str, NDArray]]:
        """Every unit that can be read back, by key; a damaged file is deleted (and so
        computed again), its key listed in :attr:`discarded`.

        Examples
        --------
        >>> import pathlib, tempfile
        >>> with tempfile.TemporaryDirectory() as d:
        ...     store = PlaneStore(pathlib.Path(d) / "parts", {"step": 0.01})
        ...     store.write("a", {"x": np.arange(3)})
        ...     _ = (pathlib.Path(d) / "parts" / "b.npz").write_bytes(b"PK\x03\x04 cut")
        ...     sorted(store.read_valid()), store.discarded
        (['a'], ['b'])
        """
        import zipfile

        good: dict[str, dict[str, NDArray]] = {}
        self.discarded: list[str] = []
        for key in self.keys():
            try:
                good[key] = self.read(key)
            except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile):
                self._file(key).unlink(missing_ok=True)
                self.discarded.append(key)
        return good

    def remove(self) -> None:
        """Delete the directory and everything in it."""
        shutil.rmtree(self.directory, ignore_errors=True)
