"""Long GUI jobs in a child process: they hold no robot of the server and can be cancelled.

A workspace map can take minutes. Run in the server's process it would hold a robot (and
the interpreter) for that long; in a child process (``spawn``: a fresh interpreter that
loads the compiled kernels from the cache) it shares nothing with the page's solves, and
*cancel* ends it at once (``terminate``). No dash import here: the child loads only pcmkit.

Examples
--------
>>> from pcmkit.gui.jobs import running_jobs
>>> isinstance(running_jobs(), list)
True
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import threading
import time
from typing import Any

_LOCK = threading.Lock()
_JOBS: list[WorkspaceJob] = []


def _workspace_child(design: Any, kwargs: dict[str, Any], out: Any) -> None:
    """Child process: solve the workspace, report progress and the Dataset on ``out``."""
    try:
        import pcmkit
        from pcmkit.analysis.workspace import workspace_map

        robot = pcmkit.Robot(design)
        ds = workspace_map(robot, progress=lambda done, total: out.put(("progress", done, total)),
                           jobs=1, **kwargs)
        out.put(("done", ds.load()))
    except BaseException as exc:  # noqa: BLE001 - reported to the page
        out.put(("failed", f"{type(exc).__name__}: {exc}"))


class WorkspaceJob:
    """A workspace computation in a child process.

    Parameters
    ----------
    design : Design
        The design to map (pickled to the child).
    label : str
        What the page calls it (e.g. the design's name).
    **kwargs
        Passed to :func:`pcmkit.analysis.workspace.workspace_map` (``z``, ``step``, ``force``,
        ``moment``, ``max_radius``, ...).

    Attributes
    ----------
    status : dict
        ``state`` (``"starting"``, ``"running"``, ``"done"``, ``"failed"``,
        ``"cancelled"``), ``done`` and ``total`` planes, ``error``.
    result : xarray.Dataset or None
        The map once ``state`` is ``"done"``.

    Examples
    --------
    >>> import pcmkit
    >>> job = WorkspaceJob(pcmkit.load_design("keops-delta").design, "keops-delta",
    ...                    z=[0.46], step=0.04, max_radius=0.04)
    >>> job.wait(120) and job.status["state"], int(job.result["reachable"].sum()) > 0
    ('done', True)
    """

    def __init__(self, design: Any, label: str, **kwargs: Any) -> None:
        ctx = mp.get_context("spawn")
        self.label = label
        self.total = len(kwargs.get("z", ()))
        self.status: dict[str, Any] = {"state": "starting", "done": 0, "total": self.total}
        self.result: Any = None
        self.started = time.monotonic()
        self._queue = ctx.Queue()
        self._proc = ctx.Process(target=_workspace_child, args=(design, kwargs, self._queue),
                                 daemon=True, name="pcmkit-gui-workspace")
        self._proc.start()
        self._reader = threading.Thread(target=self._read, daemon=True,
                                        name="pcmkit-gui-workspace-reader")
        self._reader.start()
        with _LOCK:
            _JOBS.append(self)

    @property
    def running(self) -> bool:
        """True until the job is done, failed or cancelled."""
        return self.status["state"] in ("starting", "running")

    def _read(self) -> None:
        while self.running:
            try:
                msg = self._queue.get(timeout=0.2)
            except queue.Empty:
                if not self._proc.is_alive() and self.running:
                    self._finish({"state": "failed", "error": "the worker process ended "
                                  f"(exit code {self._proc.exitcode})"})
                continue
            except (EOFError, OSError):  # the queue closed by a cancel
                return
            if msg[0] == "progress":
                if self.running:
                    self.status = {"state": "running", "done": int(msg[1]),
                                   "total": int(msg[2])}
            elif msg[0] == "done":
                self.result = msg[1]
                self._finish({"state": "done", "done": self.total, "total": self.total})
            else:
                self._finish({"state": "failed", "error": msg[1]})
        self._proc.join(timeout=5)
        self._queue.close()  # frees its semaphores now, not at the server's exit

    def _finish(self, status: dict[str, Any]) -> None:
        with _LOCK:
            if not self.running:
                return
            self.status = status
            if self in _JOBS:
                _JOBS.remove(self)

    def cancel(self) -> bool:
        """End the job now (the child process is terminated); False if it had ended.

        Examples
        --------
        >>> import pcmkit
        >>> job = WorkspaceJob(pcmkit.load_design("keops-delta").design, "keops-delta",
        ...                    z=[0.44, 0.46, 0.48], step=0.005, max_radius=0.2)
        >>> job.cancel(), job.status["state"], job.running
        (True, 'cancelled', False)
        """
        if not self.running:
            return False
        self._finish({"state": "cancelled", "done": self.status.get("done", 0),
                      "total": self.total})
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=10)
        self._reader.join(timeout=5)
        return True

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until the job ends; True if it did within ``timeout`` seconds.

        Examples
        --------
        >>> import pcmkit
        >>> job = WorkspaceJob(pcmkit.load_design("keops-delta").design, "keops-delta",
        ...                    z=[0.46], step=0.04, max_radius=0.02)
        >>> job.wait(120), job.running
        (True, False)
        """
        self._reader.join(timeout)
        return not self.running


def running_jobs() -> list[WorkspaceJob]:
    """The jobs of the server that are still running (every page's).

    Returns
    -------
    list of WorkspaceJob

    Examples
    --------
    >>> import pcmkit
    >>> job = WorkspaceJob(pcmkit.load_design("keops-delta").design, "keops-delta",
    ...                    z=[0.46], step=0.04, max_radius=0.02)
    >>> job in running_jobs(), job.wait(120) and job not in running_jobs()
    (True, True)
    """
    with _LOCK:
        return [j for j in _JOBS if j.running]
