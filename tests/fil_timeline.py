"""Reading the firmware-in-the-loop logs as a logic analyser would: byte times on the UART lines."""
from __future__ import annotations

from host.protocol import frames as fr
from sim_device.fil_wire import arduino_byte_time_s


def rx_pin_bytes(downlink_log, baud: int = 9600) -> list[tuple[float, int]]:
    """(time its stop bit is in, byte) for every downlink byte at the MCU's RX3 pin: the robot's
    radio module clocks the bytes it received out at the baud rate, one after the other."""
    byte_s = arduino_byte_time_s(baud)
    out, end = [], 0.0
    for t, data in downlink_log:
        for b in data:
            end = max(t, end) + byte_s
            out.append((end, b))
    return out


def rx_pin_frames(downlink_log, baud: int = 9600) -> list[tuple[float, fr.Frame]]:
    """Each downlink frame the MCU's parser will accept, with the time its last byte is in."""
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    out = []
    for t, b in rx_pin_bytes(downlink_log, baud):
        out.extend((t, frame) for frame in decoder.feed(bytes((b,))))
    return out


def uplink_states(uplink_log) -> list[tuple[float, bytes]]:
    """(time of its first start bit on TX3, frame) of every STATE frame the MCU sent."""
    length = fr.frame_length(fr.UPLINK, fr.Type.STATE)
    return [(t, c) for t, c in uplink_log if len(c) == length and c[1] >> 4 == fr.Type.STATE]
