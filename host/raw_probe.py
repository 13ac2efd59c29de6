"""Whether a robot that gave no IDENTIFY answer runs the paper's raw protocol (megaatmega2560_raw).

The host drives the framed protocol only. A raw robot ignores IDENTIFY, so without this probe it
would look like no robot at all. The probe sends one mode 1 packet, which reports and moves nothing
(it does not even feed the safety stop), and waits for the 19-byte reply.
"""
from __future__ import annotations

import serial

from host.link import LinkError
from host.protocol.raw import MODE_REPORT, RAW_REPLY_BYTES, RawReply, encode_raw

RAW_WARNING = ("speaks the paper's raw protocol (megaatmega2560_raw), which has no integrity check: "
               "noise on the link can move the robot (docs/protocol.md)")


class RawProtocolRobot(LinkError):
    """The robot answered the raw probe: `reply` is its report."""

    def __init__(self, name: str, reply: RawReply):
        super().__init__(f"{name} {RAW_WARNING}; this host drives the framed protocol "
                         "(flash the megaatmega2560 env to run or drive it)")
        self.name, self.reply = name, reply


def probe_raw(link, timeout_s: float) -> RawReply | None:
    """The raw reply of the robot behind `link` (a host.link.Link), or None within timeout_s."""
    port, clock = link.port, link.clock
    request = encode_raw(MODE_REPORT, (0, 0, 0))
    got = bytearray()
    try:
        port.write(request)
        end = clock() + timeout_s
        while clock() < end:
            got += port.read(max(1, port.in_waiting))
            start = got.find(MODE_REPORT)
            if start >= 0 and len(got) - start >= RAW_REPLY_BYTES:
                return RawReply.from_bytes(bytes(got[start:start + RAW_REPLY_BYTES]))
    except (serial.SerialException, OSError):
        return None
    return None
