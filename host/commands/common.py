"""Options and helpers shared by the subcommands that talk to a robot over a port."""
from __future__ import annotations

import math
import sys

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
    from sim_device.world import WorldError, load_world, scenario_path

    try:
        return load_world(scenario_path(name))
    except (WorldError, OSError) as exc:
        raise CliError(f"{option} {name}: {exc}") from None


def origin_pose(emulator, room) -> tuple[float, float, float]:
    """Where the run starts: the emulated robot's pose, else the room's start, else the origin."""
    if emulator is not None:
        return emulator.plant.pose
    if room is not None:
        return (room.start.x_m, room.start.y_m, room.start.heading_rad)
    return (0.0, 0.0, 0.0)


def finite(option: str, value: float, low: float, high: float, unit: str = "") -> float:
    if not math.isfinite(value) or not low <= value <= high:
        raise CliError(f"{option} = {value:g}{' ' + unit if unit else ''} must be within {low:g}-{high:g}")
    return value


def open_link(args, robot):
    """Opens and identifies the robot at --port (emu:// URLs are registered first)."""
    import sim_device
    from host.link import Link

    sim_device.register()
    baud = args.baud if args.baud is not None else robot.link.baud
    finite("--baud", baud, 300, 2_000_000)
    finite("--timeout", args.timeout, 0.05, 60, "s")
    link = Link.open(args.port, baud)
    try:
        link.connect(timeout_s=args.timeout)
    except BaseException:
        link.close()
        raise
    return link


class Progress:
    """A one-line progress display on stderr, updated at most every half second of wall time."""

    def __init__(self, total_s: float, label: str, enabled: bool = True):
        import time

        self._time = time.monotonic
        self.total_s, self.label = total_s, label
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def update(self, done_s: float, text: str = "") -> None:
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
