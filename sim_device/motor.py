"""Drive motors of the emulated robot: servo target -> commanded wheel speed, and their parameters."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class MotorParams:
    """One set of numbers for the three geared DC motors behind their servo-pulse drivers.

    A target t (0..254, neutral 127) within dead_zone_steps of neutral does not turn the wheel.
    Beyond, speed rises linearly from 0 at the edge of the dead zone to the maximum at 127 steps
    from neutral (continuous, the usual dead-zone model), with the sign of t - 127 times the
    wheel's direction sign. The wheel's angular speed follows its command with a first-order
    lag (time_constant_s). noise_std scales a multiplicative speed noise: the speed is
    command * (1 + noise_std * n(t)) with n a unit Ornstein-Uhlenbeck process of correlation
    time noise_time_s, so its effect does not depend on the step size, its standard deviation
    at full speed is noise_std of the maximum speed, and a stopped motor stays stopped.
    """

    no_load_rpm: float = 95.0
    time_constant_s: float = 0.08
    dead_zone_steps: int = 6
    gain: float = 1.0
    noise_std: float = 0.0
    noise_time_s: float = 0.05
    direction: tuple[int, int, int] = (1, 1, 1)
    neutral: int = 127
    span_steps: int = 127

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", tuple(int(d) for d in self.direction))
        if len(self.direction) != 3 or any(d not in (-1, 1) for d in self.direction):
            raise ValueError(f"direction = {self.direction} must be three signs (+1 or -1)")
        if not (self.no_load_rpm > 0 and self.time_constant_s > 0 and self.gain > 0 and self.noise_time_s > 0):
            raise ValueError("no_load_rpm, time_constant_s, gain and noise_time_s must be > 0")
        if not 0 <= self.dead_zone_steps < self.span_steps:
            raise ValueError(f"dead_zone_steps = {self.dead_zone_steps} must be in [0, {self.span_steps})")
        if self.noise_std < 0:
            raise ValueError(f"noise_std = {self.noise_std} must be >= 0")

    @classmethod
    def from_robot_toml(cls, robot: dict, **overrides: Any) -> "MotorParams":
        """From the parsed config/robot.toml; keyword arguments (gain, noise_std, ...) override."""
        m, servo = robot["motor"], robot.get("servo", {})
        args = dict(no_load_rpm=float(m["no_load_rpm"]), time_constant_s=float(m["time_constant_s"]),
                    dead_zone_steps=int(m["dead_zone_steps"]),
                    direction=tuple(robot["wheels"].get("direction", (1, 1, 1))),
                    neutral=int(servo.get("neutral", 127)))
        if "max_target" in servo:
            args["span_steps"] = int(servo["max_target"]) - args["neutral"]
        args.update(overrides)
        return cls(**args)

    @property
    def max_speed_rad_s(self) -> float:
        """The wheel's angular speed at full target: gain times the no-load speed."""
        return self.gain * self.no_load_rpm / 60.0 * 2.0 * math.pi

    def command_rad_s(self, target: int, wheel: int) -> float:
        """Commanded angular speed of wheel (0..2) for a servo target; raises outside 0..254."""
        if not 0 <= target <= self.neutral + self.span_steps:
            raise ValueError(f"servo target {target} outside 0..{self.neutral + self.span_steps}")
        delta = target - self.neutral
        steps = abs(delta) - self.dead_zone_steps
        if steps <= 0:
            return 0.0
        speed = self.max_speed_rad_s * min(steps / (self.span_steps - self.dead_zone_steps), 1.0)
        return math.copysign(speed, delta) * self.direction[wheel]

    def target_for(self, speed_rad_s: float, wheel: int) -> int:
        """The nearest servo target for a wheel speed (the inverse of command_rad_s; for tests)."""
        signed = speed_rad_s * self.direction[wheel]
        if signed == 0.0:
            return self.neutral
        frac = min(abs(signed) / self.max_speed_rad_s, 1.0)
        steps = self.dead_zone_steps + frac * (self.span_steps - self.dead_zone_steps)
        return self.neutral + int(math.copysign(round(steps), signed))
