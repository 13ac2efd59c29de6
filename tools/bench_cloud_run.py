"""Measures the robot/cloud split around control runs: gain synthesis, cloud-side adaptation on a gain mismatch, and
`kiwi run --cloud` on the two-obstacle world in real time under injected cloud latency, a killed and a dead service."""
from __future__ import annotations

import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from host.cloud.service.devserver import ServiceProcess, free_port  # noqa: E402
from host.cloud.shared.control_wire import config_to_dict  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.robot import load_robot  # noqa: E402
from host.world.load import load_world, scenario_path  # noqa: E402

KIWI = [sys.executable, "-m", "host.cli"]


def kiwi_json(*args) -> dict:
    result = subprocess.run([*KIWI, *args, "--json"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        raise RuntimeError(result.stderr.strip()[-500:])
    return json.loads(result.stdout)


def gains() -> None:
    from host.control.pdc import synthesize

    robot, cfg = load_robot(), load_controller_config()
    t0 = time.perf_counter()
    synthesize(robot, cfg)
    local_first = time.perf_counter() - t0
    local = []
    for _ in range(5):
        t0 = time.perf_counter()
        synthesize(robot, cfg)
        local.append(time.perf_counter() - t0)
    with ServiceProcess() as service, httpx.Client(base_url=service.url, timeout=30) as http:
        trips, solves, cached = [], [], []
        for i in range(8):
            c = config_to_dict(cfg)
            c["lyapunov"]["q"] = 1.0 + 0.01 * i  # other inputs each time: no cache
            t0 = time.perf_counter()
            answer = http.post("/v1/gains", json={"robot": robot.to_dict(), "controller": c}).json()
            trips.append(time.perf_counter() - t0)
            solves.append(answer["synthesis_s"])
        for _ in range(5):
            t0 = time.perf_counter()
            http.post("/v1/gains", json={"robot": robot.to_dict(), "controller": c})
            cached.append(time.perf_counter() - t0)
    ms = lambda xs: f"{1e3 * statistics.median(xs):.1f} ms"  # noqa: E731
    print(f"  local synthesize(): first {local_first * 1e3:.0f} ms (cvxpy import), then median {ms(local)}")
    print(f"  POST /v1/gains: first after start {trips[0] * 1e3:.0f} ms; then round trip median {ms(trips[1:])}, "
          f"solver in the worker median {ms(solves[1:])}; cached answer {ms(cached)}")


def circle_file(directory: Path) -> Path:
    path = directory / "circle.csv"
    path.write_text("x_m,y_m\n" + "".join(f"{0.4 * math.sin(math.radians(i)):.4f},"
                                         f"{0.4 * (1 - math.cos(math.radians(i))):.4f}\n" for i in range(0, 361, 3)))
    return path


def adaptation(directory: Path) -> None:
    cases = [("circle r 0.4 m, 0.4 m/s", str(circle_file(directory)), "0.4", 0.6),
             ("ellipse, 0.3 m/s", "ellipse", "0.3", 0.6), ("line 2 m, 0.3 m/s", "line", "0.3", 0.6),
             ("ellipse, 0.3 m/s", "ellipse", "0.3", 1.0)]
    with ServiceProcess() as service:
        for label, trajectory, speed, gain in cases:
            for mode in ("robot", "cloud"):
                # The adaptation alone, on open floor: without the avoidance's weave of the heading.
                out = kiwi_json("run", "--port", f"emu://empty?gain={gain}&seed=1", "--trajectory", trajectory,
                                "--speed", speed, "--route", "trajectory", "--cloud", service.url, "--adapt", mode,
                                "--no-avoid")
                eff, loop = out["cloud"]["effective_b"], out["cloud"]["loop"]
                history = eff.get("cloud_history") or []
                within = next((t for t, _, r in history if all(abs(x - gain) <= 0.15 * gain for x in r)), None)
                extra = (f"; cloud estimates within 15 % of {gain} after {within:.1f} s" if within is not None
                         else "; cloud estimates not all within 15 %" if mode == "cloud" else "")
                print(f"  gain {gain} {label:<24} {mode:>5}-side: RMS {out['rms_xtrack_cm']:.2f} cm, max "
                      f"{out['max_xtrack_cm']:.2f} cm; b / nominal used at the end {eff['robot']} (true {gain}){extra}; "
                      f"step p99 {loop['controller_step_us']['p99']:.0f} us, period p99 {loop['period_ms']['p99']:.1f} ms")


def truth_figures(path: Path, world, radius: float, goal) -> dict:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    clearance = min(world.clearance(r["x_m"], r["y_m"]) for r in rows) - radius
    last = rows[-1]
    return dict(collisions=last["collisions"], min_clearance_cm=round(100 * clearance, 1),
                final_error_cm=round(100 * math.dist((last["x_m"], last["y_m"]), goal), 1))


def route_run(label: str, latency_ms: float | None, map_spec: str, kill_at_x: float | None = None,
              world_name: str = "two_obstacles") -> None:
    robot = load_robot()
    world = load_world(scenario_path(world_name))
    with tempfile.TemporaryDirectory() as tmp:
        truth = Path(tmp) / "truth.jsonl"
        port = free_port()
        # The emulator is stopped with SIGINT, which a shell's background job (this bench run with
        # `&`) would otherwise pass down ignored: then it never stops and the bench fails.
        emulator = subprocess.Popen([*KIWI, "emulate", "--tcp", str(port), "--world", world_name,
                                     "--truth-log", str(truth)], cwd=ROOT, stdout=subprocess.PIPE,
                                    stderr=subprocess.DEVNULL, text=True,
                                    preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        emulator.stdout.readline()  # "serving on ..."
        service = ServiceProcess("--inject-latency-ms", str(latency_ms)).start() if latency_ms is not None else None
        url = service.url if service else f"http://127.0.0.1:{free_port()}"
        try:
            # No service at all: the straight line is what this row measures, so it is asked for.
            fallback = [] if service else ["--cloud-fallback"]
            run = subprocess.Popen([*KIWI, "run", "--port", f"socket://127.0.0.1:{port}", "--cloud", url, "--map",
                                    map_spec, "--speed", "0.5", "--cloud-wait-s", "5", "--json", *fallback], cwd=ROOT,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            killed_at = None
            while kill_at_x is not None and killed_at is None and run.poll() is None:
                lines = truth.read_text().splitlines() if truth.exists() else []
                if lines and json.loads(lines[-1])["x_m"] >= kill_at_x:
                    service.kill()
                    killed_at = json.loads(lines[-1])["x_m"]
                time.sleep(0.05)
            stdout, stderr = run.communicate(timeout=300)
        finally:
            if service:
                service.kill()
            emulator.send_signal(signal.SIGINT)
            emulator.wait(10)
        if run.returncode != 0:
            print(f"  {label}: kiwi run failed: {stderr.strip()[-300:]}")
            return
        out = json.loads(stdout)
        cloud, loop = out["cloud"], out["cloud"]["loop"]
        t = truth_figures(truth, world, robot.body.radius_m, cloud["goal"])
        step, period = loop["controller_step_us"], loop["period_ms"]
        print(f"  {label}: {cloud['route_source']}, {cloud['route_length_m']:.2f} m; collisions {t['collisions']}, "
              f"min clearance {t['min_clearance_cm']} cm, final error {t['final_error_cm']} cm, stopped by "
              f"{cloud.get('stopped') or 'the end of the route'}; detours {cloud['detours']}, route repairs "
              f"{cloud['repairs']} {cloud['repair_ms']} ms, arrival {out['arrival_s'] or '-'} s; echoes reported "
              f"{cloud['reported_points']} (sent {cloud['client']['reports_sent']}), client {cloud['client']['state']}"
              f"{f', service killed at x = {killed_at:.2f} m' if killed_at else ''}")
        print(f"      controller step median / p99 / max {step['median']:.0f} / {step['p99']:.0f} / {step['max']:.0f} us; "
              f"loop period {period['median']:.2f} / {period['p99']:.2f} / {period['max']:.2f} ms; MCU time between the "
              f"samples used max {loop['sample_dt_ms']['max']:.2f} ms, {loop['skipped_samples']} of {loop['cycles']} "
              f"skipped; planner p99 {loop['planner_us']['p99']:.0f} us; "
              f"waited {cloud.get('plan_wait_s', 0):.2f} s for the plan before the start")


def main(argv: list[str]) -> int:
    sections = set(argv) or {"gains", "adapt", "route", "repair"}
    if not sections <= {"gains", "adapt", "route", "repair"}:
        print(f"usage: bench_cloud_run.py [gains] [adapt] [route] [repair] (unknown: {' '.join(sorted(sections))})",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        if "gains" in sections:
            print("gain synthesis (P of (17) and the PDC LMIs):")
            gains()
        if "adapt" in sections:
            print("adaptive law on the cloud vs on the robot (paced lockstep emulator, emu://empty?gain=G):")
            adaptation(Path(tmp))
        if "route" in sections:
            print("kiwi run --cloud on two_obstacles in real time (kiwi emulate --tcp), FAPC at 0.5 m/s, map uploaded "
                  "by the robot:")
            for latency in (0, 50, 200, 1000):
                route_run(f"{latency:4d} ms", latency, "two_obstacles=two_obstacles")
            route_run("   0 ms, service SIGKILLed mid-run", 0, "two_obstacles=two_obstacles", kill_at_x=1.0)
            route_run("no service at all", None, "two_obstacles=two_obstacles")
            print("the same with a map that does not know the obstacles (straight route; sonar avoidance, echoes "
                  "reported):")
            for latency in (0, 0, 0, 1000, 1000, 1000):
                route_run(f"{latency:4d} ms", latency, f"blind={tomllib_blind(Path(tmp))}")
        if "repair" in sections:
            print("wall_gap with a map that does not know the dividing wall (the detour is blocked, the route "
                  "repaired):")
            walled = tomllib_blind(Path(tmp), "wall_gap")
            for latency in (0, 0, 0, 1000, 1000, 1000):
                route_run(f"{latency:4d} ms", latency, f"wall_blind={walled}", world_name="wall_gap")
    return 0


def tomllib_blind(directory: Path, name: str = "two_obstacles") -> Path:
    """The world's bounds, start, goal and track without its obstacles: a map that knows none of them."""
    import tomllib

    world = tomllib.loads(scenario_path(name).read_text())
    lines = [f'name = "{name}_blind"', f'description = "{name} without its obstacles"']
    for table in ("bounds", "start", "goal", "track"):
        if table not in world:
            continue
        lines.append(f"[{table}]")
        lines += [f"{k} = {json.dumps(v) if not isinstance(v, bool) else str(v).lower()}" for k, v in world[table].items()]
    path = directory / f"{name}_blind.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main(sys.argv[1:]))
