"""Who is on the page's WebSocket: one page drives, the others watch; what each message from the page does."""
from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field

from host.planner.trajectory import TrajectoryError
from host.ui.protocol import Drive, Go, LoadStroke, Simple, Stroke
from host.ui.runner import RunBusy
from host.ui.strokes import check_file, check_stroke

WATCHER_REFUSAL = "this page watches: another page drives the robot (only the emergency stop works here)"


@dataclass
class Client:
    send: object  # async callable taking a dict
    role: str = "watcher"
    sent_seq: int = 0
    sent_run: int = 0
    sent_events: int = 0
    sent_state: str | None = None
    sent_track: int = -1
    extra: dict = field(default_factory=dict)


class Hub:
    def __init__(self, host, robot, origin):
        self.host, self.robot, self.origin = host, robot, origin
        self.clients: list[Client] = []
        self.driver: Client | None = None
        self.stroke_input = None  # what the driver drew or loaded last: ("stroke", points, scale) or ("file", name, text)
        self.track_points = None  # its checked path in the world, for every page
        self.track_version = 0
        self.speed_m_s = 0.3

    def join(self, client: Client) -> None:
        self.clients.append(client)
        if self.driver is None:
            self.driver, client.role = client, "driver"

    def leave(self, client: Client) -> None:
        if client in self.clients:
            self.clients.remove(client)
        if self.driver is client:
            self.driver = None
            self.host.stop("the driving page closed")

    async def handle(self, client: Client, message) -> dict | None:
        """The answer to one valid message (None: nothing to say)."""
        kind = message.type
        if kind == "estop":
            stopped = self.host.stop("emergency stop pressed on the page")
            return dict(type="ack", of="estop", stopped=stopped)
        if kind == "claim":
            if self.driver is not None and self.driver is not client:
                return dict(type="error", message="another page drives the robot")
            self.driver, client.role = client, "driver"
            self.host.heartbeat()
            return dict(type="role", role="driver")
        if client is not self.driver:
            if kind == "heartbeat":
                return None
            return dict(type="error", message=WATCHER_REFUSAL)
        if kind == "heartbeat":
            self.host.heartbeat()
            return None
        if kind == "release":
            self.driver, client.role = None, "watcher"
            self.host.stop("the driving page let go")
            return dict(type="role", role="watcher")
        if isinstance(message, (Stroke, LoadStroke)):
            return await self._check(message)
        if isinstance(message, Go):
            return await self._go(message.speed_m_s)
        if isinstance(message, Drive):
            return self._drive(message)
        assert isinstance(message, Simple)
        try:
            if kind == "stop":
                return dict(type="ack", of="stop", stopped=self.host.stop("stop pressed on the page"))
            if kind in ("hand", "sweep"):
                self.host.heartbeat()
                run_id = self.host.hand_drive() if kind == "hand" else self.host.sweep()
                return dict(type="ack", of=kind, run=run_id)
            self.host.pause(kind == "pause")
            return dict(type="ack", of=kind)
        except RunBusy as exc:
            return dict(type="error", message=str(exc))

    def _drive(self, m: Drive) -> dict | None:
        limits = self.robot.limits
        if math.hypot(m.vx_m_s, m.vy_m_s) > limits.max_speed_m_s + 1e-9:
            return dict(type="error", message=f"drive: speed {math.hypot(m.vx_m_s, m.vy_m_s):.3g} m/s is beyond "
                                              f"the robot's limit {limits.max_speed_m_s:g} m/s")
        if abs(m.wz_rad_s) > limits.max_yaw_rate_rad_s + 1e-9:
            return dict(type="error", message=f"drive: yaw rate {m.wz_rad_s:.3g} rad/s is beyond "
                                              f"the robot's limit {limits.max_yaw_rate_rad_s:g} rad/s")
        try:
            self.host.twist(m.vx_m_s, m.vy_m_s, m.wz_rad_s)
        except RunBusy as exc:
            return dict(type="error", message=str(exc))
        return None

    def _checked(self, entry, speed_m_s: float):
        kind, a, b = entry
        if kind == "stroke":
            return check_stroke(a, b, self.robot, speed_m_s, self.origin)
        return check_file(a, b, self.robot, speed_m_s, self.origin)

    async def _check(self, message) -> dict:
        entry = (("stroke", message.points_px, message.scale_m_per_px) if isinstance(message, Stroke)
                 else ("file", message.name, message.text))
        try:
            checked = await asyncio.to_thread(self._checked, entry, self.speed_m_s)
        except TrajectoryError as exc:
            return dict(type="refused", reason=str(exc))
        self.stroke_input, self.track_points = entry, checked.points_world
        self.track_version += 1
        return dict(type="checked", points=[[round(x, 4), round(y, 4)] for x, y in checked.points_world],
                    **checked.summary())

    async def _go(self, speed_m_s: float) -> dict:
        limit = self.robot.limits.max_speed_m_s
        if not 0.01 <= speed_m_s <= limit:
            return dict(type="error", message=f"go: speed {speed_m_s:g} m/s must be within 0.01-{limit:g} m/s")
        if self.stroke_input is None:
            return dict(type="error", message="go: draw or load a track first")
        try:
            checked = await asyncio.to_thread(self._checked, self.stroke_input, speed_m_s)
        except TrajectoryError as exc:
            return dict(type="refused", reason=str(exc))
        self.speed_m_s = speed_m_s
        self.host.heartbeat()
        try:
            run_id = self.host.go(checked.trajectory, checked.points_world, speed_m_s)
        except RunBusy as exc:
            return dict(type="error", message=str(exc))
        return dict(type="ack", of="go", run=run_id)
