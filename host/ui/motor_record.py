"""The emulator's record of its motors: every change of the firmware's servo targets, with the wall clock."""
from __future__ import annotations

import threading
import time

from host.protocol.messages import NEUTRAL_TARGET


class MotorRecord:
    """Wraps an in-process emulator's advance_to (its only way forward in time) to note, after each
    step, the targets its firmware drives the motors with: (wall monotonic s, emulator s, targets)."""

    def __init__(self, emulator):
        self.changes: list[tuple[float, float, tuple]] = []
        self._lock = threading.Lock()
        firmware, advance = emulator.firmware, emulator.advance_to
        last = [None]

        def advance_to(t_end: float) -> None:
            advance(t_end)
            targets = tuple(firmware.targets)
            if targets != last[0]:
                last[0] = targets
                with self._lock:
                    self.changes.append((time.monotonic(), emulator.now, targets))

        emulator.advance_to = advance_to

    def neutral_since(self, wall_s: float) -> float | None:
        """The wall time at which the motors were last set to neutral after wall_s (and stayed), or None."""
        with self._lock:
            changes = list(self.changes)
        if not changes or any(t != NEUTRAL_TARGET for t in changes[-1][2]):
            return None
        when = changes[-1][0]
        for wall, _emu, targets in reversed(changes):
            if any(t != NEUTRAL_TARGET for t in targets):
                break
            when = wall
        return when if when >= wall_s else wall_s

    def emulated_delay_s(self, wall_s: float) -> float | None:
        """The same on the emulator's own clock: from the last targets set before wall_s to the
        neutral ones (a paced run holds that clock to the wall's; the link's delay is in it)."""
        neutral = self.neutral_since(wall_s)
        if neutral is None:
            return None
        with self._lock:
            changes = list(self.changes)
        before = [emu for wall, emu, _t in changes if wall <= wall_s]
        at = [emu for wall, emu, _t in changes if wall >= neutral]
        return at[0] - before[-1] if before and at else 0.0
