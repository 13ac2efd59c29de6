"""Options and helpers shared by the subcommands that talk to a robot over a port."""
from __future__ import annotations

import math
import sys
from pathlib import Path

from host.commands import CliError


def add_port_options(parser) -> None:
    parser.add_argument("--port", required=True, metavar="URL",
                        help="serial device or pyserial URL: /dev/rfcomm0, /dev/ttyUSB0, COM3, "
                             "socket://127.0.0.1:PORT, loop://, or emu://WORLD[?options] for the "
                             "in-process emulator in lockstep")
    parser.add_argument("--baud", type=int, default=None, metavar="BAUD",
                        help="link baud rate (default: the robot description's link.baud)")
    parser.add_argument("--robot", default=None, metavar="FILE",
                        help="robot description (default: config/robot.toml)")
    parser.add_argument("--timeout", type=float, default=1.0, metavar="SECONDS",
                        help="how long to wait for the identify answer, per attempt (default 1)")


def load_world_option(option: str, name: str):
    """The world of a --world/--room option (a scenario name or a file), or one clear line."""
    from host.world.load import WorldError, load_world, scenario_path

    try:
        return load_world(scenario_path(name))
    except (WorldError, OSError) as exc:
        raise CliError(f"{option} {name}: {exc}") from None


def finite(option: str, value: float, low: float, high: float, unit: str = "") -> float:
    if not math.isfinite(value) or not low <= value <= high:
        raise CliError(f"{option} = {value:g}{' ' + unit if unit else ''} must be within {low:g}-{high:g}")
    return value


def output_folder(option: str, path) -> Path:
    """The folder an option names for output, made now (with its parents) so that a run's results
    always have somewhere to go: one line if it cannot be."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise CliError(f"{option} {path}: is a file, not a folder") from None
    except OSError as exc:
        raise CliError(f"{option} {path}: cannot make the folder: {exc.strerror or exc}") from None
    return folder


def output_file(option: str, path, suffix: str | None = None) -> Path:
    """A file an option names for output, checked before anything runs: its suffix, not a
    directory, its folder made (as a log's is)."""
    target = Path(path)
    if suffix is not None and target.suffix.lower() != suffix:
        raise CliError(f"{option} {path} must end in {suffix}")
    if target.is_dir():
        raise CliError(f"{option} {path}: is a directory, not a file")
    output_folder(option, target.parent)
    return target


def check_link_options(args, robot) -> None:
    """--baud and --timeout, named in one line if out of range."""
    from host.run.spec import BAUD_RANGE, TIMEOUT_RANGE_S

    finite("--baud", args.baud if args.baud is not None else robot.link.baud, *BAUD_RANGE)
    finite("--timeout", args.timeout, *TIMEOUT_RANGE_S, "s")


def open_link(args, robot):
    """Opens and identifies the robot at --port (emu:// URLs are registered first)."""
    from host.run.assemble import open_link as open_robot_link

    check_link_options(args, robot)
    return open_robot_link(args.port, robot, args.baud, args.timeout)


class Progress:
    """A one-line progress display on stderr, updated at most every half second of wall time."""

    def __init__(self, total_s: float, label: str, enabled: bool = True):
        import time

        self._time = time.monotonic
        self.total_s, self.label = total_s, label
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def update(self, done_s: float, text: str = "", total_s: float | None = None) -> None:
        if total_s is not None:
            self.total_s = total_s
        now = self._time()
        if not self.enabled or now - self._last < 0.5:
            return
        self._last = now
        frac = max(0.0, min(1.0, done_s / self.total_s)) if self.total_s else 1.0
        bar = "#" * int(frac * 30)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {done_s:6.2f}/{self.total_s:.2f} s {text}   ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
