"""The lockstep messages of the firmware-in-the-loop harness (mirrors sim_device/fil/fil_wire.h)."""
from __future__ import annotations

import shutil
import struct
import subprocess
from pathlib import Path

from host.protocol import frames as fr

WIRE_VERSION = 1

# Commands, Python -> harness.
CMD_INPUT = struct.Struct("<cBQ")  # b"I", n, at_cycle, then n bytes
CMD_RUN = struct.Struct("<cQiii")  # b"R", until_cycle, counts
CMD_ECHO = struct.Struct("<cII")  # b"E", holdoff_cycles, width_cycles
CMD_QUIT = b"Q"

# Reports, harness -> Python: kind, a, b, c, value, cycle.
RECORD = struct.Struct("<BBBBIQ")
HELLO, UART, MAESTRO, TRIGGER, LOOP, WARN, DONE = (ord(c) for c in "HUMTLWD")
DONE_REACHED, DONE_PAUSED, DONE_STOPPED = 0, 1, 2
WARNINGS = {1: "trigger_during_echo", 2: "not_a_trigger", 3: "rx_overrun", 4: "edges_too_dense",
            5: "mini_ssc_framing", 6: "echo_unasked", 7: "pin_not_released"}


def arduino_byte_time_s(baud: int, f_cpu: int = 16_000_000) -> float:
    """8N1 byte time that the Arduino core's HardwareSerial::begin(baud) really sets: U2X with
    UBRR = (F_CPU / 4 / baud - 1) / 2, except 57600 baud at 16 MHz (U2X off, UBRR = (F_CPU / 8 /
    baud - 1) / 2). 1.040 ms at 9600 baud, 170 us at 57600."""
    if baud == 57600 and f_cpu == 16_000_000:
        return 10 * 16 * ((f_cpu // 8 // baud - 1) // 2 + 1) / f_cpu
    return 10 * 8 * ((f_cpu // 4 // baud - 1) // 2 + 1) / f_cpu


def main_loop_range(elf: str | Path) -> tuple[int, int]:
    """Address range of main() (setup() and loop() are inlined there by LTO), from avr-nm:
    the harness counts only the WDRs inside it as the ends of main-loop passes."""
    nm = shutil.which("avr-nm")
    if nm is None:
        raise FileNotFoundError("avr-nm not found (Debian package binutils-avr; `make deps` installs it)")
    out = subprocess.run([nm, "-n", str(elf)], capture_output=True, text=True, check=True).stdout
    text = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in "tTwW":
            text.append((int(parts[0], 16), parts[2]))
    starts = [addr for addr, name in text if name == "main"]
    if not starts:
        raise ValueError(f"{elf} has no main symbol")
    later = [addr for addr, _ in text if addr > starts[0]]
    return starts[0], min(later) if later else 0xFFFFFFFF


class UplinkFramer:
    """Groups the firmware's UART bytes back into the frames it wrote, so that each frame crosses
    the emulated radio as one chunk, as FirmwareModel sends it (one latency draw per frame).
    Bytes outside a frame go on alone; a frame cut short is let go after a gap of three byte times."""

    def __init__(self, byte_time_s: float):
        self._gap_s = 3 * byte_time_s
        self._buf = bytearray()
        self._t_first = self._t_last = 0.0
        self._need = 0

    def push(self, t: float, byte: int) -> list[tuple[float, bytes]]:
        out = []
        if self._buf and t - self._t_last > self._gap_s:
            out.append(self._take())
        self._t_last = t
        if not self._buf:
            if byte != fr.SYNC:
                return out + [(t, bytes((byte,)))]
            self._buf.append(byte)
            self._t_first, self._need = t, 0
            return out
        self._buf.append(byte)
        if len(self._buf) == 2:
            length = fr.payload_length(fr.UPLINK, byte >> 4)
            if length is None:
                return out + [self._take()]
            self._need = 2 + length + fr.crc_length(byte >> 4)
        if len(self._buf) == self._need:
            out.append(self._take())
        return out

    def _take(self) -> tuple[float, bytes]:
        chunk = (self._t_first, bytes(self._buf))
        self._buf.clear()
        return chunk
