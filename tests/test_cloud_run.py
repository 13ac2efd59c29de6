"""`kiwi run --cloud`: route on the cloud's roadmap with sonar avoidance and reports; cloud dead, or killed mid-run."""
import json
import subprocess
import sys
import time
import tomllib

import httpx
import pytest

from host.cloud.service.devserver import ROOT, ServiceProcess, free_port
from host.world.load import scenario_path


def kiwi(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def run_json(*args):
    result = kiwi("run", "--speed", "0.5", "--json", *args)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def service():
    with ServiceProcess() as s:
        yield s


def test_the_robot_uploads_its_map_and_follows_the_cloud_route(service):
    out = run_json("--port", "emu://two_obstacles", "--cloud", service.url, "--no-pace")
    cloud = out["cloud"]
    assert cloud["map_source"] == "uploaded" and cloud["route_source"].startswith("cloud roadmap")
    assert cloud["plan_waypoints"] > 2 and cloud["route_length_m"] > 4.05  # around the two obstacles
    assert out["collisions"] == 0 and out["arrival_s"] is not None and out["final_error_cm"] < 3
    # Echoes of the obstacles the map knows are not news: no detour, nothing reported.
    assert cloud["known_echoes"] > 10 and cloud["detours"] == 0 and cloud["reported_points"] == 0
    assert cloud["loop"]["skipped_samples"] == 0 and cloud["loop"]["controller_step_us"]["median"] < 2000
    again = run_json("--port", "emu://two_obstacles", "--cloud", service.url, "--no-pace")
    assert again["cloud"]["map_source"] == "service"


def test_unknown_obstacles_are_avoided_and_reported(service):
    world = tomllib.loads(scenario_path("two_obstacles").read_text())
    blind = {k: v for k, v in world.items() if k != "circle"}  # the map does not know the obstacles
    assert httpx.put(f"{service.url}/v1/maps/blind", json={"world": blind}).status_code == 201
    service.wait_roadmap("blind")
    out = run_json("--port", "emu://two_obstacles", "--cloud", service.url, "--map", "blind", "--no-pace")
    cloud = out["cloud"]
    assert cloud["plan_waypoints"] == 2  # the straight line: the roadmap sees nothing in the way
    assert cloud["detours"] == 2 and out["collisions"] == 0 and out["arrival_s"] is not None
    assert cloud["reported_points"] > 5 and cloud["client"]["reports_sent"] == cloud["reported_points"]
    info = httpx.get(f"{service.url}/v1/maps/blind").json()
    assert info["reported_obstacles"] > 0 and info["map_version"] > 1
    near = [c for c in info["world"]["circle"] if abs(c["x_m"] - 1.5) < 0.4 or abs(c["x_m"] - 3.0) < 0.4]
    assert len(near) == len(info["world"]["circle"])  # every merged echo lies at one of the two obstacles


def test_a_wall_the_map_lacks_is_found_and_the_route_repaired_through_the_gap(service):
    world = tomllib.loads(scenario_path("wall_gap").read_text())
    blind = {k: v for k, v in world.items() if k != "wall"}  # the map does not know the dividing wall
    assert httpx.put(f"{service.url}/v1/maps/wall_blind", json={"world": blind}).status_code == 201
    service.wait_roadmap("wall_blind")
    out = run_json("--port", "emu://wall_gap", "--cloud", service.url, "--map", "wall_blind", "--no-pace")
    cloud = out["cloud"]
    assert cloud["plan_waypoints"] == 2  # straight at the wall: the roadmap sees nothing in the way
    # The detour alone cannot pass a wall: it stops, the route is repaired around what was
    # reported, and the robot arrives through the gap beyond the wall's end (y < 1.3 m).
    assert cloud["repairs"] >= 1 and cloud["stopped"] is None, cloud["stopped"]
    assert out["collisions"] == 0 and out["min_clearance_cm"] >= 5 and out["arrival_s"] is not None
    assert out["final_error_cm"] < 3
    info = httpx.get(f"{service.url}/v1/maps/wall_blind").json()
    assert info["reported_obstacles"] > 0
    on_wall = [c for c in info["world"]["circle"] if abs(c["x_m"] - 3.0) < 0.2 and c["y_m"] > 1.2]
    assert len(on_wall) >= 0.8 * len(info["world"]["circle"])  # what it told the cloud is the wall


def test_a_stop_stands_when_no_repaired_route_exists(service, tmp_path):
    world = tomllib.loads(scenario_path("wall_gap").read_text())
    blind = {k: v for k, v in world.items() if k != "wall"}
    assert httpx.put(f"{service.url}/v1/maps/sealed_blind", json={"world": blind}).status_code == 201
    service.wait_roadmap("sealed_blind")
    sealed = tmp_path / "sealed.toml"  # the wall closes the gap: the goal is cut off
    sealed.write_text(scenario_path("wall_gap").read_text().replace("y1_m = 1.3", "y1_m = 0.0"))
    out = run_json("--port", f"emu://{sealed}", "--cloud", service.url, "--map", "sealed_blind", "--no-pace")
    assert out["collisions"] == 0 and out["arrival_s"] is None and out["min_clearance_cm"] >= 5
    assert "no repaired route" in out["cloud"]["stopped"], out["cloud"]["stopped"]


def test_with_the_cloud_dead_the_robot_takes_the_straight_line_and_avoids():
    """As asked for with --cloud-fallback (without it nothing is driven: tests/test_cloud_unreachable.py)."""
    dead = f"http://127.0.0.1:{free_port()}"
    out = run_json("--port", "emu://two_obstacles", "--cloud", dead, "--cloud-fallback", "--cloud-wait-s", "1",
                   "--no-pace")
    cloud = out["cloud"]
    assert cloud["map_source"].startswith("local world") and cloud["route_source"].startswith("fallback")
    assert cloud["detours"] == 2 and out["collisions"] == 0 and out["arrival_s"] is not None


def test_with_the_service_killed_mid_run_the_robot_finishes_its_last_plan():
    service = ServiceProcess("--inject-latency-ms", "50").start()
    try:
        proc = subprocess.Popen([sys.executable, "-m", "host.cli", "run", "--port", "emu://two_obstacles", "--cloud",
                                 service.url, "--trajectory", "line", "--speed", "0.5", "--json"], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # the run has its plan once the service saw the map uploaded
            if httpx.get(service.url + "/v1/health").json()["roadmaps_completed"]:
                break
            time.sleep(0.1)
        time.sleep(3.0)  # well into the paced run (~6 s of motion)
        service.kill()
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        service.kill()
    assert proc.returncode == 0, stderr
    out = json.loads(stdout)
    cloud = out["cloud"]
    assert cloud["route_source"].startswith("cloud roadmap") and cloud["goal"] == [2.0, 0.0]
    assert out["collisions"] == 0 and out["arrival_s"] is not None and out["final_error_cm"] < 3
    assert cloud["client"]["network"] > 0 or not cloud["client"]["state"] == "fresh"
    loop = cloud["loop"]
    assert loop["skipped_samples"] == 0 and 14.0 <= loop["period_ms"]["median"] <= 16.0


@pytest.mark.parametrize("args, words", [
    (["--port", "emu://empty", "--controller", "pid", "--adapt", "cloud"], "--adapt cloud needs --controller fapc"),
    (["--port", "emu://empty", "--map", "bad id!"], "map id 'bad id!'"),
    (["--port", "emu://empty", "--cloud-wait-s", "-1"], "--cloud-wait-s = -1 s must be within"),
])
def test_bad_cloud_options_are_one_line(args, words):
    result = kiwi("run", "--cloud", f"http://127.0.0.1:{free_port()}", *args)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], result.stderr



def test_on_the_cloud_route_in_a_room_the_pose_is_localized_against_its_walls(service):
    """The paper's track in a room, routed by the cloud, under the 3 % slip and a weak motor: with
    --room the run ends at its end, where odometry alone leaves it 12 cm short."""
    port = "emu://two_obstacles_lab?seed=1&slip_fraction=0.03&gain=0.6"
    localized = run_json("--port", port, "--cloud", service.url, "--room", "two_obstacles_lab", "--no-pace")
    alone = run_json("--port", port, "--cloud", service.url, "--no-pace")
    assert localized["collisions"] == alone["collisions"] == 0
    assert localized["localization"]["echoes_used"] > 100 and "localization" not in alone
    assert localized["final_error_cm"] < 3.0 < 8.0 < alone["final_error_cm"]
