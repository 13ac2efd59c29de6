"""One avoidance run on a drawn world (drawn_worlds.py) and what it truly did: contacts, clearance, arrival, rejoins, skipped track."""
from __future__ import annotations

import urllib.parse

import numpy as np

REJOIN_GOOD_M = 0.02  # a rejoin within 2 cm of the drawn track
VISITED_M = 0.05  # a stretch of track the robot came this near was followed, not skipped
ON_TRACK_M = 0.01  # a planned detour's points this near the track are on it
SKIPPED_MIN_M = 0.04  # stretches shorter than this (two track points) are a sample's gap, not a skip
TRACK_STEP_M = 0.02
PLANNED_EVENTS = ("detour", "widen", "chain")


def _dense(track: np.ndarray, step_m: float = TRACK_STEP_M) -> tuple[np.ndarray, np.ndarray]:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(track, axis=0).T))])
    grid = np.append(np.arange(0.0, s[-1], step_m), s[-1])
    return np.stack([np.interp(grid, s, track[:, 0]), np.interp(grid, s, track[:, 1])], axis=1), grid


def _nearest(points: np.ndarray, track: np.ndarray) -> np.ndarray:
    """For each point, the distance to the nearest track point (the track is dense)."""
    out = np.empty(len(points))
    for lo in range(0, len(points), 512):
        chunk = points[lo:lo + 512]
        out[lo:lo + 512] = np.sqrt(((chunk[:, None, :] - track[None, :, :]) ** 2).sum(axis=2).min(axis=1))
    return out


def progress_s(points: np.ndarray, track: np.ndarray, s: np.ndarray, start_s: float = 0.0, back_m=0.1,
               ahead_m=0.1) -> np.ndarray:
    """Arc length along the track of each point in driving order, searched within back_m and
    ahead_m of the last one's, from start_s on: where a closed or crossing track passes near
    itself, the point's place does not jump to the other branch (a robot's samples are 7.5 mm
    apart at 0.5 m/s)."""
    step = s[1] - s[0] if len(s) > 1 else 1.0
    back, ahead = int(back_m / step), int(ahead_m / step)
    i, out = int(np.searchsorted(s, start_s)), np.empty(len(points))
    for k, p in enumerate(points):
        lo, hi = max(0, i - back), min(len(track), i + ahead + 1)
        i = lo + int(np.argmin(((track[lo:hi] - p) ** 2).sum(axis=1)))
        out[k] = s[i]
    return out


def detour_span(path, track: np.ndarray, s: np.ndarray, s_now: float) -> tuple[float, float] | None:
    """The arc lengths where a planned detour leaves the track and comes back to it, or None if it never leaves."""
    path = np.asarray(path, dtype=float)
    off = np.nonzero(_nearest(path, track) > ON_TRACK_M)[0]
    if len(off) == 0:
        return None
    along = progress_s(path, track, s, start_s=s_now, back_m=0.25, ahead_m=0.25)  # the detour starts where the robot is
    back_on = min(off[-1] + 1, len(path) - 1)
    # A robot far off its track (lagging, or pushed about) may see its detour start behind it.
    return float(min(s_now, along[off].min())), float(max(along[back_on], along[off].max()))


def merged(spans):
    """Overlapping (start, end) spans joined: a detour re-planned wider spans the same track."""
    out = []
    for a, b in sorted(spans):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def skipped_stretches(track, s, true_xy, spans, reached_s):
    """(start, end) arc lengths of track, outside every detour and before where the robot got to,
    that the robot never came within VISITED_M of."""
    visited = _nearest(track, true_xy) <= VISITED_M
    in_detour = np.zeros(len(s), dtype=bool)
    for a, b in spans:
        in_detour |= (s >= a) & (s <= b)
    missed = ~visited & ~in_detour & (s <= reached_s)
    stretches, start = [], None
    for k, m in enumerate(np.append(missed, False)):
        if m and start is None:
            start = k
        elif not m and start is not None:
            if s[k - 1] - s[start] + TRACK_STEP_M >= SKIPPED_MIN_M:
                stretches.append((round(float(s[start]), 3), round(float(s[k - 1]), 3)))
            start = None
    return stretches


def drawn_run(world, disturbance: str, seed: int, robot, cfg, speed_m_s: float, planner_class=None,
              keep_record: bool = False) -> dict:
    """FAPC with avoidance along the drawn world's stroke; the run's truth from the emulator (JSON-ready
    unless keep_record, which adds the record and the planner)."""
    from host.eval.run_report import run_report
    from host.eval.cases import DISTURBANCES
    from host.planner.references import run_accel_m_s2
    from host.run import RunSpec, run

    options = {"seed": seed, **DISTURBANCES[disturbance].options}
    planned, sessions = [], []

    def on_event(event):
        if event.kind in PLANNED_EVENTS:
            planned.append((event.t_s, list(sessions[0].planner.planned_path)))

    outcome = run(RunSpec(robot, cfg, f"emu://{world.world_path}?{urllib.parse.urlencode(options)}",
                          reference=world.trajectory, speed_m_s=speed_m_s, avoid=True, planner_speed_m_s=speed_m_s,
                          planner_accel_m_s2=run_accel_m_s2(robot), planner_class=planner_class,
                          room=world.world() if world.room else None, room_walls_only=True,
                          on_start=sessions.append, on_event=on_event))
    record, planner = outcome.record, outcome.planner
    rows = record.rows
    track, s = _dense(np.asarray(outcome.path, dtype=float))
    true_xy = np.array([(r["true_x_m"], r["true_y_m"]) for r in rows])
    estimate_xy = np.array([(r["x_m"], r["y_m"]) for r in rows])
    along = progress_s(true_xy, track, s)
    times = np.array([r["ref_t_s"] for r in rows])
    spans = []
    for t_event, path in planned:
        span = detour_span(path, track, s, float(along[min(np.searchsorted(times, t_event), len(rows) - 1)]))
        if span is not None:
            spans.append(span)
    spans = merged(spans)
    # Arrival, end error and rejoins counted as kiwi run, the demo and the trials count them.
    report = run_report(record, planner, outcome.emulator)
    rejoins = [d["rejoin"]["error_cm"] for d in report["detours"] if d["rejoin"] is not None]
    us = np.asarray(record.planner_us)
    out = dict(collisions=outcome.emulator.collisions, clearance_cm=100 * min(outcome.emulator.min_clearance_m, min(r["clearance_m"] for r in rows)),
               arrived=report["arrived"], end_error_cm=report["end_error_cm"], stopped=planner.stopped,
               rejoin_cm=rejoins,
               detours=sum(e.kind in ("detour", "chain") for e in planner.events),
               detour_spans_m=[(round(a, 3), round(b, 3)) for a, b in spans],
               skipped_m=skipped_stretches(track, s, true_xy, spans, float(along.max())),
               # The same by the robot's own estimate: what it skipped knowingly, apart from its drift.
               skipped_by_estimate_m=skipped_stretches(track, s, estimate_xy, spans, float(along.max())),
               reached_s_m=float(along.max()), track_length_m=float(s[-1]), duration_s=rows[-1]["t_s"],
               planner_us=us.tolist(), planner_cpu_us=list(getattr(planner, "cpu_us", [])))
    if keep_record:
        out.update(record=record, planner=planner, track=track, true_xy=true_xy)
    return out
