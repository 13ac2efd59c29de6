// What the framed link may do to the motors, written from docs/protocol.md apart from the firmware's code.
//
// The model scans the bytes the link has consumed for frames by the spec (sync, a header
// valid downlink, CRC-16/XMODEM, give up one byte on any failure), applies the commands to
// its own targets and safety stop, and so says what the Maestro must be showing.
#pragma once
#include <stdint.h>

#include <vector>

namespace fuzzmodel {

const uint8_t kSync = 0xA5;
const uint8_t kNeutral = 127;     // docs/protocol.md: the motor stop
const uint8_t kMaxTarget = 254;   // Mini SSC range
// docs/protocol.md: no motion command for 250 ms stops the motors. Restated from the spec, not
// taken from kiwi_config.h, so that a build with another timeout fails the model.
const uint32_t kStopUs = 250000;
const uint8_t kSensors = 6;
const uint8_t kMinPeriodMs = 15;  // a STATE frame's 14 bytes at 9600 baud, rounded up

// Downlink payload length of a type, or -1 (docs/protocol.md, the frame table).
inline int downlink_length(uint8_t type) {
  switch (type) {
    case 0x2: case 0x3: return 3;
    case 0x4: case 0x5: case 0x6: case 0x7: return 0;
    case 0x8: return 1;
    case 0x9: return 4;
    default: return -1;
  }
}

inline uint16_t crc16_xmodem(const uint8_t* p, unsigned n) {
  uint16_t crc = 0;
  for (unsigned i = 0; i < n; ++i) {
    crc = static_cast<uint16_t>(crc ^ (p[i] << 8));
    for (int b = 0; b < 8; ++b) crc = static_cast<uint16_t>(crc & 0x8000 ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

inline bool sonar_order_ok(const uint8_t* p) {
  bool ended = false;
  int n = 0;
  for (int i = 0; i < 8; ++i) {
    const int slot = (p[i / 2] >> (4 * (i % 2))) & 0xF;
    if (slot == 0xF) {
      ended = true;
    } else if (ended || slot >= kSensors) {
      return false;
    } else {
      ++n;
    }
  }
  return n > 0;
}

struct LinkModel {
  std::vector<uint8_t> bytes;  // every byte the link has read, in order
  size_t scan = 0;             // the scan's position in bytes
  uint8_t targets[3] = {kNeutral, kNeutral, kNeutral};
  bool armed = false;
  uint32_t last_feed_us = 0;
  uint8_t ack_seq = 0;
  uint8_t period_ms = 15;  // docs/protocol.md: IDENTIFY's default telemetry period
  bool state_requested = false;  // a REPORT or SET_REPORT in poll mode since the harness cleared it
  unsigned identify_requests = 0;
  unsigned stats_requests = 0;

  // The frames completed within the bytes read so far, applied at now_us.
  void consume(uint32_t now_us) {
    while (scan < bytes.size()) {
      if (bytes[scan] != kSync) { ++scan; continue; }
      if (scan + 2 > bytes.size()) return;
      const uint8_t type = bytes[scan + 1] >> 4;
      const int len = downlink_length(type);
      if (len < 0) { ++scan; continue; }
      const size_t need = 2 + static_cast<size_t>(len) + 2;
      if (scan + need > bytes.size()) return;
      const uint8_t* h = &bytes[scan + 1];
      if (crc16_xmodem(h, 1 + len) != (h[1 + len] | (h[2 + len] << 8))) { ++scan; continue; }
      apply(type, h[0] & 0x0F, h + 1, now_us);
      scan += need;
    }
  }

  void apply(uint8_t type, uint8_t seq, const uint8_t* p, uint32_t now_us) {
    if ((type == 0x2 || type == 0x3) && (p[0] > kMaxTarget || p[1] > kMaxTarget || p[2] > kMaxTarget)) return;
    if (type == 0x8 && p[0] != 0 && p[0] < kMinPeriodMs) return;
    if (type == 0x9 && !sonar_order_ok(p)) return;
    ack_seq = seq;
    if ((type == 0x3 || type == 0x4) && period_ms == 0) state_requested = true;
    if (type == 0x8) period_ms = p[0];
    if (type == 0x2 || type == 0x3) {
      for (int i = 0; i < 3; ++i) targets[i] = p[i];
      armed = true;
      last_feed_us = now_us;
    } else if (type == 0x5) {
      for (int i = 0; i < 3; ++i) targets[i] = kNeutral;
      armed = false;
    } else if (type == 0x6) {
      ++identify_requests;
    } else if (type == 0x7) {
      ++stats_requests;
    }
  }

  // The safety stop, as the loop's I/O pass checks it at now_us.
  void safety(uint32_t now_us) {
    if (armed && static_cast<int32_t>(now_us - last_feed_us) >= static_cast<int32_t>(kStopUs)) {
      for (int i = 0; i < 3; ++i) targets[i] = kNeutral;
      armed = false;
    }
  }
};

}  // namespace fuzzmodel
