"""The robot's description from config/robot.toml, checked for keys, types, units and ranges."""
from __future__ import annotations

import math
import os
import pathlib
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

DEFAULT_PATH = pathlib.Path(__file__).resolve().parent.parent / "config" / "robot.toml"


class RobotConfigError(ValueError):
    """A problem in the robot description; the message is one line naming the file and the key."""


def _spec(kind: str, lo: float, hi: float, unit: str, length: int | None = None, choices: tuple = ()):
    """A field whose TOML value has this kind ("float" or "int"), range, unit, list length and choices."""
    return field(metadata={"kind": kind, "lo": lo, "hi": hi, "unit": unit, "length": length, "choices": choices})


@dataclass(frozen=True)
class Body:
    mass_kg: float = _spec("float", 0.5, 200.0, "kg")
    radius_m: float = _spec("float", 0.05, 2.0, "m")
    shell_radius_m: float = _spec("float", 0.05, 2.0, "m")
    inertia_kg_m2: float = _spec("float", 0.001, 200.0, "kg m^2")


@dataclass(frozen=True)
class Wheels:
    angles_deg: tuple[float, float, float] = _spec("float", 0.0, 360.0, "deg", length=3)
    radius_m: float = _spec("float", 0.01, 0.5, "m")
    center_distance_m: float = _spec("float", 0.02, 2.0, "m")
    direction: tuple[int, int, int] = _spec("int", -1, 1, "", length=3, choices=(1, -1))

    @property
    def angles_rad(self) -> tuple[float, float, float]:
        return tuple(math.radians(a) for a in self.angles_deg)

    @property
    def circumference_m(self) -> float:
        return 2.0 * math.pi * self.radius_m


@dataclass(frozen=True)
class Encoder:
    counts_per_rev: int = _spec("int", 1, 100_000, "counts")


@dataclass(frozen=True)
class Motor:
    no_load_rpm: float = _spec("float", 1.0, 10_000.0, "rpm")
    time_constant_s: float = _spec("float", 0.001, 10.0, "s")
    dead_zone_steps: int = _spec("int", 0, 100, "steps")


@dataclass(frozen=True)
class Servo:
    neutral: int = _spec("int", 0, 254, "")
    min_target: int = _spec("int", 0, 254, "")
    max_target: int = _spec("int", 0, 254, "")

    @property
    def ccw_span_steps(self) -> int:
        """Steps from neutral to full counter-clockwise speed (targets above neutral)."""
        return self.max_target - self.neutral

    @property
    def cw_span_steps(self) -> int:
        """Steps from neutral to full clockwise speed (targets below neutral)."""
        return self.neutral - self.min_target


@dataclass(frozen=True)
class Sonar:
    angles_deg: tuple[float, ...] = _spec("float", 0.0, 360.0, "deg", length=6)
    mount_radius_m: float = _spec("float", 0.01, 2.0, "m")
    cone_deg: float = _spec("float", 1.0, 60.0, "deg")
    min_range_m: float = _spec("float", 0.0, 10.0, "m")
    max_range_m: float = _spec("float", 0.1, 10.0, "m")
    spacing_s: float = _spec("float", 0.001, 1.0, "s")
    temperature_c: float = _spec("float", -40.0, 85.0, "degC")

    @property
    def angles_rad(self) -> tuple[float, ...]:
        return tuple(math.radians(a) for a in self.angles_deg)

    @property
    def speed_of_sound_m_s(self) -> float:
        # PING))) datasheet: c = 331.5 + 0.6 T(degC) m/s.
        return 331.5 + 0.6 * self.temperature_c


@dataclass(frozen=True)
class Link:
    baud: int = _spec("int", 300, 2_000_000, "baud")
    telemetry_period_s: float = _spec("float", 0.001, 0.1, "s")
    command_timeout_s: float = _spec("float", 0.01, 10.0, "s")

    @property
    def byte_time_s(self) -> float:
        # 8N1: a start bit, eight data bits and a stop bit per byte.
        return 10.0 / self.baud


