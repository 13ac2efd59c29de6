"""The images `pio run` builds (`make pio-test`) are the Makefile's, and an upload reaches avrdude right.

`make test` builds both sets of images before pytest. Without them these tests skip, except
under CI=true, where they fail: a CI run must have exercised the PlatformIO path.
"""
import configparser
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import tty

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent

def _avr_envs() -> list[str]:
    """Every env of platformio.ini but the native one (the Makefile's AVR_ENVS names the same)."""
    ini = configparser.ConfigParser(interpolation=None)
    ini.read(ROOT / "platformio.ini")
    return [name.removeprefix("env:") for name in ini.sections() if name.startswith("env:") and name != "env:native"]


AVR_ENVS = _avr_envs()
# PlatformIO's builder differs from the Makefile's in ARDUINO=10808 (not 10807) and -fpermissive,
# neither of which changes code today; a few bytes leave room for the link order.
SIZE_TOLERANCE_BYTES = 16


def _need(*paths):
    missing = [str(p.relative_to(ROOT)) for p in paths if not p.is_file()]
    if missing:
        reason = (f"needs {', '.join(missing)}: `make pio-test` builds .pio/, `make firmware` build/; "
                  "`make test` builds both")
        if os.environ.get("CI") == "true":
            pytest.fail(reason, pytrace=False)
        pytest.skip(reason)


def _images(env):
    pio, make = ROOT / ".pio" / "build" / env / "firmware.elf", ROOT / "build" / env / "firmware.elf"
    _need(pio, make)
    return pio, make


def _size(elf):
    """(flash, static RAM) in bytes, as `avr-size -C` counts them."""
    out = subprocess.run(["avr-size", "-A", "-d", str(elf)], capture_output=True, text=True, check=True).stdout
    sections = {m.group(1): int(m.group(2)) for m in re.finditer(r"^\.(\w+)\s+(\d+)", out, re.M)}
    return (sections.get("text", 0) + sections.get("data", 0),
            sections.get("data", 0) + sections.get("bss", 0) + sections.get("noinit", 0))


@pytest.mark.parametrize("env", AVR_ENVS)
def test_pio_image_has_the_makefile_images_flash_and_ram(env):
    pio, make = _images(env)
    (pio_flash, pio_ram), (make_flash, make_ram) = _size(pio), _size(make)
    assert make_flash > 4000 and make_ram > 300
    assert abs(pio_flash - make_flash) <= SIZE_TOLERANCE_BYTES, (pio_flash, make_flash)
    assert abs(pio_ram - make_ram) <= SIZE_TOLERANCE_BYTES, (pio_ram, make_ram)


def _identify(elf):
    """`kiwi info --json` against `kiwi emulate --firmware ELF` (the image under simavr)."""
    emu = subprocess.Popen([sys.executable, "-m", "host.cli", "emulate", "--firmware", str(elf), "--for", "60"],
                           cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = emu.stdout.readline()
        port = re.search(r"serving on (\S+)", first)
        assert port, first + emu.stderr.read()
        info = subprocess.run([sys.executable, "-m", "host.cli", "info", "--port", port.group(1), "--json",
                               "--listen", "0.5"], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert info.returncode == 0, info.stderr
        return json.loads(info.stdout)
    finally:
        emu.send_signal(signal.SIGINT)
        try:
            emu.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            emu.kill()
            emu.communicate()


def test_pio_image_identifies_as_the_makefile_image_under_simavr():
    pio, make = _images("megaatmega2560")
    _need(ROOT / "build" / "fil" / "kiwi_fil")
    got, want = _identify(pio), _identify(make)
    keys = ("firmware", "protocol", "build_id", "baud", "telemetry_period_ms", "command_timeout_ms")
    assert {k: got[k] for k in keys} == {k: want[k] for k in keys}
    assert got["build_id"] != "00000000"  # PlatformIO passes KIWI_BUILD_ID (tools/pio_build_id.py)
    assert got["samples"] >= 10 and got["mcu"]["crc_errors"] == 0


def test_upload_reaches_avrdude_with_the_mega_bootloaders_part_programmer_and_baud(tmp_path):
    _images("megaatmega2560")
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    # A pseudo-terminal has no DTR line: PlatformIO's reset pulse before avrdude (its "flushing")
    # fails on one, so this run turns it off; avrdude's own DTR toggle only warns. The build goes
    # to tmp_path so that the changed configuration does not clean .pio/build.
    conf = tmp_path / "upload.ini"
    conf.write_text(f"[platformio]\nextra_configs = {ROOT / 'platformio.ini'}\nbuild_dir = {tmp_path / 'build'}\n\n"
                    "[env:megaatmega2560]\nboard_upload.disable_flushing = true\n")
    try:
        done = subprocess.run([sys.executable, "tools/pio_offline.py", "run", "-c", str(conf), "-v",
                               "-e", "megaatmega2560", "-t", "upload", "--upload-port", port],
                              cwd=ROOT, capture_output=True, text=True, timeout=300)
    finally:
        os.close(master)
        os.close(slave)
    out = done.stdout + done.stderr
    assert done.returncode != 0, out[-2000:]
    command = next((line for line in out.splitlines() if line.startswith("avrdude ") and " -U flash:w:" in line),
                   None)
    assert command, out[-2000:]
    words = command.split()
    pairs = {words[i]: words[i + 1] for i in range(len(words) - 1) if words[i] in ("-p", "-c", "-b", "-P")}
    assert pairs == {"-p": "atmega2560", "-c": "wiring", "-b": "115200", "-P": port}
    assert re.search(r"-U flash:w:\S+/megaatmega2560/firmware\.hex:i$", command)
    timeouts = [line for line in out.splitlines() if "timeout communicating with programmer" in line]
    assert len(timeouts) == 1, out[-2000:]
    assert "[FAILED]" in out


def test_the_network_trap_names_each_attempt_and_lets_none_through():
    import urllib.error
    import urllib.request

    sys.path.insert(0, str(ROOT / "tools"))
    from pio_trap import NetworkTrap

    with NetworkTrap() as trap:
        opener = urllib.request.build_opener(urllib.request.ProxyHandler({"http": trap.url}))
        with pytest.raises((urllib.error.URLError, ConnectionError, OSError)):
            opener.open("http://registry.example/v3/packages", timeout=5)
    assert trap.attempts == ["GET http://registry.example/v3/packages HTTP/1.1"]
