// Safety stop: neutral at boot, on STOP and after the command timeout; Maestro refreshes.
#include <doctest.h>

#include "command_watchdog.h"
#include "fake_hal.h"
#include "robot_io.h"

using namespace kiwi;

TEST_CASE("command watchdog fires once, exactly at the timeout") {
  CommandWatchdog w(250000);
  CHECK(w.holding());
  CHECK_FALSE(w.expired(1000000));  // never fed: nothing to stop
  w.feed(1000);
  CHECK_FALSE(w.holding());
  CHECK_FALSE(w.expired(250999));
  CHECK(w.expired(251000));
  CHECK(w.holding());
  CHECK_FALSE(w.expired(252000));
  CHECK(w.timeout_stops() == 1);
}

TEST_CASE("watchdog survives the 32-bit microsecond wrap") {
  CommandWatchdog w(250000);
  w.feed(0xFFFFFF00u);
  CHECK_FALSE(w.expired(100000));
  CHECK(w.expired(0xFFFFFF00u + 250000u));
}

TEST_CASE("a command fed after the main loop sampled its time does not trip the stop") {
  // The loop samples micros() at the start of a pass; a SET dispatched later in that pass
  // feeds the watchdog with a fresher micros(). Found by the firmware-in-the-loop harness:
  // every SET was followed by a safety stop in the same pass, so the robot never moved.
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  hal.now = 1040;
  const uint8_t go[3] = {200, 60, 127};
  io.set_targets(go);
  io.service(1000);
  uint8_t t[3];
  REQUIRE(hal.last_targets(t));
  CHECK(t[0] == 200);
  CHECK_FALSE(io.holding());
  CHECK(io.timeout_stops() == 0);
}

TEST_CASE("boot sends neutral; a set is sent; silence stops the motors at 250 ms") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  uint8_t t[3];
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 127 && t[1] == 127 && t[2] == 127));
  CHECK(io.holding());

  hal.now = 1000;
  const uint8_t go[3] = {200, 60, 127};
  io.set_targets(go);
  io.service(hal.now);
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 200 && t[1] == 60 && t[2] == 127));
  CHECK_FALSE(io.holding());

  for (hal.now = 1000; hal.now < 1000 + 249900; hal.now += 100) io.service(hal.now);
  REQUIRE(hal.last_targets(t));
  CHECK(t[0] == 200);
  hal.now = 1000 + 250000;
  io.service(hal.now);
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 127 && t[1] == 127 && t[2] == 127));
  CHECK(io.holding());
  CHECK(io.timeout_stops() == 1);
}

TEST_CASE("a steady stream of SETs keeps the robot driving; the stop comes 250 ms after the last") {
  // Each SET restarts the timeout: a host sending every 100 ms for 1 s is never stopped.
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  const uint8_t go[3] = {200, 60, 127};
  uint8_t t[3];
  bool drove_throughout = true;
  uint32_t last_set = 0;
  for (hal.now = 1000; hal.now <= 1001000; hal.now += 1000) {
    if ((hal.now - 1000) % 100000 == 0) {
      io.set_targets(go);
      last_set = hal.now;
    }
    io.service(hal.now);
    drove_throughout = drove_throughout && hal.last_targets(t) && t[0] == 200;
  }
  CHECK(drove_throughout);
  CHECK(io.timeout_stops() == 0);
  for (; hal.now < last_set + 250000; hal.now += 1000) io.service(hal.now);
  REQUIRE(hal.last_targets(t));
  CHECK(t[0] == 200);
  hal.now = last_set + 250000;
  io.service(hal.now);
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 127 && t[1] == 127 && t[2] == 127));
  CHECK(io.timeout_stops() == 1);
}

TEST_CASE("stop is immediate") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  const uint8_t go[3] = {10, 20, 30};
  io.set_targets(go);
  io.service(hal.now);
  io.stop();
  io.service(hal.now);
  uint8_t t[3];
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 127 && t[1] == 127 && t[2] == 127));
}

TEST_CASE("the Maestro UART is never waited for: a full TX ring defers the refresh") {
  FakeHal hal;
  hal.maestro_room = 8;  // one byte short of a refresh
  RobotIo io(hal);
  io.begin(0);
  CHECK(hal.maestro_out.empty());
  const uint8_t go[3] = {1, 2, 3};
  io.set_targets(go);
  io.service(hal.now);
  CHECK(hal.maestro_out.empty());
  hal.maestro_room = 63;
  io.service(hal.now);
  uint8_t t[3];
  REQUIRE(hal.last_targets(t));
  CHECK((t[0] == 1 && t[1] == 2 && t[2] == 3));
}

TEST_CASE("targets are refreshed periodically even without commands") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  const size_t after_boot = hal.maestro_out.size();
  for (hal.now = 0; hal.now <= 1000000; hal.now += 1000) io.service(hal.now);
  // One refresh each 100 ms: ten in the second.
  CHECK(hal.maestro_out.size() - after_boot == 10 * 9);
}

TEST_CASE("encoder counts are cumulative and read under the lock") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  const uint8_t gray[4] = {0x0, 0x1, 0x3, 0x2};  // wheel 1 forward
  for (int i = 1; i <= 10; ++i) io.on_encoder_pins(static_cast<uint8_t>(gray[i % 4] | (gray[(40 - i) % 4] << 4)));
  const EncoderSnapshot s = io.encoders();
  CHECK(s.count[0] == 10);
  CHECK(s.count[1] == 0);
  CHECK(s.count[2] == -10);
  CHECK(hal.lock_depth == 0);
}

TEST_CASE("velocity estimate from the sampled counts") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  const uint8_t gray[4] = {0x0, 0x1, 0x3, 0x2};
  int step = 0;
  // 2 counts per ms = 2000 counts/s on wheel 1.
  for (hal.now = 0; hal.now < 200000; hal.now += 500) {
    ++step;
    io.on_encoder_pins(gray[step % 4]);
    io.service(hal.now);
  }
  CHECK(io.velocity(0) >= 1950);
  CHECK(io.velocity(0) <= 2050);
  CHECK(io.velocity(1) == 0);
}
