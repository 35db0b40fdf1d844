"""File input and output: paths and set-points (CSV), IMU logs (Xsens MT Manager, CSV).

Readers raise :class:`FileFormatError` (a ``ValueError``) with a one-line message naming the
file, the line and the column; writers replace their target atomically.

>>> from pcmkit.io import FileFormatError
>>> issubclass(FileFormatError, ValueError)
True
"""

from .imu import (
    ImuLog,
    euler_zyx_from_quaternion,
    quaternion_from_euler_zyx,
    read_imu,
    read_imu_csv,
    read_mtmanager,
    write_mtmanager,
)
from .paths import (
    FileFormatError,
    SetpointColumns,
    SetPointError,
    SetpointTable,
    TimedPath,
    atomic_write,
    atomic_write_text,
    parse_setpoint_csv,
    read_path_csv,
    read_setpoints_csv,
    setpoint_header,
    write_path_csv,
    write_setpoints_csv,
)

__all__ = [
    "FileFormatError",
    "SetPointError",
    "SetpointColumns",
    "ImuLog",
    "SetpointTable",
    "TimedPath",
    "atomic_write",
    "atomic_write_text",
    "euler_zyx_from_quaternion",
    "quaternion_from_euler_zyx",
    "read_imu",
    "read_imu_csv",
    "read_mtmanager",
    "parse_setpoint_csv",
    "read_path_csv",
    "read_setpoints_csv",
    "setpoint_header",
    "write_mtmanager",
    "write_path_csv",
    "write_setpoints_csv",
]
