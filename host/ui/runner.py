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
from host.ui.summary import run_summary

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
        self.kind = "run"  # what runs: run (a drawn track), sweep (the ultrasonic sweep), hand (driving by hand)
        self.scan = None  # a sweep's merged echoes (sweep_run.py)
        self.hand = None  # the hand-driving session (teleop.py)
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

    def _begin(self, kind: str, track_world) -> FrameBuilder:
        """The common start of a run, a sweep or hand driving (under the lock)."""
        if self.state != "idle":
            raise RunBusy(f"a {self.kind} is already {self.state}")
        self.run_id += 1
        self.kind, self.state, self.events, self.summary, self.frame, self.outcome = kind, "running", [], None, None, None
        self.track, self.stop_reason, self.scan, self.hand, self.motor_record = track_world, None, None, None, None
        self.log_path = None
        self._stop = threading.Event()
        self._beat = time.monotonic()
        self.loop_clock = LoopClock(pace=self.pace and self.port.startswith("emu://"))
        return FrameBuilder(self.robot, self.run_id)

    def go(self, trajectory, track_world, speed_m_s: float) -> int:
        """A run of the drawn track with sonar avoidance, as `kiwi run` assembles it."""
        with self._lock:
            builder = self._begin("run", track_world)
            self._note("go", speed_m_s=speed_m_s, length_m=round(trajectory.length_m, 3))
            self._launch(builder, trajectory, speed_m_s, avoid=True)
            return self.run_id

    def sweep(self) -> int:
        """The ultrasonic view's sweep at rest: the paper's 15-degree steps, every echo into one scan."""
        from host.ui.sweep_run import Scan, SweepReference

        with self._lock:
            builder = self._begin("sweep", None)
            self.scan = Scan(self.robot)
            self._note("sweep")
            self._launch(builder, SweepReference(self.robot, self.cfg), 0.1, avoid=False)
            return self.run_id

    def hand_drive(self) -> int:
        """Driving by hand (teleop.py) until stopped; at rest it is the ultrasonic view's live ranges."""
        from host.ui.teleop import HandDrive

        with self._lock:
            builder = self._begin("hand", None)
            self.hand = HandDrive(self.robot, self.port, self._stop, self._row_watcher(builder), self.loop_clock)
            self._note("hand")
            self._thread = threading.Thread(target=self._run_hand, args=(builder,), name="kiwi-ui-hand", daemon=True)
            self._thread.start()
            return self.run_id

    def twist(self, vx_m_s: float, vy_m_s: float, wz_rad_s: float) -> None:
        hand = self.hand
        if hand is None or self.state == "idle":
            raise RunBusy("not driving by hand: press Hand first")
        hand.set_twist(vx_m_s, vy_m_s, wz_rad_s)

    def _launch(self, builder, reference, speed_m_s: float, avoid: bool) -> None:
        from host.run import RunSpec
        from host.runlog import RunLog

        self.log_path = Path(self._log_dir.name) / f"run{self.run_id}.jsonl"
        log = RunLog(self.log_path)
        spec = RunSpec(self.robot, self.cfg, self.port, reference=reference, speed_m_s=speed_m_s,
                       controller=self.controller, avoid=avoid, planner_class=PausablePlanner if avoid else None,
                       room=self.room, log=log, stop=self._stop,
                       on_start=lambda session: self._started(session, builder),
                       on_sample=self._sample(builder), on_event=self._event)
        self._thread = threading.Thread(target=self._run, args=(spec, log), name="kiwi-ui-run", daemon=True)
        self._thread.start()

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
                what = "nothing runs" if self.state == "idle" else (
                    f"a {self.kind} does not pause" if self.kind != "run" else f"the run is {self.state}"
                    + ("" if self._planner is not None else " (still starting)"))
                raise RunBusy(f"nothing to {'pause' if paused else 'resume'}: {what}")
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

    def _row_watcher(self, builder):
        """Every sample: the sonar's latest, the heartbeat's check, a frame now and then."""
        last_frame = [-math.inf]
        scan = self.scan

        def on_row(row, command, travel=None):
            builder.observe(row)
            if scan is not None:
                scan.add(row)
            now = time.monotonic()
            if now - self._beat > HEARTBEAT_TIMEOUT_S and not self._stop.is_set():
                self.stop(f"the driving page went silent (no heartbeat for {HEARTBEAT_TIMEOUT_S:g} s)")
            if now - last_frame[0] >= FRAME_PERIOD_S:
                last_frame[0] = now
                frame = builder.frame(row, command, self.state, len(self.events), travel)
                frame["kind"] = self.kind
                if scan is not None:
                    frame["scan"] = scan.points
                self.frame = frame
        return on_row

    def _sample(self, builder):
        on_row, clock = self._row_watcher(builder), self.loop_clock

        def on_sample(row, command, m):
            on_row(row, command, m.travel_m)
            clock(row, command, m)
        return on_sample

    def _event(self, event) -> None:
        self.events.append(event_dict(event))

    def _note(self, kind: str, **detail) -> None:
        t = self.frame["t_s"] if self.frame else 0.0
        self.events.append(dict(t_s=round(t, 3), kind=kind, detail=detail, source="page"))

    def _run_hand(self, builder) -> None:
        summary: dict = {}
        try:
            summary = self.hand.run(lambda session: self._started(session, builder))
            summary["stopped_by"] = self.stop_reason or "ended"
        except Exception as exc:  # the page shows it; the session has stopped the motors
            summary = dict(error=f"{type(exc).__name__}: {exc}".splitlines()[0])
        finally:
            self._ended(summary)

    def _ended(self, summary: dict) -> None:
        summary["kind"] = self.kind
        with self._lock:
            self.summary, self.state, self._planner = summary, "idle", None
        self.events.append(dict(t_s=summary.get("duration_s", 0.0), kind="ended", detail=summary, source="run"))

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
            if self.scan is not None:
                summary["scan_points"] = len(self.scan.points)
            self._ended(summary)
