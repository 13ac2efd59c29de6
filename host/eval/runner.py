"""Runs one evaluation case in lockstep and returns its metrics (and the run, for plots)."""
from __future__ import annotations

import urllib.parse

import sim_device
from host.control.session import ControlSession
from host.eval.cases import DISTURBANCES, SCENARIOS, make_controller
from host.eval.metrics import summarize
from host.link import Link


def case_url(disturbance: str, seed: int, world: str = "empty") -> str:
    options = {"seed": seed, **DISTURBANCES[disturbance].options}
    return f"emu://{world}?{urllib.parse.urlencode(options)}"


def run_case(controller: str, scenario: str, disturbance: str, robot, cfg, seed: int = 1, pdc_gains=None,
             settle_s: float = 1.0, on_sample=None):
    sim_device.register()
    link = Link.open(case_url(disturbance, seed))
    try:
        link.connect()
        emulator = link.port.emulator
        reference = SCENARIOS[scenario]()
        ctrl = make_controller(controller, robot, cfg, pdc_gains)
        session = ControlSession(link, robot, ctrl, reference, cfg, origin=emulator.plant.pose, settle_s=settle_s,
                                 emulator=emulator, on_sample=on_sample)
        record = session.run()
    finally:
        link.close()
    metrics = summarize(record, reference.duration_s)
    metrics.update(controller=controller, scenario=scenario, disturbance=disturbance, seed=seed,
                   collisions=emulator.collisions)
    return metrics, record, ctrl
