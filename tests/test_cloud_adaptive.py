"""The adaptive law's slow updates on the cloud: the estimator, /v1/adapt on a real service, and a paced run on gain 0.6."""
import json
import math
import random
import subprocess
import sys
import time

import httpx
import pytest

from host.cloud.robot.adapt import AdaptStream
from host.cloud.service.adapt_session import AdaptSession
from host.cloud.service.devserver import ROOT, ServiceProcess
from host.cloud.shared.control_wire import TELEMETRY_FIELDS, config_to_dict
from host.control.config import load_controller_config
from host.control.fuzzy import memberships
from host.control.wheel_model import WheelModel
from host.robot import load_robot

ROBOT, CFG = load_robot(), load_controller_config()
NOMINAL = WheelModel.nominal(ROBOT)
GAIN = 0.6   # the emulator's gain=0.6: b is 0.6 of nominal, a and the dead zone are unchanged


def synthetic(n=1200, seed=3):
    """Samples of three first-order wheels with b = GAIN x nominal, driven by slow sinusoids (exact ZOH steps)."""
    rng = random.Random(seed)
    a, b, d = NOMINAL.a, GAIN * NOMINAL.b, NOMINAL.dead_zone
    t, v, out = 0.0, [0.0, 0.0, 0.0], []
    u_prev = [0.0, 0.0, 0.0]
    for k in range(n):
        u = [0.45 + 0.25 * math.sin(0.9 * t + 2 * j) + 0.1 * math.sin(5.3 * t + j) for j in range(3)]
        sign = [1.0 if x > 0 else -1.0 for x in u]
        h = tuple(tuple(memberships(x / NOMINAL.v_max_m_s, CFG.fuzzy_centers)) for x in v)
        noisy = tuple(x + rng.gauss(0, 0.002) for x in v)
        out.append((k, t, noisy, tuple(u_prev), tuple(1.0 if x > 0 else -1.0 for x in u_prev), (0.0,) * 3, h))
        dt = 0.015 + rng.uniform(-0.0005, 0.0005)
        e = math.exp(a * dt)
        v = [vi * e + b * (ui - d * si) / -a * (1 - e) for vi, ui, si in zip(v, u, sign)]
        u_prev, t = u, t + dt
    return out


def columns(samples):
    return {"first_seq": samples[0][0], **{k: [s[i + 1] for s in samples] for i, k in enumerate(TELEMETRY_FIELDS)}}


def effective(answer, speed=0.25):
    h = memberships(speed / NOMINAL.v_max_m_s, CFG.fuzzy_centers)
    return [sum(w * b for w, b in zip(h, wheel["b"])) / NOMINAL.b for wheel in answer["wheels"]]


def test_the_estimator_finds_the_true_gain_in_synthetic_data():
    session = AdaptSession("s", ROBOT, CFG)
    samples = synthetic()
    for i in range(0, len(samples), 40):
        batch = columns(samples[i:i + 40])
        session.ingest(batch.pop("first_seq"), batch)
    answer = session.answer()
    assert answer["version"] > 10
    for ratio in effective(answer):
        assert ratio == pytest.approx(GAIN, rel=0.06)
    for wheel in answer["wheels"]:
        assert wheel["dead_zone"] == pytest.approx(NOMINAL.dead_zone, abs=0.02)
        assert all(-CFG["adaptation.a_max_fraction"] * abs(NOMINAL.a) <= a <= 0 for a in wheel["a"])


@pytest.fixture(scope="module")
def service():
    with ServiceProcess() as s:
        yield s


def test_sessions_take_batches_and_answer_versioned_estimates(service):
    url = service.url + "/v1/adapt/wheels-1"
    created = httpx.put(url, json={"robot": ROBOT.to_dict(), "controller": config_to_dict(CFG)})
    assert created.status_code == 201 and created.json()["version"] == 0
    samples, versions = synthetic(), []
    for i in range(0, len(samples), 100):
        answer = httpx.post(url, json=columns(samples[i:i + 100])).json()
        versions.append(answer["version"])
    assert versions == sorted(versions) and versions[-1] >= 10
    assert all(r == pytest.approx(GAIN, rel=0.06) for r in effective(answer))
    assert httpx.get(url).json()["version"] == versions[-1]
    assert httpx.put(url, json={"robot": ROBOT.to_dict()}).status_code == 200  # restart: back to nominal
    assert httpx.get(url).json()["version"] == 0
    assert httpx.delete(url).status_code == 204 and httpx.get(url).status_code == 404


