// The paper's raw packet protocol: packet assembly with gap and mode resync, guarded motion, replies.
#include "raw_link.h"

#include "maestro.h"
#include "protocol.h"

namespace kiwi {

bool RawPacketParser::push(uint8_t byte, uint32_t now_us, uint8_t packet[kRawPacketBytes]) {
  const bool silence = static_cast<uint32_t>(now_us - last_us_) > kRawGapUs;
  last_us_ = now_us;
  if (silence) {
    clean_ = false;
    if (count_ > 0) {
      count_ = 0;
      ++stats_.gaps;
    }
  }
  if (count_ == 0 && (byte < 1 || byte > 3)) {
    ++stats_.bad_modes;
    clean_ = false;
    return false;
  }
  buf_[count_++] = byte;
  if (count_ < kRawPacketBytes) return false;
  count_ = 0;
  for (uint8_t i = 1; i < kRawPacketBytes; ++i) {
    if (buf_[i] > kMaxTarget) {
      ++stats_.bad_targets;
      clean_ = false;
      return false;
    }
  }
  for (uint8_t i = 0; i < kRawPacketBytes; ++i) packet[i] = buf_[i];
  ++stats_.packets_ok;
  back_to_back_ = clean_;
  clean_ = true;
  return true;
}

void RawLink::send_reply() {
  if (hal_.link_tx_room() < kRawReplyBytes) {
    ++parser_.stats().tx_skipped;
    return;
  }
  uint8_t r[kRawReplyBytes];
  r[0] = reply_mode_;
  {
    HalLock lock(hal_);
    for (uint8_t i = 0; i < KIWI_SONAR_COUNT; ++i) {
      const uint16_t cm = io_.sonar().distance_cm(i);
      proto::put_u16(r + 1 + 2 * i, cm == kSonarNoEcho ? 0xFFFF : cm);
    }
  }
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) {
    proto::put_u16(r + 1 + 2 * KIWI_SONAR_COUNT + 2 * i, static_cast<uint16_t>(io_.velocity(i)));
  }
  hal_.link_write(r, kRawReplyBytes);
}

// The slew limit applies after the safety stop: once it has put the targets back to neutral,
// motion starts again from there one step at a time.
void RawLink::move(const uint8_t requested[KIWI_WHEEL_COUNT]) {
  const uint8_t* current = io_.targets();
  uint8_t next[KIWI_WHEEL_COUNT];
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) next[i] = raw_slew_limit(current[i], requested[i]);
  io_.set_targets(next);
}

void RawLink::service(uint32_t now_us) {
  uint8_t packet[kRawPacketBytes];
  for (uint8_t n = 0; n < 32; ++n) {
    const int16_t b = hal_.link_read();
    if (b < 0) break;
    if (!parser_.push(static_cast<uint8_t>(b), now_us, packet)) continue;
    if (confirm_.admit(packet, parser_.back_to_back())) move(packet + 1);
    if (packet[0] == 1 || packet[0] == 3) {
      want_reply_ = true;
      reply_mode_ = packet[0];
    }
  }
  if (want_reply_) {
    send_reply();
    want_reply_ = false;
  }
}

}  // namespace kiwi
