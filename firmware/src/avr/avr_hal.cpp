// Mega 2560 UARTs, sonar pin driving and interrupt masking for the portable core.
#include "avr_hal.h"

#include <avr/interrupt.h>

#include "kiwi_config.h"
#include "pins.h"

namespace kiwi {

void AvrHal::begin() {
  KIWI_LINK_SERIAL.begin(KIWI_LINK_BAUD);
  KIWI_MAESTRO_SERIAL.begin(KIWI_MAESTRO_BAUD);
  // Sonar pins: inputs without pull-up (the PING))) drives SIG), on pin-change vector PCINT0.
  uint8_t sonar_mask = 0;
  for (uint8_t i = 0; i < KIWI_SONAR_COUNT; ++i) sonar_mask |= static_cast<uint8_t>(1 << kSonarPortBits[i]);
  DDRB &= static_cast<uint8_t>(~sonar_mask);
  PORTB &= static_cast<uint8_t>(~sonar_mask);
  PCMSK0 = sonar_mask;
  // Encoders: inputs with pull-ups (open-collector encoder outputs), on vector PCINT2.
  DDRK &= static_cast<uint8_t>(~kEncoderPortMask);
  PORTK |= kEncoderPortMask;
  PCMSK2 = kEncoderPortMask;
  PCIFR = _BV(PCIF0) | _BV(PCIF2);
  PCICR |= _BV(PCIE0) | _BV(PCIE2);
}

int16_t AvrHal::link_read() { return static_cast<int16_t>(KIWI_LINK_SERIAL.read()); }

uint8_t AvrHal::link_tx_room() { return static_cast<uint8_t>(KIWI_LINK_SERIAL.availableForWrite()); }

void AvrHal::link_write(const uint8_t* data, uint8_t n) { KIWI_LINK_SERIAL.write(data, n); }

uint8_t AvrHal::maestro_tx_room() { return static_cast<uint8_t>(KIWI_MAESTRO_SERIAL.availableForWrite()); }

void AvrHal::maestro_write(const uint8_t* data, uint8_t n) { KIWI_MAESTRO_SERIAL.write(data, n); }

void AvrHal::sonar_trigger(uint8_t sensor, uint8_t width_us) {
  const uint8_t bit = static_cast<uint8_t>(1 << kSonarPortBits[sensor]);
  // Interrupts off for the few microseconds of the pulse so that no ISR stretches it.
  const uint8_t sreg = SREG;
  cli();
  PORTB |= bit;
  DDRB |= bit;
  delayMicroseconds(width_us);
  PORTB &= static_cast<uint8_t>(~bit);
  DDRB &= static_cast<uint8_t>(~bit);
  PCIFR = _BV(PCIF0);  // our own pulse set the pin-change flag: not an echo
  SREG = sreg;
}

void AvrHal::lock() {
  const uint8_t sreg = SREG;
  cli();
  if (depth_++ == 0) saved_sreg_ = sreg;
}

void AvrHal::unlock() {
  if (--depth_ == 0) SREG = saved_sreg_;
}

}  // namespace kiwi
