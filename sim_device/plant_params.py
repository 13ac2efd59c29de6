"""Rigid-body, wheel and ground-contact parameters of the emulated robot, from config/robot.toml."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class PlantParams:
    """The robot as a rigid body on three omni wheels, and its wheel-floor contact.

    Contact model (assumptions, not measured): each wheel's traction along its drive direction
    is slip_stiffness_n_s_m times its slip velocity, saturating at mu times its normal load
    m g / 3 (Coulomb); with mu = 0.6 and 3000 N s/m the limit is reached at ~8 mm/s of slip.
    Across the drive direction the free rollers add a viscous roller_viscous_n_s_m and a rolling
    resistance of rolling_resistance times the normal load (linear below rolling_smoothing_m_s).
    slip_fraction is a steady creep: the floor moves only (1 - slip_fraction) of each wheel's
    surface speed, as on a soft carpet, so the encoders over-read distance by that fraction.
    """

    mass_kg: float = 12.0
    inertia_kg_m2: float = 0.184
    wheel_radius_m: float = 0.0762
    center_distance_m: float = 0.20
    wheel_angles_deg: tuple[float, float, float] = (30.0, 270.0, 150.0)
    counts_per_rev: int = 144
    mu: float = 0.6
    gravity_m_s2: float = 9.81
    slip_stiffness_n_s_m: float = 3000.0
    roller_viscous_n_s_m: float = 0.5
    rolling_resistance: float = 0.01
    rolling_smoothing_m_s: float = 0.01
    slip_fraction: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "wheel_angles_deg", tuple(float(a) for a in self.wheel_angles_deg))
        if len(self.wheel_angles_deg) != 3:
            raise ValueError(f"wheel_angles_deg = {self.wheel_angles_deg} must hold three angles")
        positive = ("mass_kg", "inertia_kg_m2", "wheel_radius_m", "center_distance_m", "counts_per_rev",
                    "gravity_m_s2", "slip_stiffness_n_s_m", "rolling_smoothing_m_s")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} must be > 0")
        for name in ("mu", "roller_viscous_n_s_m", "rolling_resistance"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} = {getattr(self, name)} must be >= 0")
        if not 0.0 <= self.slip_fraction < 1.0:
            raise ValueError(f"slip_fraction = {self.slip_fraction} must be in [0, 1)")

    @classmethod
    def from_robot_toml(cls, robot: dict, **overrides: Any) -> "PlantParams":
        """From the parsed config/robot.toml; keyword arguments (mu, slip_fraction, ...) override."""
        body, wheels = robot["body"], robot["wheels"]
        args = dict(mass_kg=float(body["mass_kg"]), inertia_kg_m2=float(body["inertia_kg_m2"]),
                    wheel_radius_m=float(wheels["radius_m"]),
                    center_distance_m=float(wheels["center_distance_m"]),
                    wheel_angles_deg=tuple(wheels["angles_deg"]),
                    counts_per_rev=int(robot["encoder"]["counts_per_rev"]))
        args.update(overrides)
        return cls(**args)

    @property
    def normal_load_n(self) -> float:
        """Each wheel's share of the weight (static, no load transfer)."""
        return self.mass_kg * self.gravity_m_s2 / 3.0
