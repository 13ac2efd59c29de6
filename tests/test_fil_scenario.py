"""The paper's two-obstacle scenario end to end, with the host's FAPC and sonar avoidance, against the
Python device model and against the real firmware image; their results agree."""
import math

import pytest

from device_models import FIRMWARE, PYTHON
from host.control.config import load_controller_config
from host.planner import trajectory as tr
from host.robot import load_robot
from host.run import RunSpec
from host.run import run as run_control

ROBOT, CFG = load_robot(), load_controller_config()


def run(device):
    accel = ROBOT.limits.max_accel_m_s2
    outcome = run_control(RunSpec(ROBOT, CFG, device.url("two_obstacles", seed=3), timeout_s=2.0,
                                  reference=tr.line(4.0, 0.5, accel, step_m=0.1), avoid=True, planner_speed_m_s=0.5,
                                  planner_accel_m_s2=accel))
    return outcome.emulator, outcome.record, outcome.planner


@pytest.fixture(scope="module")
def both():
    return {"python": run(PYTHON), "firmware": run(FIRMWARE)}


@pytest.mark.parametrize("model", ["python", "firmware"])
def test_both_obstacles_are_passed_without_contact_and_the_end_is_reached(both, model):
    emu, record, planner = both[model]
    assert emu.collisions == 0
    assert min(r["clearance_m"] for r in record.rows) >= 0.05
    assert [e.kind for e in planner.events if e.kind != "widen"] == ["detour", "rejoined", "detour", "rejoined"]
    end = record.rows[-1]
    assert math.dist((end["true_x_m"], end["true_y_m"]), (4.0, 0.0)) <= 0.03


def test_the_python_model_and_the_image_agree(both):
    (_, py, py_plan), (_, fw, fw_plan) = both["python"], both["firmware"]
    # Stated tolerances. Detours start within 0.3 s of each other (a sonar reading every 30 ms,
    # the same noise drawn, but the image times echoes with micros()); the run lengths agree within
    # 0.5 s; on the track the two robots are within 2 cm of each other; on a detour within 15 cm
    # sideways (the obstacle estimates, and so the detours' widths, follow the echoes' timing;
    # sideways distance because for an obstacle on the line either side is right).
    starts_py = [e.t_s for e in py_plan.events if e.kind == "detour"]
    starts_fw = [e.t_s for e in fw_plan.events if e.kind == "detour"]
    assert len(starts_py) == len(starts_fw) == 2
    assert all(abs(a - b) <= 0.3 for a, b in zip(starts_py, starts_fw))
    assert abs(py.duration_s - fw.duration_s) <= 0.5
    for x, tolerance in ((0.3, 0.02), (1.5, 0.15), (2.5, 0.15), (3.95, 0.02)):
        y_py = abs(min(py.rows, key=lambda r: abs(r["true_x_m"] - x))["true_y_m"])
        y_fw = abs(min(fw.rows, key=lambda r: abs(r["true_x_m"] - x))["true_y_m"])
        assert abs(y_py - y_fw) <= tolerance, (x, y_py, y_fw)
