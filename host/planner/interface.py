"""The planner as the control session sees it: what it asks each cycle, and what a run reports of it."""
from __future__ import annotations

from typing import Protocol

from host.control.base import RefPoint


class Planner(Protocol):
    """Owns the reference while it runs: the placed track, then detours, re-plans and safe stops.

    Implemented by host.planner.avoidance.AvoidancePlanner (sonar avoidance on a track) and
    host.cloud.robot.route.CloudRoute (the same on a cloud route, repaired when blocked).
    """

    clock_rate: float  # set by the session each cycle: the reference clock's rate (governor.py)
    events: list  # AvoidanceEvent (host/planner/avoidance.py): detours, rejoins, stops, on the reference's clock
    hits: list  # (x_m, y_m) of every echo point taken
    obstacles: list  # Obstacle: what the echoes were merged into

    @property
    def stopped(self) -> str | None:
        """The reason of a safe stop, None while the run goes on."""

    @property
    def mode(self) -> str:
        """track, detour, sweep or stop: logged with each sample."""

    @property
    def end_s(self) -> float:
        """When the reference ends, on the reference's clock: it moves with each detour."""

    def reference(self, t: float) -> RefPoint:
        """The point to follow at reference time t."""

    def update(self, t: float, pose, sonar_sensor: int | None, sonar_m: float | None, new_reading: bool) -> None:
        """One sample: the pose and the latest sonar reading (metres, None for no echo)."""

    def sonar_order(self, t: float, pose) -> tuple[int, ...] | None:
        """The order the sensors should ping in now, None to leave it as it is."""
