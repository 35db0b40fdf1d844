"""The notice on stderr while numba compiles pcmkit's kernels, and its silence on a warm cache."""

from __future__ import annotations

import io
import os
import subprocess
import sys

from numba import njit
from numba.core import event

from pcmkit.rod._compile_notice import CompileNotice


def _jitted(module: str):
    """A fresh numba function that claims to live in ``module`` (nothing cached)."""

    def inner(x):
        return x + 1.0

    inner.__module__ = module
    inner_j = njit(inner)

    def outer(x):
        return inner_j(x) * 2.0

    outer.__module__ = module
    return njit(outer)


def test_notice_names_the_entry_kernel_dots_for_nested_and_times_it():
    out = io.StringIO()
    notice = CompileNotice(out)
    f = _jitted("pcmkit.fake_kernels")
    with event.install_listener("numba:compile", notice):
        assert f(1.0) == 4.0
        first = out.getvalue()
        assert f(2.0) == 6.0  # compiled already: nothing more
    lines = first.splitlines()
    assert lines[0].startswith("pcmkit: compiling the solver kernels once")
    assert lines[1].startswith("pcmkit:   outer ")
    assert "." in lines[1] and lines[1].endswith(" s")  # the nested kernel's dot, the time
    assert len(lines) == 2
    assert out.getvalue() == first
    assert notice.compiled == 2


def test_notice_ignores_functions_that_are_not_pcmkit_kernels():
    out = io.StringIO()
    f = _jitted("someone_elses_module")
    with event.install_listener("numba:compile", CompileNotice(out)):
        f(1.0)
    assert out.getvalue() == ""


def test_notice_survives_a_closed_stderr():
    out = io.StringIO()
    out.close()
    f = _jitted("pcmkit.fake_kernels")
    with event.install_listener("numba:compile", CompileNotice(out)):
        assert f(1.0) == 4.0


_SNIPPET = """
import numpy as np
from pcmkit.engine import kernels as K
A = np.array([[4.0, 1.0], [1.0, 3.0]]); piv = np.zeros(2, dtype=np.int64)
assert K.lu_factor(A, piv)
"""


def test_a_cold_cache_prints_the_notice_and_a_warm_one_nothing(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    env.pop("PCMKIT_COMPILE_NOTICE", None)
    cold = subprocess.run([sys.executable, "-c", _SNIPPET], env=env, capture_output=True,
                          text=True, timeout=600)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.startswith("pcmkit: compiling the solver kernels once"), cold.stderr
    assert "lu_factor" in cold.stderr
    warm = subprocess.run([sys.executable, "-c", _SNIPPET], env=env, capture_output=True,
                          text=True, timeout=600)
    assert warm.returncode == 0, warm.stderr
    assert warm.stderr == ""
    quiet = subprocess.run([sys.executable, "-c", _SNIPPET],
                           env=dict(env, NUMBA_CACHE_DIR=str(tmp_path / "other"),
                                    PCMKIT_COMPILE_NOTICE="0"),
                           capture_output=True, text=True, timeout=600)
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
