"""The three wheels' observers and the command history they share: estimation and prediction.

Every closed-loop controller needs the wheel speeds, which quantised counts do not give
directly, and the FAPC also needs them ahead in time. The observers propagate with the model
each controller believes (nominal, or adapted) and the commands that were acting.
"""
from __future__ import annotations

import math

from host.control.delay import InputHistory
from host.control.observer import WheelObserver
from host.kinematics import world_step


class WheelBank:
    def __init__(self, meters_per_count: float, jacobian_inverse, encoder_noise_counts: float = 0.0,
                 accel_noise_m_s2: float = 0.3, quantisation_scale: float = 1.0, learn_noise_s: float = 0.0,
                 bias_noise_m_s3: float = 0.0):
        self.observers = [WheelObserver(meters_per_count, accel_noise_m_s2, encoder_noise_counts, quantisation_scale,
                                        learn_noise_s, bias_noise_m_s3) for _ in range(3)]
        self.history = InputHistory()
        self.inverse = tuple(tuple(float(v) for v in row) for row in jacobian_inverse)
        self.t_prev: float | None = None
        self.pose = (0.0, 0.0, 0.0)
        self._travel = [0.0, 0.0, 0.0]

    def reset(self, t_s: float, travel_m, pose=(0.0, 0.0, 0.0)) -> None:
        for obs, s in zip(self.observers, travel_m):
            obs.reset(s)
        self.t_prev = t_s
        self.pose = tuple(pose)
        self._travel = [obs.s for obs in self.observers]

    def _integrate(self, x, y, phi, t1, t2, t3):
        dx, dy, dphi = world_step(self.inverse, phi, t1, t2, t3)
        return x + dx, y + dy, phi + dphi

    def update(self, t_s: float, travel_m, models) -> list[float]:
        """Propagates each observer to t_s through the commands that were acting, then corrects
        it with the measured travel. models(i, v) -> (a, b) of wheel i at speed v."""
        for piece in self.history.segments(self.t_prev, t_s):
            t0, t1, u = piece
            if t1 > t0:
                for i, obs in enumerate(self.observers):
                    a, b = models(i, obs.v)
                    obs.predict(t1 - t0, a, b, u[i])
        dt = t_s - self.t_prev
        for obs, s in zip(self.observers, travel_m):
            obs.correct(s, dt)
        self.t_prev = t_s
        # Odometry on the filtered travel: the model interpolates between counts, so the heading
        # is not stuck on the 5.5 mrad steps that one count of one wheel makes.
        travel = [obs.s for obs in self.observers]
        deltas = [n - o for n, o in zip(travel, self._travel)]
        self._travel = travel
        self.pose = self._integrate(*self.pose, *deltas)
        return [obs.v for obs in self.observers]

    def shift(self, travel_m) -> None:
        """The measured travel moves by `travel_m` from now on (a corrected zero, start_offset.py):
        the observers move with it, and the pose takes the change at the next update, as if the
        wheels had turned that much."""
        for obs, d in zip(self.observers, travel_m):
            obs.s += d

    def predict(self, t_s: float, horizon_s: float, pose, models):
        """Wheel speeds and odometry pose `horizon_s` after t_s, from the current estimates and
        the commands already sent (a Smith-style predictor with the model given)."""
        v = [obs.v for obs in self.observers]
        bias = [obs.w for obs in self.observers]
        x, y, phi = pose
        if horizon_s <= 0.0:
            return v, (x, y, phi)
        for t0, t1, u in self.history.segments(t_s, t_s + horizon_s):
            dt = t1 - t0
            if dt <= 0.0:
                continue
            travel = []
            for i in range(3):
                a, b = models(i, v[i])
                drive = b * u[i] + bias[i]
                if a < -1e-9:
                    e = math.exp(a * dt)
                    v_ss = -drive / a
                    travel.append(v_ss * dt + (v[i] - v_ss) * (e - 1.0) / a)
                    v[i] = v_ss + (v[i] - v_ss) * e
                else:
                    travel.append(v[i] * dt + 0.5 * drive * dt * dt)
                    v[i] += drive * dt
            x, y, phi = self._integrate(x, y, phi, *travel)
        return v, (x, y, phi)
