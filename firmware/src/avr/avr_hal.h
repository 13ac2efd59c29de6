// The Mega 2560 implementation of the hardware interface (Arduino core plus registers).
#pragma once
#include <Arduino.h>

#include "hal.h"

namespace kiwi {

class AvrHal : public Hal {
 public:
  void begin();
  uint32_t now_us() override { return micros(); }
  int16_t link_read() override;
  uint8_t link_tx_room() override;
  void link_write(const uint8_t* data, uint8_t n) override;
  uint8_t maestro_tx_room() override;
  void maestro_write(const uint8_t* data, uint8_t n) override;
  void sonar_trigger(uint8_t sensor, uint8_t width_us) override;
  void lock() override;
  void unlock() override;

 private:
  uint8_t saved_sreg_;
  uint8_t depth_ = 0;
};

}  // namespace kiwi
