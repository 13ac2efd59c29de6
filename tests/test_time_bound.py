"""tools/time_bound.py: the least time the wheels allow, against the straight line's closed form."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from host.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]


def _bound(tmp_path, rows, disturbance):
    log = tmp_path / "demo.json"
    log.write_text(json.dumps(dict(result=dict(disturbance=disturbance, time_s=None, odometry_time_s=12.0), rows=rows)))
    return subprocess.run([sys.executable, "tools/time_bound.py", str(log)], cwd=ROOT, capture_output=True, text=True)


def test_along_a_wheel_the_bound_is_the_straight_lines_closed_form(tmp_path):
    """4 m along x at heading 0: wheel M2 drives along the track and carries the whole speed;
    accelerating to its top speed v at a and braking again costs v / a over cruising."""
    rows = [dict(true_x_m=4.0 * k / 4000, true_y_m=0.0, true_heading_rad=0.0) for k in range(4001)]
    result = _bound(tmp_path, rows, "combined-40%")
    assert result.returncode == 0, result.stderr
    robot = load_robot()
    v, a = 0.6 * robot.max_wheel_speed_m_s, robot.limits.max_accel_m_s2
    closed_form = (4.0 - v * v / a) / v + 2 * v / a
    held = next(line for line in result.stdout.splitlines() if "held at 0" in line)
    assert float(held.split(":")[-1].strip(" s")) == pytest.approx(closed_form, abs=0.01)
    best = next(line for line in result.stdout.splitlines() if "30 degrees off" in line)
    assert float(best.split(":")[-1].strip(" s")) < closed_form  # two wheels at cos 30 share it


def test_a_file_that_is_not_a_demo_log_gets_one_line(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    result = subprocess.run([sys.executable, "tools/time_bound.py", str(bad)], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "not a kiwi demo log" in result.stderr
