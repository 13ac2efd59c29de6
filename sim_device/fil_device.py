"""Firmware in the loop: the real AVR image under simavr stands in for FirmwareModel.

`FirmwareInTheLoop` has FirmwareModel's face (targets, receive, service, next_event, holding),
so Emulator runs either. It drives build/fil/kiwi_fil (sim_device/fil/) over a pipe in lockstep
(docs/firmware-in-the-loop.md): the emulator steps the physics over a quantum of at most 1 ms,
then service(now) hands the harness the encoder counts at now and the AVR runs to now; back
come the UART3 bytes with their cycle, the Mini SSC packets and the sonar triggers. A trigger
pauses the AVR, so the echo is ray-cast from the pose of the trigger's instant.
"""
from __future__ import annotations

import os
import subprocess
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from host.protocol import frames as fr
from host.protocol import messages as msg
from sim_device import fil_wire as w
from sim_device.firmware_model import FirmwareParams

REPO = Path(__file__).resolve().parents[1]
DEFAULT_HARNESS = REPO / "build" / "fil" / "kiwi_fil"
DEFAULT_ELF = REPO / "build" / "megaatmega2560" / "firmware.elf"
QUANTUM_S = 0.001
MAESTRO_BAUD = 57600  # KIWI_MAESTRO_BAUD
LOG_LENGTH = 200_000

Pose = tuple[float, float, float]


@dataclass
class FilStats:
    """What crossed the harness's pins and pipe; the firmware's own counters are in its STATS reply."""
    round_trips: int = 0
    bytes_down: int = 0
    bytes_up: int = 0
    maestro_packets: int = 0
    triggers: int = 0
    loop_passes: int = 0
    longest_pass_s: float = 0.0
    longest_pass_at_s: float = 0.0
    warnings: Counter = field(default_factory=Counter)
    harness_wait_s: float = 0.0  # wall time spent waiting for the harness (the AVR running)


def _pin_to_one_cpu(pid: int) -> None:
    """Keeps the harness on one CPU. The two processes hand over a thousand times a simulated
    second; left free, the scheduler runs them on different cores and every handover pays a
    cross-core wake-up with cold caches: 1.8x real time instead of 3.3x here (tools/bench_fil.py).
    Pinned, the scheduler wakes the Python side on the same core. The CPU is picked by pid so
    that harnesses running side by side spread out; KIWI_FIL_PIN=0 leaves it free."""
    if os.environ.get("KIWI_FIL_PIN", "1") == "0":
        return
    try:
        cpus = sorted(os.sched_getaffinity(0))
        if len(cpus) > 1:
            os.sched_setaffinity(pid, {cpus[pid % len(cpus)]})
    except (AttributeError, OSError):
        pass  # not Linux, or not allowed: slower, not wrong


