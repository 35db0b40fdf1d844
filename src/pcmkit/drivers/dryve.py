"""igus dryve D1 controllers over Modbus TCP (one controller, one IP address, per axis).

The D1's "Modbus TCP gateway" carries CANopen CiA 402 objects in Modbus function 0x2B with
MEI type 0x0D: every telegram reads or writes one object (index, sub-index, 1-4 bytes,
little-endian). The driver frames these telegrams itself on a plain TCP socket
(:func:`encode_adu`: the MBAP header, then the PDU) and checks every reply (its length,
transaction id, protocol id, unit id and function code, a Modbus exception reply) before
decoding it; it needs no Modbus library. See ``docs/hardware.md`` for why.

What the driver sends (CiA 402, profile-position mode 1 and homing mode 6):

* enable: fault check (reset only on request), accelerations 0x6083/0x6084/0x6085, mode 1
  (0x6060, confirmed in 0x6061), then shutdown 0x06 -> switch on 0x07 -> enable operation
  0x0F on the controlword 0x6040, each confirmed in the statusword 0x6041;
* a set-point: profile velocity 0x6081, target 0x607A, controlword 0x3F (new set-point +
  change immediately), wait for statusword bit 12 (set-point acknowledged), controlword 0x0F;
* homing: mode 6, method 0x6098, speeds 0x6099:1/2, acceleration 0x609A, controlword 0x1F,
  wait for bit 12 (homing attained) with bit 10, or bit 13 (homing error); then mode 1;
* stop: controlword 0x010F (halt, bit 8); emergency stop: 0x0002 (quick stop).

Every target, speed and acceleration is converted to controller units with the axis's
calibration (:class:`pcmkit.hardware.AxisCalibration`) and checked again against the
axis's limits in those units immediately before the telegram is built: an out-of-range
value raises :class:`~pcmkit.drivers.SafetyError` and is never written.

Examples
--------
The telegram that reads the statusword of a D1 (as in igus's manual):

>>> encode_request(0x6041, 0, size=2).hex(" ")
'0d 00 00 00 60 41 00 00 00 00 02'
>>> encode_request(0x607A, 0, value=30000, size=4, signed=True).hex(" ")
'0d 01 00 00 60 7a 00 00 00 00 04 30 75 00 00'

and the whole frame on the wire, with transaction id 1 and unit id 0:

>>> encode_adu(1, 0, encode_request(0x6041, 0, size=2)).hex(" ")
'00 01 00 00 00 0d 00 2b 0d 00 00 00 60 41 00 00 00 00 02'
"""

from __future__ import annotations

import concurrent.futures
import math
import socket
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .base import (
    AxisError,
    AxisLimits,
    Clock,
    Driver,
    DriverError,
    RealClock,
    RunAborted,
    SafetyError,
    axis_limits,
)

if TYPE_CHECKING:
    from ..hardware import AxisCalibration, HardwareConfig

__all__ = [
    "OD",
    "DryveDriver",
    "ODObject",
    "decode_response",
    "encode_adu",
    "encode_request",
    "parse_host",
    "state_name",
]

T = TypeVar("T")

GATEWAY_FUNCTION = 0x2B
GATEWAY_MEI = 0x0D
MBAP_HEADER_SIZE = 7  # transaction id (2), protocol id (2), length (2), unit id (1)
MAX_TRANSACTION_ID = 255  # some D1 firmware echoes only the low byte of the transaction id


@dataclass(frozen=True)
class ODObject:
    """A CiA 402 object: index, sub-index, size in bytes and signedness."""

    name: str
    index: int
    subindex: int
    size: int
    signed: bool = False

    def fits(self, value: int) -> bool:
        """Whether ``value`` fits the object's type."""
        bits = 8 * self.size
        if self.signed:
            return -(2 ** (bits - 1)) <= value < 2 ** (bits - 1)
        return 0 <= value < 2**bits


