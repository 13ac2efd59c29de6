"""host/protocol's FrameDecoder against the firmware's FrameParser (tests/codec_shim.py) on the same streams in random chunks."""
import pathlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import codec_shim
from host.protocol import frames as fr

VECTORS = pathlib.Path(__file__).parent / "vectors" / "protocol.txt"
# The differential check at a high example count; tools/fuzz_run.py's codec_diff target (atheris,
# coverage-guided) goes further in make test and make fuzz.
EXAMPLES = 1500


@pytest.fixture(scope="module", autouse=True)
def shim():
    codec_shim.load_fresh()  # built from the sources as they are now


def _frames_vectors():
    for line in VECTORS.read_text().splitlines():
        fields = [f.strip() for f in line.split("|")]
        if fields[0] == "frames":
            frames = [] if fields[4] == "-" else fields[4].split()
            yield fields[1], fields[2], b"" if fields[3] == "-" else bytes.fromhex(fields[3]), len(frames)


@pytest.mark.parametrize("name,direction,data,n_frames", list(_frames_vectors()), ids=lambda v: str(v)[:40])
def test_the_vectors_parse_alike_in_any_chunks(name, direction, data, n_frames):
    # The vectors' own direction gives their frames; the other direction is checked alike.
    for seed in range(8):
        compared = codec_shim.check_stream(data, seed)
        py = fr.FrameDecoder(direction)
        assert len(py.feed(data)) == n_frames
        assert compared >= n_frames


def test_a_short_chunk_may_release_frames_buffered_before_it():
    # A SONAR_ORDER candidate (8 bytes) hides a REPORT; the chunk that fails its CRC releases the
    # REPORT and completes a STOP: two frames out of three bytes (make fuzz found the shim sized
    # its output by the chunk alone: tests/fuzz/regressions/codec_diff/).
    stream = bytes((fr.SYNC, 0x9A)) + fr.encode_frame(fr.Type.REPORT, 4) + fr.encode_frame(fr.Type.STOP, 1)
    assert codec_shim.check_pieces([stream[:7], stream[7:]]) == 2
    assert [f.type for f in codec_shim.CParser(fr.DOWNLINK).feed(stream)] == [fr.Type.REPORT, fr.Type.STOP]


def _valid(direction):
    types = [t for t in range(16) if fr.payload_length(direction, t) is not None]
    return st.builds(lambda t, seq, payload: fr.encode_frame(t, seq, payload[:fr.payload_length(direction, t)]),
                     st.sampled_from(types), st.integers(0, 15), st.binary(min_size=27, max_size=27))


def _damaged(frame_strategy):
    def damage(frame, at, bits):
        out = bytearray(frame)
        out[at % len(out)] ^= bits
        return bytes(out)
    return st.builds(damage, frame_strategy, st.integers(0, 30), st.integers(1, 255))


_any_frame = st.one_of(_valid(fr.DOWNLINK), _valid(fr.UPLINK))
_pieces = st.one_of(
    _any_frame,
    _damaged(_any_frame),
    st.builds(lambda f, n: f[:n], _any_frame, st.integers(0, 30)),
    st.binary(max_size=40),
    st.just(bytes((fr.SYNC,))),
)
streams = st.lists(_pieces, max_size=40).map(b"".join)


@given(streams, st.integers(0, 0xFFFF))
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_both_decoders_agree_on_mixed_streams(stream, seed):
    codec_shim.check_stream(stream, seed)


@given(st.binary(max_size=2000), st.integers(0, 0xFFFF))
@settings(max_examples=300, deadline=None)
def test_both_decoders_agree_on_random_bytes(stream, seed):
    codec_shim.check_stream(stream, seed)


class _CountsOneJunkByteLess(fr.FrameDecoder):
    def feed(self, data):
        got = super().feed(data)
        if self.counters.junk_bytes > 3:
            self.counters.junk_bytes -= 1
        return got


class _DropsSeq15(fr.FrameDecoder):
    def feed(self, data):
        return [f for f in super().feed(data) if f.seq != 15]


@pytest.mark.parametrize("decoder", [_CountsOneJunkByteLess, _DropsSeq15])
def test_a_decoder_that_differs_is_caught(decoder):
    stream = b"\x00\x01\x02\x03\x04" + fr.encode_frame(fr.Type.STOP, 15) + fr.encode_frame(fr.Type.STATE, 15, bytes(11))
    with pytest.raises(codec_shim.Disagreement):
        codec_shim.check_stream(stream, 1, decoder_class=decoder)
