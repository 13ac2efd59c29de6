"""`kiwi run` and `kiwi demo` avoid on every trajectory and report the truth: contacts, clearance, detours, arrival."""
import json
import math
import subprocess
import sys

import pytest

WORLD = """name = "one_obstacle"
description = "one obstacle of radius 0.12 m on the x axis, 1.2 m from the start"
[start]
x_m = 0.0
y_m = 0.0
heading_deg = 0.0
[track]
from = [0.0, 0.0]
to = [2.0, 0.0]
[[circle]]
x_m = 1.2
y_m = 0.0
radius_m = 0.12
"""


def kiwi(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A world with an obstacle on the first 2 m of the x axis, and a drawn curve (2.24 m) through it."""
    d = tmp_path_factory.mktemp("truth")
    (d / "one.toml").write_text(WORLD)
    (d / "curve.csv").write_text("x_m,y_m\n" + "".join(
        f"{0.05 * i:.3f},{0.2 * math.sin(math.pi * 0.05 * i / 2.2):.4f}\n" for i in range(45)))
    return d


@pytest.fixture(scope="module", params=["line", "curve.csv"])
def avoided(request, files):
    trajectory = request.param if request.param == "line" else str(files / request.param)
    result = kiwi("run", "--port", f"emu://{files / 'one.toml'}?seed=1", "--trajectory", trajectory, "--json")
    return result, strict_json(result.stdout)


def strict_json(text):
    """JSON as the standard has it: no NaN or Infinity."""
    def refuse(name):
        raise ValueError(f"{name} in the JSON")
    return json.loads(text, parse_constant=refuse)


def test_run_avoids_by_default_on_a_built_in_and_a_drawn_track(avoided):
    result, out = avoided
    assert result.returncode == 0, result.stderr
    assert out["avoidance"] is True and out["source"] == "ground truth"
    assert out["collisions"] == 0 and out["min_clearance_cm"] > 5.0
    assert len(out["detours"]) == 1 and out["safe_stop"] is None
    assert out["arrived"] and out["end_error_cm"] <= 3.0


def test_the_json_carries_the_truth_and_it_agrees_with_itself(avoided):
    _, out = avoided
    for key in ("collisions", "min_clearance_cm", "detours", "safe_stop", "arrived", "arrival_s", "end_error_cm",
                "followed_within_2cm_fraction", "track_followed_m", "track_length_m", "stopped_by"):
        assert key in out, key
    assert (out["collisions"] > 0) == (out["min_clearance_cm"] < 0)
    assert out["arrived"] == (out["arrival_s"] is not None) and (out["end_error_cm"] <= 3.0) == out["arrived"]
    assert out["final_error_cm"] == out["end_error_cm"] and out["time_s"] == out["arrival_s"]
    detour = out["detours"][0]
    assert {"t_s", "obstacle_xyr_m", "side", "lateral_offset_m", "rejoin"} <= set(detour)
    assert detour["t_s"] < detour["rejoin"]["t_s"] < out["arrival_s"] and 0 <= detour["rejoin"]["error_cm"] < 5
    assert 0.9 <= out["followed_within_2cm_fraction"] <= 1.0
    assert abs(out["track_followed_m"] - out["track_length_m"]) < 0.03


def test_the_track_through_a_mapped_obstacle_is_warned_of_before_the_run(avoided):
    result, _ = avoided
    warning = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1
    assert "the circle of radius 0.12 m at (1.20, 0.00) m" in warning[0] and "along the track" in warning[0]
    assert "the sonars will detour" in warning[0]


def test_no_avoid_says_so_drives_into_the_obstacle_and_says_so_last(files):
    result = kiwi("run", "--port", f"emu://{files / 'one.toml'}?seed=1", "--no-avoid")
    assert result.returncode == 3, result.stderr
    assert "kiwi run: avoidance off (--no-avoid)" in result.stderr.splitlines()[0]
    assert "without avoidance the robot will hit it" in result.stderr
    lines = result.stdout.strip().splitlines()
    assert "avoidance: off" in result.stdout
    assert lines[-1].startswith("kiwi run: the robot touched an obstacle 1 time(s)")
    assert "(ground truth)" in lines[-1]


def test_no_avoid_with_json_keeps_stdout_one_object_and_the_contact_last_on_stderr(files):
    result = kiwi("run", "--port", f"emu://{files / 'one.toml'}?seed=1", "--no-avoid", "--json")
    assert result.returncode == 3
    out = json.loads(result.stdout)
    assert out["avoidance"] is False and out["detours"] == [] and out["collisions"] == 1
    assert out["min_clearance_cm"] < -20  # the robot's centre passed 2 cm from the obstacle's centre
    assert result.stderr.strip().splitlines()[-1].startswith("kiwi run: the robot touched an obstacle")


def test_a_clear_track_gets_no_warning():
    result = kiwi("run", "--port", "emu://two_obstacles?seed=1", "--trajectory", "ellipse", "--speed", "0.5",
                  "--json")
    assert "warning" not in result.stderr, result.stderr
    out = strict_json(result.stdout)
    # The closed track ends where it starts: an arrival is only counted after going round it.
    assert out["arrived"] and out["arrival_s"] > 5.0 and out["collisions"] == 0


def test_demo_runs_any_world_and_trajectory(files, tmp_path):
    result = kiwi("demo", "--world", str(files / "one.toml"), "--trajectory", str(files / "curve.csv"),
                  "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("curve in one_obstacle, fapc with avoidance, nominal:")
    report = json.loads((tmp_path / "demo.json").read_text())["result"]
    assert report["world"] == "one_obstacle" and report["trajectory"] == "curve"
    assert report["collisions"] == 0 and report["arrived"] and report["detours"] == 1
    assert report["report"]["arrived"] and len(report["rejoin_error_cm"]) == 1
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_takes_the_worlds_track_by_default(files, tmp_path):
    result = kiwi("demo", "--world", str(files / "one.toml"), "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "demo.json").read_text())["result"]
    assert report["trajectory"] == "line" and report["report"]["track_length_m"] == pytest.approx(2.0)
    assert report["collisions"] == 0 and report["arrived"]


def test_eval_starts_at_the_first_seed(tmp_path):
    result = kiwi("eval", "--first-seed", "7", "--seeds", "2", "--scenarios", "line", "--controllers", "pid",
                  "--disturbances", "none", "--world", "empty", "--jobs", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "mean of seeds 7-8" in result.stdout
    seeds = [r["seed"] for r in json.loads((tmp_path / "eval.json").read_text())["results"]]
    assert sorted(seeds) == [7, 8]


def test_the_cloud_trajectory_route_avoids_too(files):
    """--cloud with --route trajectory follows the track as without a cloud, sonar avoidance included
    (the cloud here is dead: nothing of this route waits on it)."""
    result = kiwi("run", "--port", f"emu://{files / 'one.toml'}?seed=1", "--cloud", "http://127.0.0.1:9",
                  "--route", "trajectory", "--no-pace", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["cloud"]["route"] == "trajectory" and out["cloud"]["detours"] == 1
    assert out["avoidance"] and out["collisions"] == 0 and out["arrived"]