class OD:
    """The objects the driver uses."""

    CONTROLWORD = ODObject("controlword", 0x6040, 0, 2)
    STATUSWORD = ODObject("statusword", 0x6041, 0, 2)
    ERROR_CODE = ODObject("error code", 0x603F, 0, 2)
    MODES = ODObject("modes of operation", 0x6060, 0, 1, signed=True)
    MODES_DISPLAY = ODObject("modes of operation display", 0x6061, 0, 1, signed=True)
    POSITION_ACTUAL = ODObject("position actual value", 0x6064, 0, 4, signed=True)
    TARGET_POSITION = ODObject("target position", 0x607A, 0, 4, signed=True)
    LIMIT_MIN = ODObject("position range limit min", 0x607B, 1, 4, signed=True)
    LIMIT_MAX = ODObject("position range limit max", 0x607B, 2, 4, signed=True)
    PROFILE_VELOCITY = ODObject("profile velocity", 0x6081, 0, 4)
    PROFILE_ACCELERATION = ODObject("profile acceleration", 0x6083, 0, 4)
    PROFILE_DECELERATION = ODObject("profile deceleration", 0x6084, 0, 4)
    QUICK_STOP_DECELERATION = ODObject("quick stop deceleration", 0x6085, 0, 4)
    FEED = ODObject("feed constant: feed", 0x6092, 1, 4)
    FEED_REVOLUTIONS = ODObject("feed constant: shaft revolutions", 0x6092, 2, 4)
    HOMING_METHOD = ODObject("homing method", 0x6098, 0, 1, signed=True)
    HOMING_SPEED_SWITCH = ODObject("homing speed (switch)", 0x6099, 1, 4)
    HOMING_SPEED_ZERO = ODObject("homing speed (zero)", 0x6099, 2, 4)
    HOMING_ACCELERATION = ODObject("homing acceleration", 0x609A, 0, 4)


# controlword values
CW_SHUTDOWN = 0x0006
CW_SWITCH_ON = 0x0007
CW_ENABLE_OPERATION = 0x000F
CW_NEW_SETPOINT = 0x0010
CW_CHANGE_IMMEDIATELY = 0x0020
CW_FAULT_RESET = 0x0080
CW_HALT = 0x0100
CW_QUICK_STOP = 0x0002
CW_DISABLE_VOLTAGE = 0x0000
# statusword bits
SW_FAULT = 1 << 3
SW_TARGET_REACHED = 1 << 10
SW_ACK = 1 << 12  # PP: set-point acknowledge; homing: homing attained
SW_HOMING_ERROR = 1 << 13
MODE_PROFILE_POSITION = 1
MODE_HOMING = 6

_STATES = (
    (0x4F, 0x00, "not ready to switch on"),
    (0x4F, 0x40, "switch on disabled"),
    (0x6F, 0x21, "ready to switch on"),
    (0x6F, 0x23, "switched on"),
    (0x6F, 0x27, "operation enabled"),
    (0x6F, 0x07, "quick stop active"),
    (0x4F, 0x0F, "fault reaction active"),
    (0x4F, 0x08, "fault"),
)


def state_name(statusword: int) -> str:
    """The CiA 402 state encoded in a statusword.

    Examples
    --------
    >>> state_name(0x0627), state_name(0x0040), state_name(0x0218)
    ('operation enabled', 'switch on disabled', 'fault')
    """
    for mask, value, name in _STATES:
        if statusword & mask == value:
            return name
    return f"unknown (0x{statusword:04X})"


# ---------------------------------------------------------------------------------------------
# gateway telegrams
# ---------------------------------------------------------------------------------------------


def encode_request(index: int, subindex: int, *, size: int, value: int | None = None,
                   signed: bool = False) -> bytes:
    """The PDU of a gateway telegram after the function code (0x2B): read, or write ``value``.

    Layout (bytes 8-18 of the ADU, then the data): MEI type 0x0D, protocol control (0 read,
    1 write), reserved, node id, index high, index low, sub-index, starting address (2),
    SDO object count, byte count, data (little-endian).

    Parameters
    ----------
    index, subindex : int
    size : int
        Object size, 1-4 bytes.
    value : int, optional
        The value to write; None reads.
    signed : bool

    Returns
    -------
    bytes

    Examples
    --------
    >>> encode_request(0x6040, 0, size=2, value=0x0F).hex(" ")  # controlword: enable
    '0d 01 00 00 60 40 00 00 00 00 02 0f 00'
    """
    if not 1 <= size <= 4:
        raise ValueError(f"size must be 1..4 bytes, got {size}")
    write = value is not None
    head = bytes([GATEWAY_MEI, 1 if write else 0, 0, 0, (index >> 8) & 0xFF, index & 0xFF,
                  subindex & 0xFF, 0, 0, 0, size])
    if not write:
        return head
    assert value is not None
    return head + int(value).to_bytes(size, "little", signed=signed)


@dataclass(frozen=True)
class GatewayReply:
    """A decoded gateway reply."""

    write: bool
    index: int
    subindex: int
    data: bytes


