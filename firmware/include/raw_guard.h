// What one raw packet may do to the motors: the slew limit away from neutral, the confirm rule.
#pragma once
#include <stdint.h>

#include "kiwi_config.h"
#include "maestro.h"

namespace kiwi {

const uint8_t kRawSlewStep = KIWI_RAW_SLEW_STEP;
static_assert(KIWI_RAW_SLEW_STEP >= 1 && KIWI_RAW_SLEW_STEP <= 127, "KIWI_RAW_SLEW_STEP must be 1-127");

// The target a raw packet asking for `requested` leaves in force after `current`: any value from
// neutral up to `current`'s own side acts at once (a stop or slowing is never delayed); beyond it,
// at most kRawSlewStep further from neutral, on either side. So no single packet, valid or noise,
// takes a wheel more than kRawSlewStep beyond where it already was.
inline uint8_t raw_slew_limit(uint8_t current, uint8_t requested) {
  const int16_t c = static_cast<int16_t>(current) - kNeutralTarget;
  const int16_t r = static_cast<int16_t>(requested) - kNeutralTarget;
  const int16_t hi = static_cast<int16_t>((c > 0 ? c : 0) + kRawSlewStep);
  const int16_t lo = static_cast<int16_t>((c < 0 ? c : 0) - kRawSlewStep);
  const int16_t n = r > hi ? hi : (r < lo ? lo : r);
  return static_cast<uint8_t>(kNeutralTarget + n);
}

// The opt-in confirm rule (KIWI_RAW_CONFIRM): a motion packet acts only when the packet before it
// was a motion packet with the same targets and the parser dropped nothing between the two.
class RawConfirm {
 public:
  explicit RawConfirm(bool enabled) : enabled_(enabled), have_last_(false), last_() {}
  bool enabled() const { return enabled_; }
  // Every whole packet, in order; `back_to_back` from RawPacketParser. True when it may act.
  bool admit(const uint8_t packet[4], bool back_to_back) {
    const bool motion = packet[0] == 2 || packet[0] == 3;
    bool same = have_last_ && back_to_back;
    for (uint8_t i = 0; same && i < KIWI_WHEEL_COUNT; ++i) same = last_[i] == packet[1 + i];
    have_last_ = motion;
    for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) last_[i] = packet[1 + i];
    return motion && (!enabled_ || same);
  }

 private:
  bool enabled_;
  bool have_last_;
  uint8_t last_[KIWI_WHEEL_COUNT];
};

}  // namespace kiwi
