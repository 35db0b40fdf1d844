"""NetCDF / CSV / Parquet files, the summary numbers, the figures and the two commands."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pcmkit
from pcmkit.analysis.workspace import workspace_map, workspace_summary
from pcmkit.cli.workspace import main
from pcmkit.io.results import points_table, read_netcdf, write_netcdf, write_points

xr = pytest.importorskip("xarray")
pd = pytest.importorskip("pandas")


@pytest.fixture(autouse=True, scope="module")
def _python_wavefront():
    """These tests are about the files and the commands: they run the wavefront's reference
    path (the same maps, tests/workspace/test_compiled_path.py), so that the lowest-versions
    run (tools/test-lowest) does not compile the compiled wavefront for them."""
    from pcmkit.analysis import workspace as W

    saved = W._COMPILED
    W._COMPILED = False
    yield
    W._COMPILED = saved


@pytest.fixture(scope="module")
def small():
    robot = pcmkit.load_design("keops-delta")
    return workspace_map(robot, [0.44, 0.46], 0.02, force=[0, 0, 10], limits=("actuator_range",),
                         max_radius=0.06)


def test_dataset_layout(small):
    assert small["reachable"].dims == ("z", "y", "x")
    assert small["inputs"].dims == ("z", "y", "x", "input")
    assert small["quaternion"].dims[-1] == "quaternion_component"
    reach = small["reachable"].values
    assert np.isnan(small["parasitic_angle"].values[~reach]).all()
    assert np.isfinite(small["parasitic_angle"].values[reach]).all()
    for key in ("design", "design_toml", "pcmkit_version", "force", "max_parasitic_deg",
                "limits", "grid_step"):
        assert key in small.attrs
    assert small.attrs["design"] == "keops-delta"
    assert list(small.attrs["force"]) == [0.0, 0.0, 10.0]
    assert pcmkit.design.loads_design(small.attrs["design_toml"]).name == "keops-delta"
    q = small["quaternion"].values[reach]
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)


def test_netcdf_round_trip(small, tmp_path):
    path = write_netcdf(small, tmp_path / "ws.nc")
    back = read_netcdf(path)
    xr.testing.assert_identical(back, small)
    assert [p.name for p in tmp_path.iterdir()] == ["ws.nc"]   # no temporary left


def test_points_tables(small, tmp_path):
    table = points_table(small)
    assert len(table) == int(small["reachable"].sum())
    assert {"x_m", "y_m", "z_m", "input_1_m", "parasitic_angle_deg", "q0"} <= set(table)
    write_points(small, tmp_path / "p.csv")
    csv = pd.read_csv(tmp_path / "p.csv")
    np.testing.assert_allclose(csv["parasitic_angle_deg"], table["parasitic_angle_deg"])
    pytest.importorskip("pyarrow")
    write_points(small, tmp_path / "p.parquet")
    pq = pd.read_parquet(tmp_path / "p.parquet")
    np.testing.assert_array_equal(pq["x_m"].values, table["x_m"].values)
    with pytest.raises(ValueError, match="csv"):
        write_points(small, tmp_path / "p.txt")


def test_summary_numbers(small):
    (row,) = workspace_summary(small)
    h = 0.02
    n = int(small["reachable"].sum())
    assert row["points"] == n
    assert math.isclose(row["volume_reachable"], n * h * h * h)   # plane spacing 0.02
    assert row["volume_low_parasitic"] <= row["volume_max_parasitic"] <= row["volume_reachable"]
    assert row["axis_parasitic_deg_max"] < 1e-6
    assert row["planes"] == 2
    assert 0 < row["cylinder_radius"] <= 0.06 and row["cylinder_height"] > 0


def test_cylinder_of_a_known_region():
    from pcmkit.analysis.workspace import _largest_cylinder

    h = 0.01
    x = y = np.arange(-10, 11) * h
    rr = np.hypot(x[None, :], y[:, None])
    region = np.stack([rr <= 0.055, rr <= 0.055, rr <= 0.035])
    out = _largest_cylinder(region, h, h, x, y, np.array([0.4, 0.41, 0.42]))
    # two planes of radius ~0.055 (volume 2 h pi r^2) beat three of ~0.035
    assert out["cylinder_height"] == pytest.approx(2 * h)
    assert out["cylinder_radius"] == pytest.approx(0.055, abs=h)
    assert (out["cylinder_x"], out["cylinder_y"]) == (0.0, 0.0)


# ------------------------------------------------------------------------------- commands
def test_workspace_command(tmp_path, capsys):
    out = tmp_path / "ws.nc"
    rc = main(["workspace", "keops-delta", "--z", "0.44:0.46:2", "--step", "0.02",
               "--force", "0,0,10", "--max-radius", "0.05", "--jobs", "1", "--no-progress",
               "--out", str(out), "--points", str(tmp_path / "pts.csv")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "workspace written to" in text and "Fz10" in text
    ds = read_netcdf(out)
    assert ds.attrs["limits"] == "actuator_range,joint_tilt,strain_limit"
    assert ds.attrs["stall_limit"] == 2 and ds.attrs["max_jacobians"] == 8
    assert ds.attrs["stability"] == "fast" and ds.attrs["max_bisections"] == 2
    assert ds["rod_index"].dims == ("z", "y", "x", "rod")
    reach = ds["reachable"].values
    assert np.all(ds["stiffness_min_eigenvalue"].values[reach] > 0)
    assert np.all(ds["solves"].values[reach] >= 1)
    assert (tmp_path / "pts.csv").exists()
    assert not (tmp_path / "ws.nc.parts").exists()


def test_workspace_command_passes_the_stability_options(tmp_path, capsys):
    out = tmp_path / "ws.nc"
    rc = main(["workspace", "keops-delta", "--z", "0.46", "--step", "0.02", "--max-radius",
               "0.03", "--jobs", "1", "--no-progress", "--stability", "off",
               "--max-bisections", "0", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    ds = read_netcdf(out)
    assert ds.attrs["stability"] == "off" and ds.attrs["max_bisections"] == 0


def test_workspace_command_json_and_paper_cases(tmp_path, capsys):
    out = tmp_path / "ws.nc"
    rc = main(["workspace", "keops-delta", "--z", "0.46", "--step", "0.02",
               "--load-cases", "paper", "--max-radius", "0.03", "--jobs", "1",
               "--no-progress", "--seed-search", "0", "--out", str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert [r["load_case"] for r in data["summary"]] == ["no_load", "Fz10", "Fz50", "Fy10",
                                                         "Fx10_Fz50"]
    assert read_netcdf(out).sizes["load_case"] == 5


@pytest.mark.parametrize("args, option", [
    (["--z", "0.5:0.4:3", "--step", "0.01"], "--z"),
    (["--z", "a:b:c", "--step", "0.01"], "--z"),
    (["--z", "0.4:0.5:0", "--step", "0.01"], "--z"),
    (["--z", "0.46", "--step", "0.1"], "--step"),
    (["--z", "0.46", "--step", "-1"], "--step"),
    (["--z", "0.46", "--step", "0.01", "--limits", "tilt"], "--limits"),
    (["--z", "0.46", "--step", "0.01", "--force", "1,2"], "--force"),
    (["--z", "0.46", "--step", "0.01", "--force", "0,0,1", "--load-cases", "paper"],
     "--load-cases"),
    (["--z", "0.46", "--step", "0.01", "--orientation", "1,0,0,0"], "--orientation"),
    (["--z", "0.46", "--step", "0.01", "--jobs", "0"], "--jobs"),
    (["--z", "0.46", "--step", "0.01", "--stall-limit", "-1"], "--stall-limit"),
    (["--z", "0.46", "--step", "0.01", "--stability", "maybe"], "--stability"),
    (["--z", "0.46", "--step", "0.01", "--max-bisections", "11"], "--max-bisections"),
])
def test_workspace_command_bad_arguments(tmp_path, capsys, args, option):
    rc = main(["workspace", "keops-delta", *args, "--out", str(tmp_path / "ws.nc")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("pcmkit: error: ") and err.count("\n") == 1
    assert option in err
    assert "Traceback" not in err
    assert not (tmp_path / "ws.nc").exists()


def test_workspace_command_bad_files(tmp_path, capsys):
    assert main(["workspace", "no-such-design", "--z", "0.46", "--step", "0.01",
                 "--out", str(tmp_path / "ws.nc")]) == 2
    assert main(["workspace", "keops-delta", "--z", "0.46", "--step", "0.01",
                 "--out", str(tmp_path / "ws.txt")]) == 2
    assert "--out" in capsys.readouterr().err.splitlines()[-1]
    assert main(["workspace", "keops-delta", "--z", "0.46", "--step", "0.01",
                 "--out", str(tmp_path / "missing" / "ws.nc")]) == 2
    assert main(["workspace-plot", str(tmp_path / "none.nc")]) == 2
    (tmp_path / "junk.nc").write_text("not netcdf")
    assert main(["workspace-plot", str(tmp_path / "junk.nc")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert all(line.startswith("pcmkit: error: ") for line in err)


def test_workspace_plot_command(small, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    path = write_netcdf(small, tmp_path / "ws.nc")
    assert main(["workspace-plot", str(path)]) == 0
    assert (tmp_path / "ws.png").stat().st_size > 1000
    assert main(["workspace-plot", str(path), "--kind", "planes",
                 "--out", str(tmp_path / "planes.pdf")]) == 0
    assert (tmp_path / "planes.pdf").stat().st_size > 1000
    assert main(["workspace-plot", str(path), "--view", "parasitic", "--max-parasitic", "1",
                 "--out", str(tmp_path / "b.png")]) == 0
    assert main(["workspace-plot", str(path), "--kind", "cases"]) == 2
    assert main(["workspace-plot", str(path), "--load-case", "Fy10"]) == 2
    assert main(["workspace-plot", str(path), "--out", str(tmp_path / "f.jpg")]) == 2


def test_load_case_figure():
    pytest.importorskip("matplotlib")
    from pcmkit.analysis.workspace import PAPER_LOAD_CASES
    from pcmkit.plot.workspace import plot_load_cases

    robot = pcmkit.load_design("keops-delta")
    ds = workspace_map(robot, [0.46], 0.02, load_cases=PAPER_LOAD_CASES[:3], max_radius=0.03,
                       seed_search=0.0)
    fig = plot_load_cases(ds)
    assert len([ax for ax in fig.axes if ax.name == "3d"]) == 2   # Fz10 and Fz50
