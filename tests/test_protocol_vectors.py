"""The Python codec against tests/vectors/protocol.txt, the file the firmware tests read too."""
import pathlib

import pytest

from host.protocol import frames as fr
from host.protocol import messages as msg
from host.protocol import raw

VECTORS = pathlib.Path(__file__).parent / "vectors" / "protocol.txt"


def _hex(text):
    return b"" if text == "-" else bytes.fromhex(text)


def _rows(kind):
    rows = []
    for line in VECTORS.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split("|")]
        if fields[0] == kind:
            rows.append(fields[1:])
    return rows


def _counters(text):
    return {k: int(v) for k, v in (item.split("=") for item in text.split())}


def test_the_file_has_every_kind():
    assert len(_rows("crc8")) >= 1 and len(_rows("crc16")) >= 1
    assert len(_rows("frames")) >= 20 and len(_rows("raw")) >= 5
    assert len(_rows("sonar_order")) >= 6


@pytest.mark.parametrize("row", _rows("crc8") + _rows("crc16"), ids=lambda r: r[0])
def test_crc(row):
    name, data, want = row
    fn = fr.crc8 if len(want) == 2 else fr.crc16
    assert fn(_hex(data)) == int(want, 16)


@pytest.mark.parametrize("row", _rows("frames"), ids=lambda r: r[0])
def test_frames_decode_as_the_firmware_does(row):
    name, direction, data, want, counters = row
    decoder = fr.FrameDecoder(direction)
    got = decoder.feed(_hex(data))
    text = " ".join(f"{f.type}.{f.seq}.{f.payload.hex().upper()}" for f in got) or "-"
    assert text == want
    c = _counters(counters)
    assert (decoder.counters.crc_errors, decoder.counters.bad_headers, decoder.counters.junk_bytes) == (
        c["crc"], c["bad"], c["junk"])


@pytest.mark.parametrize("row", [r for r in _rows("frames") if r[4] == "crc=0 bad=0 junk=0" and " " not in r[3]],
                         ids=lambda r: r[0])
def test_frames_encode_byte_exact(row):
    name, direction, data, want, _ = row
    type_, seq, payload = want.split(".")
    assert fr.encode_frame(int(type_), int(seq), bytes.fromhex(payload)) == _hex(data)


@pytest.mark.parametrize("row", _rows("raw"), ids=lambda r: r[0])
def test_raw_packets(row):
    name, data, want, counters = row
    decoder = raw.RawPacketDecoder()
    got = decoder.feed(_hex(data))
    assert [p.hex().upper() for p in got] == ([] if want == "-" else want.split())
    c = _counters(counters)
    assert (decoder.counters.bad_modes, decoder.counters.bad_targets) == (c["bad_modes"], c["bad_targets"])


def test_vector_file_is_what_the_generator_writes(tmp_path, monkeypatch):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_vectors", VECTORS.parents[2] / "tools" / "make_vectors.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "OUT", tmp_path / "protocol.txt")
    module.main()
    assert (tmp_path / "protocol.txt").read_text() == VECTORS.read_text()


@pytest.mark.parametrize("row", _rows("sonar_order"), ids=lambda r: r[0])
def test_sonar_orders_read_as_the_firmware_reads_them(row):
    name, payload, want = row
    order = None if want == "refused" else tuple(int(s) for s in want.split())
    assert msg.decode_sonar_order(_hex(payload), 6) == order
    if order is not None and len(order) < msg.SONAR_ORDER_SLOTS:
        assert msg.sonar_order_payload(order) == _hex(payload)
