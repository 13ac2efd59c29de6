// Garbage, truncated and corrupted frames on the link never move a motor or stop the loop.
#include <doctest.h>

#include <random>

#include "link_fixture.h"

using namespace kiwi;
using namespace kiwi::proto;

static bool neutral_throughout(const FakeHal& hal) {
  for (size_t i = 0; i + 2 < hal.maestro_out.size(); i += 3) {
    if (hal.maestro_out[i] != 0xFF || hal.maestro_out[i + 2] != 127) return false;
  }
  return true;
}

TEST_CASE("200 000 random bytes: no motor moves, the loop keeps time, counters account for them") {
  LinkFixture f;
  std::mt19937 rng(20261213);
  uint32_t sent = 0;
  for (int burst = 0; burst < 2000; ++burst) {
    for (int i = 0; i < 100; ++i) f.hal.rx.push_back(static_cast<uint8_t>(rng() & 0xFF));
    sent += 100;
    f.run_until(f.hal.now + 5000, 250);
  }
  f.run_until(f.hal.now + 50000);
  CHECK(neutral_throughout(f.hal));
  const ParserCounters& c = f.link.parser_counters();
  // No random frame passed its check, so every byte but those still pending is junk (the
  // counters wrap modulo 2^16).
  CHECK(c.frames_ok == 0);
  CHECK(c.junk_bytes == static_cast<uint16_t>(sent - f.link.pending_bytes()));
  CHECK(c.crc_errors > 0);
  CHECK(c.bad_headers > 0);
  // Telemetry kept its period through it all: one frame per 15 ms of the run.
  const std::vector<Frame> frames = f.frames();
  const double expected = f.hal.now / 15000.0;
  CHECK(frames.size() >= expected - 2);
}

TEST_CASE("every single-bit and every double-bit corruption of a set frame is refused") {
  uint8_t good[kMaxFrame];
  const uint8_t payload[3] = {10, 20, 30};
  const uint8_t n = encode_frame(kSet, 4, payload, 3, good);
  {
    // The frame itself is taken and moves the motors, so "neutral" below is a real observation.
    LinkFixture f;
    f.hal.send(std::vector<uint8_t>(good, good + n));
    f.run_until(2000);
    CHECK(f.link.parser_counters().frames_ok == 1);
    CHECK_FALSE(neutral_throughout(f.hal));
  }
  int refused = 0;
  for (int a = 0; a < n * 8; ++a) {
    for (int b = a; b < n * 8; ++b) {
      LinkFixture f;
      std::vector<uint8_t> bad(good, good + n);
      bad[a / 8] ^= static_cast<uint8_t>(1 << (a % 8));
      if (b != a) bad[b / 8] ^= static_cast<uint8_t>(1 << (b % 8));
      f.hal.send(bad);
      f.run_until(2000);
      const ParserCounters& c = f.link.parser_counters();
      if (neutral_throughout(f.hal) && c.frames_ok == 0) ++refused;
    }
  }
  CHECK(refused == (n * 8) * (n * 8 + 1) / 2);
}

TEST_CASE("every truncation of a set frame, followed by silence, moves nothing") {
  uint8_t good[kMaxFrame];
  const uint8_t payload[3] = {10, 20, 30};
  const uint8_t n = encode_frame(kSet, 4, payload, 3, good);
  for (uint8_t len = 0; len < n; ++len) {
    LinkFixture f;
    f.hal.send(std::vector<uint8_t>(good, good + len));
    f.run_until(300000);
    CHECK(neutral_throughout(f.hal));
  }
}

TEST_CASE("a whole frame after garbage is executed: back in step") {
  LinkFixture f;
  std::mt19937 rng(7);
  for (int i = 0; i < 500; ++i) f.hal.rx.push_back(static_cast<uint8_t>(rng() & 0xFF));
  // Garbage may leave a candidate open; a frame's worth of zeros closes it.
  for (int i = 0; i < kMaxFrame; ++i) f.hal.rx.push_back(0);
  f.command(kSet, 0, {140, 141, 142});
  f.run_until(20000);
  CHECK(f.targets_are(140, 141, 142));
}

static bool state_accepted_with_flips(const uint8_t* good, uint8_t n, const int* flips, int count) {
  uint8_t bad[kMaxFrame];
  for (int i = 0; i < n; ++i) bad[i] = good[i];
  for (int k = 0; k < count; ++k) bad[1 + flips[k] / 8] ^= static_cast<uint8_t>(1 << (flips[k] % 8));
  FrameParser parser(kUplink);
  Frame f;
  bool accepted = false;
  for (int i = 0; i < n; ++i) {
    parser.push(bad[i]);
    while (parser.take(f)) accepted = true;
  }
  return accepted;
}

TEST_CASE("CRC-8 of the STATE frame catches every 1-, 2- and 3-bit error (Hamming distance 4)") {
  uint8_t good[kMaxFrame];
  const uint8_t payload[kStatePayload] = {0x34, 0x12, 0x15, 0x64, 0x00, 0xFE, 0xFF, 0xFF, 0x7F, 0x57, 0x94};
  const uint8_t n = encode_frame(kState, 3, payload, kStatePayload, good);
  REQUIRE(n == 14);
  // Flip bits of the header, payload and CRC (a damaged sync is a lost frame, not a wrong one).
  const int bits = (n - 1) * 8;
  long undetected = 0;
  long tried = 0;
  for (int a = 0; a < bits; ++a) {
    const int one[1] = {a};
    undetected += state_accepted_with_flips(good, n, one, 1);
    ++tried;
    for (int b = a + 1; b < bits; ++b) {
      const int two[2] = {a, b};
      undetected += state_accepted_with_flips(good, n, two, 2);
      ++tried;
      for (int c = b + 1; c < bits; ++c) {
        const int three[3] = {a, b, c};
        undetected += state_accepted_with_flips(good, n, three, 3);
        ++tried;
      }
    }
  }
  CHECK(tried == 104 + 104 * 103 / 2 + 104L * 103 * 102 / 6);
  CHECK(undetected == 0);
}