@dataclass(frozen=True)
class Limits:
    max_speed_m_s: float = _spec("float", 0.01, 10.0, "m/s")
    max_accel_m_s2: float = _spec("float", 0.01, 100.0, "m/s^2")
    max_yaw_rate_rad_s: float = _spec("float", 0.01, 100.0, "rad/s")
    max_track_length_m: float = _spec("float", 0.1, 1e6, "m")


@dataclass(frozen=True)
class Robot:
    body: Body
    wheels: Wheels
    encoder: Encoder
    motor: Motor
    servo: Servo
    sonar: Sonar
    link: Link
    limits: Limits

    @property
    def max_wheel_speed_m_s(self) -> float:
        """Wheel surface speed at the motor's no-load speed."""
        return self.motor.no_load_rpm / 60.0 * self.wheels.circumference_m

    @property
    def meters_per_count(self) -> float:
        """Wheel surface travel per encoder count."""
        return self.wheels.circumference_m / self.encoder.counts_per_rev

    def to_dict(self) -> dict:
        """The description as plain TOML-shaped values, for building variants with robot_from_dict."""
        data = {}
        for table in fields(self):
            section = getattr(self, table.name)
            data[table.name] = {}
            for key in fields(section):
                value = getattr(section, key.name)
                data[table.name][key.name] = list(value) if isinstance(value, tuple) else value
        return data


_TABLES: dict[str, type] = {
    "body": Body, "wheels": Wheels, "encoder": Encoder, "motor": Motor,
    "servo": Servo, "sonar": Sonar, "link": Link, "limits": Limits,
}


