// A scripted hardware layer for the native tests: a fake clock, byte queues and pin records.
#pragma once
#include <stdint.h>

#include <cstddef>
#include <deque>
#include <vector>

#include "hal.h"

struct Trigger {
  uint8_t sensor;
  uint8_t width_us;
  uint32_t at_us;
};

class FakeHal : public kiwi::Hal {
 public:
  uint32_t now = 0;
  std::deque<uint8_t> rx;
  std::vector<uint8_t> link_out;
  std::vector<uint8_t> maestro_out;
  std::vector<Trigger> triggers;
  uint8_t link_room = 63;
  uint8_t maestro_room = 63;
  int lock_depth = 0;

  uint32_t now_us() override { return now; }
  int16_t link_read() override {
    if (rx.empty()) return -1;
    const uint8_t b = rx.front();
    rx.pop_front();
    return b;
  }
  uint8_t link_tx_room() override { return link_room; }
  void link_write(const uint8_t* d, uint8_t n) override { link_out.insert(link_out.end(), d, d + n); }
  uint8_t maestro_tx_room() override { return maestro_room; }
  void maestro_write(const uint8_t* d, uint8_t n) override { maestro_out.insert(maestro_out.end(), d, d + n); }
  void sonar_trigger(uint8_t sensor, uint8_t width_us) override { triggers.push_back(Trigger{sensor, width_us, now}); }
  void lock() override { ++lock_depth; }
  void unlock() override { --lock_depth; }

  void send(const std::vector<uint8_t>& bytes) { rx.insert(rx.end(), bytes.begin(), bytes.end()); }

  // The targets of the last complete Maestro refresh (three Mini SSC packets), or none.
  bool last_targets(uint8_t out[3]) const {
    if (maestro_out.size() < 9) return false;
    const size_t base = maestro_out.size() - 9;
    for (int ch = 0; ch < 3; ++ch) out[ch] = maestro_out[base + 3 * ch + 2];
    return true;
  }
};
