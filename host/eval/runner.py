"""Runs one evaluation case in lockstep and returns its metrics (and the run, for plots)."""
from __future__ import annotations

import urllib.parse

from host.eval.cases import DISTURBANCES, SCENARIOS
from host.eval.metrics import summarize
from host.localization.wall_map import WallMap
from host.run import RunSpec, run
from host.world.load import load_world, scenario_path


def case_url(disturbance: str, seed: int, world: str = "empty") -> str:
    options = {"seed": seed, **DISTURBANCES[disturbance].options}
    return f"emu://{world}?{urllib.parse.urlencode(options)}"


def world_map(world: str, walls_only: bool = False) -> WallMap | None:
    """The host's map of a world: what the robot's user knows of the room (None for open floor);
    walls_only: its walls, not its obstacles."""
    wall_map = WallMap.from_world(load_world(scenario_path(world)), walls_only)
    return None if wall_map.empty else wall_map


def run_case(controller: str, scenario: str, disturbance: str, robot, cfg, seed: int = 1, pdc_gains=None,
             settle_s: float = 1.0, on_sample=None, world: str = "empty", localize: bool = True, on_start=None):
    """One case; in a world with walls the pose is localized against them unless `localize` is false.
    Without avoidance: the controllers are compared on their tracking alone (the planner's weave
    of the heading and its detours would be part of every figure)."""
    room = load_world(scenario_path(world)) if localize else None
    outcome = run(RunSpec(robot, cfg, case_url(disturbance, seed, world), reference=SCENARIOS[scenario](),
                          controller=controller, pdc_gains=pdc_gains, settle_s=settle_s, on_sample=on_sample,
                          on_start=on_start, room=room, avoid=False))
    record, emulator = outcome.record, outcome.emulator
    metrics = summarize(record, outcome.reference.duration_s)
    metrics.update(controller=controller, scenario=scenario, disturbance=disturbance, seed=seed, world=world,
                   collisions=emulator.collisions)
    return metrics, record, outcome.controller
