"""The dryve driver's Modbus TCP framing, byte by byte, against a scripted server.

The server here answers each request frame with exactly the bytes a test gives it (a
well-formed reply, a Modbus exception, a wrong transaction id, a short frame, nothing, a
closed connection), so every reply check of the client is exercised. Replies are built by
hand with :mod:`struct`, not with the driver's code.
"""

from __future__ import annotations

import socket
import struct
import threading
import time

import pytest

from pcmkit.drivers import AxisError
from pcmkit.drivers.dryve import OD, DryveDriver, _CommError, _GatewayClient

CLOSE = object()  # a script step: close the connection
TIMEOUT = 1.0


class Scripted:
    """A TCP server on 127.0.0.1 that answers request k with the steps ``script(adu, k)``.

    A step is bytes (sent), a float (seconds slept) or :data:`CLOSE`; no steps: no reply.
    ``requests`` records ``(connection number, request frame)``.
    """

    def __init__(self, script):
        self.script = script
        self.requests: list[tuple[int, bytes]] = []
        self.connections = 0
        self._listener: socket.socket | None = socket.create_server(("127.0.0.1", 0))
        self._listener.settimeout(0.05)
        self.port = self._listener.getsockname()[1]
        self.address = f"127.0.0.1:{self.port}"
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._accept, daemon=True)]
        self._threads[0].start()

    def close_listener(self) -> None:
        """Stop listening; return once connections are refused."""
        if self._listener is not None:
            self._listener.close()
            self._listener = None
        # the socket listens until the accept call in progress returns
        self._threads[0].join(timeout=2.0)

    def stop(self) -> None:
        self._stop.set()
        self.close_listener()
        for t in self._threads:
            t.join(timeout=2.0)

    def _accept(self) -> None:
        while not self._stop.is_set() and self._listener is not None:
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self.connections += 1
            t = threading.Thread(target=self._serve, args=(conn, self.connections), daemon=True)
            t.start()
            self._threads.append(t)

    def _serve(self, conn: socket.socket, number: int) -> None:
        with conn:
            conn.settimeout(0.05)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # pieces go out as given
            buf = b""
            while not self._stop.is_set():
                try:
                    chunk = conn.recv(4096)
                except TimeoutError:
                    continue
                except OSError:
                    return
                if not chunk:
                    return
                buf += chunk
                while len(buf) >= 6 and len(buf) >= 6 + int.from_bytes(buf[4:6], "big"):
                    n = 6 + int.from_bytes(buf[4:6], "big")
                    adu, buf = buf[:n], buf[n:]
                    k = len(self.requests)
                    self.requests.append((number, adu))
                    for step in self.script(adu, k):
                        if step is CLOSE:
                            return
                        try:
                            if isinstance(step, float):
                                time.sleep(step)
                            else:
                                conn.sendall(step)
                        except OSError:  # the client gave up on this connection
                            return


def frame(adu: bytes, pdu: bytes, *, tid=None, protocol=0, length=None, unit=None) -> bytes:
    """A reply to ``adu`` carrying ``pdu`` (function code first); MBAP fields overridable."""
    tid = int.from_bytes(adu[0:2], "big") if tid is None else tid
    unit = adu[6] if unit is None else unit
    length = len(pdu) + 1 if length is None else length
    return struct.pack(">HHHB", tid, protocol, length, unit) + pdu


def answer(adu: bytes, data: bytes, *, count=None) -> bytes:
    """The gateway PDU answering ``adu``: its function code and head, the byte count, data."""
    return adu[7:18] + bytes([len(data) if count is None else count]) + data


def statusword(value: int):
    """A script: every read answered with ``value`` (2 bytes, little-endian)."""
    return lambda adu, k: [frame(adu, answer(adu, value.to_bytes(2, "little")))]


@pytest.fixture
def serve():
    servers = []

    def start(script):
        srv = Scripted(script)
        servers.append(srv)
        return srv

    yield start
    for srv in servers:
        srv.stop()


def _client(srv, unit_id=7):
    return _GatewayClient("127.0.0.1", srv.port, unit_id, TIMEOUT)


def _fails(client, obj=OD.STATUSWORD) -> _CommError:
    with pytest.raises(_CommError) as info:
        client.read(obj)
    return info.value


def test_request_bytes_match_the_manual_layout(serve):
    srv = serve(statusword(0x0627))
    client = _client(srv)
    assert client.read(OD.STATUSWORD) == 0x0627
    client.write(OD.TARGET_POSITION, -30000)
    # MBAP: transaction id 1, protocol 0, 13 bytes follow, unit 7; then 0x2B, MEI 0x0D,
    # read, reserved, node 0, index 0x6041, sub-index 0, three zero bytes, 2 bytes
    assert srv.requests[0][1] == bytes([0, 1, 0, 0, 0, 13, 7, 0x2B, 0x0D, 0, 0, 0, 0x60, 0x41,
                                        0, 0, 0, 0, 2])
    # a write: transaction id 2, 17 bytes follow, the value -30000 little-endian signed
    assert srv.requests[1][1] == bytes([0, 2, 0, 0, 0, 17, 7, 0x2B, 0x0D, 1, 0, 0, 0x60, 0x7A,
                                        0, 0, 0, 0, 4, 0xD0, 0x8A, 0xFF, 0xFF])
    client.close()


