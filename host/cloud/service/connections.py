"""uvicorn's h11 protocol with the limits uvicorn lacks: request-head size and deadlines, and bounded waiting heads.

Written here because uvicorn has none of it: `h11_max_incomplete_event_size` bounds only the buffer
of an *incomplete* head (a 60 KiB head arriving in one read was served), `timeout_keep_alive` only
times out connections after a response, and `limit_concurrency` counts every open connection, so
200 connections that never send a byte answered every other client 503 until they timed out, no
token needed (auth can only look at a complete request head).

A connection is *waiting* from its accept (or the end of its last response) until its request
head is complete. Waiting connections are bounded per client address and in total; past a bound
the oldest waiting one is closed, so a flood pushes out its own connections, not a client that
has just connected and sends its head at once. A connection that has sent nothing is closed after
`idle_timeout_s`, one whose head is not complete after `head_timeout_s`.
"""
from __future__ import annotations

import fcntl
import json
import struct
import termios
from collections import OrderedDict
from dataclasses import dataclass

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol


@dataclass(frozen=True)
class ConnectionLimits:
    """The bounds a connection is held to; their values and reasons are ServiceConfig's (config.py)."""
    max_head_bytes: int
    head_timeout_s: float
    idle_timeout_s: float
    max_waiting_per_address: int
    max_waiting: int


def head_bytes(event: h11.Request) -> int:
    """The size of a parsed request head on the wire (request line, header lines, blank line)."""
    size = len(event.method) + len(event.target) + len(b"HTTP/1.1") + 4 + 2
    return size + sum(len(name) + len(value) + 4 for name, value in event.headers.raw_items())


def _silent(protocol) -> bool:
    """Nothing received since it began waiting, and nothing in the socket's buffer yet either."""
    if protocol._received_since_wait:
        return False
    sock = protocol.transport.get_extra_info("socket")
    try:  # bytes the kernel holds for the socket (asyncio's transport socket has no recv to peek with)
        return sock is None or not struct.unpack("i", fcntl.ioctl(sock.fileno(), termios.FIONREAD, b"\0" * 4))[0]
    except OSError:
        return True


def _oldest_silent(waiting: OrderedDict):
    """The oldest waiting connection that has sent nothing; else the oldest.

    A client's connection accepted in the same batch as a hundred of a flood's has its head in the
    socket's buffer before the event loop reads it: it must not be the one closed.
    """
    for protocol in waiting:
        if _silent(protocol):
            return protocol
    return next(iter(waiting))


class WaitingHeads:
    """The connections still waiting for a complete request head, oldest first, overall and per address."""

    def __init__(self, limits: ConnectionLimits):
        self.limits = limits
        self.all: OrderedDict = OrderedDict()
        self.by_address: dict[str, OrderedDict] = {}
        self.evicted = 0

    def add(self, protocol, address: str) -> None:
        self.all[protocol] = address
        mine = self.by_address.setdefault(address, OrderedDict())
        mine[protocol] = None
        if len(mine) > self.limits.max_waiting_per_address:
            self._evict(_oldest_silent(mine))
        if len(self.all) > self.limits.max_waiting:
            self._evict(_oldest_silent(self.all))

    def discard(self, protocol) -> None:
        address = self.all.pop(protocol, None)
        if address is None:
            return
        mine = self.by_address.get(address)
        if mine is not None:
            mine.pop(protocol, None)
            if not mine:
                del self.by_address[address]

    def _evict(self, protocol) -> None:
        self.discard(protocol)
        self.evicted += 1
        protocol.transport.close()


def guarded_protocol(limits: ConnectionLimits) -> type[H11Protocol]:
    waiting = WaitingHeads(limits)

    class GuardedProtocol(H11Protocol):
        def connection_made(self, transport) -> None:
            super().connection_made(transport)
            self._refusal = 400
            next_event = self.conn.next_event
            self.conn.next_event = lambda: self._checked(next_event)
            self._wait_for_head(fresh=True)

        def _wait_for_head(self, fresh: bool) -> None:
            self._received_since_wait = 0
            token = object()
            self._wait_token = token
            waiting.add(self, self.client[0] if self.client else "?")
            if fresh:  # after a response, uvicorn's own keep-alive timeout closes a silent connection
                self.loop.call_later(limits.idle_timeout_s, self._deadline, token, True)
            self.loop.call_later(limits.head_timeout_s, self._deadline, token, False)

        def _deadline(self, token, idle_only: bool) -> None:
            if self._wait_token is not token or self.transport.is_closing():
                return  # the head arrived (or the connection went) since this deadline was set
            if idle_only and self._received_since_wait:
                return
            waiting.discard(self)
            self.transport.close()

        def _checked(self, next_event):
            try:
                event = next_event()
            except h11.RemoteProtocolError as exc:
                self._refusal = exc.error_status_hint  # 431 when h11's incomplete-head buffer overflows
                raise
            if isinstance(event, h11.Request):
                self._wait_token = None
                waiting.discard(self)
                if head_bytes(event) > limits.max_head_bytes:
                    self._refusal = 431
                    raise h11.RemoteProtocolError("request head too large", 431)
            return event

        def data_received(self, data: bytes) -> None:
            self._received_since_wait += len(data)
            super().data_received(data)

        def on_response_complete(self) -> None:
            # Waiting again before uvicorn reads a pipelined request, whose head then ends the wait at once.
            if not self.transport.is_closing():
                self._wait_for_head(fresh=False)
            super().on_response_complete()

        def connection_lost(self, exc) -> None:
            self._wait_token = None
            waiting.discard(self)
            super().connection_lost(exc)

        def send_400_response(self, msg: str) -> None:
            # uvicorn answers every malformed head with a plain-text 400; this service's errors are JSON.
            status = 431 if self._refusal == 431 else 400
            detail = (f"request head larger than {limits.max_head_bytes} bytes" if status == 431
                      else "malformed HTTP request")
            body = json.dumps({"detail": detail}).encode()
            headers = [(b"content-type", b"application/json"), (b"connection", b"close"),
                       (b"content-length", str(len(body)).encode())]
            try:
                self.transport.write(self.conn.send(h11.Response(status_code=status, headers=headers)))
                self.transport.write(self.conn.send(h11.Data(data=body)))
                self.transport.write(self.conn.send(h11.EndOfMessage()))
            except h11.LocalProtocolError:  # a response had begun already: nothing more can be said
                pass
            self.transport.close()

    GuardedProtocol.waiting = waiting
    return GuardedProtocol
