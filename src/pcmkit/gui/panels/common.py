"""What every panel of the GUI shares: the message box, uploads, units, the load fields.

Examples
--------
>>> from pcmkit.gui.panels.common import LOADS, msg_box
>>> LOADS
('fx', 'fy', 'fz', 'mx', 'my', 'mz')
>>> msg_box("loaded", "ok").className
'msg-ok'
"""

from __future__ import annotations

import base64
import pathlib
import tempfile
from typing import Any

from dash import html

from pcmkit.errors import PcmkitError

from ..state import display_scale

__all__ = ["EMPTY", "GRAPH_STYLE", "LOADS", "PANEL", "UploadError", "decode_upload",
           "input_scales", "msg_box", "with_temp_file"]

#: The load fields (force, moment components), ids ``load-fx`` ... ``load-mz``.
LOADS = ("fx", "fy", "fz", "mx", "my", "mz")
GRAPH_STYLE = {"height": "560px", "width": "100%"}
PANEL = {"border": "1px solid #ddd", "borderRadius": "6px", "padding": "8px",
         "marginBottom": "8px"}
#: What the trajectory, IMU and workspace plots say before there is something to show.
EMPTY = {"traj": "no trajectory: solve one or upload a path CSV",
         "imu": "no IMU log compared: upload one after solving the experiment's trajectory",
         "ws": "no workspace: open a NetCDF map or compute planes"}


def msg_box(text: str, kind: str = "error") -> html.Div:
    """A panel's message: red error, green ok or amber warning, scrolling when long.

    Parameters
    ----------
    text : str
        The message (line breaks kept).
    kind : {"error", "ok", "warn"}

    Returns
    -------
    dash.html.Div
        With class ``msg-<kind>`` (the browser tests look for it).

    Examples
    --------
    >>> msg_box("design not loaded").style["color"]
    '#b00020'
    """
    colour = {"error": "#b00020", "ok": "#1b5e20", "warn": "#8a6d00"}[kind]
    return html.Div(text, className=f"msg-{kind}", style={"color": colour,
                                                          "whiteSpace": "pre-wrap",
                                                          "maxHeight": "240px",
                                                          "overflowY": "auto"})


def decode_upload(contents: str, filename: str = "upload") -> str:
    """Text of a dcc.Upload's ``contents`` (data URL, base64).

    Parameters
    ----------
    contents : str
        ``"data:<type>;base64,<data>"`` as the upload component gives it.
    filename : str
        The uploaded file's name, for the message.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For a file that is not UTF-8 text: the message names the file, not the codec.

    Examples
    --------
    >>> decode_upload("data:text/plain;base64,YSA9IDE=", "a.toml")
    'a = 1'
    """
    _, data = contents.split(",", 1)
    raw = base64.b64decode(data)
    try:
        return raw.decode("utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{filename}: not a text file (byte {exc.start} is not UTF-8 text); "
                         "upload the TOML text file") from None


class UploadError(PcmkitError):
    """An uploaded file could not be read; the message names the file as uploaded."""


def with_temp_file(name: str, data: bytes, read: Any) -> Any:
    """``read(path)`` on a temporary file named like the upload.

    Parameters
    ----------
    name : str
        The uploaded file's name (only its last part is used).
    data : bytes
        The file's content.
    read : callable(path)
        A reader, e.g. :func:`pcmkit.io.read_path_csv`.

    Returns
    -------
    object
        What ``read`` returns.

    Raises
    ------
    UploadError
        Whatever ``read`` raised, with the upload's name instead of the server's temporary
        path.

    Examples
    --------
    >>> with_temp_file("a.txt", b"hello", lambda p: (p.name, p.read_text()))
    ('a.txt', 'hello')
    """
    safe = pathlib.Path(name or "upload").name or "upload"
    with tempfile.TemporaryDirectory(prefix="pcmkit-gui-") as d:
        path = pathlib.Path(d) / safe
        path.write_bytes(data)
        try:
            return read(path)
        except Exception as exc:  # noqa: BLE001 - re-raised with the upload's name
            text = str(exc).replace(str(path), safe).replace(str(d) + "/", "")
            raise UploadError(text.replace(str(d), "")) from exc


def input_scales(robot: Any) -> list[tuple[float, str]]:
    """Page scale and unit of each input (mm for guides, deg for arms).

    Parameters
    ----------
    robot : pcmkit.Robot

    Returns
    -------
    list of (float, str)
        Factor from the model's unit (m, rad) to the page's, and the page's unit.

    Examples
    --------
    >>> import pcmkit
    >>> input_scales(pcmkit.load_design("keops-delta"))[0]
    (1000.0, 'mm')
    """
    return [display_scale(u) for u in robot.input_units]
