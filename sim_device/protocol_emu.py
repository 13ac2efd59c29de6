"""pyserial URL handler `emu://WORLD?options`: the emulated robot in lockstep, as a serial port.

`serial.serial_for_url("emu://two_obstacles?seed=3&latency_ms=60")` (after
`sim_device.register()`) gives a port whose reads advance the emulator's virtual clock to the
next byte's arrival: the host runs unmodified, far faster than real time, and the port's
`clock` is the virtual time its timeouts must use. Options: seed, latency_ms, jitter_ms, loss,
corrupt (both directions), gain, dead_zone_steps, noise_std (motors), mu, slip_fraction (floor),
encoder_noise (edge jitter, counts),
robot (path of a robot TOML), firmware (path of an AVR ELF image: run it under simavr in place
of the Python firmware model, docs/firmware-in-the-loop.md), gdb (with firmware: a TCP port on
which the image waits for avr-gdb).
"""
from __future__ import annotations

import math
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from sim_device.channel import ChannelParams
from sim_device.emulator import Emulator, EmulatorConfig

_CHANNEL = {"latency_ms": ("latency_s", 1e-3), "jitter_ms": ("jitter_s", 1e-3), "loss": ("loss", 1.0),
            "corrupt": ("corrupt", 1.0)}
_MOTOR = {"gain": float, "dead_zone_steps": int, "noise_std": float}
_PLANT = {"mu": float, "slip_fraction": float}


def config_from_url(url: str) -> EmulatorConfig:
    parts = urllib.parse.urlsplit(url)
    if parts.scheme != "emu":
        raise SerialException(f"expected emu://WORLD[?options], got {url!r}")
    # emu://NAME, emu://relative/path.toml, or emu:///absolute/path.toml
    world = (parts.netloc + parts.path if parts.netloc else parts.path).rstrip("/") or "empty"
    channel, motor, plant, extra = {}, {}, {}, {}
    try:
        for key, values in urllib.parse.parse_qs(parts.query, strict_parsing=bool(parts.query)).items():
            value = values[-1]
            if key in _CHANNEL:
                name, scale = _CHANNEL[key]
                channel[name] = float(value) * scale
            elif key in _MOTOR:
                motor[key] = _MOTOR[key](value)
            elif key in _PLANT:
                plant[key] = float(value)
            elif key == "encoder_noise":
                extra["encoder_noise_counts"] = float(value)
            elif key == "seed":
                extra["seed"] = int(value)
            elif key == "robot":
                extra["robot_path"] = value
            elif key == "firmware":
                extra["firmware_elf"] = value
            elif key == "gdb":
                extra["firmware_gdb_port"] = int(value)
            else:
                raise SerialException(f"unknown emu:// option {key!r} in {url!r}")
    except ValueError as exc:
        raise SerialException(f"bad emu:// option in {url!r}: {exc}") from None
    return EmulatorConfig(world=world, downlink=ChannelParams(**channel), uplink=ChannelParams(**channel),
                          motor_overrides=motor, plant_overrides=plant, **extra)


class LockstepPort:
    """The serial-port surface the host's Link uses, over an Emulator on its virtual clock."""

    def __init__(self, emulator: Emulator, timeout_s: float = 0.005, name: str = "emu://"):
        self.emulator = emulator
        self.timeout = timeout_s
        self.name = name
        self._buf = bytearray()

    def clock(self) -> float:
        return self.emulator.now

    def _collect(self) -> None:
        self._buf += self.emulator.host_receive()

    @property
    def in_waiting(self) -> int:
        self._collect()
        return len(self._buf)

    def read(self, size: int = 1) -> bytes:
        self._collect()
        if not self._buf:
            emu = self.emulator
            deadline = emu.now + (self.timeout or 0.0)
            # A device that cannot say in advance when its bytes will arrive (the firmware in the
            # loop hands over each frame only once the AVR has sent it) is polled in small steps.
            poll_s = getattr(emu.firmware, "lockstep_poll_s", None)
            while True:
                arrival = emu.next_host_arrival()
                t = deadline if arrival is None else min(deadline, arrival)
                if poll_s:  # on the device's own grid of quanta, not across it
                    t = min(t, (math.floor(emu.now / poll_s + 1e-6) + 1) * poll_s)
                emu.advance_to(t)
                self._collect()
                if self._buf or not poll_s or emu.now >= deadline:
                    break
        out = bytes(self._buf[:size])
        del self._buf[:size]
        return out

    def write(self, data: bytes) -> int:
        self.emulator.host_write(data)
        return len(data)

    def close(self) -> None:
        pass


class Serial(SerialBase):
    """pyserial's face of LockstepPort, so that serial_for_url("emu://...") works."""

    def open(self):
        if self._port is None:
            raise SerialException("port must be configured before it can be used")
        config = config_from_url(self._port)
        try:
            self.emulator = Emulator(config)
        except (OSError, ValueError) as exc:
            raise SerialException(str(exc)) from None
        self._lockstep = LockstepPort(self.emulator, self._timeout if self._timeout is not None else 0.005,
                                      self._port)
        self.is_open = True

    def close(self):
        self.is_open = False
        emulator = getattr(self, "emulator", None)
        if emulator is not None:
            emulator.close()

    def _reconfigure_port(self):
        pass

    def clock(self) -> float:
        return self.emulator.now

    @property
    def in_waiting(self):
        if not self.is_open:
            raise PortNotOpenError()
        return self._lockstep.in_waiting

    def read(self, size=1):
        if not self.is_open:
            raise PortNotOpenError()
        return self._lockstep.read(size)

    def write(self, data):
        if not self.is_open:
            raise PortNotOpenError()
        return self._lockstep.write(bytes(data))

    def reset_input_buffer(self):
        self._lockstep._buf.clear()

    def reset_output_buffer(self):
        pass
