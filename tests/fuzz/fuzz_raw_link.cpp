// libFuzzer target: the raw 4-byte protocol (RawLink, RobotIo, fake HAL) keeps targets in range and moves only on motion packets.
//
// Input: 4 bytes of start time (us, little-endian), then operations:
//   0x00-0x3F  the next (op + 1) bytes arrive on the link
//   0x40-0x7F  the clock advances (op & 63) * 100 us (a gap may split a packet), one loop pass
//   0x80-0xBF  the link's TX room becomes (next byte & 63)
//   0xC0-0xFF  the clock advances ((op & 63) + 1) * 8 ms, then one loop pass (a stalled loop)
// Written against raw_link.h only, so that it holds for any policy RawLink applies to the
// targets of a packet: a shadow RawPacketParser fed the same bytes at the same times says which
// packets arrived, and the motors may move only after a motion packet (mode 2 or 3): a stream
// of mode-1 packets and junk leaves them neutral, they are neutral again 250 ms after the last
// motion packet and stay so until the next. Targets stay 0-254; replies are whole, mode 1 or 3.
#include <stddef.h>
#include <stdint.h>

#include <vector>

#include "fake_hal.h"
#include "fuzz_check.h"
#include "link_model.h"
#include "maestro.h"
#include "raw_link.h"
#include "robot_io.h"

using namespace kiwi;

namespace {

struct Harness {
  FakeHal hal;
  RobotIo io{hal};
  RawLink link{hal, io};
  RawPacketParser shadow;
  std::vector<uint8_t> unread;
  bool any_motion = false;
  uint32_t last_motion_us = 0;
  unsigned reply_requests = 0;
  unsigned replies = 0;

  explicit Harness(uint32_t start_us) {
    hal.now = start_us;
    io.begin(0);
    link.begin();
  }

  void arrive(const uint8_t* p, size_t n) {
    hal.rx.insert(hal.rx.end(), p, p + n);
    unread.insert(unread.end(), p, p + n);
  }

  bool neutral() const {
    uint8_t shown[3];
    if (!hal.last_targets(shown)) return false;
    return shown[0] == kNeutralTarget && shown[1] == kNeutralTarget && shown[2] == kNeutralTarget;
  }

  void pass() {
    const bool was_neutral = neutral();
    const size_t waiting = hal.rx.size();
    link.service(hal.now);
    const size_t read = waiting - hal.rx.size();
    bool motion_now = false;
    uint8_t packet[kRawPacketBytes];
    for (size_t k = 0; k < read; ++k) {
      if (!shadow.push(unread[k], hal.now, packet)) continue;
      FUZZ_REQUIRE(packet[0] >= 1 && packet[0] <= 3);
      for (uint8_t j = 1; j < kRawPacketBytes; ++j) FUZZ_REQUIRE(packet[j] <= kMaxTarget);
      if (packet[0] != 1) motion_now = true;
      if (packet[0] != 2) ++reply_requests;
    }
    unread.erase(unread.begin(), unread.begin() + static_cast<long>(read));
    if (motion_now) {
      any_motion = true;
      last_motion_us = hal.now;
    }
    FUZZ_REQUIRE(hal.link_out.size() % kRawReplyBytes == 0);
    for (size_t k = 0; k < hal.link_out.size(); k += kRawReplyBytes) {
      FUZZ_REQUIRE(hal.link_out[k] == 1 || hal.link_out[k] == 3);
      FUZZ_REQUIRE(++replies <= reply_requests);
    }
    hal.link_out.clear();

    const size_t from = hal.maestro_out.size();
    io.service(hal.now);
    FUZZ_REQUIRE((hal.maestro_out.size() - from) % 3 == 0);
    for (size_t k = from; k < hal.maestro_out.size(); k += 3) {
      FUZZ_REQUIRE(hal.maestro_out[k] == kMiniSscHeader && hal.maestro_out[k + 2] <= kMaxTarget);
    }
    for (uint8_t w = 0; w < KIWI_WHEEL_COUNT; ++w) FUZZ_REQUIRE(io.targets()[w] <= kMaxTarget);
    if (!any_motion) FUZZ_REQUIRE(neutral());
    if (was_neutral && !motion_now) FUZZ_REQUIRE(neutral());
    if (any_motion && static_cast<int32_t>(hal.now - last_motion_us) >= static_cast<int32_t>(fuzzmodel::kStopUs)) {
      FUZZ_REQUIRE(neutral());
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const uint32_t start = static_cast<uint32_t>(data[0] | (data[1] << 8) | (data[2] << 16)) |
                         (static_cast<uint32_t>(data[3]) << 24);
  Harness h(start);
  FUZZ_REQUIRE(h.neutral());
  size_t i = 4;
  while (i < size) {
    const uint8_t op = data[i++];
    const size_t left = size - i;
    if (op < 0x40) {
      const size_t n = op + 1u < left ? op + 1u : left;
      h.arrive(data + i, n);
      i += n;
      h.pass();
    } else if (op < 0x80) {
      h.hal.now += (op & 0x3Fu) * 100u;
      h.pass();
    } else if (op < 0xC0) {
      if (left < 1) break;
      h.hal.link_room = data[i++] & 0x3F;
      h.pass();
    } else {
      h.hal.now += ((op & 0x3Fu) + 1u) * 8000u;
      h.pass();
    }
  }
  return 0;
}
