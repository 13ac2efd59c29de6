// The paper's raw 4-byte protocol: modes 1-3, the 19-byte reply, gap resynchronisation.
#include <doctest.h>

#include "fake_hal.h"
#include "protocol.h"
#include "raw_link.h"
#include "robot_io.h"

using namespace kiwi;

struct RawFixture {
  FakeHal hal;
  RobotIo io{hal};
  RawLink link{hal, io};
  RawFixture() { io.begin(0); }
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

TEST_CASE("mode 2 sets the targets and replies nothing") {
  RawFixture f;
  f.hal.send({2, 10, 127, 250});
  f.run(1000);
  CHECK(f.targets_are(10, 127, 250));
  CHECK(f.hal.link_out.empty());
}

TEST_CASE("mode 1 replies and changes nothing") {
  RawFixture f;
  f.hal.send({2, 10, 127, 250});
  f.run(1000);
  f.hal.send({1, 0, 0, 0});
  f.run(1000);
  CHECK(f.targets_are(10, 127, 250));
  REQUIRE(f.hal.link_out.size() == kRawReplyBytes);
  CHECK(f.hal.link_out[0] == 1);
  // No sonar has finished a ping yet: distances read 0 (none yet).
  for (int i = 0; i < 6; ++i) CHECK(proto::get_u16(&f.hal.link_out[1 + 2 * i]) == 0);
}

TEST_CASE("mode 3 sets and replies") {
  RawFixture f;
  f.hal.send({3, 100, 101, 102});
  f.run(1000);
  CHECK(f.targets_are(100, 101, 102));
  REQUIRE(f.hal.link_out.size() == kRawReplyBytes);
  CHECK(f.hal.link_out[0] == 3);
}

TEST_CASE("a lost byte: the silence drops the partial packet, the next packet is whole") {
  RawFixture f;
  f.hal.send({2, 10, 20});  // fourth byte lost
  f.run(10000);
  f.hal.send({2, 30, 40, 50});
  f.run(1000);
  CHECK(f.targets_are(30, 40, 50));
  CHECK(f.link.stats().gaps == 1);
}

TEST_CASE("the safety stop applies to the raw protocol too") {
  RawFixture f;
  f.hal.send({2, 10, 20, 30});
  f.run(1000);
  CHECK(f.targets_are(10, 20, 30));
  f.run(260000);
  CHECK(f.targets_are(127, 127, 127));
}
