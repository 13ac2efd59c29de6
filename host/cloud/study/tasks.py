"""One study case (map, kind, size, seed) measured end to end; runs on a Dask worker."""
from __future__ import annotations

import gzip
import math
import time

import numpy as np

from host.cloud.robot.planner import RoadmapPlanner
from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import PlanningParams, build_roadmap
from host.cloud.shared.wire import decode_roadmap, encode_roadmap
from host.cloud.study.cases import MapCase
from host.world.load import world_from_dict


def _valid(waypoints: np.ndarray, obstacles: ObstacleSet, clearance_m: float) -> bool:
    """The path keeps the clearance from everything in the (changed) world (1 mm of rounding allowed)."""
    return bool(obstacles.segments_clear(waypoints[:-1], waypoints[1:], clearance_m - 1e-3).all())


def run_case(case: MapCase, kind: str, node_count: int, seed: int, params: dict) -> dict:
    planning = PlanningParams(kind=kind, node_count=node_count, seed=seed, **params)
    world = world_from_dict(case.world, case.name)
    obstacles = ObstacleSet.from_world(world)
    roadmap = build_roadmap(obstacles, planning)
    payload = encode_roadmap(roadmap, "study", 1, 1, case.world)
    # The robot plans on what it received, so the study decodes the message as the client does.
    received = decode_roadmap(payload, "study").roadmap
    query_ms, ratios, raw_ratios, solved, solvable = [], [], [], 0, 0
    repair_ms, changed_ratios, repaired, changeable = [], [], 0, 0
    for q in case.queries:
        planner = RoadmapPlanner(received, obstacles)
        result = planner.query(q.start, q.goal)
        query_ms.append(result.query_s * 1e3)
        if math.isfinite(q.optimum_m):
            solvable += 1
            if result.ok and _valid(result.waypoints, obstacles, planning.clearance_m):
                solved += 1
                ratios.append(result.length_m / q.optimum_m)
                raw_ratios.append(result.raw_length_m / q.optimum_m)
        if not q.added or not math.isfinite(q.changed_optimum_m):
            continue
        changeable += 1
        t0 = time.perf_counter()
        for x, y, r in q.added:  # the sonars find them; the robot prunes its roadmap and re-queries
            planner.block_circle(x, y, r)
        repair = planner.query(q.start, q.goal)
        repair_ms.append((time.perf_counter() - t0) * 1e3)
        truth = obstacles.with_circles(np.array(q.added))
        if repair.ok and _valid(repair.waypoints, truth, planning.clearance_m):
            repaired += 1
            changed_ratios.append(repair.length_m / q.changed_optimum_m)

    def stat(values, fn):
        return float(fn(values)) if values else math.nan

    return {
        "map": case.name, "kind": kind, "nodes": node_count, "seed": seed,
        "nodes_built": int(len(roadmap.nodes)), "edges": int(len(roadmap.edges)),
        "precompute_s": roadmap.build_s, "bytes": len(payload), "gzip_bytes": len(gzip.compress(payload, 6)),
        "query_ms_median": stat(query_ms, np.median), "query_ms_p95": stat(query_ms, lambda v: np.percentile(v, 95)),
        "query_ms_max": stat(query_ms, np.max),
        "ratio_mean": stat(ratios, np.mean), "ratio_max": stat(ratios, np.max), "raw_ratio_mean": stat(raw_ratios, np.mean),
        "success": solved / solvable if solvable else math.nan,
        "changed_success": repaired / changeable if changeable else math.nan,
        "changed_ratio_mean": stat(changed_ratios, np.mean), "repair_ms_median": stat(repair_ms, np.median),
    }
