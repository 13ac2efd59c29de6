// Non-blocking PING))) scheduler: one sensor at a time, echo timed from pin-change edges.
#pragma once
#include <stdint.h>

#include "kiwi_config.h"

namespace kiwi {

const uint16_t kSonarNoEcho = 0x1FF;     // distance field value for "no echo"
const uint16_t kSonarNoReading = 0;      // distance field before the first reading
const uint8_t kSonarNoSensor = 7;        // sensor field before the first reading
const uint8_t kSonarIdle = 0xFF;         // active() while no pin is listening
const uint8_t kSonarOrderSlots = 8;      // a SONAR_ORDER names up to this many pings, repeated
const uint8_t kSonarOrderEnd = 0x0F;     // the slot nibble that ends an order

// A SONAR_ORDER payload (docs/protocol.md: eight nibbles, low nibble first, 0xF ends the order)
// into out. Returns the order's length, or 0 when it is refused: empty, a sensor that does not
// exist, or a sensor after the end.
uint8_t decode_sonar_order(const uint8_t* payload, uint8_t sensors, uint8_t out[kSonarOrderSlots]);

// Echo width (us) to centimetres at temperature_c; kSonarNoEcho outside 2-300 cm above,
// clamped to 2 cm below (a too-close object must still read as close).
uint16_t sonar_echo_to_cm(uint32_t width_us, int8_t temperature_c);

class SonarScheduler {
 public:
  SonarScheduler(uint8_t sensors, uint32_t spacing_us, int8_t temperature_c);

  // Main loop, under the interrupt lock. Finishes timed-out or completed pings and returns the
  // sensor whose trigger pulse is due now, or kSonarIdle.
  uint8_t service(uint32_t now_us);

  // After the HAL pulsed the trigger and released the pin as an input.
  void triggered(uint8_t sensor, uint32_t now_us);

  // The sensors to ping, in turn, repeated (n checked by decode_sonar_order). A ping under way
  // finishes; the next is order[0], unless the order is the one already running, which goes on.
  // At boot: every sensor in index order.
  void set_order(const uint8_t* order, uint8_t n);
  uint8_t order_length() const { return order_length_; }
  uint8_t sensors() const { return sensors_; }

  // From the pin-change ISR: the level of the active sensor's pin and the time.
  void on_edge(uint8_t level, uint32_t now_us);

  uint8_t active() const { return state_ == kWaitRise || state_ == kWaitFall ? sensor_ : kSonarIdle; }

  // Telemetry word: bits 0-8 distance cm, 9-11 sensor index, 12-15 reading counter.
  uint16_t last_word() const { return last_word_; }
  uint16_t distance_cm(uint8_t sensor) const { return distance_[sensor]; }
  uint16_t no_echo_count() const { return no_echo_; }

 private:
  enum State { kIdle, kWaitRise, kWaitFall, kDone };
  void finish(uint16_t cm);

  uint8_t sensors_;
  uint32_t spacing_us_;
  int8_t temperature_c_;
  volatile uint8_t state_;
  volatile uint32_t rise_us_;
  volatile uint32_t fall_us_;
  uint8_t sensor_;
  uint8_t order_[kSonarOrderSlots];
  uint8_t order_length_;
  uint8_t slot_;  // the order's next ping
  bool started_once_;
  uint32_t trigger_us_;
  uint32_t earliest_next_us_;
  uint8_t counter_;
  uint16_t last_word_;
  uint16_t no_echo_;
  uint16_t distance_[KIWI_SONAR_COUNT];
};

}  // namespace kiwi
