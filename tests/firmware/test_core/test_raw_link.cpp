// The paper's raw 4-byte protocol: modes 1-3, the 19-byte reply, gap resynchronisation, the slew limit.
#include <doctest.h>

#include "protocol.h"
#include "raw_fixture.h"

using namespace kiwi;

// Targets one packet can reach from neutral; the slew limit (kiwi_config.h) allows no more.
const uint8_t kLow = 127 - KIWI_RAW_SLEW_STEP;
const uint8_t kHigh = 127 + KIWI_RAW_SLEW_STEP;

TEST_CASE("mode 2 sets the targets and replies nothing") {
  RawFixture f;
  f.hal.send({2, kLow, 127, kHigh});
  f.run(1000);
  CHECK(f.targets_are(kLow, 127, kHigh));
  CHECK(f.hal.link_out.empty());
}

TEST_CASE("mode 1 replies and changes nothing") {
  RawFixture f;
  f.hal.send({2, kLow, 127, kHigh});
  f.run(1000);
  f.hal.send({1, 0, 0, 0});
  f.run(1000);
  CHECK(f.targets_are(kLow, 127, kHigh));
  REQUIRE(f.hal.link_out.size() == kRawReplyBytes);
  CHECK(f.hal.link_out[0] == 1);
  // No sonar has finished a ping yet: distances read 0 (none yet).
  for (int i = 0; i < 6; ++i) CHECK(proto::get_u16(&f.hal.link_out[1 + 2 * i]) == 0);
}

TEST_CASE("polling with mode 1 does not keep the robot driving: the stop comes 250 ms after the last motion") {
  // Only modes 2 and 3 feed the safety stop (docs/protocol.md): a host stuck polling must not
  // keep the robot on stale targets.
  RawFixture f;
  f.hal.send({2, kLow, 127, kHigh});
  f.run(1000);
  REQUIRE(f.targets_are(kLow, 127, kHigh));
  for (int i = 0; i < 4; ++i) {
    f.hal.send({1, 0, 0, 0});
    f.run(60000);
  }
  CHECK(f.targets_are(kLow, 127, kHigh));  // 241 ms after the motion packet
  f.hal.send({1, 0, 0, 0});
  f.run(20000);
  CHECK(f.targets_are(127, 127, 127));
  CHECK(f.io.timeout_stops() == 1);
}

TEST_CASE("mode 3 sets and replies") {
  RawFixture f;
  f.hal.send({3, 120, 127, 134});
  f.run(1000);
  CHECK(f.targets_are(120, 127, 134));
  REQUIRE(f.hal.link_out.size() == kRawReplyBytes);
  CHECK(f.hal.link_out[0] == 3);
}

TEST_CASE("a lost byte: the silence drops the partial packet, the next packet is whole") {
  RawFixture f;
  f.hal.send({2, 10, 20});  // fourth byte lost
  f.run(10000);
  f.hal.send({2, 120, 125, 130});
  f.run(1000);
  CHECK(f.targets_are(120, 125, 130));
  CHECK(f.link.stats().gaps == 1);
}

TEST_CASE("the safety stop applies to the raw protocol too") {
  RawFixture f;
  f.hal.send({2, kLow, kLow, kHigh});
  f.run(1000);
  CHECK(f.targets_are(kLow, kLow, kHigh));
  f.run(260000);
  CHECK(f.targets_are(127, 127, 127));
}

TEST_CASE("no single packet jumps a wheel to full speed") {
  RawFixture f;
  f.hal.send({2, 254, 0, 200});
  f.run(1000);
  CHECK(f.targets_are(kHigh, kLow, kHigh));
}

TEST_CASE("a host's consistent stream reaches full target in ceil(127 / step) packets") {
  RawFixture f;
  const int needed = (127 + KIWI_RAW_SLEW_STEP - 1) / KIWI_RAW_SLEW_STEP;  // 8 for a step of 16
  int sent = 0;
  while (!f.targets_are(254, 0, 254) && sent < 200) {
    f.hal.send({2, 254, 0, 254});
    f.run(15000);  // the paper's 15 ms loop; the stream feeds the safety stop
    ++sent;
    if (sent < needed) CHECK(!f.targets_are(254, 0, 254));
  }
  CHECK(sent == needed);
}

TEST_CASE("a stop, or any request nearer neutral, acts at once") {
  RawFixture f;
  for (int i = 0; i < 10; ++i) {
    f.hal.send({2, 254, 0, 254});
    f.run(15000);
  }
  REQUIRE(f.targets_are(254, 0, 254));
  f.hal.send({3, 200, 50, 254});  // slower, same direction: no ramp down
  f.run(1000);
  CHECK(f.targets_are(200, 50, 254));
  f.hal.send({2, 127, 127, 127});
  f.run(1000);
  CHECK(f.targets_are(127, 127, 127));
}

TEST_CASE("a reversal passes neutral at once and leaves it one step at a time") {
  RawFixture f;
  for (int i = 0; i < 10; ++i) {
    f.hal.send({2, 254, 0, 140});
    f.run(15000);
  }
  REQUIRE(f.targets_are(254, 0, 140));
  f.hal.send({2, 0, 254, 100});
  f.run(1000);
  CHECK(f.targets_are(kLow, kHigh, kLow));
}

TEST_CASE("after the safety stop, motion ramps again from neutral") {
  RawFixture f;
  for (int i = 0; i < 10; ++i) {
    f.hal.send({2, 254, 254, 254});
    f.run(15000);
  }
  REQUIRE(f.targets_are(254, 254, 254));
  f.run(260000);
  REQUIRE(f.targets_are(127, 127, 127));
  f.hal.send({2, 254, 254, 254});
  f.run(1000);
  CHECK(f.targets_are(kHigh, kHigh, kHigh));
}

TEST_CASE("continuous random bytes: no packet moves a wheel more than one step beyond the last target") {
  RawFixture f;
  uint32_t x = 12345;  // xorshift: a fixed, portable byte stream
  uint8_t before[3] = {127, 127, 127};
  int moved = 0, beyond = 0, unread = 0;
  // Counted, then checked once: 120 000 assertions drown a test runner's report (pio test).
  for (int i = 0; i < 30000; ++i) {  // 30 s of noise
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    f.hal.send({static_cast<uint8_t>(x)});
    f.run(1000);  // 1 ms per byte, about 9600 baud
    uint8_t now[3];
    if (!f.hal.last_targets(now)) {
      ++unread;
      continue;
    }
    for (int w = 0; w < 3; ++w) {
      const int was = before[w] - 127, is = now[w] - 127;
      const int reach = (was > 0 ? was : -was) + KIWI_RAW_SLEW_STEP;
      if ((is > 0 ? is : -is) > (is == 0 || (is > 0) == (was > 0) ? reach : KIWI_RAW_SLEW_STEP)) ++beyond;
      if (now[w] != before[w]) ++moved;
      before[w] = now[w];
    }
  }
  CHECK(unread == 0);
  CHECK(beyond == 0);
  CHECK(moved > 100);  // the noise did form motion packets: the check above saw them
}
