// Targets, safety stop, Maestro refresh, sonar scheduling and encoder reads for both protocols.
#include "robot_io.h"

#include "maestro.h"

namespace kiwi {

RobotIo::RobotIo(Hal& hal)
    : hal_(hal),
      watchdog_(static_cast<uint32_t>(KIWI_COMMAND_TIMEOUT_MS) * 1000UL),
      sonar_(KIWI_SONAR_COUNT, static_cast<uint32_t>(KIWI_SONAR_SPACING_MS) * 1000UL, KIWI_SONAR_TEMPERATURE_C),
      maestro_dirty_(true),
      last_maestro_us_(0),
      last_velocity_us_(0) {
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) targets_[i] = kNeutralTarget;
}

void RobotIo::begin(uint8_t encoder_port_bits) {
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) {
    decoder_[i].reset(static_cast<uint8_t>((encoder_port_bits >> (2 * i)) & 1),
                      static_cast<uint8_t>((encoder_port_bits >> (2 * i + 1)) & 1));
  }
  const uint32_t now = hal_.now_us();
  last_velocity_us_ = now;
  maestro_dirty_ = true;
  send_maestro(now);
}

void RobotIo::set_targets(const uint8_t targets[KIWI_WHEEL_COUNT]) {
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) targets_[i] = targets[i];
  watchdog_.feed(hal_.now_us());
  maestro_dirty_ = true;
}

void RobotIo::stop() {
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) targets_[i] = kNeutralTarget;
  watchdog_.stop();
  maestro_dirty_ = true;
}

EncoderSnapshot RobotIo::encoders() {
  EncoderSnapshot snap;
  HalLock lock(hal_);
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) {
    snap.count[i] = decoder_[i].count();
    snap.illegal[i] = decoder_[i].illegal();
  }
  return snap;
}

void RobotIo::send_maestro(uint32_t now_us) {
  if (hal_.maestro_tx_room() < kMaestroPacketBytes) return;  // try again next loop, never block
  uint8_t packet[kMaestroPacketBytes];
  const uint8_t n = build_maestro_packets(targets_, packet);
  hal_.maestro_write(packet, n);
  maestro_dirty_ = false;
  last_maestro_us_ = now_us;
}

void RobotIo::service(uint32_t now_us) {
  if (watchdog_.expired(now_us)) {
    for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) targets_[i] = kNeutralTarget;
    maestro_dirty_ = true;
  }
  if (maestro_dirty_ ||
      static_cast<uint32_t>(now_us - last_maestro_us_) >= static_cast<uint32_t>(KIWI_MAESTRO_REFRESH_MS) * 1000UL) {
    send_maestro(now_us);
  }

  uint8_t due;
  {
    HalLock lock(hal_);
    due = sonar_.service(now_us);
  }
  if (due != kSonarIdle) {
    hal_.sonar_trigger(due, KIWI_SONAR_TRIGGER_US);
    HalLock lock(hal_);
    sonar_.triggered(due, hal_.now_us());
  }

  const uint32_t sample_us = static_cast<uint32_t>(KIWI_VELOCITY_SAMPLE_MS) * 1000UL;
  if (static_cast<uint32_t>(now_us - last_velocity_us_) >= sample_us) {
    last_velocity_us_ += sample_us;
    if (static_cast<uint32_t>(now_us - last_velocity_us_) >= sample_us) last_velocity_us_ = now_us;
    const EncoderSnapshot snap = encoders();
    for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) velocity_[i].sample(snap.count[i]);
  }
}

}  // namespace kiwi
