"""The two device models behind emu:// (Python firmware model, real AVR image under simavr), for tests.

`device` is a fixture parametrised over both: `Link.open(device.url("two_obstacles", seed=3))`
runs a scenario against each, so an end-to-end scenario (the host's controller and avoidance
in the two_obstacles world, say) is tested against both by taking `device` as an argument.
The firmware model needs build/fil/kiwi_fil and build/megaatmega2560/firmware.elf, which `make
test` builds first: when they are missing the tests fail and say so; they never skip.
"""
from __future__ import annotations

import urllib.parse
from dataclasses import dataclass

import pytest

import sim_device
from sim_device.fil_device import DEFAULT_ELF, DEFAULT_HARNESS

sim_device.register()

MODELS = ("python", "firmware")


def require_firmware_in_the_loop() -> str:
    """The ELF path, after failing the test with the reason when the harness or image is missing."""
    missing = [f"{path} (`{how}`)" for path, how in ((DEFAULT_HARNESS, "make fil"), (DEFAULT_ELF, "make firmware"))
               if not path.is_file()]
    if missing:
        pytest.fail("firmware-in-the-loop needs " + " and ".join(missing) + "; `make test` builds both", pytrace=False)
    return str(DEFAULT_ELF)


@dataclass(frozen=True)
class DeviceModel:
    name: str

    @property
    def is_firmware(self) -> bool:
        return self.name == "firmware"

    def url(self, world: str = "empty", **options) -> str:
        if self.is_firmware:
            options["firmware"] = require_firmware_in_the_loop()
        query = urllib.parse.urlencode(options)
        return f"emu://{world}" + (f"?{query}" if query else "")


@pytest.fixture(params=MODELS)
def device(request) -> DeviceModel:
    return DeviceModel(request.param)


FIRMWARE = DeviceModel("firmware")
PYTHON = DeviceModel("python")
