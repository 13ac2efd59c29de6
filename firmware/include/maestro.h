// Mini SSC packets for the Pololu Maestro (0xFF, channel, target 0-254; 127 = neutral).
#pragma once
#include <stdint.h>

#include "kiwi_config.h"

namespace kiwi {

const uint8_t kNeutralTarget = 127;  // paper section II: "the motor stop is defined as 127"
const uint8_t kMaxTarget = 254;      // Mini SSC targets run 0-254 (Pololu Maestro guide)
const uint8_t kMiniSscHeader = 0xFF;
const uint8_t kMaestroPacketBytes = 3 * KIWI_WHEEL_COUNT;

// Fills out with one Mini SSC packet per wheel (channels offset..offset+2); returns the length.
inline uint8_t build_maestro_packets(const uint8_t targets[KIWI_WHEEL_COUNT], uint8_t* out) {
  uint8_t n = 0;
  for (uint8_t ch = 0; ch < KIWI_WHEEL_COUNT; ++ch) {
    out[n++] = kMiniSscHeader;
    out[n++] = static_cast<uint8_t>(KIWI_MAESTRO_CHANNEL_OFFSET + ch);
    out[n++] = targets[ch] > kMaxTarget ? kNeutralTarget : targets[ch];
  }
  return n;
}

}  // namespace kiwi
