// Command dispatch, MCU-timed telemetry, identify, stats and poll mode of the framed link.
#include <doctest.h>

#include "link_fixture.h"

using namespace kiwi;
using namespace kiwi::proto;

TEST_CASE("telemetry every 15 ms, MCU-timestamped, cumulative counts, own sequence") {
  LinkFixture f;
  f.run_until(15000 * 10 + 50);
  const std::vector<Frame> frames = f.frames();
  REQUIRE(frames.size() == 10);
  for (size_t i = 0; i < frames.size(); ++i) {
    CHECK(frames[i].type == kState);
    CHECK(frames[i].seq == i % 16);
    const uint32_t ticks = get_u16(frames[i].payload);
    CHECK(ticks == ((15000u * (i + 1)) >> 6));
    CHECK((frames[i].payload[2] & kFlagHolding) != 0);  // booted: holding neutral
  }
}

TEST_CASE("a set moves the motors, is acknowledged in telemetry, and lost commands are counted") {
  LinkFixture f;
  f.command(kSet, 3, {200, 100, 127});
  f.run_until(20000);
  CHECK(f.targets_are(200, 100, 127));
  std::vector<Frame> frames = f.frames();
  REQUIRE(!frames.empty());
  CHECK((frames.back().payload[2] & 0x0F) == 3);
  CHECK((frames.back().payload[2] & kFlagHolding) == 0);
  f.command(kSet, 6, {120, 120, 120});  // 4 and 5 never arrived
  f.run_until(40000);
  CHECK(f.targets_are(120, 120, 120));
  CHECK(f.link.stats().lost_commands == 2);
}

TEST_CASE("the host falls silent: neutral 250 ms after the last motion command") {
  LinkFixture f;
  f.command(kSet, 0, {0, 0, 0});
  f.run_until(1000);
  CHECK(f.targets_are(0, 0, 0));
  // Reports keep arriving, but they are no motion commands.
  for (uint32_t t = 50000; t < 240000; t += 50000) {
    f.command(kReport, static_cast<uint8_t>(t / 50000), {});
    f.run_until(t);
  }
  f.run_until(249900);  // the set was applied at t = 0
  CHECK(f.targets_are(0, 0, 0));
  f.run_until(250000);
  CHECK(f.targets_are(127, 127, 127));
}

TEST_CASE("encoder counts travel cumulatively, wrapping modulo 2^16") {
  LinkFixture f;
  const uint8_t gray[4] = {0x0, 0x1, 0x3, 0x2};
  for (int i = 1; i <= 70000; ++i) f.io.on_encoder_pins(gray[i % 4]);
  f.run_until(15100);
  const std::vector<Frame> frames = f.frames();
  REQUIRE(frames.size() == 1);
  CHECK(get_u16(frames[0].payload + 3) == static_cast<uint16_t>(70000));
}

TEST_CASE("identify reply carries versions, timing, layout and reset cause") {
  LinkFixture f;
  f.command(kIdentify, 9);
  f.run_until(1000);
  const std::vector<Frame> frames = f.frames();
  REQUIRE(frames.size() == 1);
  const Frame& r = frames[0];
  CHECK(r.type == kIdentify);
  CHECK(r.length == kIdentifyPayload);
  CHECK(r.payload[0] == KIWI_FIRMWARE_VERSION_MAJOR);
  CHECK(r.payload[3] == kProtocolVersion);
  CHECK(r.payload[8] == KIWI_TELEMETRY_PERIOD_MS);
  CHECK(get_u16(r.payload + 9) == KIWI_COMMAND_TIMEOUT_MS);
  CHECK(get_u16(r.payload + 11) * 100UL == KIWI_LINK_BAUD);
  CHECK(r.payload[13] == 6);
  const uint8_t sonar_half_deg[6] = {0, 30, 60, 90, 120, 150};
  for (int i = 0; i < 6; ++i) CHECK(r.payload[14 + i] == sonar_half_deg[i]);
  CHECK(r.payload[20] == 3);
  CHECK(r.payload[21] == 15);   // 30 degrees
  CHECK(r.payload[22] == 135);  // 270
  CHECK(r.payload[23] == 75);   // 150
  CHECK(r.payload[24] == 0x08);  // watchdog reset, as given to the link
  CHECK(r.payload[25] == KIWI_SONAR_SPACING_MS);
  CHECK(r.payload[26] == KIWI_SONAR_TRIGGER_US);
}

