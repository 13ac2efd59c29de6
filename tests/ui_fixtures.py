"""Shared by the ui tests: the app served in a thread on the paced two-obstacle world, and Debian's chromium."""
from __future__ import annotations

import os
import shutil

import pytest

from host.control.config import load_controller_config
from host.robot import load_robot
from host.ui.app import create_app
from host.ui.runner import RunHost
from host.ui.server import ServerThread
from sim_device.emulator import resolve_world

CHROMIUM = "/usr/bin/chromium"


def serve(port: str = "emu://two_obstacles", token: str | None = None, pace: bool = True):
    robot = load_robot(None)
    host = RunHost(robot, load_controller_config(None), port, pace=pace)
    world = resolve_world(port.removeprefix("emu://").split("?")[0])
    app = create_app(host, robot, world, emulated=True, token=token)
    return ServerThread(app).start(), host, app.state.hub


def launch_chromium(playwright):
    """Debian's chromium; without it (or without playwright) a CI run fails, elsewhere the test skips."""
    if not os.path.exists(CHROMIUM) and shutil.which("chromium") is None:
        if os.environ.get("CI") == "true":
            pytest.fail("chromium is not installed (make test installs the Debian package)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])


def sync_playwright():
    try:
        from playwright.sync_api import sync_playwright as start
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail("playwright is not installed (pip install -e '.[test]')")
        pytest.skip("playwright is not installed (pip install -e '.[test]')")
    return start()
