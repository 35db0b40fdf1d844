"""Set-up of the whole test session.

With several workers (pytest-xdist, ``-n auto`` in pyproject.toml), the controller compiles
the kernels into numba's cache once before the workers start (``pcmkit.warmup``; a few
seconds when the cache is warm). Otherwise, on a cold cache, every worker and every
subprocess a test starts would compile the kernels on its own, in its own order, and a
kernel compiled with its callees in one process can differ in the last bits from one
loaded from the cache in another: tests that compare two processes' results bit by bit
(tests/workspace/test_resume.py) would see that. ``PCMKIT_TEST_WARMUP=0`` skips it
(tools/test-lowest: its selection compiles a part of the kernels and compares no two
processes).
"""

from __future__ import annotations

import os


def pytest_configure(config):
    if not getattr(config.option, "numprocesses", None) or hasattr(config, "workerinput"):
        return  # one process, or a worker: the controller has warmed the cache
    if os.environ.get("PCMKIT_TEST_WARMUP", "1") == "0":
        return
    from pcmkit.warmup import warmup

    warmup()
