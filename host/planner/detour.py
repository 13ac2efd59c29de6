"""The detour's shape in the track's frame: the smoothed half-ellipse, widened, merged and blended from the robot.

The shape is made in the track's arc length s and normal offset n (towards the detour's side);
on a curve the circles it keeps out of are tested where they truly are, in the plane, through
the track's frame, and the offset is held below the fold of the frame on the inside of a curve.
"""
from __future__ import annotations

import functools

import numpy as np

from host.control.base import RefPoint

STEP_M = 0.05
BLEND_M = 0.3  # a re-planned detour starts where the robot is and joins the new shape over this
MIN_BLEND_M = 2 * STEP_M  # or over this when the obstacle is closer: nearly a sideways step
# A robot at its wheels' limit catching up with a reference that stepped J sideways runs about J
# along the track meanwhile (its wheels split between the two), twice that with its lag.
CHASE_RUN = 2.0
LIFT_OK_M = 0.02  # the circle may lift the path past the obstacle this much before the rejoin moves on
STRAIGHT_EXTENDS_M = (0.1, 0.2, 0.3)  # how far the rejoin moves on, in turn, while the circle holds the path up
CURVED_EXTENDS_M = (0.1, 0.3, 1.05)
ABEAM_FLOOR = 0.5  # the bump is scaled by its height abeam the obstacle, never below this part of its peak
_SHAPES = 1024  # detour shapes (and grids) kept, by their number of points


def detour_lateral(s_start: float, s_end: float, s_obs: float, need_m: float, s_bump: float, n_here: float,
                   widening: bool, previous=None, keep_clear=None,
                   n_reference: float | None = None, blend_jump: bool = False,
                   s_end_max: float | None = None, keep_below=None, frame=None,
                   n_bounds=None, from_rest: bool = False) -> list[tuple[float, float]]:
    """(s, n) from the robot's place on the track (s_start, offset n_here towards the side) to
    the rejoin, passing `need_m` beside the obstacle at s_obs.

    widening: the detour under way is re-planned wider; its bump keeps the span it would have
    had from s_bump, a safety distance out (squeezed into what is left it would dip before the
    obstacle). previous: the detour under way, kept where it is wider (the next obstacle on the
    same side); the result then ends where the later of the two does. keep_clear: (s, n, radius)
    of the circle the robot's centre must stay out of (the obstacle's disc grown by the robot's
    radius and part of the margin): the path is kept outside it beyond the blend from the robot
    (a detour re-planned late, over a short span, would otherwise turn back onto the track across
    the obstacle's far side). n_reference: the reference's own offset; blend_jump: the robot's
    wheels are at their limit (both when widening). s_end_max: the rejoin may move this far on
    where the circle would hold the path up to just before it (a steep drop onto the track,
    which the robot overshoots). keep_below: (s, n, radius) of a circle the path must pass on the
    near side of, the obstacle being passed when a slalom starts beside it (in this detour's
    frame it lies towards the side, and the path may cross over only beyond it).
    frame: s -> (x, y, normal x, normal y) of the track, the normal towards the side (arrays); the
    circles are tested in the plane through it (None: a straight track, where (s, n) is the plane).
    n_bounds: s -> (least, largest) offset before the track's frame folds, on the inside of a
    curve on either side: the shape is held within them, the circles' keep-out beyond if it must.
    from_rest: the robot stands (at the start): the keep-out holds from its first step, which may
    be sideways (an omnidirectional robot needs no run-up to leave the track).
    """
    args = (s_start, s_obs, need_m, s_bump, n_here, widening, previous, keep_clear, n_reference, blend_jump,
            frame, n_bounds, from_rest)
    s, n, lift = _lateral(s_end, *args)
    # On a straight track the rejoin moves on in short steps; on a curve (its shape costs more to
    # make) in two, the second far: beyond a tight curve the track may pass close to it again.
    for extend in (STRAIGHT_EXTENDS_M if frame is None else CURVED_EXTENDS_M):
        if lift <= LIFT_OK_M or s_end_max is None or s_end + extend > s_end_max + 1e-9 and (
                frame is None or s_end >= s_end_max):
            break
        s, n, lift = _lateral(min(s_end + extend, s_end_max), *args)
    if keep_below is not None:
        low, _, inside = _circle_span(s, keep_below, frame)
        n = np.where(inside, np.minimum(n, low), n)
    return list(zip(s.tolist(), n.tolist()))


