"""Every file and option the CLI takes, given bad input of each class: one line naming it, a non-zero exit, no traceback.

Classes: bytes that are not UTF-8, a directory where a file belongs, a folder that does not
exist, a port or number out of range, NaN and inf, JSON nested 100,000 deep, a JSON integer of
5,001 digits. Each case runs `python -m host.cli ...` in a subprocess, as a user would.
"""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOT_UTF8 = b"\xff\xfe\x00bad \xc3\x28"
ROBOT_TOML = (ROOT / "config" / "robot.toml").read_text()


def _files(tmp: Path) -> dict[str, Path]:
    """The bad inputs, by name, written into tmp."""
    f = {}

    def put(name, data):
        path = tmp / name
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
        f[name] = path

    put("bad.csv", b"x_m,y_m\n0,0\n1,0\n" + NOT_UTF8)
    put("bad.json", b'{"points": [[0, 0], [1, 0], [1, 1]], "units": "m"' + NOT_UTF8 + b"}")
    put("deep.json", "[" * 100_000 + "]" * 100_000)
    put("deep_points.json", '{"points": ' + "[" * 100_000 + "]" * 100_000 + "}")
    put("bigint.json", '{"points": [[0, 0], [1, 0], [' + "9" * 5001 + ", 1]]}")
    put("bigfloat.json", '{"points": [[0, 0], [1, 0], [1e400, 1]]}')
    put("nan.json", '{"points": [[0, 0], [NaN, 0], [1, 1]]}')
    put("bad.toml", NOT_UTF8)
    put("robot_bigint.toml", ROBOT_TOML.replace("mass_kg = 12.0", "mass_kg = " + "9" * 5001))
    put("robot_inf.toml", ROBOT_TOML.replace("mass_kg = 12.0", "mass_kg = inf"))
    put("world_bigint.toml", (ROOT / "scenarios" / "empty.toml").read_text().replace("x_max_m = 10.0",
                                                                                  "x_max_m = " + "9" * 5001))
    put("deep.toml", "a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    controller = (ROOT / "config" / "controller.toml").read_text()
    put("controller_nan.toml", controller.replace("kp_xy = 2.0 ", "kp_xy = nan ", 1))
    put("controller_bigint.toml", controller.replace("kp_xy = 2.0 ", "kp_xy = " + "9" * 5001 + " ", 1))
    put("ok.csv", "x_m,y_m\n0,0\n0.5,0\n1,0\n")
    for name in ("dir.csv", "dir.json", "dir.toml", "dir.jsonl", "dir.png", "dir.elf"):
        (tmp / name).mkdir()
        f[name] = tmp / name
    return f


EMU = ["--port", "emu://empty"]
RUN = ["run", *EMU]
DRIVE = ["drive", *EMU, "--vx", "0.1", "--for", "0.2"]

# (args with <name> for a file of _files, what the last line of stderr must say)
CASES = {
    # the cases
    "trajectory csv not utf-8": (RUN + ["--trajectory", "<bad.csv>"], "bad.csv: not valid UTF-8"),
    "trajectory json not utf-8": (RUN + ["--trajectory", "<bad.json>"], "bad.json: not valid UTF-8"),
    "trajectory json 100,000 deep": (RUN + ["--trajectory", "<deep.json>"], "deep.json: nested too deeply"),
    "trajectory points 100,000 deep": (RUN + ["--trajectory", "<deep_points.json>"], "deep_points.json: nested too deeply"),
    "trajectory json 5,001 digits": (RUN + ["--trajectory", "<bigint.json>"], "bigint.json: an integer of 5001 digits"),
    "trajectory is a directory (.csv)": (RUN + ["--trajectory", "<dir.csv>"], "dir.csv: is a directory"),
    "trajectory is a directory (.json)": (RUN + ["--trajectory", "<dir.json>"], "dir.json: is a directory"),
    "controller config not utf-8": (RUN + ["--controller-config", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    # A plot's folder is made before the run, as a log's is; one that cannot be is refused before
    # the port is even opened (the port here does not exist, so a later check would name it).
    "run --plot into a folder that cannot be": (["run", "--port", "/dev/no-such-port", "--plot", "<ok.csv>/run.png"],
                                                "--plot"),
    "drive --plot into a folder that cannot be": (["drive", "--port", "/dev/no-such-port", "--vx", "0.1", "--for",
                                                   "0.2", "--plot", "<ok.csv>/drive.png"], "--plot"),
    "emulate --tcp 99999": (["emulate", "--tcp", "99999", "--for", "0.1"], "--tcp = 99999 must be within 0-65535"),
    # trajectories, further
    "trajectory json 1e400": (RUN + ["--trajectory", "<bigfloat.json>"], "is not a finite number"),
    "trajectory json NaN": (RUN + ["--trajectory", "<nan.json>"], "is not a finite number"),
    "demo trajectory not utf-8": (["demo", "--trajectory", "<bad.csv>"], "bad.csv: not valid UTF-8"),
    "demo trajectory is a directory": (["demo", "--trajectory", "<dir.json>"], "dir.json: is a directory"),
    # robot descriptions
    "robot not utf-8": (["wheels", "--robot", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "robot is a directory": (["wheels", "--robot", "<dir.toml>"], "dir.toml: is a directory"),
    "robot integer of 5,001 digits": (["wheels", "--robot", "<robot_bigint.toml>"], "5001 digits at line 5 (mass_kg)"),
    "robot inf": (["wheels", "--robot", "<robot_inf.toml>"], "body.mass_kg = inf"),
    "robot nested 100,000 deep": (["wheels", "--robot", "<deep.toml>"], "deep.toml: nested too deeply"),
    "run robot not utf-8": (RUN + ["--robot", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "emulate robot not utf-8": (["emulate", "--robot", "<bad.toml>", "--for", "0.1"], "bad.toml: not valid UTF-8"),
    "emulate robot is a directory": (["emulate", "--robot", "<dir.toml>", "--for", "0.1"], "dir.toml: is a directory"),
    # controller configs
    "controller config is a directory": (RUN + ["--controller-config", "<dir.toml>"], "dir.toml: is a directory"),
    "controller config nan": (RUN + ["--controller-config", "<controller_nan.toml>"], "outer.kp_xy = nan"),
    "controller config 5,001 digits": (RUN + ["--controller-config", "<controller_bigint.toml>"],
                                       "5001 digits at line 8 (kp_xy)"),
    "controller config nested 100,000 deep": (RUN + ["--controller-config", "<deep.toml>"], "nested too deeply"),
    "eval controller config not utf-8": (["eval", "--controller-config", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "ui controller config not utf-8": (["ui", "--controller-config", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    # worlds
    "emulate world not utf-8": (["emulate", "--world", "<bad.toml>", "--for", "0.1"], "bad.toml: not valid UTF-8"),
    "emulate world is a directory": (["emulate", "--world", "<dir.toml>", "--for", "0.1"], "dir.toml: is a directory"),
    "emulate world integer of 5,001 digits": (["emulate", "--world", "<world_bigint.toml>", "--for", "0.1"],
                                              "5001 digits at line 8 (x_max_m)"),
    "emulate world nested 100,000 deep": (["emulate", "--world", "<deep.toml>", "--for", "0.1"], "nested too deeply"),
    "run room not utf-8": (RUN + ["--room", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "run room is a directory": (RUN + ["--room", "<dir.toml>"], "dir.toml: is a directory"),
    "run port world not utf-8": (["run", "--port", "emu://<bad.toml>"], "bad.toml: not valid UTF-8"),
    "demo world not utf-8": (["demo", "--world", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "eval world is a directory": (["eval", "--world", "<dir.toml>"], "dir.toml: is a directory"),
    "ui room not utf-8": (["ui", "--room", "<bad.toml>"], "bad.toml: not valid UTF-8"),
    "run map world not utf-8": (RUN + ["--cloud", "http://127.0.0.1:9", "--cloud-fallback", "--map", "m=<bad.toml>"],
                                "bad.toml: not valid UTF-8"),
    "cloud serve map not utf-8": (["cloud", "serve", "--map", "m=<bad.toml>"], "bad.toml: not valid UTF-8"),
    "cloud serve map 5,001 digits": (["cloud", "serve", "--map", "m=<world_bigint.toml>"], "5001 digits"),
    # logs and output folders
    "run log is a directory": (RUN + ["--log", "<dir.jsonl>"], "dir.jsonl: Is a directory"),
    "run log into a folder that cannot be": (RUN + ["--log", "<ok.csv>/run.jsonl"], "run.jsonl"),
    "run plot is a directory": (RUN + ["--plot", "<dir.png>"], "dir.png: is a directory"),
    "drive plot is a directory": (DRIVE + ["--plot", "<dir.png>"], "dir.png: is a directory"),
    "emulate truth log into a folder that cannot be": (["emulate", "--truth-log", "<ok.csv>/t.jsonl", "--for", "0.1"],
                                                       "--truth-log"),
    "emulate truth log is a directory": (["emulate", "--truth-log", "<dir.jsonl>", "--for", "0.1"],
                                         "dir.jsonl: is a directory"),
    "demo out is a file": (["demo", "--out", "<ok.csv>"], "ok.csv: is a file, not a folder"),
    "eval out is a file": (["eval", "--out", "<ok.csv>"], "ok.csv: is a file, not a folder"),
    "study out is a file": (["study", "roadmap", "--quick", "--out", "<ok.csv>"], "ok.csv: is a file, not a folder"),
    "demo out below a file": (["demo", "--out", "<ok.csv>/demo"], "--out"),
    "emulate firmware is a directory": (["emulate", "--firmware", "<dir.elf>", "--for", "0.1"], "dir.elf"),
    # ports
    "emulate --tcp -1": (["emulate", "--tcp", "-1", "--for", "0.1"], "--tcp = -1 must be within 0-65535"),
    "emulate --gdb 70000": (["emulate", "--firmware", "<dir.elf>", "--gdb", "70000", "--for", "0.1"],
                            "--gdb = 70000 must be within 0-65535"),
    "ui --http-port 99999": (["ui", "--http-port", "99999"], "--http-port = 99999 must be within 0-65535"),
    "cloud serve --port 99999": (["cloud", "serve", "--port", "99999"], "--port = 99999 must be within 0-65535"),
    "run port socket beyond 65535": (["run", "--port", "socket://127.0.0.1:99999"], "socket://127.0.0.1:99999"),
    "study scheduler port beyond 65535": (["study", "roadmap", "--quick", "--scheduler", "tcp://127.0.0.1:99999"],
                                          "--scheduler tcp://127.0.0.1:99999"),
    # numbers
    "baud 0": (RUN + ["--baud", "0"], "--baud = 0 must be within"),
    "baud of 30 digits": (RUN + ["--baud", "9" * 30], "--baud"),
    "timeout nan": (RUN + ["--timeout", "nan"], "--timeout = nan"),
    "run speed inf": (RUN + ["--speed", "inf"], "--speed inf"),
    "cloud wait nan": (RUN + ["--cloud", "http://127.0.0.1:9", "--cloud-wait-s", "nan"], "--cloud-wait-s = nan"),
    "info listen inf": (["info", *EMU, "--listen", "inf"], "--listen = inf"),
    "wheels heading nan": (["wheels", "--heading", "nan"], "--heading"),
    "emulate for nan": (["emulate", "--for", "nan"], "--for = nan"),
    "eval jobs 0": (["eval", "--jobs", "0"], "--jobs 1-16"),
    "eval seeds 0": (["eval", "--seeds", "0"], "--seeds must be 1-50"),
    "study workers 0": (["study", "roadmap", "--quick", "--workers", "0"], "--workers = 0 must be within 1-256"),
    "cloud serve refresh nan": (["cloud", "serve", "--refresh-s", "nan"], "--refresh-s"),
    "cloud serve precomputes 0": (["cloud", "serve", "--max-precomputes", "0"], "--max-precomputes"),
    "cloud serve latency inf": (["cloud", "serve", "--inject-latency-ms", "inf"], "--inject-latency-ms"),
}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return _files(tmp_path_factory.mktemp("bad"))


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_line_naming_it(files, case):
    template, expect = CASES[case]
    args = [re.sub(r"<([^>]+)>", lambda m: str(files[m.group(1)]), a) for a in template]
    result = subprocess.run([sys.executable, "-m", "host.cli", *args], capture_output=True, text=True, timeout=40,
                            cwd=ROOT)
    assert "Traceback" not in result.stderr + result.stdout, result.stderr[-2000:]
    assert result.returncode == 2, (result.returncode, result.stderr[-500:])
    last = result.stderr.strip().splitlines()[-1] if result.stderr.strip() else ""
    assert expect in last, result.stderr[-500:]
    assert len(last) < 400


def test_a_plot_into_a_folder_that_does_not_exist_yet_is_written_there(tmp_path):
    """The folder is made before the run (as --log does), so the plot of a finished run is never lost."""
    plot = tmp_path / "new" / "folder" / "drive.png"
    result = subprocess.run([sys.executable, "-m", "host.cli", *DRIVE, "--plot", str(plot)], capture_output=True,
                            text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr[-2000:]
    assert plot.stat().st_size > 0
