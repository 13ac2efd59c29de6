"""Runs PlatformIO on this project with no registry: local packages made from Debian's toolchain.

Usage: python tools/pio_offline.py [--core DIR] [--platforms DIR] [PIO ARGS...]
  sets up (once; a second call only checks a stamp) a PlatformIO core folder, by default
  build/pio-core, whose packages are links to local folders: the atmelavr and native platform
  sources (../shared/platformio/ where it is, else the trimmed copy in tools/pio-platforms/), Debian's avr-gcc, Arduino AVR core, avrdude and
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
from pio_packages import SetupError, wanted  # noqa: E402
from pio_trap import NetworkTrap  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
STAMP = "kiwi-offline.json"


def offline_env(core: pathlib.Path, trap: NetworkTrap) -> dict:
    """The environment of pio: this core, libraries in it (not in .pio/), no telemetry, the trap."""
    env = dict(os.environ)
    env.update(PLATFORMIO_CORE_DIR=str(core), PLATFORMIO_LIBDEPS_DIR=str(core / "libdeps"),
               PLATFORMIO_SETTING_ENABLE_TELEMETRY="no", PLATFORMIO_DISABLE_UPGRADE_CHECK="true",
               PLATFORMIO_DISABLE_PROGRESSBAR="true", PLATFORMIO_NO_ANSI="true")
    for name in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY"):
        env[name] = env[name.lower()] = trap.url
    env["NO_PROXY"] = env["no_proxy"] = ""
    return env


def _pio(args, core, trap):
    done = subprocess.run([sys.executable, "-m", "platformio", *args], cwd=ROOT, env=offline_env(core, trap),
                          capture_output=True, text=True)
    if done.returncode != 0:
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
    scripts = _digest(pathlib.Path(__file__).parent / n for n in ("pio_offline.py", "pio_packages.py"))
    stamp = dict(platformio=platformio.__version__, scripts=scripts, platforms=str(platforms.resolve()),
                 packages=[list(p[1:]) for p in packages], envs=_envs())
    stamp_path = core / STAMP
    if stamp_path.is_file() and json.loads(stamp_path.read_text()) == stamp:
        return False
    if core.exists():
        if any(core.iterdir()) and not stamp_path.is_file():
            raise SetupError(f"{core} holds something else than an offline core made here; name a new folder")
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


def _made_from(core: pathlib.Path) -> pathlib.Path:
    """The platforms folder of an existing core, so that a later call needs no --platforms."""
    try:
        return pathlib.Path(json.loads((core / STAMP).read_text())["platforms"])
    except (OSError, ValueError, KeyError):
        beside = ROOT.parent / "shared" / "platformio"
        return beside if (beside / "platform-atmelavr").is_dir() else ROOT / "tools" / "pio-platforms"


def _digest(paths) -> str:
    sha = hashlib.sha256()
    for path in paths:
        sha.update(path.read_bytes())
    return sha.hexdigest()


def _envs():
    sys.path.insert(0, str(ROOT / "tools"))
    from pio_env import load

    return [s.split(":", 1)[1] for s in load().sections() if s.startswith("env:")]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--core", type=pathlib.Path, default=ROOT / "build" / "pio-core",
                        help="PlatformIO core folder to make (default build/pio-core)")
    parser.add_argument("--platforms", type=pathlib.Path, default=None,
                        help="folder holding platform-atmelavr and platform-native (default: the one the core "
                             "was made from, else ../shared/platformio, else tools/pio-platforms)")
    parser.add_argument("pio_args", nargs=argparse.REMAINDER, help="arguments of pio, e.g. run -e native")
    args = parser.parse_args(argv)
    core = args.core.resolve()
    try:
        import platformio  # noqa: F401
    except ImportError:
        print(f"pio_offline: PlatformIO is not installed for {sys.executable} (pip install '.[firmware]')",
              file=sys.stderr)
        return 1
    with NetworkTrap() as trap:
        try:
            made = setup(core, args.platforms or _made_from(core), trap)
        except SetupError as exc:
            print(f"pio_offline: {exc}", file=sys.stderr)
            return 1
        print(f"pio_offline: PlatformIO core {core} {'made' if made else 'up to date'}", flush=True)
        code = 0
        if args.pio_args:
            try:
                code = subprocess.run([sys.executable, "-m", "platformio", *args.pio_args], cwd=ROOT,
                                      env=offline_env(core, trap)).returncode
            except KeyboardInterrupt:
                code = 130
    if trap.attempts:
        print(f"pio_offline: PlatformIO tried the network {len(trap.attempts)} times "
              f"(first: {trap.attempts[0]})", file=sys.stderr)
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
