// The framed link protocol (docs/protocol.md): frame types, lengths, encoder and resyncing parser.
#pragma once
#include <stdint.h>

namespace kiwi {
namespace proto {

const uint8_t kSync = 0xA5;  // type nibble 0xA is unused: the sync is never a valid header
const uint8_t kProtocolVersion = 2;  // 2: SONAR_ORDER

// Header byte = (type << 4) | (sequence & 0x0F).
enum Type {
  kState = 0x1,      // up: periodic MCU-timestamped telemetry
  kSet = 0x2,        // down: paper mode 2, set the three targets, no reply
  kSetReport = 0x3,  // down: paper mode 3, set the targets and report
  kReport = 0x4,     // down: paper mode 1, report, change nothing
  kStop = 0x5,       // down: all motors to neutral until the next set
  kIdentify = 0x6,   // down: request; up: the identify reply
  kStats = 0x7,      // down: request; up: the counters
  kSetPeriod = 0x8,  // down: telemetry period in ms, 0 = streaming off (poll mode)
  kSonarOrder = 0x9,  // down: the sensors to ping, in turn
};

enum Direction { kDownlink, kUplink };  // host -> MCU, MCU -> host

const uint8_t kStatePayload = 11;
const uint8_t kSetPayload = 3;
const uint8_t kSetPeriodPayload = 1;
const uint8_t kSonarOrderPayload = 4;
const uint8_t kIdentifyPayload = 27;
const uint8_t kStatsPayload = 24;
const uint8_t kMaxPayload = 27;
const uint8_t kMaxFrame = 2 + kMaxPayload + 2;

// Payload length of a type on a direction, or -1 when the type is not valid there.
int8_t payload_length(Direction dir, uint8_t type);

// The periodic STATE frame carries CRC-8 (it must fit 14 bytes per 15 ms at 9600 baud); every
// other frame carries CRC-16/XMODEM.
inline uint8_t crc_length(uint8_t type) { return type == kState ? 1 : 2; }

inline uint8_t frame_length(uint8_t type, uint8_t payload_len) {
  return static_cast<uint8_t>(2 + payload_len + crc_length(type));
}

// Writes the whole frame into out (room for kMaxFrame) and returns its length.
uint8_t encode_frame(uint8_t type, uint8_t seq, const uint8_t* payload, uint8_t len, uint8_t* out);

struct Frame {
  uint8_t type;
  uint8_t seq;
  uint8_t length;
  uint8_t payload[kMaxPayload];
};

// Counters wrap modulo 2^16: the host takes differences, as with the encoder counts.
struct ParserCounters {
  uint16_t frames_ok;
  uint16_t crc_errors;
  uint16_t bad_headers;  // a sync followed by a type not valid on this direction
  uint16_t junk_bytes;   // bytes discarded outside accepted frames
};

// Streaming parser: push bytes, then take frames. After a lost, inserted or corrupted byte it
// re-scans the bytes it had buffered, so it is back in step by the next whole frame.
class FrameParser {
 public:
  explicit FrameParser(Direction dir);
  void push(uint8_t byte);
  bool take(Frame& out);
  const ParserCounters& counters() const { return counters_; }
  uint8_t pending() const { return count_; }

 private:
  void drop(uint8_t n);
  Direction dir_;
  uint8_t buf_[kMaxFrame];
  uint8_t count_;
  ParserCounters counters_;
};

inline void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFF);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline uint16_t get_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}

}  // namespace proto
}  // namespace kiwi