def decode_response(pdu: bytes) -> GatewayReply:
    """Decode a gateway reply PDU (after the function code).

    Examples
    --------
    >>> r = decode_response(bytes.fromhex("0d 00 00 00 60 41 00 00 00 00 02 27 06"))
    >>> hex(r.index), int.from_bytes(r.data, "little")
    ('0x6041', 1575)
    """
    if len(pdu) < 11 or pdu[0] != GATEWAY_MEI:
        raise ValueError(f"not a gateway (MEI 0x0D) reply: {bytes(pdu).hex(' ')}")
    count = pdu[10]
    data = bytes(pdu[11:])
    if pdu[1] == 0 and len(data) != count:
        raise ValueError(f"reply announces {count} data bytes, carries {len(data)}")
    return GatewayReply(write=pdu[1] == 1, index=(pdu[4] << 8) | pdu[5], subindex=pdu[6],
                        data=data)


def encode_adu(transaction_id: int, unit_id: int, payload: bytes) -> bytes:
    """The Modbus TCP frame of a gateway telegram: MBAP header, function code 0x2B, payload.

    The MBAP header is the transaction id (2 bytes, big-endian), the protocol id 0 (2), the
    number of bytes that follow it (2: unit id, function code and payload) and the unit id
    (1).

    Parameters
    ----------
    transaction_id : int
        0-65535; the driver uses 1-255 (:data:`MAX_TRANSACTION_ID`).
    unit_id : int
        0-255 (the hardware file's ``unit_id``).
    payload : bytes
        The PDU after the function code (:func:`encode_request`), at most 252 bytes.

    Returns
    -------
    bytes

    Examples
    --------
    >>> list(encode_adu(0, 0, encode_request(0x6041, 0, size=2)))  # the manual's example
    [0, 0, 0, 0, 0, 13, 0, 43, 13, 0, 0, 0, 96, 65, 0, 0, 0, 0, 2]
    """
    if not 0 <= transaction_id <= 0xFFFF:
        raise ValueError(f"transaction id must be 0..65535, got {transaction_id}")
    if not 0 <= unit_id <= 0xFF:
        raise ValueError(f"unit id must be 0..255, got {unit_id}")
    if len(payload) > 252:  # a Modbus PDU is at most 253 bytes with its function code
        raise ValueError(f"payload of {len(payload)} bytes is longer than 252")
    return struct.pack(">HHHBB", transaction_id, 0, len(payload) + 2, unit_id,
                       GATEWAY_FUNCTION) + bytes(payload)


def parse_host(text: str, default_port: int = 502) -> tuple[str, int]:
    """Split ``"host"``, ``"host:port"`` or ``"[v6]:port"``.

    Examples
    --------
    >>> parse_host("192.168.1.11"), parse_host("127.0.0.1:5020"), parse_host("[::1]:7")
    (('192.168.1.11', 502), ('127.0.0.1', 5020), ('::1', 7))
    >>> parse_host("[::1")
    Traceback (most recent call last):
    ...
    ValueError: no closing ']' in '[::1'
    """
    s = text.strip()
    if not s:
        raise ValueError("empty host")
    if s.startswith("["):
        host, bracket, rest = s[1:].partition("]")
        if not bracket:
            raise ValueError(f"no closing ']' in {text!r}")
        if rest and not rest.startswith(":"):
            raise ValueError(f"expected ':PORT' after ']' in {text!r}")
        port = rest[1:]
        if rest and not port:
            raise ValueError(f"bad port in {text!r}: must be 1..65535")
    elif s.count(":") == 1:
        host, port = s.split(":")
    else:
        host, port = s, ""
    if not host:
        raise ValueError(f"no host in {text!r}")
    if port:
        if not port.isdigit() or not 1 <= int(port) <= 65535:
            raise ValueError(f"bad port in {text!r}: must be 1..65535")
        return host, int(port)
    return host, default_port


class _CommError(Exception):
    def __init__(self, kind: str, text: str) -> None:
        super().__init__(text)
        self.kind = kind
        self.text = text


