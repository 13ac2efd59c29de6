// libFuzzer target: the frame parser on both directions; accepted frames re-encode to their bytes, every byte is accounted for.
//
// Input: byte 0 bit 0 picks the direction (0 downlink, 1 uplink); the rest is the byte stream.
// The other way round too: the stream's first byte read as a header (type, seq) and the bytes
// after it as a payload, a frame valid on the direction encodes and parses back to itself.
#include <stddef.h>
#include <stdint.h>

#include <cstring>

#include "fuzz_check.h"
#include "protocol.h"

using namespace kiwi::proto;

// An accepted frame, parsed again alone by a fresh parser, comes back whole with no junk.
static void check_alone(Direction dir, const uint8_t* bytes, uint8_t n, const Frame& frame) {
  FrameParser again(dir);
  Frame f;
  int seen = 0;
  for (uint8_t i = 0; i < n; ++i) {
    again.push(bytes[i]);
    while (again.take(f)) {
      ++seen;
      FUZZ_REQUIRE(i + 1 == n);
      FUZZ_REQUIRE(f.type == frame.type && f.seq == frame.seq && f.length == frame.length);
      FUZZ_REQUIRE(std::memcmp(f.payload, frame.payload, f.length) == 0);
    }
  }
  FUZZ_REQUIRE(seen == 1);
  FUZZ_REQUIRE(again.counters().junk_bytes == 0 && again.pending() == 0);
}

// Encoder to parser: the frame the stream's first bytes describe, when its type is valid here.
static void check_encoded(Direction dir, const uint8_t* stream, size_t n) {
  if (n < 1) return;
  Frame want;
  want.type = stream[0] >> 4;
  want.seq = stream[0] & 0x0F;
  const int8_t len = payload_length(dir, want.type);
  if (len < 0 || n < 1u + static_cast<size_t>(len)) return;
  want.length = static_cast<uint8_t>(len);
  std::memcpy(want.payload, stream + 1, want.length);
  uint8_t encoded[kMaxFrame];
  const uint8_t size = encode_frame(want.type, want.seq, want.payload, want.length, encoded);
  FUZZ_REQUIRE(size == frame_length(want.type, want.length) && size <= kMaxFrame && encoded[0] == kSync);
  check_alone(dir, encoded, size, want);
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > 8192) return 0;  // 8192 keeps the 16-bit counters from wrapping
  const Direction dir = (data[0] & 1) ? kUplink : kDownlink;
  const uint8_t* stream = data + 1;
  const size_t n = size - 1;
  check_encoded(dir, stream, n);

  FrameParser parser(dir);
  Frame frame;
  size_t accepted_bytes = 0;
  uint16_t frames = 0;
  for (size_t i = 0; i < n; ++i) {
    parser.push(stream[i]);
    FUZZ_REQUIRE(parser.pending() <= kMaxFrame);
    while (parser.take(frame)) {
      ++frames;
      const int8_t len = payload_length(dir, frame.type);
      FUZZ_REQUIRE(len >= 0 && len == frame.length && frame.seq < 16);
      // The bytes still pending follow the frame: a frame inside a longer candidate that failed
      // is found only when that candidate fails, bytes after its end.
      const uint8_t need = frame_length(frame.type, frame.length);
      const size_t end = i + 1 - parser.pending();
      FUZZ_REQUIRE(end >= need);
      const uint8_t* original = stream + end - need;
      uint8_t encoded[kMaxFrame];
      FUZZ_REQUIRE(encode_frame(frame.type, frame.seq, frame.payload, frame.length, encoded) == need);
      FUZZ_REQUIRE(std::memcmp(encoded, original, need) == 0);
      check_alone(dir, original, need, frame);
      accepted_bytes += need;
    }
  }
  const ParserCounters& c = parser.counters();
  FUZZ_REQUIRE(c.frames_ok == frames);
  FUZZ_REQUIRE(accepted_bytes + c.junk_bytes + parser.pending() == n);
  // Every refused candidate gives up exactly its sync byte, which is counted as junk.
  FUZZ_REQUIRE(static_cast<size_t>(c.crc_errors) + c.bad_headers <= c.junk_bytes);
  // A pending remainder is an open candidate: it starts with the sync byte.
  FUZZ_REQUIRE(parser.pending() == 0 || stream[n - parser.pending()] == kSync);
  return 0;
}
