"""One run at a time for the page: started through host/run in its own thread, watched through a latest-frame slot."""
from __future__ import annotations

import math
import tempfile
import threading
import time
from pathlib import Path

from host.cloud.robot.loop_clock import LoopClock
from host.ui.frames import FrameBuilder, event_dict
from host.ui.motor_record import MotorRecord
from host.ui.pausable import PausablePlanner

HEARTBEAT_TIMEOUT_S = 0.3  # the page beats every 0.1 s: three beats missed and the run stops
FRAME_PERIOD_S = 0.025  # frames are built at most this often: every second 15 ms cycle, 33 a second (the view needs >= 20)


class RunBusy(RuntimeError):
    """A command that does not fit the run's state (Go while running, pause while idle), in one line."""


class RunHost:
    """Starts runs (RunSpec -> host.run.run) and holds what the page sees of them; every method may
    be called from the web server's thread, the loop never waits on the server."""

    def __init__(self, robot, cfg, port: str, pace: bool, controller: str = "fapc", room=None):
        self.robot, self.cfg, self.port, self.pace, self.controller, self.room = robot, cfg, port, pace, controller, room
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop: threading.Event | None = None
        self._planner: PausablePlanner | None = None
        self.state = "idle"  # idle | running | paused
        self.run_id = 0
        self.frame: dict | None = None  # the latest-value slot: the newest frame, replaced, never queued
        self.events: list[dict] = []  # this run's log for the page: planner events and the page's commands
        self.summary: dict | None = None  # the last run's, once it has ended
        self.track: list | None = None
        self.motor_record: MotorRecord | None = None
        self.loop_clock: LoopClock | None = None
        self.outcome = None
        self.stop_reason: str | None = None
        self.log_path: Path | None = None
        self._beat = time.monotonic()
        self._log_dir = tempfile.TemporaryDirectory(prefix="kiwi-ui-runs-")

    # ---- from the page --------------------------------------------------------------------
    def heartbeat(self) -> None:
        self._beat = time.monotonic()

    def go(self, trajectory, track_world, speed_m_s: float) -> int:
        from host.run import RunSpec
        from host.runlog import RunLog

        with self._lock:
            if self.state != "idle":
                raise RunBusy(f"a run is already {self.state}")
            self.run_id += 1
            self.state, self.events, self.summary, self.frame, self.outcome = "running", [], None, None, None
            self.track, self.stop_reason = track_world, None
            self._stop = threading.Event()
            self._beat = time.monotonic()
            self.loop_clock = LoopClock(pace=self.pace and self.port.startswith("emu://"))
            self.log_path = Path(self._log_dir.name) / f"run{self.run_id}.jsonl"
            log = RunLog(self.log_path)
            builder = FrameBuilder(self.robot, self.run_id)
            spec = RunSpec(self.robot, self.cfg, self.port, reference=trajectory, speed_m_s=speed_m_s,
                           controller=self.controller, avoid=True, planner_class=PausablePlanner, room=self.room,
                           log=log, stop=self._stop, on_start=lambda session: self._started(session, builder),
                           on_sample=self._sample(builder), on_event=self._event)
            self._note("go", speed_m_s=speed_m_s, length_m=round(trajectory.length_m, 3))
            self._thread = threading.Thread(target=self._run, args=(spec, log), name="kiwi-ui-run", daemon=True)
            self._thread.start()
            return self.run_id

    def stop(self, reason: str) -> bool:
        """Ends the run within a cycle (motors stopped by the session); False if none runs."""
        stop = self._stop
        if stop is None or self.state == "idle" or stop.is_set():
            return False
        self.stop_reason = reason
        stop.set()
        self._note("stop", reason=reason)
        return True

    def pause(self, paused: bool) -> None:
        with self._lock:
            wanted = "running" if paused else "paused"
            if self.state != wanted or self._planner is None:
                raise RunBusy(f"nothing to {'pause' if paused else 'resume'}: the run is {self.state}"
                              + ("" if self._planner is not None or self.state == "idle" else " (still starting)"))
            self._planner.paused = paused
            self.state = "paused" if paused else "running"
            self._note("pause" if paused else "resume")

    def wait(self, timeout_s: float | None = None) -> bool:
        thread = self._thread
        if thread is not None:
            thread.join(timeout_s)
        return thread is None or not thread.is_alive()

    # ---- in the loop's thread ---------------------------------------------------------------
    def _started(self, session, builder) -> None:
        self._planner = session.planner
        if session.emulator is not None:
            self.motor_record = MotorRecord(session.emulator)
        builder.attach(session)

    def _sample(self, builder):
        last_frame = [-math.inf]
        clock = self.loop_clock

        def on_sample(row, command, m):
            builder.observe(row)
            now = time.monotonic()
            if now - self._beat > HEARTBEAT_TIMEOUT_S and not self._stop.is_set():
                self.stop(f"the driving page went silent (no heartbeat for {HEARTBEAT_TIMEOUT_S:g} s)")
            if now - last_frame[0] >= FRAME_PERIOD_S:
                last_frame[0] = now
                self.frame = builder.frame(row, command, self.state, len(self.events))
            clock(row, command, m)
        return on_sample

    def _event(self, event) -> None:
        self.events.append(event_dict(event))

    def _note(self, kind: str, **detail) -> None:
        t = self.frame["t_s"] if self.frame else 0.0
        self.events.append(dict(t_s=round(t, 3), kind=kind, detail=detail, source="page"))

    def _run(self, spec, log) -> None:
        from host.run import run

        summary: dict = {}
        try:
            outcome = run(spec)
            self.outcome = outcome
            summary = run_summary(outcome, self.stop_reason, self.loop_clock, self.robot)
        except Exception as exc:  # the page shows it; the session has stopped the motors
            summary = dict(error=f"{type(exc).__name__}: {exc}".splitlines()[0])
        finally:
            log.close()
            with self._lock:
                self.summary, self.state, self._planner = summary, "idle", None
            self.events.append(dict(t_s=summary.get("duration_s", 0.0), kind="ended", detail=summary, source="run"))


def run_summary(outcome, stop_reason, loop_clock, robot) -> dict:
    record, emulator = outcome.record, outcome.emulator
    events = outcome.planner.events if outcome.planner is not None else []
    kinds = [e.kind for e in events]
    summary = dict(duration_s=round(record.duration_s, 2), stopped_by=stop_reason or record.stopped_by,
                   detours=sum(k in ("detour", "chain") for k in kinds), rejoins=kinds.count("rejoined"),
                   safe_stops=kinds.count("stop"), samples=len(record.rows), link=outcome.link_summary,
                   loop=loop_clock.figures(record, robot.link.telemetry_period_s) if loop_clock else None)
    if emulator is not None:
        x, y, _ = emulator.plant.pose
        end = record.path[-1]
        summary.update(collisions=emulator.collisions, min_clearance_cm=round(100 * emulator.min_clearance_m, 1),
                       final_error_cm=round(100 * math.dist((x, y), end), 1))
    return summary
