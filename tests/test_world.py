"""Emulator worlds: the scenario files load, bad files fail with one line, and clearance is right."""
import math

import pytest

from host.world.load import (SCENARIO_DIR, WorldError, load_world, scenario_names, scenario_path,
                              world_from_dict)


def _world(**extra):
    data = {"name": "t", "description": "test world", "start": {"x_m": 0.0, "y_m": 0.0}}
    data.update(extra)
    return world_from_dict(data, "t.toml")


def _error(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(WorldError) as info:
        load_world(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    return message[len(f"{path}: "):]


HEAD = 'name = "bad"\ndescription = "d"\n[start]\nx_m = 0.0\ny_m = 0.0\n'


def test_every_scenario_loads():
    assert set(scenario_names()) >= {"empty", "two_obstacles", "room", "corridor"}
    for name in scenario_names():
        world = load_world(scenario_path(name))
        assert world.name == name
        assert world.source == f"scenarios/{name}.toml"
        assert world.clearance(world.start.x_m, world.start.y_m) > 0.234


def test_two_obstacles_is_the_papers_fig8_setup():
    world = load_world(scenario_path("two_obstacles"))
    assert "Fig. 8" in world.description
    assert (world.track.from_m, world.track.to_m) == ((0.0, 0.0), (4.0, 0.0))
    assert [(c.x_m, c.y_m, c.radius_m) for c in world.circles] == [(1.5, 0.0, 0.15), (3.0, 0.0, 0.15)]
    assert (world.start.x_m, world.start.y_m, world.start.heading_deg) == (0.0, 0.0, 0.0)
    assert (world.goal.x_m, world.goal.y_m) == (4.0, 0.0)
    assert world.segments == ()


def test_scenario_geometry_is_flattened():
    room = load_world(scenario_path("room"))
    assert len(room.segments) == 4 + 4  # the table's edges and the four walls at the bounds
    assert len(room.circles) == 2
    corridor = load_world(scenario_path("corridor"))
    assert len(corridor.segments) == 2 + 4
    assert corridor.polygons[0].points[0] == (3.8, 0.2)  # written clockwise, stored counter-clockwise
    assert load_world(scenario_path("empty")).clearance(5.0, 5.0) == math.inf


def test_scenario_path_resolves_bare_names_and_refuses_unknown_ones():
    assert scenario_path("two_obstacles") == SCENARIO_DIR / "two_obstacles.toml"
    assert str(scenario_path("some/where.toml")) == "some/where.toml"
    with pytest.raises(WorldError, match=r"^scenarios/nope\.toml: no such scenario \(known: .*corridor"):
        scenario_path("nope")


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(WorldError, match=r"nothing\.toml: no such file$"):
        load_world(tmp_path / "nothing.toml")
    assert _error(tmp_path, "name = \n").startswith("not valid TOML: ")


@pytest.mark.parametrize("body, expected", [
    ("[[circle]]\nx_m = 1.0\ny_m = 0.0\nradius_m = 0.1\n" * 2
     + "[[circle]]\nx_m = 1.0\ny_m = 0.0\nradius_m = -0.1\n", "circle[2].radius_m = -0.1 must be > 0"),
    ("[[circle]]\nx_m = nan\ny_m = 0.0\nradius_m = 0.1\n", "circle[0].x_m = nan must be finite"),
    ("[[circle]]\nx_m = inf\ny_m = 0.0\nradius_m = 0.1\n", "circle[0].x_m = inf must be finite"),
    ("[[circle]]\nx_m = true\ny_m = 0.0\nradius_m = 0.1\n", "circle[0].x_m = True must be a number"),
    ("[[circle]]\nx_m = \"1\"\ny_m = 0.0\nradius_m = 0.1\n", 'circle[0].x_m = "1" must be a number'),
    ("[[circle]]\nx_m = 1.0\ny_m = 0.0\n", "circle[0].radius_m is missing"),
    ("[[circle]]\nx_m = 1.0\ny_m = 0.0\nradius_m = 0.1\ncolour = 1\n",
     "circle[0].colour is not a known key (known: radius_m, x_m, y_m)"),
    ("[[polygon]]\npoints = [[0.0, 1.0], [1.0, 1.0]]\n", "polygon[0].points has 2 points, needs at least 3"),
    ("[[polygon]]\npoints = [[0, 0], [2, 2], [2, 0], [0, 1]]\n",
     "polygon[0].points: edges 0 and 2 meet; the polygon must be simple"),
    ("[[polygon]]\npoints = [[1, 1], [2, 2], [3, 3]]\n", "polygon[0].points enclose no area"),
    ("[[polygon]]\npoints = [[1, 1], [2, 1], [2, \"x\"]]\n", 'polygon[0].points[2][1] = "x" must be a number'),
    ("[[wall]]\nx1_m = 1.0\ny1_m = 1.0\nx2_m = 1.0\ny2_m = 1.0\n", "wall[0]: its two ends are the same point"),
    ("[track]\nfrom = [0.0, 0.0]\nto = [0.0]\n", "track.to = [0.0] must be a point [x, y]"),
    ("[bounds]\nx_min_m = 1.0\nx_max_m = 0.0\ny_min_m = 0.0\ny_max_m = 1.0\n",
     "bounds.x_max_m = 0.0 must be > x_min_m = 1.0"),
    ("[bounds]\nx_min_m = 1.0\nx_max_m = 2.0\ny_min_m = -1.0\ny_max_m = 1.0\n",
     "start = (0.0, 0.0) is outside the bounds"),
    ("[[circle]]\nx_m = 0.1\ny_m = 0.0\nradius_m = 0.5\n", "start = (0.0, 0.0) is inside an obstacle"),
    ("colour = 3\n", "colour is not a known key (known: bounds, circle, description, goal, name, "
                     "polygon, start, track, wall)"),
])
def test_bad_world_names_the_key(tmp_path, body, expected):
    # Top-level keys go before [start]; tables and arrays of tables after it.
    text = body + HEAD if not body.startswith("[") else HEAD + body
    assert _error(tmp_path, text) == expected


def test_missing_required_top_level_keys():
    with pytest.raises(WorldError, match=r"^x\.toml: start is missing$"):
        world_from_dict({"name": "a", "description": "b"}, "x.toml")
    with pytest.raises(WorldError, match=r"^x\.toml: name = \"\" must be a non-empty string$"):
        world_from_dict({"name": "", "description": "b", "start": {"x_m": 0, "y_m": 0}}, "x.toml")
    with pytest.raises(WorldError, match=r"^x\.toml: circle must be an array of tables"):
        world_from_dict({"name": "a", "description": "b", "start": {"x_m": 0, "y_m": 0}, "circle": 3}, "x.toml")


def test_clearance_of_a_circle():
    world = _world(circle=[{"x_m": 2.0, "y_m": 0.0, "radius_m": 0.5}])
    assert world.clearance(0.0, 0.0) == pytest.approx(1.5)
    assert world.clearance(2.0, 0.25) == pytest.approx(-0.25)
    assert world.clearance(2.0, 3.5) == pytest.approx(3.0)


def test_clearance_of_a_polygon_inside_and_out():
    square = [[1.0, 1.0], [1.0, 3.0], [3.0, 3.0], [3.0, 1.0]]  # clockwise
    world = _world(polygon=[{"points": square}])
    assert world.clearance(0.0, 2.0) == pytest.approx(1.0)
    assert world.clearance(0.0, 0.0) == pytest.approx(math.sqrt(2.0))  # nearest is the corner
    assert world.clearance(2.0, 2.5) == pytest.approx(-0.5)
    assert world.clearance(1.0, 2.0) == pytest.approx(0.0)


def test_clearance_of_a_wall_and_of_bound_walls():
    world = _world(wall=[{"x1_m": 1.0, "y1_m": -1.0, "x2_m": 1.0, "y2_m": 1.0}])
    assert world.clearance(0.0, 0.0) == pytest.approx(1.0)
    assert world.clearance(1.0, 3.0) == pytest.approx(2.0)
    assert world.clearance(1.0, 0.0) == 0.0
    boxed = _world(bounds={"x_min_m": -1.0, "x_max_m": 4.0, "y_min_m": -2.0, "y_max_m": 2.0,
                           "walls_at_bounds": True})
    assert len(boxed.segments) == 4
    assert boxed.clearance(0.0, 0.0) == pytest.approx(1.0)
    assert boxed.clearance(7.0, 6.0) == pytest.approx(-5.0)
    open_floor = _world(bounds={"x_min_m": -1.0, "x_max_m": 4.0, "y_min_m": -2.0, "y_max_m": 2.0})
    assert open_floor.segments == () and open_floor.clearance(0.0, 0.0) == math.inf


def test_clearance_takes_the_nearest_obstacle():
    world = load_world(scenario_path("room"))
    assert world.clearance(2.0, 1.0) == pytest.approx(0.15)  # pillar at (2.0, 1.3), r 0.15
    assert world.clearance(4.0, 2.6) == pytest.approx(-0.4)  # inside the table
    assert world.clearance(0.3, 2.0) == pytest.approx(0.3)   # the west wall
