// The paper's raw 4-byte packet protocol (Mode, Speed1, Speed2, Speed3), no framing.
#pragma once
#include <stdint.h>

#include "hal.h"
#include "kiwi_config.h"
#include "raw_guard.h"
#include "robot_io.h"

namespace kiwi {

const uint8_t kRawPacketBytes = 4;
// Reply to modes 1 and 3: mode, six sonar distances (u16 cm, 0 = none yet, 0xFFFF = no echo),
// three wheel speeds (i16 encoder counts per second), little-endian.
const uint8_t kRawReplyBytes = 1 + 2 * KIWI_SONAR_COUNT + 2 * KIWI_WHEEL_COUNT;
// A silence longer than this inside a packet drops the partial packet: bytes of one packet
// arrive back to back, so a gap means a lost byte (4 byte times at the link baud).
const uint32_t kRawGapUs = 4UL * 10UL * 1000000UL / KIWI_LINK_BAUD;

struct RawStats {
  uint16_t packets_ok;
  uint16_t bad_modes;     // bytes dropped where a mode (1-3) was expected
  uint16_t bad_targets;   // packets dropped for a target of 255
  uint16_t gaps;          // partial packets dropped after a silence
  uint16_t tx_skipped;    // replies dropped for lack of TX room
};

class RawPacketParser {
 public:
  RawPacketParser() : count_(0), last_us_(0), clean_(false), back_to_back_(false), stats_() {}
  // Returns true when buf holds a whole valid packet.
  bool push(uint8_t byte, uint32_t now_us, uint8_t packet[kRawPacketBytes]);
  // Of the packet push() just returned: it followed the previous packet with no byte dropped
  // and no silence longer than kRawGapUs between them.
  bool back_to_back() const { return back_to_back_; }
  const RawStats& stats() const { return stats_; }
  RawStats& stats() { return stats_; }

 private:
  uint8_t buf_[kRawPacketBytes];
  uint8_t count_;
  uint32_t last_us_;
  bool clean_;  // nothing dropped since the last packet
  bool back_to_back_;
  RawStats stats_;
};

class RawLink {
 public:
  RawLink(Hal& hal, RobotIo& io, bool confirm = KIWI_RAW_CONFIRM)
      : hal_(hal), io_(io), confirm_(confirm), want_reply_(false), reply_mode_(0) {}
  void begin() {}
  void service(uint32_t now_us);
  const RawStats& stats() const { return parser_.stats(); }

 private:
  void send_reply();
  void move(const uint8_t requested[KIWI_WHEEL_COUNT]);
  Hal& hal_;
  RobotIo& io_;
  RawPacketParser parser_;
  RawConfirm confirm_;
  bool want_reply_;
  uint8_t reply_mode_;
};

}  // namespace kiwi
