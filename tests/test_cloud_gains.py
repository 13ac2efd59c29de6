"""POST /v1/gains on a real service on loopback: P of (17), the PDC LMI gains, bad input, infeasible LMIs, the robot's use."""
import asyncio
import json
import subprocess
import sys

import httpx
import numpy as np
import pytest

from host.cloud.robot.gains import GainsFetch, request_gains
from host.cloud.service.devserver import ROOT, ServiceProcess
from host.cloud.service.gains_pool import GainsPool, Overdue
from host.cloud.shared.control_wire import config_to_dict, inputs_hash
from host.control.config import load_controller_config
from host.control.lyapunov import lyapunov_p
from host.robot import load_robot


@pytest.fixture(scope="module")
def service():
    with ServiceProcess() as s:
        yield s


@pytest.fixture(scope="module")
def inputs():
    robot, cfg = load_robot(), load_controller_config()
    return robot, cfg, robot.to_dict(), config_to_dict(cfg)


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")  # cvxpy on the local solve, as ever
def test_gains_match_a_local_synthesis_and_carry_the_inputs_hash(service, inputs):
    from host.control.pdc import synthesize

    robot, cfg, robot_dict, cfg_dict = inputs
    answer = request_gains(service.url, robot_dict, cfg_dict, timeout_s=30)
    assert answer["inputs_sha256"] == inputs_hash(robot, cfg) and answer["controller_source"] == "request"
    tau = cfg["reference.time_constant_s"]
    assert np.allclose(answer["lyapunov"]["p"], lyapunov_p([[-1 / tau]], [[cfg["lyapunov.q"]]]))
    assert answer["lyapunov"]["p"][0][0] == pytest.approx(cfg["lyapunov.q"] * tau / 2)  # scalar (17): P = q tau / 2
    local, _ = synthesize(robot, cfg)
    assert np.allclose(answer["pdc"]["gains"], local, rtol=1e-3, atol=1e-4)
    assert len(answer["pdc"]["gains"]) == len(cfg.fuzzy_centers) and answer["synthesis_s"] < 5
    again = request_gains(service.url, robot_dict, cfg_dict)
    assert again["cached"] and again["pdc"] == answer["pdc"]
    default = request_gains(service.url, robot_dict, None)  # no controller: the service's controller.toml
    assert default["controller_source"] == "service default" and default["inputs_sha256"] == answer["inputs_sha256"]


def _bad(inputs, where, value):
    _, _, robot_dict, cfg_dict = inputs
    body = json.loads(json.dumps({"robot": robot_dict, "controller": cfg_dict}))
    table, key = where.split(".", 1)
    if table == "robot":
        section, name = key.split(".")
        body["robot"][section][name] = value
    else:
        section, name = key.split(".")
        body["controller"][section][name] = value
    return body


@pytest.mark.parametrize("where, value, words", [
    ("robot.body.radius_m", -1.0, "body.radius_m"),
    ("robot.servo.neutral", "x", "servo.neutral"),
    ("controller.reference.time_constant_s", 0.0, "reference.time_constant_s"),
    ("controller.pdc.bogus", 1.0, "unknown key pdc.bogus"),
    ("controller.pdc.decay_rate", 100.0, "infeasible"),
])
def test_bad_inputs_and_infeasible_lmis_get_a_one_line_422(service, inputs, where, value, words):
    response = httpx.post(service.url + "/v1/gains", json=_bad(inputs, where, value), timeout=30)
    assert response.status_code == 422
    detail = response.json()["detail"]
    assert isinstance(detail, str) and "\n" not in detail and words in detail


def test_malformed_bodies(service, inputs):
    assert httpx.post(service.url + "/v1/gains", json={"robot": inputs[2], "extra": 1}).status_code == 422
    assert httpx.post(service.url + "/v1/gains", json={"controller": {}}).status_code == 422
    response = httpx.post(service.url + "/v1/gains", content=b"{nope", headers={"content-type": "application/json"})
    assert response.status_code == 422 and isinstance(response.json()["detail"], str)
    assert "/v1/gains" in httpx.get(service.url + "/openapi.json").json()["paths"]


def test_the_robot_fetches_in_the_background_and_checks_the_hash(service, inputs):
    robot, cfg, _, _ = inputs
    fetch = GainsFetch(service.url, robot, cfg).start()
    result = fetch.wait(30)
    assert result is not None and result.inputs_sha256 == inputs_hash(robot, cfg) and len(result.gains) == 3
    dead = GainsFetch("http://127.0.0.1:9", robot, cfg, timeout_s=0.2).start()
    assert dead.result is None  # never blocks: the answer is simply not there
    dead.stop()


def test_kiwi_run_pdc_takes_the_cloud_gains(service):
    result = subprocess.run([sys.executable, "-m", "host.cli", "run", "--port", "emu://empty", "--controller", "pdc",
                             "--cloud", service.url, "--route", "trajectory", "--no-pace", "--json"],
                            cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    gains = out["cloud"]["gains"]
    assert gains["from_cloud"] and gains["error"] is None and out["rms_xtrack_cm"] < 2.0


def test_a_synthesis_past_its_deadline_is_refused_and_its_worker_replaced():
    async def scenario():
        pool = GainsPool(deadline_s=0.01)  # the worker is still importing cvxpy: far slower than that
        try:
            robot, cfg = load_robot(), load_controller_config()
            with pytest.raises(Overdue):
                await pool.compute("k", robot.to_dict(), config_to_dict(cfg))
            assert pool.replaced == 1 and pool.in_flight == 0
        finally:
            pool.close()

    asyncio.run(scenario())
