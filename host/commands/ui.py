"""`kiwi ui`: the live web page for the robot: draw a track, run it with avoidance, watch it, stop it."""
from __future__ import annotations

import os

from host.commands import CliError
from host.commands.common import finite, load_world_option

DEFAULT_PORT = "emu://two_obstacles"


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "ui", help="serve the live web page: drawing, run control, live view (docs/ui.md)",
        description="Serve a web page that draws a track, runs it through the same run assembly as kiwi run "
                    "(with sonar avoidance) and shows the robot live. Bound to 127.0.0.1 unless --host says "
                    "otherwise; any other address needs a token.")
    parser.add_argument("--port", default=DEFAULT_PORT, metavar="URL",
                        help=f"the robot: a serial device, pyserial URL, or emu://WORLD (default {DEFAULT_PORT}, "
                             "paced in real time)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--http-port", type=int, default=8080, metavar="N", help="TCP port of the page (default 8080)")
    parser.add_argument("--token", default=None,
                        help="required for a non-loopback --host, at least 16 characters (default $KIWI_UI_TOKEN)")
    parser.add_argument("--room", default=None, metavar="WORLD",
                        help="a real robot's room (world file or scenario name): drawn on the page and localized in")
    parser.add_argument("--robot", default=None, metavar="FILE", help="robot description (default config/robot.toml)")
    parser.add_argument("--controller-config", default=None, metavar="FILE", help="default config/controller.toml")
    parser.add_argument("--no-pace", action="store_true",
                        help="with an emu:// port, run the emulator as fast as it goes instead of in real time")
    parser.set_defaults(func=run)
    return parser


def build(args):
    """The app and its address for these options, or CliError naming the bad one."""
    from host.control.config import load_controller_config
    from host.robot import load_robot
    from host.ui.app import create_app
    from host.cloud.service.config import is_loopback
    from host.ui.auth import MIN_TOKEN_CHARS
    from host.ui.runner import RunHost

    finite("--http-port", args.http_port, 0, 65535)
    token = args.token if args.token is not None else os.environ.get("KIWI_UI_TOKEN") or None
    if not is_loopback(args.host) and not token:
        raise CliError(f"refusing to listen on {args.host} without a token: anyone who reaches it could drive "
                       "the robot (give --token or KIWI_UI_TOKEN, or bind 127.0.0.1)")
    if token is not None and len(token) < MIN_TOKEN_CHARS:
        raise CliError(f"the token must be at least {MIN_TOKEN_CHARS} characters")
    robot = load_robot(args.robot)
    cfg = load_controller_config(args.controller_config)
    emulated = args.port.startswith("emu://")
    world = _emulated_world(args.port) if emulated else None
    room = load_world_option("--room", args.room) if args.room else None
    host = RunHost(robot, cfg, args.port, pace=not args.no_pace, room=room)
    return create_app(host, robot, world if emulated else room, emulated, token), token


def _emulated_world(port: str):
    from serial import SerialException

    from sim_device.emulator import resolve_world
    from sim_device.protocol_emu import config_from_url

    try:
        return resolve_world(config_from_url(port).world)
    except (SerialException, OSError, ValueError) as exc:
        raise CliError(f"--port {port}: {exc}") from None


def run(args) -> int:
    from host.ui.server import serve

    import socket

    app, token = build(args)
    try:  # one line for a port in use, before uvicorn would log its own and exit
        socket.create_server((args.host, args.http_port)).close()
    except OSError as exc:
        raise CliError(f"cannot listen on {args.host}:{args.http_port}: {exc.strerror or exc}") from None
    shown = f"[{args.host}]" if ":" in args.host else args.host
    url = f"http://{shown}:{args.http_port}/" + (f"?token={token}" if token else "")
    print(f"kiwi ui: open {url}  (robot: {args.port}; Ctrl-C ends)", flush=True)
    try:
        serve(app, args.host, args.http_port)
    finally:  # the server is gone: whatever runs stops with the motors stopped, not with the process
        app.state.host.stop("kiwi ui ended")
        app.state.host.wait(5)
    return 0
