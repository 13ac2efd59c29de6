"""`kiwi run --cloud` with a malformed URL or no service there: refused at once, or the fallback said plainly."""
import json
import subprocess
import sys
import time

import pytest

from host.cloud.service.devserver import ROOT, free_port
from host.robot import load_robot
from host.run.spec import CloudOptions, RunError, RunSpec


# A wait far longer than any start-up on a loaded machine: a run that returns well within it did
# not wait on the network.
LONG_WAIT_S = 300


def kiwi(*args, timeout=2 * LONG_WAIT_S):
    start = time.monotonic()
    result = subprocess.run([sys.executable, "-m", "host.cli", *args], cwd=ROOT, capture_output=True, text=True,
                            timeout=timeout)
    return result, time.monotonic() - start


@pytest.mark.parametrize("url, says", [
    ("notaurl", "--cloud notaurl: not a service URL"),
    ("ftp://127.0.0.1:8000", "not a service URL"),
    ("http://", "names no host"),
    ("http://127.0.0.1:99999", "port"),
    ("http://127.0.0.1:8000/?q=1", "query"),
])
def test_a_malformed_cloud_url_is_refused_at_once_in_one_line(url, says):
    result, elapsed_s = kiwi("run", "--port", "emu://two_obstacles", "--cloud", url, "--cloud-wait-s",
                             str(LONG_WAIT_S), "--no-pace")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], result.stderr
    assert elapsed_s < LONG_WAIT_S / 5


def test_the_library_refuses_it_too():
    spec = RunSpec(load_robot(), None, "emu://two_obstacles", cloud=CloudOptions("notaurl"))
    with pytest.raises(RunError, match="cloud URL 'notaurl': not a service URL"):
        spec.check()


def test_no_service_there_is_said_plainly_and_nothing_is_driven():
    dead = f"http://127.0.0.1:{free_port()}"
    result, elapsed_s = kiwi("run", "--port", "emu://two_obstacles", "--cloud", dead, "--cloud-wait-s",
                             str(LONG_WAIT_S), "--no-pace")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert dead in last and "does not answer" in last and "nothing driven" in last and "--cloud-fallback" in last
    assert not result.stdout.strip()  # no run report: the robot did not move
    assert elapsed_s < LONG_WAIT_S / 5  # refused on the map request, not after the wait for a plan


def test_a_fallback_asked_for_is_driven_and_said_on_the_last_line():
    dead = f"http://127.0.0.1:{free_port()}"
    result, _ = kiwi("run", "--port", "emu://two_obstacles", "--cloud", dead, "--cloud-fallback", "--cloud-wait-s",
                     "1", "--no-pace")
    assert result.returncode == 0, result.stderr
    last = result.stdout.strip().splitlines()[-1]
    assert last.startswith("kiwi run: ") and dead in last and "straight line" in last and "not a cloud route" in last
    json_run, _ = kiwi("run", "--port", "emu://two_obstacles", "--cloud", dead, "--cloud-fallback", "--cloud-wait-s",
                       "1", "--no-pace", "--json")
    assert json_run.returncode == 0, json_run.stderr
    out = json.loads(json_run.stdout)  # stdout stays one JSON object; the line goes to stderr
    assert out["cloud"]["route_source"].startswith("fallback") and out["cloud"]["fallback"]
    assert "not a cloud route" in json_run.stderr.strip().splitlines()[-1]
