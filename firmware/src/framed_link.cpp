// Command dispatch, telemetry timing and replies of the framed link protocol.
#include "framed_link.h"

#include "maestro.h"

namespace kiwi {

using namespace proto;

// At most this many received bytes per loop pass, so one pass stays short.
static const uint8_t kMaxBytesPerPass = 32;

FramedLink::FramedLink(Hal& hal, RobotIo& io, uint8_t reset_cause)
    : hal_(hal),
      io_(io),
      parser_(kDownlink),
      stats_(),
      reset_cause_(reset_cause),
      period_ms_(KIWI_TELEMETRY_PERIOD_MS),
      next_tick_us_(0),
      up_seq_(0),
      ack_seq_(0),
      seen_command_(false),
      want_identify_(false),
      want_stats_(false),
      want_state_(false),
      errors_at_stats_(0),
      illegal_at_stats_(0),
      skipped_at_stats_(0) {}

void FramedLink::begin() { next_tick_us_ = hal_.now_us() + static_cast<uint32_t>(period_ms_) * 1000UL; }

static uint16_t error_total(const ParserCounters& c, const LinkStats& s) {
  return static_cast<uint16_t>(c.crc_errors + c.bad_headers + s.bad_commands);
}

uint8_t FramedLink::flags() {
  uint8_t f = 0;
  if (io_.holding()) f |= kFlagHolding;
  if (error_total(parser_.counters(), stats_) != errors_at_stats_) f |= kFlagLinkError;
  const EncoderSnapshot snap = io_.encoders();
  uint16_t illegal = 0;
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) illegal = static_cast<uint16_t>(illegal + snap.illegal[i]);
  if (illegal != illegal_at_stats_) f |= kFlagEncoderError;
  if (stats_.tx_skipped != skipped_at_stats_) f |= kFlagTxSkipped;
  return f;
}

bool FramedLink::send(uint8_t type, const uint8_t* payload, uint8_t len) {
  const uint8_t need = frame_length(type, len);
  if (hal_.link_tx_room() < need) return false;
  uint8_t frame[kMaxFrame];
  encode_frame(type, up_seq_, payload, len, frame);
  up_seq_ = static_cast<uint8_t>((up_seq_ + 1) & 0x0F);
  hal_.link_write(frame, need);
  return true;
}

void FramedLink::send_state(uint32_t now_us) {
  uint8_t p[kStatePayload];
  const EncoderSnapshot snap = io_.encoders();
  put_u16(p, static_cast<uint16_t>(now_us >> 6));
  p[2] = static_cast<uint8_t>(flags() | (ack_seq_ & 0x0F));
  for (uint8_t i = 0; i < KIWI_WHEEL_COUNT; ++i) put_u16(p + 3 + 2 * i, static_cast<uint16_t>(snap.count[i]));
  uint16_t sonar_word;
  {
    HalLock lock(hal_);
    sonar_word = io_.sonar().last_word();
  }
  put_u16(p + 9, sonar_word);
  if (!send(kState, p, kStatePayload)) ++stats_.tx_skipped;
}

uint8_t FramedLink::build_identify(uint8_t* p) const {
  static const uint16_t sonar_deg[KIWI_SONAR_COUNT] = KIWI_SONAR_ANGLES_DEG;
  static const uint16_t wheel_deg[KIWI_WHEEL_COUNT] = KIWI_WHEEL_ANGLES_DEG;
  const uint32_t build = KIWI_BUILD_ID;
  p[0] = KIWI_FIRMWARE_VERSION_MAJOR;
  p[1] = KIWI_FIRMWARE_VERSION_MINOR;
  p[2] = KIWI_FIRMWARE_VERSION_PATCH;
  p[3] = kProtocolVersion;
  for (uint8_t i = 0; i < 4; ++i) p[4 + i] = static_cast<uint8_t>(build >> (8 * i));
  p[8] = period_ms_;
  put_u16(p + 9, KIWI_COMMAND_TIMEOUT_MS);
  put_u16(p + 11, static_cast<uint16_t>(KIWI_LINK_BAUD / 100UL));
  p[13] = KIWI_SONAR_COUNT;
  for (uint8_t i = 0; i < 6; ++i) p[14 + i] = i < KIWI_SONAR_COUNT ? static_cast<uint8_t>(sonar_deg[i] / 2) : 0xFF;
  p[20] = KIWI_WHEEL_COUNT;
  for (uint8_t i = 0; i < 3; ++i) p[21 + i] = i < KIWI_WHEEL_COUNT ? static_cast<uint8_t>(wheel_deg[i] / 2) : 0xFF;
  p[24] = reset_cause_;
  p[25] = KIWI_SONAR_SPACING_MS;
  p[26] = KIWI_SONAR_TRIGGER_US;
  return kIdentifyPayload;
}

