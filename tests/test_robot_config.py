"""config/robot.toml loads, and every kind of bad description is refused with one line naming the key."""
import dataclasses
import math
import pathlib

import pytest

from host.robot import DEFAULT_PATH, Robot, RobotConfigError, load_robot, robot_from_dict

ROOT = pathlib.Path(__file__).resolve().parent.parent
REAL_TEXT = (ROOT / "config" / "robot.toml").read_text()


def _write(tmp_path, text):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _edited(old, new):
    assert REAL_TEXT.count(old) == 1, f"{old!r} must occur exactly once in config/robot.toml"
    return REAL_TEXT.replace(old, new)


def _error(path) -> str:
    with pytest.raises(RobotConfigError) as caught:
        load_robot(path)
    message = str(caught.value)
    assert "\n" not in message, message
    assert message.split(": ", 1)[0].endswith("robot.toml"), message
    return message


def test_the_real_file_loads_with_the_papers_geometry():
    robot = load_robot()
    assert isinstance(robot, Robot)
    assert robot.wheels.angles_deg == (30.0, 270.0, 150.0)
    assert robot.sonar.angles_deg == (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
    assert robot.servo.neutral == 127
    assert robot.encoder.counts_per_rev == 144
    assert robot.link.telemetry_period_s == 0.015


def test_the_default_path_is_the_repositorys_config():
    assert DEFAULT_PATH == ROOT / "config" / "robot.toml"
    assert load_robot(str(DEFAULT_PATH)) == load_robot()


def test_derived_quantities():
    robot = load_robot()
    assert robot.max_wheel_speed_m_s == pytest.approx(95.0 / 60.0 * 2 * math.pi * 0.0762)
    assert robot.max_wheel_speed_m_s == pytest.approx(0.758, abs=5e-4)  # the 0.758 the file's comment names
    assert robot.meters_per_count == pytest.approx(2 * math.pi * 0.0762 / 144)
    assert robot.wheels.angles_rad == pytest.approx([math.pi / 6, 1.5 * math.pi, 5 * math.pi / 6])
    assert robot.wheels.circumference_m == pytest.approx(0.479, abs=1e-3)  # the kit's 479 mm
    assert robot.sonar.speed_of_sound_m_s == pytest.approx(343.5)
    assert robot.link.byte_time_s == pytest.approx(1 / 960)
    assert (robot.servo.cw_span_steps, robot.servo.ccw_span_steps) == (127, 127)


def test_values_the_file_derives_by_hand_agree():
    robot = load_robot()
    assert robot.wheels.radius_m == pytest.approx(0.479 / (2 * math.pi), abs=1e-4)
    assert robot.body.inertia_kg_m2 == pytest.approx(robot.body.mass_kg * robot.body.shell_radius_m ** 2 / 2, abs=1e-3)
    assert robot.body.radius_m == pytest.approx(0.468 / 2)


def test_the_description_is_frozen():
    robot = load_robot()
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.wheels.radius_m = 1.0


def test_variants_are_built_from_a_dict():
    data = load_robot().to_dict()
    data["motor"]["no_load_rpm"] = 80
    variant = robot_from_dict(data)
    assert variant.motor.no_load_rpm == 80.0 and isinstance(variant.motor.no_load_rpm, float)
    assert variant.wheels == load_robot().wheels
    assert robot_from_dict(load_robot().to_dict()) == load_robot()


def test_error_is_a_value_error():
    assert issubclass(RobotConfigError, ValueError)


BAD_EDITS = [
    # (old text, new text, key the message must name, words it must contain)
    ("radius_m = 0.0762", "radius_m = -1.0", "wheels.radius_m", "= -1.0 is out of range 0.01-0.5 m"),
    ("radius_m = 0.0762", "", "wheels.radius_m", "is missing"),
    ("direction = [1, 1, 1]", "direction = [1, 1, 1]\nspokes = 3", "wheels.spokes", "not a known key"),
    ("counts_per_rev = 144", "counts_per_rev = 144.0", "encoder.counts_per_rev", "must be an integer"),
    ("counts_per_rev = 144", "counts_per_rev = 0", "encoder.counts_per_rev", "out of range 1-100000"),
    ("mass_kg = 12.0", 'mass_kg = "12"', "body.mass_kg", "must be a number"),
    ("mass_kg = 12.0", "mass_kg = 0.1", "body.mass_kg", "out of range 0.5-200 kg"),
    ("mass_kg = 12.0", "mass_kg = nan", "body.mass_kg", "out of range"),
    ("mass_kg = 12.0", "mass_kg = true", "body.mass_kg", "must be a number"),
    ("angles_deg = [30.0, 270.0, 150.0]", "angles_deg = [30.0, 270.0]", "wheels.angles_deg", "3 entries"),
    ("angles_deg = [30.0, 270.0, 150.0]", "angles_deg = [30.0, 400.0, 150.0]", "wheels.angles_deg[1]",
     "out of range 0-360 deg"),
    ("angles_deg = [30.0, 270.0, 150.0]", "angles_deg = [30.0, 30.0, 150.0]", "wheels.angles_deg", "singular"),
    ("angles_deg = [30.0, 270.0, 150.0]", "angles_deg = 30.0", "wheels.angles_deg", "must be a list"),
    ("direction = [1, 1, 1]", "direction = [1, 0, 1]", "wheels.direction[1]", "must be 1 or -1"),
    ("angles_deg = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]", "angles_deg = [0.0, 60.0, 120.0, 180.0, 240.0]",
     "sonar.angles_deg", "6 entries"),
    ("angles_deg = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]", "angles_deg = [0.0, 60.0, 120.0, 180.0, 240.0, -5.0]",
     "sonar.angles_deg[5]", "out of range 0-360 deg"),
    ("cone_deg = 11.0", "cone_deg = 90.0", "sonar.cone_deg", "out of range 1-60 deg"),
    ("dead_zone_steps = 6", "dead_zone_steps = 101", "motor.dead_zone_steps", "out of range 0-100 steps"),
    ("dead_zone_steps = 6", "dead_zone_steps = 6.0", "motor.dead_zone_steps", "must be an integer"),
    ("min_target = 0 ", "min_target = 200 ", "servo.neutral", "strictly between"),
    ("max_target = 254", "max_target = 255", "servo.max_target", "out of range 0-254"),
    # One span both ways: the controllers' wheel model (and the emulator's motor) has one.
    ("max_target = 254", "max_target = 250", "servo.neutral",
     "must lie midway between servo.min_target = 0 and servo.max_target = 250"),
    ("min_target = 0 ", "min_target = 10 ", "servo.neutral", "(one span for both directions; here 117 steps below and 127 above)"),
    ("telemetry_period_s = 0.015", "telemetry_period_s = 0.5", "link.telemetry_period_s", "out of range 0.001-0.1 s"),
    ("command_timeout_s = 0.25", "command_timeout_s = 0.012", "link.command_timeout_s",
     "must exceed link.telemetry_period_s"),
    ("temperature_c = 20.0", "temperature_c = -60.0", "sonar.temperature_c", "out of range -40 to 85 degC"),
    ("min_range_m = 0.02", "min_range_m = 5.0", "sonar.min_range_m", "must be below sonar.max_range_m"),
    ("shell_radius_m = 0.175", "shell_radius_m = 0.3", "body.shell_radius_m", "exceeds body.radius_m"),
    ("[limits]", "[limitz]", "limitz", "not a known table"),
]


@pytest.mark.parametrize("old, new, key, words", BAD_EDITS, ids=[f"{e[2]}:{e[3][:20]}" for e in BAD_EDITS])
def test_bad_values_are_refused_naming_the_key(tmp_path, old, new, key, words):
    message = _error(_write(tmp_path, _edited(old, new)))
    assert f" {key} " in message, message
    assert words in message, message


def test_a_missing_table_is_named():
    data = load_robot().to_dict()
    del data["sonar"]
    with pytest.raises(RobotConfigError, match=r"^test.toml: table \[sonar\] is missing$"):
        robot_from_dict(data, source="test.toml")


def test_a_table_that_is_not_a_table_is_named():
    data = load_robot().to_dict()
    data["encoder"] = 144
    with pytest.raises(RobotConfigError, match=r"^<dict>: encoder = 144 must be a table"):
        robot_from_dict(data)


def test_a_toml_syntax_error_is_one_line_with_its_position(tmp_path):
    message = _error(_write(tmp_path, _edited("mass_kg = 12.0", "mass_kg = = 12.0")))
    assert "not valid TOML" in message and "line 5" in message, message


def test_a_duplicate_key_is_a_toml_error(tmp_path):
    message = _error(_write(tmp_path, _edited("mass_kg = 12.0", "mass_kg = 12.0\nmass_kg = 13.0")))
    assert "not valid TOML" in message and "mass_kg" in message, message


def test_a_missing_file_is_one_line(tmp_path):
    message = _error(tmp_path / "robot.toml")
    assert "no such file" in message, message


def test_a_directory_is_not_a_file(tmp_path):
    directory = tmp_path / "robot.toml"
    directory.mkdir()
    assert "is a directory" in _error(directory)


def test_a_string_value_with_a_newline_stays_on_one_line(tmp_path):
    message = _error(_write(tmp_path, _edited("mass_kg = 12.0", 'mass_kg = "12\\n kg"')))
    assert "body.mass_kg" in message


def test_integers_are_accepted_where_numbers_are_expected(tmp_path):
    robot = load_robot(_write(tmp_path, _edited("mass_kg = 12.0", "mass_kg = 12")))
    assert robot.body.mass_kg == 12.0 and isinstance(robot.body.mass_kg, float)


def test_a_path_below_the_working_directory_is_shown_relative(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "robot.toml").write_text(_edited("radius_m = 0.0762", "radius_m = -1.0"))
    with pytest.raises(RobotConfigError) as caught:
        load_robot(tmp_path / "config" / "robot.toml")
    assert str(caught.value) == "config/robot.toml: wheels.radius_m = -1.0 is out of range 0.01-0.5 m"


def test_a_servo_range_off_0_254_with_one_span_both_ways_loads():
    data = load_robot().to_dict()
    data["servo"].update(neutral=100, min_target=40, max_target=160)
    servo = robot_from_dict(data).servo
    assert (servo.cw_span_steps, servo.ccw_span_steps) == (60, 60)
