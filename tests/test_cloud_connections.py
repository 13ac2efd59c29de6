"""Connection-level limits of a real service: request-head size, idle-connection floods, per-address bounds."""
import json
import socket
import time

import httpx
import pytest

from host.cloud.service.devserver import ServiceProcess

TOKEN = "Flood-test-token-7f3a9c2e41b8d6"


@pytest.fixture(scope="module")
def service():
    with ServiceProcess("--map", "two_obstacles", token=TOKEN) as s:
        yield s


def _raw(port, head: bytes, timeout_s=5.0) -> bytes:
    """Sends a whole request head in one write and reads the answer until the service closes or stops."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as sock:
        sock.sendall(head)
        answer = b""
        try:
            while chunk := sock.recv(65536):
                answer += chunk
                if b"\r\n\r\n" in answer and b"connection: close" not in answer.lower():
                    head_end = answer.index(b"\r\n\r\n") + 4
                    length = int(answer.lower().split(b"content-length: ")[1].split(b"\r\n")[0])
                    if len(answer) >= head_end + length:
                        break
        except (ConnectionResetError, TimeoutError):
            pass
        return answer


def _head_of(size_bytes: int) -> bytes:
    start = f"GET /v1/health HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {TOKEN}\r\nX-Pad: ".encode()
    return start + b"a" * (size_bytes - len(start) - 4) + b"\r\n\r\n"


def test_a_15_kib_head_is_served(service):
    assert len(_head_of(15 * 1024)) == 15 * 1024
    answer = _raw(service.port, _head_of(15 * 1024))
    assert answer.startswith(b"HTTP/1.1 200 ")


@pytest.mark.parametrize("kib", [17, 20, 60])
def test_a_head_over_16_kib_is_refused_with_431(service, kib):
    answer = _raw(service.port, _head_of(kib * 1024))
    assert answer.startswith(b"HTTP/1.1 431 "), answer[:80]
    head, _, body = answer.partition(b"\r\n\r\n")
    assert b"content-type: application/json" in head.lower() and b"connection: close" in head.lower()
    assert "16384 bytes" in json.loads(body)["detail"]


def test_idle_connections_beyond_the_bound_do_not_shut_out_an_authenticated_client(service):
    # More idle connections (no byte sent) from this one address than the whole service's connection limit.
    idle = [socket.create_connection(("127.0.0.1", service.port)) for _ in range(250)]
    try:
        time.sleep(0.3)
        t0 = time.monotonic()
        for _ in range(5):
            response = httpx.get(service.url + "/v1/maps", headers=service.headers(), timeout=5)
            assert response.status_code == 200, response.text
        assert time.monotonic() - t0 < 5.0  # generous: it is one round trip each, not a benchmark
        closed = 0
        for sock in idle:  # the service closed the ones over the per-address bound at once
            sock.settimeout(0.01)
            try:
                closed += sock.recv(1) == b""
            except (TimeoutError, ConnectionResetError):
                pass
        assert closed >= 250 - 32
    finally:
        for sock in idle:
            sock.close()


def test_a_refused_token_ends_its_connection(service):
    answer = _raw(service.port, b"GET /v1/health HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer wrong\r\n\r\n")
    assert answer.startswith(b"HTTP/1.1 401 ") and b"connection: close" in answer.lower()


def test_pipelined_requests_on_one_connection_are_both_answered(service):
    auth = f"Authorization: Bearer {TOKEN}\r\n".encode()
    with socket.create_connection(("127.0.0.1", service.port), timeout=5) as sock:
        sock.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\n" + auth + b"\r\nGET /v1/maps HTTP/1.1\r\nHost: x\r\n"
                     + auth + b"\r\n")
        answer = b""
        deadline = time.monotonic() + 5
        while answer.count(b"HTTP/1.1 200 ") < 2 and time.monotonic() < deadline:
            answer += sock.recv(65536)
    assert answer.count(b"HTTP/1.1 200 ") == 2
