"""The link protocol of docs/protocol.md in pure Python (no third-party imports)."""
from host.protocol.frames import (
    CRC8_TYPES, DOWNLINK, PROTOCOL_VERSION, SYNC, UPLINK, Frame, FrameDecoder, Type,
    crc8, crc16, encode_frame, frame_length, payload_length,
)

__all__ = [
    "CRC8_TYPES", "DOWNLINK", "PROTOCOL_VERSION", "SYNC", "UPLINK", "Frame", "FrameDecoder",
    "Type", "crc8", "crc16", "encode_frame", "frame_length", "payload_length",
]
