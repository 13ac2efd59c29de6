// The sonar scheduler on a fake clock: order, spacing, trigger width, timeouts, conversion.
#include <doctest.h>

#include "fake_hal.h"
#include "robot_io.h"
#include "sonar.h"

using namespace kiwi;

static uint16_t word_cm(uint16_t w) { return w & 0x1FF; }
static uint8_t word_sensor(uint16_t w) { return (w >> 9) & 7; }
static uint8_t word_counter(uint16_t w) { return static_cast<uint8_t>(w >> 12); }

TEST_CASE("echo width to centimetres with the speed of sound of the temperature") {
  CHECK(sonar_echo_to_cm(5800, 20) == 100);   // c = 343.5 m/s: 5800 us * 343.5 / 2 = 99.6 cm
  CHECK(sonar_echo_to_cm(5800, 0) == 96);     // c = 331.5 m/s: 96.1 cm
  CHECK(sonar_echo_to_cm(5800, 40) == 103);   // c = 355.5 m/s: 103.1 cm
  CHECK(sonar_echo_to_cm(116, 20) == 2);      // datasheet minimum echo, ~2 cm
  CHECK(sonar_echo_to_cm(30, 20) == 2);       // too close reads as the closest distance
  CHECK(sonar_echo_to_cm(17460, 20) == 300);  // edge of the range
  CHECK(sonar_echo_to_cm(17600, 20) == kSonarNoEcho);  // beyond 3 m
  CHECK(sonar_echo_to_cm(18500, 20) == kSonarNoEcho);  // the datasheet's "no target" pulse
}

TEST_CASE("one sensor at a time, round robin, at least the spacing apart, 5 us triggers") {
  FakeHal hal;
  RobotIo io(hal);
  io.begin(0);
  for (hal.now = 0; hal.now < 400000; hal.now += 100) {
    io.service(hal.now);
    const uint8_t s = io.sonar().active();
    // Every sensor answers with a 2900 us echo (50 cm) 750 us after its trigger.
    if (s != kSonarIdle && !hal.triggers.empty()) {
      const uint32_t since = hal.now - hal.triggers.back().at_us;
      if (since == 800) io.sonar().on_edge(1, hal.now);
      if (since == 800 + 2900) io.sonar().on_edge(0, hal.now);
    }
  }
  REQUIRE(hal.triggers.size() >= 13);
  for (size_t i = 0; i < hal.triggers.size(); ++i) {
    CHECK(hal.triggers[i].sensor == i % 6);
    CHECK(hal.triggers[i].width_us == 5);
    if (i > 0) CHECK(hal.triggers[i].at_us - hal.triggers[i - 1].at_us >= 30000);
    if (i > 0) CHECK(hal.triggers[i].at_us - hal.triggers[i - 1].at_us <= 30100);
  }
  for (uint8_t s = 0; s < 6; ++s) CHECK(io.sonar().distance_cm(s) == 50);
  CHECK(hal.lock_depth == 0);
}

TEST_CASE("no rise after the trigger, no fall, or a full-length pulse: no echo") {
  SonarScheduler sonar(6, 30000, 20);
  REQUIRE(sonar.service(0) == 0);
  sonar.triggered(0, 0);
  CHECK(sonar.service(1999) == kSonarIdle);
  CHECK(sonar.service(2000) == kSonarIdle);  // timed out now, next one waits for the spacing
  CHECK(sonar.distance_cm(0) == kSonarNoEcho);
  CHECK(word_cm(sonar.last_word()) == kSonarNoEcho);
  CHECK(word_sensor(sonar.last_word()) == 0);
  CHECK(word_counter(sonar.last_word()) == 1);

  REQUIRE(sonar.service(30000) == 1);
  sonar.triggered(1, 30000);
  sonar.on_edge(1, 30750);
  CHECK(sonar.service(30750 + 19499) == kSonarIdle);
  CHECK(sonar.active() == 1);  // still waiting for the fall
  sonar.service(30750 + 19500);
  CHECK(sonar.distance_cm(1) == kSonarNoEcho);

  REQUIRE(sonar.service(60000) == 2);
  sonar.triggered(2, 60000);
  sonar.on_edge(1, 60750);
  sonar.on_edge(0, 60750 + 18500);
  sonar.service(60750 + 18501);
  CHECK(sonar.distance_cm(2) == kSonarNoEcho);
  CHECK(sonar.no_echo_count() == 3);
}

TEST_CASE("an echo edge stamped after the main loop sampled its time is no timeout") {
  // The main loop samples micros() at the start of a pass; the pin-change ISR can stamp the
  // echo's rise later in that pass, before the scheduler runs with the older time. Found by
  // the firmware-in-the-loop harness: about a third of the pings read as no echo.
  SonarScheduler sonar(6, 30000, 20);
  REQUIRE(sonar.service(0) == 0);
  sonar.triggered(0, 0);
  sonar.on_edge(1, 800);
  CHECK(sonar.service(790) == kSonarIdle);
  CHECK(sonar.active() == 0);  // still timing the echo
  sonar.on_edge(0, 800 + 2900);
  sonar.service(800 + 2890);   // the fall, too, stamped after the pass's time
  sonar.service(800 + 2910);
  CHECK(sonar.distance_cm(0) == 50);
  CHECK(sonar.no_echo_count() == 0);
}

