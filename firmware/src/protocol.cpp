// Frame encoder and the resynchronising frame parser of the link protocol.
#include "protocol.h"

#include "crc.h"

namespace kiwi {
namespace proto {

int8_t payload_length(Direction dir, uint8_t type) {
  if (dir == kUplink) {
    switch (type) {
      case kState: return kStatePayload;
      case kIdentify: return kIdentifyPayload;
      case kStats: return kStatsPayload;
      default: return -1;
    }
  }
  switch (type) {
    case kSet:
    case kSetReport: return kSetPayload;
    case kReport:
    case kStop:
    case kIdentify:
    case kStats: return 0;
    case kSetPeriod: return kSetPeriodPayload;
    case kSonarOrder: return kSonarOrderPayload;
    default: return -1;
  }
}

static uint16_t frame_crc(uint8_t type, const uint8_t* covered, uint8_t n) {
  if (crc_length(type) == 1) {
    uint8_t crc = 0;
    for (uint8_t i = 0; i < n; ++i) crc = crc8_update(crc, covered[i]);
    return crc;
  }
  uint16_t crc = 0;
  for (uint8_t i = 0; i < n; ++i) crc = crc16_update(crc, covered[i]);
  return crc;
}

uint8_t encode_frame(uint8_t type, uint8_t seq, const uint8_t* payload, uint8_t len, uint8_t* out) {
  out[0] = kSync;
  out[1] = static_cast<uint8_t>((type << 4) | (seq & 0x0F));
  for (uint8_t i = 0; i < len; ++i) out[2 + i] = payload[i];
  const uint16_t crc = frame_crc(type, out + 1, static_cast<uint8_t>(1 + len));
  uint8_t n = static_cast<uint8_t>(2 + len);
  out[n++] = static_cast<uint8_t>(crc & 0xFF);
  if (crc_length(type) == 2) out[n++] = static_cast<uint8_t>(crc >> 8);
  return n;
}

FrameParser::FrameParser(Direction dir) : dir_(dir), count_(0), counters_() {}

void FrameParser::push(uint8_t byte) {
  if (count_ == kMaxFrame) {  // unreachable while take() runs after every push; stay bounded
    drop(1);
    ++counters_.junk_bytes;
  }
  buf_[count_++] = byte;
}

void FrameParser::drop(uint8_t n) {
  for (uint8_t i = n; i < count_; ++i) buf_[i - n] = buf_[i];
  count_ = static_cast<uint8_t>(count_ - n);
}

bool FrameParser::take(Frame& out) {
  while (count_ > 0) {
    if (buf_[0] != kSync) {
      drop(1);
      ++counters_.junk_bytes;
      continue;
    }
    if (count_ < 2) return false;
    const uint8_t type = buf_[1] >> 4;
    const int8_t len = payload_length(dir_, type);
    if (len < 0) {
      ++counters_.bad_headers;
      drop(1);
      ++counters_.junk_bytes;
      continue;
    }
    const uint8_t need = frame_length(type, static_cast<uint8_t>(len));
    if (count_ < need) return false;
    const uint8_t covered = static_cast<uint8_t>(1 + len);
    const uint16_t crc = frame_crc(type, buf_ + 1, covered);
    uint16_t sent = buf_[1 + covered];
    if (crc_length(type) == 2) sent = static_cast<uint16_t>(sent | (buf_[2 + covered] << 8));
    if (crc != sent) {
      ++counters_.crc_errors;
      drop(1);
      ++counters_.junk_bytes;
      continue;
    }
    out.type = type;
    out.seq = buf_[1] & 0x0F;
    out.length = static_cast<uint8_t>(len);
    for (int8_t i = 0; i < len; ++i) out.payload[i] = buf_[2 + i];
    drop(need);
    ++counters_.frames_ok;
    return true;
  }
  return false;
}

}  // namespace proto
}  // namespace kiwi
