"""The emulated robot on a virtual clock: firmware model, physics, sonars and both link directions."""
from __future__ import annotations

import math
import random
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from host.robot import DEFAULT_PATH, load_robot
from sim_device.channel import Channel, ChannelParams
from sim_device.firmware_model import FirmwareModel, FirmwareParams
from sim_device.motor import MotorParams
from sim_device.physics import Plant
from sim_device.plant_params import PlantParams
from sim_device.sonar_model import SonarArray
from host.world.load import load_world, scenario_path
from host.world.types import World

MAX_PHYSICS_STEP_S = 0.015  # one telemetry period; the plant is stable far beyond it (docs/emulator-physics.md)


@dataclass(frozen=True)
class EmulatorConfig:
    world: str | Path = "empty"
    robot_path: str | Path = DEFAULT_PATH
    seed: int = 1
    downlink: ChannelParams = field(default_factory=ChannelParams)
    uplink: ChannelParams = field(default_factory=ChannelParams)
    motor_overrides: dict = field(default_factory=dict)  # e.g. gain, dead_zone_steps, noise_std
    plant_overrides: dict = field(default_factory=dict)  # e.g. mu, slip_fraction
    sonar_overrides: dict = field(default_factory=dict)
    encoder_noise_counts: float = 0.0  # edge jitter: standard deviation of the reported count, in counts
    firmware: FirmwareParams | None = None
    firmware_elf: str | Path | None = None  # run this AVR image under simavr in place of FirmwareModel
    firmware_gdb_port: int | None = None  # with firmware_elf: wait for avr-gdb on this TCP port


def resolve_world(world: str | Path) -> World:
    path = Path(world)
    if path.suffix != ".toml" and not path.exists():
        path = scenario_path(str(world))
    return load_world(path)


class Emulator:
    """`host_write(data)` queues downlink bytes at `now`; `advance_to(t)` runs everything up to t;
    `host_receive()` gives the uplink bytes that have reached the host by `now`."""

    def __init__(self, config: EmulatorConfig = EmulatorConfig()):
        self.config = config
        self.robot = load_robot(config.robot_path)
        with open(config.robot_path, "rb") as handle:
            robot_toml = tomllib.load(handle)
        self.world = resolve_world(config.world)
        rng = random.Random(config.seed)
        self._sonar_rng = random.Random(rng.random())
        self.downlink = Channel(config.downlink, random.Random(rng.random()))
        self.uplink = Channel(config.uplink, random.Random(rng.random()))
        start = self.world.start
        self.plant = Plant(PlantParams.from_robot_toml(robot_toml, **config.plant_overrides),
                           MotorParams.from_robot_toml(robot_toml, **config.motor_overrides),
                           start.x_m, start.y_m, start.heading_rad, seed=int(rng.random() * 2**31))
        self.sonar = SonarArray.from_robot_toml(robot_toml, **config.sonar_overrides)
        self._encoder_rng = random.Random(rng.random())
        self._encoder_phase = tuple(self._encoder_rng.random() for _ in range(3))
        if config.firmware_elf:
            from sim_device.fil_device import FirmwareInTheLoop

            self.firmware = FirmwareInTheLoop(config.firmware_elf, config.firmware or self.default_firmware_params(),
                                              self.uplink.send, self._sonar_echo_us, lambda: self.plant.pose,
                                              self._encoder_counts, gdb_port=config.firmware_gdb_port)
        else:
            self.firmware = FirmwareModel(config.firmware or self.default_firmware_params(), self.uplink.send,
                                          self.uplink.tx_backlog, self._sonar_range_m, self._encoder_counts)
        self.now = 0.0
        self.collisions = 0
        self._colliding = False
        self.min_clearance_m = float("inf")

    def default_firmware_params(self) -> FirmwareParams:
        r = self.robot
        return FirmwareParams(baud=r.link.baud, telemetry_period_ms=round(r.link.telemetry_period_s * 1000),
                              command_timeout_s=r.link.command_timeout_s, sonar_spacing_s=r.sonar.spacing_s,
                              sonar_temperature_c=round(r.sonar.temperature_c),
                              sonar_angles_deg=tuple(round(a) for a in r.sonar.angles_deg),
                              wheel_angles_deg=tuple(round(a) for a in r.wheels.angles_deg))

    def _encoder_counts(self) -> tuple[int, int, int]:
        # Each encoder disc starts at a random phase within a count, as a real one does: with a
        # phase of exactly zero every wheel turning backwards would read -1 at its first motion.
        per_rad = self.plant.params.counts_per_rev / (2.0 * math.pi)
        sigma, phase = self.config.encoder_noise_counts, self._encoder_phase
        if sigma <= 0.0:
            return tuple(math.floor(a * per_rad + p) for a, p in zip(self.plant.wheel_angles_rad, phase))
        gauss = self._encoder_rng.gauss
        return tuple(math.floor(a * per_rad + p + gauss(0.0, sigma))
                     for a, p in zip(self.plant.wheel_angles_rad, phase))

    def _sonar_echo_us(self, sensor: int, pose: tuple[float, float, float]) -> float:
        """The echo pulse the sensor returns from pose (the firmware-in-the-loop's sonar pins)."""
        x, y, phi = pose
        return self.sonar.echo_width_us(self.sonar.read(self.world, x, y, phi, sensor, self._sonar_rng))

    def close(self) -> None:
        """Ends the firmware-in-the-loop harness, if one runs (FirmwareModel needs nothing)."""
        close = getattr(self.firmware, "close", None)
        if close is not None:
            close()

    def _sonar_range_m(self, sensor: int) -> float | None:
        x, y, phi = self.plant.pose
        return self.sonar.read(self.world, x, y, phi, sensor, self._sonar_rng)

    # ---- the host's side of the link -------------------------------------------------------
    def host_write(self, data: bytes) -> None:
        self.downlink.send(self.now, bytes(data))

    def host_receive(self) -> bytes:
        return self.uplink.receive(self.now)

    def next_host_arrival(self) -> float | None:
        return self.uplink.next_arrival()

    # ---- time ----------------------------------------------------------------------------
    def advance_to(self, t_end: float) -> None:
        fw, plant = self.firmware, self.plant
        while True:
            arrival = self.downlink.next_arrival()
            t_next = min(t_end, fw.next_event(self.now), self.now + MAX_PHYSICS_STEP_S)
            if arrival is not None and arrival < t_next:
                t_next = arrival
            if t_next > self.now:
                plant.step(t_next - self.now, fw.targets)
                self.now = t_next
                self._check_contact()
            data = self.downlink.receive(self.now)
            if data:
                fw.receive(self.now, data)
            fw.service(self.now)
            if self.now >= t_end:
                return

    def _check_contact(self) -> None:
        x, y, _ = self.plant.pose
        clearance = self.world.clearance(x, y) - self.robot.body.radius_m
        self.min_clearance_m = min(self.min_clearance_m, clearance)
        touching = clearance < 0.0
        if touching and not self._colliding:
            self.collisions += 1
        self._colliding = touching