def _circle_span(s, circle, frame):
    """Along each s's normal line, the offsets (low, high) between which it crosses the circle
    (s_c, n_c, radius), and where it does. In the plane through the track's frame: on the inside
    of a curve the normals converge, and a circle spans more of the track there than its radius."""
    s_c, n_c, radius = circle
    if frame is None:
        inside = np.abs(s - s_c) < radius
        half = np.sqrt(np.where(inside, radius * radius - (s - s_c) ** 2, 0.0))
        return n_c - half, n_c + half, inside
    px, py, nx, ny = frame(s)
    cx, cy = _centre(frame, s_c, n_c)
    wx, wy = px - cx, py - cy
    a = wx * nx + wy * ny
    disc = a * a - (wx * wx + wy * wy - radius * radius)
    # Only near the circle along the track: a far branch of the track may also point at it.
    inside = (disc > 0) & (np.abs(s - s_c) < 2 * radius)
    root = np.sqrt(np.where(inside, disc, 0.0))
    return -a - root, -a + root, inside


def _centre(frame, s_c: float, n_c: float) -> tuple[float, float]:
    """A circle's centre in the plane from its (s, n), remembered by the frame (the shape is made
    a few times over as the rejoin moves on, round the same circle)."""
    known = getattr(frame, "centres", None)
    key = (s_c, n_c)
    if known is not None and key in known:
        return known[key]
    x, y, nx, ny = frame(np.array([s_c]))
    centre = (float(x[0] + n_c * nx[0]), float(y[0] + n_c * ny[0]))
    if known is not None:
        known[key] = centre
    return centre


def _lateral(s_end, s_start, s_obs, need_m, s_bump, n_here, widening, previous, keep_clear, n_reference,
             blend_jump, frame=None, n_bounds=None, from_rest=False):
    """detour_lateral for one rejoin point as arrays (s, n), and how far the circle lifted the
    path past the obstacle (arrays: the planner makes this within a control cycle)."""
    s, n = _offsets(s_start, s_end, s_obs, need_m)
    if widening and s_bump < s_start:
        wide_s, wide_n = _offsets(s_bump, s_end, s_obs, need_m)
        after = wide_s > s_start
        s = np.concatenate(([s_start], wide_s[after]))
        n = np.concatenate(([float(np.interp(s_start, wide_s, wide_n))], wide_n[after]))
    if previous:
        s_end = max(s_end, previous[-1][0])
        grid = _grid(s_start, s_end, max(8, int((s_end - s_start) / STEP_M) + 1))
        before = np.asarray(previous, dtype=float).T
        n = np.maximum(np.interp(grid, s, n, left=0.0, right=0.0), np.interp(grid, *before, left=0.0, right=0.0))
        s = grid
    blend = min(BLEND_M, (s_end - s_start) / 2)
    # Where the robot's disc would first reach the obstacle's: a blend towards it ends before.
    step_blend = blend if keep_clear is None else min(blend, max(MIN_BLEND_M, keep_clear[0] - keep_clear[2] - s_start))
    if from_rest:
        step_blend = 1e-9
    if widening:
        # From where the robot or its reference is beside the track, whichever is further out,
        # never back inside the wider shape. Where the shape widened beyond both, a robot whose
        # wheels are at their limit (blend_jump) is led out over the blend if it would not catch
        # up before the obstacle's reach: restarted on the shape, its reference would step
        # sideways and it would cut across towards the obstacle. One with headroom catches up at
        # once, and is faster for it.
        n_now = max(0.0, n_here)
        n_from = max(n_now, n_reference if n_reference is not None else n_now)
        jump = max(0.0, float(n[0]) - n_from) if blend_jump else 0.0
        if keep_clear is not None and keep_clear[0] - keep_clear[2] - s_start > CHASE_RUN * jump:
            jump = 0.0  # caught up well before the obstacle's reach
        n = np.maximum(n - jump * _fade((s - s_start) / step_blend), n_now * _fade((s - s_start) / BLEND_M))
    elif abs(n_here) > 0.01:
        # From wherever the robot is (the other side, after a detour of its own).
        n = n + (n_here - n) * _fade((s - s_start) / blend)
    if n_bounds is not None:
        # Beyond the fold an offset path runs backwards along the track: a chord, not a detour.
        low, high = n_bounds(s[1:])
        n = np.concatenate((n[:1], np.minimum(np.maximum(n[1:], low), high)))
    if keep_clear is None:
        return s, n, 0.0
    s_circle = keep_clear[0]
    low, out, crosses = _circle_span(s, keep_clear, frame)
    # A circle that reaches across the track holds the path out beyond it; one wholly beside the
    # track only where the path would be inside it (on a curve a normal line far along the track
    # may pass through it with the track itself clear of it).
    inside = (s >= s_start + step_blend) & crosses & ((low <= 0.0) | (n >= low))
    lifted = inside & (out > n)
    past = lifted & (s > s_circle)
    lift = float(np.max(out[past] - n[past])) if past.any() else 0.0
    return s, np.where(lifted, out, n), max(lift, 0.0)


