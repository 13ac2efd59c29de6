"""Ground-truth state of the emulated robot and its accessors (pose, twists, wheels, encoders)."""
from __future__ import annotations

import math

from .plant_params import PlantParams
from host.world.types import World


class PlantState:
    """State variables of the plant; Plant (physics.py) advances them."""

    params: PlantParams

    def reset(self, x_m: float = 0.0, y_m: float = 0.0, heading_rad: float = 0.0) -> None:
        """Put the robot at rest at a pose; encoders, clock and odometer back to zero."""
        self._x, self._y, self._phi = float(x_m), float(y_m), float(heading_rad)
        self._vx = self._vy = self._wz = 0.0
        self._omega = [0.0, 0.0, 0.0]
        self._theta = [0.0, 0.0, 0.0]
        self._noise = [0.0, 0.0, 0.0]
        self._targets: tuple[int, ...] | None = None
        self._cmd = (0.0, 0.0, 0.0)
        self._pattern = 0
        self._signs = (0.0, 0.0, 0.0)
        self._force = (0.0, 0.0, 0.0)
        self._slip = (0.0, 0.0, 0.0)
        self._time = 0.0
        self._distance = 0.0

    def collides(self, world: World, robot_radius_m: float) -> bool:
        """Whether the robot's disc of robot_radius_m overlaps an obstacle of world."""
        return world.clearance(self._x, self._y) < robot_radius_m

    # ---- ground truth -------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return self._time

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x_m, y_m, phi_rad) in the world; phi is not wrapped."""
        return (self._x, self._y, self._phi)

    @property
    def twist_world(self) -> tuple[float, float, float]:
        """(vx_m_s, vy_m_s, wz_rad_s) in the world frame."""
        return (self._vx, self._vy, self._wz)

    @property
    def twist_body(self) -> tuple[float, float, float]:
        """(vx_m_s, vy_m_s, wz_rad_s) in the robot frame."""
        c, s = math.cos(self._phi), math.sin(self._phi)
        return (c * self._vx + s * self._vy, -s * self._vx + c * self._vy, self._wz)

    @property
    def wheel_speeds_rad_s(self) -> tuple[float, float, float]:
        return tuple(self._omega)

    @property
    def commanded_speeds_rad_s(self) -> tuple[float, float, float]:
        """The noise-free speeds the current targets command."""
        return self._cmd

    @property
    def wheel_angles_rad(self) -> tuple[float, float, float]:
        return tuple(self._theta)

    @property
    def counts(self) -> tuple[int, int, int]:
        """Cumulative encoder counts, floor(angle / 2 pi * counts_per_rev), not wrapped."""
        per_rad = self.params.counts_per_rev / (2.0 * math.pi)
        return tuple(math.floor(t * per_rad) for t in self._theta)

    @property
    def distance_m(self) -> float:
        """Path length travelled by the centre."""
        return self._distance

    @property
    def slip_m_s(self) -> tuple[float, float, float]:
        """Over the last step, each wheel's surface speed minus its contact's speed along it."""
        return self._slip

    @property
    def traction_n(self) -> tuple[float, float, float]:
        """Over the last step, each wheel's traction force along its drive direction."""
        return self._force

    @property
    def saturated(self) -> tuple[bool, bool, bool]:
        """Which wheels were at their friction limit (sliding) in the last step."""
        return tuple(bool(self._pattern >> i & 1) for i in range(3))

    @property
    def kinetic_energy_j(self) -> float:
        p = self.params
        return 0.5 * p.mass_kg * (self._vx ** 2 + self._vy ** 2) + 0.5 * p.inertia_kg_m2 * self._wz ** 2
