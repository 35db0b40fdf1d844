"""A notice on stderr while numba compiles pcmkit's kernels, silent when its cache is warm.

numba compiles a kernel on its first call when its on-disk cache holds no machine code for
it (a fresh install, a new numba, changed kernel sources) and loads it in milliseconds
afterwards. The compile takes tens of seconds: without a word the first solve looks hung.
numba reports every compile as a ``numba:compile`` event, and a cache hit raises none, so
this listener prints one line when the first pcmkit kernel starts compiling, a dot for each
kernel compiled on the way as progress, and the CPU seconds each entry kernel took.

Nothing here changes what is compiled. ``pcmkit warmup`` compiles everything once.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

from numba.core import event

#: CPU seconds each entry kernel takes to compile on an empty cache (with the kernels it
#: calls), as ``python benchmarks/bench_cold_start.py`` measures them; the notice's estimate.
ESTIMATE_S: dict[str, float] = {
    "newton_solve": 45.0,
    "plane_wavefront": 53.0,
    "robot_linearize": 30.0,
    "sv_extremes": 12.0,
    "integrate_with_transition": 6.0,
    "sv_all": 4.0,
    "solution_summary": 4.0,
    "sensitivity_solve": 3.0,
}

#: what the notice calls an entry kernel (its function name otherwise)
LABEL: dict[str, str] = {
    "newton_solve": "the Newton solver",
    "plane_wavefront": "the workspace wavefront",
    "robot_linearize": "the robot residual and Jacobian",
    "sv_extremes": "the extreme singular values",
    "sv_all": "the singular values",
    "integrate_with_transition": "the single-rod shooting",
    "solution_summary": "the solution summary",
    "sensitivity_solve": "the sensitivities",
    "rod_shapes": "the rod shapes",
}


class CompileNotice(event.Listener):
    """Prints what numba compiles of pcmkit, to ``stream`` (stderr by default).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> notice = CompileNotice(out)
    >>> notice.started, notice.compiled
    (False, 0)
    """

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream
        self._stack: list[tuple[bool, float]] = []
        self.started = False  # the first line was printed
        self.compiled = 0  # pcmkit kernels compiled in this process

    @property
    def stream(self) -> TextIO:
        """Where the notice goes: the stream given, else the current ``sys.stderr``."""
        return self._stream if self._stream is not None else sys.stderr

    def on_start(self, ev: event.Event) -> None:  # noqa: D102 - numba's Listener API
        name, ours = _kernel(ev)
        top = not self._stack
        if ours and top:
            if not self.started:
                self.started = True
                self._write(
                    "pcmkit: compiling the solver kernels once (numba caches them; later runs "
                    "start at once, and `pcmkit warmup` compiles all of them ahead)\n")
            est = ESTIMATE_S.get(name)
            about = f", about {est:.0f} s of CPU" if est else ""
            self._write(f"pcmkit:   {LABEL.get(name, name)}{about} ")
        elif ours:
            self._write(".")
        self._stack.append((ours and top, time.process_time()))

    def on_end(self, ev: event.Event) -> None:  # noqa: D102 - numba's Listener API
        top_of_ours, t0 = self._stack.pop()
        if _kernel(ev)[1]:
            self.compiled += 1
        if top_of_ours:
            self._write(f" {time.process_time() - t0:.0f} s\n")

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):  # a closed or broken stderr must not fail a solve
            pass


def _kernel(ev: event.Event) -> tuple[str, bool]:
    """(function name, is it pcmkit's) of a numba:compile event."""
    disp = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
    func = getattr(disp, "py_func", None)
    module = getattr(func, "__module__", "") or ""
    return getattr(func, "__name__", "?"), module.startswith("pcmkit.")


_NOTICE: CompileNotice | None = None


def install() -> CompileNotice | None:
    """Register the notice once per process (not if PCMKIT_COMPILE_NOTICE=0).

    Examples
    --------
    >>> install() is install()
    True
    """
    global _NOTICE
    if _NOTICE is None and os.environ.get("PCMKIT_COMPILE_NOTICE", "1") != "0":
        _NOTICE = CompileNotice()
        event.register("numba:compile", _NOTICE)
    return _NOTICE
