"""The after-run summary the page shows: what stopped it, time, detours, rejoins, collisions, clearance, the loop."""
from __future__ import annotations

import math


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