@pytest.mark.parametrize("change, status, words", [
    (lambda b: b.update(v=b["v"][:-1]), 422, "v: shape"),
    (lambda b: b["h"][0].pop(), 422, "h:"),
    (lambda b: b.update(t=list(reversed(b["t"]))), 422, "increase"),
    (lambda b: b.update(extra=1), 422, "extra"),
])
def test_bad_batches_get_a_one_line_4xx(service, change, status, words):
    url = service.url + "/v1/adapt/bad"
    httpx.put(url, json={"robot": ROBOT.to_dict()})
    body = json.loads(json.dumps(columns(synthetic(20))))
    change(body)
    response = httpx.post(url, json=body)
    assert response.status_code == status
    detail = response.json()["detail"]
    assert isinstance(detail, str) and "\n" not in detail and words in detail


def test_unknown_sessions_non_finite_values_and_bad_robots(service):
    assert httpx.post(service.url + "/v1/adapt/nobody", json=columns(synthetic(5))).status_code == 404
    assert httpx.get(service.url + "/v1/adapt/bad%20id!").status_code == 422
    bad = ROBOT.to_dict()
    bad["motor"]["time_constant_s"] = -1.0
    response = httpx.put(service.url + "/v1/adapt/x", json={"robot": bad})
    assert response.status_code == 422 and "motor.time_constant_s" in response.json()["detail"]
    httpx.put(service.url + "/v1/adapt/nan", json={"robot": ROBOT.to_dict()})
    nan = json.dumps(columns(synthetic(5))).replace("0.015", "NaN", 1).encode()
    response = httpx.post(service.url + "/v1/adapt/nan", content=nan, headers={"content-type": "application/json"})
    assert response.status_code == 422


def test_the_stream_never_blocks_the_loop_when_the_service_is_away():
    stream = AdaptStream("http://127.0.0.1:9", ROBOT, CFG, batch_s=0.05, queue_len=50, timeout_s=0.2).start()
    t0 = time.perf_counter()
    for sample in synthetic(200):
        stream.offer(sample)
    assert time.perf_counter() - t0 < 0.05 and len(stream.queue) == 50 and stream.counters["dropped"] == 150
    time.sleep(0.3)
    assert stream.latest is None and stream.counters["failures"] >= 1
    stream.stop()


def test_cloud_side_adaptation_on_gain_0_6_moves_toward_the_true_gain(service, tmp_path):
    # A circle of radius 0.4 m: every wheel's speed sweeps a range, which tells a from b. Paced to
    # the wall clock, so the cloud's answers arrive in the robot's time as on a robot (~8 s). Without
    # avoidance (empty floor): this measures adaptation, and the avoidance's weave would add to the
    # cross-track figure (2.63 cm once against 2.5).
    circle = tmp_path / "circle.csv"
    circle.write_text("x_m,y_m\n" + "".join(f"{0.4 * math.sin(math.radians(i)):.4f},"
                                            f"{0.4 * (1 - math.cos(math.radians(i))):.4f}\n" for i in range(0, 361, 3)))
    result = subprocess.run([sys.executable, "-m", "host.cli", "run", "--port", "emu://empty?gain=0.6&seed=1",
                             "--trajectory", str(circle), "--speed", "0.4", "--route", "trajectory", "--cloud",
                             service.url, "--adapt", "cloud", "--no-avoid", "--json"], cwd=ROOT, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    cloud = out["cloud"]
    assert cloud["adaptation"]["batches"] >= 5 and cloud["adaptation"]["failures"] == 0
    assert cloud["adaptation"]["dropped"] == 0 and cloud["adaptation"]["version"] >= 3
    # The blended b the robot used at the end, at each wheel's running speed: from 1.0 toward 0.6.
    # Paced to the wall clock, the batches land at other moments of each run: over nine runs the
    # wheels ended at 0.55-0.80 and their mean at 0.61-0.69.
    b = cloud["effective_b"]["robot"]
    assert all(0.45 <= r <= 0.85 for r in b) and 0.5 <= sum(b) / 3 <= 0.75, cloud["effective_b"]
    assert out["rms_xtrack_cm"] < 2.5 and out["collisions"] == 0
    loop = cloud["loop"]
    assert loop["paced"] and loop["skipped_samples"] == 0 and 14.0 <= loop["period_ms"]["median"] <= 16.0
