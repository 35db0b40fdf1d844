"""Server-side state of the GUI: robots by design key, one :class:`Session` per page load,
one :class:`DriverSlot` per design and driver kind.

Solutions and trajectories stay in the server process (they are large); the page holds only
a session id (a ``dcc.Store``) and small values. Drivers are live objects that move axes:
they belong to the server's registry (:func:`driver_slot`), not to a page, so a reload or a
forgotten session never leaves a driver without an owner, and :func:`stop_all` reaches every
one of them.

Examples
--------
>>> from pcmkit.gui.state import session
>>> s = session("doc-example")
>>> s is session("doc-example"), s.last is None
(True, True)
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import pcmkit

MAX_SESSIONS = 32
MAX_ROBOTS = 16
_LOCK = threading.RLock()
_STATUS_LOCK = threading.RLock()  # a slot's status and its worker's end change together
_SESSIONS: OrderedDict[str, Session] = OrderedDict()
_EVICTED: OrderedDict[str, None] = OrderedDict()  # ids of forgotten sessions (bounded)
_ROBOTS: OrderedDict[str, tuple[Any, Any]] = OrderedDict()
_SOLVE_LOCKS: dict[int, threading.RLock] = {}
_JOB_ROBOTS: OrderedDict[str, tuple[Any, threading.RLock]] = OrderedDict()
_DRIVERS: dict[tuple[str, str], DriverSlot] = {}


def solve_lock(robot: Any) -> threading.RLock:
    """One lock per robot: solves of one Robot (shared by all pages) never overlap."""
    with _LOCK:
        return _SOLVE_LOCKS.setdefault(id(robot), threading.RLock())


@dataclass
class Session:
    """What one browser page has on the server.

    Attributes
    ----------
    design_key : str or None
        The design of ``last`` (a built-in name, a file path or ``upload:<sha1>``).
    figure_key : str or None
        The design the page's 3D figure was built for (None: send a full figure).
    last : Solution or None
        The last valid (converged, within limits) solution: the warm start of the next solve.
    shown : Solution or None
        The solution on the page (``last``, or a trajectory point): the fields show it.
    traj, traj_solutions, traj_key, traj_label
        The current trajectory, its solutions, the design it was solved for, its source.
    imu_log, imu_label
        The uploaded IMU log (compared again when the offset fields change) and its name.
    hardware, hardware_label
        The uploaded hardware file (a validated :class:`pcmkit.hardware.HardwareConfig`,
        used by the dryve D1 driver) and its file name.
    ws, ws_label, ws_job
        The workspace Dataset shown, where it came from, the background computation
        (a :class:`pcmkit.gui.jobs.WorkspaceJob`).
    restored : bool
        The page's earlier session was forgotten (too many pages): the page must be told.
    drv_note : dict or None
        The page's last driver action error (``slot``, the slot's status ``version`` then,
        ``text``, ``id``): shown instead of the status until the driver's status changes.
    modes : tuple or None
        The vibration modes listed (design key, the solution, :class:`Modes`), which the
        mode animation draws.
    """

    design_key: str | None = None
    figure_key: str | None = None
    last: Any = None
    shown: Any = None
    traj: Any = None
    traj_solutions: tuple = ()
    traj_key: str | None = None
    traj_label: str = ""
    imu_log: Any = None
    imu_label: str = ""
    hardware: Any = None
    hardware_label: str = ""
    ws: Any = None
    ws_label: str = ""
    ws_job: Any = None
    restored: bool = False
    drv_note: dict[str, Any] | None = None
    modes: Any = None
    lock: threading.RLock = field(default_factory=threading.RLock)


def session(sid: str) -> Session:
    """The session of a page (created on first use; the oldest are forgotten)."""
    with _LOCK:
        s = _SESSIONS.get(sid)
        if s is None:
            s = _SESSIONS[sid] = Session(restored=_EVICTED.pop(sid, 0) is None)
            while len(_SESSIONS) > MAX_SESSIONS:
                gone, old = _SESSIONS.popitem(last=False)
                _EVICTED[gone] = None
                while len(_EVICTED) > 64 * MAX_SESSIONS:
                    _EVICTED.popitem(last=False)
                if old.ws_job is not None:
                    old.ws_job.cancel()  # nobody can see its result any more
        else:
            _SESSIONS.move_to_end(sid)
        return s


def upload_key(text: str) -> str:
    """The key of an uploaded design text."""
    return "upload:" + hashlib.sha1(text.encode()).hexdigest()[:16]


def add_robot(key: str, robot: Any) -> tuple[Any, Any]:
    """Cache a robot with its unloaded home solution (solved here, cold)."""
    with solve_lock(robot):
        home = robot.forward(robot.home_inputs)
    if not home.converged:
        raise ValueError(f"the design's home pose does not converge: {home.message}")
    with _LOCK:
        _ROBOTS[key] = (robot, home)
        while len(_ROBOTS) > MAX_ROBOTS:
            _ROBOTS.popitem(last=False)
    return robot, home


def get_robot(key: str) -> tuple[Any, Any]:
    """The robot and its home solution for a design key (built-in or file: loaded here)."""
    with _LOCK:
        hit = _ROBOTS.get(key)
    if hit is not None:
        return hit
    if key.startswith("upload:"):
        raise KeyError("the uploaded design is no longer in the server's memory; upload it again")
    return add_robot(key, pcmkit.load_design(key))


def load_uploaded_design(text: str, filename: str) -> str:
    """Validate an uploaded TOML design; returns its key (raises DesignError / ValueError)."""
    from pcmkit.design import loads_design

    key = upload_key(text)
    with _LOCK:
        if key in _ROBOTS:
            return key
    design = loads_design(text, source=filename or "upload.toml")
    add_robot(key, pcmkit.Robot(design))
    return key


def display_scale(unit: str) -> tuple[float, str]:
    """Factor and unit shown in the page for an input unit ("m" -> mm, "rad" -> deg)."""
    return (1000.0, "mm") if unit == "m" else (float(np.degrees(1.0)), "deg")


def job_robot(key: str) -> tuple[Any, threading.RLock]:
    """A second Robot of a design, with its own lock, for long jobs (trajectories, IMU).

    Interactive solves use :func:`get_robot`'s instance under :func:`solve_lock`; a job on
    this one never makes them wait.

    Examples
    --------
    >>> robot, lock = job_robot("keops-delta")
    >>> robot is get_robot("keops-delta")[0], robot.design is get_robot("keops-delta")[0].design
    (False, True)
    """
    with _LOCK:
        hit = _JOB_ROBOTS.get(key)
    if hit is not None:
        return hit
    design = get_robot(key)[0].design
    with _LOCK:
        hit = _JOB_ROBOTS.setdefault(key, (pcmkit.Robot(design), threading.RLock()))
        while len(_JOB_ROBOTS) > MAX_ROBOTS:
            _JOB_ROBOTS.popitem(last=False)
    return hit


@dataclass
class DriverSlot:
    """The server's owner of one driver: one per design key and driver kind.

    Attributes
    ----------
    design_key, kind : str
        What the slot is for (``kind``: ``"sim"`` or ``"dryve"``).
    driver : Driver or None
        The connected driver, if any.
    label : str
        How it was opened (simulator, or the controllers' addresses).
    thread : threading.Thread or None
        The worker of the current home or run.
    status : dict
        What the driver does (``state``, ``k``/``n`` of a run, reported ``positions``...).
    working : bool
        A worker was started and has not written its last status yet (see :meth:`start`).
    version : int
        Counts the assignments to ``status`` (a page redraws the status only when it changed,
        so a message it shows is not overwritten by the same state).
    lock : threading.RLock
        Serialises connect / home / run decisions on this slot.

    Examples
    --------
    >>> slot = DriverSlot("keops-delta", "sim")
    >>> slot.busy, slot.version
    (False, 0)
    >>> slot.status = {"state": "homed"}
    >>> slot.version
    1
    """

    design_key: str
    kind: str
    driver: Any = None
    label: str = ""
    thread: threading.Thread | None = None
    status: dict[str, Any] = field(default_factory=lambda: {"state": "disconnected"})
    lock: threading.RLock = field(default_factory=threading.RLock)
    version: int = 0
    working: bool = False

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "status":
            with _STATUS_LOCK:
                object.__setattr__(self, "version", getattr(self, "version", 0) + 1)
                object.__setattr__(self, name, value)
            return
        object.__setattr__(self, name, value)

    def mark_stop_requested(self) -> bool:
        """Show "stop requested" while a home or run is in progress; call before the stop.

        The worker's last status (aborted, completed) is written after the driver saw the
        stop, so it replaces this one; a status the worker wrote before (it had finished) is
        kept. Returns whether the mark was made.

        Examples
        --------
        >>> slot = DriverSlot("keops-delta", "sim")
        >>> slot.mark_stop_requested(), slot.status["state"]  # idle: nothing to stop
        (False, 'disconnected')
        """
        with _STATUS_LOCK:
            if not self.working:
                return False
            self.status = {**self.status, "state": "stop requested"}
            return True

    def start(self, work: Any) -> None:
        """Run ``work()`` in the slot's worker thread; the status it returns is the last one.

        Examples
        --------
        >>> slot = DriverSlot("keops-delta", "sim")
        >>> slot.start(lambda: {"state": "homed"}); slot.thread.join()
        >>> slot.status["state"], slot.working
        ('homed', False)
        """
        def target() -> None:
            final = {"state": "aborted", "error": "the worker ended without a status"}
            try:
                final = work()
            finally:
                with _STATUS_LOCK:
                    self.status = final
                    self.working = False

        with _STATUS_LOCK:
            self.working = True
        self.thread = threading.Thread(target=target, daemon=True, name="pcmkit-gui-driver")
        self.thread.start()

    @property
    def busy(self) -> bool:
        """True while a home or a run is in progress."""
        return self.thread is not None and self.thread.is_alive()


def driver_slot(design_key: str, kind: str) -> DriverSlot:
    """The registry's slot of a design and driver kind (created empty on first use).

    Examples
    --------
    >>> a = driver_slot("doc-design", "sim")
    >>> a is driver_slot("doc-design", "sim"), a.status["state"]
    (True, 'disconnected')
    """
    with _LOCK:
        return _DRIVERS.setdefault((design_key, kind), DriverSlot(design_key, kind))


def driver_slots() -> list[DriverSlot]:
    """Every slot of the registry.

    Examples
    --------
    >>> driver_slot("doc-design", "sim") in driver_slots()
    True
    """
    with _LOCK:
        return list(_DRIVERS.values())


def stop_all() -> list[str]:
    """Send ``stop()`` to every connected driver of the server; what was stopped, one line each.

    A driver that cannot be reached is reported, and the others are still stopped.

    Examples
    --------
    >>> isinstance(stop_all(), list)
    True
    """
    done = []
    for slot in driver_slots():
        drv = slot.driver
        if drv is None:
            continue
        name = f"{slot.design_key} ({slot.label or slot.kind})"
        slot.mark_stop_requested()  # before the stop: the worker's last status replaces it
        try:
            drv.stop()  # thread-safe: a run in progress aborts
        except Exception as exc:  # noqa: BLE001 - the other drivers must still be stopped
            done.append(f"{name}: stop failed: {exc}")
            continue
        done.append(f"{name}: stop sent")
    return done
