// 4x quadrature decoding of one encoder, with illegal (two-channel) transitions counted.
#pragma once
#include <stdint.h>

namespace kiwi {

class QuadratureDecoder {
 public:
  QuadratureDecoder() : state_(0), count_(0), illegal_(0) {}

  // Seeds the last seen channel levels without counting (call once at start-up).
  void reset(uint8_t a, uint8_t b) { state_ = static_cast<uint8_t>((a ? 1 : 0) | (b ? 2 : 0)); }

  // Called on every change of either channel (from the pin-change ISR).
  void update(uint8_t a, uint8_t b) {
    const uint8_t next = static_cast<uint8_t>((a ? 1 : 0) | (b ? 2 : 0));
    const int8_t step = kStep[(state_ << 2) | next];
    if (step == kIllegal) {
      ++illegal_;
    } else {
      count_ += step;
    }
    state_ = next;
  }

  int32_t count() const { return count_; }
  uint16_t illegal() const { return illegal_; }

 private:
  static const int8_t kIllegal = 2;
  // Index = previous state << 2 | new state, state = B << 1 | A. The Gray order 0 -> 1 -> 3 -> 2
  // (A leads B) counts up; both channels changing at once cannot be decoded and is counted.
  static const int8_t kStep[16];
  uint8_t state_;
  int32_t count_;
  uint16_t illegal_;
};

}  // namespace kiwi
