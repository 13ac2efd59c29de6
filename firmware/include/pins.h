// The whole Mega 2560 pin map of the kiwi robot (mirrored in docs/hardware.md).
#pragma once
#include <stdint.h>

// Bluetooth SPP module on Serial3 (RX3 = 15, TX3 = 14) and the Maestro on Serial2
// (TX2 = 16 -> Maestro RX, RX2 = 17 <- Maestro TX). Neither takes an external-interrupt pin
// (2, 3, 18, 19, 20, 21 stay free) nor a pin-change pin used below; Serial (0/1) stays on USB
// for uploading.
#define KIWI_LINK_SERIAL Serial3
#define KIWI_MAESTRO_SERIAL Serial2

// Encoders: both channels of all three on port K (A8-A13 = PK0-PK5), one pin-change
// interrupt vector (PCINT2) that reads the whole port at once: 4x decoding of all six
// channels with a single ISR and a single port read.
//   encoder 1: A = A8 (PK0), B = A9 (PK1)
//   encoder 2: A = A10 (PK2), B = A11 (PK3)
//   encoder 3: A = A12 (PK4), B = A13 (PK5)
static const uint8_t kEncoderPortMask = 0x3F;

// Sonars: PING))) signal pins on port B (PCINT0 vector), one sensor active at a time.
//   sensor 1 (0 deg) = 53 (PB0), sensor 2 (60) = 52 (PB1), sensor 3 (120) = 51 (PB2),
//   sensor 4 (180) = 50 (PB3), sensor 5 (240) = 10 (PB4), sensor 6 (300) = 11 (PB5)
static const uint8_t kSonarPortBits[6] = {0, 1, 2, 3, 4, 5};
