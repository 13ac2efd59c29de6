"""avr-gdb attaches to the image running in the loop (simavr's gdb stub), stops it in an ISR and reads it."""
import shutil
import socket
import subprocess
import threading

import pytest

from device_models import require_firmware_in_the_loop
from sim_device.fil_device import FirmwareInTheLoop
from sim_device.firmware_model import FirmwareParams


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_avr_gdb_breaks_in_the_sonar_isr_and_reads_memory():
    elf = require_firmware_in_the_loop()
    gdb = shutil.which("avr-gdb")
    if gdb is None:
        pytest.fail("avr-gdb not found: Debian package gdb-avr (`make deps` installs it)", pytrace=False)
    port = _free_port()
    uplink = []
    fil = FirmwareInTheLoop(elf, FirmwareParams(), lambda t, data: uplink.append(data), lambda sensor, pose: 18500.0,
                            lambda: (0.0, 0.0, 0.0), lambda: (0, 0, 0), gdb_port=port)
    errors = []

    def run():  # halted until gdb says continue; then to 50 ms
        try:
            fil.service(0.05)
        except Exception as exc:  # reported below, in the test's thread
            errors.append(exc)

    runner = threading.Thread(target=run, daemon=True)
    runner.start()
    try:
        out = subprocess.run([gdb, "-q", "-batch", "-ex", f"target remote :{port}", "-ex", "break __vector_9",
                              "-ex", "continue", "-ex", "print/x *(unsigned char *)&kiwi_reset_cause", elf],
                             capture_output=True, text=True, timeout=60).stdout
        runner.join(30)
    finally:
        fil.close()
    print(out)
    assert "Breakpoint 1, " in out and "in __vector_9 ()" in out  # PCINT0: the sonars' pin-change ISR
    assert "$1 = 0x1" in out  # the reset cause main.cpp captured: power-on
    assert not runner.is_alive() and not errors
    assert fil.stats.triggers >= 1 and uplink  # once gdb let go, the image ran on and sent telemetry
