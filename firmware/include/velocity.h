// Wheel speed estimate in counts per second over a sliding window of periodic count samples.
#pragma once
#include <stdint.h>

#include "kiwi_config.h"

namespace kiwi {

class VelocityEstimator {
 public:
  VelocityEstimator() : head_(0), filled_(0) {
    for (uint8_t i = 0; i < KIWI_VELOCITY_WINDOW; ++i) samples_[i] = 0;
  }

  // Called every KIWI_VELOCITY_SAMPLE_MS with the cumulative count.
  void sample(int32_t count) {
    samples_[head_] = count;
    head_ = static_cast<uint8_t>((head_ + 1) % KIWI_VELOCITY_WINDOW);
    if (filled_ < KIWI_VELOCITY_WINDOW) ++filled_;
  }

  // Mean speed over the window (counts/s); 0 until two samples exist.
  int16_t counts_per_s() const {
    if (filled_ < 2) return 0;
    const uint8_t newest = static_cast<uint8_t>((head_ + KIWI_VELOCITY_WINDOW - 1) % KIWI_VELOCITY_WINDOW);
    const uint8_t oldest = filled_ < KIWI_VELOCITY_WINDOW ? 0 : head_;
    const int32_t span_ms = static_cast<int32_t>(filled_ - 1) * KIWI_VELOCITY_SAMPLE_MS;
    const int32_t v = (samples_[newest] - samples_[oldest]) * 1000L / span_ms;
    if (v > 32767) return 32767;
    if (v < -32767) return -32767;
    return static_cast<int16_t>(v);
  }

 private:
  int32_t samples_[KIWI_VELOCITY_WINDOW];
  uint8_t head_;
  uint8_t filled_;
};

}  // namespace kiwi
