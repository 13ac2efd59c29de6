"""The local folders PlatformIO takes for its registry packages: Debian's tools, SCons from PyPI.

Each folder gets the package.json (or library.json) and the .piopm owner file PlatformIO looks
for; `wanted` reads the version each must have from PlatformIO and the platform sources.
"""
from __future__ import annotations

import json
import pathlib
import shutil
import subprocess
import sys

ARDUINO_AVR = pathlib.Path("/usr/share/arduino/hardware/arduino/avr")
ARDUINO_ITEMS = ("cores", "variants", "libraries", "bootloaders", "firmwares", "boards.txt", "platform.txt",
                 "programmers.txt")
DOCTEST_H = pathlib.Path("/usr/include/doctest/doctest.h")
SCONS_PIN = "scons==4.11.1"  # the SCons release PlatformIO 6.2 packages as tool-scons 4.41101.0
# Debian's avr-gcc 5.4 <float.h> gives DECIMAL_DIG to C only; the Arduino core's WString.cpp needs
# it in C++ (PlatformIO's own avr-gcc 7.3 defines it). The Makefile adds the same flag.
AVR_GXX_EXTRA = "-DDECIMAL_DIG=__DECIMAL_DIG__"


class SetupError(Exception):
    """A missing input of the offline setup; the message is one line."""


def _pinned(spec: str) -> str:
    """The lowest version a `~X.Y.Z` / `^X.Y.Z` requirement accepts."""
    return spec.lstrip("~^=")


def _piopm(kind, owner, name, version):
    # PlatformIO matches an installed package's owner against `platformio/...`; a symlinked folder
    # has none unless its .piopm names it, and without it PlatformIO goes back to the registry.
    return {"type": kind, "name": name, "version": version,
            "spec": {"owner": owner, "id": None, "name": name, "requirements": None, "uri": None}}


def _write_package(folder: pathlib.Path, kind, owner, name, version, extra_manifest=None):
    manifest = dict(name=name, version=version, **(extra_manifest or {}))
    (folder / ("library.json" if kind == "library" else "package.json")).write_text(json.dumps(manifest, indent=1))
    (folder / ".piopm").write_text(json.dumps(_piopm(kind, owner, name, version)))


def _fresh(folder: pathlib.Path) -> pathlib.Path:
    if folder.is_symlink() or folder.is_file():
        folder.unlink()
    elif folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    return folder


def _link(target: pathlib.Path, link: pathlib.Path):
    if not target.exists():
        raise SetupError(f"{target} is missing (make deps installs the Debian packages)")
    link.symlink_to(target)


def make_toolchain(folder, version):
    bin_dir = (_fresh(folder) / "bin")
    bin_dir.mkdir()
    tools = sorted(pathlib.Path("/usr/bin").glob("avr-*"))
    if not any(t.name == "avr-g++" for t in tools):
        raise SetupError("/usr/bin/avr-g++ is missing (make deps installs gcc-avr)")
    for tool in tools:
        if tool.name in ("avr-g++", "avr-c++"):
            wrapper = bin_dir / tool.name
            wrapper.write_text(f'#!/bin/sh\nexec {tool} {AVR_GXX_EXTRA} "$@"\n')
            wrapper.chmod(0o755)
        else:
            _link(tool, bin_dir / tool.name)
    _write_package(folder, "tool", "platformio", "toolchain-atmelavr", version,
                   {"description": "Debian's avr-gcc, avr-binutils and avr-libc"})


def make_framework(folder, version):
    _fresh(folder)
    for item in ARDUINO_ITEMS:
        _link(ARDUINO_AVR / item, folder / item)
    _write_package(folder, "tool", "platformio", "framework-arduino-avr", version,
                   {"description": "Debian's Arduino AVR core (arduino-core-avr)"})


def make_avrdude(folder, version):
    (_fresh(folder) / "bin").mkdir()
    _link(pathlib.Path("/usr/bin/avrdude"), folder / "bin" / "avrdude")
    _link(pathlib.Path("/etc/avrdude.conf"), folder / "avrdude.conf")
    _write_package(folder, "tool", "platformio", "tool-avrdude", version, {"description": "Debian's avrdude"})


def make_scons(folder, version):
    _fresh(folder)
    pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(folder), SCONS_PIN]
    done = subprocess.run(pip, capture_output=True, text=True)
    if done.returncode != 0:
        raise SetupError(f"pip could not install {SCONS_PIN}: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
    # PlatformIO runs `python DIR/scons.py`, as its own tool-scons package provides it.
    (folder / "scons.py").write_text(
        '"""SCons launcher for PlatformIO (tool-scons), over the SCons package in this folder."""\n'
        "import os\nimport sys\n\n"
        "sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))\n"
        "from SCons.Script import main  # noqa: E402\n\nmain()\n")
    _write_package(folder, "tool", "platformio", "tool-scons", version, {"description": SCONS_PIN})


def make_doctest(folder, version):
    _fresh(folder)
    _link(DOCTEST_H, folder / "doctest.h")
    # PlatformIO's doctest runner pins this version; Debian's 2.4.9 header passes its checks.
    _write_package(folder, "library", "doctest", "doctest", version,
                   {"headers": "doctest.h", "frameworks": "*", "platforms": "*"})


def wanted(platforms: pathlib.Path):
    """(maker, folder name, version) of every local package, the versions PlatformIO asks for."""
    from platformio.dependencies import get_core_dependencies
    from platformio.test.runners.doctest import DoctestTestRunner

    avr = json.loads((platforms / "platform-atmelavr" / "platform.json").read_text())["packages"]
    doctest = next(d for d in DoctestTestRunner.EXTRA_LIB_DEPS if d.startswith("doctest/"))
    return [
        (make_scons, "tool-scons", _pinned(get_core_dependencies()["tool-scons"])),
        (make_toolchain, "toolchain-atmelavr", _pinned(avr["toolchain-atmelavr"]["version"])),
        (make_framework, "framework-arduino-avr", _pinned(avr["framework-arduino-avr"]["version"])),
        (make_avrdude, "tool-avrdude", _pinned(avr["tool-avrdude"]["version"])),
        (make_doctest, "doctest", _pinned(doctest.split("@", 1)[1])),
    ]
