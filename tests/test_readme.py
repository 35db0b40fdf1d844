"""The README runs as written: CI runs its set-up and test commands in a fresh environment, its
Python block converges, and its command lines run in order in an empty folder."""

from __future__ import annotations

import pathlib
import re
import shlex
import shutil
import socket
import subprocess
import sys
import time
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
# options whose value is a file a command writes
OUTPUT_OPTIONS = ("--out", "--plot", "--log", "--imu")


def _blocks(language: str | None = None) -> list[str]:
    blocks = re.findall(r"```(\w*)\n(.*?)```", README, re.S)
    return [body for lang, body in blocks if language is None or lang == language]


def _lines(block: str) -> list[str]:
    return [line.split("#")[0].strip() for line in block.splitlines()
            if line.split("#")[0].strip()]


def _readme_commands() -> list[str]:
    return _lines(_blocks("bash")[0])


def _command_lines() -> list[str]:
    """Every ``pcmkit ...`` line of the README's blocks after the set-up block, in order."""
    lines = [line for block in _blocks()[1:] for line in _lines(block)]
    return [line for line in lines if line.startswith("pcmkit ")]


def _ci_lines() -> list[str]:
    return [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()
            if line.strip() and not line.lstrip().startswith("#")]


def test_ci_runs_the_readme_setup_and_test_commands_in_a_fresh_environment():
    setup, test, main_job = _readme_commands()[:3]
    assert "-c requirements/lock.txt" in setup and "pcmkit warmup" in setup
    assert main_job.startswith("pcmkit ")
    ci = _ci_lines()
    venv = [k for k, line in enumerate(ci) if re.search(r"-m venv --clear (\S+) && \. \1/bin/"
                                                         r"activate$", line)]
    assert len(venv) == 1, "CI builds one fresh virtual environment and activates it"
    k = venv[0]
    assert ci[k + 1:k + 3] == [setup, test], "then exactly the README's two commands"
    # before: shell settings and the system packages the browser tests need; after: the
    # lowest versions the dependency ranges allow
    before, after = ci[:k], ci[k + 3:]
    assert all(line.startswith(("set ", "cd ", "if ! command -v chromium")) for line in before)
    assert after == ["tools/test-lowest"]


def test_main_job_of_the_readme_runs(capsys):
    from pcmkit.cli import main

    main_job = _readme_commands()[2]
    assert main(main_job.split()[1:]) == 0
    assert "converged" in capsys.readouterr().out


def test_python_block_runs_and_every_solve_converges():
    (block,) = _blocks("python")
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    solutions = {k: v for k, v in namespace.items() if hasattr(v, "converged")}
    assert {"sol", "ik", "pose"} <= set(solutions)
    assert all(s.converged for s in solutions.values()), {
        k: s.status for k, s in solutions.items()}


def _pcmkit() -> list[str]:
    script = pathlib.Path(sys.executable).with_name("pcmkit")
    found = str(script) if script.exists() else shutil.which("pcmkit")
    assert found, "the pcmkit command is not installed: python -m pip install -e ."
    return [found]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve_and_stop(argv: list[str], cwd: pathlib.Path) -> None:
    """Start ``pcmkit gui`` (which serves until stopped), fetch its page, stop it."""
    port = _free_port()  # not the README's 8050: a GUI may already be running there
    proc = subprocess.Popen([*argv, "--port", str(port)], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while True:
            assert proc.poll() is None, proc.stderr.read()
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
                    assert r.status == 200
                    break
            except OSError:
                assert time.monotonic() < deadline, "the GUI did not answer"
                time.sleep(0.5)
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_command_lines_run_in_order_in_an_empty_folder(tmp_path):
    lines = _command_lines()
    assert len(lines) > 15
    written = []
    for line in lines:
        argv = shlex.split(line)
        assert "[" not in line, f"not runnable as written: {line}"
        command = [*_pcmkit(), *argv[1:]]
        if argv[1] == "gui":
            _serve_and_stop(command, tmp_path)
            continue
        proc = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True,
                              timeout=900)
        assert proc.returncode == 0, f"{line}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
        written += [argv[k + 1] for k, a in enumerate(argv[:-1]) if a in OUTPUT_OPTIONS]
    assert {"path.csv", "setpoints.csv", "run.csv", "imu.txt", "compare.png"} <= set(written)
    for name in written:
        assert (tmp_path / name).exists(), f"{name} was not written"
    assert (tmp_path / "repro" / "report.md").is_file()
