"""What every controller sees and returns: the measurement of one sample, the reference, the command."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol


@dataclass(frozen=True)
class RefPoint:
    """The reference at one instant: world pose and world velocity."""
    x_m: float
    y_m: float
    heading_rad: float
    vx_m_s: float
    vy_m_s: float
    wz_rad_s: float


ReferenceFn = Callable[[float], RefPoint]


@dataclass(frozen=True)
class Measurement:
    """One STATE sample as the controller uses it. t_s is the MCU's sampling instant t_k
    (irregular, <= 15 ms apart); delay_s the estimated time from t_k until a command computed
    now takes effect on the motors (measured from command acknowledgements)."""
    t_s: float
    dt_s: float
    travel_m: tuple[float, float, float]  # cumulative wheel travel from encoder counts
    pose: tuple[float, float, float]  # odometry (x, y, heading) at t_s, localized when there is a map
    delay_s: float
    # With a map, the map's frame against the odometry's: a pose the controller works out from
    # the wheels alone (FAPC's predicted pose) is `to_map(correction, it)` (host/localization).
    correction: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Command:
    targets: tuple[int, int, int]
    saturated: bool
    effort: float  # sum of |u| of the three wheels, u in [-1, 1]
    info: dict = field(default_factory=dict)


class Controller(Protocol):
    name: str

    def reset(self, m: Measurement) -> None: ...

    def step(self, m: Measurement, reference: ReferenceFn) -> Command: ...

    def shift_travel(self, travel_m) -> None:
        """The measured travel moves by travel_m from now on (the encoders' zero, found after the
        start: host/control/start_offset.py)."""


def frame_correction(odometry_pose, localized_pose) -> tuple[float, float, float]:
    """The rigid move (tx, ty, turn) that takes the odometry pose onto the localized one."""
    turn = localized_pose[2] - odometry_pose[2]
    c, s = math.cos(turn), math.sin(turn)
    return (localized_pose[0] - (c * odometry_pose[0] - s * odometry_pose[1]),
            localized_pose[1] - (s * odometry_pose[0] + c * odometry_pose[1]), turn)


def to_map(correction, pose) -> tuple[float, float, float]:
    tx, ty, turn = correction
    if tx == 0.0 and ty == 0.0 and turn == 0.0:
        return tuple(pose)
    c, s = math.cos(turn), math.sin(turn)
    return (tx + c * pose[0] - s * pose[1], ty + s * pose[0] + c * pose[1], pose[2] + turn)


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi
