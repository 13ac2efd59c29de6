"""The FastAPI app of `kiwi ui`: the page and its assets (all served here, no CDN), the world, the WebSocket."""
from __future__ import annotations

import asyncio
import urllib.parse
from pathlib import Path

from fastapi import FastAPI, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from host.ui.auth import TokenAuth
from host.ui.hub import Client, Hub
from host.ui.protocol import MessageError, parse_message
from host.ui.runner import FRAME_PERIOD_S

STATIC = Path(__file__).with_name("static")


def world_view(world, robot, emulated: bool) -> dict:
    """What the page draws before any run: the grid's extent, walls, the robot at its start, a
    known room's obstacles, and (in the emulator, behind a toggle) the true ones."""
    sonar = robot.sonar
    view = dict(robot=dict(radius_m=robot.body.radius_m, sonar_angles_rad=list(sonar.angles_rad),
                           sonar_mount_m=sonar.mount_radius_m, sonar_cone_deg=sonar.cone_deg,
                           sonar_max_m=sonar.max_range_m, max_speed_m_s=robot.limits.max_speed_m_s,
                           max_yaw_rate_rad_s=robot.limits.max_yaw_rate_rad_s),
                emulated=emulated, name=None, bounds=dict(x_min_m=-3.0, x_max_m=3.0, y_min_m=-2.0, y_max_m=2.0),
                start=[0.0, 0.0, 0.0], walls=[], true_obstacles=[], mapped_obstacles=[])
    if world is None:
        return view
    view.update(name=world.name, start=[world.start.x_m, world.start.y_m, world.start.heading_rad],
                walls=[[w.x1_m, w.y1_m, w.x2_m, w.y2_m] for w in world.walls]
                + [list(s) for s in (world.bounds.segments() if world.bounds and world.bounds.walls_at_bounds else ())])
    if world.bounds is not None:
        b = world.bounds
        view["bounds"] = dict(x_min_m=b.x_min_m, x_max_m=b.x_max_m, y_min_m=b.y_min_m, y_max_m=b.y_max_m)
    obstacles = ([[c.x_m, c.y_m, c.radius_m] for c in world.circles]
                 + [dict(polygon=[list(p) for p in poly.points]) for poly in world.polygons])
    # The emulator's world is the truth the robot cannot see; a room given to a real robot is its map.
    view["true_obstacles" if emulated else "mapped_obstacles"] = obstacles
    return view


def _same_origin(websocket: WebSocket) -> bool:
    """A browser always sends Origin: refuse another site's page (cross-site WebSocket hijacking)."""
    origin = websocket.headers.get("origin")
    if origin is None:
        return True
    return urllib.parse.urlsplit(origin).netloc == websocket.headers.get("host")


def create_app(host, robot, world, emulated: bool, token: str | None = None) -> FastAPI:
    app = FastAPI(title="kiwi ui", docs_url=None, redoc_url=None, openapi_url=None)
    hub = Hub(host, robot, tuple(world_view(world, robot, emulated)["start"]))
    view = world_view(world, robot, emulated)
    app.state.hub, app.state.host = hub, host

    @app.get("/")
    def index():
        return FileResponse(STATIC / "index.html", headers={"cache-control": "no-store"})

    @app.get("/api/world")
    def get_world():
        return JSONResponse(view)

    @app.get("/api/run")
    def get_run():
        return JSONResponse(dict(state=host.state, run=host.run_id, summary=host.summary))

    @app.get("/api/run/log.jsonl")
    def get_log():
        if host.log_path is None or host.state != "idle" or not host.log_path.exists():
            return Response("no finished run yet\n", status_code=404, media_type="text/plain")
        return FileResponse(host.log_path, media_type="application/x-ndjson", filename=f"kiwi-run{host.run_id}.jsonl")

    @app.get("/api/run/plot.png")
    async def get_plot():
        outcome = host.outcome
        if outcome is None or host.state != "idle":
            return Response("no finished run yet\n", status_code=404, media_type="text/plain")
        from host.ui.plot_run import plot_outcome

        path = host.log_path.with_suffix(".png")
        if not path.exists():
            await asyncio.to_thread(plot_outcome, path, outcome, robot)
        return FileResponse(path, media_type="image/png", filename=f"kiwi-run{host.run_id}.png")

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.websocket("/ws")
    async def ws(websocket: WebSocket):
        if not _same_origin(websocket):
            await websocket.close(code=1008, reason="another site's page may not drive this robot")
            return
        await websocket.accept()
        client = Client(send=websocket.send_json)
        hub.join(client)
        await websocket.send_json(dict(type="hello", role=client.role, world=view))
        sender = asyncio.create_task(_stream(hub, client))
        try:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    break
                text = message.get("text")
                try:
                    parsed = parse_message(text if text is not None else message.get("bytes", b""))
                except MessageError as exc:
                    await websocket.send_json(dict(type="error", message=str(exc)))
                    continue
                answer = await hub.handle(client, parsed)
                if answer is not None:
                    await websocket.send_json(answer)
        except WebSocketDisconnect:
            pass
        finally:
            hub.leave(client)
            sender.cancel()

    app.add_middleware(TokenAuth, token=token)
    return app


async def _stream(hub: Hub, client: Client) -> None:
    """Newest frame only (a slow page skips frames, it never queues them), then events and status."""
    host = hub.host
    try:
        while True:
            await asyncio.sleep(FRAME_PERIOD_S / 2)
            if client.sent_track != hub.track_version and hub.track_points is not None:
                client.sent_track = hub.track_version
                await client.send(dict(type="track", points=[[round(x, 4), round(y, 4)] for x, y in hub.track_points]))
            if client.sent_run != host.run_id:
                client.sent_run, client.sent_seq, client.sent_events = host.run_id, 0, 0
            state = (host.state, client.role, host.summary is not None)
            if state != client.sent_state:
                client.sent_state = state
                await client.send(dict(type="status", state=host.state, role=client.role, run=host.run_id,
                                       summary=host.summary, driver_present=hub.driver is not None))
            frame = host.frame
            if frame is not None and frame["run"] == host.run_id and frame["seq"] != client.sent_seq:
                client.sent_seq = frame["seq"]
                await client.send(frame)
            events = host.events
            if len(events) > client.sent_events:
                new, client.sent_events = events[client.sent_events:], len(events)
                await client.send(dict(type="events", run=host.run_id, items=new))
    except asyncio.CancelledError:
        pass
    except Exception:  # the socket went away; the receiving side ends the client
        pass
