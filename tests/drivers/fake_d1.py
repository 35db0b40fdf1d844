"""Fake igus dryve D1 controllers: Modbus TCP servers on 127.0.0.1 for the driver tests.

Each :class:`FakeD1` listens on an ephemeral port and answers the D1's Modbus TCP gateway
telegrams (function 0x2B, MEI 0x0D) with its own decoder (it shares no code with the
driver). It models:

* the CiA 402 state machine on the controlword 0x6040 / statusword 0x6041 (switch on
  disabled, ready to switch on, switched on, operation enabled, quick stop active, fault;
  fault reset on the rising edge of bit 7);
* modes 1 (profile position: the set-point handshake with bit 4 / bit 12, "change set
  immediately" bit 5, halt bit 8, target reached bit 10) and 6 (homing: methods 17/18 search
  a switch at the homing speed, 35/37 take the current position; bit 12 attained, bit 13
  error), with 0x6061 mirroring 0x6060;
* position ramps: the axis accelerates with 0x6083, decelerates with 0x6084 and never
  exceeds the profile velocity 0x6081 (positions in controller units, time from a shared
  clock, so a virtual clock makes the tests fast);
* the feed constant 0x6092 (read-only), the error code 0x603F, read-only objects, writes of
  the wrong size (answered with a Modbus exception);
* injected faults: the fault bit after the n-th set-point, a dropped connection (and no
  reconnection) after the n-th set-point, slow replies after the n-th set-point;
* the D1's habit of echoing only the low byte of the transaction id.

Every write is recorded as ``(time, index, subindex, value)`` in ``writes``.
"""

from __future__ import annotations

import math
import socket
import struct
import threading
import time
from dataclasses import dataclass, field
from typing import Any

# object dictionary: (index, sub) -> (size, signed, writable)
OBJECTS: dict[tuple[int, int], tuple[int, bool, bool]] = {
    (0x6040, 0): (2, False, True),
    (0x6041, 0): (2, False, False),
    (0x603F, 0): (2, False, False),
    (0x6060, 0): (1, True, True),
    (0x6061, 0): (1, True, False),
    (0x6064, 0): (4, True, False),
    (0x6067, 0): (4, False, True),
    (0x607A, 0): (4, True, True),
    (0x607B, 1): (4, True, True),
    (0x607B, 2): (4, True, True),
    (0x6081, 0): (4, False, True),
    (0x6083, 0): (4, False, True),
    (0x6084, 0): (4, False, True),
    (0x6085, 0): (4, False, True),
    (0x6092, 1): (4, False, False),
    (0x6092, 2): (4, False, False),
    (0x6098, 0): (1, True, True),
    (0x6099, 1): (4, False, True),
    (0x6099, 2): (4, False, True),
    (0x609A, 0): (4, False, True),
}

SOD, RTSO, SO, OE, QSA, FAULT = (
    "switch on disabled", "ready to switch on", "switched on", "operation enabled",
    "quick stop active", "fault",
)
_STATE_BITS = {SOD: 0x0040, RTSO: 0x0021, SO: 0x0023, OE: 0x0027, QSA: 0x0007, FAULT: 0x0008}
_STEP = 1e-3


@dataclass
class Faults:
    """What to break, counted in accepted set-points (rising edges of bit 4 in mode 1)."""

    fault_after_setpoints: int | None = None
    fault_code: int = 0x8611  # following error
    drop_after_setpoints: int | None = None
    slow_after_setpoints: int | None = None
    slow_delay_s: float = 4.0  # beyond the test rigs' reply timeout (2 s)
    start_in_fault: bool = False