class _GatewayClient:
    """One TCP connection to one D1, one telegram at a time (thread-safe).

    A telegram is sent whole (:func:`encode_adu`); its reply is read to exactly the length
    its MBAP header announces, within ``timeout_s`` of sending, and checked before it is
    decoded. Telegrams are never retried. The next telegram after a lost connection opens a
    new one; a timeout or a reply that does not fit its request closes the connection too,
    so that a late or misaligned reply is never taken for the answer to a later telegram.
    """

    def __init__(self, host: str, port: int, unit_id: int, timeout_s: float) -> None:
        self.host, self.port, self.unit_id = host, port, unit_id
        self.timeout_s = timeout_s
        self._sock: socket.socket | None = None
        self._tid = 0
        self._lock = threading.Lock()

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def connect(self) -> None:
        with self._lock:
            if not self._open():
                raise _CommError("connection", f"cannot connect to {self.address}")

    def close(self) -> None:
        with self._lock:
            self._drop()

    def _open(self) -> bool:
        if self._sock is not None:
            return True
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.timeout_s)
        except OSError:
            return False
        # one small frame per request, each waiting for its reply: do not hold it back
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        return True

    def _drop(self) -> None:
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.close()
            except OSError:  # closing is best effort
                pass

    def _fail(self, kind: str, text: str) -> _CommError:
        """Close the connection (its byte stream can no longer be trusted); the error."""
        self._drop()
        return _CommError(kind, text)

    def _lost(self, why: str) -> _CommError:
        return self._fail("connection", f"connection to {self.address} lost ({why})")

    def _garbled(self, what: str) -> _CommError:
        return self._fail("protocol", f"{self.address}: bad reply: {what}")

    def _recv_exactly(self, sock: socket.socket, n: int, deadline: float, got: bytes = b""
                      ) -> bytes:
        """``got`` plus the next ``n`` bytes of the stream, read before ``deadline``."""
        buf = bytearray(got)
        want = len(got) + n
        while len(buf) < want:
            left = deadline - time.monotonic()
            try:
                if left <= 0:
                    raise TimeoutError
                sock.settimeout(left)
                chunk = sock.recv(want - len(buf))
            except TimeoutError:
                if buf:
                    raise self._fail("timeout", f"incomplete reply from {self.address} within "
                                     f"{self.timeout_s:g} s ({len(buf)} bytes: "
                                     f"{bytes(buf).hex(' ')})") from None
                raise self._fail("timeout", f"no reply from {self.address} within "
                                 f"{self.timeout_s:g} s") from None
            except OSError as exc:
                raise self._lost(exc.strerror or str(exc)) from None
            if not chunk:
                raise self._lost("closed by the controller" + (" in the middle of a reply"
                                                               if buf else ""))
            buf += chunk
        return bytes(buf)

    def _exchange(self, payload: bytes) -> GatewayReply:
        with self._lock:
            if not self._open():
                raise _CommError("connection", f"connection to {self.address} lost (cannot "
                                 "connect)")
            sock = self._sock
            assert sock is not None
            self._tid = self._tid % MAX_TRANSACTION_ID + 1
            tid = self._tid
            deadline = time.monotonic() + self.timeout_s
            try:
                sock.settimeout(self.timeout_s)
                sock.sendall(encode_adu(tid, self.unit_id, payload))
            except TimeoutError:
                raise self._fail("timeout", f"{self.address} did not take the telegram "
                                 f"within {self.timeout_s:g} s") from None
            except OSError as exc:
                raise self._lost(exc.strerror or str(exc)) from None
            header = self._recv_exactly(sock, MBAP_HEADER_SIZE, deadline)
            r_tid, protocol, length, unit = struct.unpack(">HHHB", header)
            if protocol != 0 or not 2 <= length <= 254:  # 254: unit id + the longest PDU
                raise self._garbled(f"not a Modbus TCP header: {header.hex(' ')}")
            frame = self._recv_exactly(sock, length - 1, deadline, header)
            pdu = frame[MBAP_HEADER_SIZE:]
            if r_tid != tid:
                raise self._garbled(f"transaction id {r_tid} in the reply to telegram {tid}")
            if unit != self.unit_id:
                raise self._garbled(f"unit id {unit} in the reply, {self.unit_id} asked")
            if pdu[0] == GATEWAY_FUNCTION | 0x80 and len(pdu) == 2:
                raise _CommError("protocol", f"{self.address} refused the telegram (Modbus "
                                 f"exception code {pdu[1]})")
            if pdu[0] != GATEWAY_FUNCTION:
                raise self._garbled(f"function code 0x{pdu[0]:02X} in the reply to a 0x2B "
                                    f"telegram: {frame.hex(' ')}")
        try:
            return decode_response(pdu[1:])
        except ValueError as exc:
            raise _CommError("protocol", f"{self.address}: bad reply: {exc}") from None

    def read(self, obj: ODObject) -> int:
        reply = self._exchange(encode_request(obj.index, obj.subindex, size=obj.size))
        if (reply.index, reply.subindex) != (obj.index, obj.subindex) or reply.write:
            raise _CommError("protocol", f"{self.address}: reply for 0x{reply.index:04X}:"
                             f"{reply.subindex} to a read of 0x{obj.index:04X}:{obj.subindex}")
        if not 1 <= len(reply.data) <= obj.size:
            raise _CommError("protocol", f"{self.address}: {len(reply.data)} data bytes for "
                             f"{obj.name} ({obj.size} expected)")
        return int.from_bytes(reply.data, "little", signed=obj.signed)

    def write(self, obj: ODObject, value: int) -> None:
        if not obj.fits(value):
            raise ValueError(f"{value} does not fit {obj.name}")
        reply = self._exchange(encode_request(obj.index, obj.subindex, size=obj.size,
                                              value=value, signed=obj.signed))
        if (reply.index, reply.subindex) != (obj.index, obj.subindex) or not reply.write:
            raise _CommError("protocol", f"{self.address}: reply for 0x{reply.index:04X}:"
                             f"{reply.subindex} to a write of 0x{obj.index:04X}:"
                             f"{obj.subindex}")


