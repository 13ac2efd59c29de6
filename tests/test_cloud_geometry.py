"""The cloud's vectorised geometry against the emulator's World.clearance; roadmaps and the optimum."""
import math

import numpy as np
import pytest

from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import PlanningParams, build_roadmap, prm_star_neighbours
from host.cloud.study.maps import random_world
from host.cloud.study.optimum import VisibilityGraph, optimum_bounds
from host.world.load import load_world, scenario_path, world_from_dict

WORLDS = [load_world(scenario_path(n)) for n in ("room", "corridor", "two_obstacles")] + [random_world(3)]


@pytest.mark.parametrize("world", WORLDS, ids=lambda w: w.name)
def test_clearance_matches_the_emulators_world(world):
    rng = np.random.default_rng(0)
    b = world.bounds
    points = np.column_stack([rng.uniform(b.x_min_m, b.x_max_m, 400), rng.uniform(b.y_min_m, b.y_max_m, 400)])
    ours = ObstacleSet.from_world(world).clearance(points)
    theirs = np.array([world.clearance(x, y) for x, y in points])
    finite = np.isfinite(theirs)
    assert np.allclose(ours[finite], theirs[finite], atol=1e-9)
    assert (np.sign(ours) == np.sign(theirs)).all()


@pytest.mark.parametrize("world", WORLDS, ids=lambda w: w.name)
def test_swept_disc_test_agrees_with_dense_sampling(world):
    obstacles = ObstacleSet.from_world(world)
    rng = np.random.default_rng(1)
    b = world.bounds
    p = np.column_stack([rng.uniform(b.x_min_m, b.x_max_m, 300), rng.uniform(b.y_min_m, b.y_max_m, 300)])
    q = p + rng.normal(0, 1.0, p.shape)
    radius = 0.284
    clear = obstacles.segments_clear(p, q, radius)
    u = np.linspace(0, 1, 2001)[:, None, None]
    samples = (p + u * (q - p)).reshape(-1, 2)
    sampled_min = obstacles.clearance(samples).reshape(len(u), -1).min(axis=0)
    # Exact geometry: clear means no sample comes closer than the radius; blocked means one nearly does.
    assert (sampled_min[clear] > radius - 1e-9).all()
    assert (sampled_min[~clear] < radius + 0.01).all()
    assert clear.any() and (~clear).any()


@pytest.mark.parametrize("kind", ["prm", "prm_star", "lazy_prm"])
def test_roadmap_nodes_and_checked_edges_keep_the_clearance(kind):
    world = random_world(2)
    obstacles = ObstacleSet.from_world(world)
    params = PlanningParams(kind=kind, node_count=500, seed=4)
    roadmap = build_roadmap(obstacles, params)
    assert len(roadmap.nodes) == 500 and roadmap.nodes.dtype == np.float32
    assert (obstacles.clearance(roadmap.nodes.astype(float)) >= params.clearance_m - 1e-6).all()
    a, b = roadmap.nodes[roadmap.edges[:, 0]].astype(float), roadmap.nodes[roadmap.edges[:, 1]].astype(float)
    clear = obstacles.segments_clear(a, b, params.clearance_m - 1e-5)
    assert clear.all() == (kind != "lazy_prm")
    assert roadmap.edges_checked == (kind != "lazy_prm")
    assert (roadmap.edges[:, 0] < roadmap.edges[:, 1]).all()
    again = build_roadmap(obstacles, params)
    assert np.array_equal(again.nodes, roadmap.nodes) and np.array_equal(again.edges, roadmap.edges)


def test_prm_star_uses_the_asymptotically_optimal_neighbour_count():
    assert prm_star_neighbours(1000) == math.ceil(math.e * 1.5 * math.log(1000)) == 29
    world = random_world(2)
    roadmap = build_roadmap(ObstacleSet.from_world(world), PlanningParams(kind="prm_star", node_count=1000))
    assert roadmap.stats["k"] == 29


def test_optimum_brackets_the_analytic_length_around_one_disc():
    world = world_from_dict({"name": "disc", "description": "one disc", "start": {"x_m": -3.0, "y_m": 0.0},
                             "bounds": {"x_min_m": -5, "x_max_m": 5, "y_min_m": -5, "y_max_m": 5},
                             "circle": [{"x_m": 0.0, "y_m": 0.0, "radius_m": 0.7}]})
    r, d = 1.0, 3.0  # inflated radius 0.7 + 0.3, distance of start and goal from the centre
    analytic = 2 * math.sqrt(d * d - r * r) + r * (math.pi - 2 * math.acos(r / d))
    [(lower, upper)] = optimum_bounds(ObstacleSet.from_world(world), 0.3, [((-3.0, 0.0), (3.0, 0.0))])
    assert lower <= analytic <= upper
    assert upper - lower < 0.005 * analytic


def test_optimum_is_a_clear_path_and_straight_when_nothing_is_in_the_way():
    world = random_world(1)
    obstacles = ObstacleSet.from_world(world)
    graph = VisibilityGraph(obstacles, 0.284, outer=True)  # outer pieces contain the truth: the path is clear
    length, path = graph.path((world.start.x_m, world.start.y_m), (world.goal.x_m, world.goal.y_m))
    assert math.isfinite(length) and len(path) > 2
    assert obstacles.segments_clear(path[:-1], path[1:], 0.284 - 1e-6).all()
    # Segments that clear every obstacle by more than the robot's 0.284 m, by the emulator's own
    # World.clearance sampled along them (not the graph's geometry): the graph's answer is their
    # straight length; those that come nearer are not.
    def least_clearance(a, b):
        return min(world.clearance(*(np.add(a, f * np.subtract(b, a)))) for f in np.linspace(0.0, 1.0, 101))

    rng = np.random.default_rng(2)
    segments = [(tuple(p), tuple(p + (0.0, 0.5))) for p in rng.uniform(0.5, 9.0, (400, 2))]
    free = [seg for seg in segments if least_clearance(*seg) > 0.284 + 0.01][:20]
    assert len(free) == 20
    for a, b in free:
        assert graph.length(a, b) == pytest.approx(0.5, abs=1e-9)
    near = [seg for seg in segments if least_clearance(*seg) < 0.284 - 0.01][:20]
    assert len(near) == 20 and all(graph.length(a, b) > 0.5 + 1e-6 for a, b in near)
