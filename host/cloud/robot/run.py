"""The robot's side of a cloud run (host/run/assemble.py runs it): before the motors, in the loop, after.

Before the motors start (bounded by the wait): the map (used, or uploaded), the latest roadmap
and a route from where the robot stands to the goal, the PDC's gains, the adaptation session.
In the loop: the route and the sonar avoidance, echo points handed to the client, the cloud's
answers read from the background threads; nothing in the loop waits on the network. A service
that does not answer, or no route in time, refuses the run before the motors start (a run that
drove something other than what was asked is no success), unless the run asked for the
fallback: then the robot takes the straight line to the goal with avoidance, and `info
["fallback"]` says why. When the route runs out it stops.
"""
from __future__ import annotations

import contextlib
import gc
import math
import sys
import time

from host.run.spec import RunError


_NOTHING_DRIVEN = "nothing driven (--cloud-fallback drives the straight line to the goal with avoidance instead)"


class CloudRobotRun:
    def __init__(self, spec):
        self.spec, self.options = spec, spec.cloud
        self.info = {"url": self.options.url, "adapt": self.options.adapt, "route": self.options.route}
        self.client = self.fetch = self.stream = self.controller = None
        self.clock = None
        self.speeds: list = []
        self.started = 0.0

    # ---- before the link opens -------------------------------------------------------------
    def prepare(self):
        """(controller, reference, planner factory, origin or None), the network's waits done."""
        from host.cloud.robot.loop_clock import LoopClock
        from host.planner.references import as_trajectory
        from host.run.avoid import avoidance_factory

        spec = self.spec
        self.controller = self._controller()
        try:
            if self.options.route == "roadmap":
                origin, reference, factory = self._route()
            else:
                # The track followed as without a cloud: with sonar avoidance unless the run says not.
                origin = None
                reference = as_trajectory(spec.reference, spec.speed_m_s, spec.robot)
                factory = avoidance_factory(spec)
        except BaseException:
            self.abort()
            raise
        self.clock = LoopClock(pace=self.options.pace and spec.port.startswith("emu://"))
        return self.controller, reference, factory, origin

    def _controller(self):
        from host.cloud.robot.adapt import AdaptStream
        from host.cloud.robot.control import CloudTuned, cloud_adapted_fapc
        from host.cloud.robot.gains import GainsFetch
        from host.control.controllers import make_controller
        from host.control.pdc import PdcController, synthesize

        spec, options = self.spec, self.options
        if spec.controller == "pdc":
            self.fetch = GainsFetch(options.url, spec.robot, spec.cfg, options.token).start()
            answer = self.fetch.wait(min(options.wait_s, 3.0))  # before the loop; later answers are taken in it
            inner = PdcController(spec.robot, spec.cfg, gains=answer.gains if answer else synthesize(spec.robot, spec.cfg)[0])
            return CloudTuned(inner, spec.robot, spec.cfg, gains=self.fetch)
        if options.adapt == "cloud":
            self.stream = AdaptStream(options.url, spec.robot, spec.cfg, options.token).start()
            return CloudTuned(cloud_adapted_fapc(spec.robot, spec.cfg), spec.robot, spec.cfg, adapt=self.stream)
        return make_controller(spec.controller, spec.robot, spec.cfg)

    def _route(self):
        """(origin, reference, planner factory) for the roadmap route; the robot stands at the map's start."""
        from host.cloud.robot.client import CloudClient
        from host.cloud.robot.maps import MapError, ensure_map, local_world, parse_map
        from host.cloud.robot.route import CloudRoute, route_path, straight
        from host.control.session import placed
        from host.planner.avoidance import AvoidancePlanner
        from host.planner.references import load_reference, run_accel_m_s2
        from host.planner.trajectory import from_path
        from host.world.load import world_from_dict

        spec, options, info = self.spec, self.options, self.info
        robot, cfg, speed = spec.robot, spec.cfg, spec.speed_m_s
        accel = run_accel_m_s2(robot)
        try:
            map_id, world = parse_map(options.map, spec.port)
            planning = {"robot_radius_m": robot.body.radius_m, "margin_m": cfg["avoidance.margin_m"]}
            try:
                world_dict, info["map_source"] = ensure_map(options.url, options.token, map_id, world, planning,
                                                            options.wait_s)
            except MapError as exc:
                if not exc.unreachable or world is None:
                    raise
                if not options.fallback:
                    raise MapError(f"{exc}: {_NOTHING_DRIVEN}") from None
                world_dict, info["map_source"] = local_world(world), f"local world ({exc})"
        except MapError as exc:
            raise RunError(str(exc)) from None
        pose = world_dict.get("start", {})
        origin = (pose.get("x_m", 0.0), pose.get("y_m", 0.0), math.radians(pose.get("heading_deg", 0.0)))
        start = (origin[0], origin[1])
        if options.route_to:
            goal = placed(load_reference(options.route_to, speed, robot), origin)[1][-1]
        elif "goal" in world_dict or "track" in world_dict:
            goal = tuple((world_dict["goal"]["x_m"], world_dict["goal"]["y_m"]) if "goal" in world_dict
                         else world_dict["track"]["to"])
        else:
            raise RunError(f"map {map_id} has no [goal] or [track]: give --trajectory to route to its end")
        if math.dist(start, goal) < 0.05:
            raise RunError(f"the goal {goal} is where the robot stands: use --route trajectory to follow a closed path")
        self.client = client = CloudClient(options.url, map_id, options.token, use_websocket=True).start()
        t0 = time.monotonic()
        plan = client.wait_for_plan(start, goal, options.wait_s)
        info.update(map=map_id, goal=list(goal), plan_wait_s=round(time.monotonic() - t0, 3))
        if plan is not None and plan.ok:
            waypoints, info["route_source"] = plan.waypoints, f"cloud roadmap {plan.roadmap_version}"
            info.update(plan_waypoints=len(plan.waypoints), plan_query_ms=round(plan.query_ms, 2))
        else:
            why = (f"the service at {options.url} found no route: {plan.reason}" if plan is not None else
                   f"no route from the service at {options.url} within {options.wait_s:g} s"
                   + (" (it does not answer)" if info["map_source"].startswith("local world") else ""))
            if not options.fallback:
                client.stop(2.0)
                self.client = None
                raise RunError(f"{why}: {_NOTHING_DRIVEN}")
            waypoints, info["route_source"] = straight(start, goal), f"fallback: straight line ({why})"
            info["fallback"] = why
        path = route_path(waypoints)
        info["route_length_m"] = round(sum(math.dist(a, b) for a, b in zip(path, path[1:])), 3)
        ox, oy, oh = origin
        c, s = math.cos(oh), math.sin(oh)
        local = [(c * (x - ox) + s * (y - oy), -s * (x - ox) + c * (y - oy)) for x, y in path]
        reference = from_path("route", local, speed, accel)
        # Echoes of mapped obstacles are filtered out only when the route was planned around them.
        known = world_from_dict(world_dict, f"map {map_id}") if info["route_source"].startswith("cloud") else None
        return origin, reference, lambda p: CloudRoute(AvoidancePlanner(robot, cfg, p, speed, accel), client, goal,
                                                       robot, known)

    def check_origin(self, emulator, origin) -> None:
        """The map's start must be where the emulated robot stands."""
        if emulator is not None and math.dist(emulator.plant.pose[:2], origin[:2]) > 0.05:
            raise RunError(f"the map's start {origin[:2]} is not where the emulated robot stands "
                           f"{tuple(round(v, 3) for v in emulator.plant.pose[:2])}")

    # ---- the loop ------------------------------------------------------------------------
    def on_sample(self, row, command, m) -> None:
        self.clock(row, command, m)
        if "v_hat" in command.info:
            self.speeds.append(command.info["v_hat"])

    @contextlib.contextmanager
    def loop(self):
        """The background threads must not hold the loop off for a whole 5 ms GIL slice, nor the
        collector for a full pass over the start-up's objects."""
        switch = sys.getswitchinterval()
        sys.setswitchinterval(0.0005)
        gc.collect()
        gc.freeze()
        self.started = time.monotonic()
        try:
            yield
        finally:
            sys.setswitchinterval(switch)
            gc.unfreeze()

    def abort(self) -> None:
        for worker in (self.fetch, self.stream, self.client):
            if worker is not None:
                worker.stop()

    # ---- after the motors stopped ----------------------------------------------------------
    def finish(self, record, session) -> dict:
        from host.cloud.robot.control import effective_b

        info = self.info
        info["loop"] = self.clock.figures(record, self.spec.robot.link.telemetry_period_s)
        self._finish_workers(session)
        if self.speeds:
            info["effective_b"] = effective_b(self.controller, self.spec.cfg, self.speeds, self.stream, self.started)
        return info

    def _finish_workers(self, session) -> None:
        info, client, fetch, stream, controller = self.info, self.client, self.fetch, self.stream, self.controller
        planner = session.planner
        if planner is not None:
            info.update(echo_points=len(planner.hits), detours=sum(e.kind == "detour" for e in planner.events),
                        stopped=planner.stopped)
        if hasattr(planner, "repairs"):  # the roadmap's CloudRoute; the trajectory route's planner has no cloud part
            info.update(known_echoes=planner.known_echoes, reported_points=planner.reported, repairs=planner.repairs,
                        repair_ms=[round(v, 1) for v in planner.repair_ms])
        if client is not None:
            # The motors are stopped: the echoes still queued get a moment (bounded) to reach the service.
            deadline = time.monotonic() + 2.0
            while client.status().reports_pending and client.status().connected and time.monotonic() < deadline:
                time.sleep(0.05)
            status = client.status()
            client.stop(2.0)
            keys = ("roadmaps_accepted", "reports_sent", "reports_dropped", "network", "plans", "edges_pruned")
            info["client"] = dict(state=status.state, roadmap_version=status.roadmap_version,
                                  map_version=status.map_version, reports_pending=status.reports_pending,
                                  **{k: status.counters[k] for k in keys})
        if fetch is not None:
            fetch.stop()
            r = fetch.result
            info["gains"] = dict(from_cloud=r is not None, taken_at_s=controller.gains_from_cloud_at_s,
                                 error=fetch.error, round_trip_s=round(r.round_trip_s, 3) if r else None,
                                 synthesis_s=round(r.synthesis_s, 4) if r else None)
        if stream is not None:
            stream.stop()
            from host.cloud.robot.adapt import supported_b

            est, nominal_b = stream.latest, controller.nominal.b
            info["adaptation"] = dict(session=stream.session, error=stream.error, **stream.counters,
                                      version=est.version if est else None,
                                      b_over_nominal=[round(b / nominal_b, 3) for b in supported_b(est)] if est else None,
                                      dead_zone=[round(d, 4) for d in est.dead_zone] if est else None)
