"""Every controller by name: what `kiwi run`, `kiwi demo`, `kiwi eval` and the cloud's robot run build."""
from __future__ import annotations

CONTROLLER_NAMES = ("fapc", "fapc-nopredict", "fapc-noadapt", "pid", "pdc", "mpc", "mrac", "open")


class UnknownController(ValueError):
    """A controller name that is not one of CONTROLLER_NAMES."""


def make_controller(name: str, robot, cfg, pdc_gains=None):
    """A fresh controller; pdc_gains: the PDC's gains if already synthesized (else it solves its LMIs)."""
    from host.control.fapc import Fapc
    from host.control.mpc import MpcController
    from host.control.mrac import MracController
    from host.control.open_loop import OpenLoopController
    from host.control.pdc import PdcController
    from host.control.pid import PidController

    if name == "fapc":
        return Fapc(robot, cfg)
    if name == "fapc-nopredict":
        return Fapc(robot, cfg, predict=False)
    if name == "fapc-noadapt":
        return Fapc(robot, cfg, adapt=False)
    if name == "pid":
        return PidController(robot, cfg)
    if name == "pdc":
        return PdcController(robot, cfg, pdc_gains)
    if name == "mpc":
        return MpcController(robot, cfg)
    if name == "mrac":
        return MracController(robot, cfg)
    if name == "open":
        return OpenLoopController(robot, cfg)
    raise UnknownController(f"unknown controller {name!r}; known: {', '.join(CONTROLLER_NAMES)}")
