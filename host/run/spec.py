"""What one control run is made of, as named values: the robot, the link, the controller, the reference, the rest."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable


# The ranges a run's values are checked against (the CLI names its options with the same ranges).
MIN_SPEED_M_S = 0.01
BAUD_RANGE = (300, 2_000_000)
TIMEOUT_RANGE_S = (0.05, 60.0)
CLOUD_WAIT_RANGE_S = (0.0, 600.0)


def within(value: float, bounds) -> bool:
    return math.isfinite(value) and bounds[0] <= value <= bounds[1]


def has_sonars(robot) -> bool:
    """Whether the robot description has a sonar ring with sensors (robot.sonar.angles_deg)."""
    return bool(getattr(getattr(robot, "sonar", None), "angles_deg", ()))


class RunError(ValueError):
    """A run that cannot be assembled, in one line naming what is wrong (the CLI prints it, exit 2)."""


@dataclass(frozen=True)
class CloudOptions:
    """The cloud service a run uses (docs/cloud.md)."""
    url: str
    map: str | None = None  # ID[=WORLD]: the map to route on; None: an emu:// port's world
    adapt: str = "robot"  # robot | cloud: where the FAPC's adaptive law runs
    route: str = "roadmap"  # roadmap: route to the map's goal on the cloud's roadmap; trajectory: follow the reference
    token: str | None = None  # bearer token
    wait_s: float = 10.0  # longest wait for the map, the first plan and the gains before the motors start
    pace: bool = True  # with an emu:// port, run the lockstep emulator at the wall clock's pace
    route_to: str | None = None  # with route roadmap: a trajectory whose end is the goal instead of the map's
    # With route roadmap, when the service does not answer or gives no route in time: drive the
    # straight line to the goal with avoidance (and say so). Off: the run is refused, nothing driven.
    fallback: bool = False


@dataclass
class RunSpec:
    """One control run. `reference` is a trajectory (host/planner/trajectory.py) or a name for
    host/planner/references.py; with a cloud roadmap route it only gives the goal (CloudOptions).

    avoid: sonar avoidance (host/planner/avoidance.py) owns the reference, at planner_speed_m_s
    and planner_accel_m_s2 (default: the reference's speed and run acceleration); None (the
    default): whenever the robot has sonars; False for a run that must not (a controller
    comparison on open floor). planner_class is AvoidancePlanner or a subclass (a benchmark's timed one).
    room: the world the robot is in; the pose is localized against its walls (and its fixtures and
    obstacles unless room_walls_only); a room with nothing to range against leaves odometry alone. Callbacks: on_sample(row, command, measurement) every
    sample, on_event(event) every planner event, on_progress(t_s, end_s), on_start(session) once
    before the first sample (the session knows the controller and the emulator); stop: a threading.Event
    that ends the run from any thread.
    """
    robot: Any
    cfg: Any
    port: str  # any pyserial URL, or emu://WORLD[?options]
    reference: Any = "line"
    speed_m_s: float = 0.3  # for a reference given by name
    controller: Any = "fapc"  # a name of host/control/controllers.py, or a controller already built
    pdc_gains: Any = None  # the PDC's gains, if already synthesized
    baud: int | None = None  # default: the robot description's link.baud
    timeout_s: float = 1.0  # per identify attempt
    settle_s: float = 1.0
    avoid: bool | None = None  # None: avoid when the robot has sonars (has_sonars)
    planner_speed_m_s: float | None = None
    planner_accel_m_s2: float | None = None
    planner_class: Any = None
    room: Any = None
    room_walls_only: bool = False
    cloud: CloudOptions | None = None
    log: Any = None  # a host.runlog.RunLog (or anything with write(row))
    on_sample: Callable | None = None
    on_event: Callable | None = None
    on_progress: Callable | None = None
    on_start: Callable | None = None  # on_start(session): the assembled ControlSession, before its first sample
    stop: Any = None
    extras: dict = field(default_factory=dict)

    @property
    def avoids(self) -> bool:
        """Whether this run avoids obstacles: as asked, or by default whenever the robot has sonars."""
        return has_sonars(self.robot) if self.avoid is None else bool(self.avoid)

    def check(self) -> None:
        """Raises RunError for a value out of range."""
        limit = self.robot.limits.max_speed_m_s
        if not within(self.speed_m_s, (MIN_SPEED_M_S, limit)):
            raise RunError(f"speed {self.speed_m_s:g} m/s must be within {MIN_SPEED_M_S:g}-{limit:g} m/s "
                           "(limits.max_speed_m_s)")
        baud = self.baud if self.baud is not None else self.robot.link.baud
        if not within(baud, BAUD_RANGE):
            raise RunError(f"baud {baud:g} must be within {BAUD_RANGE[0]:g}-{BAUD_RANGE[1]:g}")
        if not within(self.timeout_s, TIMEOUT_RANGE_S):
            raise RunError(f"timeout {self.timeout_s:g} s must be within {TIMEOUT_RANGE_S[0]:g}-{TIMEOUT_RANGE_S[1]:g} s")
        if self.cloud is not None:
            from host.cloud.robot.transport import service_url_problem

            problem = service_url_problem(self.cloud.url)
            if problem is not None:
                raise RunError(f"cloud URL {self.cloud.url!r}: {problem}")
            if not within(self.cloud.wait_s, CLOUD_WAIT_RANGE_S):
                raise RunError(f"cloud wait {self.cloud.wait_s:g} s must be within "
                               f"{CLOUD_WAIT_RANGE_S[0]:g}-{CLOUD_WAIT_RANGE_S[1]:g} s")
            if self.cloud.route == "roadmap" and self.avoid is False:
                raise RunError("the cloud's roadmap route always avoids with the sonars (CloudRoute): turning "
                               "avoidance off needs route trajectory")
            if self.cloud.adapt == "cloud" and self.controller != "fapc":
                raise RunError("cloud adaptation needs the fapc controller (the cloud estimates the FAPC's rule models)")
