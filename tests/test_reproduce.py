"""``pcmkit reproduce --quick``: every figure of the paper regenerated, with its data and report.

Required in CI (never skipped): the ``dev`` extra installs xarray, h5netcdf and matplotlib.
"""

from __future__ import annotations

import argparse
import json
import re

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
