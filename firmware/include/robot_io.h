// The robot's I/O shared by both link protocols: targets, Maestro, sonars, encoders, safety stop.
#pragma once
#include <stdint.h>

#include "command_watchdog.h"
#include "hal.h"
#include "kiwi_config.h"
#include "quadrature.h"
#include "sonar.h"
#include "velocity.h"

namespace kiwi {

struct EncoderSnapshot {
  int32_t count[KIWI_WHEEL_COUNT];
  uint16_t illegal[KIWI_WHEEL_COUNT];
};

class RobotIo {
 public:
  explicit RobotIo(Hal& hal);

  // Start-up: all motors neutral, sent to the Maestro at once; encoder levels seeded.
  void begin(uint8_t encoder_port_bits);

  // A motion command: targets 0-254 (checked by the caller); feeds the safety stop.
  void set_targets(const uint8_t targets[KIWI_WHEEL_COUNT]);
  void stop();

  // Main loop: safety stop, sonar scheduling, velocity sampling, Maestro refresh.
  void service(uint32_t now_us);

  // From the encoder pin-change ISR: the port bits A1 B1 A2 B2 A3 B3 (bit 0 = A1).
  void on_encoder_pins(uint8_t bits) {
    for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) {
      decoder_[i].update(static_cast<uint8_t>((bits >> (2 * i)) & 1), static_cast<uint8_t>((bits >> (2 * i + 1)) & 1));
    }
  }

  SonarScheduler& sonar() { return sonar_; }
  const SonarScheduler& sonar() const { return sonar_; }
  EncoderSnapshot encoders();
  int16_t velocity(uint8_t wheel) const { return velocity_[wheel].counts_per_s(); }
  bool holding() const { return watchdog_.holding(); }
  uint16_t timeout_stops() const { return watchdog_.timeout_stops(); }
  const uint8_t* targets() const { return targets_; }

 private:
  void send_maestro(uint32_t now_us);

  Hal& hal_;
  CommandWatchdog watchdog_;
  SonarScheduler sonar_;
  QuadratureDecoder decoder_[KIWI_WHEEL_COUNT];
  VelocityEstimator velocity_[KIWI_WHEEL_COUNT];
  uint8_t targets_[KIWI_WHEEL_COUNT];
  bool maestro_dirty_;
  uint32_t last_maestro_us_;
  uint32_t last_velocity_us_;
};

}  // namespace kiwi
