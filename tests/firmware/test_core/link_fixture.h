// A FramedLink on a FakeHal with helpers to send commands and read the frames it sends.
#pragma once
#include <vector>

#include "fake_hal.h"
#include "framed_link.h"
#include "protocol.h"
#include "robot_io.h"

struct LinkFixture {
  FakeHal hal;
  kiwi::RobotIo io{hal};
  kiwi::FramedLink link{hal, io, 0x08};
  kiwi::proto::FrameParser uplink{kiwi::proto::kUplink};

  LinkFixture() {
    io.begin(0);
    link.begin();
  }

  void command(uint8_t type, uint8_t seq, std::vector<uint8_t> payload = {}) {
    uint8_t out[kiwi::proto::kMaxFrame];
    const uint8_t n = kiwi::proto::encode_frame(type, seq, payload.data(), static_cast<uint8_t>(payload.size()), out);
    hal.send(std::vector<uint8_t>(out, out + n));
  }

  // Runs the main loop every step_us until `until` (absolute, us).
  void run_until(uint32_t until, uint32_t step_us = 100) {
    while (static_cast<int32_t>(until - hal.now) > 0) {
      link.service(hal.now);
      io.service(hal.now);
      hal.now += step_us;
    }
    link.service(hal.now);
    io.service(hal.now);
  }

  std::vector<kiwi::proto::Frame> frames() {
    std::vector<kiwi::proto::Frame> out;
    kiwi::proto::Frame f;
    for (uint8_t b : hal.link_out) {
      uplink.push(b);
      while (uplink.take(f)) out.push_back(f);
    }
    hal.link_out.clear();
    return out;
  }

  bool targets_are(uint8_t a, uint8_t b, uint8_t c) {
    uint8_t t[3];
    return hal.last_targets(t) && t[0] == a && t[1] == b && t[2] == c;
  }
};
