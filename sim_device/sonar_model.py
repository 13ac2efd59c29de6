"""Ray-cast model of a PING)))-style sonar ring: cone sampling, echo incidence, noise, no-echo."""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Any, Sequence

from host.world.types import World

NO_ECHO_WIDTH_US = 18500.0  # PING))) datasheet: an ~18.5 ms pulse means no target


def speed_of_sound_m_s(temperature_c: float) -> float:
    """PING))) datasheet: c = 331.5 + 0.6 T m/s."""
    return 331.5 + 0.6 * temperature_c


def echo_width_us(distance_m: float, temperature_c: float = 20.0) -> float:
    """Echo pulse width (us) for a target at distance_m: the round trip 2 d / c."""
    return 2.0 * distance_m / speed_of_sound_m_s(temperature_c) * 1e6


class _Geometry:
    """A world's obstacles flattened for the ray caster, with per-segment extras precomputed."""

    __slots__ = ("world", "segments", "circles")

    def __init__(self, world: World) -> None:
        self.world = world
        segs = []
        for x1, y1, x2, y2 in world.segments:
            ex, ey = x2 - x1, y2 - y1
            segs.append((x1, y1, x2, y2, ex, ey, math.hypot(ex, ey),
                         min(x1, x2), max(x1, x2), min(y1, y2), max(y1, y2)))
        self.segments = tuple(segs)
        self.circles = tuple((c.x_m, c.y_m, c.radius_m, c.radius_m * c.radius_m) for c in world.circles)


_cache: dict[int, _Geometry] = {}


def _geometry(world: World) -> _Geometry:
    geo = _cache.get(id(world))
    if geo is None or geo.world is not world:
        if len(_cache) > 32:
            _cache.clear()
        geo = _cache[id(world)] = _Geometry(world)
    return geo


