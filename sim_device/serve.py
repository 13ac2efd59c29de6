"""Serves the emulated robot in real time on a pseudo-terminal or a TCP port, like a real one."""
from __future__ import annotations

import os
import selectors
import socket
import time
import tty

from sim_device.emulator import Emulator

POLL_S = 0.001
# Further behind the wall clock than this, the emulator's time resumes from where it is instead
# of catching up: a device halted in avr-gdb (firmware in the loop) continues as a halted robot
# would, rather than replaying the halt at full speed while the host times out.
MAX_LAG_S = 0.5


class PtyEndpoint:
    """A pseudo-terminal: the host opens `path` as it would /dev/rfcomm0. The slave side is held
    open here too, so the master never sees EIO when a host closes and reopens it."""

    def __init__(self):
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)

    def fileno(self):
        return self.master

    def read(self) -> bytes:
        try:
            return os.read(self.master, 4096)
        except (BlockingIOError, OSError):
            return b""

    def write(self, data: bytes) -> None:
        try:
            os.write(self.master, data)
        except (BlockingIOError, OSError):
            pass  # nobody reading: a serial line drops bytes too

    def describe(self) -> str:
        return self.path

    def close(self):
        os.close(self.master)
        os.close(self._slave)


class TcpEndpoint:
    """A TCP listener; one host at a time (socket://HOST:PORT in pyserial)."""

    def __init__(self, port: int, host: str = "127.0.0.1"):
        self.server = socket.create_server((host, port))
        self.server.setblocking(False)
        self.client: socket.socket | None = None
        self.address = self.server.getsockname()

    def fileno(self):
        return self.client.fileno() if self.client else self.server.fileno()

    def read(self) -> bytes:
        if self.client is None:
            try:
                self.client, _ = self.server.accept()
                self.client.setblocking(False)
                self.client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            except BlockingIOError:
                return b""
            return b""
        try:
            data = self.client.recv(4096)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:
            self.client.close()
            self.client = None
        return data

    def write(self, data: bytes) -> None:
        if self.client is not None:
            try:
                self.client.sendall(data)
            except OSError:
                self.client.close()
                self.client = None

    def describe(self) -> str:
        return f"socket://{self.address[0]}:{self.address[1]}"

    def close(self):
        if self.client:
            self.client.close()
        self.server.close()


def serve(emulator: Emulator, endpoint, duration_s: float | None = None, on_tick=None) -> None:
    """Runs the emulator against the wall clock, moving bytes between it and the endpoint."""
    selector = selectors.DefaultSelector()
    registered = None
    start = time.monotonic()
    try:
        while duration_s is None or emulator.now < duration_s:
            fd = endpoint.fileno()
            if fd != registered:
                if registered is not None:
                    selector.unregister(registered)
                selector.register(fd, selectors.EVENT_READ)
                registered = fd
            selector.select(POLL_S)
            data = endpoint.read()
            now = time.monotonic() - start
            if now - emulator.now > MAX_LAG_S:
                start += now - emulator.now
                now = emulator.now
            emulator.advance_to(now)
            if data:
                emulator.host_write(data)
            out = emulator.host_receive()
            if out:
                endpoint.write(out)
            if on_tick is not None:
                on_tick(emulator)
    finally:
        selector.close()
