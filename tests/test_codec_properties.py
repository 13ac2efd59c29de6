"""Property tests of the pure-Python codec: round trips, and the streaming decoder on arbitrary bytes."""
from hypothesis import example, given, settings
from hypothesis import strategies as st

from host.protocol import frames as fr
from host.protocol import messages as msg

targets = st.tuples(*(st.integers(0, 254),) * 3)
seqs = st.integers(0, 15)
sonar = st.one_of(
    st.builds(msg.SonarReading, st.none(), st.none(), st.just(False), st.integers(0, 15)),
    st.builds(msg.SonarReading, st.integers(0, 5), st.integers(2, 300), st.just(False), st.integers(0, 15)),
    st.builds(msg.SonarReading, st.integers(0, 5), st.none(), st.just(True), st.integers(0, 15)),
)
states = st.builds(msg.State, st.integers(0, 0xFFFF), seqs, st.sampled_from([0, 0x10, 0x30, 0xF0]),
                   st.tuples(*(st.integers(-32768, 32767),) * 3), sonar)


def _downlink_frames():
    return st.one_of(
        st.builds(msg.encode_set, seqs, targets, st.booleans()),
        st.builds(msg.encode_report, seqs), st.builds(msg.encode_stop, seqs),
        st.builds(msg.encode_identify, seqs), st.builds(msg.encode_stats, seqs),
        st.builds(msg.encode_set_period, seqs, st.integers(0, 255)),
        st.builds(msg.encode_sonar_order, seqs, st.lists(st.integers(0, 5), min_size=1, max_size=8)),
    )


@given(seqs, targets, st.booleans())
def test_set_round_trip(seq, t, report):
    [frame] = fr.FrameDecoder(fr.DOWNLINK).feed(msg.encode_set(seq, t, report))
    assert (frame.type, frame.seq, tuple(frame.payload)) == (fr.Type.SET_REPORT if report else fr.Type.SET, seq, t)


@given(seqs, states)
def test_state_round_trip(seq, state):
    [frame] = fr.FrameDecoder(fr.UPLINK).feed(fr.encode_frame(fr.Type.STATE, seq, state.to_payload()))
    assert frame.seq == seq and msg.State.from_payload(frame.payload) == state


@given(st.lists(_downlink_frames(), min_size=1, max_size=20))
def test_back_to_back_frames_all_come_through(frames):
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    got = decoder.feed(b"".join(frames))
    assert len(got) == len(frames)
    assert decoder.counters.junk_bytes == 0


@given(st.binary(max_size=600), st.integers(1, 64))
@settings(max_examples=300)
def test_decoder_never_raises_and_accounts_for_every_byte(data, chunk):
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    accepted = 0
    for i in range(0, len(data), chunk):
        for frame in decoder.feed(data[i:i + chunk]):
            accepted += fr.frame_length(fr.DOWNLINK, frame.type)
    assert accepted + decoder.counters.junk_bytes + decoder.pending == len(data)


@given(st.binary(max_size=300), _downlink_frames())
@settings(max_examples=300)
def test_the_next_valid_frame_is_recovered_after_garbage_and_idle(junk, frame):
    # An idle line ends any candidate the garbage opened; the longest frame's worth of filler
    # stands for it here. The frame after it must come through whatever the garbage was.
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    decoder.feed(junk + bytes(fr.MAX_FRAME))
    got = decoder.feed(frame)
    assert [fr.encode_frame(f.type, f.seq, f.payload) for f in got] == [frame]


@given(st.binary(max_size=300), _downlink_frames())
@example(b"\xa5 ", b"\xa5@\xc4H")
@settings(max_examples=300)
def test_garbage_right_before_a_frame_only_hides_it_behind_a_valid_check(junk, frame):
    # Without idle time a candidate from the garbage may swallow the frame's first bytes; once the
    # line carries on (the filler, which completes any such candidate for its check), the re-scan
    # finds the frame, unless the garbage itself formed a frame that passed a CRC. (A candidate
    # longer than what follows it waits for those bytes: hypothesis found junk b"\xa5 " opening a
    # 7-byte SET candidate before a 4-byte frame.)
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    stream = junk + frame + bytes(fr.MAX_FRAME)
    got = [fr.encode_frame(f.type, f.seq, f.payload) for f in decoder.feed(stream)]
    if frame in got:
        return
    # Hidden: then a frame decoded from the garbage must span the frame's first byte.
    start = len(junk)
    spans = [(i, i + len(g)) for g in got for i in range(len(stream)) if stream.startswith(g, i)]
    assert any(a < start < b for a, b in spans), (got, frame)
    if frame not in got:
        assert fr.SYNC in junk


@given(st.lists(st.integers(0, 5), min_size=1, max_size=8))
def test_sonar_order_round_trip(order):
    assert msg.decode_sonar_order(msg.sonar_order_payload(order), 6) == tuple(order)


@given(st.binary(min_size=4, max_size=4), st.integers(1, 8))
def test_any_sonar_order_payload_is_refused_or_names_only_sensors_there_are(payload, sensors):
    order = msg.decode_sonar_order(payload, sensors)
    assert order is None or (1 <= len(order) <= 8 and all(0 <= s < sensors for s in order))