@dataclass(frozen=True)
class SonarArray:
    """A ring of sonars on the robot's rim, each at angles_deg[i] in the robot frame.

    A reading is the nearest echo over `rays` rays spread evenly across the cone (its two
    edges included), plus, for every circle whose centre direction lies inside the cone, the
    ray along the circle's normal: a round obstacle always echoes straight back from its
    nearest point. A ray reports the first surface it meets; that surface echoes only if the
    ray meets it within max_incidence_deg of its normal, otherwise the pulse is reflected
    away (specular, like a mirror) and that ray hears nothing, even from what lies behind.
    """

    angles_deg: tuple[float, ...]
    mount_radius_m: float
    cone_deg: float = 11.0
    min_range_m: float = 0.02
    max_range_m: float = 3.0
    rays: int = 7
    max_incidence_deg: float = 60.0
    noise_floor_m: float = 0.005      # assumption: sigma = 0.5 cm + 0.5 % of the range
    noise_fraction: float = 0.005
    dropout_probability: float = 0.0
    temperature_c: float = 20.0
    _offsets: tuple[tuple[float, float], ...] = field(init=False, repr=False, compare=False)
    _cos_max: float = field(init=False, repr=False, compare=False)
    _bulge_m: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "angles_deg", tuple(float(a) for a in self.angles_deg))
        if self.rays < 1 or self.rays % 2 == 0:
            raise ValueError(f"rays = {self.rays} must be odd (one ray on the axis)")
        if not 0.0 < self.cone_deg < 180.0:
            raise ValueError(f"cone_deg = {self.cone_deg} must be in (0, 180)")
        if not 0.0 <= self.min_range_m < self.max_range_m:
            raise ValueError("need 0 <= min_range_m < max_range_m")
        if not 0.0 <= self.dropout_probability <= 1.0:
            raise ValueError(f"dropout_probability = {self.dropout_probability} must be in [0, 1]")
        half = math.radians(self.cone_deg) / 2.0
        steps = [(-half + 2.0 * half * k / (self.rays - 1)) if self.rays > 1 else 0.0 for k in range(self.rays)]
        object.__setattr__(self, "_offsets", tuple((math.cos(a), math.sin(a)) for a in steps))
        object.__setattr__(self, "_cos_max", math.cos(math.radians(self.max_incidence_deg)))
        # How far the cone's far arc bulges beyond the chord between its edge points.
        object.__setattr__(self, "_bulge_m", self.max_range_m * (1.0 - math.cos(half)))

    @classmethod
    def from_robot_toml(cls, robot: dict, **overrides: Any) -> "SonarArray":
        """From the parsed config/robot.toml; keyword arguments override the model's defaults."""
        s = robot["sonar"]
        args = dict(angles_deg=tuple(s["angles_deg"]), mount_radius_m=s["mount_radius_m"],
                    cone_deg=s["cone_deg"], min_range_m=s["min_range_m"], max_range_m=s["max_range_m"],
                    temperature_c=s.get("temperature_c", 20.0))
        args.update(overrides)
        return cls(**args)

    def echo_width_us(self, distance_m: float | None) -> float:
        """The echo pulse the firmware would time for this reading (None -> no-echo pulse)."""
        return NO_ECHO_WIDTH_US if distance_m is None else echo_width_us(distance_m, self.temperature_c)

    def read(self, world: World, x: float, y: float, heading_rad: float, sensor_index: int,
             rng: random.Random | Any | None = None) -> float | None:
        """One noisy reading (m) of sensor_index from pose (x, y, heading_rad); None = no echo.

        rng is a random.Random or numpy.random.Generator; None gives the noise-free reading.
        """
        d = self.true_range(world, x, y, heading_rad, sensor_index)
        if rng is None:
            return d
        if self.dropout_probability > 0.0 and rng.random() < self.dropout_probability:
            return None
        if d is None:
            return None
        sigma = self.noise_floor_m + self.noise_fraction * d
        if sigma > 0.0:
            gauss = getattr(rng, "gauss", None)
            d += gauss(0.0, sigma) if gauss is not None else float(rng.normal(0.0, sigma))
        if d > self.max_range_m:
            return None
        return d if d > self.min_range_m else self.min_range_m

    def read_all(self, world: World, x: float, y: float, heading_rad: float,
                 rng: random.Random | Any | None = None) -> list[float | None]:
        return [self.read(world, x, y, heading_rad, i, rng) for i in range(len(self.angles_deg))]

    def true_range(self, world: World, x: float, y: float, heading_rad: float,
                   sensor_index: int) -> float | None:
        """The noise-free reading: nearest echo clamped to min range, None beyond max range."""
        d = self._cast(_geometry(world), x, y, heading_rad + math.radians(self.angles_deg[sensor_index]))
        if d > self.max_range_m:
            return None
        return d if d > self.min_range_m else self.min_range_m

    def _cast(self, geo: _Geometry, x: float, y: float, theta: float) -> float:
        """Nearest echoing distance from the sensor looking along theta (inf if none)."""
        c, s = math.cos(theta), math.sin(theta)
        sx, sy = x + self.mount_radius_m * c, y + self.mount_radius_m * s
        reach = self.max_range_m
        ray_dirs = [(c * co - s * so, s * co + c * so) for co, so in self._offsets]
        (e1x, e1y), (e2x, e2y) = ray_dirs[0], ray_dirs[-1]
        # Bounding box of the cone out to max range: its apex and edge ends, widened by the arc's bulge.
        px = (sx, sx + reach * e1x, sx + reach * e2x)
        py = (sy, sy + reach * e1y, sy + reach * e2y)
        bulge = self._bulge_m
        bx0, bx1, by0, by1 = min(px) - bulge, max(px) + bulge, min(py) - bulge, max(py) + bulge

        segs = []
        for seg in geo.segments:
            if seg[8] < bx0 or seg[7] > bx1 or seg[10] < by0 or seg[9] > by1:
                continue
            ax, ay, bx, by = seg[0] - sx, seg[1] - sy, seg[2] - sx, seg[3] - sy
            # Inside the cone means left of edge 1 and right of edge 2; reject if both ends fail one.
            if (e1x * ay - e1y * ax) < 0.0 and (e1x * by - e1y * bx) < 0.0:
                continue
            if (e2x * ay - e2y * ax) > 0.0 and (e2x * by - e2y * bx) > 0.0:
                continue
            segs.append((ax, ay) + seg[4:7])

        circles = []
        cos_half = self._offsets[0][0]
        for cx, cy, r, r2 in geo.circles:
            wx, wy = cx - sx, cy - sy
            dist = math.hypot(wx, wy)
            if dist - r > reach:
                continue
            if dist <= r:
                return 0.0  # the sensor is inside it: as close as can be
            if (e1x * wy - e1y * wx) < -r or (e2x * wy - e2y * wx) > r or (wx * c + wy * s) < -r:
                continue  # wholly outside one edge of the cone, or behind the sensor
            circles.append((wx, wy, r, r2, dist * dist - r2))
            # The tolerance keeps a centre exactly on the cone's edge inside it despite rounding.
            if (wx * c + wy * s) >= (cos_half - 1e-12) * dist:
                ray_dirs.append((wx / dist, wy / dist))
        if not segs and not circles:
            return math.inf
        return _nearest_echo(ray_dirs, segs, circles, self._cos_max)


def _nearest_echo(ray_dirs: Sequence[tuple[float, float]], segs: list, circles: list, cos_max: float) -> float:
    """Over all rays, the nearest first-hit that meets its surface within the incidence limit."""
    nearest = math.inf
    for dx, dy in ray_dirs:
        best = math.inf
        best_cos = 0.0
        for ax, ay, ex, ey, length in segs:
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue
            t = (ax * ey - ay * ex) / denom
            if t <= 0.0 or t >= best:
                continue
            u = (ax * dy - ay * dx) / denom
            if 0.0 <= u <= 1.0:
                best = t
                best_cos = abs(denom) / length
        for wx, wy, r, r2, c_term in circles:
            b = wx * dx + wy * dy
            if b <= 0.0:
                continue
            disc = b * b - c_term
            if disc < 0.0:
                continue
            root = math.sqrt(disc)
            t = b - root
            if t < best:
                best = t
                best_cos = root / r
        if best < nearest and best_cos >= cos_max:
            nearest = best
    return nearest
