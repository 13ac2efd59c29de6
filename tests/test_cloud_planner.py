"""Robot-side queries on a roadmap: paths, quality against the optimum, pruning and repair, failures."""
import math

import numpy as np
import pytest

from host.cloud.robot.planner import RoadmapPlanner
from host.cloud.robot.shortcut import path_length_m, shortcut
from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import PlanningParams, build_roadmap
from host.cloud.study.maps import free_queries, random_world
from host.cloud.study.optimum import VisibilityGraph
from host.world.load import load_world, scenario_path

PARAMS = PlanningParams(kind="prm", node_count=1000, seed=0)


def _planner(world, params=PARAMS):
    obstacles = ObstacleSet.from_world(world)
    return RoadmapPlanner(build_roadmap(obstacles, params), obstacles), obstacles


def _clear(waypoints, obstacles, clearance):
    return bool(obstacles.segments_clear(waypoints[:-1], waypoints[1:], clearance - 1e-6).all())


@pytest.mark.parametrize("kind", ["prm", "prm_star", "lazy_prm"])
def test_paths_are_clear_and_within_ten_percent_of_the_optimum(kind):
    world = random_world(5)
    params = PlanningParams(kind=kind, node_count=1000, seed=1)
    planner, obstacles = _planner(world, params)
    optimum = VisibilityGraph(obstacles, params.clearance_m)
    queries = [((world.start.x_m, world.start.y_m), (world.goal.x_m, world.goal.y_m))]
    queries += free_queries(obstacles, params.clearance_m, 15, 2, min_length_m=4.0)
    ratios = []
    for start, goal in queries:
        result = planner.query(start, goal)
        assert result.ok, (start, goal, result.reason)
        assert np.allclose(result.waypoints[0], start) and np.allclose(result.waypoints[-1], goal)
        assert _clear(result.waypoints, obstacles, params.clearance_m)
        assert result.length_m <= result.raw_length_m + 1e-9
        ratios.append(result.length_m / optimum.length(start, goal))
    assert min(ratios) >= 1.0 - 1e-6  # the optimum is a lower bound
    assert np.mean(ratios) <= 1.05 and np.percentile(ratios, 90) <= 1.10


def test_a_reported_obstacle_prunes_edges_at_once_and_the_path_repairs_around_it():
    world = load_world(scenario_path("two_obstacles"))
    planner, obstacles = _planner(world, PlanningParams(node_count=600, seed=2))
    start, goal = (0.0, 0.0), (4.0, 0.0)
    before = planner.query(start, goal)
    assert before.ok
    # Something the map does not know, right on the current path.
    x, y = before.waypoints[len(before.waypoints) // 2]
    alive = planner.alive_edge_count
    removed = planner.block_circle(float(x), float(y), 0.3)
    assert removed > 0 and planner.alive_edge_count == alive - removed
    after = planner.query(start, goal)
    assert after.ok
    truth = obstacles.with_circles(np.array([[x, y, 0.3]]))
    assert _clear(after.waypoints, truth, planner.clearance_m)
    assert not _clear(before.waypoints, truth, planner.clearance_m)


def test_a_wall_segment_blocks_like_a_wall():
    world = random_world(6)
    planner, obstacles = _planner(world)
    removed = planner.block_segment(0.0, 5.0, 8.0, 5.0)
    assert removed > 0
    grid = np.array([(x, y) for x in np.arange(0.5, 3.0, 0.1) for y in np.arange(6.0, 9.5, 0.1)])
    goal = grid[np.argmax(obstacles.clearance(grid))]  # somewhere free above the wall
    result = planner.query((0.6, 0.6), goal)
    assert result.ok
    assert _clear(result.waypoints, obstacles.with_segments(np.array([[0.0, 5.0, 8.0, 5.0]])), planner.clearance_m)
    assert result.waypoints[:, 0].max() > 8.0  # around the wall's open end


def test_blocked_start_goal_and_unreachable_goal_are_reported():
    world = load_world(scenario_path("room"))
    planner, _ = _planner(world, PlanningParams(node_count=400))
    assert planner.query((2.0, 1.3), (5.2, 3.2)).reason == "start_blocked"   # inside a pillar
    assert planner.query((0.8, 0.8), (4.0, 2.6)).reason == "goal_blocked"    # on the table
    # Box the goal in: every edge near it goes.
    for angle in np.linspace(0, 2 * math.pi, 24, endpoint=False):
        planner.block_circle(5.2 + 0.6 * math.cos(angle), 3.2 + 0.6 * math.sin(angle), 0.12)
    result = planner.query((0.8, 0.8), (5.2, 3.2))
    assert not result.ok and result.reason == "no_path"


def test_a_start_inside_the_margin_may_still_leave():
    world = load_world(scenario_path("two_obstacles"))
    planner, obstacles = _planner(world, PlanningParams(node_count=600))
    start = (1.5 - 0.15 - 0.26, 0.0)  # 0.26 m from the obstacle: inside the 0.284 m clearance, not touching
    result = planner.query(start, (4.0, 0.0))
    assert result.ok


def test_shortcut_is_never_longer_and_stays_clear():
    world = random_world(7)
    obstacles = ObstacleSet.from_world(world)
    planner = RoadmapPlanner(build_roadmap(obstacles, PARAMS), obstacles)
    result = planner.query((0.6, 0.6), (9.4, 9.4), smooth=False)
    smoothed = shortcut(result.waypoints, obstacles, planner.clearance_m)
    assert path_length_m(smoothed) <= result.length_m + 1e-9
    assert len(smoothed) <= len(result.waypoints)
    assert _clear(smoothed, obstacles, planner.clearance_m)