def test_transaction_ids_stay_below_256(serve):
    srv = serve(statusword(0x0627))
    client = _client(srv)
    for _ in range(600):
        client.read(OD.STATUSWORD)
    tids = [int.from_bytes(adu[0:2], "big") for _n, adu in srv.requests]
    assert tids == [k % 255 + 1 for k in range(600)]  # 1..255, then 1 again
    assert srv.connections == 1
    client.close()


def test_a_reply_in_pieces_is_read_whole(serve):
    def script(adu, k):
        data = (-123456).to_bytes(4, "little", signed=True)
        reply = frame(adu, answer(adu, data))
        return [b for i in range(len(reply)) for b in (reply[i:i + 1], 0.002)]

    srv = serve(script)
    client = _client(srv)
    assert client.read(OD.POSITION_ACTUAL) == -123456
    assert client.read(OD.POSITION_ACTUAL) == -123456  # nothing left over in the stream
    client.close()


def test_a_modbus_exception_reply_names_the_code_and_keeps_the_connection(serve):
    srv = serve(lambda adu, k: [frame(adu, bytes([0xAB, 0x02]))] if k == 0
                else statusword(0x0627)(adu, k))
    client = _client(srv)
    exc = _fails(client)
    assert exc.kind == "protocol"
    assert exc.text == f"{srv.address} refused the telegram (Modbus exception code 2)"
    assert client.read(OD.STATUSWORD) == 0x0627
    assert srv.connections == 1  # a well-formed refusal leaves the stream in step
    client.close()


def _status(adu):
    return answer(adu, (0x0627).to_bytes(2, "little"))


@pytest.mark.parametrize(
    ("reply", "words"),
    [
        (lambda adu: frame(adu, _status(adu), tid=adu[1] + 1),
         "bad reply: transaction id 2 in the reply to telegram 1"),
        (lambda adu: frame(adu, _status(adu), tid=0x0100 | adu[1]),
         "bad reply: transaction id 257 in the reply to telegram 1"),
        (lambda adu: frame(adu, bytes([0x03, 0x02, 0x27, 0x06])),
         "bad reply: function code 0x03 in the reply to a 0x2B telegram"),
        (lambda adu: frame(adu, bytes([0xAB, 0x02, 0x00])),
         "bad reply: function code 0xAB in the reply to a 0x2B telegram"),
        (lambda adu: frame(adu, _status(adu), unit=adu[6] + 1),
         "bad reply: unit id 8 in the reply, 7 asked"),
        (lambda adu: frame(adu, _status(adu), protocol=1),
         "bad reply: not a Modbus TCP header: 00 01 00 01 00 0f 07"),
        (lambda adu: frame(adu, b"", length=1), "bad reply: not a Modbus TCP header"),
        (lambda adu: frame(adu, _status(adu), length=300), "bad reply: not a Modbus TCP header"),
    ],
    ids=["tid", "tid-high-byte", "function", "exception-too-long", "unit", "protocol-id",
         "no-function-code", "too-long"],
)
def test_a_reply_that_does_not_fit_the_request_closes_the_connection(serve, reply, words):
    srv = serve(lambda adu, k: [reply(adu)] if k == 0 else statusword(0x0627)(adu, k))
    client = _client(srv)
    exc = _fails(client)
    assert exc.kind == "protocol"
    assert exc.text.startswith(f"{srv.address}: ")
    assert words in exc.text
    # the stream is out of step: the next telegram goes over a new connection
    assert client.read(OD.STATUSWORD) == 0x0627
    assert [n for n, _adu in srv.requests] == [1, 2]
    client.close()


