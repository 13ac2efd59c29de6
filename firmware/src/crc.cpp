// CRC updates: avr-libc's optimised versions on the AVR, the equivalent C elsewhere.
#include "crc.h"

#if defined(__AVR__)
#include <util/crc16.h>
#endif

namespace kiwi {

uint8_t crc8_update(uint8_t crc, uint8_t byte) {
#if defined(__AVR__)
  return _crc8_ccitt_update(crc, byte);
#else
  uint8_t data = crc ^ byte;
  for (uint8_t i = 0; i < 8; ++i) {
    data = (data & 0x80) ? static_cast<uint8_t>((data << 1) ^ 0x07) : static_cast<uint8_t>(data << 1);
  }
  return data;
#endif
}

uint16_t crc16_update(uint16_t crc, uint8_t byte) {
#if defined(__AVR__)
  return _crc_xmodem_update(crc, byte);
#else
  crc ^= static_cast<uint16_t>(byte) << 8;
  for (uint8_t i = 0; i < 8; ++i) {
    crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021) : static_cast<uint16_t>(crc << 1);
  }
  return crc;
#endif
}

}  // namespace kiwi
