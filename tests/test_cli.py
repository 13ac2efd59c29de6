"""The kiwi CLI on bad input: one clear line on stderr, a non-zero exit, never a traceback."""
import json
import subprocess
import sys

import pytest


def kiwi(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("args, expect", [
    (["drive", "--port", "/dev/does-not-exist", "--vx", "0.1", "--for", "1"], "cannot open port /dev/does-not-exist"),
    (["info", "--port", "loop://", "--timeout", "0.05"], "no answer from loop://"),
    (["info", "--port", "emu://no-such-world"], "no-such-world"),
    (["drive", "--port", "emu://empty", "--vx", "abc", "--for", "1"], "invalid float value: 'abc'"),
    (["drive", "--port", "emu://empty", "--vx", "0.1", "--for", "-1"], "duration = -1 s must be within"),
    (["drive", "--port", "emu://empty", "--vx", "nan", "--for", "1"], "vx = nan must be within"),
    (["drive", "--port", "emu://empty", "--legs", "1,2,3"], "not four numbers"),
    (["drive", "--port", "emu://empty", "--vx", "0.1", "--for", "1", "--plot", "x.txt"], "must end in .png"),
    (["drive", "--port", "emu://empty", "--vx", "0.1", "--for", "1", "--log", "x.txt"], "must end in .jsonl or .csv"),
    (["drive", "--port", "emu://empty?bogus=1", "--vx", "0.1", "--for", "1"], "unknown emu:// option 'bogus'"),
    (["wheels", "--vx", "inf"], "--vx must be a finite number"),
    (["wheels", "--robot", "/nonexistent/robot.toml"], "robot.toml"),
    (["emulate", "--world", "/nonexistent/world.toml", "--for", "0.1"], "world.toml"),
    (["emulate", "--loss", "2", "--for", "0.1"], "--loss = 2 must be within"),
    (["teleport"], "invalid choice: 'teleport'"),
    (["run", "--port", "emu://lab", "--room", "no-such-room"], "--room no-such-room: scenarios/no-such-room.toml"),
    (["run", "--port", "emu://lab", "--room", "empty"], "has no walls or fixtures to range against"),
    (["run", "--port", "emu://lab", "--room", "no-such-room", "--cloud", "http://127.0.0.1:9"], "--room no-such-room"),
    (["eval", "--world", "no-such-room"], "--world no-such-room"),
    (["eval", "--first-seed", "0"], "--first-seed 0 must be within 1-"),
    (["eval", "--first-seed", "2147483647", "--seeds", "3"], "--first-seed 2147483647 must be within 1-2147483645"),
    (["run", "--port", "emu://empty", "--cloud", "http://127.0.0.1:9", "--no-avoid"],
     "--no-avoid: the cloud's roadmap route always avoids"),
    (["run", "--port", "emu://two_obstacles", "--trajectory", "no-such.csv", "--no-avoid"],
     "no-such.csv: no such trajectory file"),
    (["demo", "--world", "no-such-world"], "--world no-such-world"),
    (["demo", "--world", "empty"], "has no [track]; give --trajectory"),
    (["demo", "--world", "empty", "--room"], "--room: scenarios/empty.toml has no walls"),
    (["demo", "--trajectory", "no-such.csv"], "no-such.csv: no such trajectory file"),
    (["demo", "--speed", "5"], "--speed = 5 m/s must be within"),
])
def test_bad_input_is_one_line_and_a_nonzero_exit(args, expect):
    result = kiwi(*args)
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert expect in lines[0]


def test_a_bad_robot_file_names_the_key(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_text((__import__("pathlib").Path(__file__).parents[1] / "config" / "robot.toml").read_text()
                   .replace("mass_kg = 12.0", "mass_kg = -3.0"))
    result = kiwi("wheels", "--vx", "0.1", "--robot", str(bad))
    assert result.returncode == 2 and "body.mass_kg" in result.stderr and "Traceback" not in result.stderr


def test_drive_in_lockstep_writes_log_and_plot(tmp_path):
    log, plot = tmp_path / "run.jsonl", tmp_path / "run.png"
    result = kiwi("drive", "--port", "emu://empty?seed=1", "--legs", "0.3,0,0,1;0,0.3,0,1", "--log", str(log),
                  "--plot", str(plot), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["collisions"] == 0
    # Open loop, each leg starts and ends with a step of wheel speed, and the wheels slip on the
    # floor at each: 0.55-1.07 cm over seeds 1-12 at 0.3 m/s (0.07-0.53 cm at 0.1 m/s).
    assert report["error_odometry_vs_truth_m"] < 0.015
    assert report["error_truth_vs_commanded_m"] < 0.06
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) > 120 and {"true_x_m", "odom_x_m", "cmd_x_m", "target1"} <= set(rows[0])
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_info_reports_identity_and_statistics():
    result = kiwi("info", "--port", "emu://empty?seed=1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["protocol"] == 2 and report["telemetry_period_ms"] == 15
    assert report["measured_period_ms"] == pytest.approx(15.0, abs=0.1)
    assert report["mcu"]["frames_ok"] >= 2
    assert report["holding"] is True


def test_every_subcommand_prints_its_help():
    from host.cli import SUBCOMMANDS, build_parser

    parser = build_parser()
    for name in SUBCOMMANDS:
        with pytest.raises(SystemExit) as exit_info:
            parser.parse_args([name, "--help"])
        assert exit_info.value.code == 0, name


def test_the_disturbed_demo_says_where_odometry_and_the_truth_end(tmp_path):
    """Under the 3 % slip creep odometry reaches the end while the robot is short of it: the demo
    reports both, and calls it an arrival only when the truth is within 3 cm."""
    result = kiwi("demo", "--disturbed", "--out", str(tmp_path), timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "demo.json").read_text())["result"]
    assert report["collisions"] == 0
    assert report["odometry_time_s"] is not None
    line = next(x for x in result.stdout.splitlines() if "time to the end" in x)
    # The creep takes 3 % of the 4 m track: 11-12.4 cm short over seeds 1-24 (docs/avoidance.md).
    assert not report["arrived"] and 6.0 < report["end_error_cm"] < 18.0
    assert f"by odometry {report['odometry_time_s']:.2f} s" in line
    assert f"true end is {report['end_error_cm']:.1f} cm away" in line


def test_the_disturbed_demo_in_the_room_ends_where_it_believes(tmp_path):
    """The same run in a walled room, localized against its walls: the slip no longer leaves the
    robot short of the end, and the report says how many echoes the localizer took."""
    result = kiwi("demo", "--disturbed", "--room", "--out", str(tmp_path), timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "demo.json").read_text())["result"]
    assert report["collisions"] == 0 and report["arrived"]
    assert report["end_error_cm"] < 3.0
    assert report["localization"]["echoes_used"] > 100
    assert abs(report["localization"]["creep"] - 0.03) < 0.01
    assert all(e <= 2.0 for e in report["rejoin_error_cm"])
    assert "localization" in result.stdout


def test_the_demo_under_the_strong_motor_set_in_the_room_meets_every_target(tmp_path):
    """The combined disturbances with the motors 40 % strong, in the room: the set under which
    the paper's run can keep its 11 s (the weak set cannot: docs/avoidance.md)."""
    result = kiwi("demo", "--disturbance", "combined+40%", "--room", "--out", str(tmp_path), timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "demo.json").read_text())["result"]
    assert report["disturbance"] == "combined+40%"
    assert "motors 40 % strong" in result.stdout
    assert report["collisions"] == 0 and report["arrived"] and report["time_s"] <= 11.0
    assert report["min_clearance_cm"] >= 5.0
    assert len(report["rejoin_error_cm"]) == 2 and all(e <= 2.0 for e in report["rejoin_error_cm"])


def test_the_demo_refuses_two_disturbances_at_once(tmp_path):
    result = kiwi("demo", "--disturbed", "--disturbance", "gain+40%", "--out", str(tmp_path))
    assert result.returncode != 0
    assert result.stderr.strip().splitlines() == [
        "kiwi demo: --disturbed is --disturbance combined-40%; it cannot be combined with --disturbance gain+40%"]
    assert not (tmp_path / "demo.json").exists()
