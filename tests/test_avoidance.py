"""Avoidance on the paper's two-obstacle scenario, and the detour's geometry."""
import math
import pytest

import sim_device
from host.control.config import load_controller_config
from host.control.session import ControlSession
from host.eval.cases import make_controller
from host.link import Link
from host.planner import trajectory as tr
from host.planner.avoidance import AvoidancePlanner, detour_offsets
from host.robot import load_robot

sim_device.register()
ROBOT, CFG = load_robot(), load_controller_config()


def run_world(path, seed=1, length=4.0, speed=0.5):
    link = Link.open(f"emu://{path}?seed={seed}")
    link.connect()
    emu = link.port.emulator
    ref = tr.line(length, speed, ROBOT.limits.max_accel_m_s2, step_m=0.1)
    session = ControlSession(link, ROBOT, make_controller("fapc", ROBOT, CFG), ref, CFG, origin=emu.plant.pose,
                             emulator=emu, planner_factory=lambda p: AvoidancePlanner(
                                 ROBOT, CFG, p, speed, ROBOT.limits.max_accel_m_s2))
    record = session.run()
    link.close()
    return emu, record, session.planner


def test_the_paper_scenario_passes_both_obstacles_and_returns_to_the_line():
    emu, record, planner = run_world("two_obstacles")
    assert emu.collisions == 0
    assert min(r["clearance_m"] for r in record.rows) >= 0.05
    assert [e.kind for e in planner.events if e.kind != "widen"] == ["detour", "rejoined", "detour", "rejoined"]
    rejoins = [abs(c["true_y_m"]) for p, c in zip(record.rows, record.rows[1:])
               if p.get("mode") == "detour" and c.get("mode") == "track"]
    assert len(rejoins) == 2 and max(rejoins) <= 0.02
    end = record.rows[-1]
    assert math.dist((end["true_x_m"], end["true_y_m"]), (4.0, 0.0)) <= 0.03


def test_the_detour_leaves_and_rejoins_tangentially_and_clears_the_obstacle():
    offsets = detour_offsets(0.0, 1.6, 1.0, 0.5)
    s = [p[0] for p in offsets]
    n = [p[1] for p in offsets]
    assert abs(n[0]) < 1e-9 and abs(n[-1]) < 1e-9
    # It leaves the track at under 50 degrees, where a half-ellipse leaves at 90.
    assert math.degrees(math.atan2(n[1] - n[0], s[1] - s[0])) < 50
    abeam = min(range(len(s)), key=lambda i: abs(s[i] - 1.0))
    assert n[abeam] == pytest.approx(0.5, abs=0.01)
