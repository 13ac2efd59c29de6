// The default link: framed commands in, MCU-timed telemetry and replies out (docs/protocol.md).
#pragma once
#include <stdint.h>

#include "hal.h"
#include "protocol.h"
#include "robot_io.h"

namespace kiwi {

// STATE flags in the high nibble of the ack byte.
const uint8_t kFlagHolding = 0x10;    // outputs held at neutral (boot, STOP or safety stop)
const uint8_t kFlagLinkError = 0x20;  // a CRC, header or command error since the last STATS
const uint8_t kFlagEncoderError = 0x40;  // an illegal quadrature transition since the last STATS
const uint8_t kFlagTxSkipped = 0x80;  // a telemetry frame found no room since the last STATS

struct LinkStats {
  uint16_t bad_commands;   // valid frame, invalid content (target 255, period out of range)
  uint16_t lost_commands;  // gaps in the command sequence numbers
  uint16_t tx_skipped;     // telemetry frames not sent for lack of TX room
};

// Shortest telemetry period whose STATE frame fits the link's byte time (8N1: 10 bits a byte).
const uint32_t kStateFrameUs = (2UL + proto::kStatePayload + 1UL) * 10UL * 1000000UL / KIWI_LINK_BAUD;
const uint8_t kMinTelemetryPeriodMs = static_cast<uint8_t>((kStateFrameUs + 999UL) / 1000UL);

class FramedLink {
 public:
  FramedLink(Hal& hal, RobotIo& io, uint8_t reset_cause);
  void begin();
  void service(uint32_t now_us);

  uint8_t period_ms() const { return period_ms_; }
  const proto::ParserCounters& parser_counters() const { return parser_.counters(); }
  const LinkStats& stats() const { return stats_; }
  uint8_t pending_bytes() const { return parser_.pending(); }

 private:
  void dispatch(const proto::Frame& frame, uint32_t now_us);
  bool send(uint8_t type, const uint8_t* payload, uint8_t len);
  void send_state(uint32_t now_us);
  uint8_t build_identify(uint8_t* out) const;
  uint8_t build_stats(uint8_t* out);
  uint8_t flags();

  Hal& hal_;
  RobotIo& io_;
  proto::FrameParser parser_;
  LinkStats stats_;
  uint8_t reset_cause_;
  uint8_t period_ms_;
  uint32_t next_tick_us_;
  uint8_t up_seq_;
  uint8_t ack_seq_;
  bool seen_command_;
  bool want_identify_;
  bool want_stats_;
  bool want_state_;
  uint16_t errors_at_stats_;
  uint16_t illegal_at_stats_;
  uint16_t skipped_at_stats_;
};

}  // namespace kiwi
