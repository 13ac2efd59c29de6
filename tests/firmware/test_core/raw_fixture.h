// A RawLink and RobotIo on a FakeHal, run in 100 us loop passes, for the raw protocol's tests.
#pragma once
#include "fake_hal.h"
#include "raw_link.h"
#include "robot_io.h"

struct RawFixture {
  FakeHal hal;
  kiwi::RobotIo io{hal};
  kiwi::RawLink link;
  // confirm: the opt-in rule of KIWI_RAW_CONFIRM (motion only on two equal packets in a row).
  explicit RawFixture(bool confirm = false) : link(hal, io, confirm) { io.begin(0); }
  void run(uint32_t us) {
    for (uint32_t end = hal.now + us; hal.now < end; hal.now += 100) {
      link.service(hal.now);
      io.service(hal.now);
    }
  }
  bool targets_are(uint8_t a, uint8_t b, uint8_t c) {
    uint8_t t[3];
    return hal.last_targets(t) && t[0] == a && t[1] == b && t[2] == c;
  }
};
