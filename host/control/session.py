"""One control run: samples in, controller step, targets out, until the reference is done; motors stopped after."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from host.control.base import Measurement, RefPoint, frame_correction
from host.control.delay import DelayEstimate
from host.control.governor import ReferenceClock
from host.control.start_offset import StartOffset
from host.kinematics import Kinematics, Odometry
from host.link import LinkError
from host.localization.sonar_ekf import SonarLocalizer
from host.protocol.messages import all_round_order

STOPPED_BY_REQUEST = "stopped on request"  # the stop_event was set
SONAR_ORDER_REPEAT_S = 1.0  # the ping order is sent again this often (8 bytes: 0.6 % of the downlink)


def placed(reference, origin):
    """The reference moved to start at `origin` (x, y, heading): a trajectory is drawn relative to
    where the robot stands."""
    ox, oy, oh = origin
    c, s = math.cos(oh), math.sin(oh)

    def fn(t: float) -> RefPoint:
        r = reference(t)
        return RefPoint(ox + c * r.x_m - s * r.y_m, oy + s * r.x_m + c * r.y_m, oh + r.heading_rad,
                        c * r.vx_m_s - s * r.vy_m_s, s * r.vx_m_s + c * r.vy_m_s, r.wz_rad_s)

    points = [(ox + c * x - s * y, oy + s * x + c * y) for x, y in reference.points]
    return fn, points


@dataclass
class RunRecord:
    rows: list = field(default_factory=list)
    step_us: list = field(default_factory=list)
    path: list = field(default_factory=list)  # the placed reference path
    duration_s: float = 0.0
    stopped_by: str = "done"
    planner_us: list = field(default_factory=list)
    encoder_first_counts: tuple | None = None
    encoder_zero_counts: tuple | None = None  # each encoder's fitted sub-count zero (start_offset.py)
    start_offset: StartOffset | None = None  # the fit itself: what it kept, and what it cost (fit_us)
    localizer: SonarLocalizer | None = None  # with a map: echoes used and left out, the creep learnt
    localizer_us: list = field(default_factory=list)  # its cost in each cycle


class ControlSession:
    """on_sample(row, command, measurement) sees every sample, on_event(event) every planner event
    as it happens; stop_event (a threading.Event), once set from any thread, ends the run at the
    next sample with the motors stopped."""

    def __init__(self, link, robot, controller, reference, cfg, origin=(0.0, 0.0, 0.0), settle_s: float = 1.0,
                 emulator=None, on_sample=None, on_progress=None, planner_factory=None, wall_map=None,
                 on_event=None, stop_event=None):
        self.link, self.robot, self.controller = link, robot, controller
        self.ref_fn, self.path = placed(reference, origin)
        # With avoidance, the planner owns the reference: it starts as the placed track and
        # switches to detours (host/planner/avoidance.py).
        self.planner = planner_factory(self.path) if planner_factory else None
        self.reference, self.origin, self.settle_s = reference, origin, settle_s
        self.clock = ReferenceClock(cfg, Kinematics(robot).body_jacobian, robot.max_wheel_speed_m_s)
        self.delay = DelayEstimate(cfg["prediction.initial_delay_s"], cfg["prediction.max_delay_s"],
                                   robot.link.telemetry_period_s)
        self.emulator = emulator
        self.on_sample, self.on_progress, self.on_event, self.stop_event = on_sample, on_progress, on_event, stop_event
        self.start_offset_window_s = cfg["estimation.start_offset_window_s"]
        self._kinematics = Kinematics(robot)
        # What the MCU was last told to ping. None: not known, as the MCU keeps the order of the
        # session before (one that was killed may not have restored it), so the first is sent.
        self._all_round = all_round_order(len(robot.sonar.angles_rad))
        self.sonar_order, self._order_sent_at = None, -math.inf
        # With a map of the room, the pose is odometry corrected by sonar echoes (host/localization).
        self.wall_map = wall_map if wall_map is not None and not wall_map.empty else None
        self.cfg = cfg

    def run(self) -> RunRecord:
        record = RunRecord(path=self.path)
        self.sonar_order, self._order_sent_at = None, -math.inf
        try:
            self._loop(record)
        finally:
            try:
                self.link.stop()
            except (LinkError, OSError):
                pass
            # Whatever runs next on this robot (kiwi drive, info) expects the sensors all round.
            try:
                if self.sonar_order is not None and self.sonar_order != self._all_round:
                    self.link.set_sonar_order(self._all_round)
                deadline = self.link.clock() + 0.1  # time for the last frames to arrive
                while self.link.clock() < deadline and self.link.next_sample(0.1) is not None:
                    pass
            except (LinkError, OSError):
                pass
        return record

    def _send_sonar_order(self, t: float, wanted) -> None:
        """A new order at once; the same one again every SONAR_ORDER_REPEAT_S, so that a lost
        frame costs at most that long (the MCU goes on with an order it already runs)."""
        if wanted is None or (wanted == self.sonar_order and t - self._order_sent_at < SONAR_ORDER_REPEAT_S):
            return
        self.link.set_sonar_order(wanted)
        self.sonar_order, self._order_sent_at = wanted, t

    def _loop(self, record: RunRecord) -> None:
        link, mpc = self.link, self.robot.meters_per_count
        first = link.next_sample(1.0)
        if first is None:
            raise LinkError(f"no telemetry from {link.name}")
        odometry = Odometry(self.robot, pose=self.origin, counts=first.counts)
        t0 = last = first.t_mcu_s
        start_offset = StartOffset(self.start_offset_window_s, self.robot.motor.time_constant_s, self.delay.max_s)
        start_offset.add(0.0, first.counts)
        record.start_offset = start_offset
        zero = (0.0, 0.0, 0.0)  # each encoder's zero less its first reading, in counts, once known
        m = Measurement(0.0, 0.0, tuple(c * mpc for c in first.counts), self.origin, self.delay.initial_s)
        localizer = None
        if self.wall_map is not None:
            localizer = record.localizer = SonarLocalizer(self.wall_map, self.robot, self.cfg, self.origin)
            localizer.predict(0.0, odometry.pose)
        self.controller.reset(m)
        end = self.reference.duration_s + self.settle_s
        # However the planner moves the end (detours, re-plans), a run ends: three times the
        # track's own time plus half a minute, then a safe stop with the reason.
        limit = 3.0 * self.reference.duration_s + 30.0
        planner, clock = self.planner, self.clock
        n_sensors = len(self.robot.sonar.angles_rad)
        base = planner.reference if planner is not None else self.ref_fn
        events_seen = 0
        while True:
            sample = link.latest_sample(0.5)
            if sample is None:
                raise LinkError(f"telemetry from {link.name} stopped")
            t = sample.t_mcu_s - t0
            pose = odometry.update(sample.counts, sample.t_mcu_s)
            if start_offset.add(t, sample.counts):
                zero = start_offset.shift_counts
                record.encoder_first_counts = tuple(first.counts)
                record.encoder_zero_counts = tuple(c + z for c, z in zip(first.counts, zero))
                pose = odometry.shift([-z for z in zero])
                self.controller.shift_travel(tuple(-z * mpc for z in zero))
            odometry_pose = pose
            # A reading of a sensor the robot does not have (a corrupt MCU) is nobody's echo.
            fresh_echo = sample.new_sonar and sample.sonar_sensor is not None and sample.sonar_sensor < n_sensors
            if localizer is not None:
                start = time.perf_counter()
                localizer.predict(t, pose)
                if fresh_echo and sample.sonar_m is not None:
                    localizer.correct(t, sample.sonar_sensor, sample.sonar_m)
                pose = localizer.pose
                record.localizer_us.append((time.perf_counter() - start) * 1e6)
            m = Measurement(t, sample.t_mcu_s - last, tuple((c - z) * mpc for c, z in zip(sample.counts, zero)),
                            tuple(pose), self.delay.value(link.stats.latencies_s),
                            frame_correction(odometry_pose, pose) if localizer is not None else (0.0, 0.0, 0.0))
            last = sample.t_mcu_s
            # The reference's own time: it slows where the path asks more than the wheels can give
            # (governor.py); the planner lives on it too, so its detours start where the reference is.
            tau = clock.advance(t)
            if planner is not None:
                start = time.perf_counter()
                planner.clock_rate = clock.rate
                planner.update(tau, pose, sample.sonar_sensor, sample.sonar_m, fresh_echo)
                record.planner_us.append((time.perf_counter() - start) * 1e6)
                end = planner.end_s + self.settle_s
                record.stopped_by = planner.stopped or "done"  # a stop may be lifted (a repaired route)
            ref_fn = clock.mapped(base, t)
            start = time.perf_counter()
            command = self.controller.step(m, ref_fn)
            record.step_us.append((time.perf_counter() - start) * 1e6)
            if not start_offset.done:
                start_offset.commanded(t, self._kinematics.wheel_speeds_from_targets(command.targets) / mpc)
            link.send_targets(command.targets)
            if planner is not None:
                self._send_sonar_order(t, planner.sonar_order(tau, pose))
            target1, target2, target3 = command.targets
            row = dict(t_s=t, x_m=pose[0], y_m=pose[1], heading_rad=pose[2], target1=target1, target2=target2,
                       target3=target3, saturated=command.saturated, effort=command.effort, delay_s=m.delay_s,
                       sonar_sensor=sample.sonar_sensor if sample.new_sonar else None,
                       sonar_m=sample.sonar_m if sample.new_sonar else None)
            ref = base(tau)
            clock.observe(pose, base, command.info.get("wheel_limits_m_s"))
            row.update(ref_x_m=ref.x_m, ref_y_m=ref.y_m, ref_t_s=tau)
            if planner is not None:
                row["mode"] = planner.mode
            if localizer is not None:
                row.update(odometry_x_m=odometry_pose[0], odometry_y_m=odometry_pose[1],
                           odometry_heading_rad=odometry_pose[2], creep=localizer.creep)
            if self.emulator is not None:
                tx, ty, tphi = self.emulator.plant.pose
                row.update(true_x_m=tx, true_y_m=ty, true_heading_rad=tphi,
                           clearance_m=self.emulator.world.clearance(tx, ty) - self.robot.body.radius_m)
            if self.on_sample is not None:
                self.on_sample(row, command, m)
            record.rows.append(row)
            if self.on_event is not None and planner is not None:
                while events_seen < len(planner.events):
                    self.on_event(planner.events[events_seen])
                    events_seen += 1
            if self.on_progress is not None:
                self.on_progress(t, end)
            if tau >= end:
                break
            if self.stop_event is not None and self.stop_event.is_set():
                record.stopped_by = STOPPED_BY_REQUEST
                break
            # Time held on request (a paused run, host/ui/pausable.py) does not use up the limit.
            if t - (getattr(planner, "held_s", 0.0) if planner is not None else 0.0) >= limit:
                record.stopped_by = f"run stopped after {limit:.0f} s, the time limit of this trajectory"
                break
        record.duration_s = last - t0