uint8_t FramedLink::build_stats(uint8_t* p) {
  const ParserCounters& c = parser_.counters();
  const EncoderSnapshot snap = io_.encoders();
  uint16_t no_echo;
  {
    HalLock lock(hal_);
    no_echo = io_.sonar().no_echo_count();
  }
  const uint16_t values[12] = {c.frames_ok,          c.crc_errors,          c.bad_headers,    c.junk_bytes,
                               stats_.bad_commands,  stats_.lost_commands,  io_.timeout_stops(), snap.illegal[0],
                               snap.illegal[1],      snap.illegal[2],       no_echo,          stats_.tx_skipped};
  for (uint8_t i = 0; i < 12; ++i) put_u16(p + 2 * i, values[i]);
  errors_at_stats_ = error_total(c, stats_);
  illegal_at_stats_ = static_cast<uint16_t>(snap.illegal[0] + snap.illegal[1] + snap.illegal[2]);
  skipped_at_stats_ = stats_.tx_skipped;
  return kStatsPayload;
}

void FramedLink::dispatch(const Frame& f, uint32_t now_us) {
  if (f.type == kSet || f.type == kSetReport) {
    for (uint8_t i = 0; i < kSetPayload; ++i) {
      if (f.payload[i] > kMaxTarget) {
        ++stats_.bad_commands;
        return;
      }
    }
  }
  if (f.type == kSetPeriod && f.payload[0] != 0 && f.payload[0] < kMinTelemetryPeriodMs) {
    ++stats_.bad_commands;
    return;
  }
  uint8_t order[kSonarOrderSlots];
  uint8_t order_length = 0;
  if (f.type == kSonarOrder) {
    order_length = decode_sonar_order(f.payload, io_.sonar().sensors(), order);
    if (order_length == 0) {
      ++stats_.bad_commands;
      return;
    }
  }
  if (seen_command_) {
    const uint8_t gap = static_cast<uint8_t>((f.seq - ack_seq_ - 1) & 0x0F);
    stats_.lost_commands = static_cast<uint16_t>(stats_.lost_commands + gap);
  }
  seen_command_ = true;
  ack_seq_ = f.seq;

  switch (f.type) {
    case kSet: io_.set_targets(f.payload); break;
    case kSetReport:
      io_.set_targets(f.payload);
      if (period_ms_ == 0) want_state_ = true;
      break;
    case kReport:
      if (period_ms_ == 0) want_state_ = true;
      break;
    case kStop: io_.stop(); break;
    case kIdentify: want_identify_ = true; break;
    case kStats: want_stats_ = true; break;
    case kSetPeriod:
      period_ms_ = f.payload[0];
      next_tick_us_ = now_us + static_cast<uint32_t>(period_ms_) * 1000UL;
      break;
    case kSonarOrder: io_.sonar().set_order(order, order_length); break;
    default: break;
  }
}

void FramedLink::service(uint32_t now_us) {
  Frame frame;
  for (uint8_t n = 0; n < kMaxBytesPerPass; ++n) {
    const int16_t b = hal_.link_read();
    if (b < 0) break;
    parser_.push(static_cast<uint8_t>(b));
    while (parser_.take(frame)) dispatch(frame, now_us);
  }

  if (period_ms_ != 0 && static_cast<int32_t>(now_us - next_tick_us_) >= 0) {
    send_state(now_us);
    const uint32_t period_us = static_cast<uint32_t>(period_ms_) * 1000UL;
    next_tick_us_ += period_us;
    if (static_cast<int32_t>(now_us - next_tick_us_) >= 0) next_tick_us_ = now_us + period_us;
  }
  if (want_state_) {
    send_state(now_us);
    want_state_ = false;
  }
  uint8_t payload[kMaxPayload];
  if (want_identify_ && hal_.link_tx_room() >= frame_length(kIdentify, kIdentifyPayload)) {
    send(kIdentify, payload, build_identify(payload));
    want_identify_ = false;
  }
  if (want_stats_ && hal_.link_tx_room() >= frame_length(kStats, kStatsPayload)) {
    send(kStats, payload, build_stats(payload));
    want_stats_ = false;
  }
}

}  // namespace kiwi
