"""The dryve driver's telegrams read and answered by pymodbus, an independent Modbus stack.

pymodbus's socket framer and PDU decoder cut and decode the bytes the driver's client sends,
and pymodbus's own server answers them. The gateway PDU class below defines both names of
pymodbus's custom-PDU hooks: ``encode``/``decode`` (3.16.1) and ``x_encode``/``x_decode``
(3.16.3).
"""

from __future__ import annotations

import asyncio
import threading

import pytest

pytest.importorskip("pymodbus")

from pymodbus.datastore import ModbusDeviceContext, ModbusServerContext  # noqa: E402
from pymodbus.framer import FramerSocket  # noqa: E402
from pymodbus.pdu import DecodePDU, ExceptionResponse, ModbusPDU  # noqa: E402
from pymodbus.server import ModbusTcpServer  # noqa: E402

from pcmkit.drivers.dryve import OD, _CommError, _GatewayClient  # noqa: E402

# what the objects read: (index, sub-index) -> (size, signed, value)
OBJECTS = {(0x6041, 0): (2, False, 0x0627), (0x6064, 0): (4, True, -123456),
           (0x607A, 0): (4, True, 0), (0x6060, 0): (1, True, 1)}


class GatewayPDU(ModbusPDU):
    """Function 0x2B: the payload kept as bytes; the server side answers from OBJECTS."""

    function_code = 0x2B
    seen: list[tuple[int, int, bytes]] = []  # (transaction id, unit id, payload) per request
    store: dict[tuple[int, int], int] = {}

    def __init__(self, payload: bytes = b"", dev_id: int = 0, transaction_id: int = 0) -> None:
        super().__init__(dev_id=dev_id, transaction_id=transaction_id)
        self.payload = bytes(payload)

    def x_encode(self) -> bytes:
        return self.payload

    def x_decode(self, data: bytes) -> None:
        self.payload = bytes(data)

    encode = x_encode  # the hook names of pymodbus 3.16.1
    decode = x_decode

    async def datastore_update(self, context, device_id):
        p = self.payload
        GatewayPDU.seen.append((self.transaction_id, self.dev_id, p))
        key = ((p[4] << 8) | p[5], p[6])
        if p[0] != 0x0D or key not in OBJECTS:
            return ExceptionResponse(0x2B, 0x02)
        size, signed, value = OBJECTS[key]
        if p[1] == 1:  # write: store, answer with the head and no data
            GatewayPDU.store[key] = int.from_bytes(p[11:], "little", signed=signed)
            return GatewayPDU(p[:10] + b"\x00")
        value = GatewayPDU.store.get(key, value)
        return GatewayPDU(p[:10] + bytes([size]) + value.to_bytes(size, "little", signed=signed))


@pytest.fixture
def pymodbus_server():
    """pymodbus's ModbusTcpServer on 127.0.0.1 in a thread of its own; yields its port."""
    GatewayPDU.seen, GatewayPDU.store = [], {}
    loop = asyncio.new_event_loop()
    ready = threading.Event()
    box = {}

    async def main():
        context = ModbusServerContext(devices=ModbusDeviceContext(), single=True)
        server = ModbusTcpServer(context, address=("127.0.0.1", 0), custom_pdu=[GatewayPDU])
        await server.serve_forever(background=True)
        box["server"] = server
        box["port"] = server.transport.sockets[0].getsockname()[1]
        ready.set()
        await server.serving

    thread = threading.Thread(target=loop.run_until_complete, args=(main(),), daemon=True)
    thread.start()
    assert ready.wait(10.0), "pymodbus server did not start"
    yield box["port"]
    asyncio.run_coroutine_threadsafe(box["server"].shutdown(), loop).result(10.0)
    thread.join(timeout=10.0)
    loop.close()


def test_pymodbus_framer_decodes_the_client_frames():
    """Raw bytes from the client, cut and decoded by pymodbus; pymodbus-built replies back."""
    import socket

    framer = FramerSocket(DecodePDU(True))
    framer.decoder.register(GatewayPDU)
    replies = FramerSocket(DecodePDU(False))
    decoded = []
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]

    def serve():
        conn, _ = listener.accept()
        with conn:
            buf = b""
            while len(decoded) < 3:
                buf += conn.recv(4096)
                used, pdu = framer.handleFrame(buf, 0, 0)
                if pdu is None:
                    continue
                decoded.append((buf[:used], pdu))
                buf = buf[used:]
                head = pdu.payload[:10]
                data = b"\xd0\x8a\xff\xff" if pdu.payload[1] == 0 else b""
                reply = GatewayPDU(head + bytes([len(data)]) + data, dev_id=pdu.dev_id,
                                   transaction_id=pdu.transaction_id)
                conn.sendall(replies.buildFrame(reply))

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    client = _GatewayClient("127.0.0.1", port, 9, 2.0)
    try:
        assert client.read(OD.POSITION_ACTUAL) == -30000
        client.write(OD.TARGET_POSITION, 30000)
        client.write(OD.MODES, -1)
    finally:
        client.close()
        thread.join(timeout=5.0)
        listener.close()
    assert len(decoded) == 3
    for k, (adu, pdu) in enumerate(decoded, start=1):
        assert (pdu.transaction_id, pdu.dev_id, pdu.function_code) == (k, 9, 0x2B)
        assert len(adu) == 7 + 1 + len(pdu.payload)  # pymodbus took the frame's length
    # MEI 0x0D, read 0 / write 1, reserved, node 0, index, sub-index, 3 zeros, count, data
    assert decoded[0][1].payload == bytes([0x0D, 0, 0, 0, 0x60, 0x64, 0, 0, 0, 0, 4])
    assert decoded[1][1].payload == bytes([0x0D, 1, 0, 0, 0x60, 0x7A, 0, 0, 0, 0, 4,
                                           0x30, 0x75, 0x00, 0x00])
    assert decoded[2][1].payload == bytes([0x0D, 1, 0, 0, 0x60, 0x60, 0, 0, 0, 0, 1, 0xFF])


def test_the_client_against_the_pymodbus_server(pymodbus_server):
    client = _GatewayClient("127.0.0.1", pymodbus_server, 3, 2.0)
    client.connect()
    try:
        assert client.read(OD.STATUSWORD) == 0x0627
        assert client.read(OD.POSITION_ACTUAL) == -123456
        for target in range(-150, 150):  # past 255 telegrams: the transaction ids wrap
            client.write(OD.TARGET_POSITION, target * 1000)
            assert client.read(OD.TARGET_POSITION) == target * 1000
        with pytest.raises(_CommError) as info:
            client.read(OD.ERROR_CODE)  # not in OBJECTS: pymodbus answers exception 2
        assert info.value.kind == "protocol"
        assert info.value.text.endswith("refused the telegram (Modbus exception code 2)")
        assert client.read(OD.MODES) == 1  # still in step after the exception reply
    finally:
        client.close()
    tids = [tid for tid, _unit, _p in GatewayPDU.seen]
    assert tids == [k % 255 + 1 for k in range(len(tids))]
    assert len(tids) == 2 + 2 * 300 + 2
    assert {unit for _tid, unit, _p in GatewayPDU.seen} == {3}
