"""The page's messages, checked without a browser: anything malformed is an error line and never a motor command."""
from __future__ import annotations

import asyncio
import json

import pytest

from host.robot import load_robot
from host.ui.hub import WATCHER_REFUSAL, Client, Hub
from host.ui.protocol import MessageError, parse_message


@pytest.mark.parametrize("text, wanted", [
    ("{bad", "not JSON"),
    ("[1, 2]", 'a JSON object with a "type"'),
    ('{"type": "fly"}', "fly:"),
    ('{"type": "go"}', "go: go.speed_m_s: Field required"),
    ('{"type": "go", "speed_m_s": "fast"}', "go: go.speed_m_s"),
    ('{"type": "go", "speed_m_s": -1}', "greater than 0"),
    ('{"type": "go", "speed_m_s": 0.3, "motor": 255}', "Extra inputs are not permitted"),
    ('{"type": "stroke", "points_px": [], "scale_m_per_px": 0.01}', "at least 1 item"),
    ('{"type": "stroke", "points_px": [[1, 2, 3]], "scale_m_per_px": 0.01}', "stroke: stroke.points_px.0"),
    ('{"type": "stroke", "points_px": [[1, "x"]], "scale_m_per_px": 0.01}', "stroke: stroke.points_px.0.1"),
    ('{"type": "stroke", "points_px": [[1, 2]], "scale_m_per_px": 0}', "scale_m_per_px"),
    ('{"type": "load", "name": "../../etc/passwd", "text": ""}', "load: load.name"),
    ('{"type": "load", "name": "a.exe", "text": ""}', "load: load.name"),
])
def test_a_malformed_message_is_named_in_one_line(text, wanted):
    with pytest.raises(MessageError) as caught:
        parse_message(text)
    message = str(caught.value)
    assert wanted in message and "\n" not in message


def test_binary_and_huge_messages_are_refused():
    with pytest.raises(MessageError, match="not binary"):
        parse_message(b"\x00\x01")
    with pytest.raises(MessageError, match="longer than"):
        parse_message('{"type": "heartbeat", "x": "' + "a" * 4_000_001 + '"}')


def test_valid_messages_parse():
    assert parse_message('{"type": "go", "speed_m_s": 0.4}').speed_m_s == 0.4
    stroke = parse_message(json.dumps({"type": "stroke", "points_px": [[0, 0], [10.5, 3]], "scale_m_per_px": 0.01}))
    assert stroke.points_px == [(0.0, 0.0), (10.5, 3.0)]
    assert parse_message('{"type": "estop"}').type == "estop"


class _Host:
    """Stands in for RunHost: counts what would reach the robot."""

    def __init__(self):
        self.state, self.runs, self.stops, self.beats = "idle", [], [], 0

    def heartbeat(self):
        self.beats += 1

    def go(self, trajectory, points, speed):
        self.runs.append((trajectory, speed))
        return len(self.runs)

    def stop(self, reason):
        self.stops.append(reason)
        return True

    def pause(self, paused):
        raise AssertionError("not reached in these tests")


def _hub():
    host = _Host()
    return Hub(host, load_robot(None), (0.0, 0.0, 0.0)), host


def test_a_watcher_cannot_draw_or_go_but_can_stop_in_an_emergency():
    hub, host = _hub()
    driver, watcher = Client(send=None), Client(send=None)
    hub.join(driver)
    hub.join(watcher)
    assert (driver.role, watcher.role) == ("driver", "watcher")
    stroke = parse_message(json.dumps({"type": "stroke", "points_px": [[0, 0], [100, 0], [200, 0]],
                                       "scale_m_per_px": 0.01}))
    for message in (stroke, parse_message('{"type": "go", "speed_m_s": 0.3}'), parse_message('{"type": "stop"}')):
        assert asyncio.run(hub.handle(watcher, message)) == dict(type="error", message=WATCHER_REFUSAL)
    assert host.runs == [] and host.stops == []
    assert asyncio.run(hub.handle(watcher, parse_message('{"type": "claim"}')))["type"] == "error"
    assert asyncio.run(hub.handle(watcher, parse_message('{"type": "estop"}')))["of"] == "estop"
    assert host.stops == ["emergency stop pressed on the page"]


def test_the_driver_goes_only_with_a_checked_track_within_the_speed_limit():
    hub, host = _hub()
    driver = Client(send=None)
    hub.join(driver)
    go = parse_message('{"type": "go", "speed_m_s": 0.3}')
    assert "draw or load a track first" in asyncio.run(hub.handle(driver, go))["message"]
    refused = asyncio.run(hub.handle(driver, parse_message(
        '{"type": "stroke", "points_px": [[0, 0], [1, 0], [2, 0]], "scale_m_per_px": 0.001}')))
    assert refused == dict(type="refused", reason="stroke: the stroke is only 0.2 cm long")
    assert host.runs == []
    checked = asyncio.run(hub.handle(driver, parse_message(
        '{"type": "stroke", "points_px": [[0, 0], [100, 0], [200, 0]], "scale_m_per_px": 0.01}')))
    assert checked["type"] == "checked" and checked["length_m"] == pytest.approx(2.0, abs=0.01)
    assert checked["points"][0] == [0.0, 0.0] and checked["points"][-1][0] == pytest.approx(2.0, abs=0.01)
    too_fast = parse_message('{"type": "go", "speed_m_s": 4.9}')
    assert "must be within" in asyncio.run(hub.handle(driver, too_fast))["message"]
    assert host.runs == []
    assert asyncio.run(hub.handle(driver, go)) == dict(type="ack", of="go", run=1)
    assert host.runs[0][1] == 0.3 and host.runs[0][0].length_m == pytest.approx(2.0, abs=0.01)


def test_the_driver_leaving_stops_the_run_and_frees_the_wheel():
    hub, host = _hub()
    driver, watcher = Client(send=None), Client(send=None)
    hub.join(driver)
    hub.join(watcher)
    hub.leave(driver)
    assert host.stops == ["the driving page closed"] and hub.driver is None
    assert asyncio.run(hub.handle(watcher, parse_message('{"type": "claim"}'))) == dict(type="role", role="driver")


def test_a_saved_stroke_loads_back_through_drawn_py_in_both_formats():
    hub, _host = _hub()
    driver = Client(send=None)
    hub.join(driver)
    points = [[100 + 2 * i, 300 - i] for i in range(100)]
    csv_text = "# scale_m_per_px = 0.01\nx_px,y_px,t_ms\n" + "\n".join(f"{x},{y},{10 * i}" for i, (x, y) in enumerate(points))
    json_text = json.dumps({"points": points, "units": "px", "scale_m_per_px": 0.01})
    results = [asyncio.run(hub.handle(driver, parse_message(json.dumps({"type": "load", "name": name, "text": text}))))
               for name, text in (("s.csv", csv_text), ("s.json", json_text))]
    assert [r["type"] for r in results] == ["checked", "checked"]
    assert results[0]["points"] == results[1]["points"]
    assert results[0]["points"][-1][1] > 0.9  # screen y down is the world's y up
    bad = asyncio.run(hub.handle(driver, parse_message(json.dumps({"type": "load", "name": "s.csv", "text": "a,b\n1,2\n"}))))
    assert bad["type"] == "refused" and bad["reason"].startswith("s.csv: needs columns")
