"""Writes the fuzz targets' seed corpora and libFuzzer dictionaries from tests/vectors/protocol.txt.

Usage: python3 tools/fuzz_seeds.py OUT_DIR   (make fuzz-build: OUT_DIR = build/fuzz)
  OUT_DIR/seeds/TARGET/NAME  one seed per vector, in the input format of each target
                             (tests/fuzz/fuzz_TARGET.*: the format is in its header comment)
  OUT_DIR/framed.dict        the framed protocol's bytes: sync, every header, the vectors' frames
  OUT_DIR/raw.dict           the raw protocol's bytes: modes, neutral, the range's ends

The seeds are generated, never committed: the vectors are their one source.
"""
import pathlib
import shutil
import struct
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
VECTORS = ROOT / "tests" / "vectors" / "protocol.txt"
SYNC = 0xA5
DOWN_TYPES = {0x2: 3, 0x3: 3, 0x4: 0, 0x5: 0, 0x6: 0, 0x7: 0, 0x8: 1, 0x9: 4}  # type: payload bytes
UP_TYPES = (0x1, 0x6, 0x7)
NEAR_WRAP_US = 0xFFFFFFFF - 200_000  # the MCU clock wraps 0.2 s into the run


def vectors():
    """(kind, name, fields) of every line of the vector file."""
    for line in VECTORS.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        kind, name, *fields = (f.strip() for f in line.split("|"))
        yield kind, name, fields


def unhex(text: str) -> bytes:
    return b"" if text == "-" else bytes.fromhex(text)


def deliver(data: bytes) -> bytes:
    """The ops of the link targets that hand data to the link, 64 bytes at most per op."""
    out = bytearray()
    for i in range(0, len(data), 64):
        chunk = data[i:i + 64]
        out += bytes((len(chunk) - 1,)) + chunk
    return bytes(out)


def link_program(start_us: int, stream: bytes) -> bytes:
    """Framed link target: the stream, a few 1 ms passes, then two passes 0.3 s apart (the safety stop)."""
    return struct.pack("<I", start_us) + deliver(stream) + bytes((0x80 | 10,) * 3) + bytes((0xC0 | 36,) * 2)


def command_program(start_us: int) -> bytes:
    """Framed link target: SET, a wait, SET_REPORT, STOP, IDENTIFY, STATS, SET_PERIOD 0, REPORT."""
    ops = bytearray(struct.pack("<I", start_us))
    ops += bytes((0x42, 0, 200, 30, 127, 0xC0 | 8))
    ops += bytes((0x43, 1, 10, 250, 127, 0xC0 | 40))
    ops += bytes((0x42, 2, 0, 254, 140, 0x80 | 20, 0x45, 3, 0x46, 4, 0x47, 5, 0xC0 | 2))
    ops += bytes((0x48, 6, 0, 0x44, 7, 0x49, 8, 0x10, 0x50, 0xFF, 0xFF, 0x60, 0x15, 0x71, 0x70, 0xC0 | 4))
    return bytes(ops)


def raw_program(start_us: int, stream: bytes) -> bytes:
    """Raw link target: the stream, then two passes 0.3 s apart."""
    return struct.pack("<I", start_us) + deliver(stream) + bytes((0xC0 | 36,) * 2)


def write_seeds(out: pathlib.Path) -> dict[str, int]:
    seeds = {t: {} for t in ("frame_parser", "framed_link", "raw_link", "codec_diff")}
    down_streams = []
    for kind, name, fields in vectors():
        if kind == "frames":
            direction, data = fields[0], unhex(fields[1])
            seeds["frame_parser"][name] = bytes((direction == "up",)) + data
            seeds["frame_parser"][name + "_other_way"] = bytes((direction != "up",)) + data
            seeds["codec_diff"][name] = bytes((len(data) % 7 + 1, 0)) + data
            if direction == "down":
                down_streams.append(data)
                seeds["framed_link"][name] = link_program(0, data)
        elif kind == "raw":
            data = unhex(fields[0])
            seeds["raw_link"][name] = raw_program(0, data)
            seeds["raw_link"][name + "_near_wrap"] = raw_program(NEAR_WRAP_US, data)
    seeds["framed_link"]["commands"] = command_program(1000)
    seeds["framed_link"]["commands_near_wrap"] = command_program(NEAR_WRAP_US)
    seeds["codec_diff"]["all_downlink"] = bytes((3, 1)) + b"".join(down_streams)
    counts = {}
    for target, files in seeds.items():
        folder = out / "seeds" / target
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        for name, data in files.items():
            (folder / name).write_bytes(data)
        counts[target] = len(files)
    return counts


def dict_entry(data: bytes) -> str:
    return '"' + "".join(f"\\x{b:02X}" for b in data) + '"'


def write_dicts(out: pathlib.Path):
    framed = [bytes((SYNC,))]
    framed += [bytes((SYNC, t << 4)) for t in sorted(set(DOWN_TYPES) | set(UP_TYPES))]
    framed += [bytes((0x7F,)), bytes((0xFE,)), bytes((0xFF,))]
    for kind, _name, fields in vectors():
        if kind == "frames":
            data = unhex(fields[1])
            if len(data) <= 31 and fields[-1] == "crc=0 bad=0 junk=0" and data.count(SYNC) == 1:
                framed.append(data)
    raw = [bytes((m,)) for m in (1, 2, 3)] + [bytes((0x7F,)), bytes((0x00,)), bytes((0xFE,)), bytes((0xFF,))]
    raw += [unhex(fields[0]) for kind, _n, fields in vectors() if kind == "raw" and len(unhex(fields[0])) == 4]
    for name, entries in (("framed.dict", framed), ("raw.dict", raw)):
        unique = list(dict.fromkeys(entries))
        (out / name).write_text("".join(f"{dict_entry(e)}\n" for e in unique))


def main(argv):
    if len(argv) != 2:
        raise SystemExit("usage: fuzz_seeds.py OUT_DIR")
    out = pathlib.Path(argv[1])
    out.mkdir(parents=True, exist_ok=True)
    counts = write_seeds(out)
    write_dicts(out)
    print("fuzz seeds: " + ", ".join(f"{t} {n}" for t, n in counts.items()))


if __name__ == "__main__":
    main(sys.argv)
