"""A run paused from the page longer than the session's time limit still finishes its track when resumed."""
from __future__ import annotations

from host.control.config import load_controller_config
from host.planner.trajectory import line
from host.robot import load_robot
from host.run import RunSpec, run
from host.ui.pausable import PausablePlanner

PAUSE_FROM_S, PAUSE_UNTIL_S = 1.0, 50.0  # the 1 m line's limit is 3 x its time + 30 s, about 40 s


def test_time_held_on_request_does_not_use_up_the_time_limit():
    robot, cfg = load_robot(None), load_controller_config(None)
    track = line(length_m=1.0, speed_m_s=0.3)
    sessions = []

    def on_sample(row, command, measurement):
        sessions[0].planner.paused = PAUSE_FROM_S <= row["t_s"] < PAUSE_UNTIL_S

    outcome = run(RunSpec(robot, cfg, "emu://empty?seed=1", reference=track, speed_m_s=0.3, avoid=True,
                          planner_class=PausablePlanner, on_start=sessions.append, on_sample=on_sample))
    rows = outcome.record.rows
    limit_s = 3.0 * track.duration_s + 30.0
    assert PAUSE_UNTIL_S > limit_s
    assert outcome.record.stopped_by == "done", outcome.record.stopped_by
    assert rows[-1]["t_s"] > PAUSE_UNTIL_S
    held = [r for r in rows if PAUSE_FROM_S + 1.0 <= r["t_s"] < PAUSE_UNTIL_S]
    assert max(abs(r["true_x_m"] - held[0]["true_x_m"]) for r in held) < 0.02  # it held still meanwhile
    end_x, end_y = outcome.record.path[-1]
    assert abs(rows[-1]["true_x_m"] - end_x) < 0.03 and abs(rows[-1]["true_y_m"] - end_y) < 0.03
