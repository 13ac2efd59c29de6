// The hardware interface the portable core runs on: time, the two UARTs, sonar pins, a lock.
#pragma once
#include <stdint.h>

namespace kiwi {

class Hal {
 public:
  virtual ~Hal() {}
  virtual uint32_t now_us() = 0;

  // Bluetooth link. read returns -1 when no byte is waiting; writes never block: callers
  // check tx_room first.
  virtual int16_t link_read() = 0;
  virtual uint8_t link_tx_room() = 0;
  virtual void link_write(const uint8_t* data, uint8_t n) = 0;

  virtual uint8_t maestro_tx_room() = 0;
  virtual void maestro_write(const uint8_t* data, uint8_t n) = 0;

  // Drives the sensor's pin high for width_us, low, then leaves it an input listening for the
  // echo (the pin-change ISR then reports edges to the core).
  virtual void sonar_trigger(uint8_t sensor, uint8_t width_us) = 0;

  // Masks the ISRs that share state with the main loop (encoders, sonar edges).
  virtual void lock() = 0;
  virtual void unlock() = 0;
};

class HalLock {
 public:
  explicit HalLock(Hal& hal) : hal_(hal) { hal_.lock(); }
  ~HalLock() { hal_.unlock(); }

 private:
  Hal& hal_;
};

}  // namespace kiwi
