"""The sonar order while driving: the sensor nearest the motion every other ping, all six at rest."""
import math
from collections import Counter

from host.planner.sonar_focus import LEAD_SWITCH_RAD, SonarFocus
from test_avoidance import ROBOT, run_world

RING = [math.radians(a) for a in (0, 60, 120, 180, 240, 300)]


def test_driving_the_lead_pings_every_other_time_between_its_neighbours():
    focus = SonarFocus(RING)
    assert focus.order(0.0, 0.0) == (0, 1, 0, 5)
    assert focus.order(0.0, math.radians(-115)) == (4, 5, 4, 3)  # anticlockwise neighbour first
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
    inside = math.radians(30) + LEAD_SWITCH_RAD / 2 * 0.8
    assert focus.order(0.0, inside)[0] == 0     # past half way, within the hysteresis: kept
    assert focus.order(0.0, math.radians(36))[0] == 1
    assert focus.order(0.0, math.radians(27))[0] == 1  # and back: held by the new lead
    assert focus.order(0.0, math.radians(24))[0] == 0


def test_on_the_paper_track_the_forward_sensor_gets_half_the_pings_and_the_ring_is_restored():
    emu, record, planner = run_world("two_obstacles")
    first_detour = next(e.t_s for e in planner.events if e.kind == "detour")
    # From when the orders have arrived (the first 0.3 s pings in the boot order) to the first detour.
    driving = Counter(r["sonar_sensor"] for r in record.rows
                      if r["sonar_sensor"] is not None and 0.3 < r["ref_t_s"] < first_detour)
    total = sum(driving.values())
    assert total >= 15  # one reading every 30 ms
    assert abs(driving[0] / total - 0.5) <= 0.1, driving
    assert set(driving) <= {0, 1, 5}, driving
    # After the run the MCU pings all six in turn again.
    assert emu.firmware.sonar_order == tuple(range(len(ROBOT.sonar.angles_rad)))


def test_uneven_rings_keep_a_neighbour_on_each_side_and_the_lead_steady():
    uneven = [math.radians(a) for a in (0, 20, 40, 180, 270)]
    assert SonarFocus(uneven).order(0.0, 0.0) == (0, 1, 0, 4)  # 20 degrees left, 90 right
    four = SonarFocus([math.radians(a) for a in (0, 120, 240, 300)])
    leads = {four.order(0.0, math.radians(a))[0] for a in (59, 61, 59, 61)}
    assert len(leads) == 1  # no flip about the half-way mark
    assert SonarFocus([]).order(0.0, 0.0) is None
    assert SonarFocus([math.radians(10 * k) for k in range(10)]).order(0.0, None) == tuple(range(8))


def test_a_session_sends_the_order_on_a_change_and_once_a_second_never_flickering(monkeypatch):
    from host.link import Link

    sent = []
    original = Link.set_sonar_order

    def spy(self, order):
        sent.append((self.clock(), tuple(order)))
        return original(self, order)

    monkeypatch.setattr(Link, "set_sonar_order", spy)
    emu, record, planner = run_world("two_obstacles")
    all_round = tuple(range(6))
    assert sent[0][1] == all_round and sent[-1][1] == all_round  # at the start (at rest), restored at the end
    assert emu.firmware.sonar_order == all_round
    driving = sent[1:-1]
    assert driving and all(order != all_round for _, order in driving)
    changes = sum(a[1] != b[1] for a, b in zip(driving, driving[1:]))
    assert changes <= 10, driving  # the lead changes as a detour turns out and back: four each on this track
    duration = record.rows[-1]["t_s"]
    assert len(driving) <= changes + duration / 1.0 + 2
