// C interface to the firmware's FrameParser, loaded by tests/codec_shim.py (ctypes) for the differential check.
#include <stddef.h>
#include <stdint.h>

#include <new>

#include "protocol.h"

using namespace kiwi::proto;

// One frame as the shim hands it out: type, seq, length, then kMaxPayload payload bytes.
static const size_t kRecordBytes = 3 + kMaxPayload;

extern "C" {

size_t kiwi_shim_record_bytes() { return kRecordBytes; }

void* kiwi_parser_new(int uplink) { return new (std::nothrow) FrameParser(uplink ? kUplink : kDownlink); }

void kiwi_parser_free(void* parser) { delete static_cast<FrameParser*>(parser); }

// Pushes n bytes, taking frames after every byte as the firmware's loop does, and writes up to
// cap frame records to out. Returns the number of frames, or -1 when more than cap came out.
int kiwi_parser_feed(void* handle, const uint8_t* data, size_t n, uint8_t* out, int cap) {
  FrameParser& parser = *static_cast<FrameParser*>(handle);
  Frame frame;
  int count = 0;
  for (size_t i = 0; i < n; ++i) {
    parser.push(data[i]);
    while (parser.take(frame)) {
      if (count == cap) return -1;
      uint8_t* r = out + kRecordBytes * static_cast<size_t>(count++);
      r[0] = frame.type;
      r[1] = frame.seq;
      r[2] = frame.length;
      for (uint8_t k = 0; k < kMaxPayload; ++k) r[3 + k] = k < frame.length ? frame.payload[k] : 0;
    }
  }
  return count;
}

// frames_ok, crc_errors, bad_headers, junk_bytes, pending.
void kiwi_parser_counters(void* handle, uint16_t out[5]) {
  const FrameParser& parser = *static_cast<FrameParser*>(handle);
  const ParserCounters& c = parser.counters();
  out[0] = c.frames_ok;
  out[1] = c.crc_errors;
  out[2] = c.bad_headers;
  out[3] = c.junk_bytes;
  out[4] = parser.pending();
}

}  // extern "C"
