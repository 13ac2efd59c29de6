"""The one way a control run is assembled and run: from a RunSpec to a RunOutcome, motors stopped at the end.

`kiwi run`, `kiwi demo`, `kiwi eval`, the avoidance trials, the cloud's robot run and the tests
all come here. Nothing here prints or exits: errors are RunError (and the link's, the
trajectory's, the cloud map's own), each one line, for the caller to report.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any

from host.control.controllers import make_controller
from host.control.session import ControlSession, RunRecord
from host.planner.references import as_trajectory
from host.run.avoid import avoidance_factory
from host.run.spec import RunError, RunSpec


@dataclass
class RunOutcome:
    record: RunRecord
    reference: Any  # the trajectory followed (for a cloud route: the route)
    controller: Any
    planner: Any  # the session's planner (host/planner/interface.py), None without avoidance
    emulator: Any  # the in-process emulator behind an emu:// port, else None
    link_summary: dict
    cloud: dict = field(default_factory=dict)  # with a cloud: what it did (docs/cloud.md)

    @property
    def path(self):
        """The placed reference path: the track as it lies where the robot started."""
        return self.record.path


def open_link(port: str, robot, baud: int | None = None, timeout_s: float = 1.0):
    """The robot at `port` (any pyserial URL, or emu://), opened and identified. A robot that
    gives no IDENTIFY answer but a raw reply raises RawProtocolRobot (host/raw_probe.py)."""
    import sim_device
    from host.link import Link, LinkError
    from host.raw_probe import RawProtocolRobot, probe_raw

    sim_device.register()
    link = Link.open(port, baud if baud is not None else robot.link.baud, robot)
    try:
        link.connect(timeout_s=timeout_s)
    except LinkError:
        reply = probe_raw(link, timeout_s) if link.identify is None else None
        link.close()
        if reply is not None:
            raise RawProtocolRobot(link.name, reply) from None
        raise
    except BaseException:
        link.close()
        raise
    return link


def origin_pose(emulator, room) -> tuple[float, float, float]:
    """Where the run starts: the emulated robot's pose, else the room's start, else the origin."""
    if emulator is not None:
        return emulator.plant.pose
    if room is not None:
        return (room.start.x_m, room.start.y_m, room.start.heading_rad)
    return (0.0, 0.0, 0.0)


def _wall_map(spec: RunSpec):
    if spec.room is None:
        return None
    from host.localization.wall_map import WallMap

    wall_map = WallMap.from_world(spec.room, spec.room_walls_only)
    return None if wall_map.empty else wall_map


def run(spec: RunSpec) -> RunOutcome:
    """Builds the run, runs it to its end (or a safe stop, or spec.stop), closes the link."""
    spec.check()
    cloud = None
    if spec.cloud is not None:
        from host.cloud.robot.run import CloudRobotRun

        # Everything that waits on the network comes before the link is opened: telemetry that
        # queued up meanwhile would be stale samples for the loop's first cycles.
        cloud = CloudRobotRun(spec)
        controller, reference, factory, origin = cloud.prepare()
    else:
        controller = spec.controller
        if isinstance(controller, str):
            try:
                controller = make_controller(controller, spec.robot, spec.cfg, spec.pdc_gains)
            except ValueError as exc:
                raise RunError(str(exc)) from None
        reference = as_trajectory(spec.reference, spec.speed_m_s, spec.robot, spec.room)
        factory, origin = avoidance_factory(spec), None
    link = None
    try:
        link = open_link(spec.port, spec.robot, spec.baud, spec.timeout_s)
        emulator = getattr(link.port, "emulator", None)
        if origin is None:
            origin = origin_pose(emulator, spec.room)
        elif cloud is not None:
            cloud.check_origin(emulator, origin)
        session = ControlSession(link, spec.robot, controller, reference, spec.cfg, origin,
                                 settle_s=spec.settle_s, emulator=emulator, on_sample=_watch(spec, cloud),
                                 on_progress=spec.on_progress, planner_factory=factory, wall_map=_wall_map(spec),
                                 on_event=spec.on_event, stop_event=spec.stop)
        if spec.on_start is not None:
            spec.on_start(session)
        with cloud.loop() if cloud is not None else contextlib.nullcontext():
            record = session.run()
    except BaseException:
        if cloud is not None:
            cloud.abort()
        raise
    finally:
        if link is not None:
            summary = link.summary()
            link.close()
    outcome = RunOutcome(record, reference, controller, session.planner, emulator, summary)
    if cloud is not None:
        outcome.cloud = cloud.finish(record, session)
    return outcome


def _watch(spec: RunSpec, cloud):
    """One on_sample for the session: the cloud's loop clock, the log, the caller's watcher."""
    watchers = [w for w in (cloud.on_sample if cloud is not None else None,
                            (lambda row, command, m: spec.log.write(row)) if spec.log is not None else None,
                            spec.on_sample) if w is not None]
    if not watchers:
        return None
    if len(watchers) == 1:
        return watchers[0]

    def on_sample(row, command, m):
        for watcher in watchers:
            watcher(row, command, m)
    return on_sample
