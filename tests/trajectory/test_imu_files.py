"""IMU logs: the MT Manager text layout (hand-written fixture and generated files), CSV."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from pcmkit.io import (
    FileFormatError,
    euler_zyx_from_quaternion,
    quaternion_from_euler_zyx,
    read_imu,
    read_imu_csv,
    read_mtmanager,
    write_mtmanager,
)

DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
FIXTURE = DATA / "mtmanager_small.txt"
# written by hand in the two MT Manager layouts (not by write_mtmanager): the same six samples
# of a sensor turning about its x axis by 1 deg per packet, packet 00001 lost
OLD_LAYOUT = DATA / "mtmanager_old_mtw.txt"   # flat '// key: value' block, empty SampleTimeFine
NEW_LAYOUT = DATA / "mtmanager_new_mtw.txt"   # grouped, indented block, SampleTimeFine
ANGLES_DEG = [0.0, 1.0, 2.0, 3.0, 5.0, 6.0]   # the files' rotations about x (Roll)
COUNTS = [65533, 65534, 65535, 0, 2, 3]       # and their PacketCounter fields


def test_fixture_header_block_and_metadata():
    log = read_imu(FIXTURE)
    assert log.update_rate == 100.0
    assert log.frame == "ENU"
    assert log.device_id == "0080005E"
    assert log.metadata["productcode"] == "MTi-680G-8A1G6"
    assert log.metadata["filter profile"] == "General_RTK"
    assert log.time_source == "SampleTimeFine"
    assert log.orientation_source == "Quat_q0..Quat_q3"


def test_fixture_blank_fields_wrapped_counter_and_tick_wrap():
    log = read_mtmanager(FIXTURE)
    # two rows without orientation (the filter had not started) are dropped and counted
    assert log.n_dropped == 2 and log.n_samples == 7
    # PacketCounter 65534, 65535, 00000, 00001, 00003, ... unwrapped; one packet lost
    assert log.packet_counter.tolist() == [65534, 65535, 65536, 65537, 65539, 65540, 65541]
    assert log.n_missing_packets == 1
    # SampleTimeFine wraps at 2**32 between the 2nd and the 3rd kept rows
    np.testing.assert_allclose(log.t, [0.0, 0.01, 0.02, 0.03, 0.05, 0.06, 0.07], atol=1e-12)
    assert log.start_time == pytest.approx(4294967196 / 1e4)
    # a blank field of another column is NaN, not an error
    assert np.isnan(log.extra["Acc_Y"][1]) and log.extra["Acc_Y"][0] == -0.004
    assert log.extra["Status"].tolist() == [3.0] * 7
    np.testing.assert_allclose(np.linalg.norm(log.quaternion, axis=1), 1.0)


def test_fixture_euler_columns_agree_with_the_quaternion():
    log = read_mtmanager(FIXTURE)
    q_euler = quaternion_from_euler_zyx(log.extra["Roll"], log.extra["Pitch"], log.extra["Yaw"])
    np.testing.assert_allclose(q_euler, log.quaternion, atol=2e-6)


def test_euler_zyx_is_rz_ry_rx():
    from pcmkit.rotations import matrix_from_quaternion, matrix_from_rotation_vector

    roll, pitch, yaw = 10.0, -25.0, 140.0
    R = (matrix_from_rotation_vector([0, 0, np.radians(yaw)])
         @ matrix_from_rotation_vector([0, np.radians(pitch), 0])
         @ matrix_from_rotation_vector([np.radians(roll), 0, 0]))
    np.testing.assert_allclose(matrix_from_quaternion(quaternion_from_euler_zyx(roll, pitch, yaw)),
                               R, atol=1e-12)
    back = euler_zyx_from_quaternion(quaternion_from_euler_zyx(roll, pitch, yaw))
    np.testing.assert_allclose(back, [roll, pitch, yaw], atol=1e-9)


@pytest.mark.parametrize("line_ending", ["\n", "\r\n"])
def test_written_logs_read_back(tmp_path, line_ending):
    rng = np.random.default_rng(0)
    K = 500
    t = 17.0 + np.arange(K) / 400.0
    v = 0.3 * rng.standard_normal((K, 3))
    th = np.linalg.norm(v, axis=1, keepdims=True)
    q = np.column_stack([np.cos(th / 2), np.sin(th / 2) * v / th])
    f = tmp_path / "log.txt"
    write_mtmanager(f, t, q, packet_start=65300, sample_time_start=2**32 - 1234,
                    blank_orientation=[0, 1, 2], extra={"Acc_X": np.full(K, 9.81)},
                    frame="NED", line_ending=line_ending)
    log = read_imu(f)
    assert log.n_dropped == 3 and log.n_samples == K - 3 and log.frame == "NED"
    assert log.update_rate == pytest.approx(400.0)
    np.testing.assert_allclose(log.t, t[3:] - t[3], atol=1e-9)
    dots = np.abs(np.einsum("ij,ij->i", log.quaternion, q[3:]))
    np.testing.assert_allclose(dots, 1.0, atol=1e-9)
    assert log.packet_counter[-1] - log.packet_counter[0] == K - 4


def test_packet_counter_timing_without_sample_time_fine(tmp_path):
    f = tmp_path / "pc.txt"
    f.write_text("// Update Rate: 50.0Hz\nPacketCounter\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
                 "65535\t1\t0\t0\t0\n00000\t1\t0\t0\t0\n00002\t1\t0\t0\t0\n")
    log = read_imu(f)
    assert log.time_source.startswith("PacketCounter")
    np.testing.assert_allclose(log.t, [0.0, 0.02, 0.06])


def test_euler_only_and_matrix_only_exports(tmp_path):
    f = tmp_path / "e.txt"
    f.write_text("// Update Rate: 100.0Hz\nPacketCounter\tSampleTimeFine\tRoll\tPitch\tYaw\n"
                 "00001\t100\t0\t0\t90\n00002\t200\t1\t2\t3\n")
    log = read_imu(f)
    np.testing.assert_allclose(log.quaternion[0], [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)
    # Mat[r][c] columns (as MT Manager orders them: column by column)
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    names = [f"Mat[{r}][{c}]" for c in (1, 2, 3) for r in (1, 2, 3)]
    values = [f"{R[r - 1, c - 1]:g}" for c in (1, 2, 3) for r in (1, 2, 3)]
    g = tmp_path / "m.txt"
    g.write_text("PacketCounter\tSampleTimeFine\t" + "\t".join(names) + "\n"
                 + "00001\t100\t" + "\t".join(values) + "\n"
                 + "00002\t200\t" + "\t".join(values) + "\n")
    np.testing.assert_allclose(read_imu(g).quaternion[1], [np.sqrt(0.5), 0, 0, np.sqrt(0.5)],
                               atol=1e-12)


def _x_angles(q):
    return 2.0 * np.arctan2(q[:, 1], q[:, 0])


def test_older_layout_with_empty_sample_time_fine_is_timed_by_the_packet_counter():
    log = read_imu(OLD_LAYOUT)
    assert log.metadata["start time"] == "Unknown"
    assert log.metadata["filter profile"] == "human (46.1)"
    assert log.metadata["firmware version"] == "4.0.2"
    assert log.update_rate == 100.0 and log.frame is None
    assert log.time_source == "PacketCounter / Update Rate"
    assert log.orientation_source == "Mat[1][1]..Mat[3][3]"
    # the first row has no orientation; 16-bit PacketCounter wraps 65535 -> 00000, 00001 lost
    unwrapped = np.array(COUNTS) + np.where(np.arange(6) >= 3, 65536, 0)
    assert log.n_dropped == 1 and log.n_samples == 6 and log.n_missing_packets == 1
    assert log.packet_counter.tolist() == unwrapped.tolist()
    np.testing.assert_allclose(log.t, (unwrapped - unwrapped[0]) / 100.0, atol=1e-12)
    assert log.start_time == pytest.approx(unwrapped[0] / 100.0)
    np.testing.assert_allclose(_x_angles(log.quaternion), np.radians(ANGLES_DEG), atol=2e-6)
    np.testing.assert_allclose(log.quaternion[:, 2:], 0.0, atol=1e-12)
    # the empty UTC columns are kept as NaN, the others as numbers
    assert np.all(np.isnan(log.extra["UTC_Year"])) and np.all(np.isnan(log.extra["Year"]))
    np.testing.assert_allclose(log.extra["Gyr_X"], 1.745329)  # 100 deg/s: 1 deg per packet


def test_older_layout_matrix_columns_are_column_by_column():
    from pcmkit.rotations import matrix_from_quaternion

    log = read_mtmanager(OLD_LAYOUT)
    lines = OLD_LAYOUT.read_text().splitlines()
    header = lines[5].split("\t")
    row = lines[8].split("\t")  # packet 65534: 1 deg about x
    R = np.array([[float(row[header.index(f"Mat[{r}][{c}]")]) for c in (1, 2, 3)]
                  for r in (1, 2, 3)])
    assert R[2, 1] > 0 > R[1, 2]  # Mat[3][2] = sin, Mat[2][3] = -sin: a rotation about +x
    np.testing.assert_allclose(matrix_from_quaternion(log.quaternion[1]), R, atol=2e-6)


def test_newer_layout_reads_the_indented_block():
    log = read_imu(NEW_LAYOUT)
    assert log.update_rate == 100.0  # '//  Update Rate: 100.0Hz' under '// Device settings:'
    assert log.frame == "ENU" and log.device_id == "00B4D6D1"
    assert log.metadata["mt manager version"] == "2022.2.0"
    assert log.metadata["productcode"] == "MTW2-3A7G6"
    assert log.time_source == "SampleTimeFine" and log.orientation_source == "Quat_q0..Quat_q3"
    assert log.n_dropped == 1 and log.n_missing_packets == 1
    np.testing.assert_allclose(_x_angles(log.quaternion), np.radians(ANGLES_DEG), atol=2e-6)
    np.testing.assert_allclose(log.extra["Roll"], ANGLES_DEG)


def test_both_layouts_give_the_same_samples():
    old, new = read_imu(OLD_LAYOUT), read_imu(NEW_LAYOUT)
    np.testing.assert_allclose(old.t, new.t, atol=1e-12)  # 100 Hz counter = 10 kHz ticks
    np.testing.assert_array_equal(old.packet_counter, new.packet_counter)
    dots = np.abs(np.einsum("ij,ij->i", old.quaternion, new.quaternion))
    np.testing.assert_allclose(dots, 1.0, atol=1e-10)


def _old_layout(replace: dict[str, str] | None = None, drop_lines: tuple[int, ...] = ()) -> str:
    lines = OLD_LAYOUT.read_text().splitlines()
    text = "\n".join(ln for k, ln in enumerate(lines, start=1) if k not in drop_lines) + "\n"
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


BAD_OLD_LAYOUT = [
    # the file's line 2 is the update rate: without it the empty SampleTimeFine times nothing
    (_old_layout(drop_lines=(2,)), 5, "SampleTimeFine",
     "SampleTimeFine is empty in every row and the '// Update Rate: ...Hz' line"),
    (_old_layout({"PacketCounter\tSampleTimeFine": "Counter\tSampleTimeFine"}), 6,
     "SampleTimeFine", "no PacketCounter column"),
    (_old_layout({"\n65534\t": "\n6553x\t"}), 9, "PacketCounter", "'6553x' is not a number"),
    (_old_layout({"\n00002\t": "\n70002\t"}), 12, "PacketCounter",
     "70002 is not a 16-bit packet count (0..65535)"),
    (_old_layout({"\n00000\t": "\n65535\t"}), 11, "PacketCounter", "packet 65535 repeats"),
    (_old_layout({"\n00000\t": "\n65534\t"}), 11, "PacketCounter",
     "packet 65534 is not after the previous row's 65535"),
    (_old_layout({"0.999391\t0.034899": "0.999391\t0.5"}), 10, "Mat[1][1]",
     "not a rotation matrix"),
    (_old_layout({"-0.010844\t9.810563\t1.745329": "-0.010844\t9.810563\tnan"}), None, None,
     None),  # a non-finite value outside time and orientation is only NaN
]


@pytest.mark.parametrize(("content", "line", "column", "fragment"), BAD_OLD_LAYOUT)
def test_bad_files_in_the_older_layout(tmp_path, content, line, column, fragment):
    f = tmp_path / "MT_012005D6_031-000_00B421AF.txt"
    f.write_text(content)
    if fragment is None:
        assert np.isnan(read_imu(f).extra["Gyr_X"][0])
        return
    with pytest.raises(FileFormatError) as info:
        read_imu(f)
    err = info.value
    assert (err.path, err.line, err.column) == (str(f), line, column), str(err)
    assert str(err).startswith(f"{f}: line {line}, column {column!r}: ") and fragment in str(err)


def test_empty_orientation_throughout_names_the_column(tmp_path):
    rows = OLD_LAYOUT.read_text().splitlines()
    blanked = [r if k < 6 else "\t".join(r.split("\t")[:20] + [""] * 9)
               for k, r in enumerate(rows)]
    f = tmp_path / "no_orientation.txt"
    f.write_text("\n".join(blanked) + "\n")
    with pytest.raises(FileFormatError) as info:
        read_imu(f)
    assert (info.value.line, info.value.column) == (6, "Mat[1][1]")
    assert "no sample has both a time and an orientation (7 data rows)" in str(info.value)


HEAD = "// Update Rate: 100.0Hz\n"
BAD_LOGS = [
    (HEAD + "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\n00001\t100\t0\t0\n",
     "line 2: no orientation columns: expected Quat_q0, Quat_q1, Quat_q2, Quat_q3 (quaternion), "
     "or Roll, Pitch, Yaw"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\n00001\t100\t1\t0\t0\n",
     "line 2: missing orientation column(s) Quat_q3"),
    ("Acc_X\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n0\t1\t0\t0\t0\n",
     "no time column: expected SampleTimeFine"),
    ("PacketCounter\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n00001\t1\t0\t0\t0\n",
     "the '// Update Rate: ...Hz' line that would time PacketCounter is missing"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t100\t1\t0\t0\t0\n00002\t200\t1\tx.5\t0\t0\n",
     "line 4, column 'Quat_q1': 'x.5' is not a number"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t300\t1\t0\t0\t0\n00002\t200\t1\t0\t0\t0\n",
     "line 4, column 'SampleTimeFine': time 200 ticks is not after the previous row's 300"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t100\t1\t0\t0\t0\n00001\t200\t1\t0\t0\t0\n",
     "line 4, column 'PacketCounter': packet 1 repeats"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t100\t0.5\t0\t0\t0\n", "line 3, column 'Quat_q0': quaternion norm 0.5"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t100\t1\t0\t0\t0\t7\n", "line 3: 7 fields, the header has 6 columns"),
    (HEAD + "// only comments\n", "no header row"),
    (HEAD + "PacketCounter\tSampleTimeFine\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
     "00001\t100\t\t\t\t\n", "no sample has both a time and an orientation"),
]


@pytest.mark.parametrize(("content", "fragment"), BAD_LOGS)
def test_bad_mtmanager_files(tmp_path, content, fragment):
    f = tmp_path / "bad.txt"
    f.write_text(content)
    with pytest.raises(FileFormatError) as info:
        read_imu(f)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(f))
    assert fragment in msg, msg


def test_generic_csv_logs(tmp_path):
    f = tmp_path / "q.csv"
    f.write_text("t_s,q0,q1,q2,q3\n5.0,1,0,0,0\n5.01,-1,0,0,0\n5.02,0.99996192,0.00872654,0,0\n")
    log = read_imu_csv(f)
    np.testing.assert_allclose(log.t, [0, 0.01, 0.02], atol=1e-12)
    assert log.start_time == 5.0
    assert log.quaternion[1, 0] == 1.0  # signs made continuous
    g = tmp_path / "e.csv"
    g.write_text("t_s,roll_rad,pitch_rad,yaw_rad\n0,0,0,0\n1,0.1,0,0\n")
    np.testing.assert_allclose(read_imu(g).quaternion[1], [np.cos(0.05), np.sin(0.05), 0, 0])


@pytest.mark.parametrize(("content", "fragment"), [
    ("t_s,q0,q1,q2\n0,1,0,0\n1,1,0,0\n", "missing column(s) q3"),
    ("t_s,roll,pitch_deg,yaw_deg\n0,0,0,0\n1,0,0,0\n", "column 'roll': no unit"),
    ("t_s,q0,q1,q2,q3,temp_c\n0,1,0,0,0,20\n1,1,0,0,0,20\n",
     "column 'temp_c': unknown column; expected t_s (or t_ms) and either q0, q1, q2, q3"),
    ("q0,q1,q2,q3\n1,0,0,0\n1,0,0,0\n", "missing the time column"),
    ("t_s,q0,q1,q2,q3\n0,1,0,0,0\n1,1,,0,0\n", "line 3, column 'q1': empty value"),
    ("t_s,q0,q1,q2,q3\n1,1,0,0,0\n1,1,0,0,0\n", "line 3, column 't_s': time 1 s is not after"),
])
def test_bad_generic_csv_logs(tmp_path, content, fragment):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(FileFormatError, match=None) as info:
        read_imu(f)
    assert fragment in str(info.value), str(info.value)
