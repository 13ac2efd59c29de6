"""atheris target: host/protocol's FrameDecoder against the firmware's FrameParser on one stream in random chunks.

Input: bytes 0-1 seed the chunking (little-endian), the rest is the stream; both decoders parse
it on both directions (tests/codec_shim.py). A disagreement raises, which atheris reports as a
finding with the input saved. Run by tools/fuzz_run.py with libFuzzer's flags, after make
fuzz-build has built the shim.
"""
import pathlib
import sys

import atheris

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

with atheris.instrument_imports():
    import host.protocol.frames  # noqa: F401  (instrumented for coverage)

import codec_shim  # noqa: E402


def one_input(data: bytes):
    if len(data) < 2:
        return
    codec_shim.check_stream(data[2:], data[0] | (data[1] << 8))


def main():
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
