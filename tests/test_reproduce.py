"""``pcmkit reproduce --quick``: every figure of the paper regenerated, with its data and report.

Required in CI (never skipped): the ``dev`` extra installs xarray, h5netcdf and matplotlib.
"""

from __future__ import annotations

import argparse
import json
import re

import numpy as np
import pytest

from pcmkit import reproduce as rp

PAPER_FIGURES = ("Figure 4", "Figure 6a", "Figure 6b", "Figure 7a", "Figure 7b",
                 "Figure 8a-d", "Figure 12a/b", "Figure 13a/b", "Figure 14a/b")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    parser = argparse.ArgumentParser(prog="pcmkit")
    rp.add_reproduce_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["reproduce", "--quick", "--out", str(out)])
    return out, args.handler(args)


def test_quick_run_succeeds(quick_run):
    # its run time is measured by `/usr/bin/time pcmkit reproduce --quick` (docs/reproduce.md),
    # not asserted: a timed test fails on a busy machine and passes a slow change elsewhere
    out, code = quick_run
    assert code == 0
    assert (out / "report.md").is_file()


def test_report_lists_every_figure_with_its_data_source(quick_run):
    out, _ = quick_run
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| Figure")]
    papers = [row.split("|")[1].strip() for row in rows]
    assert sorted(papers) == sorted(PAPER_FIGURES)
    for row in rows:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        assert len(cells) == 4, row                      # no broken table cells
        image = re.search(r"\(([^)]+\.png)\)", cells[2]).group(1)
        assert (out / image).stat().st_size > 20_000, image
        data = re.findall(r"`([^`]+\.(?:nc|csv|json))`", cells[3].split(":")[0])
        assert data, row
        for name in data:
            assert (out / name).stat().st_size > 1_000, name
        assert "pcmkit." in cells[3]                      # the API calls that made it


def test_report_states_the_numbers_and_assumptions(quick_run):
    out, _ = quick_run
    report = (out / "report.md").read_text()
    assert re.search(r"duration \*\*\d+\.\d s\*\*", report)
    for heading in ("Figure 4", "Figure 6", "Figure 7", "Figure 8", "Figures 12-14",
                    "Assumed parameters"):
        assert f"### {heading}" in report or f"## {heading}" in report, heading
    assert "Assumed (the paper gives no number)" in report   # the design files' notes
    numbers = json.loads((out / "numbers.json").read_text())
    # the paper's qualitative statements, on the coarse grid
    assert numbers["figure4"]["keops-delta"]["rotational_about_z_deg"] < 1e-6
    for fig in ("figure6", "figure7"):
        assert numbers[fig]["volume_low_parasitic"] > 0
        assert numbers[fig]["low_zone_axis_radius"] > 0.05
        assert numbers[fig]["low_zone_connected"]
    cases = {c["load_case"]: c for c in numbers["figure8"]["cases"]}
    assert set(cases) == {"no_load", "Fz10", "Fz50", "Fy10", "Fx10_Fz50"}
    assert cases["Fz50"]["volume_reachable"] < cases["no_load"]["volume_reachable"]
    assert cases["Fy10"]["volume_low_parasitic"] < cases["Fx10_Fz50"]["volume_low_parasitic"]
    motions = numbers["figures12_14"]["motions"]
    assert motions["z"]["max_euler_angle_deg"] < 1e-6
    for axis in "xy":
        m = motions[axis]
        assert m["converged"]
        assert m["central_max_euler_angle_deg"] < m["max_euler_angle_deg"]


def test_files_are_complete_and_no_temporary_files_remain(quick_run):
    out, _ = quick_run
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
    import xarray as xr

    with xr.open_dataset(out / "workspace_keops-delta.nc", engine="h5netcdf") as ds:
        assert ds.sizes["load_case"] == 5


def test_bad_jobs_is_a_usage_error(tmp_path, capsys):
    assert rp.main(["--quick", "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert "--jobs" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_titles_follow_the_data_and_violations_are_listed(quick_run):
    out, _ = quick_run
    report = (out / "report.md").read_text()
    numbers = json.loads((out / "numbers.json").read_text())
    row7 = next(line for line in report.splitlines() if line.startswith("| Figure 7a"))
    stops = numbers["figure7"]["stop_reasons"]
    top = max((n, k) for k, n in stops.items() if k != "reachable")[1]
    # "limited by the actuators" only when the actuators' stroke is what stopped it most
    assert ("limited by the actuators' stroke" in row7) == (top == "actuator_range")
    for axis, m in numbers["figures12_14"]["motions"].items():
        if m["violations"]:
            assert f"Limits violated along {axis.upper()}" in report
            assert all(v in report for v in m["violations"])
        else:
            assert f"Along {axis.upper()} ({m['figure']}) no limit is violated." in report


def test_solver_noise_is_drawn_on_a_fixed_scale():
    import pcmkit
    from pcmkit.analysis.trajectory import line, solve_trajectory, workspace_centre
    from pcmkit.plot.trajectory import ANGLE_SCALE_DEG, QUATERNION_SCALE, plot_trajectory

    robot = pcmkit.load_design("keops-delta")
    traj = solve_trajectory(robot, line(workspace_centre(robot), "z", amplitude=0.01),
                            rate=10.0)
    assert traj.all_converged and np.abs(traj.quaternion[:, 1:]).max() < 1e-6
    fig = plot_trajectory(traj)
    quat = next(a for a in fig.axes if a.get_title() == "platform orientation (quaternion)")
    angle = next(a for a in fig.axes if a.get_title().startswith("parasitic angle"))
    assert quat.get_ylim() == pytest.approx((-QUATERNION_SCALE, QUATERNION_SCALE))
    assert angle.get_ylim() == pytest.approx((0.0, ANGLE_SCALE_DEG))
    assert any("model resolution" in t.get_text() for t in quat.get_legend().get_texts())


def test_report_shows_what_the_imus_weight_changes(quick_run):
    """The IMU's mass is not published: the report shows the effect of each assumed mass
    on the Figs. 12-14 motions and the Fig. 8 loads, and the effect grows with the mass."""
    out, _ = quick_run
    report = (out / "report.md").read_text()
    assert "### The IMU's weight (Figures 8 and 12-14)" in report
    imu = json.loads((out / "numbers.json").read_text())["imu"]
    rows = imu["masses"]
    assert [r["mass_kg"] for r in rows] == sorted(r["mass_kg"] for r in rows) and len(rows) >= 2
    for r in rows:
        assert all(m["converged"] for m in r["motions"].values())
        assert r["motions"]["z"]["max_change_euler_angle_deg"] < 1e-6  # Z stays a translation
        assert r["load_cases"]["Fz10"]["weight_share_of_load"] == pytest.approx(
            r["weight_n"] / 10.0)
    for key in ("max_change_euler_angle_deg", "max_change_inputs_mm"):
        along_x = [r["motions"]["x"][key] for r in rows]
        assert along_x[0] > 0 and along_x == sorted(along_x), (key, along_x)
    shift = [r["load_cases"]["Fz10"]["platform_shift_mm"] for r in rows]
    assert shift[0] > 0 and shift == sorted(shift)
