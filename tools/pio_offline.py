"""Runs PlatformIO on this project with no registry: local packages made from Debian's toolchain.

Usage: python tools/pio_offline.py [--core DIR] [--platforms DIR] [PIO ARGS...]
  sets up (once; a second call only checks a stamp) a PlatformIO core folder, by default
  build/pio-core, whose packages are links to local folders: the atmelavr and native platform
  sources (../shared/platformio/ by default), Debian's avr-gcc, Arduino AVR core, avrdude and
  doctest, and SCons from PyPI. Then, given PIO ARGS, runs `pio PIO ARGS` against that core
  with every proxy pointed at a local trap: any attempt to reach the network is reported and
  fails the run. platformio.ini is untouched, so with internet `pio` works the normal way.

Hand-written because PlatformIO has no offline mode: it asks its registry for every package,
even for `platform = native`. Each version it asks for is read from PlatformIO and the platform
sources themselves (platform.json, the core's and the doctest runner's pins), so it lives there.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import pathlib
import shutil
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from pio_trap import NetworkTrap  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
ARDUINO_AVR = pathlib.Path("/usr/share/arduino/hardware/arduino/avr")
ARDUINO_ITEMS = ("cores", "variants", "libraries", "bootloaders", "firmwares", "boards.txt", "platform.txt",
                 "programmers.txt")
DOCTEST_H = pathlib.Path("/usr/include/doctest/doctest.h")
SCONS_PIN = "scons==4.11.1"  # the SCons release PlatformIO 6.2 packages as tool-scons 4.41101.0
# Debian's avr-gcc 5.4 <float.h> gives DECIMAL_DIG to C only; the Arduino core's WString.cpp needs
# it in C++ (PlatformIO's own avr-gcc 7.3 defines it). The Makefile adds the same flag.
AVR_GXX_EXTRA = "-DDECIMAL_DIG=__DECIMAL_DIG__"
STAMP = "kiwi-offline.json"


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


def offline_env(core: pathlib.Path, trap: NetworkTrap | None = None) -> dict:
    env = dict(os.environ)
    env.update(PLATFORMIO_CORE_DIR=str(core), PLATFORMIO_LIBDEPS_DIR=str(core / "libdeps"),
               PLATFORMIO_SETTING_ENABLE_TELEMETRY="no", PLATFORMIO_SETTING_CHECK_PLATFORMIO_INTERVAL="3650",
               PLATFORMIO_DISABLE_UPGRADE_CHECK="true", PLATFORMIO_DISABLE_PROGRESSBAR="true",
               PLATFORMIO_NO_ANSI="true")
    if trap is not None:
        for name in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY"):
            env[name] = env[name.lower()] = trap.url
        env["NO_PROXY"] = env["no_proxy"] = ""
    return env


def _pio(args, core, trap, check=True):
    done = subprocess.run([sys.executable, "-m", "platformio", *args], cwd=ROOT, env=offline_env(core, trap),
                          capture_output=True, text=True)
    if check and done.returncode != 0:
        tail = (done.stdout + done.stderr).strip().splitlines()
        raise SetupError(f"pio {' '.join(args)} failed: {tail[-1] if tail else 'no output'}")
    return done


def setup(core: pathlib.Path, platforms: pathlib.Path, trap: NetworkTrap) -> bool:
    """Makes the offline core; False when it was already up to date."""
    import platformio

    for name in ("platform-atmelavr", "platform-native"):
        if not (platforms / name / "platform.json").is_file():
            raise SetupError(f"{platforms / name}/platform.json is missing (--platforms DIR names its parent)")
    packages = wanted(platforms)
    stamp = dict(platformio=platformio.__version__, script=hashlib.sha256(pathlib.Path(__file__).read_bytes())
                 .hexdigest(), platforms=str(platforms.resolve()), packages=[list(p[1:]) for p in packages],
                 envs=_envs())
    stamp_path = core / STAMP
    if stamp_path.is_file() and json.loads(stamp_path.read_text()) == stamp:
        return False
    if core.exists():
        shutil.rmtree(core)
    local = core / "local"
    for make, name, version in packages:
        make(local / name, version)
    tools = [a for _, name, _ in packages if name != "doctest" for a in ("--tool", f"symlink://{local / name}")]
    _pio(["pkg", "install", "-g", "--skip-dependencies", *tools,
          "--platform", f"symlink://{(platforms / 'platform-atmelavr').resolve()}",
          "--platform", f"symlink://{(platforms / 'platform-native').resolve()}"], core, trap)
    # Every env installs the test framework's library (test_dir holds tests), AVR ones included.
    envs = [a for env in stamp["envs"] for a in ("-e", env)]
    _pio(["pkg", "install", *envs, "--no-save", "-l", f"symlink://{local / 'doctest'}"], core, trap)
    stamp_path.write_text(json.dumps(stamp))
    return True


def _envs():
    sys.path.insert(0, str(ROOT / "tools"))
    from pio_env import load

    return [s.split(":", 1)[1] for s in load().sections() if s.startswith("env:")]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--core", type=pathlib.Path, default=ROOT / "build" / "pio-core",
                        help="PlatformIO core folder to make (default build/pio-core)")
    parser.add_argument("--platforms", type=pathlib.Path, default=ROOT.parent / "shared" / "platformio",
                        help="folder holding platform-atmelavr and platform-native (default ../shared/platformio)")
    parser.add_argument("pio_args", nargs=argparse.REMAINDER, help="arguments of pio, e.g. run -e native")
    args = parser.parse_args(argv)
    core = args.core.resolve()
    with NetworkTrap() as trap:
        try:
            made = setup(core, args.platforms, trap)
        except SetupError as exc:
            print(f"pio_offline: {exc}", file=sys.stderr)
            return 1
        print(f"pio_offline: PlatformIO core {core} {'made' if made else 'up to date'}", flush=True)
        code = 0
        if args.pio_args:
            code = subprocess.run([sys.executable, "-m", "platformio", *args.pio_args], cwd=ROOT,
                                  env=offline_env(core, trap)).returncode
    if trap.attempts:
        print(f"pio_offline: PlatformIO tried the network {len(trap.attempts)} times "
              f"(first: {trap.attempts[0]})", file=sys.stderr)
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
