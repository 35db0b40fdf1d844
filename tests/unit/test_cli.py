"""Tests of the command-line interface (:mod:`pcmkit.cli`).

Almost all tests call :func:`pcmkit.cli.main` in-process (fast); one runs ``python -m pcmkit``
in a subprocess. The first solve in a process JIT-compiles the kernels (cached on disk).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import pcmkit
from pcmkit.cli import main

SRC_DIR = Path(__file__).resolve().parents[2] / "src"
KEOPS_TOML = SRC_DIR / "pcmkit" / "design" / "builtin" / "keops-delta.toml"
FK_KEYS = (
    "converged",
    "message",
    "iterations",
    "residual_norm",
    "inputs",
    "position",
    "quaternion",
    "parasitic_angle_deg",
    "tilt_deg",
    "max_strain",
)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """Run ``pcmkit argv...`` in-process; return (exit status, stdout, stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    """Run with ``--json``; check that stdout is exactly one strict JSON object."""
    code, out, err = run(capsys, *argv, "--json")
    assert out.count("\n") == 1, out
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-finite JSON {c}"))
    assert isinstance(data, dict)
    return code, data


def assert_usage_error(code: int, out: str, err: str, *words: str) -> None:
    """Exit 2, nothing on stdout, one line ``pcmkit: error: ...`` naming ``words``."""
    assert code == 2
    assert out == ""
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pcmkit: error: "), err
    for word in words:
        assert word in lines[0], (word, err)


# ---------------------------------------------------------------------------------------------
# designs, show, version
# ---------------------------------------------------------------------------------------------


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"pcmkit {pcmkit.__version__}"


def test_designs_lists_all_builtins_and_marks_default(capsys):
    code, out, err = run(capsys, "designs")
    assert code == 0 and err == ""
    lines = out.splitlines()
    for name in pcmkit.builtin_designs():
        line = next(ln for ln in lines if ln.startswith(name + " "))
        assert pcmkit.load_design(name).design.description in line
    keops = next(ln for ln in lines if ln.startswith("keops-delta "))
    assert "*" in keops
    assert "default" in out


def test_show_text_states_units(capsys):
    code, out, _ = run(capsys, "show", "rotational-delta")
    assert code == 0
    assert "rotational-delta" in out
    assert "rad" in out and "deg" in out
    assert "[-30, 90] deg" in out
    assert "nitinol" in out and "kirchhoff" in out and "spherical" in out


@pytest.mark.parametrize("name", pcmkit.builtin_designs())
def test_show_json_every_builtin(capsys, name):
    code, data = run_json(capsys, "show", name)
    assert code == 0
    robot = pcmkit.load_design(name)
    assert data["name"] == name
    assert data["n_inputs"] == robot.n_inputs == len(data["actuators"])
    assert data["n_rods"] == robot.n_rods == len(data["rods"])
    assert data["input_units"] == list(robot.input_units)
    assert data["principal"] == robot.design.principal
    assert data["model"]["rod_model"] in ("kirchhoff", "cosserat")
    for act, limits in zip(data["actuators"], robot.input_limits, strict=True):
        assert act["limits"] == pytest.approx(limits.tolist())
        if act["unit"] == "rad":
            assert act["limits_deg"] == pytest.approx([math.degrees(x) for x in limits])
    for rod in data["rods"]:
        assert rod["material"] in data["materials"]


def test_show_json_rotational_degrees(capsys):
    _, data = run_json(capsys, "show", "rotational-delta")
    assert data["actuators"][0]["limits_deg"] == pytest.approx([-30.0, 90.0])
    assert data["actuators"][0]["home_deg"] == pytest.approx(45.0)
    assert data["home_inputs_deg"] == pytest.approx([45.0] * 3)


def test_show_accepts_a_toml_path(capsys):
    code, data = run_json(capsys, "show", str(KEOPS_TOML))
    assert code == 0
    assert data["name"] == "keops-delta"


# ---------------------------------------------------------------------------------------------
# fk / ik
# ---------------------------------------------------------------------------------------------


def test_fk_json(capsys):
    code, data = run_json(capsys, "fk", "keops-delta", "--inputs", "0.3,0.3,0.3")
    assert code == 0
    for key in FK_KEYS:
        assert key in data, key
    assert data["converged"] is True
    assert abs(data["position"][0]) < 1e-9 and abs(data["position"][1]) < 1e-9
    assert data["position"][2] > 0.3
    assert data["inputs"] == [0.3, 0.3, 0.3]
    assert len(data["quaternion"]) == 4
    assert data["input_units"] == ["m", "m", "m"]
    assert 0.0 < data["max_strain"] < 0.04


def test_fk_text_report(capsys):
    code, out, err = run(capsys, "fk", "--inputs", "0.3,0.3,0.3", "--force", "0,0,50")
    assert code == 0 and err == ""
    for word in ("keops-delta", "converged", "position", " m ", " mm", "quaternion",
                 "parasitic angle", "deg", "rad", "max strain", " %", "iterations", "residual"):
        assert word in out, word


def test_fk_negative_load_values(capsys):
    """"--force -1,0,0" (value starting with a minus) is taken as the option's value."""
    code, data = run_json(capsys, "fk", "--inputs", "0.3,0.3,0.3", "--force", "-1,0,0",
                          "--moment", "-0.01,0,0")
    assert code == 0 and data["converged"]
    assert data["force"] == [-1.0, 0.0, 0.0]
    assert data["moment"] == [-0.01, 0.0, 0.0]


def test_ik_recovers_fk_inputs(capsys):
    _, fk = run_json(capsys, "fk", "keops-delta", "--inputs", "0.3,0.3,0.3")
    position = ",".join(repr(x) for x in fk["position"])
    code, ik = run_json(capsys, "ik", "keops-delta", "--position", position)
    assert code == 0
    for key in FK_KEYS:
        assert key in ik, key
    assert ik["converged"] is True
    assert ik["inputs"] == pytest.approx([0.3, 0.3, 0.3], abs=1e-7)


def test_ik_text_report(capsys):
    code, out, _ = run(capsys, "ik", "--position", "0,0,0.46")
    assert code == 0
    assert "inverse kinematics" in out and "guide 1" in out and " mm" in out


def test_ik_stewart_gough_with_orientation(capsys):
    half = 0.05  # rotation of 0.1 rad about x
    q = [math.cos(half), math.sin(half), 0.0, 0.0]
    code, data = run_json(capsys, "ik", "stewart-gough", "--position", "0.01,0,0.47",
                          "--orientation", ",".join(repr(x) for x in q))
    assert code == 0 and data["converged"] is True
    assert data["position"] == pytest.approx([0.01, 0.0, 0.47], abs=1e-9)
    assert data["quaternion"] == pytest.approx(q, abs=1e-9)
    assert len(data["inputs"]) == 6
    assert data["input_units"] == ["m"] * 6


def test_ik_stewart_gough_text_without_orientation(capsys):
    code, out, _ = run(capsys, "ik", "stewart-gough", "--position", "0,0,0.48")
    assert code == 0
    assert "home orientation" in out
    assert "rotation angle" in out


def test_rotational_inputs_deg_equals_rad(capsys):
    code, by_deg = run_json(capsys, "fk", "rotational-delta", "--inputs-deg", "45,45,45")
    assert code == 0 and by_deg["converged"]
    rad = repr(math.radians(45.0))
    _, by_rad = run_json(capsys, "fk", "rotational-delta", "--inputs", f"{rad},{rad},{rad}")
    assert by_deg["inputs"] == pytest.approx([math.pi / 4] * 3, abs=1e-15)
    assert by_deg["position"] == pytest.approx(by_rad["position"], abs=1e-12)
    assert by_deg["input_units"] == ["rad"] * 3


def test_rotational_text_shows_deg_and_rad(capsys):
    code, out, _ = run(capsys, "fk", "rotational-delta", "--inputs-deg", "45,45,45")
    assert code == 0
    assert "0.785398163 rad = 45.000000 deg" in out


def test_fk_out_of_range_exits_1_with_reason(capsys):
    code, out, err = run(capsys, "fk", "keops-delta", "--inputs", "0.7,0.3,0.3")
    assert code == 1
    assert "NOT CONVERGED" in out
    assert "outside its range" in err and "Traceback" not in err


def test_fk_out_of_range_json_still_printed(capsys):
    code, data = run_json(capsys, "fk", "keops-delta", "--inputs", "0.7,0.3,0.3")
    assert code == 1
    assert data["converged"] is False
    assert "outside its range" in data["message"]
    assert data["position"] == [None, None, None]  # NaN -> null


# ---------------------------------------------------------------------------------------------
# rod
# ---------------------------------------------------------------------------------------------


def test_rod_small_load_matches_linear_beam_theory(capsys):
    length, radius, youngs, force = 0.7, 0.001, 58e9, 1e-4
    code, data = run_json(capsys, "rod", "--length", str(length), "--radius", str(radius),
                          "--youngs", str(youngs), "--poisson", "0.33",
                          "--tip-force", f"{force},0,0")
    assert code == 0 and data["converged"] is True
    for key in ("message", "iterations", "residual_norm", "tip_position", "tip_quaternion",
                "base_force", "base_moment", "max_strain"):
        assert key in data, key
    inertia = math.pi * radius**4 / 4
    expected = force * length**3 / (3 * youngs * inertia)
    assert data["tip_position"][0] == pytest.approx(expected, rel=1e-3)
    assert data["base_force"] == pytest.approx([force, 0.0, 0.0])


def test_rod_text_and_options(capsys):
    code, out, _ = run(capsys, "rod", "--length", "0.5", "--radius", "0.001", "--youngs",
                       "200e9", "--poisson", "0.3", "--tip-force", "0.1,0,0",
                       "--tip-moment", "0,0,0.001", "--model", "cosserat", "--steps", "100")
    assert code == 0
    for word in ("cosserat", "tip position", " mm", "deg", "rad", "max strain", " %"):
        assert word in out, word


# ---------------------------------------------------------------------------------------------
# bad arguments -> exit 2, one line on stderr
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["fk", "keops-delta", "--inputs", "0.3,0.3"],
         ["--inputs: expected 3 numbers for keops-delta, got 2"]),
        (["fk", "keops-delta", "--inputs", "0.3,abc,0.3"], ["--inputs", "abc", "not a number"]),
        (["fk", "keops-delta", "--inputs", "0.3,nan,0.3"], ["--inputs", "finite"]),
        (["fk", "keops-delta", "--inputs", "0.3,inf,0.3"], ["--inputs", "finite"]),
        (["fk", "keops-delta", "--inputs", "0.3,,0.3"], ["--inputs", "missing"]),
        (["fk", "keops-delta", "--inputs", "0.3,0.3,0.3", "--force", "1,2"], ["--force"]),
        (["fk", "keops-delta", "--inputs", "0.3,0.3,0.3", "--moment", "x,0,0"], ["--moment"]),
        (["fk", "keops-delta", "--inputs-deg", "1,2,3"], ["--inputs-deg", "rotary"]),
        (["fk", "rotational-delta", "--inputs-deg", "45,45"], ["--inputs-deg", "expected 3"]),
        (["fk", "keops-delta"], ["--inputs"]),
        (["fk", "--inputs", "1,2,3", "--inputs-deg", "1,2,3"], ["--inputs-deg", "--inputs"]),
        (["fk", "no-such-robot", "--inputs", "0.3,0.3,0.3"], ["no-such-robot", "builtin"]),
        (["show", "no-such-robot"], ["no-such-robot"]),
        (["ik", "keops-delta", "--position", "0,0"], ["--position", "expected 3"]),
        (["ik", "keops-delta", "--position", "0,0,0.4", "--orientation", "1,0,0,0"],
         ["--orientation", "position only"]),
        (["ik", "stewart-gough", "--position", "0,0,0.4", "--orientation", "1,0,0"],
         ["--orientation", "expected 4"]),
        (["ik", "stewart-gough", "--position", "0,0,0.4", "--orientation", "0.9,0.1,0,0"],
         ["--orientation", "unit", "did you mean"]),
        (["ik", "keops-delta"], ["--position"]),
        (["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.3",
          "--tip-force", "1,0"], ["--tip-force"]),
        (["rod", "--length", "-0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.3",
          "--tip-force", "1,0,0"], ["--length", "must be in"]),
        (["rod", "--length", "nan", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.3",
          "--tip-force", "1,0,0"], ["--length", "must be in"]),
        (["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.7",
          "--tip-force", "1,0,0"], ["--poisson"]),
        (["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.3",
          "--tip-force", "1,0,0", "--model", "euler"], ["--model"]),
        (["rod", "--length", "0.7"], ["required"]),
        (["no-such-command"], ["no-such-command"]),
        ([], ["COMMAND"]),
    ],
)
def test_bad_arguments_exit_2(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert_usage_error(code, out, err, *words)


def test_bad_arguments_exit_2_in_json_mode(capsys):
    code, out, err = run(capsys, "fk", "keops-delta", "--inputs", "0.3,0.3", "--json")
    assert_usage_error(code, out, err, "--inputs")


def test_design_file_negative_radius(capsys, tmp_path):
    text = KEOPS_TOML.read_text(encoding="utf-8")
    assert "radius = 0.001" in text
    path = tmp_path / "bad-radius.toml"
    path.write_text(text.replace("radius = 0.001", "radius = -0.001"), encoding="utf-8")
    code, out, err = run(capsys, "fk", str(path), "--inputs", "0.3,0.3,0.3")
    assert_usage_error(code, out, err, "bad-radius.toml", "radius")


def test_design_file_several_problems_one_line(capsys, tmp_path):
    text = KEOPS_TOML.read_text(encoding="utf-8")
    text = text.replace("radius = 0.001", "radius = -0.001")
    text = text.replace("rod_length = 0.7", "rod_length = -0.7")
    path = tmp_path / "bad-two.toml"
    path.write_text(text, encoding="utf-8")
    code, out, err = run(capsys, "show", str(path))
    assert_usage_error(code, out, err, "radius", "rod_length")


def test_design_file_syntax_error(capsys, tmp_path):
    path = tmp_path / "syntax.toml"
    path.write_text('name = "x"\nfoo = = 1\n', encoding="utf-8")
    code, out, err = run(capsys, "show", str(path))
    assert_usage_error(code, out, err, "syntax.toml", "TOML syntax error")


def test_design_file_missing(capsys, tmp_path):
    code, out, err = run(capsys, "fk", str(tmp_path / "nope.toml"), "--inputs", "0.3,0.3,0.3")
    assert_usage_error(code, out, err, "nope.toml", "not found")


# ---------------------------------------------------------------------------------------------
# python -m pcmkit
# ---------------------------------------------------------------------------------------------


def test_python_m_pcmkit_subprocess():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(SRC_DIR)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    proc = subprocess.run(
        [sys.executable, "-m", "pcmkit", "fk", "keops-delta", "--inputs", "0.3,0.3,0.3",
         "--json"],
        capture_output=True, text=True, env=env, timeout=600, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["converged"] is True
    assert abs(data["position"][0]) < 1e-9 and abs(data["position"][1]) < 1e-9


def test_written_files_get_the_usual_permissions(tmp_path, capsys):
    """Atomic writes (temporary file + rename) must not leave files readable by the owner only."""
    import os
    import stat

    mask = os.umask(0)
    os.umask(mask)
    fig = tmp_path / "e.png"
    assert main(["ellipsoids", "keops-delta", "--inputs", "0.3,0.3,0.3", "--plot", str(fig)]) == 0
    path = tmp_path / "p.csv"
    assert main(["path", "keops-delta", "line-x", "--out", str(path)]) == 0
    for f in (fig, path):
        assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~mask


def test_show_does_not_call_an_actuator_fallback_the_home(capsys):
    # stewart-gough's home inputs come from its home pose (IK), not from the actuators' 0.5 m
    assert main(["show", "stewart-gough"]) == 0
    out = capsys.readouterr().out
    assert "home pose:" in out
    assert "home 0.5 m" not in out
    assert "start without a home pose 0.5 m" in out