def _offsets(s_start: float, s_end: float, s_obs: float, need_m: float, step_m: float = STEP_M):
    """detour_offsets as arrays (s, n)."""
    n_pts = max(8, int((s_end - s_start) / step_m) + 1)
    s_grid = _grid(s_start, s_end, n_pts)
    shape = _bump(n_pts)
    # An obstacle at or beyond the span's ends (a wall's echo past the end of the track) would be
    # abeam where the bump is nil: scaled by that, the shape ran out kilometres (room/nominal
    # seed 26). Its offset is reached no lower than half the bump's peak.
    abeam = max(float(np.interp(s_obs, s_grid, shape)), ABEAM_FLOOR * float(shape.max()), 1e-6)
    return s_grid, shape * (need_m / abeam)


def _grid(start: float, stop: float, n_pts: int) -> np.ndarray:
    """np.linspace(start, stop, n_pts), the same numbers, without its Python-level overhead."""
    y = _steps(n_pts) * ((stop - start) / (n_pts - 1)) + start
    y[-1] = stop
    return y


@functools.lru_cache(maxsize=_SHAPES)
def _steps(n_pts: int) -> np.ndarray:
    steps = np.arange(n_pts, dtype=float)
    steps.setflags(write=False)
    return steps


def detour_offsets(s_start: float, s_end: float, s_obs: float, need_m: float, step_m: float = STEP_M):
    """(s, n) of the detour in the track's frame: the half-ellipse over [s_start, s_end], smoothed
    into a bump that leaves and rejoins the track tangentially (a half-ellipse's vertical ends
    would ask for an instant change of velocity: the wheels saturate and slip), then stretched
    sideways until its offset abeam the obstacle is `need_m` again."""
    s, n = _offsets(s_start, s_end, s_obs, need_m, step_m)
    return list(zip(s.tolist(), n.tolist()))


def prepare_shapes(longest_m: float) -> None:
    """Makes the bump of every detour up to `longest_m` now, before the run: one made during a
    control cycle costs 0.1-0.3 ms of the planner's 1 ms, and the first one several ms."""
    for n_pts in range(8, min(_SHAPES, int(longest_m / STEP_M) + 2) + 1):
        _bump(n_pts)
        _steps(n_pts)


@functools.lru_cache(maxsize=_SHAPES)
def _bump(n_pts: int) -> np.ndarray:
    """The smoothed half-ellipse on n_pts points, ends at 0 (its shape depends on n_pts alone:
    cached, the planner re-plans within a control cycle)."""
    u = np.linspace(-1.0, 1.0, n_pts)
    n = np.sqrt(np.clip(1.0 - u ** 2, 0.0, 1.0))
    # Gaussian smoothing over a quarter of the detour's length, ends pinned to the track.
    sigma = max(2.0, n_pts / 8)
    k = np.exp(-0.5 * (np.arange(-3 * int(sigma), 3 * int(sigma) + 1) / sigma) ** 2)
    padded = np.concatenate([np.zeros(len(k) // 2), n, np.zeros(len(k) // 2)])
    smoothed = np.convolve(padded, k / k.sum(), mode="valid")
    smoothed -= np.linspace(smoothed[0], smoothed[-1], n_pts)
    smoothed.setflags(write=False)
    return smoothed


def _fade(u):
    """1 at u = 0 down to 0 at u >= 1, smoothly (a smoothstep), elementwise."""
    u = np.minimum(np.maximum(u, 0.0), 1.0)
    return 1.0 - u * u * (3 - 2 * u)


class Hold:
    """A reference that stands still: the safe stop."""
    duration_s = 0.0
    name = "stop"

    def __init__(self, xy, heading):
        self.xy, self.heading = xy, heading

    def __call__(self, t):
        return RefPoint(self.xy[0], self.xy[1], self.heading, 0.0, 0.0, 0.0)
