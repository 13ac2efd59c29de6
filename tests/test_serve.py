"""The host connects to the real-time emulator over a real pseudo-terminal and over TCP."""
import threading

import pytest

from host.link import Link
from sim_device.emulator import Emulator, EmulatorConfig
from sim_device.serve import PtyEndpoint, TcpEndpoint, serve


def _served(endpoint, seconds=2.0):
    emulator = Emulator(EmulatorConfig(world="empty", seed=5))
    thread = threading.Thread(target=serve, args=(emulator, endpoint, seconds), daemon=True)
    thread.start()
    return emulator, thread


def _exercise(url, emulator):
    link = Link.open(url)
    try:
        ident = link.connect(timeout_s=0.5)
        samples = [link.next_sample(0.5) for _ in range(20)]
        for _ in range(20):
            link.send_targets((160, 160, 160))
            link.next_sample(0.5)
        link.stop()
        link.next_sample(0.5)
    finally:
        link.close()
    return ident, samples


@pytest.mark.parametrize("kind", ["pty", "tcp"])
def test_host_talks_to_the_real_time_emulator(kind):
    endpoint = PtyEndpoint() if kind == "pty" else TcpEndpoint(0)
    url = endpoint.describe()
    emulator, thread = _served(endpoint)
    try:
        ident, samples = _exercise(url, emulator)
    finally:
        thread.join(5.0)
        endpoint.close()
    assert ident.telemetry_period_ms == 15
    assert all(s is not None for s in samples)
    steps = [b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])]
    # MCU timestamps: whole periods apart (a frame may be lost on a busy machine, never re-timed).
    assert all(round(step / 0.015) >= 1 and abs(step - 0.015 * round(step / 0.015)) < 0.0002 for step in steps)
    assert sum(round(step / 0.015) == 1 for step in steps) >= 0.8 * len(steps)
    assert emulator.firmware.parser.counters.frames_ok >= 22
    assert emulator.plant.distance_m > 0 or abs(emulator.plant.pose[2]) > 0.01