@dataclass
class FakeD1:
    """One fake D1 controller."""

    name: str
    clock: Any  # .now() -> float
    feed: tuple[int, int] = (6000, 1)
    start_counts: int = 23000
    switch_at: int = 20000  # reported position of the homing switch before homing
    window: int = 5  # counts: target reached window
    echo_tid_low_byte: bool = True
    faults: Faults = field(default_factory=Faults)

    def __post_init__(self) -> None:
        self.values: dict[tuple[int, int], int] = {k: 0 for k in OBJECTS}
        self.values[(0x6092, 1)], self.values[(0x6092, 2)] = self.feed
        self.values[(0x6067, 0)] = self.window
        self.state = FAULT if self.faults.start_in_fault else SOD
        if self.faults.start_in_fault:
            self.values[(0x603F, 0)] = 0x7500
        self.pos = float(self.start_counts)
        self.vel = 0.0
        self.target = self.pos
        self.v_prof = 0.0
        self.acc = 0.0
        self.dec = 0.0
        self.qs_dec = 0.0
        self.halted = False
        self.ack = False
        self.homing = False
        self.homing_attained = False
        self.homing_error = False
        self.last_cw = 0
        self.t_last = self.clock.now()
        self.writes: list[tuple[float, int, int, int]] = []
        self.rejected: list[tuple[int, int, str]] = []
        self.setpoints: list[tuple[float, int, int]] = []  # (t, target counts, velocity)
        self.requests = 0
        self.dropped = False
        self.peak_speed = 0.0
        self.lock = threading.RLock()
        self._server: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []
        self._stopping = threading.Event()

    # ----- network ----------------------------------------------------------------------------

    def start(self) -> FakeD1:
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(("127.0.0.1", 0))
        srv.listen(4)
        srv.settimeout(0.05)
        self._server = srv
        self.port = srv.getsockname()[1]
        t = threading.Thread(target=self._accept_loop, name=f"fake-d1-{self.name}", daemon=True)
        t.start()
        self._threads.append(t)
        return self

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def stop(self) -> None:
        self._stopping.set()
        self._close_listener()
        for c in list(self._conns):
            _close(c)
        for t in self._threads:
            t.join(timeout=2.0)

    def _close_listener(self) -> None:
        if self._server is not None:
            _close(self._server)
            self._server = None

    def _accept_loop(self) -> None:
        while not self._stopping.is_set():
            srv = self._server
            if srv is None:
                return
            try:
                conn, _ = srv.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            if self.dropped:
                _close(conn)
                continue
            conn.settimeout(0.1)
            self._conns.append(conn)
            t = threading.Thread(target=self._serve, args=(conn,), daemon=True)
            t.start()
            self._threads.append(t)

    def _serve(self, conn: socket.socket) -> None:
        buf = b""
        while not self._stopping.is_set():
            try:
                chunk = conn.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                break
            if not chunk:
                break
            buf += chunk
            while len(buf) >= 7:
                length = struct.unpack(">H", buf[4:6])[0]
                if len(buf) < 6 + length:
                    break
                adu, buf = buf[: 6 + length], buf[6 + length :]
                if not self._answer(conn, adu):
                    _close(conn)
                    return
        _close(conn)

    def _answer(self, conn: socket.socket, adu: bytes) -> bool:
        with self.lock:
            self.requests += 1
            if self.dropped:
                return False
            n_sp = len(self.setpoints)
            f = self.faults
            if f.drop_after_setpoints is not None and n_sp >= f.drop_after_setpoints:
                self.dropped = True
                self._close_listener()  # and refuse to be reached again
                return False
            slow = f.slow_after_setpoints is not None and n_sp >= f.slow_after_setpoints
            reply = self._handle(adu)
        if slow:
            time.sleep(f.slow_delay_s)
        tid = adu[0:2]
        if self.echo_tid_low_byte:
            tid = bytes([0, adu[1]])
        frame = tid + b"\x00\x00" + struct.pack(">H", len(reply) + 1) + adu[6:7] + reply
        try:
            conn.sendall(frame)
        except OSError:
            return False
        return True

    # ----- telegrams --------------------------------------------------------------------------

    def _handle(self, adu: bytes) -> bytes:
        pdu = adu[7:]
        if adu[2:4] != b"\x00\x00" or len(pdu) < 12 or pdu[0] != 0x2B or pdu[1] != 0x0D:
            self.rejected.append((0, 0, f"malformed telegram {adu.hex(' ')}"))
            return bytes([0xAB, 0x01])
        write = pdu[2]
        index = (pdu[5] << 8) | pdu[6]
        sub = pdu[7]
        count = pdu[11]
        data = pdu[12:]
        key = (index, sub)
        if key not in OBJECTS:
            self.rejected.append((index, sub, "unknown object"))
            return bytes([0xAB, 0x02])
        size, signed, writable = OBJECTS[key]
        now = self.clock.now()
        self._advance(now)
        if write == 0:
            if data or count not in (size, 4):
                self.rejected.append((index, sub, f"bad read count {count}"))
                return bytes([0xAB, 0x03])
            value = self._read(key)
            return bytes(pdu[0:11]) + bytes([size]) + value.to_bytes(size, "little",
                                                                      signed=signed)
        if write != 1 or count != size or len(data) != size:
            self.rejected.append((index, sub, f"bad write: count {count}, {len(data)} bytes"))
            return bytes([0xAB, 0x03])
        if not writable:
            self.rejected.append((index, sub, "read-only"))
            return bytes([0xAB, 0x02])
        value = int.from_bytes(data, "little", signed=signed)
        self.writes.append((now, index, sub, value))
        self._write(key, value, now)
        return bytes(pdu[0:11]) + bytes([0])

    def _read(self, key: tuple[int, int]) -> int:
        if key == (0x6041, 0):
            return self.statusword()
        if key == (0x6064, 0):
            return int(round(self.pos))
        if key == (0x6061, 0):
            return self.values[(0x6060, 0)]
        return self.values[key]

    def statusword(self) -> int:
        sw = _STATE_BITS[self.state] | 0x0200  # bit 9 remote
        if self.state in (SO, OE):
            sw |= 0x0010  # voltage enabled
        if self.state != QSA:
            sw |= 0x0020 if self.state not in (FAULT,) else 0
        mode = self.values[(0x6060, 0)]
        if self.state == OE:
            if mode == 1:
                if self.ack:
                    sw |= 1 << 12
                if self.vel == 0.0 and (self.halted or abs(self.pos - self.target) <= self.window):
                    sw |= 1 << 10
            elif mode == 6:
                if self.homing_attained:
                    sw |= (1 << 12) | (1 << 10)
                if self.homing_error:
                    sw |= 1 << 13
        return sw

    def _write(self, key: tuple[int, int], value: int, now: float) -> None:
        self.values[key] = value
        if key == (0x6040, 0):
            self._controlword(value)

    # ----- CiA 402 ----------------------------------------------------------------------------

    def _controlword(self, cw: int) -> None:
        rising = cw & ~self.last_cw
        self.last_cw = cw
        st = self.state
        if st == FAULT:
            if rising & 0x80:
                self.state = SOD
                self.values[(0x603F, 0)] = 0
            return
        if cw & 0x82 == 0x00:  # disable voltage
            self._stop_now()
            self.state = SOD
            return
        if cw & 0x86 == 0x02:  # quick stop
            if st == OE:
                self.state = QSA
                self._brake(self.values[(0x6085, 0)] or 1)
            elif st in (RTSO, SO):
                self.state = SOD
            return
        if cw & 0x87 == 0x06:  # shutdown
            if st in (SOD, SO, OE):
                self._stop_now()
                self.state = RTSO
            return
        if cw & 0x8F == 0x07:  # switch on / disable operation
            if st in (RTSO, OE):
                self._stop_now()
                self.state = SO
            return
        if cw & 0x8F == 0x0F:  # enable operation
            if st in (SO, OE):
                self.state = OE
            else:
                return
            mode = self.values[(0x6060, 0)]
            self.halted = bool(cw & 0x100)
            if self.halted:
                self._brake(self.values[(0x6084, 0)] or 1)
            if mode == 1:
                if rising & 0x10:
                    self._new_setpoint(cw)
                if not cw & 0x10:
                    self.ack = False
            elif mode == 6 and rising & 0x10:
                self._start_homing()

    def _new_setpoint(self, cw: int) -> None:
        target = self.values[(0x607A, 0)]
        if cw & 0x40:
            target += int(round(self.target))
        self.target = float(target)
        self.v_prof = float(self.values[(0x6081, 0)])
        self.acc = float(self.values[(0x6083, 0)])
        self.dec = float(self.values[(0x6084, 0)])
        self.ack = True
        self.setpoints.append((self.clock.now(), target, int(self.v_prof)))
        f = self.faults
        if f.fault_after_setpoints is not None and len(self.setpoints) >= f.fault_after_setpoints:
            self.inject_fault(f.fault_code)

    def _start_homing(self) -> None:
        method = self.values[(0x6098, 0)]
        self.homing_attained = False
        self.homing_error = False
        if method in (35, 37):
            self._rezero()
            return
        if method not in (17, 18):
            self.homing_error = True
            return
        self.homing = True
        self.target = -1e12 if method == 17 else 1e12
        self.v_prof = float(self.values[(0x6099, 1)])
        self.acc = self.dec = float(self.values[(0x609A, 0)])

    def _rezero(self) -> None:
        self.pos -= self.switch_at if self.homing else self.pos
        self.switch_at = 0
        self.vel = 0.0
        self.target = self.pos
        self.homing = False
        self.homing_attained = True

    def inject_fault(self, code: int = 0x8611) -> None:
        with self.lock:
            self.state = FAULT
            self.values[(0x603F, 0)] = code
            self._stop_now()

    def _stop_now(self) -> None:
        self.vel = 0.0
        self.target = self.pos
        self.homing = False
        self.ack = False

    def _brake(self, dec: float) -> None:
        self.dec = float(dec)
        stop = self.vel * abs(self.vel) / (2.0 * self.dec) if self.dec > 0 else 0.0
        self.target = self.pos + stop

    # ----- motion -----------------------------------------------------------------------------

    def _advance(self, now: float) -> None:
        dt = now - self.t_last
        self.t_last = now
        if dt <= 0 or self.state not in (OE, QSA):
            return
        while dt > 0:
            h = min(dt, _STEP)
            dt -= h
            if self.homing:
                crossed = (self.pos <= self.switch_at if self.target < 0
                           else self.pos >= self.switch_at)
                if crossed:
                    self._rezero()
                    return
            err = self.target - self.pos
            if self.vel == 0.0 and abs(err) < 1e-9:
                break
            acc = max(self.acc, 1.0)
            dec = max(self.dec, 1.0)
            if abs(err) <= 0.5 * dec * h * h and abs(self.vel) <= dec * h:
                self.pos, self.vel = self.target, 0.0
                break
            v_stop = math.sqrt(max(2.0 * dec * (abs(err) - 0.5 * dec * h * h), 0.0))
            v_max = self.v_prof if self.state == OE else abs(self.vel)
            v_des = math.copysign(min(v_max, v_stop), err)
            limit = (acc if abs(v_des) > abs(self.vel) and v_des * self.vel >= 0 else dec) * h
            v_new = self.vel + max(-limit, min(limit, v_des - self.vel))
            self.pos += 0.5 * (self.vel + v_new) * h
            self.vel = v_new
            self.peak_speed = max(self.peak_speed, abs(v_new))
        if self.state == QSA and self.vel == 0.0:
            self.state = SOD


def _close(s: socket.socket) -> None:
    try:
        s.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    try:
        s.close()
    except OSError:
        pass


def start_rig(n: int, clock: Any, **kwargs: Any) -> list[FakeD1]:
    """Start n fake controllers (kwargs per controller may be lists of length n)."""
    fakes = []
    for i in range(n):
        kw = {k: (v[i] if isinstance(v, list) else v) for k, v in kwargs.items()}
        fakes.append(FakeD1(name=f"axis{i + 1}", clock=clock, **kw).start())
    return fakes
