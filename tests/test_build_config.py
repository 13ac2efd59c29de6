"""The Makefile builds the firmware from the sources and flags platformio.ini names, and no others."""
import configparser
import pathlib
import re
import shlex
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
AVR_ENVS = ["megaatmega2560", "megaatmega2560_115200", "megaatmega2560_raw", "megaatmega2560_raw_confirm"]


def _ini():
    parser = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";",))
    parser.optionxform = str
    parser.read(ROOT / "platformio.ini")
    return parser


def _dry_run(target):
    out = subprocess.run(["make", "-B", "-n", target], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return [line for line in out.splitlines() if "avr-g++" in line or line.startswith("g++")]


def test_platformio_ini_has_the_environments_users_need():
    ini = _ini()
    assert ini.get("platformio", "src_dir") == "firmware/src"
    assert ini.get("platformio", "include_dir") == "firmware/include"
    mega = ini["env:megaatmega2560"]
    assert (mega["platform"], mega["board"], mega["framework"]) == ("atmelavr", "megaatmega2560", "arduino")
    assert "KIWI_PROTOCOL_RAW=1" in ini.get("env:megaatmega2560_raw", "build_flags")
    assert "KIWI_RAW_CONFIRM=1" in ini.get("env:megaatmega2560_raw_confirm", "build_flags")
    assert ini.get("env:native", "platform") == "native"
    assert ini.get("env:native", "test_framework") == "doctest"
    assert ini.get("env:native", "test_build_src") == "yes"


@pytest.mark.parametrize("env", AVR_ENVS)
def test_makefile_compiles_exactly_the_ini_sources_with_the_ini_flags(env):
    ini = _ini()
    flags = subprocess.run(["python3", "tools/pio_env.py", env, "build_flags"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    sources = subprocess.run(["python3", "tools/pio_env.py", env, "--list"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    lines = [line for line in _dry_run(f"build/{env}/firmware.elf") if f"build/{env}/firmware/" in line]
    compiled = sorted(re.search(r"-c (\S+)", line).group(1) for line in lines)
    assert compiled == sorted(sources)
    raw_flags = ini.get(f"env:{env}", "build_flags")
    if "${" not in raw_flags:
        assert flags == raw_flags.split()
    mcu = subprocess.run(["python3", "tools/pio_env.py", env, "board_build.mcu"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.strip()
    for line in lines:
        words = shlex.split(line)
        assert f"-mmcu={mcu}" in words
        # The ini's flags appear in order, as one run, in every compile line.
        joined = " ".join(words)
        assert " ".join(flags) in joined, line


def test_native_tests_use_the_native_env_sources_and_flags():
    flags = subprocess.run(["python3", "tools/pio_env.py", "native", "build_flags"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    sources = subprocess.run(["python3", "tools/pio_env.py", "native", "--list"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    assert sources and not any("/avr/" in s for s in sources)
    lines = _dry_run("build/native/test_core")
    assert len(lines) == 1
    words = shlex.split(lines[0])
    assert " ".join(flags) in " ".join(words)
    for src in sources:
        assert src in words


def test_no_arduino_include_outside_the_hardware_layer():
    checked = 0
    for path in list((ROOT / "firmware").rglob("*.h")) + list((ROOT / "firmware").rglob("*.cpp")):
        if path.parent.name == "avr":
            continue
        text = re.sub(r"//[^\n]*", "", path.read_text())
        assert "Arduino.h" not in text, path
        assert not re.search(r"\b(PORT[A-L]|DDR[A-L]|PIN[A-L])\b|\b(cli|sei)\(\)|\bSerial\d?\.", text), path
        checked += 1
    assert checked >= 15


@pytest.mark.parametrize("target", ["build/fuzz/fuzz_frame_parser", "build/fuzz/libkiwi_parser.so"])
def test_fuzz_targets_and_the_shim_build_from_the_native_env(target):
    flags = subprocess.run(["python3", "tools/pio_env.py", "native", "build_flags"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split()
    sources = subprocess.run(["python3", "tools/pio_env.py", "native", "--list"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    out = subprocess.run(["make", "-B", "-n", target], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    [line] = [line for line in out.splitlines() if line.startswith(("clang++-14", "g++"))]
    words = shlex.split(line)
    assert " ".join(flags) in " ".join(words)
    assert all(src in words for src in sources)
    if "fuzz_" in target:
        assert "-fsanitize=fuzzer,address,undefined" in words
