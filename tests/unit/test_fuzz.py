"""Fuzzing the command-line parsers and every file reader (issue 19).

For generated arguments and mutated files, ``pcmkit.cli.main`` (in-process) must end with
exit status 0 or 1 and a result, or 2 and one line ``pcmkit: error: ...`` (naming the file
for a bad file); never an exception escaping ``main`` (a traceback), never more than
``LIMIT_S`` seconds (a hang), and never a changed input file. The expensive computations
(trajectory solves, workspace maps, the rod solver, the comparison) are replaced by a stub
that marks the arguments as accepted: the parsers and readers are what is fuzzed here.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import os
import pathlib
import signal
import tempfile

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import pcmkit  # noqa: E402
from pcmkit.cli import main  # noqa: E402

LIMIT_S = 30  # per example: far above any accepted case here, far below a hang
# CI runs a few examples per test; PCMKIT_FUZZ_EXAMPLES=500 explores further
FUZZ = settings(max_examples=int(os.environ.get("PCMKIT_FUZZ_EXAMPLES", "25")), deadline=None,
                database=None,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


class Hang(Exception):
    """An example ran longer than LIMIT_S."""


class Accepted(Exception):
    """The stubbed computation was reached: every argument passed its checks."""


@contextlib.contextmanager
def bounded(seconds: int = LIMIT_S):
    def alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_cli(argv: list[str]) -> tuple[int | None, str, str]:
    """(exit status or None if the stub was reached, stdout, stderr) of ``pcmkit ARGV``."""
    out, err = io.StringIO(), io.StringIO()
    with bounded(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except Accepted:
            code = None
    return code, out.getvalue(), err.getvalue()


def check_outcome(code, err: str, names: tuple[str, ...] = ()) -> None:
    assert "Traceback" not in err
    assert code in (None, 0, 1, 2), (code, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert lines and lines[-1].startswith("pcmkit: error: "), err
        assert len([ln for ln in lines if ln.startswith("pcmkit: error: ")]) == 1, err
        if names:
            assert any(n in lines[-1] for n in names), (names, lines[-1])


@pytest.fixture
def stubs(monkeypatch):
    """The expensive computations raise Accepted; writers of big outputs write nothing."""
    import pcmkit.analysis.compare as compare
    import pcmkit.analysis.trajectory as tr
    import pcmkit.analysis.workspace as ws
    import pcmkit.io.paths as paths

    def accept(*args, **kwargs):
        raise Accepted

    for module, name in [(tr, "solve_trajectory"), (ws, "workspace_map"), (ws, "axis_range"),
                         (compare, "compare_orientation"), (pcmkit, "solve_rod"),
                         (paths, "write_path_csv")]:
        monkeypatch.setattr(module, name, accept)


# ----- argument strategies -----------------------------------------------------------------------

NUMBERS = st.one_of(
    st.sampled_from(["0", "-0", "1", "-1", "0.3", "1e-300", "1e-12", "1e-9", "1e9", "1e20",
                     "1e308", "-1e308", "1e400", "nan", "inf", "-inf", "", " ", "abc", "1,2",
                     "0x10", "1_000", "٣", "1e", "--", "0.05", "100", "1000000000"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**25, max_value=10**25).map(str),
)
VECTORS = st.lists(NUMBERS, min_size=0, max_size=5).map(",".join)


def _option_pairs(options: dict[str, st.SearchStrategy]) -> st.SearchStrategy:
    return st.lists(st.sampled_from(sorted(options)), unique=True, max_size=4).flatmap(
        lambda names: st.tuples(*[st.tuples(st.just(n), options[n]) for n in names]))


def _argv(head: list[str], pairs) -> list[str]:
    argv = list(head)
    for name, value in pairs:
        argv.append(f"{name}={value}")  # "=": a value starting with "-" stays a value
    return argv


@FUZZ
@given(pairs=_option_pairs({"--length": NUMBERS, "--radius": NUMBERS, "--youngs": NUMBERS,
                            "--poisson": NUMBERS, "--tip-force": VECTORS,
                            "--tip-moment": VECTORS, "--steps": NUMBERS}))
def test_rod_arguments(pairs, stubs):
    base = {"--length": "0.7", "--radius": "0.001", "--youngs": "58e9", "--poisson": "0.3",
            "--tip-force": "1,0,0"}
    base.update(dict(pairs))
    code, _, err = run_cli(_argv(["rod"], base.items()))
    check_outcome(code, err, tuple(dict(pairs)) or ("rod",))


@FUZZ
@given(command=st.sampled_from(["fk", "ik", "jacobian"]),
       pairs=_option_pairs({"--inputs": VECTORS, "--position": VECTORS, "--force": VECTORS,
                            "--moment": VECTORS, "--orientation": VECTORS}))
def test_solve_arguments(command, pairs):
    code, _, err = run_cli(_argv([command, "keops-delta"], pairs))
    check_outcome(code, err)


@FUZZ
@given(shape=st.sampled_from(["line-x", "circle", "point-to-point"]),
       pairs=_option_pairs({"--amplitude": NUMBERS, "--radius": NUMBERS, "--speed": NUMBERS,
                            "--acceleration": NUMBERS, "--dwell": NUMBERS,
                            "--sample-rate": NUMBERS, "--center": VECTORS, "--to": VECTORS}))
def test_path_arguments(shape, pairs, stubs):
    with tempfile.TemporaryDirectory() as d:
        head = ["path", "keops-delta", shape, "--out", f"{d}/p.csv"]
        if shape == "point-to-point" and "--to" not in dict(pairs):
            head += ["--to", "0.01,0,0.46"]
        code, _, err = run_cli(_argv(head, pairs))
    check_outcome(code, err, tuple(dict(pairs)) or ("--to", "--speed"))


@FUZZ
@given(pairs=_option_pairs({"--z": st.one_of(NUMBERS, st.tuples(NUMBERS, NUMBERS, NUMBERS).map(
    ":".join), NUMBERS.map("auto:{}".format)), "--step": NUMBERS, "--max-parasitic": NUMBERS,
    "--max-condition": NUMBERS, "--max-iterations": NUMBERS, "--max-radius": NUMBERS,
    "--seed-search": NUMBERS, "--jobs": NUMBERS, "--force": VECTORS}))
def test_workspace_arguments(pairs, stubs):
    pytest.importorskip("xarray")
    values = {"--z": "0.46", "--step": "0.02"}
    values.update(dict(pairs))
    with tempfile.TemporaryDirectory() as d:
        code, _, err = run_cli(_argv(["workspace", "keops-delta", "--out", f"{d}/ws.nc"],
                                     values.items()))
    check_outcome(code, err, tuple(dict(pairs)) or ("--z", "--step"))


@FUZZ
@given(pairs=_option_pairs({"--max-tracking-error": NUMBERS, "--max-lag": NUMBERS,
                            "--hosts": st.text(max_size=30)}))
def test_run_arguments(pairs, stubs):
    with tempfile.TemporaryDirectory() as d:
        sp = pathlib.Path(d) / "sp.csv"
        sp.write_text(SETPOINTS)
        code, _, err = run_cli(_argv(["run", "keops-delta", str(sp)], pairs))
    check_outcome(code, err)


# ----- file strategies ---------------------------------------------------------------------------

# rest to rest, within keops-delta's speed and acceleration: a file that pcmkit run accepts
SETPOINTS = ("t_s,rho_1_m,rho_2_m,rho_3_m\n" + "".join(
    f"{0.05 * k:.2f},{0.3 + 0.001 * (1 - math.cos(math.pi * k / 10)):.9f},0.3,0.3\n"
    for k in range(11)))
PATH = "t_s,x_m,y_m,z_m\n0,0,0,0.46\n0.5,0.002,0,0.46\n1,0.004,0,0.46\n"
IMU_CSV = "t_s,q0,q1,q2,q3\n" + "".join(f"{0.01 * k:.2f},1,0,0,0\n" for k in range(20))
MTMANAGER = pathlib.Path(__file__).resolve().parents[1] / "data" / "mtmanager_small.txt"
HARDWARE = ("timeout_s = 0.5\n[axis_defaults]\nunits_per_metre = 100000.0\nhoming_method = 35\n"
            "zero_offset = 0.3\n[[axes]]\nhost = \"10.0.0.1\"\n[[axes]]\nhost = \"10.0.0.2\"\n"
            "[[axes]]\nhost = \"10.0.0.3\"\n")

PIECES = st.sampled_from(["", ",", "\n", "\r", "\r\n", "\t", '"', "#", "nan", "inf", "-inf",
                          "1e308", "-1e308", "1e-300", "\ufeff", "\x00", "\xff", "//", "[",
                          "]", "=", "é", " ", "0", "-1", "1e400", "x" * 200_000])


@st.composite
def mutated(draw, text: str) -> bytes:
    """``text`` with a few edits: cut, insert, delete, duplicate lines, random bytes."""
    data = text.encode("utf-8")
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["cut", "insert", "delete", "dup", "bytes", "swap"]))
        at = draw(st.integers(0, len(data)))
        if kind == "cut":
            data = data[:at]
        elif kind == "insert":
            data = data[:at] + draw(PIECES).encode("utf-8", "surrogatepass") + data[at:]
        elif kind == "delete":
            data = data[:at] + data[at + draw(st.integers(1, 20)):]
        elif kind == "dup":
            lines = data.split(b"\n")
            k = draw(st.integers(0, max(len(lines) - 1, 0)))
            lines.insert(k, lines[k] if lines else b"")
            data = b"\n".join(lines)
        elif kind == "bytes":
            data = data[:at] + draw(st.binary(max_size=8)) + data[at:]
        else:
            data = data.replace(b",", b";") if draw(st.booleans()) else data.replace(b"\n",
                                                                                     b"\r")
    return data


def _fuzz_file(name: str, data: bytes, argv_for) -> None:
    with tempfile.TemporaryDirectory() as d:
        folder = pathlib.Path(d)
        path = folder / name
        path.write_bytes(data)
        digest = hashlib.sha256(data).hexdigest()
        code, _, err = run_cli(argv_for(path, folder))
        assert hashlib.sha256(path.read_bytes()).hexdigest() == digest, "input changed"
    check_outcome(code, err, (str(path),) if code == 2 else ())


@FUZZ
@given(data=mutated(SETPOINTS))
def test_setpoint_files_for_run(data):
    _fuzz_file("sp.csv", data, lambda p, d: ["run", "keops-delta", str(p), "--log",
                                             str(d / "run.csv")])


@FUZZ
@given(data=mutated(PATH))
def test_path_files_for_trajectory(data, stubs):
    _fuzz_file("path.csv", data, lambda p, d: ["trajectory", "keops-delta", str(p), "--out",
                                               str(d / "sp.csv")])


@FUZZ
@given(data=st.one_of(mutated(IMU_CSV), mutated(MTMANAGER.read_text(encoding="utf-8"))))
def test_imu_logs_for_compare(data, stubs, setpoint_table):
    _fuzz_file("imu.txt", data, lambda p, d: ["compare", "keops-delta", str(setpoint_table),
                                              str(p)])


@FUZZ
@given(data=mutated(HARDWARE))
def test_hardware_files_for_run(data, stubs):
    def argv(p, d):
        sp = d / "sp.csv"
        sp.write_text(SETPOINTS)
        return ["run", "keops-delta", str(sp), "--hardware", str(p)]

    _fuzz_file("rig.toml", data, argv)


def _design_text() -> str:
    from pcmkit.design import load_builtin, save_design

    with tempfile.TemporaryDirectory() as d:
        return save_design(load_builtin("keops-delta"),
                           pathlib.Path(d) / "k.toml").read_text(encoding="utf-8")


DESIGN = _design_text()


@FUZZ
@given(data=mutated(DESIGN))
def test_design_files_for_show(data):
    # show loads and validates the design without solving: the design reader alone
    _fuzz_file("design.toml", data, lambda p, d: ["show", str(p)])


@pytest.fixture(scope="module")
def setpoint_table(tmp_path_factory):
    """A set-point file of pcmkit trajectory (the pose columns), for compare."""
    from pcmkit.analysis import line, solve_trajectory

    robot = pcmkit.load_design("keops-delta")
    traj = solve_trajectory(robot, line(robot.home_solution().position, "x", 0.005,
                                        dwell=0.2), rate=50.0)
    path = tmp_path_factory.mktemp("fuzz") / "traj.csv"
    traj.write_csv(path)
    return path


@FUZZ
@given(data=st.data())
def test_setpoint_tables_for_compare(data, setpoint_table, stubs):
    blob = data.draw(mutated(setpoint_table.read_text()))
    _fuzz_file("traj.csv", blob, lambda p, d: ["compare", "keops-delta", str(p),
                                               str(MTMANAGER)])


def test_every_reader_is_fuzzed():
    """A reader added later must be added here too (the readers of pcmkit.io and drivers).

    ``read_setpoint_text`` is the file half of both set-point readers (fuzzed above)."""
    import pcmkit.drivers.setpoints as sp
    import pcmkit.hardware.config as hw
    import pcmkit.io.imu as imu
    import pcmkit.io.paths as paths

    readers = {f"{m.__name__}.{n}" for m in (paths, imu, sp, hw) for n in dir(m)
               if n.startswith(("read_", "load_")) and callable(getattr(m, n))
               and getattr(getattr(m, n), "__module__", "") == m.__name__}
    covered = {"pcmkit.io.paths.read_path_csv", "pcmkit.io.paths.read_setpoints_csv",
               "pcmkit.io.paths.read_text", "pcmkit.io.paths.read_setpoint_text",
               "pcmkit.io.imu.read_imu",
               "pcmkit.io.imu.read_mtmanager", "pcmkit.io.imu.read_imu_csv",
               "pcmkit.drivers.setpoints.read_setpoints", "pcmkit.hardware.config.load_hardware"}
    assert readers <= covered, readers - covered
