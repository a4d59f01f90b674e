"""A python-can bus for exoctl's CAN-over-UDP framing (cpp/device/include/exoctl/device/can.hpp):
one datagram per CAN frame, the 16 bytes of Linux's ``struct can_frame``, little-endian
(u32 can_id | u8 length | 3 zero bytes | 8 data bytes). Written from that description, not from
the C++ code, so that python `canopen` on this bus is an independent other side.

The bus binds 127.0.0.1 on a free port (``port``) and sends to the peer set by ``connect``.
"""

from __future__ import annotations

import select
import socket
import struct

import can

_FRAME = struct.Struct("<IB3x8s")


class UdpCanBus(can.BusABC):
    def __init__(self, channel=None, **kwargs):
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(("127.0.0.1", 0))
        self.port = self._socket.getsockname()[1]
        self._peer = None
        self.channel_info = f"exoctl CAN over UDP 127.0.0.1:{self.port}"
        super().__init__(channel=channel, **kwargs)

    def connect(self, port: int) -> None:
        self._peer = ("127.0.0.1", port)

    def send(self, msg: can.Message, timeout=None) -> None:
        if self._peer is None:
            raise can.CanOperationError("no peer: connect(port) first")
        data = bytes(msg.data).ljust(8, b"\0")
        self._socket.sendto(_FRAME.pack(msg.arbitration_id, msg.dlc, data), self._peer)

    def _recv_internal(self, timeout):
        ready, _, _ = select.select([self._socket], [], [], timeout)
        if not ready:
            return None, False
        try:
            datagram = self._socket.recv(64)
        except OSError:  # the socket was closed by shutdown()
            return None, False
        if len(datagram) != _FRAME.size:
            return None, False
        can_id, length, data = _FRAME.unpack(datagram)
        return can.Message(arbitration_id=can_id, data=data[:length], is_extended_id=False), False

    def shutdown(self) -> None:
        super().shutdown()
        self._socket.close()
