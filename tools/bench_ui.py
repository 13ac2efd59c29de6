"""Benchmark of `kiwi ui`: the control loop's period with and without a page streaming, in one run, and the
frame rate the page receives (Playwright on Debian's chromium).

One paced run of the two-obstacle track: for the first --quiet-s seconds no page is connected (the
driver's heartbeat is given in-process; chromium is already started, on a blank page), then the
page opens and watches to the end. The loop's wall-clock period: from 1 s into the run until the
page is opened, and from the page's first frame to the end. Prints figures;
asserts nothing.
Usage: python tools/bench_ui.py [--speed 0.3] [--quiet-s 6]
"""
import argparse
import pathlib
import sys
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from host.ui.strokes import check_stroke  # noqa: E402
from ui_fixtures import CHROMIUM, serve  # noqa: E402


SETTLE_S = 1.0


def percentiles(values_s):
    ordered = sorted(values_s)
    pick = lambda q: ordered[min(len(ordered) - 1, int(q * len(ordered)))]  # noqa: E731
    return f"median {1e3 * pick(0.5):.2f} ms, p99 {1e3 * pick(0.99):.2f} ms, max {1e3 * ordered[-1]:.2f} ms ({len(ordered)} cycles)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=0.3)
    parser.add_argument("--quiet-s", type=float, default=6.0, help="seconds of the run before the page opens")
    parser.add_argument("--stops", type=int, default=5, help="emergency stops to time after (0: none)")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    server, host, hub = serve()
    line = [[100 + 4 * i, 200] for i in range(101)]  # 4 m at 1 cm per pixel: the track through both obstacles
    checked = check_stroke(line, 0.01, host.robot, args.speed, hub.origin)
    hub.stroke_input, hub.track_points = ("stroke", line, 0.01), checked.points_world
    beating = threading.Event()

    def beat():  # the driving page's heartbeat, without a page
        while not beating.is_set():
            host.heartbeat()
            time.sleep(0.1)
    threading.Thread(target=beat, daemon=True).start()
    with sync_playwright() as p:
        # The browser starts before the run (its start-up is not the page's cost), on a blank page.
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        host.go(checked.trajectory, checked.points_world, args.speed)
        time.sleep(args.quiet_s)
        quiet_until = time.monotonic()
        page.goto(server.url)
        page.wait_for_function("window.kiwi.frame !== null", timeout=20_000)
        streaming_from = time.monotonic()
        frames0, t0 = page.evaluate("window.kiwi.seen.framesReceived"), time.monotonic()
        fps_samples = []
        while host.state != "idle":
            time.sleep(1.0)
            fps_samples.append(page.evaluate("window.kiwi.fps"))
        frames1, t1 = page.evaluate("window.kiwi.seen.framesReceived"), time.monotonic()
        browser.close()
    beating.set()
    host.wait(10)
    server.stop()
    clock = host.loop_clock
    wall = list(clock.wall)
    # perf_counter and monotonic share no origin: the split is found by the wall clock's offset now.
    offset = time.perf_counter() - time.monotonic()
    split, quiet_end = streaming_from + offset, quiet_until + offset
    started = wall[0] + SETTLE_S  # the run's first second (link identify, first plans) is left out
    quiet = [b - a for a, b in zip(wall, wall[1:]) if started <= a and b < quiet_end]
    streaming = [b - a for a, b in zip(wall, wall[1:]) if a >= split]
    summary = host.summary
    print(f"run: {summary['duration_s']} s, stopped by {summary['stopped_by']}, collisions {summary.get('collisions')}, "
          f"detours {summary['detours']}, loop behind the wall clock at worst {clock.behind_s * 1e3:.1f} ms")
    print(f"loop period without a page: {percentiles(quiet)}")
    print(f"loop period with the page streaming: {percentiles(streaming)}")
    print(f"frames received by the page: {(frames1 - frames0) / (t1 - t0):.1f} /s over {t1 - t0:.1f} s "
          f"(its own 1 s counter: min {min(fps_samples)}, max {max(fps_samples)})")
    if args.stops:
        stop_latencies(args.stops)


def stop_latencies(n: int):
    """The emergency stop sent over the WebSocket mid-run, n times: from the send to the motors at neutral."""
    import json

    import websockets.sync.client as ws_client

    server, host, _hub = serve()
    line = {"type": "stroke", "points_px": [[100 + 4 * i, 200] for i in range(101)], "scale_m_per_px": 0.01}
    delays = []
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        ws.recv(timeout=5)
        ws.send(json.dumps(line))
        for run in range(1, n + 1):
            ws.send(json.dumps({"type": "go", "speed_m_s": 0.5}))
            while not (host.frame and host.frame["run"] == run and host.frame["t_s"] >= 2.0):
                ws.send('{"type": "heartbeat"}')
                time.sleep(0.05)
            sent = time.monotonic()
            ws.send('{"type": "estop"}')
            host.wait(10)
            assert host.summary["stopped_by"] == "emergency stop pressed on the page", host.summary
            record = host.motor_record
            delays.append((record.neutral_since(sent) - sent, record.emulated_delay_s(sent)))
    server.stop()
    print(f"emergency stop to motors at neutral ({n} runs), wall clock: "
          + ", ".join(f"{1e3 * d:.1f}" for d, _e in delays) + " ms; on the emulator's clock: "
          + ", ".join(f"{1e3 * e:.0f}" for _d, e in delays) + " ms")


if __name__ == "__main__":
    main()
