"""The evaluation's scenarios, disturbances and controllers, by name."""
from __future__ import annotations

import pathlib
from dataclasses import dataclass

from host.planner import trajectory as tr

ROOT = pathlib.Path(__file__).resolve().parents[2]
HAND_DRAWN = ROOT / "scenarios" / "trajectories" / "hand_drawn.csv"
CRUISE_M_S = 0.3  # issue 4's evaluation speed
ACCEL_M_S2 = 0.5


def hand_drawn(speed_m_s=CRUISE_M_S):
    from host.planner.drawn import load_drawn
    from host.robot import load_robot

    return load_drawn(HAND_DRAWN, load_robot(), speed_m_s)


SCENARIOS = {
    "line": lambda: tr.line(2.0, CRUISE_M_S, ACCEL_M_S2),
    "ellipse": lambda: tr.ellipse(1.0, 0.6, CRUISE_M_S, ACCEL_M_S2, center=(-1.0, 0.0)),
    "figure8": lambda: tr.figure_eight(1.0, CRUISE_M_S, ACCEL_M_S2),
    "hand-drawn": hand_drawn,
}


@dataclass(frozen=True)
class Disturbance:
    name: str
    options: dict  # emu:// URL options


# The dead zone of 15 % of the 0-254 target range: 38 steps in all, 19 either side of 127.
_DEAD_ZONE = {"dead_zone_steps": 19}
# 60 +- 20 ms: mean 60 ms, jitter truncated at 3 sigma = 20 ms, each way.
_DELAY = {"latency_ms": 60, "jitter_ms": 20 / 3}
_NOISE = {"encoder_noise": 0.5}
_SLIP = {"slip_fraction": 0.03}
_ALL_BUT_SLIP = {**_DEAD_ZONE, **_DELAY, **_NOISE}

DISTURBANCES = {d.name: d for d in [
    Disturbance("none", {}),
    Disturbance("gain-40%", {"gain": 0.6}),
    Disturbance("gain+40%", {"gain": 1.4}),
    Disturbance("dead-zone-15%", _DEAD_ZONE),
    Disturbance("delay-60ms", _DELAY),
    Disturbance("encoder-noise", _NOISE),
    Disturbance("wheel-slip", _SLIP),
    Disturbance("combined-40%", {"gain": 0.6, **_ALL_BUT_SLIP, **_SLIP}),
    Disturbance("combined+40%", {"gain": 1.4, **_ALL_BUT_SLIP, **_SLIP}),
    # The same without the slip, which no encoder sees (docs/control.md): what a controller can do.
    Disturbance("no-slip-40%", {"gain": 0.6, **_ALL_BUT_SLIP}),
    Disturbance("no-slip+40%", {"gain": 1.4, **_ALL_BUT_SLIP}),
]}

CONTROLLERS = ("fapc", "pid", "pdc", "mpc", "mrac", "open")  # what kiwi eval compares by default (host/control/controllers.py)
