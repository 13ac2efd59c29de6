"""`kiwi run --cloud URL`: the robot's side of the split around one control run; nothing in the loop waits on the network.

Before the motors start (bounded by --cloud-wait-s): the map (used, or uploaded), the latest
roadmap and a route from where the robot stands to the goal, the PDC's gains, the adaptation
session. In the loop: the route and the sonar avoidance, echo points handed to the client, the
cloud's answers read from the background threads. Without a plan in time the robot takes the
straight line to the goal with avoidance; when the route runs out it stops.
"""
from __future__ import annotations

import gc
import math
import os
import sys
import time

from host.commands import CliError


def _cloud_controller(args, robot, cfg, token):
    from host.cloud.adapt_client import AdaptStream
    from host.cloud.gains_client import GainsFetch
    from host.cloud.robot_control import CloudTuned, cloud_adapted_fapc
    from host.control.pdc import PdcController, synthesize
    from host.eval.cases import make_controller

    if args.controller == "pdc":
        fetch = GainsFetch(args.cloud, robot, cfg, token).start()
        answer = fetch.wait(min(args.cloud_wait_s, 3.0))  # before the loop; later answers are taken in it
        inner = PdcController(robot, cfg, gains=answer.gains if answer else synthesize(robot, cfg)[0])
        return CloudTuned(inner, robot, cfg, gains=fetch), fetch, None
    if args.adapt == "cloud":
        stream = AdaptStream(args.cloud, robot, cfg, token).start()
        return CloudTuned(cloud_adapted_fapc(robot, cfg), robot, cfg, adapt=stream), None, stream
    return make_controller(args.controller, robot, cfg), None, None


def _route(args, robot, cfg, token, speed, accel, info):
    """(origin, reference, planner_factory, client) for --route roadmap; the robot stands at the map's start."""
    from host.cloud.client import CloudClient
    from host.cloud.robot_map import MapError, ensure_map, local_world, parse_map
    from host.cloud.robot_route import CloudRoute, route_path, straight
    from host.commands.run import load_reference
    from host.control.session import placed
    from host.planner.avoidance import AvoidancePlanner
    from host.planner.trajectory import from_path
    from sim_device.world import world_from_dict

    try:
        map_id, world = parse_map(args.map, args.port)
        planning = {"robot_radius_m": robot.body.radius_m, "margin_m": cfg["avoidance.margin_m"]}
        try:
            world_dict, info["map_source"] = ensure_map(args.cloud, token, map_id, world, planning, args.cloud_wait_s)
        except MapError as exc:
            if not exc.unreachable or world is None:
                raise
            world_dict, info["map_source"] = local_world(world), f"local world ({exc})"
    except MapError as exc:
        raise CliError(str(exc)) from None
    pose = world_dict.get("start", {})
    origin = (pose.get("x_m", 0.0), pose.get("y_m", 0.0), math.radians(pose.get("heading_deg", 0.0)))
    start = (origin[0], origin[1])
    if args.trajectory:
        goal = placed(load_reference(args.trajectory, speed, robot), origin)[1][-1]
    elif "goal" in world_dict or "track" in world_dict:
        goal = tuple((world_dict["goal"]["x_m"], world_dict["goal"]["y_m"]) if "goal" in world_dict
                     else world_dict["track"]["to"])
    else:
        raise CliError(f"map {map_id} has no [goal] or [track]: give --trajectory to route to its end")
    if math.dist(start, goal) < 0.05:
        raise CliError(f"the goal {goal} is where the robot stands: use --route trajectory to follow a closed path")
    client = CloudClient(args.cloud, map_id, token, use_websocket=True).start()
    t0 = time.monotonic()
    plan = client.wait_for_plan(start, goal, args.cloud_wait_s)
    info.update(map=map_id, goal=list(goal), plan_wait_s=round(time.monotonic() - t0, 3))
    if plan is not None and plan.ok:
        waypoints, info["route_source"] = plan.waypoints, f"cloud roadmap {plan.roadmap_version}"
        info.update(plan_waypoints=len(plan.waypoints), plan_query_ms=round(plan.query_ms, 2))
    else:
        why = plan.reason if plan is not None else f"no plan within {args.cloud_wait_s:g} s"
        waypoints, info["route_source"] = straight(start, goal), f"fallback: straight line ({why})"
    path = route_path(waypoints)
    info["route_length_m"] = round(sum(math.dist(a, b) for a, b in zip(path, path[1:])), 3)
    ox, oy, oh = origin
    c, s = math.cos(oh), math.sin(oh)
    local = [(c * (x - ox) + s * (y - oy), -s * (x - ox) + c * (y - oy)) for x, y in path]
    reference = from_path("route", local, speed, accel)
    # Echoes of mapped obstacles are filtered out only when the route was planned around them.
    known = world_from_dict(world_dict, f"map {map_id}") if info["route_source"].startswith("cloud") else None
    return origin, reference, lambda p: CloudRoute(AvoidancePlanner(robot, cfg, p, speed, accel), client, goal,
                                                   robot, known), client