@pytest.mark.parametrize(
    ("pdu", "words"),
    [
        (lambda adu: bytes([0x2B, 0x0D, 0x00]), "bad reply: not a gateway (MEI 0x0D) reply"),
        (lambda adu: bytes([0x2B, 0x0E]) + _status(adu)[2:], "not a gateway (MEI 0x0D) reply"),
        (lambda adu: answer(adu, b"\x27", count=2), "reply announces 2 data bytes, carries 1"),
        (lambda adu: answer(adu, b"\x27\x06\x00\x00\x00"),
         "5 data bytes for statusword (2 expected)"),
        (lambda adu: adu[7:13] + b"\x42" + adu[14:18] + b"\x02\x27\x06",
         "reply for 0x6042:0 to a read of 0x6041:0"),
        (lambda adu: adu[7:9] + b"\x01" + adu[10:18] + b"\x00", "reply for 0x6041:0 to a read"),
    ],
    ids=["short", "mei", "count", "too-many-bytes", "other-object", "write-echo"],
)
def test_a_garbled_gateway_reply_is_a_protocol_error(serve, pdu, words):
    srv = serve(lambda adu, k: [frame(adu, pdu(adu))])
    client = _client(srv)
    exc = _fails(client)
    assert exc.kind == "protocol"
    assert words in exc.text, exc.text
    client.close()


def test_a_closed_connection_is_reopened_by_the_next_telegram(serve):
    def script(adu, k):
        if k == 0:
            return [CLOSE]
        if k == 1:
            return [frame(adu, _status(adu))[:5], CLOSE]
        return statusword(0x0627)(adu, k)

    srv = serve(script)
    client = _client(srv)
    client.connect()
    exc = _fails(client)
    assert (exc.kind, exc.text) == (
        "connection", f"connection to {srv.address} lost (closed by the controller)")
    exc = _fails(client)
    assert exc.kind == "connection"
    assert exc.text == (f"connection to {srv.address} lost (closed by the controller in the "
                        "middle of a reply)")
    assert client.read(OD.STATUSWORD) == 0x0627
    assert [n for n, _adu in srv.requests] == [1, 2, 3]
    # a controller that closes and then refuses connections
    srv.script = lambda adu, k: [CLOSE]
    srv.close_listener()
    assert _fails(client).text == f"connection to {srv.address} lost (closed by the controller)"
    exc = _fails(client)
    assert (exc.kind, exc.text) == (
        "connection", f"connection to {srv.address} lost (cannot connect)")
    client.close()


def test_no_reply_times_out_and_a_late_reply_is_not_taken(serve):
    def script(adu, k):
        if k == 0:
            return [2 * TIMEOUT, frame(adu, answer(adu, b"\x11\x11"))]  # too late
        return [frame(adu, answer(adu, b"\x22\x22"))]

    srv = serve(script)
    client = _client(srv)
    start = time.monotonic()
    exc = _fails(client)
    waited = time.monotonic() - start
    assert (exc.kind, exc.text) == ("timeout", f"no reply from {srv.address} within {TIMEOUT:g} s")
    assert TIMEOUT * 0.9 <= waited < TIMEOUT + 1.0
    assert client.read(OD.STATUSWORD) == 0x2222  # the answer to the second telegram
    assert [n for n, _adu in srv.requests] == [1, 2]
    client.close()


def test_a_reply_cut_short_times_out(serve):
    srv = serve(lambda adu, k: [frame(adu, _status(adu))[:9]])
    client = _client(srv)
    exc = _fails(client)
    assert exc.kind == "timeout"
    assert exc.text.startswith(f"incomplete reply from {srv.address} within {TIMEOUT:g} s "
                               "(9 bytes: 00 01 00 00 00 0f 07 2b 0d)")
    client.close()


def test_connect_refused():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens there once the block ends
    client = _GatewayClient("127.0.0.1", port, 0, TIMEOUT)
    with pytest.raises(_CommError) as info:
        client.connect()
    assert (info.value.kind, info.value.text) == ("connection",
                                                  f"cannot connect to 127.0.0.1:{port}")


def test_a_refusing_controller_is_named_by_the_driver(serve, make_rig, robot):
    srv = serve(lambda adu, k: [frame(adu, bytes([0xAB, 0x04]))])
    rig = make_rig()
    hardware = rig.hardware.with_hosts([rig.hosts[0], srv.address, rig.hosts[2]])
    drv = DryveDriver(robot, hardware, clock=rig.clock)
    with pytest.raises(AxisError) as info:
        drv.connect()
    assert info.value.axis == 1 and info.value.kind == "protocol"
    assert str(info.value) == (f"axis 2 (guide 2): {srv.address} refused the telegram "
                               "(Modbus exception code 4)")
    assert drv.state == "disconnected"


def test_the_driver_imports_no_modbus_library():
    import subprocess
    import sys

    code = """
import socket, sys
sys.modules["pymodbus"] = None  # any import of it fails
import pcmkit.cli.run
from pcmkit.drivers.dryve import OD, _CommError, _GatewayClient
listener = socket.create_server(("127.0.0.1", 0))  # accepts, never answers
client = _GatewayClient("127.0.0.1", listener.getsockname()[1], 0, 0.05)
client.connect()
try:
    client.read(OD.STATUSWORD)
except _CommError as exc:
    print(exc.kind, sorted(m for m in sys.modules if "modbus" in m))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "timeout ['pymodbus']"  # only the blocking entry
