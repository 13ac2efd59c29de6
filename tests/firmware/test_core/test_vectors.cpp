// The firmware's CRCs, frame parser, encoder and raw parser against the shared vector file.
#include <doctest.h>

#include <string>

#include "crc.h"
#include "protocol.h"
#include "raw_link.h"
#include "sonar.h"
#include "vectors.h"

using namespace kiwi;

static std::string frame_text(const proto::Frame& f) {
  static const char* hex = "0123456789ABCDEF";
  std::string s = std::to_string(f.type) + "." + std::to_string(f.seq) + ".";
  for (uint8_t i = 0; i < f.length; ++i) {
    s += hex[f.payload[i] >> 4];
    s += hex[f.payload[i] & 0xF];
  }
  return s;
}

TEST_CASE("the vector file is there and has every kind") {
  const std::vector<Vector> vectors = load_vectors();
  int kinds[5] = {0, 0, 0, 0, 0};
  for (const Vector& v : vectors) {
    if (v.kind == "crc8") ++kinds[0];
    if (v.kind == "crc16") ++kinds[1];
    if (v.kind == "frames") ++kinds[2];
    if (v.kind == "raw") ++kinds[3];
    if (v.kind == "sonar_order") ++kinds[4];
  }
  CHECK(kinds[0] >= 1);
  CHECK(kinds[1] >= 1);
  CHECK(kinds[2] >= 20);
  CHECK(kinds[3] >= 5);
  CHECK(kinds[4] >= 6);
}

TEST_CASE("sonar order vectors: the order read, or refused") {
  for (const Vector& v : load_vectors()) {
    if (v.kind != "sonar_order") continue;
    CAPTURE(v.fields[0]);
    const std::vector<uint8_t> payload = parse_hex(v.fields[1]);
    REQUIRE(payload.size() == proto::kSonarOrderPayload);
    uint8_t order[kSonarOrderSlots];
    const uint8_t n = decode_sonar_order(payload.data(), 6, order);
    std::string got = n == 0 ? "refused" : "";
    for (uint8_t i = 0; i < n; ++i) got += (i ? " " : "") + std::to_string(order[i]);
    CHECK(got == v.fields[2]);
  }
}

TEST_CASE("CRC vectors") {
  for (const Vector& v : load_vectors()) {
    if (v.kind != "crc8" && v.kind != "crc16") continue;
    CAPTURE(v.fields[0]);
    const std::vector<uint8_t> data = parse_hex(v.fields[1]);
    const unsigned long want = std::strtoul(v.fields[2].c_str(), nullptr, 16);
    if (v.kind == "crc8") {
      uint8_t crc = 0;
      for (uint8_t b : data) crc = crc8_update(crc, b);
      CHECK(crc == want);
    } else {
      uint16_t crc = 0;
      for (uint8_t b : data) crc = crc16_update(crc, b);
      CHECK(crc == want);
    }
  }
}

TEST_CASE("frame vectors: decoded frames and counters") {
  for (const Vector& v : load_vectors()) {
    if (v.kind != "frames") continue;
    CAPTURE(v.fields[0]);
    proto::FrameParser parser(v.fields[1] == "up" ? proto::kUplink : proto::kDownlink);
    std::string got;
    proto::Frame f;
    for (uint8_t b : parse_hex(v.fields[2])) {
      parser.push(b);
      while (parser.take(f)) got += (got.empty() ? "" : " ") + frame_text(f);
    }
    CHECK(got == (v.fields[3] == "-" ? std::string() : v.fields[3]));
    CHECK(parser.counters().crc_errors == counter_field(v.fields[4], "crc"));
    CHECK(parser.counters().bad_headers == counter_field(v.fields[4], "bad"));
    CHECK(parser.counters().junk_bytes == counter_field(v.fields[4], "junk"));
  }
}

TEST_CASE("frame vectors: the encoder reproduces every clean single frame") {
  int checked = 0;
  for (const Vector& v : load_vectors()) {
    if (v.kind != "frames" || v.fields[3] == "-" || v.fields[3].find(' ') != std::string::npos) continue;
    if (v.fields[4] != "crc=0 bad=0 junk=0") continue;
    CAPTURE(v.fields[0]);
    const std::string& text = v.fields[3];
    const size_t dot1 = text.find('.');
    const size_t dot2 = text.find('.', dot1 + 1);
    const uint8_t type = static_cast<uint8_t>(std::atoi(text.substr(0, dot1).c_str()));
    const uint8_t seq = static_cast<uint8_t>(std::atoi(text.substr(dot1 + 1, dot2 - dot1 - 1).c_str()));
    const std::vector<uint8_t> payload = parse_hex(text.substr(dot2 + 1).empty() ? "-" : text.substr(dot2 + 1));
    uint8_t out[proto::kMaxFrame];
    const uint8_t n = proto::encode_frame(type, seq, payload.data(), static_cast<uint8_t>(payload.size()), out);
    CHECK(std::vector<uint8_t>(out, out + n) == parse_hex(v.fields[2]));
    ++checked;
  }
  CHECK(checked >= 15);
}

TEST_CASE("raw packet vectors") {
  for (const Vector& v : load_vectors()) {
    if (v.kind != "raw") continue;
    CAPTURE(v.fields[0]);
    RawPacketParser parser;
    std::vector<uint8_t> got;
    uint8_t packet[kRawPacketBytes];
    for (uint8_t b : parse_hex(v.fields[1])) {
      if (parser.push(b, 0, packet)) got.insert(got.end(), packet, packet + kRawPacketBytes);
    }
    CHECK(got == parse_hex(v.fields[2]));
    CHECK(parser.stats().bad_modes == counter_field(v.fields[3], "bad_modes"));
    CHECK(parser.stats().bad_targets == counter_field(v.fields[3], "bad_targets"));
  }
}
