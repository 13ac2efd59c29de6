// Mega 2560 entry point: reset cause, hardware watchdog, ISRs and the non-blocking main loop.
#include <Arduino.h>
#include <avr/wdt.h>

#include "avr_hal.h"
#include "kiwi_config.h"
#include "pins.h"
#include "robot_io.h"

#if KIWI_PROTOCOL_RAW
#include "raw_link.h"
typedef kiwi::RawLink Link;
#else
#include "framed_link.h"
typedef kiwi::FramedLink Link;
#endif

#if KIWI_HW_WATCHDOG_MS <= 120
#define KIWI_WDTO WDTO_120MS
#else
#define KIWI_WDTO WDTO_250MS
#endif

// MCUSR holds the reset cause; it must be read and cleared, and the watchdog stopped, before
// anything else runs, or a watchdog reset would repeat forever.
uint8_t kiwi_reset_cause __attribute__((section(".noinit")));
extern "C" void kiwi_capture_reset_cause(void) __attribute__((naked, used, section(".init3")));
extern "C" void kiwi_capture_reset_cause(void) {
  kiwi_reset_cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

static kiwi::AvrHal hal;
static kiwi::RobotIo io(hal);
#if KIWI_PROTOCOL_RAW
static Link link(hal, io);
#else
static Link link(hal, io, kiwi_reset_cause);
#endif

ISR(PCINT0_vect) {
  const uint8_t sensor = io.sonar().active();
  if (sensor == kiwi::kSonarIdle) return;
  io.sonar().on_edge(static_cast<uint8_t>((PINB >> kSonarPortBits[sensor]) & 1), micros());
}

ISR(PCINT2_vect) { io.on_encoder_pins(PINK & kEncoderPortMask); }

void setup() {
  hal.begin();
  io.begin(PINK & kEncoderPortMask);
  link.begin();
  wdt_enable(KIWI_WDTO);
}

void loop() {
  const uint32_t now = hal.now_us();
  link.service(now);
  io.service(now);
  wdt_reset();
}
