// PING))) scheduling, echo timing and distance conversion.
#include "sonar.h"

namespace kiwi {

// The datasheet asks for 200 us between the end of an echo and the next trigger.
static const uint32_t kRecoveryUs = 200;
// An echo still high this long after its rise is a missing fall: treat as no echo.
static const uint32_t kFallMarginUs = 1000;

uint16_t sonar_echo_to_cm(uint32_t width_us, int8_t temperature_c) {
  if (width_us >= KIWI_SONAR_NO_ECHO_US) return kSonarNoEcho;
  // c = 331.5 + 0.6 T m/s, in dm/s to stay integral; round trip halves the path.
  const uint32_t c_dm_per_s = static_cast<uint32_t>(3315 + 6 * static_cast<int32_t>(temperature_c));
  const uint32_t cm = (width_us * c_dm_per_s + 100000UL) / 200000UL;
  if (cm > KIWI_SONAR_MAX_CM) return kSonarNoEcho;
  if (cm < KIWI_SONAR_MIN_CM) return KIWI_SONAR_MIN_CM;
  return static_cast<uint16_t>(cm);
}

uint8_t decode_sonar_order(const uint8_t* payload, uint8_t sensors, uint8_t out[kSonarOrderSlots]) {
  uint8_t n = 0;
  bool ended = false;
  for (uint8_t i = 0; i < kSonarOrderSlots; ++i) {
    const uint8_t slot = static_cast<uint8_t>((payload[i / 2] >> (4 * (i % 2))) & 0x0F);
    if (slot == kSonarOrderEnd) {
      ended = true;
    } else if (ended || slot >= sensors) {
      return 0;
    } else {
      out[n++] = slot;
    }
  }
  return n;
}

SonarScheduler::SonarScheduler(uint8_t sensors, uint32_t spacing_us, int8_t temperature_c)
    : sensors_(sensors > KIWI_SONAR_COUNT ? KIWI_SONAR_COUNT : sensors),
      spacing_us_(spacing_us),
      temperature_c_(temperature_c),
      state_(kIdle),
      rise_us_(0),
      fall_us_(0),
      sensor_(0),
      order_length_(0),
      slot_(0),
      started_once_(false),
      trigger_us_(0),
      earliest_next_us_(0),
      counter_(0),
      last_word_(static_cast<uint16_t>(kSonarNoSensor << 9)),
      no_echo_(0) {
  for (uint8_t i = 0; i < KIWI_SONAR_COUNT; ++i) distance_[i] = kSonarNoReading;
  for (uint8_t i = 0; i < sensors_ && i < kSonarOrderSlots; ++i) order_[order_length_++] = i;
}

void SonarScheduler::set_order(const uint8_t* order, uint8_t n) {
  if (n == 0 || n > kSonarOrderSlots) return;
  bool same = n == order_length_;
  for (uint8_t i = 0; i < n; ++i) {
    if (order[i] >= sensors_) return;
    same = same && order[i] == order_[i];
  }
  // The host repeats its order in case a frame was lost: the same order goes on where it is.
  if (same) return;
  for (uint8_t i = 0; i < n; ++i) order_[i] = order[i];
  order_length_ = n;
  slot_ = 0;
}

void SonarScheduler::finish(uint16_t cm) {
  distance_[sensor_] = cm;
  if (cm == kSonarNoEcho) ++no_echo_;
  counter_ = static_cast<uint8_t>((counter_ + 1) & 0x0F);
  last_word_ = static_cast<uint16_t>((cm & 0x1FF) | (static_cast<uint16_t>(sensor_) << 9) |
                                     (static_cast<uint16_t>(counter_) << 12));
  state_ = kIdle;
}

uint8_t SonarScheduler::service(uint32_t now_us) {
  if (sensors_ == 0) return kSonarIdle;
  switch (state_) {
    // Elapsed times are signed: the ISR may stamp an edge after the main loop sampled now_us
    // (later in the same pass), and that edge must not read as a 71-minute-old timeout.
    case kWaitRise:
      if (static_cast<int32_t>(now_us - trigger_us_) >= static_cast<int32_t>(KIWI_SONAR_RISE_TIMEOUT_US)) {
        finish(kSonarNoEcho);
        earliest_next_us_ = now_us + kRecoveryUs;
      }
      break;
    case kWaitFall:
      if (static_cast<int32_t>(now_us - rise_us_) >= static_cast<int32_t>(KIWI_SONAR_NO_ECHO_US + kFallMarginUs)) {
        finish(kSonarNoEcho);
        earliest_next_us_ = now_us + kRecoveryUs;
      }
      break;
    case kDone:
      finish(sonar_echo_to_cm(fall_us_ - rise_us_, temperature_c_));
      earliest_next_us_ = fall_us_ + kRecoveryUs;
      break;
    default:
      break;
  }
  if (state_ != kIdle) return kSonarIdle;
  if (started_once_ && static_cast<uint32_t>(now_us - trigger_us_) < spacing_us_) return kSonarIdle;
  if (started_once_ && static_cast<int32_t>(now_us - earliest_next_us_) < 0) return kSonarIdle;
  return order_[slot_];
}

void SonarScheduler::triggered(uint8_t sensor, uint32_t now_us) {
  sensor_ = sensor;
  slot_ = static_cast<uint8_t>((slot_ + 1) % order_length_);
  trigger_us_ = now_us;
  started_once_ = true;
  state_ = kWaitRise;
}

void SonarScheduler::on_edge(uint8_t level, uint32_t now_us) {
  if (state_ == kWaitRise && level) {
    rise_us_ = now_us;
    state_ = kWaitFall;
  } else if (state_ == kWaitFall && !level) {
    fall_us_ = now_us;
    state_ = kDone;
  }
}

}  // namespace kiwi