class FirmwareInTheLoop:
    """`sonar_echo_us(sensor, pose)` gives the echo width the physics hears from a pose (the
    no-echo pulse when nothing is in range); `pose()` and `encoder_counts()` read the plant."""

    def __init__(self, elf: str | Path, params: FirmwareParams, send: Callable[[float, bytes], None],
                 sonar_echo_us: Callable[[int, Pose], float], pose: Callable[[], Pose],
                 encoder_counts: Callable[[], tuple[int, int, int]], quantum_s: float = QUANTUM_S,
                 harness: str | Path | None = None, gdb_port: int | None = None):
        elf, harness = Path(elf), Path(harness or os.environ.get("KIWI_FIL_HARNESS", DEFAULT_HARNESS))
        for path, how in ((harness, "make fil"), (elf, "make firmware")):
            if not path.is_file():
                raise FileNotFoundError(f"{path} does not exist (build it with `{how}`)")
        self.params = params
        self._send, self._sonar_echo_us, self._pose, self._encoder_counts = send, sonar_echo_us, pose, encoder_counts
        self.stats = FilStats()
        self.maestro_log: deque = deque(maxlen=LOG_LENGTH)  # (t_effective_s, channel, target)
        self.trigger_log: deque = deque(maxlen=LOG_LENGTH)  # (t_rise_s, sensor, width_s)
        self.uplink_log: deque = deque(maxlen=LOG_LENGTH)  # (t_first_byte_s, frame bytes)
        self.downlink_log: deque = deque(maxlen=LOG_LENGTH)  # (t_at_rx_pin_s, bytes)
        self._framer = w.UplinkFramer(w.arduino_byte_time_s(params.baud))
        self._maestro_byte_s = w.arduino_byte_time_s(MAESTRO_BAUD)
        self._targets = (msg.NEUTRAL_TARGET,) * 3
        self._pending_targets: deque = deque()  # (t_effective_s, channel, target), in time order
        self._last_state_flags = msg.FLAG_HOLDING
        self._trigger: tuple[int, float] | None = None  # (sensor, end of its pulse) awaiting an echo
        self._out = bytearray()
        self._in = bytearray()
        lo, hi = w.main_loop_range(elf)
        args = [str(harness), "--loop-range", f"{lo:#x}:{hi:#x}"]
        if gdb_port:
            args += ["--gdb", str(gdb_port)]
        self._proc = subprocess.Popen(args + [str(elf)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
        _pin_to_one_cpu(self._proc.pid)
        hello = self._record()
        if hello[0] != w.HELLO or hello[1] != w.WIRE_VERSION:
            self.close()
            raise RuntimeError(f"{harness} speaks lockstep version {hello[1]}, not {w.WIRE_VERSION}: rebuild it")
        self.f_cpu = hello[4]
        self._quantum = max(1, round(quantum_s * self.f_cpu))
        self.lockstep_poll_s = quantum_s  # protocol_emu.LockstepPort polls the uplink this often
        self._cycle = 0  # where the AVR is
        self._t_then, self._pose_then = 0.0, pose()

    # ---- FirmwareModel's face -------------------------------------------------------------
    @property
    def targets(self) -> tuple[int, int, int]:
        return self._targets

    @property
    def holding(self) -> bool:
        """As the firmware itself last said (the STATE flag); holding from boot until then."""
        return bool(self._last_state_flags & msg.FLAG_HOLDING)

    def receive(self, now: float, data: bytes) -> None:
        at = self._cycles(now)
        self.downlink_log.append((now, bytes(data)))
        for i in range(0, len(data), 255):
            chunk = data[i:i + 255]
            self._out += w.CMD_INPUT.pack(b"I", len(chunk), at) + chunk
        self.stats.bytes_down += len(data)

    def next_event(self, now: float) -> float:
        cycle = self._cycles(now)
        t = (cycle // self._quantum + 1) * self._quantum / self.f_cpu
        if self._pending_targets:
            t = min(t, max(now, self._pending_targets[0][0]))
        return t

    def service(self, now: float) -> None:
        # The AVR runs to the points of the 1 ms grid only: a call between them (a target taking
        # effect, the end of an advance_to) needs no run, and a run costs a process handover.
        # Downlink bytes queued meanwhile carry their own cycle.
        until = self._cycles(now)
        until -= until % self._quantum
        if until > self._cycle:
            t = until / self.f_cpu
            self._run(until, t)
            self._t_then, self._pose_then = t, self._pose()
        while self._pending_targets and self._pending_targets[0][0] <= now + 1e-12:
            _, channel, target = self._pending_targets.popleft()
            if 0 <= channel < 3:
                targets = list(self._targets)
                targets[channel] = target
                self._targets = tuple(targets)

    def close(self) -> None:
        proc, self._proc = getattr(self, "_proc", None), None
        if proc is None:
            return
        try:
            proc.stdin.write(w.CMD_QUIT)
            proc.stdin.close()
            proc.wait(timeout=2.0)
        except (OSError, ValueError, subprocess.TimeoutExpired):
            proc.kill()
            proc.wait()
        proc.stdout.close()

    def __del__(self):
        self.close()

    # ---- the lockstep ---------------------------------------------------------------------
    def _cycles(self, t: float) -> int:
        return round(t * self.f_cpu)

    def _run(self, until: int, now: float) -> None:
        self._out += w.CMD_RUN.pack(b"R", until, *self._encoder_counts())
        self._write()
        while True:
            kind, a, b, _, value, cycle = self._record()
            if kind == w.DONE:
                self._cycle = cycle
                self.stats.loop_passes = value
                if a == w.DONE_REACHED:
                    return
                if a == w.DONE_STOPPED:
                    raise RuntimeError(f"the AVR stopped at {cycle / self.f_cpu:.6f} s (crash or sleep with "
                                       "interrupts off); see the harness's messages above")
                self._answer_trigger(now)
            else:
                self._report(kind, a, b, value, cycle)

    def _report(self, kind: int, a: int, b: int, value: int, cycle: int) -> None:
        t = cycle / self.f_cpu
        if kind == w.UART:
            self.stats.bytes_up += 1
            for t_first, chunk in self._framer.push(t, a):
                self._uplink_frame(t_first, chunk)
        elif kind == w.MAESTRO:
            t_eff = t + self._maestro_byte_s  # the Maestro acts once the target byte's stop bit is in
            self.stats.maestro_packets += 1
            self.maestro_log.append((t_eff, a, b))
            self._pending_targets.append((t_eff, a, b))
        elif kind == w.TRIGGER:
            self.stats.triggers += 1
            self.trigger_log.append((t, a, value / self.f_cpu))
            self._trigger = (a, t + value / self.f_cpu)
        elif kind == w.LOOP:
            if value / self.f_cpu > self.stats.longest_pass_s:
                self.stats.longest_pass_s, self.stats.longest_pass_at_s = value / self.f_cpu, t
        elif kind == w.WARN:
            self.stats.warnings[w.WARNINGS.get(a, str(a))] += 1

    def _uplink_frame(self, t_first: float, chunk: bytes) -> None:
        self.uplink_log.append((t_first, chunk))
        if len(chunk) == fr.frame_length(fr.UPLINK, fr.Type.STATE) and chunk[1] >> 4 == fr.Type.STATE:
            self._last_state_flags = chunk[4] & 0xF0
        self._send(t_first, chunk)

    def _answer_trigger(self, now: float) -> None:
        """The ray-cast from the pose at the trigger's end, interpolated within the quantum
        (the physics has already been stepped to `now`)."""
        sensor, t = self._trigger
        span = now - self._t_then
        frac = 1.0 if span <= 0 else min(1.0, max(0.0, (t - self._t_then) / span))
        p0, p1 = self._pose_then, self._pose()
        pose = tuple(a + (b - a) * frac for a, b in zip(p0, p1))
        width_us = self._sonar_echo_us(sensor, pose)
        holdoff = self._cycles(self.params.sonar_holdoff_s)
        self._out += w.CMD_ECHO.pack(b"E", holdoff, max(1, round(width_us * 1e-6 * self.f_cpu)))
        self._write()

    def _write(self) -> None:
        data, done = bytes(self._out), 0
        self._out.clear()
        try:
            while done < len(data):  # an unbuffered pipe may take a long batch of input in parts
                done += self._proc.stdin.write(data[done:])
        except (BrokenPipeError, AttributeError):
            raise RuntimeError(self._died()) from None
        self.stats.round_trips += 1

    def _record(self) -> tuple:
        size = w.RECORD.size
        if len(self._in) < size:
            t0 = time.perf_counter()
            while len(self._in) < size:
                chunk = os.read(self._proc.stdout.fileno(), 65536)
                if not chunk:
                    raise RuntimeError(self._died())
                self._in += chunk
            self.stats.harness_wait_s += time.perf_counter() - t0
        record = w.RECORD.unpack_from(self._in)
        del self._in[:size]
        return record

    def _died(self) -> str:
        try:
            code = self._proc.wait(timeout=2.0) if self._proc else None
        except subprocess.TimeoutExpired:
            code = "still running"
        return f"the firmware-in-the-loop harness exited (status {code}); see its messages above"
