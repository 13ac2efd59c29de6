"""The Makefile builds the firmware from the sources and flags platformio.ini names, and no others.

What the ini names is read by PlatformIO itself (its ProjectConfig and source filter), not by
tools/pio_env.py, the script the Makefile reads the ini with: that would check it against itself.
"""
import configparser
import pathlib
import re
import shlex
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
AVR_ENVS = ["megaatmega2560", "megaatmega2560_115200", "megaatmega2560_raw", "megaatmega2560_raw_confirm"]
SOURCE_EXTENSIONS = ["c", "cpp", "S"]


def _pio(env):
    """(build flags, sources, MCU) of an env as PlatformIO reads platformio.ini (the firmware extra)."""
    try:
        from platformio import fs
        from platformio.project.config import ProjectConfig
    except ImportError:
        pytest.fail("platformio is not installed (pip install '.[firmware]'; make test installs it)", pytrace=False)
    config = ProjectConfig(str(ROOT / "platformio.ini"))
    section = f"env:{env}"
    src_dir = ROOT / config.get("platformio", "src_dir")
    sources = [f"{src_dir.relative_to(ROOT)}/{name}" for name in
               fs.match_src_files(str(src_dir), config.get(section, "build_src_filter"), SOURCE_EXTENSIONS)]
    return " ".join(config.get(section, "build_flags")), sorted(sources), config.get(section, "board_build.mcu", None)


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
    flags, sources, mcu = _pio(env)
    lines = [line for line in _dry_run(f"build/{env}/firmware.elf") if f"build/{env}/firmware/" in line]
    compiled = sorted(re.search(r"-c (\S+)", line).group(1) for line in lines)
    assert compiled == sources
    assert any("/avr/" in s for s in sources)
    for line in lines:
        joined = " ".join(shlex.split(line))
        assert f"-mmcu={mcu}" in joined.split()
        # The ini's flags appear in order, as one run, in every compile line.
        assert flags in joined, line


def test_native_tests_use_the_native_env_sources_and_flags():
    flags, sources, _ = _pio("native")
    assert sources and not any("/avr/" in s for s in sources)
    lines = _dry_run("build/native/test_core")
    assert len(lines) == 1
    words = shlex.split(lines[0])
    assert flags in " ".join(words)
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
    flags, sources, _ = _pio("native")
    out = subprocess.run(["make", "-B", "-n", target], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    [line] = [line for line in out.splitlines() if line.startswith(("clang++-14", "g++"))]
    words = shlex.split(line)
    assert flags in " ".join(words)
    assert all(src in words for src in sources)
    if "fuzz_" in target:
        assert "-fsanitize=fuzzer,address,undefined" in words
