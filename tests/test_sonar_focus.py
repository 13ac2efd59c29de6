"""The sonar order while driving: the sensor nearest the motion every other ping, all six at rest."""
import math
from collections import Counter

from host.planner.sonar_focus import LEAD_HYSTERESIS_RAD, SonarFocus
from test_avoidance import ROBOT, run_world

RING = [math.radians(a) for a in (0, 60, 120, 180, 240, 300)]


def test_driving_the_lead_pings_every_other_time_between_its_neighbours():
    focus = SonarFocus(RING)
    assert focus.order(0.0, 0.0) == (0, 1, 0, 5)
    assert focus.order(0.0, math.radians(-115)) == (4, 3, 4, 5)
    # The motion is what counts, not the heading: turned by 60 degrees, sensor 5 looks ahead.
    assert SonarFocus(RING).order(math.radians(60), 0.0) == (5, 0, 5, 4)


def test_at_rest_all_six_in_turn():
    focus = SonarFocus(RING)
    focus.order(0.0, 0.0)
    assert focus.order(0.0, None) == (0, 1, 2, 3, 4, 5)
    assert focus.lead is None


def test_the_lead_holds_a_little_past_the_half_way_mark():
    focus = SonarFocus(RING)
    assert focus.order(0.0, math.radians(20))[0] == 0
    inside = math.radians(30) + LEAD_HYSTERESIS_RAD * 0.8
    assert focus.order(0.0, inside)[0] == 0     # past half way, within the hysteresis: kept
    assert focus.order(0.0, math.radians(36))[0] == 1
    assert focus.order(0.0, math.radians(27))[0] == 1  # and back: held by the new lead
    assert focus.order(0.0, math.radians(24))[0] == 0


def test_on_the_paper_track_the_forward_sensor_gets_half_the_pings_and_the_ring_is_restored():
    emu, record, planner = run_world("two_obstacles")
    first_detour = next(e.t_s for e in planner.events if e.kind == "detour")
    # From when the orders have arrived (the first 0.3 s pings in the boot order) to the first detour.
    driving = Counter(r["sonar"][0] for r in record.rows
                      if r["sonar"] is not None and 0.3 < r["ref_t_s"] < first_detour)
    total = sum(driving.values())
    assert total >= 15  # one reading every 30 ms
    assert abs(driving[0] / total - 0.5) <= 0.1, driving
    assert set(driving) <= {0, 1, 5}, driving
    # After the run the MCU pings all six in turn again.
    assert emu.firmware.sonar_order == tuple(range(len(ROBOT.sonar.angles_rad)))

