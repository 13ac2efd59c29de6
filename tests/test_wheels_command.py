"""`kiwi wheels`: the wheel speeds and servo targets of a twist, as JSON and as a table; bad values refused."""
import argparse
import json
import math

import numpy as np
import pytest

from host.commands import CliError
from host.commands import wheels as wheels_command
from host.robot import RobotConfigError, load_robot

ROBOT = load_robot()
VMAX_M_S = ROBOT.max_wheel_speed_m_s
NEUTRAL = ROBOT.servo.neutral


def _args(**values):
    defaults = dict(vx=0.0, vy=0.0, wz=0.0, heading=None, json=True, robot=None)
    return argparse.Namespace(**{**defaults, **values})


def _run_json(capsys, **values):
    assert wheels_command.run(_args(**values)) == 0
    return json.loads(capsys.readouterr().out)


def test_wheels_json_for_a_forward_body_twist(capsys):
    report = _run_json(capsys, vx=0.3)
    assert [w["name"] for w in report["wheels"]] == ["M1", "M2", "M3"]
    assert [w["angle_deg"] for w in report["wheels"]] == [30.0, 270.0, 150.0]
    assert [w["speed_m_s"] for w in report["wheels"]] == pytest.approx([-0.15, 0.3, -0.15])
    assert [w["rpm"] for w in report["wheels"]] == pytest.approx([-18.80, 37.60, -18.80], abs=0.01)
    assert [w["target"] for w in report["wheels"]] == [97, 181, 97]
    assert report["saturated"] is False and report["scale_factor"] == 1.0


def test_wheels_json_scales_a_fast_twist(capsys):
    report = _run_json(capsys, vx=1.0, vy=0.5, wz=1.0)
    speeds = np.array([w["speed_m_s"] for w in report["wheels"]])
    requested = np.array([w["requested_speed_m_s"] for w in report["wheels"]])
    assert report["saturated"] is True and report["scale_factor"] == pytest.approx(VMAX_M_S / 1.2)
    assert np.max(np.abs(speeds)) == pytest.approx(VMAX_M_S)
    np.testing.assert_allclose(speeds, requested * report["scale_factor"], atol=1e-8)
    assert report["wheels"][1]["target"] == 254


def test_wheels_with_a_heading_takes_a_world_twist(capsys):
    report = _run_json(capsys, vx=0.3, heading=90.0)
    assert report["frame"] == "world"
    assert report["body_twist"] == pytest.approx({"vx_m_s": 0.0, "vy_m_s": -0.3, "wz_rad_s": 0.0})
    assert report["wheels"][1]["target"] == NEUTRAL


def test_wheels_table(capsys):
    assert wheels_command.run(_args(vx=0.3, json=False)) == 0
    out = capsys.readouterr().out
    assert "M1" in out and "M2" in out and "M3" in out and "saturation: none" in out
    assert "   181" in out and "37.60" in out


@pytest.mark.parametrize("values, option", [
    (dict(vx=math.nan), "--vx"), (dict(vy=math.inf), "--vy"), (dict(wz=-math.inf), "--wz"),
    (dict(vx=101.0), "--vx"), (dict(wz=1e6), "--wz"), (dict(heading=math.nan), "--heading"),
])
def test_wheels_refuses_non_finite_and_absurd_values(capsys, values, option):
    with pytest.raises(CliError) as caught:
        wheels_command.run(_args(**values))
    assert str(caught.value).startswith(option) and "\n" not in str(caught.value)
    assert capsys.readouterr().out == ""


def test_wheels_lets_a_robot_file_error_through(tmp_path):
    with pytest.raises(RobotConfigError):
        wheels_command.run(_args(robot=str(tmp_path / "missing.toml")))


def test_wheels_parser():
    parser = argparse.ArgumentParser(prog="kiwi")
    wheels_command.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["wheels", "--vx", "0.3", "--wz", "-1", "--heading", "90", "--json"])
    assert (args.vx, args.vy, args.wz, args.heading, args.json, args.robot) == (0.3, 0.0, -1.0, 90.0, True, None)
    assert args.func is wheels_command.run


# ---- one servo-target formula: `kiwi wheels` and every controller call the same function ---------

def _spy_on_the_one_formula(monkeypatch):
    from host.kinematics import Kinematics

    real, calls = Kinematics.targets_from_commands, []

    def spy(self, commands):
        calls.append(real(self, commands))
        return calls[-1]

    monkeypatch.setattr(Kinematics, "targets_from_commands", spy)
    return calls


def test_kiwi_wheels_sends_its_targets_through_the_one_formula(monkeypatch):
    calls = _spy_on_the_one_formula(monkeypatch)
    for twist in [(0.3, 0.0, 0.0), (0.0, -0.2, 0.5), (1.0, 0.5, 1.0), (0.0, 0.0, 0.0)]:
        report = wheels_command.wheel_report(ROBOT, *twist)
        assert calls and tuple(w["target"] for w in report["wheels"]) == calls[-1]
        calls.clear()


@pytest.mark.parametrize("name", ["open", "pid", "pdc", "fapc"])
def test_every_controller_sends_its_targets_through_the_one_formula(monkeypatch, name):
    from host.control import wheel_model
    from host.control.base import Measurement, RefPoint
    from host.control.config import load_controller_config
    from host.control.fapc import Fapc
    from host.control.open_loop import OpenLoopController
    from host.control.pdc import PdcController
    from host.control.pid import PidController

    assert not hasattr(wheel_model, "targets_from_commands")  # no second formula beside the model
    cfg = load_controller_config()
    controller = {"open": lambda: OpenLoopController(ROBOT), "pid": lambda: PidController(ROBOT, cfg),
                  "pdc": lambda: PdcController(ROBOT, cfg), "fapc": lambda: Fapc(ROBOT, cfg)}[name]()
    calls = _spy_on_the_one_formula(monkeypatch)

    def reference(t):
        return RefPoint(0.25 * t, 0.1 * t, 0.3 * t, 0.25, 0.1, 0.3)

    controller.reset(Measurement(0.0, 0.015, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.03))
    for k in range(1, 6):
        travel = tuple(0.003 * k * s for s in (1.0, -0.5, 0.7))
        command = controller.step(Measurement(0.015 * k, 0.015, travel, (0.0, 0.0, 0.0), 0.03), reference)
        assert len(calls) == k and command.targets == calls[-1]
    assert any(t != NEUTRAL for t in command.targets)
