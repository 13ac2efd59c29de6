"""The firmware's FrameParser through ctypes, and the differential check of host/protocol's decoder against it.

Both decoders are fed one byte stream in the same chunks, on each direction (the host decodes
the uplink, the emulator's firmware model the downlink, the MCU the downlink: both codecs parse
both). After every chunk they must give the same frames (type, seq, payload) and the same
counters (frames, CRC errors, bad headers, junk bytes, modulo 2**16 as the MCU's) and hold the
same number of pending bytes. The library is build/fuzz/libkiwi_parser.so (make fuzz-build),
or the file named by KIWI_PARSER_SHIM.
"""
from __future__ import annotations

import ctypes
import os
import pathlib
import random
import subprocess

from host.protocol import frames as fr

ROOT = pathlib.Path(__file__).resolve().parent.parent
SHIM_TARGET = "build/fuzz/libkiwi_parser.so"
MAX_CHUNK = 48  # bytes; chunks of 0 to this many, so frames are split at every point


class Disagreement(AssertionError):
    """The two decoders parsed one stream differently."""


def build_shim() -> pathlib.Path:
    """Brings the shim up to date with its sources (make), and returns its path."""
    subprocess.run(["make", "-s", SHIM_TARGET], cwd=ROOT, check=True, capture_output=True)
    return ROOT / SHIM_TARGET


def shim_path() -> pathlib.Path:
    """KIWI_PARSER_SHIM, or the build's library, built first when it is missing."""
    named = os.environ.get("KIWI_PARSER_SHIM")
    if named:
        return pathlib.Path(named)
    return ROOT / SHIM_TARGET if (ROOT / SHIM_TARGET).is_file() else build_shim()


class _Lib:
    def __init__(self, path: pathlib.Path):
        lib = ctypes.CDLL(str(path))
        lib.kiwi_parser_new.restype = ctypes.c_void_p
        lib.kiwi_parser_new.argtypes = [ctypes.c_int]
        lib.kiwi_parser_free.argtypes = [ctypes.c_void_p]
        lib.kiwi_parser_feed.restype = ctypes.c_int
        lib.kiwi_parser_feed.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p,
                                         ctypes.c_int]
        lib.kiwi_parser_counters.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint16)]
        lib.kiwi_shim_record_bytes.restype = ctypes.c_size_t
        self.lib = lib
        self.record = lib.kiwi_shim_record_bytes()


_LIB: _Lib | None = None


def load_fresh():
    """Brings the shim up to date (make) and uses it from now on."""
    global _LIB
    _LIB = _Lib(build_shim())


def _lib() -> _Lib:
    global _LIB
    if _LIB is None:
        _LIB = _Lib(shim_path())
    return _LIB


class CParser:
    """firmware/src/protocol.cpp's FrameParser on one direction, pushed a byte at a time."""

    def __init__(self, direction: str):
        self._lib = _lib()
        self._handle = self._lib.lib.kiwi_parser_new(1 if direction == fr.UPLINK else 0)
        if not self._handle:
            raise MemoryError("kiwi_parser_new failed")

    def __del__(self):
        handle, self._handle = getattr(self, "_handle", None), None
        if handle:
            self._lib.lib.kiwi_parser_free(handle)

    def feed(self, data: bytes) -> list[fr.Frame]:
        # The shortest frame is 4 bytes, and frames still buffered from earlier chunks may come out
        # with this one (a failed candidate releases what it hid), hence the room for a whole frame.
        cap = (len(data) + fr.MAX_FRAME) // 4 + 1
        out = ctypes.create_string_buffer(cap * self._lib.record)
        n = self._lib.lib.kiwi_parser_feed(self._handle, data, len(data), out, cap)
        if n < 0:
            raise Disagreement(f"the C++ parser gave more than {cap} frames from {len(data)} bytes")
        raw = out.raw
        frames = []
        for i in range(n):
            r = raw[i * self._lib.record:(i + 1) * self._lib.record]
            frames.append(fr.Frame(r[0], r[1], bytes(r[3:3 + r[2]])))
        return frames

    def counters(self) -> tuple[int, int, int, int, int]:
        """frames_ok, crc_errors, bad_headers, junk_bytes, pending."""
        out = (ctypes.c_uint16 * 5)()
        self._lib.lib.kiwi_parser_counters(self._handle, out)
        return tuple(out)


def chunks(data: bytes, seed: int) -> list[bytes]:
    """data cut at random points (empty chunks included), the same cuts for a given seed."""
    rng = random.Random(seed)
    out, i = [], 0
    while i < len(data):
        n = rng.randint(0, MAX_CHUNK)
        out.append(data[i:i + n])
        i += n
    return out


def _py_counters(decoder: fr.FrameDecoder) -> tuple[int, int, int, int, int]:
    c = decoder.counters
    return (c.frames_ok & 0xFFFF, c.crc_errors & 0xFFFF, c.bad_headers & 0xFFFF, c.junk_bytes & 0xFFFF,
            decoder.pending)


def check_stream(data: bytes, seed: int, decoder_class=fr.FrameDecoder) -> int:
    """Both decoders on both directions over data in the chunks of seed; the frames compared."""
    return check_pieces(chunks(data, seed), decoder_class, f"seed {seed}")


def check_pieces(pieces: list[bytes], decoder_class=fr.FrameDecoder, name: str = "given chunks") -> int:
    """Both decoders on both directions, fed these chunks in turn; the frames compared.

    Raises Disagreement naming the direction, the chunk and what differed.
    """
    compared = 0
    for direction in (fr.DOWNLINK, fr.UPLINK):
        py, cpp = decoder_class(direction), CParser(direction)
        at = 0
        for index, piece in enumerate(pieces):
            got_py, got_cpp = py.feed(piece), cpp.feed(piece)
            at += len(piece)
            where = f"{direction}link, chunk {index} (bytes up to {at}), {name}"
            if [(f.type, f.seq, bytes(f.payload)) for f in got_py] != [(f.type, f.seq, f.payload) for f in got_cpp]:
                raise Disagreement(f"frames differ on the {where}: python {got_py} c++ {got_cpp}")
            if _py_counters(py) != cpp.counters():
                raise Disagreement(f"counters differ on the {where}: python (frames, crc, bad, junk, pending) "
                                   f"{_py_counters(py)} c++ {cpp.counters()}")
            compared += len(got_py)
    return compared
