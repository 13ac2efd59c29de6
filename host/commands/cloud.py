"""`kiwi cloud serve`: the roadmap service (HTTP + WebSocket, OpenAPI at /docs and /openapi.json)."""
from __future__ import annotations

import gc
import os
import re
import sys
from pathlib import Path

from host.commands import CliError
from host.commands.common import finite
from host.textfile import load_toml


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "cloud", help="the cloud service: maps and periodically precomputed roadmaps",
        description="The cloud side of the robot/cloud split (docs/cloud.md).")
    sub = parser.add_subparsers(dest="cloud_command", required=True, metavar="ACTION")
    serve = sub.add_parser("serve", help="serve the HTTP and WebSocket API",
                           description="Serve maps and their roadmaps. Binds to 127.0.0.1 unless told otherwise: "
                                       "a loopback address (127.0.0.0/8, ::1, localhost) may go without a token; "
                                       "any other needs one.")
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to bind (default 127.0.0.1; beyond loopback a token is required)")
    serve.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    serve.add_argument("--token", default=None,
                       help="require 'Authorization: Bearer TOKEN' on every request (default: $KIWI_CLOUD_TOKEN); "
                            "16 or more random characters of A-Z a-z 0-9 -._~+/ (e.g. python -c "
                            "'import secrets; print(secrets.token_urlsafe(24))')")
    serve.add_argument("--state-dir", default=None, metavar="DIR", help="keep maps here across restarts")
    serve.add_argument("--map", action="append", default=[], metavar="[ID=]WORLD",
                       help="load a scenario name or world TOML file as a map at start (repeatable)")
    serve.add_argument("--refresh-s", type=float, default=60.0,
                       help="recompute every map's roadmap this often (default 60 s)")
    serve.add_argument("--max-precomputes", type=int, default=1, help="roadmaps computed at once (default 1)")
    serve.add_argument("--request-timeout-s", type=float, default=10.0,
                       help="longest a request may take, body upload included (default 10 s)")
    serve.add_argument("--head-timeout-s", type=float, default=10.0,
                       help="a connection's request head must be complete within this (default 10 s)")
    serve.add_argument("--idle-timeout-s", type=float, default=2.0,
                       help="a new connection that sends nothing for this long is closed (default 2 s)")
    serve.add_argument("--inject-latency-ms", type=float, default=0.0,
                       help="test/dev: delay every response by this many ms")
    serve.add_argument("--log-level", default="info", choices=("debug", "info", "warning", "error"))
    serve.set_defaults(func=run)
    return parser


def _preload(specs: list[str]) -> tuple[tuple[str, dict], ...]:
    from host.world.load import scenario_path

    maps = []
    for spec in specs:
        map_id, _, world = spec.rpartition("=")
        path = scenario_path(world)
        map_id = map_id or Path(world).stem
        if not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", map_id):
            raise CliError(f"--map {spec}: the map id {map_id!r} must be 1-64 letters, digits, '_' or '-'")
        maps.append((map_id, load_toml(path, f"--map {spec}: {path}", CliError)))
    return tuple(maps)


def run(args) -> int:
    from host.cloud.service.config import ServiceConfig, is_loopback, weak_token_reason
    from host.cloud.service.limits import LimitError
    from host.cloud.service.store import StateError

    source = "--token" if args.token is not None else "KIWI_CLOUD_TOKEN"
    token = args.token if args.token is not None else os.environ.get("KIWI_CLOUD_TOKEN") or None
    if token is not None and (reason := weak_token_reason(token)):
        raise CliError(f"{source}: {reason}")
    if not is_loopback(args.host) and not token:
        raise CliError(f"refusing to listen on {args.host} without a token: anyone who reaches it could change "
                       "the maps (give --token or KIWI_CLOUD_TOKEN, or bind a loopback address such as 127.0.0.1)")
    finite("--port", args.port, 0, 65535)
    finite("--refresh-s", args.refresh_s, 1, 86400, "s")
    finite("--max-precomputes", args.max_precomputes, 1, 16)
    finite("--inject-latency-ms", args.inject_latency_ms, 0, 10000, "ms")
    finite("--request-timeout-s", args.request_timeout_s, 0.1, 600, "s")
    finite("--head-timeout-s", args.head_timeout_s, 0.1, 600, "s")
    finite("--idle-timeout-s", args.idle_timeout_s, 0.1, 600, "s")
    config = ServiceConfig(host=args.host, port=args.port, token=token,
                           state_dir=Path(args.state_dir) if args.state_dir else None, refresh_s=args.refresh_s,
                           inject_latency_ms=args.inject_latency_ms, request_timeout_s=args.request_timeout_s,
                           head_timeout_s=args.head_timeout_s,
                           idle_timeout_s=args.idle_timeout_s, max_concurrent_precomputes=args.max_precomputes,
                           preload_maps=_preload(args.map))
    from host.cloud.service.server import serve

    try:
        serve(config, args.log_level)
    except (LimitError, StateError) as exc:
        raise CliError(str(exc)) from None
    except KeyboardInterrupt:
        pass
    except SystemExit as exc:  # uvicorn exits 1 when it cannot bind the port
        if exc.code:
            raise CliError(f"cannot listen on {args.host}:{args.port}") from None
    sys.stderr.write("kiwi cloud: stopped\n")
    # The interpreter's exit would scan every object the imports left (scipy and the rest) for
    # cycles: 0.56 s of a stop's 2 s budget, measured; frozen, it is skipped (0.04 s).
    gc.freeze()
    return 0