# ---------------------------------------------------------------------------------------------
# one axis
# ---------------------------------------------------------------------------------------------


class _Axis:
    """One D1: calibration, guarded writes and the CiA 402 sequences."""

    def __init__(self, index: int, limits: AxisLimits, cal: AxisCalibration,
                 client: _GatewayClient, clock: Clock, ack_timeout_s: float,
                 poll_s: float, ack_poll_s: float = 0.002) -> None:
        self.index = index
        self.limits = limits
        self.cal = cal
        self.client = client
        self.clock = clock
        self.ack_timeout_s = ack_timeout_s
        self.poll_s = poll_s
        self.ack_poll_s = ack_poll_s
        self.statusword = 0
        lo, hi = sorted((cal.to_counts(limits.lower), cal.to_counts(limits.upper)))
        self.raw_bounds = (lo, hi)
        self.count_bounds = (math.ceil(lo - 1e-9), math.floor(hi + 1e-9))
        self.max_speed_counts = math.floor(cal.rate_to_counts(limits.max_speed) * (1 + 1e-12))
        self.max_acc_counts = math.floor(
            cal.rate_to_counts(limits.max_acceleration) * (1 + 1e-12))
        self._last_velocity: int | None = None

    # ----- errors ---------------------------------------------------------------------------

    def error(self, reason: str, kind: str) -> AxisError:
        return AxisError(reason, axis=self.index, axis_name=self.limits.name, kind=kind)

    def refuse(self, reason: str) -> SafetyError:
        return SafetyError(reason, axis=self.index, axis_name=self.limits.name)

    def call(self, fn: Callable[[], T]) -> T:
        try:
            return fn()
        except _CommError as exc:
            raise self.error(exc.text, exc.kind) from None

    # ----- guarded writes (the last check before a telegram) --------------------------------

    def target_counts(self, x: float) -> int:
        bad = self.limits.problem(x)
        if bad:
            raise self.refuse(bad)
        raw = self.cal.to_counts(x)
        lo, hi = self.count_bounds
        c = min(max(round(raw), lo), hi)  # rounding only: raw is within the bounds
        if not lo <= c <= hi or abs(c - raw) > 1.0:
            raise self.refuse(f"target {x!r} = {raw!r} controller units outside [{lo}, {hi}]")
        return c

    def rate_counts(self, rate: float, limit_counts: int, what: str) -> int:
        c = round(self.cal.rate_to_counts(rate))
        c = max(c, 1)
        if c > limit_counts:
            raise self.refuse(f"{what} {rate!r} {self.limits.unit}/s = {c} controller units "
                              f"exceeds the limit {limit_counts}")
        return c

    def write_target(self, x: float) -> None:
        c = self.target_counts(x)
        self.call(lambda: self.client.write(OD.TARGET_POSITION, c))

    def write_velocity(self, v: float, obj: ODObject = OD.PROFILE_VELOCITY) -> None:
        c = self.rate_counts(v, self.max_speed_counts, "speed")
        if obj is OD.PROFILE_VELOCITY and c == self._last_velocity:
            return
        self.call(lambda: self.client.write(obj, c))
        if obj is OD.PROFILE_VELOCITY:
            self._last_velocity = c

    def write_acceleration(self, a: float, obj: ODObject, *, limited: bool = True) -> None:
        limit = self.max_acc_counts if limited else 2**32 - 1
        c = self.rate_counts(a, limit, "acceleration")
        self.call(lambda: self.client.write(obj, c))

    def write_cw(self, value: int) -> None:
        self.call(lambda: self.client.write(OD.CONTROLWORD, value))

    def read_sw(self) -> int:
        self.statusword = self.call(lambda: self.client.read(OD.STATUSWORD))
        return self.statusword

    def position(self) -> float:
        counts = self.call(lambda: self.client.read(OD.POSITION_ACTUAL))
        return self.cal.from_counts(counts)

    # ----- checks and waits -----------------------------------------------------------------

    def fault_text(self, sw: int) -> str:
        try:
            code = f", error code 0x{self.client.read(OD.ERROR_CODE):04X}"
        except _CommError:
            code = ""
        return f"fault (statusword 0x{sw:04X}{code})"

    def check(self, *, operation: bool = True) -> int:
        sw = self.read_sw()
        if sw & SW_FAULT:
            raise self.error(self.fault_text(sw), "fault")
        if operation and state_name(sw) != "operation enabled":
            raise self.error(f"left operation enabled: now {state_name(sw)} (statusword "
                             f"0x{sw:04X})", "state")
        return sw

    def wait_sw(self, done: Callable[[int], bool], what: str, timeout_s: float,
                *, operation: bool = True, hint: str = "", poll_s: float | None = None) -> int:
        deadline = self.clock.now() + timeout_s
        while True:
            sw = self.check(operation=operation)
            if done(sw):
                return sw
            if self.clock.now() >= deadline:
                raise self.error(f"{what} not seen within {timeout_s:g} s (statusword "
                                 f"0x{sw:04X}: {state_name(sw)}){hint}", "timeout")
            self.clock.sleep(self.ack_poll_s if poll_s is None else poll_s)

    def set_mode(self, mode: int) -> None:
        self.call(lambda: self.client.write(OD.MODES, mode))
        deadline = self.clock.now() + self.ack_timeout_s
        while True:
            shown = self.call(lambda: self.client.read(OD.MODES_DISPLAY))
            if shown == mode:
                return
            if self.clock.now() >= deadline:
                raise self.error(f"mode {mode} not confirmed in 0x6061 within "
                                 f"{self.ack_timeout_s:g} s (shows {shown})", "timeout")
            self.clock.sleep(self.ack_poll_s)

    # ----- sequences ------------------------------------------------------------------------

    def connect(self) -> None:
        self.call(self.client.connect)
        sw = self.read_sw()
        if self.cal.feed_constant is not None:
            feed = self.call(lambda: self.client.read(OD.FEED))
            revs = self.call(lambda: self.client.read(OD.FEED_REVOLUTIONS))
            if (feed, revs) != tuple(self.cal.feed_constant):
                raise self.error(
                    f"the controller's feed constant 0x6092 is [{feed}, {revs}], the hardware "
                    f"file expects {list(self.cal.feed_constant)}: its position units differ "
                    "from the calibration; refusing to drive it", "config")
        self.statusword = sw

    def enable(self, reset_faults: bool, write_limits: bool) -> None:
        sw = self.read_sw()
        if sw & SW_FAULT:
            if not reset_faults:
                raise self.error(self.fault_text(sw) + ": clear the cause, then enable with "
                                 "reset_faults=True", "fault")
            self.write_cw(CW_DISABLE_VOLTAGE)
            self.write_cw(CW_FAULT_RESET)  # rising edge of bit 7
            self.wait_sw(lambda s: not s & SW_FAULT, "fault reset", self.ack_timeout_s,
                         operation=False)
        self.write_acceleration(self.limits.max_acceleration, OD.PROFILE_ACCELERATION)
        self.write_acceleration(self.limits.max_acceleration, OD.PROFILE_DECELERATION)
        qs = self.cal.quick_stop_deceleration or self.limits.max_acceleration
        self.write_acceleration(qs, OD.QUICK_STOP_DECELERATION, limited=False)
        if write_limits:
            lo, hi = self.count_bounds
            self.call(lambda: self.client.write(OD.LIMIT_MIN, lo))
            self.call(lambda: self.client.write(OD.LIMIT_MAX, hi))
        self.set_mode(MODE_PROFILE_POSITION)
        self._last_velocity = None
        state = state_name(self.read_sw())
        if state == "operation enabled":
            self.write_cw(CW_ENABLE_OPERATION)  # clears a halt or a pending set-point bit
            return
        if state not in ("switch on disabled", "ready to switch on", "switched on"):
            self.write_cw(CW_DISABLE_VOLTAGE)  # e.g. after a quick stop
            self.wait_sw(lambda s: state_name(s) == "switch on disabled",
                         "state 'switch on disabled'", self.ack_timeout_s, operation=False)
        for cw, wanted in ((CW_SHUTDOWN, "ready to switch on"),
                           (CW_SWITCH_ON, "switched on"),
                           (CW_ENABLE_OPERATION, "operation enabled")):
            self.write_cw(cw)
            self.wait_sw(lambda s, st=wanted: state_name(s) == st, f"state {wanted!r}",
                         self.ack_timeout_s, operation=False,
                         hint=" (is the controller's enable input on?)"
                         if wanted == "operation enabled" else "")

    def home(self, timeout_s: float, stop_requested: Callable[[], bool] = lambda: False
             ) -> None:
        cal = self.cal
        speed = cal.homing_speed if cal.homing_speed is not None else 0.1 * self.limits.max_speed
        zero_speed = cal.homing_zero_speed if cal.homing_zero_speed is not None else speed / 2
        acc = (cal.homing_acceleration if cal.homing_acceleration is not None
               else self.limits.max_acceleration)
        self.set_mode(MODE_HOMING)
        self.call(lambda: self.client.write(OD.HOMING_METHOD, cal.homing_method))
        self.write_velocity(speed, OD.HOMING_SPEED_SWITCH)
        self.write_velocity(zero_speed, OD.HOMING_SPEED_ZERO)
        self.write_acceleration(acc, OD.HOMING_ACCELERATION)
        self.write_cw(CW_ENABLE_OPERATION)
        self.write_cw(CW_ENABLE_OPERATION | CW_NEW_SETPOINT)  # start homing
        deadline = self.clock.now() + timeout_s
        while True:
            if stop_requested():
                self.halt()
                raise RunAborted("homing stopped on request", axis=self.index,
                                 axis_name=self.limits.name)
            sw = self.check()
            if sw & SW_HOMING_ERROR:
                raise self.error(f"homing error (statusword 0x{sw:04X}, method "
                                 f"{cal.homing_method})", "fault")
            if sw & SW_ACK and sw & SW_TARGET_REACHED:
                break
            if self.clock.now() >= deadline:
                raise self.error(f"homing not finished within {timeout_s:g} s", "timeout")
            self.clock.sleep(self.poll_s)
        self.write_cw(CW_ENABLE_OPERATION)
        self.set_mode(MODE_PROFILE_POSITION)
        self._last_velocity = None
        x = self.position()
        lo, hi = self.limits.lower, self.limits.upper
        margin = 0.1 * (hi - lo)
        if not lo - margin <= x <= hi + margin:
            raise self.error(
                f"after homing the axis reports {x:.6g} {self.limits.unit}, far outside its "
                f"range [{lo:g}, {hi:g}]: check zero_offset, direction and units_per_"
                f"{'rad' if self.limits.unit == 'rad' else 'metre'}", "config")

    def setpoint(self, x: float, v: float) -> None:
        counts = self.target_counts(x)  # refuse before anything is written
        self.rate_counts(v, self.max_speed_counts, "speed")
        if self.statusword & SW_ACK:  # a previous acknowledge still showing
            self.wait_sw(lambda s: not s & SW_ACK, "set-point acknowledge cleared",
                         self.ack_timeout_s)
        self.write_velocity(v)
        self.call(lambda: self.client.write(OD.TARGET_POSITION, counts))
        self.write_cw(CW_ENABLE_OPERATION | CW_NEW_SETPOINT | CW_CHANGE_IMMEDIATELY)
        self.wait_sw(lambda s: bool(s & SW_ACK), "set-point acknowledge (statusword bit 12)",
                     self.ack_timeout_s)
        self.write_cw(CW_ENABLE_OPERATION)

    def halt(self) -> None:
        self.write_cw(CW_ENABLE_OPERATION | CW_HALT)

    def quick_stop(self) -> None:
        self.write_cw(CW_QUICK_STOP)


