"""A drawn stroke beyond the robot's or the world's reach is refused in one line, before anything is resampled."""
import json
import resource
import subprocess
import sys
import time
import tracemalloc

import pytest

from host.planner.drawn import load_drawn
from host.planner.trajectory import TrajectoryError
from host.robot import load_robot
from host.world.load import load_world, scenario_path

ROBOT = load_robot()
MEMORY_CAP_BYTES = 2 << 30  # a run away resampling hits this within seconds instead of the machine's memory


def _capped():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP_BYTES, MEMORY_CAP_BYTES))


def _json(tmp_path, points, **extra):
    path = tmp_path / "stroke.json"
    path.write_text(json.dumps({"points": points, **extra}))
    return path


def _csv(tmp_path, rows):
    path = tmp_path / "stroke.csv"
    path.write_text("x_m,y_m\n" + "".join(f"{x!r},{y!r}\n" for x, y in rows))
    return path


CASES = {
    "a 1e300 coordinate": lambda p: _json(p, [[0, 0], [1e300, 0], [0, 1e300]]),
    "points thousands of km apart": lambda p: _csv(p, [(0.0, 0.0), (5e6, 0.0), (5e6, 5e6)]),
    "a step that overflows to inf": lambda p: _json(p, [[-1e308, 0], [1e308, 0], [0, 0]]),
    "pixels at a huge scale": lambda p: _json(p, [[0, 0], [1e10, 0], [0, 1e10]], units="px", scale_m_per_px=1e300),
}


@pytest.mark.parametrize("case", CASES)
def test_kiwi_run_refuses_a_stroke_beyond_reach_at_once_in_one_line(tmp_path, case):
    path = CASES[case](tmp_path)
    start = time.monotonic()
    result = subprocess.run([sys.executable, "-m", "host.cli", "run", "--port", "emu://empty", "--trajectory",
                             str(path)], capture_output=True, text=True, timeout=60, preexec_fn=_capped)
    assert time.monotonic() - start < 30  # generous: the refusal itself takes milliseconds
    assert result.returncode == 2 and "Traceback" not in result.stderr + result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "beyond" in lines[0] and path.name in lines[0], result.stderr


def test_the_refusal_allocates_nothing_to_speak_of(tmp_path):
    path = CASES["points thousands of km apart"](tmp_path)
    tracemalloc.start()
    try:
        with pytest.raises(TrajectoryError, match="the robot's reach"):
            load_drawn(path, ROBOT)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20  # resampling 10,000 km every 2 cm would take hundreds of MB


def test_the_bound_is_the_robot_descriptions(tmp_path):
    limit = ROBOT.limits.max_track_length_m
    just_over = _csv(tmp_path, [(0.0, 0.0), (limit / 2, 0.0), (0.0, 0.0), (0.02, 0.0)])
    with pytest.raises(TrajectoryError, match=f"limits.max_track_length_m = {limit:g} m"):
        load_drawn(just_over, ROBOT)


def test_in_a_world_with_bounds_the_worlds_size_is_the_reach(tmp_path):
    world = load_world(scenario_path("empty"))  # 10 m x 10 m
    wide = _csv(tmp_path, [(0.0, 0.0), (8.0, 0.0), (16.0, 0.5)])
    with pytest.raises(TrajectoryError, match="beyond the world empty"):
        load_drawn(wide, ROBOT, world=world)
    assert load_drawn(wide, ROBOT).length_m > 16.0  # without a world, 16 m is within the robot's reach
    result = subprocess.run([sys.executable, "-m", "host.cli", "run", "--port", "emu://empty", "--trajectory",
                             str(wide)], capture_output=True, text=True, timeout=60, preexec_fn=_capped)
    assert result.returncode == 2 and "beyond the world empty" in result.stderr and "Traceback" not in result.stderr


def test_a_stroke_of_the_worlds_size_still_loads(tmp_path):
    world = load_world(scenario_path("empty"))
    inside = _csv(tmp_path, [(0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (0.0, 6.0)])
    assert load_drawn(inside, ROBOT, world=world).length_m == pytest.approx(18.0, abs=0.5)
