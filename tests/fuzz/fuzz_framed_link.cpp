// libFuzzer target: FramedLink and RobotIo on the fake HAL against a model of what the motors may do.
//
// Input: 4 bytes of start time (us, little-endian: the clock may start near its wrap), then
// operations, each one op byte and its operands:
//   0x00-0x3F  the next (op + 1) bytes arrive on the link
//   0x40-0x4F  a well-formed frame of type (op & 15) arrives: seq byte, then its payload bytes
//   0x50-0x5F  the link's TX room becomes (next byte & 63)
//   0x60-0x6F  the encoder pins change to the next byte
//   0x70-0x7F  a sonar echo edge, level op & 1
//   0x80-0xBF  the clock advances (op & 63) * 100 us, then one loop pass
//   0xC0-0xFF  the clock advances ((op & 63) + 1) * 8 ms, then one loop pass (a stalled loop)
// After every pass the Maestro shows exactly the model's targets (a valid SET, STOP, the 250 ms
// stop, nothing else), its packets are well-formed, and every byte sent up is a whole frame whose
// STATE carries the model's holding flag and acknowledged sequence; in poll mode a STATE answers
// each REPORT or SET_REPORT at once, and none comes unasked.
#include <stddef.h>
#include <stdint.h>

#include <vector>

#include "fake_hal.h"
#include "framed_link.h"
#include "fuzz_check.h"
#include "link_model.h"
#include "protocol.h"
#include "robot_io.h"

using namespace kiwi;

namespace {

struct Harness {
  FakeHal hal;
  RobotIo io{hal};
  FramedLink link{hal, io, 0x01};
  proto::FrameParser uplink{proto::kUplink};
  fuzzmodel::LinkModel model;
  std::vector<uint8_t> unread;  // bytes sent to the link it has not read yet
  unsigned identify_replies = 0;
  unsigned stats_replies = 0;

  explicit Harness(uint32_t start_us) {
    hal.now = start_us;
    io.begin(0);
    link.begin();
  }

  void arrive(const uint8_t* p, size_t n) {
    hal.rx.insert(hal.rx.end(), p, p + n);
    unread.insert(unread.end(), p, p + n);
  }

  // The frames sent up in one pass. STATE: at most one periodic while streaming, and in poll mode
  // one at once for a REPORT or SET_REPORT when there is room for it (docs/protocol.md).
  void check_uplink() {
    proto::Frame f;
    unsigned states = 0;
    for (uint8_t b : hal.link_out) {
      uplink.push(b);
      while (uplink.take(f)) {
        if (f.type == proto::kState) {
          ++states;
          const bool holding = (f.payload[2] & kFlagHolding) != 0;
          FUZZ_REQUIRE(holding == !model.armed);
          FUZZ_REQUIRE((f.payload[2] & 0x0F) == model.ack_seq);
          FUZZ_REQUIRE(proto::get_u16(f.payload) == static_cast<uint16_t>(hal.now >> 6));
        } else if (f.type == proto::kIdentify) {
          FUZZ_REQUIRE(++identify_replies <= model.identify_requests);
        } else if (f.type == proto::kStats) {
          FUZZ_REQUIRE(++stats_replies <= model.stats_requests);
        }
      }
    }
    FUZZ_REQUIRE(uplink.pending() == 0 && uplink.counters().junk_bytes == 0);
    FUZZ_REQUIRE(states <= (model.period_ms != 0 ? 1u : 0u) + (model.state_requested ? 1u : 0u));
    if (model.state_requested && hal.link_room >= 2 + proto::kStatePayload + 1) FUZZ_REQUIRE(states >= 1);
    model.state_requested = false;
    hal.link_out.clear();
  }

  void check_maestro(size_t from) {
    FUZZ_REQUIRE((hal.maestro_out.size() - from) % 3 == 0);
    for (size_t i = from; i < hal.maestro_out.size(); i += 3) {
      FUZZ_REQUIRE(hal.maestro_out[i] == 0xFF);
      FUZZ_REQUIRE(hal.maestro_out[i + 1] == ((i / 3) % 3) + KIWI_MAESTRO_CHANNEL_OFFSET);
      FUZZ_REQUIRE(hal.maestro_out[i + 2] <= fuzzmodel::kMaxTarget);
    }
    uint8_t shown[3];
    FUZZ_REQUIRE(hal.last_targets(shown));
    for (int i = 0; i < 3; ++i) FUZZ_REQUIRE(shown[i] == model.targets[i]);
  }

  // One pass of the main loop, in the firmware's order: the link, then the robot's I/O.
  void pass() {
    const size_t waiting = hal.rx.size();
    link.service(hal.now);
    const size_t read = waiting - hal.rx.size();
    model.bytes.insert(model.bytes.end(), unread.begin(), unread.begin() + static_cast<long>(read));
    unread.erase(unread.begin(), unread.begin() + static_cast<long>(read));
    model.consume(hal.now);
    check_uplink();
    const size_t maestro_from = hal.maestro_out.size();
    model.safety(hal.now);
    io.service(hal.now);
    check_maestro(maestro_from);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const uint32_t start = static_cast<uint32_t>(data[0] | (data[1] << 8) | (data[2] << 16)) |
                         (static_cast<uint32_t>(data[3]) << 24);
  Harness h(start);
  h.check_maestro(0);
  size_t i = 4;
  while (i < size) {
    const uint8_t op = data[i++];
    const size_t left = size - i;
    if (op < 0x40) {
      const size_t n = op + 1u < left ? op + 1u : left;
      h.arrive(data + i, n);
      i += n;
      h.pass();
    } else if (op < 0x50) {
      const uint8_t type = op & 0x0F;
      const int len = fuzzmodel::downlink_length(type);
      const size_t payload = len < 0 ? 0 : static_cast<size_t>(len);
      if (left < 1 + payload) break;
      uint8_t frame[proto::kMaxFrame];
      const uint8_t n = proto::encode_frame(type, data[i], data + i + 1, static_cast<uint8_t>(payload), frame);
      i += 1 + payload;
      h.arrive(frame, n);
      h.pass();
    } else if (op < 0x70) {
      if (left < 1) break;
      if (op < 0x60) {
        h.hal.link_room = data[i] & 0x3F;
      } else {
        h.io.on_encoder_pins(data[i]);
      }
      ++i;
      h.pass();
    } else if (op < 0x80) {
      h.io.sonar().on_edge(op & 1, h.hal.now);
      h.pass();
    } else if (op < 0xC0) {
      h.hal.now += (op & 0x3Fu) * 100u;
      h.pass();
    } else {
      h.hal.now += ((op & 0x3Fu) + 1u) * 8000u;
      h.pass();
    }
  }
  return 0;
}
