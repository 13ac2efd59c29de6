"""Runs one evaluation case in lockstep and returns its metrics (and the run, for plots)."""
from __future__ import annotations

import urllib.parse

import sim_device
from host.control.session import ControlSession
from host.eval.cases import DISTURBANCES, SCENARIOS, make_controller
from host.eval.metrics import summarize
from host.link import Link
from host.localization.wall_map import WallMap
from sim_device.world import load_world, scenario_path


def case_url(disturbance: str, seed: int, world: str = "empty") -> str:
    options = {"seed": seed, **DISTURBANCES[disturbance].options}
    return f"emu://{world}?{urllib.parse.urlencode(options)}"


def world_map(world: str, walls_only: bool = False) -> WallMap | None:
    """The host's map of a world: what the robot's user knows of the room (None for open floor);
    walls_only: its walls, not its obstacles."""
    wall_map = WallMap.from_world(load_world(scenario_path(world)), walls_only)
    return None if wall_map.empty else wall_map


def run_case(controller: str, scenario: str, disturbance: str, robot, cfg, seed: int = 1, pdc_gains=None,
             settle_s: float = 1.0, on_sample=None, world: str = "empty", localize: bool = True):
    """One case; in a world with walls the pose is localized against them unless `localize` is false."""
    sim_device.register()
    link = Link.open(case_url(disturbance, seed, world))
    try:
        link.connect()
        emulator = link.port.emulator
        reference = SCENARIOS[scenario]()
        ctrl = make_controller(controller, robot, cfg, pdc_gains)
        session = ControlSession(link, robot, ctrl, reference, cfg, origin=emulator.plant.pose, settle_s=settle_s,
                                 emulator=emulator, on_sample=on_sample,
                                 wall_map=world_map(world) if localize else None)
        record = session.run()
    finally:
        link.close()
    metrics = summarize(record, reference.duration_s)
    metrics.update(controller=controller, scenario=scenario, disturbance=disturbance, seed=seed, world=world,
                   collisions=emulator.collisions)
    return metrics, record, ctrl
