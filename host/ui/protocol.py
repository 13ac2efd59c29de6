"""The page's messages to the server, as pydantic models: anything else is refused with one line, never obeyed."""
from __future__ import annotations

import json
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

MAX_STROKE_POINTS = 20_000  # a minute of pointer events at 300 Hz; more is not a finger
MAX_FILE_CHARS = 2_000_000  # a loaded stroke file
MAX_MESSAGE_CHARS = 4_000_000


class MessageError(ValueError):
    """A message from the page that is not one of ours, in one line."""


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


Coordinate = Annotated[float, Field(ge=-1e6, le=1e6)]


class Stroke(_Message):
    """A drawn stroke as the paper records it: pixel positions (y down) and the canvas's scale."""
    type: Literal["stroke"]
    points_px: list[tuple[Coordinate, Coordinate]] = Field(min_length=1, max_length=MAX_STROKE_POINTS)
    scale_m_per_px: float = Field(gt=0.0, le=1.0)


class LoadStroke(_Message):
    """A stroke file (CSV or JSON, the format host/planner/drawn.py reads) loaded in the page."""
    type: Literal["load"]
    name: str = Field(pattern=r"^[\w\-. ]{1,80}\.(csv|json|CSV|JSON)$")
    text: str = Field(max_length=MAX_FILE_CHARS)


class Go(_Message):
    type: Literal["go"]
    speed_m_s: float = Field(gt=0.0, le=5.0)


class Drive(_Message):
    """Driving by hand: a body-frame twist, repeated while the key or the joystick is held (the deadman)."""
    type: Literal["drive"]
    vx_m_s: float = Field(ge=-5.0, le=5.0)
    vy_m_s: float = Field(ge=-5.0, le=5.0)
    wz_rad_s: float = Field(ge=-20.0, le=20.0)


class Simple(_Message):
    type: Literal["pause", "resume", "stop", "estop", "heartbeat", "claim", "release", "hand", "sweep"]


Message = Annotated[Union[Stroke, LoadStroke, Go, Drive, Simple], Field(discriminator="type")]
_ADAPTER = TypeAdapter(Message)


def parse_message(text: str | bytes):
    """One of the models above, or MessageError naming the first thing wrong."""
    if isinstance(text, bytes):
        raise MessageError("messages are JSON text, not binary")
    if len(text) > MAX_MESSAGE_CHARS:
        raise MessageError(f"message longer than {MAX_MESSAGE_CHARS} characters")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MessageError(f"not JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(data, dict) or not isinstance(data.get("type"), str):
        raise MessageError('a message is a JSON object with a "type"')
    try:
        return _ADAPTER.validate_json(text)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "message"
        raise MessageError(f"{data['type']}: {where}: {first['msg']}") from None