TEST_CASE("stats count what happened, and the error flag clears once read") {
  LinkFixture f;
  f.hal.send({0x00, 0x11, 0x22});   // junk
  f.command(kSet, 0, {255, 127, 127});  // invalid target
  uint8_t bad[kMaxFrame];
  const uint8_t payload[3] = {1, 2, 3};
  const uint8_t n = encode_frame(kSet, 1, payload, 3, bad);
  bad[3] ^= 0x01;
  f.hal.send(std::vector<uint8_t>(bad, bad + n));
  f.run_until(15100);
  std::vector<Frame> frames = f.frames();
  REQUIRE(!frames.empty());
  CHECK((frames.back().payload[2] & kFlagLinkError) != 0);
  CHECK(f.targets_are(127, 127, 127));
  // Refused, not executed: the targets are untouched (the Maestro packet would also send 255 as
  // neutral) and the safety stop was not fed.
  CHECK(f.io.targets()[0] == 127);
  CHECK(f.io.holding());

  f.command(kStats, 2);
  f.run_until(16000);
  frames = f.frames();
  REQUIRE(frames.size() == 1);
  const Frame& s = frames[0];
  CHECK(s.type == kStats);
  CHECK(get_u16(s.payload + 0) == 2);   // frames_ok: the bad-target set and the stats request
  CHECK(get_u16(s.payload + 2) == 1);   // crc_errors
  CHECK(get_u16(s.payload + 4) == 0);   // bad_headers
  CHECK(get_u16(s.payload + 6) == 3 + 7);  // junk: 3 bytes plus the corrupted frame
  CHECK(get_u16(s.payload + 8) == 1);   // bad_commands
  f.run_until(30100);
  frames = f.frames();
  REQUIRE(!frames.empty());
  CHECK((frames.back().payload[2] & kFlagLinkError) == 0);
}

TEST_CASE("poll mode: no streaming; report and set-report answer once, set does not") {
  LinkFixture f;
  f.command(kSetPeriod, 0, {0});
  f.run_until(100000);
  CHECK(f.frames().empty());
  f.command(kReport, 1);
  f.run_until(101000);
  CHECK(f.frames().size() == 1);
  f.command(kSet, 2, {127, 127, 127});
  f.run_until(102000);
  CHECK(f.frames().empty());
  f.command(kSetReport, 3, {130, 127, 127});
  f.run_until(103000);
  const std::vector<Frame> frames = f.frames();
  REQUIRE(frames.size() == 1);
  CHECK((frames[0].payload[2] & 0x0F) == 3);
  CHECK(f.targets_are(130, 127, 127));
}

TEST_CASE("while streaming, report requests add no frames (the uplink has no room for them)") {
  LinkFixture f;
  f.command(kReport, 1);
  f.command(kSetReport, 2, {127, 127, 127});
  f.run_until(15000 * 4 + 50);
  CHECK(f.frames().size() == 4);
}

TEST_CASE("a period shorter than the STATE frame's byte time is refused") {
  LinkFixture f;
  f.command(kSetPeriod, 0, {static_cast<uint8_t>(kMinTelemetryPeriodMs - 1)});
  f.run_until(1000);
  CHECK(f.link.period_ms() == KIWI_TELEMETRY_PERIOD_MS);
  CHECK(f.link.stats().bad_commands == 1);
  f.command(kSetPeriod, 1, {40});
  f.run_until(2000);
  CHECK(f.link.period_ms() == 40);
}

TEST_CASE("no TX room: the frame is skipped and counted, never waited for") {
  LinkFixture f;
  f.hal.link_room = 13;
  f.run_until(15100);
  CHECK(f.hal.link_out.empty());
  CHECK(f.link.stats().tx_skipped == 1);
  f.hal.link_room = 63;
  f.run_until(30100);
  const std::vector<Frame> frames = f.frames();
  REQUIRE(frames.size() == 1);
  CHECK((frames[0].payload[2] & kFlagTxSkipped) != 0);
}

TEST_CASE("stop holds neutral until the next set") {
  LinkFixture f;
  f.command(kSet, 0, {50, 50, 50});
  f.run_until(1000);
  f.command(kStop, 1);
  f.run_until(2000);
  CHECK(f.targets_are(127, 127, 127));
  f.command(kSet, 2, {60, 60, 60});
  f.run_until(3000);
  CHECK(f.targets_are(60, 60, 60));
}

TEST_CASE("a sonar order is applied at once; a bad one is counted and changes nothing") {
  LinkFixture f;
  f.command(kSonarOrder, 0, {0x61, 0xFF, 0xFF, 0xFF});  // sensor 6 does not exist
  f.run_until(200000);
  CHECK(f.link.stats().bad_commands == 1);
  CHECK(f.io.sonar().order_length() == 6);
  f.command(kSonarOrder, 1, {0x10, 0x50, 0xFF, 0xFF});  // 0, 1, 0, 5
  f.run_until(200100);
  f.hal.triggers.clear();
  f.run_until(200100 + 8 * 30000);
  CHECK(f.link.stats().bad_commands == 1);
  REQUIRE(f.hal.triggers.size() >= 8);
  const uint8_t want[4] = {0, 1, 0, 5};
  for (size_t i = 0; i < 8; ++i) CHECK(f.hal.triggers[i].sensor == want[i % 4]);
  CHECK(f.targets_are(127, 127, 127));
}