# ---------------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------------


class DryveDriver(Driver):
    """Three (or n) dryve D1 controllers over Modbus TCP, one per axis.

    Parameters
    ----------
    robot : Robot or Design
    hardware : HardwareConfig
        Calibration, limits and addresses of the axes (:func:`pcmkit.hardware.load_hardware`).
        A design without max_speed (or max_acceleration) needs them here.
    hosts : sequence of str, optional
        ``"host"`` or ``"host:port"`` per axis; overrides the hardware file's hosts.
    clock : Clock, optional
        Time source for the waits (default the wall clock; tests use a virtual one shared
        with simulated controllers).
    homing_timeout_s : float, optional
        Overrides the hardware file's per-axis homing timeouts.

    Notes
    -----
    The axes are talked to in parallel (one thread and one TCP connection per axis). A
    software stop needs a working connection: wire the rig's hardware emergency stop.
    """

    kind = "dryve"

    def __init__(
        self,
        robot: Any,
        hardware: HardwareConfig,
        *,
        hosts: Sequence[str] | None = None,
        clock: Clock | None = None,
        homing_timeout_s: float | None = None,
    ) -> None:
        if hardware is None:
            raise ValueError("the dryve driver needs a hardware file (calibration of the axes)")
        if hosts is not None:
            hardware = hardware.with_hosts(list(hosts))
        axes = axis_limits(robot, hardware)
        missing = [i for i, a in enumerate(hardware.axes) if not a.host]
        if missing:
            raise ValueError(
                f"no controller address for axis {missing[0] + 1}: give --hosts or host in "
                f"axes[{missing[0]}] of {hardware.source}")
        self.hardware = hardware
        super().__init__(robot, axes, clock=clock or RealClock(),
                         poll_interval_s=hardware.poll_interval_s,
                         position_window=[a.position_window for a in hardware.axes])
        self.homing_timeout_s = homing_timeout_s
        self._axes: list[_Axis] = []
        self._pool: concurrent.futures.ThreadPoolExecutor | None = None
        self.addresses = []
        for cal in hardware.axes:
            host, port = parse_host(str(cal.host), cal.port)
            self.addresses.append((host, port))

    # ----- parallel helpers -----------------------------------------------------------------

    def _each(self, fn: Callable[[_Axis], T]) -> list[T]:
        """Run fn on every axis in parallel; raise the first error (in axis order)."""
        results, errors = self._each_collect(fn)
        if errors:
            raise errors[0]
        return results  # type: ignore[return-value]

    def _each_collect(self, fn: Callable[[_Axis], T]) -> tuple[list[T | None], list[DriverError]]:
        if self._pool is None:
            raise DriverError("not connected", kind="state")
        futures = [self._pool.submit(fn, ax) for ax in self._axes]
        results: list[T | None] = []
        errors: list[DriverError] = []
        for ax, fut in zip(self._axes, futures, strict=True):
            try:
                results.append(fut.result())
            except DriverError as exc:
                results.append(None)
                errors.append(exc)
            except Exception as exc:  # a bug or an unexpected library error: still per axis
                results.append(None)
                errors.append(ax.error(f"{type(exc).__name__}: {exc}", "protocol"))
        return results, errors

    # ----- primitives -----------------------------------------------------------------------

    def _connect(self) -> None:
        clients = []
        for (host, port), cal in zip(self.addresses, self.hardware.axes, strict=True):
            clients.append(_GatewayClient(host, port, cal.unit_id, self.hardware.timeout_s))
        self._axes = [
            _Axis(i, lim, cal, client, self.clock, self.hardware.ack_timeout_s,
                  self.poll_interval_s)
            for i, (lim, cal, client) in enumerate(zip(self.axes, self.hardware.axes, clients,
                                                       strict=True))
        ]
        self._pool = concurrent.futures.ThreadPoolExecutor(
            max_workers=len(self._axes), thread_name_prefix="pcmkit-dryve")
        try:
            self._each(lambda ax: ax.connect())
        except DriverError:
            self._disconnect()
            raise

    def _disconnect(self) -> None:
        for ax in self._axes:
            try:
                ax.client.close()
            except Exception:  # noqa: BLE001 - closing is best effort
                pass
        if self._pool is not None:
            self._pool.shutdown(wait=True)
        self._pool = None

    def _enable(self, reset_faults: bool) -> None:
        write_limits = self.hardware.write_software_limits
        self._each(lambda ax: ax.enable(reset_faults, write_limits))

    def _home_axes(self, timeout_s: float | None) -> None:
        def home(ax: _Axis) -> None:
            limit = timeout_s or self.homing_timeout_s or ax.cal.homing_timeout_s
            ax.home(limit, self._stop_request.is_set)

        self._each(home)

    def _command(self, targets: NDArray[np.float64], speeds: NDArray[np.float64]) -> None:
        for ax, x, v in zip(self._axes, targets, speeds, strict=True):  # refuse before writing
            ax.target_counts(float(x))
            ax.rate_counts(float(v), ax.max_speed_counts, "speed")
        plan = [(float(x), float(v)) for x, v in zip(targets, speeds, strict=True)]
        self._each(lambda ax: ax.setpoint(*plan[ax.index]))

    def _read_positions(self) -> NDArray[np.float64]:
        return np.array(self._each(lambda ax: ax.position()), dtype=float)

    def _check_health(self) -> None:
        self._each(lambda ax: ax.check())

    def _axis_reached(self) -> bool:
        return all(ax.statusword & SW_TARGET_REACHED for ax in self._axes)

    def _halt(self) -> list[DriverError]:
        if self._pool is None:
            return []
        return self._each_collect(lambda ax: ax.halt())[1]

    def _quick_stop(self) -> list[DriverError]:
        if self._pool is None:
            return []
        return self._each_collect(lambda ax: ax.quick_stop())[1]