TEST_CASE("edges outside a ping, and the trigger's own falling edge, are ignored") {
  SonarScheduler sonar(6, 30000, 20);
  sonar.on_edge(1, 10);
  sonar.on_edge(0, 20);
  CHECK(sonar.active() == kSonarIdle);
  REQUIRE(sonar.service(100) == 0);
  sonar.triggered(0, 100);
  sonar.on_edge(0, 105);  // low level while waiting for the rise
  CHECK(sonar.active() == 0);
  sonar.on_edge(1, 850);
  sonar.on_edge(1, 900);  // a second rise changes nothing
  sonar.on_edge(0, 850 + 5800);
  sonar.service(7000);
  CHECK(sonar.distance_cm(0) == 100);
  CHECK(word_sensor(sonar.last_word()) == 0);
}

TEST_CASE("before the first reading the word says no sensor") {
  SonarScheduler sonar(6, 30000, 20);
  CHECK(word_sensor(sonar.last_word()) == kSonarNoSensor);
  CHECK(word_cm(sonar.last_word()) == kSonarNoReading);
}

TEST_CASE("the reading counter wraps at 16 and the sensor index follows the ping") {
  SonarScheduler sonar(6, 30000, 20);
  uint32_t t = 0;
  for (int i = 0; i < 20; ++i, t += 30000) {
    const uint8_t s = sonar.service(t);
    REQUIRE(s == i % 6);
    sonar.triggered(s, t);
    sonar.on_edge(1, t + 800);
    sonar.on_edge(0, t + 800 + 1160);  // 20 cm
    sonar.service(t + 5000);
    CHECK(word_sensor(sonar.last_word()) == i % 6);
    CHECK(word_counter(sonar.last_word()) == (i + 1) % 16);
    CHECK(word_cm(sonar.last_word()) == 20);
  }
}

TEST_CASE("a sonar order: nibbles low first, 0xF ends it; empty, unknown or after-the-end refused") {
  uint8_t order[kSonarOrderSlots];
  const uint8_t forward[4] = {0x10, 0x50, 0xFF, 0xFF};  // 0, 1, 0, 5
  REQUIRE(decode_sonar_order(forward, 6, order) == 4);
  CHECK(order[0] == 0);
  CHECK(order[1] == 1);
  CHECK(order[2] == 0);
  CHECK(order[3] == 5);
  const uint8_t full[4] = {0x10, 0x32, 0x54, 0x10};
  CHECK(decode_sonar_order(full, 6, order) == 8);
  const uint8_t empty[4] = {0xFF, 0xFF, 0xFF, 0xFF};
  CHECK(decode_sonar_order(empty, 6, order) == 0);
  const uint8_t unknown[4] = {0x60, 0xFF, 0xFF, 0xFF};  // sensor 6 of 0-5
  CHECK(decode_sonar_order(unknown, 6, order) == 0);
  const uint8_t gap[4] = {0xF0, 0xF1, 0xFF, 0xFF};  // 0, end, 1
  CHECK(decode_sonar_order(gap, 6, order) == 0);
  const uint8_t three_sensors[4] = {0x32, 0xFF, 0xFF, 0xFF};
  CHECK(decode_sonar_order(three_sensors, 3, order) == 0);
}

TEST_CASE("the scheduler pings in the order set, from its start, after the ping under way") {
  SonarScheduler sonar(6, 30000, 20);
  uint32_t now = 0;
  std::vector<uint8_t> pinged;
  const uint8_t order[4] = {2, 3, 2, 1};
  for (int i = 0; i < 10; ++i, now += 30000) {
    const uint8_t due = sonar.service(now);
    REQUIRE(due != kSonarIdle);
    sonar.triggered(due, now);
    pinged.push_back(due);
    if (i == 1) sonar.set_order(order, 4);  // sensor 1's ping is under way
    sonar.service(now + 2000);              // no rise: times out as no echo
  }
  const std::vector<uint8_t> want = {0, 1, 2, 3, 2, 1, 2, 3, 2, 1};
  CHECK(pinged == want);
  CHECK(sonar.order_length() == 4);
  const uint8_t unknown[2] = {0, 6};
  sonar.set_order(unknown, 2);  // refused: the order stays
  CHECK(sonar.order_length() == 4);
}

TEST_CASE("the same order sent again goes on where it is") {
  SonarScheduler sonar(6, 30000, 20);
  const uint8_t order[4] = {0, 1, 0, 5};
  sonar.set_order(order, 4);
  uint32_t now = 0;
  std::vector<uint8_t> pinged;
  for (int i = 0; i < 6; ++i, now += 30000) {
    const uint8_t due = sonar.service(now);
    REQUIRE(due != kSonarIdle);
    sonar.triggered(due, now);
    pinged.push_back(due);
    if (i == 2) sonar.set_order(order, 4);  // the host's repeat
    sonar.service(now + 2000);
  }
  const std::vector<uint8_t> want = {0, 1, 0, 5, 0, 1};
  CHECK(pinged == want);
}
