"""The Python side of the firmware in the loop: uplink framing, the loop-range lookup, clear errors."""
import pytest
import serial

from device_models import require_firmware_in_the_loop
from host.protocol import frames as fr
from host.protocol import messages as msg
from sim_device import fil_wire

BYTE_S = fil_wire.arduino_byte_time_s(9600)


def test_byte_times_are_the_arduino_cores():
    assert BYTE_S == pytest.approx(1.040e-3, abs=1e-6)  # UBRR 207, U2X: 9615 baud
    assert fil_wire.arduino_byte_time_s(57600) == pytest.approx(170e-6, abs=1e-7)  # UBRR 16: 58824 baud


def test_the_uplink_framer_hands_over_whole_frames_with_their_first_byte_time():
    framer = fil_wire.UplinkFramer(BYTE_S)
    state = fr.encode_frame(fr.Type.STATE, 3, bytes(11))
    ident = fr.encode_frame(fr.Type.IDENTIFY, 4, bytes(27))
    out = []
    for i, b in enumerate(b"\x00" + state + ident):
        out += framer.push(i * BYTE_S, b)
    assert out == [(0.0, b"\x00"), (BYTE_S, state), ((1 + len(state)) * BYTE_S, ident)]


def test_the_uplink_framer_lets_a_cut_frame_go_after_a_gap_and_passes_bad_headers_on():
    framer = fil_wire.UplinkFramer(BYTE_S)
    state = fr.encode_frame(fr.Type.STATE, 3, bytes(11))
    assert framer.push(0.0, state[0]) == [] and framer.push(BYTE_S, state[1]) == []
    assert framer.push(10 * BYTE_S, 0x42) == [(0.0, state[:2]), (10 * BYTE_S, b"\x42")]
    assert framer.push(11 * BYTE_S, fr.SYNC) == []
    assert framer.push(12 * BYTE_S, 0xF0) == [(11 * BYTE_S, bytes((fr.SYNC, 0xF0)))]  # no type 0xF


def test_the_loop_range_is_main_in_the_image():
    lo, hi = fil_wire.main_loop_range(require_firmware_in_the_loop())
    assert 0 < lo < hi < 0x40000


def test_a_missing_image_is_refused_in_one_line(tmp_path):
    require_firmware_in_the_loop()
    with pytest.raises(serial.SerialException) as info:
        serial.serial_for_url(f"emu://empty?firmware={tmp_path / 'none.elf'}")
    message = str(info.value)
    assert "none.elf does not exist" in message and "make firmware" in message and "\n" not in message


def test_the_holding_flag_is_the_firmwares_own():
    from device_models import FIRMWARE
    from host.link import Link

    link = Link.open(FIRMWARE.url("empty", seed=1))
    try:
        link.connect()
        fw = link.port.emulator.firmware
        assert fw.holding and link.next_sample(0.1).holding
        for _ in range(10):
            link.send_targets((140, 140, 140))
            sample = link.latest_sample(0.1)
        assert not sample.flags & msg.FLAG_HOLDING and not fw.holding
    finally:
        link.close()
