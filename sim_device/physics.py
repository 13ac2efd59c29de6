"""Rigid-body physics of the emulated kiwi robot: motors, wheel-floor traction with slip, encoders.

Integration (see docs/emulator-physics.md): motor speeds and wheel angles are advanced exactly
(first-order lag); the body's velocity is advanced by implicit Euler in a frame frozen at the
step's mid heading, with the stiff linear traction solved implicitly and saturated (Coulomb)
wheels found by an active-set iteration (an exact clamped solve if it cycles). Implicit Euler
damps the stiff slip mode at any step, so the scheme is stable for dt far beyond 5 ms, and a
step costs one cached 3x3 inverse times a vector.
"""
from __future__ import annotations

import math
import random
from typing import Sequence

from .motor import MotorParams
from .plant_params import PlantParams
from .plant_state import PlantState
from .traction import inverse3, solve_clamped

__all__ = ["MotorParams", "PlantParams", "Plant"]

_MAX_ACTIVE_SET_ROUNDS = 4


class Plant(PlantState):
    """The robot on the floor: step(dt, targets) advances it; PlantState's properties read it."""

    def __init__(self, params: PlantParams, motor: MotorParams, x_m: float = 0.0, y_m: float = 0.0,
                 heading_rad: float = 0.0, seed: int | None = 0) -> None:
        self.params = params
        self.motor = motor
        self.slip_fraction = params.slip_fraction
        self._rng = random.Random(seed)
        rad = [math.radians(a) for a in params.wheel_angles_deg]
        self._sin = tuple(math.sin(a) for a in rad)
        self._cos = tuple(math.cos(a) for a in rad)
        # Jacobian rows: contact speed along drive direction i = -sin a_i vx + cos a_i vy + L wz.
        L = params.center_distance_m
        self._rows = tuple((-s, c, L) for s, c in zip(self._sin, self._cos))
        self._events: list[tuple[int, float, float, float]] = []
        self._inv_cache: dict[tuple[float, int], tuple[float, ...]] = {}
        self._stiffness_cache: dict[int, tuple[float, ...]] = {}
        self._decay_cache: dict[float, tuple[float, float, float, float]] = {}
        self.reset(x_m, y_m, heading_rad)

    def add_slip_event(self, wheel: int, start_s: float, duration_s: float, mu_scale: float) -> None:
        """Scale wheel's friction coefficient by mu_scale from start_s for duration_s (sim time)."""
        if wheel not in (0, 1, 2) or duration_s <= 0 or mu_scale < 0:
            raise ValueError("need wheel in 0..2, duration_s > 0 and mu_scale >= 0")
        self._events.append((wheel, start_s, start_s + duration_s, mu_scale))

    def clear_slip_events(self) -> None:
        self._events.clear()

    def _decay(self, dt: float) -> tuple[float, float, float, float]:
        got = self._decay_cache.get(dt)
        if got is None:
            a = math.exp(-dt / self.motor.time_constant_s)
            b = math.exp(-dt / self.motor.noise_time_s)
            got = (a, (1.0 - a) * self.motor.time_constant_s / dt, b, math.sqrt(1.0 - b * b))
            if len(self._decay_cache) > 64:
                self._decay_cache.clear()
            self._decay_cache[dt] = got
        return got

    def _inverse(self, dt: float, saturated: int) -> tuple[float, ...]:
        """(M/dt + traction of the unsaturated wheels + roller viscosity)^-1, cached."""
        key = (dt, saturated)
        inv = self._inv_cache.get(key)
        if inv is None:
            a = list(self._stiffness(saturated))
            p = self.params
            a[0] += p.mass_kg / dt
            a[4] += p.mass_kg / dt
            a[8] += p.inertia_kg_m2 / dt
            inv = inverse3(a)
            if len(self._inv_cache) > 256:
                self._inv_cache.clear()
            self._inv_cache[key] = inv
        return inv

    def _stiffness(self, saturated: int) -> tuple[float, ...]:
        """The dt-independent part: traction of the unsaturated wheels plus roller viscosity."""
        got = self._stiffness_cache.get(saturated)
        if got is None:
            p = self.params
            k, c_lat = p.slip_stiffness_n_s_m, p.roller_viscous_n_s_m
            a = [0.0] * 9
            for i in range(3):
                row = self._rows[i] if not saturated >> i & 1 else (0.0, 0.0, 0.0)
                lat = (self._cos[i], self._sin[i], 0.0)
                for r in range(3):
                    for c in range(3):
                        a[3 * r + c] += k * row[r] * row[c] + c_lat * lat[r] * lat[c]
            got = self._stiffness_cache[saturated] = tuple(a)
        return got

    def _mu_scales(self, t: float) -> list[float]:
        scales = [1.0, 1.0, 1.0]
        for wheel, start, end, scale in self._events:
            if start <= t < end:
                scales[wheel] *= scale
        return scales

    def step(self, dt_s: float, targets: Sequence[int]) -> None:
        """Advance dt_s seconds with the three servo targets (0..254) held through the step."""
        if not dt_s > 0.0:
            raise ValueError(f"dt_s = {dt_s} must be > 0")
        targets = tuple(targets)
        if targets != self._targets:
            if len(targets) != 3:
                raise ValueError(f"need three servo targets, got {targets}")
            self._cmd = tuple(self.motor.command_rad_s(int(t), i) for i, t in enumerate(targets))
            self._targets = targets
        p = self.params
        decay, mean_frac, noise_keep, noise_new = self._decay(dt_s)
        cmd = self._cmd
        if self.motor.noise_std > 0.0:
            gauss, noise, std = self._rng.gauss, self._noise, self.motor.noise_std
            for i in range(3):
                noise[i] = noise_keep * noise[i] + noise_new * gauss(0.0, 1.0)
            cmd = tuple(cmd[i] * (1.0 + std * noise[i]) for i in range(3))
        # Motors: exact first-order lag; the step's mean speed turns the wheel (exact angle).
        omega, theta = self._omega, self._theta
        mean = [0.0, 0.0, 0.0]
        for i in range(3):
            err = omega[i] - cmd[i]
            mean[i] = cmd[i] + err * mean_frac
            omega[i] = cmd[i] + err * decay
            theta[i] += mean[i] * dt_s
        R = p.wheel_radius_m
        creep = 1.0 - self.slip_fraction
        surface = (creep * R * mean[0], creep * R * mean[1], creep * R * mean[2])

        # Body: velocities in a frame frozen at the mid-step heading (rotation back and forth by
        # the same angle keeps a free body's momentum exact).
        phi_mid = self._phi + 0.5 * dt_s * self._wz
        cp, sp = math.cos(phi_mid), math.sin(phi_mid)
        u = cp * self._vx + sp * self._vy
        v = -sp * self._vx + cp * self._vy
        m_dt = p.mass_kg / dt_s
        b0, b1, b2 = m_dt * u, m_dt * v, p.inertia_kg_m2 / dt_s * self._wz
        load = p.normal_load_n
        sin_a, cos_a, rows = self._sin, self._cos, self._rows
        if p.rolling_resistance > 0.0:
            # Explicit: the force is bounded and its linear zone soft (~60 N s/m: stable to dt ~0.4 s).
            rr, eps = p.rolling_resistance * load, p.rolling_smoothing_m_s
            for i in range(3):
                lat = (cos_a[i] * u + sin_a[i] * v) / eps
                f = -rr * (lat if -1.0 < lat < 1.0 else math.copysign(1.0, lat))
                b0 += f * cos_a[i]
                b1 += f * sin_a[i]
        fmax = [p.mu * load] * 3
        if self._events:
            scales = self._mu_scales(self._time + 0.5 * dt_s)
            fmax = [fmax[i] * scales[i] for i in range(3)]
            self._events = [e for e in self._events if e[2] > self._time]
        k = p.slip_stiffness_n_s_m
        pattern, signs = self._pattern, self._signs
        for _ in range(_MAX_ACTIVE_SET_ROUNDS):
            r0, r1, r2 = b0, b1, b2
            drive = [0.0, 0.0, 0.0]
            for i in range(3):
                drive[i] = signs[i] * fmax[i] if pattern >> i & 1 else k * surface[i]
                row = rows[i]
                r0 += drive[i] * row[0]
                r1 += drive[i] * row[1]
                r2 += drive[i] * row[2]
            a = self._inverse(dt_s, pattern)
            nu = a[0] * r0 + a[1] * r1 + a[2] * r2
            nv = a[3] * r0 + a[4] * r1 + a[5] * r2
            nw = a[6] * r0 + a[7] * r1 + a[8] * r2
            new_pattern, new_signs, force = 0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            for i in range(3):
                row = rows[i]
                linear = k * (surface[i] - row[0] * nu - row[1] * nv - row[2] * nw)
                force[i] = drive[i] if pattern >> i & 1 else linear
                if abs(linear) > fmax[i]:
                    new_pattern |= 1 << i
                    new_signs[i] = 1.0 if linear > 0.0 else -1.0
            new_signs = tuple(new_signs)
            if new_pattern == pattern and (pattern == 0 or new_signs == signs):
                break
            pattern, signs = new_pattern, new_signs
        else:
            # The split cycles (coupled wheels at a switch, rare): solve the clamped law exactly.
            (nu, nv, nw), force = solve_clamped(self._inverse(dt_s, 7), (b0, b1, b2), rows, surface, k, fmax)
            pattern, signs = 0, [0.0, 0.0, 0.0]
            for i in range(3):
                if fmax[i] - abs(force[i]) <= 1e-9 * fmax[i]:
                    pattern |= 1 << i
                    signs[i] = 1.0 if force[i] > 0.0 else -1.0
            signs = tuple(signs)
        self._pattern, self._signs = pattern, signs
        self._force = tuple(force)
        self._slip = tuple(R * mean[i] - rows[i][0] * nu - rows[i][1] * nv - rows[i][2] * nw for i in range(3))

        vx, vy = cp * nu - sp * nv, sp * nu + cp * nv
        self._vx, self._vy, self._wz = vx, vy, nw
        self._x += vx * dt_s
        self._y += vy * dt_s
        self._phi += nw * dt_s
        self._distance += math.hypot(vx, vy) * dt_s
        self._time += dt_s
