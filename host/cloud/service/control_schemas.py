"""Request and response bodies of the controller services: gain synthesis and the adaptive law's slow updates."""
from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, Field

from host.cloud.service.schemas import JsonTable, Strict

MAX_BATCH_SAMPLES = 2000   # ~30 s of 15 ms samples in one request
# Telemetry values: far beyond any wheel speed, command or error the robot produces (its top speed is
# 0.5 m/s, commands are fractions of the servo span), small enough that the estimator's sums stay finite.
MAX_TELEMETRY_ABS = 100.0
MAX_MCU_TIME_S = 2.0**32 / 1000.0   # the MCU's millisecond clock wraps at 2^32 ms
Signal = Annotated[float, Field(ge=-MAX_TELEMETRY_ABS, le=MAX_TELEMETRY_ABS)]
Sign = Annotated[float, Field(ge=-1.0, le=1.0)]
Membership = Annotated[float, Field(ge=0.0, le=1.0)]


class GainsRequest(Strict):
    robot: JsonTable = Field(description="a robot description with config/robot.toml's structure, as JSON")
    controller: JsonTable | None = Field(None, description="config/controller.toml's structure; default: "
                                                                "the service's own config/controller.toml")


class LyapunovAnswer(BaseModel):
    a_m: list[list[float]]
    q: list[list[float]]
    p: list[list[float]] = Field(description="P of (17): A_m^T P + P A_m = -Q")
    solve_s: float


class PdcAnswer(BaseModel):
    gains: list[list[float]] = Field(description="K_j = (k_int, k_err) of each rule, u = sum h_j K_j x")
    p: list[list[float]] = Field(description="the common Lyapunov matrix of the LMIs")
    decay_rate: float
    state_box: list[float]
    rules: int
    solve_s: float


class GainsAnswer(BaseModel):
    inputs_sha256: str = Field(description="sha256 of the validated inputs in canonical JSON (host/cloud/shared/control_wire.py)")
    controller_source: str = Field(description="'request' or 'service default'")
    lyapunov: LyapunovAnswer
    pdc: PdcAnswer
    synthesis_s: float = Field(description="solver time in the worker")
    cached: bool


class AdaptSessionCreate(Strict):
    robot: JsonTable
    controller: JsonTable | None = None
    forget_s: float = Field(60.0, ge=1.0, le=3600.0, description="time constant of the estimator's forgetting")


class TelemetryBatch(Strict):
    """Consecutive samples (columns of equal length): seq of the first, then per sample and wheel."""

    first_seq: int = Field(ge=0, le=2**53)
    t: list[Annotated[float, Field(ge=0.0, le=MAX_MCU_TIME_S)]] = Field(max_length=MAX_BATCH_SAMPLES, description="the MCU's sample instants t_k, s")
    v: list[list[Signal]] = Field(max_length=MAX_BATCH_SAMPLES, description="wheel speed estimates at t_k, m/s")
    u: list[list[Signal]] = Field(max_length=MAX_BATCH_SAMPLES, description="mean command over (t_k-1, t_k]")
    s: list[list[Sign]] = Field(max_length=MAX_BATCH_SAMPLES, description="mean sign of that command")
    e: list[list[Signal]] = Field(max_length=MAX_BATCH_SAMPLES, description="reference-model error e = v - v_m")
    h: list[list[list[Membership]]] = Field(max_length=MAX_BATCH_SAMPLES, description="premise memberships of v")


class WheelEstimate(BaseModel):
    a: list[float]
    b: list[float]
    dead_zone: float = Field(description="fraction of the servo span")
    support: list[float] = Field(description="per rule: the data's weight against the prior's")
    windows: int
    residual_rms_m_s: float | None


class AdaptAnswer(BaseModel):
    session: str
    version: int = Field(description="goes up with every batch that changed the estimates")
    samples: int
    wheels: list[WheelEstimate]
    e_rms_m_s: list[float] | None = Field(description="RMS of e per wheel over the last batch")
    nominal: dict[str, float]
