"""The `kiwi` command: one subcommand per module in host/commands; bad input gives one line and exit 2."""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMANDS = ("wheels", "info", "drive", "emulate", "run", "eval", "tune", "demo", "cloud", "study", "ui")


class _Parser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line on stderr (and the exit status 2)."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="kiwi", description="Host tools for the kiwi three-wheel omnidirectional robot.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"host.commands.{name}").add_parser(sub)
    return parser


def main(argv=None) -> int:
    from host.commands import CliError
    from host.control.config import ControllerConfigError
    from host.control.lmi import LmiInfeasible
    from host.link import LinkError
    from host.planner.trajectory import TrajectoryError
    from host.robot import RobotConfigError
    from host.world.load import WorldError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (CliError, LinkError, RobotConfigError, WorldError, ControllerConfigError, TrajectoryError,
            LmiInfeasible) as exc:
        sys.stderr.write(f"kiwi {args.command}: {exc}\n")
        return 2
    except BrokenPipeError:
        return 1
    except OSError as exc:
        # The net under every file and socket a command opens: the name and the reason, on one line.
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"kiwi {args.command}: {where}{exc.strerror or exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"kiwi {args.command}: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
