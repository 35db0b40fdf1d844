"""The GUI's driver slot: a stop never leaves "stop requested" on a worker that has ended.

The race: the stop is sent, the run's worker sees it at once and writes "aborted", and only
then the stop handler would mark the slot "stop requested" -- a status nothing replaces.
The fake driver below makes that order certain: its ``stop()`` returns only after the worker
has written its last status.
"""

from __future__ import annotations

import threading

import pytest

pytest.importorskip("dash")

from pcmkit.gui import state  # noqa: E402
from pcmkit.gui.panels.driver import _driver_action  # noqa: E402


class _StopFinishesTheRun:
    """Stands in for a driver whose run aborts (and reports it) before stop() returns."""

    def __init__(self, slot: state.DriverSlot) -> None:
        self.slot = slot
        self.stopped = threading.Event()

    def stop(self) -> None:
        self.stopped.set()
        self.slot.thread.join(timeout=30)  # the worker has written its last status
        assert not self.slot.thread.is_alive()


def _running_slot(name: str) -> tuple[state.DriverSlot, _StopFinishesTheRun]:
    slot = state.DriverSlot(name, "sim")
    drv = _StopFinishesTheRun(slot)
    slot.driver = drv
    started = threading.Event()

    def work() -> dict:
        slot.status = {"state": "running", "k": 3, "n": 10}
        started.set()
        drv.stopped.wait(timeout=30)
        return {"state": "aborted", "error": "run aborted: stop requested"}

    slot.start(work)
    assert started.wait(timeout=30)
    return slot, drv


def test_stop_button_keeps_the_workers_last_status():
    slot, _ = _running_slot("keops-delta")
    _driver_action(slot, None, "keops-delta", "drv-stop")
    assert slot.status["state"] == "aborted", slot.status
    assert not slot.working


def test_stop_all_keeps_the_workers_last_status(monkeypatch):
    slot, _ = _running_slot("keops-delta")
    monkeypatch.setattr(state, "driver_slots", lambda: [slot])
    done = state.stop_all()
    assert done == ["keops-delta (sim): stop sent"], done
    assert slot.status["state"] == "aborted", slot.status


def test_a_finished_worker_is_not_marked():
    slot = state.DriverSlot("keops-delta", "sim")
    slot.start(lambda: {"state": "run completed: 10 of 10 set-points"})
    slot.thread.join(timeout=30)
    assert not slot.mark_stop_requested()
    assert slot.status["state"].startswith("run completed")


@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")
def test_a_worker_that_raises_still_ends_the_slot():
    slot = state.DriverSlot("keops-delta", "sim")

    def boom() -> dict:
        raise KeyboardInterrupt  # not an Exception: the guard in the panel does not catch it

    slot.start(boom)
    slot.thread.join(timeout=30)
    assert not slot.working and slot.status["state"] == "aborted"