def run_cloud(args, robot, cfg, speed, log):
    """Runs the session; returns (record, result extras, emulator, link summary)."""
    from host.cloud.robot_control import effective_b
    from host.cloud.robot_loop import LoopClock
    from host.commands.common import Progress, open_link, origin_pose
    from host.commands.run import _flat, load_reference
    from host.control.session import ControlSession
    from host.localization.wall_map import WallMap

    if args.adapt == "cloud" and args.controller != "fapc":
        raise CliError("--adapt cloud needs --controller fapc (the cloud estimates the FAPC's rule models)")
    token = args.cloud_token if args.cloud_token is not None else os.environ.get("KIWI_CLOUD_TOKEN") or None
    accel = robot.limits.max_accel_m_s2 / 2
    info, client, link = {"url": args.cloud, "adapt": args.adapt, "route": args.route}, None, None
    controller, fetch, stream = _cloud_controller(args, robot, cfg, token)
    switch = sys.getswitchinterval()
    try:
        # Everything that waits on the network comes before the link is opened: telemetry that
        # queued up meanwhile would be stale samples for the loop's first cycles.
        origin = None
        if args.route == "roadmap":
            origin, reference, factory, client = _route(args, robot, cfg, token, speed, accel, info)
        else:
            reference, factory = load_reference(args.trajectory or "line", speed, robot), None
        link = open_link(args, robot)
        emulator = getattr(link.port, "emulator", None)
        room = getattr(args, "room_world", None)
        if origin is None:
            origin = origin_pose(emulator, room)
        elif emulator is not None and math.dist(emulator.plant.pose[:2], origin[:2]) > 0.05:
            raise CliError(f"the map's start {origin[:2]} is not where the emulated robot stands "
                           f"{tuple(round(v, 3) for v in emulator.plant.pose[:2])}")
        clock = LoopClock(pace=emulator is not None and not args.no_pace)
        progress = Progress(reference.duration_s + 1.0, f"run {args.controller} (cloud)")
        speeds = []

        def on_sample(row, command, m):
            clock(row, command, m)
            log.write(_flat(row))
            progress.update(m.t_s)
            if "v_hat" in command.info:
                speeds.append(command.info["v_hat"])

        session = ControlSession(link, robot, controller, reference, cfg, origin, emulator=emulator,
                                 on_sample=on_sample, planner_factory=factory,
                                 wall_map=WallMap.from_world(room) if room is not None else None)
        # The background threads must not hold the loop off for a whole 5 ms GIL slice.
        sys.setswitchinterval(0.0005)
        gc.collect()
        gc.freeze()
        started = time.monotonic()
        try:
            record = session.run()
        finally:
            progress.close()
    except BaseException:
        for worker in (fetch, stream, client):
            if worker is not None:
                worker.stop()
        raise
    finally:
        sys.setswitchinterval(switch)
        gc.unfreeze()
        if link is not None:
            summary = link.summary()
            link.close()
    info["loop"] = clock.figures(record, robot.link.telemetry_period_s)
    _finish(info, session, client, fetch, stream, controller)
    if speeds:
        info["effective_b"] = effective_b(controller, cfg, speeds, stream, started)
    return record, reference, info, emulator, summary


def _finish(info, session, client, fetch, stream, controller) -> None:
    planner = session.planner
    if planner is not None:
        info.update(echo_points=len(planner.hits), known_echoes=planner.known_echoes, reported_points=planner.reported,
                    detours=sum(e.kind == "detour" for e in planner.events), stopped=planner.stopped,
                    repairs=planner.repairs, repair_ms=[round(v, 1) for v in planner.repair_ms])
    if client is not None:
        # The motors are stopped: the echoes still queued get a moment (bounded) to reach the service.
        deadline = time.monotonic() + 2.0
        while client.status().reports_pending and client.status().connected and time.monotonic() < deadline:
            time.sleep(0.05)
        status = client.status()
        client.stop(2.0)
        keys = ("roadmaps_accepted", "reports_sent", "reports_dropped", "network", "plans", "edges_pruned")
        info["client"] = dict(state=status.state, roadmap_version=status.roadmap_version, map_version=status.map_version,
                              reports_pending=status.reports_pending, **{k: status.counters[k] for k in keys})
    if fetch is not None:
        fetch.stop()
        r = fetch.result
        info["gains"] = dict(from_cloud=r is not None, taken_at_s=controller.gains_from_cloud_at_s, error=fetch.error,
                             round_trip_s=round(r.round_trip_s, 3) if r else None,
                             synthesis_s=round(r.synthesis_s, 4) if r else None)
    if stream is not None:
        stream.stop()
        from host.cloud.adapt_client import supported_b

        est, nominal_b = stream.latest, controller.nominal.b
        info["adaptation"] = dict(session=stream.session, error=stream.error, **stream.counters,
                                  version=est.version if est else None,
                                  b_over_nominal=[round(b / nominal_b, 3) for b in supported_b(est)] if est else None,
                                  dead_zone=[round(d, 4) for d in est.dead_zone] if est else None)

