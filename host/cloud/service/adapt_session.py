"""One robot's adaptation session on the cloud: its nominal model and box, three wheel estimators, batches in."""
from __future__ import annotations

import math
import time

import numpy as np

from host.cloud.service.adapt_estimator import Box, WheelEstimator
from host.cloud.shared.control_wire import TELEMETRY_FIELDS

MAX_GAP_S = 0.1   # consecutive samples further apart than this do not make an interval


class BatchError(ValueError):
    """A telemetry batch of the wrong shape or with non-finite values; one line."""


class AdaptSession:
    def __init__(self, session_id: str, robot, cfg, forget_s: float = 60.0):
        from host.control.fapc import adaptive_settings
        from host.control.wheel_model import WheelModel

        self.session_id, self.forget_s = session_id, forget_s
        self.nominal = WheelModel.nominal(robot)
        s = adaptive_settings(cfg, self.nominal)
        self.rules = len(cfg.fuzzy_centers)
        box = Box(s.a_max, s.b_min, s.b_max, s.d_max)
        n = self.nominal
        self.wheels = [WheelEstimator(n.a, n.b, n.dead_zone, self.rules, box) for _ in range(3)]
        self.version = 0
        self.samples = 0
        self.last: dict | None = None      # the last sample seen: the first interval of the next batch
        self.e_rms: list[float] | None = None
        self.touched = time.monotonic()

    def arrays(self, batch: dict) -> dict:
        n = len(batch["t"])
        shapes = {"t": (n,), "v": (n, 3), "u": (n, 3), "s": (n, 3), "e": (n, 3),
                  "h": (n, 3, self.rules)}
        out = {}
        for key in TELEMETRY_FIELDS:
            try:
                value = np.asarray(batch[key], dtype=float)
            except (ValueError, TypeError):
                raise BatchError(f"{key}: not a rectangular array of numbers") from None
            if value.shape != shapes[key]:
                raise BatchError(f"{key}: shape {list(value.shape)}, expected {list(shapes[key])}")
            if not np.isfinite(value).all():
                raise BatchError(f"{key}: values must be finite")
            out[key] = value
        if n > 1 and not (np.diff(out["t"]) > 0).all():
            raise BatchError("t: sample times must increase")
        return out

    def ingest(self, first_seq: int, batch: dict) -> bool:
        """Adds a batch (validated by arrays()); returns whether the estimates changed."""
        data = self.arrays(batch)
        n = len(data["t"])
        self.touched = time.monotonic()
        if n == 0:
            return False
        seq = first_seq + np.arange(n)
        if self.last is not None and self.last["seq"] == first_seq - 1 and self.last["t"] < data["t"][0]:
            seq = np.concatenate([[self.last["seq"]], seq])
            data = {k: np.concatenate([self.last[k][None], data[k]]) for k in TELEMETRY_FIELDS}
        if self.last is not None and self.last["t"] < data["t"][-1]:
            factor = math.exp(-(data["t"][-1] - self.last["t"]) / self.forget_s)
            for wheel in self.wheels:
                wheel.decay(factor)
        before = [w.windows for w in self.wheels]
        t, v, u, s, h = data["t"], data["v"], data["u"], data["s"], data["h"]
        for k in range(1, len(t)):
            dt = t[k] - t[k - 1]
            gap = seq[k] != seq[k - 1] + 1 or not 0.0 < dt <= MAX_GAP_S
            for j, wheel in enumerate(self.wheels):
                ok = not gap and abs(s[k, j]) > 0.999 and abs(u[k, j]) >= wheel.floor()
                wheel.interval(ok, v[k - 1, j], v[k, j], 0.5 * (h[k - 1, j] + h[k, j]), u[k, j], s[k, j], dt)
        self.last = {"seq": int(seq[-1]), **{key: data[key][-1] for key in TELEMETRY_FIELDS}}
        self.samples += n
        self.e_rms = [float(x) for x in np.sqrt(np.mean(data["e"] ** 2, axis=0))]
        changed = [w.windows for w in self.wheels] != before
        if changed:
            for wheel in self.wheels:
                wheel.solve()
            self.version += 1
        return changed

    def answer(self) -> dict:
        n = self.nominal
        return {"session": self.session_id, "version": self.version, "samples": self.samples,
                "wheels": [w.estimate() for w in self.wheels], "e_rms_m_s": self.e_rms,
                "nominal": {"a": n.a, "b": n.b, "dead_zone": n.dead_zone}}
