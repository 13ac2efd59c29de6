"""What one run truly did, as one dict: arrival, contacts, clearance, every detour and rejoin, the stop, the tracking.

Used by `kiwi run`, `kiwi demo` and the avoidance trials alike, so that they count the same way.
Positions are the emulator's ground truth, or on hardware the pose estimate (`source` says which).
"""
from __future__ import annotations

import bisect
import math

from host.eval.metrics import arrival_s, track_progress, true_positions

FOLLOWED_WITHIN_M = 0.02  # a sample outside the detours "follows the track" within this of it


def row_at(rows, ref_t_s: float) -> dict:
    """The sample at a planner event's time (its events are on the reference's clock)."""
    times = [r["ref_t_s"] for r in rows]
    return rows[min(bisect.bisect_left(times, ref_t_s), len(rows) - 1)]


def rows_at_rejoins(rows, events) -> list[dict]:
    """The sample at each of the planner's rejoins."""
    return [row_at(rows, e.t_s) for e in events if e.kind == "rejoined"]


def detour_spans(events) -> list[tuple[float, float]]:
    """(start, end) of each detour on the reference's clock; one never rejoined ends at infinity."""
    spans, start = [], None
    for e in events:
        if e.kind == "detour" and start is None:
            start = e.t_s
        elif e.kind == "rejoined" and start is not None:
            spans.append((start, e.t_s))
            start = None
    if start is not None:
        spans.append((start, math.inf))
    return spans


def _detours(rows, events, off_m) -> list[dict]:
    """Each detour as planned (its obstacle, side, offset, how often widened or chained) and its
    rejoin: when (the run's clock, as arrival_s), and the robot's distance from the track there."""
    index = {id(r): i for i, r in enumerate(rows)}
    detours, open_one = [], None
    for e in events:
        detail = e.detail or {}
        if e.kind == "detour":
            obstacle = detail.get("obstacle")
            open_one = dict(t_s=round(row_at(rows, e.t_s)["t_s"], 3),
                            obstacle_xyr_m=list(obstacle) if obstacle is not None else None, side=detail.get("side"),
                            lateral_offset_m=detail.get("lateral_offset_m"), widened=0, chained=0, rejoin=None)
            detours.append(open_one)
        elif e.kind in ("widen", "chain") and open_one is not None:
            open_one["widened" if e.kind == "widen" else "chained"] += 1
            open_one["lateral_offset_m"] = detail.get("lateral_offset_m", open_one["lateral_offset_m"])
        elif e.kind == "rejoined":
            row = row_at(rows, e.t_s)
            if open_one is not None:
                open_one["rejoin"] = dict(t_s=round(row["t_s"], 3), error_cm=round(100 * off_m[index[id(row)]], 2))
            open_one = None
    return detours


def run_report(record, planner, emulator) -> dict:
    """The truth of one run (see the module's docstring)."""
    rows, path = record.rows, record.path
    positions, source = true_positions(rows)
    along, off = track_progress(path, positions)
    end = path[-1]
    arrival = arrival_s([r["t_s"] for r in rows], positions, along, path)
    events = planner.events if planner is not None else []
    spans = detour_spans(events)
    outside = [d for r, d in zip(rows, off)
               if not any(a <= r.get("ref_t_s", -math.inf) < b for a, b in spans)]
    stop = next((e for e in reversed(events) if e.kind == "stop"), None)
    safe_stop = None
    if planner is not None and planner.stopped and stop is not None:
        safe_stop = dict(reason=planner.stopped, t_s=round(row_at(rows, stop.t_s)["t_s"], 3),
                         x_m=round(stop.detail["x_m"], 3), y_m=round(stop.detail["y_m"], 3))
    length = sum(math.dist(a, b) for a, b in zip(path, path[1:]))
    return dict(
        source=source, arrived=arrival is not None, arrival_s=arrival,
        end_error_cm=round(100 * math.dist(positions[-1], end), 2), stopped_by=record.stopped_by,
        collisions=emulator.collisions if emulator is not None else None,
        # Every physics step's, as the contacts are counted (the samples' may miss a touch between them).
        # None where there is nothing to touch (open floor) or no emulator to know it.
        min_clearance_cm=round(100 * emulator.min_clearance_m, 2)
        if emulator is not None and math.isfinite(emulator.min_clearance_m) else None,
        avoidance=planner is not None,
        detours=_detours(rows, events, off),
        safe_stop=safe_stop,
        followed_within_2cm_fraction=round(sum(d <= FOLLOWED_WITHIN_M for d in outside) / len(outside), 4)
        if outside else None,
        track_followed_m=round(along[-1], 3), track_length_m=round(length, 3),
    )
