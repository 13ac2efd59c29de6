// CRC-8 (poly 0x07) and CRC-16/XMODEM (poly 0x1021) used by the link frames.
#pragma once
#include <stdint.h>

namespace kiwi {

// CRC-8/SMBUS: poly 0x07, init 0x00, no reflection, no final xor. Same result as avr-libc's
// _crc8_ccitt_update; check value for "123456789" is 0xF4.
uint8_t crc8_update(uint8_t crc, uint8_t byte);

// CRC-16/XMODEM: poly 0x1021, init 0x0000, no reflection. Same result as avr-libc's
// _crc_xmodem_update; check value for "123456789" is 0x31C3.
uint16_t crc16_update(uint16_t crc, uint8_t byte);

}  // namespace kiwi