def _show(value) -> str:
    """A value as it would appear in TOML, on one line."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "a table"
    return " ".join(repr(value).split())


def _range_text(meta) -> str:
    unit = f" {meta['unit']}" if meta["unit"] else ""
    separator = " to " if meta["lo"] < 0 else "-"
    return f"{meta['lo']:g}{separator}{meta['hi']:g}{unit}"


def _scalar(value, meta, shown_key: str, fail):
    """One number checked for type and range; returns it as float or int."""
    kind = meta["kind"]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind == "int" and isinstance(value, float)):
        wanted = "an integer" if kind == "int" else "a number"
        fail(f"{shown_key} = {_show(value)} must be {wanted}")
    if meta["choices"] and value not in meta["choices"]:
        fail(f"{shown_key} = {_show(value)} must be {' or '.join(str(c) for c in meta['choices'])}")
    # NaN fails both comparisons, so it is reported as out of range.
    if not meta["lo"] <= value <= meta["hi"]:
        fail(f"{shown_key} = {_show(value)} is out of range {_range_text(meta)}")
    return float(value) if kind == "float" else value


def _table(cls, data, name: str, fail):
    values = {}
    known = [f.name for f in fields(cls)]
    # Unknown names first: a misspelt key is both unknown and missing, and the typo is the news.
    for key in data:
        if key not in known:
            fail(f"{name}.{key} is not a known key of [{name}] (known: {', '.join(known)})")
    for key in known:
        if key not in data:
            fail(f"{name}.{key} is missing")
    for f in fields(cls):
        meta, value, key = f.metadata, data[f.name], f"{name}.{f.name}"
        if meta["length"] is None:
            values[f.name] = _scalar(value, meta, key, fail)
            continue
        if not isinstance(value, (list, tuple)):
            fail(f"{key} = {_show(value)} must be a list of {meta['length']} numbers")
        if len(value) != meta["length"]:
            fail(f"{key} = {_show(value)} must have {meta['length']} entries, not {len(value)}")
        values[f.name] = tuple(_scalar(v, meta, f"{key}[{i}]", fail) for i, v in enumerate(value))
    return cls(**values)


def _wheel_jacobian_det_per_m(angles_deg) -> float:
    """det of the rows [-sin a, cos a, 1]; zero when the twist cannot be recovered from wheel speeds."""
    rows = [(-math.sin(math.radians(a)), math.cos(math.radians(a)), 1.0) for a in angles_deg]
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _check_consistency(robot: Robot, fail) -> None:
    body, wheels, motor, servo, sonar, link = robot.body, robot.wheels, robot.motor, robot.servo, robot.sonar, robot.link
    if body.shell_radius_m > body.radius_m:
        fail(f"body.shell_radius_m = {body.shell_radius_m!r} exceeds body.radius_m = {body.radius_m!r}")
    # Three wheels 120 degrees apart give |det| = 2.6; below 0.1 odometry would amplify count noise ~25x more.
    if abs(_wheel_jacobian_det_per_m(wheels.angles_deg)) < 0.1:
        fail(f"wheels.angles_deg = {_show(wheels.angles_deg)} make the wheel Jacobian (nearly) singular: "
             "the twist cannot be recovered from the wheel speeds")
    if not servo.min_target < servo.neutral < servo.max_target:
        fail(f"servo.neutral = {servo.neutral} must lie strictly between servo.min_target = {servo.min_target} "
             f"and servo.max_target = {servo.max_target}")
    # One span both ways: the controllers' wheel model is linear in one command u in [-1, 1]
    # (target = neutral + u * span, its slow rule spanning both directions), as is the emulator's
    # motor; an asymmetric range would give each direction its own gain (docs/kinematics.md).
    if servo.ccw_span_steps != servo.cw_span_steps:
        fail(f"servo.neutral = {servo.neutral} must lie midway between servo.min_target = {servo.min_target} "
             f"and servo.max_target = {servo.max_target} (one span for both directions; here "
             f"{servo.cw_span_steps} steps below and {servo.ccw_span_steps} above)")
    usable = servo.ccw_span_steps
    if motor.dead_zone_steps >= usable:
        fail(f"motor.dead_zone_steps = {motor.dead_zone_steps} leaves no usable servo range "
             f"(must be below {usable} steps)")
    if sonar.min_range_m >= sonar.max_range_m:
        fail(f"sonar.min_range_m = {sonar.min_range_m!r} must be below sonar.max_range_m = {sonar.max_range_m!r}")
    # The MCU stops the motors after command_timeout_s; commands come at most once a period.
    if link.command_timeout_s <= link.telemetry_period_s:
        fail(f"link.command_timeout_s = {link.command_timeout_s!r} must exceed "
             f"link.telemetry_period_s = {link.telemetry_period_s!r}")


def robot_from_dict(data, source: str = "<dict>") -> Robot:
    """Build and validate a Robot from TOML-shaped data; errors name `source` and the key."""
    def fail(message: str):
        raise RobotConfigError(f"{source}: {message}")

    if not isinstance(data, Mapping):
        fail(f"expected tables {', '.join(_TABLES)}, got {_show(data)}")
    for name in data:
        if name not in _TABLES:
            fail(f"{name} is not a known table (known: {', '.join(_TABLES)})")
    for name in _TABLES:
        if name not in data:
            fail(f"table [{name}] is missing")
    tables = {}
    for name, cls in _TABLES.items():
        if not isinstance(data[name], Mapping):
            fail(f"{name} = {_show(data[name])} must be a table [{name}]")
        tables[name] = _table(cls, data[name], name, fail)
    robot = Robot(**tables)
    _check_consistency(robot, fail)
    return robot


def _syntax_error_text(error: tomllib.TOMLDecodeError, text: str) -> str:
    """tomllib's message plus the offending line, which names the key (e.g. for a duplicate)."""
    message = " ".join(str(error).split())
    position = re.search(r"at line (\d+)", message)
    lines = text.splitlines()
    if position and 1 <= int(position.group(1)) <= len(lines):
        line = lines[int(position.group(1)) - 1].strip()
        if line:
            message += f": {line[:60]}"
    return message


def _display_name(path: pathlib.Path) -> str:
    """The path relative to the working directory when it lies below it, as users typed it."""
    try:
        return os.path.relpath(path) if path.resolve().is_relative_to(pathlib.Path.cwd()) else str(path)
    except (OSError, ValueError):
        return str(path)


def load_robot(path: str | os.PathLike | None = None) -> Robot:
    """Load and validate the robot description (default: the repository's config/robot.toml)."""
    from host.textfile import parse_toml, read_text

    path = pathlib.Path(path) if path is not None else DEFAULT_PATH
    name = _display_name(path)
    text = read_text(path, name, RobotConfigError)
    data = parse_toml(text, name, RobotConfigError, lambda error: _syntax_error_text(error, text))
    return robot_from_dict(data, source=name)
