// Build settings of the kiwi firmware: every timing and unit the MCU uses, with its source.
#pragma once
#include <stdint.h>

// Each setting may be overridden from the build flags (platformio.ini build_flags, -D NAME=VALUE).

#define KIWI_FIRMWARE_VERSION_MAJOR 1
#define KIWI_FIRMWARE_VERSION_MINOR 1
#define KIWI_FIRMWARE_VERSION_PATCH 0

// Build identifier reported by IDENTIFY; the Makefile passes the short git hash as a number.
#ifndef KIWI_BUILD_ID
#define KIWI_BUILD_ID 0UL
#endif

// Bluetooth link baud rate. Paper: "Bluetooth module with Baud rate 9600bps"; HC-06 default.
#ifndef KIWI_LINK_BAUD
#define KIWI_LINK_BAUD 9600UL
#endif

// Maestro UART baud rate. The Maestro accepts 300-200000 baud in fixed-baud UART mode
// (Pololu Maestro user's guide); 57600 sends one 9-byte refresh in 1.6 ms.
#ifndef KIWI_MAESTRO_BAUD
#define KIWI_MAESTRO_BAUD 57600UL
#endif

// Mini SSC channel offset configured in the Maestro (factory default 0, hardware.md).
#ifndef KIWI_MAESTRO_CHANNEL_OFFSET
#define KIWI_MAESTRO_CHANNEL_OFFSET 0
#endif

// Periodic telemetry. 15 ms: the paper's maximum sampling interval (section V, "c=15ms").
#ifndef KIWI_TELEMETRY_PERIOD_MS
#define KIWI_TELEMETRY_PERIOD_MS 15
#endif

// Raw protocol (megaatmega2560_raw): the most one motion packet may move a wheel's target away
// from neutral, in Mini SSC steps. The paper's packet has no check, and continuous random bytes
// form ~7.2 motion packets/s at 9600 baud (docs/protocol.md), each of which could otherwise jump
// a wheel to full speed. 16 steps is 1/8 of the 127 from neutral to full: a host sending at the
// paper's 15 ms loop (section V, "c=15ms") reaches full target with its 8th packet, 105 ms after
// its first, about the motors' own 80 ms time constant (config/robot.toml). Towards neutral a
// packet acts at once, so a stop is never delayed.
#ifndef KIWI_RAW_SLEW_STEP
#define KIWI_RAW_SLEW_STEP 16
#endif

// Raw protocol, opt-in (-D KIWI_RAW_CONFIRM=1): a motion packet acts only when it follows another
// motion packet with the same three targets back to back (no byte dropped, no silence between),
// so noise must form two equal packets with no byte between them to move a motor (docs/protocol.md).
#ifndef KIWI_RAW_CONFIRM
#define KIWI_RAW_CONFIRM 0
#endif

// Safety stop: motors to neutral when no motion command arrived for this long (issue 2 item 7).
#ifndef KIWI_COMMAND_TIMEOUT_MS
#define KIWI_COMMAND_TIMEOUT_MS 250
#endif

// Maestro refresh while no command arrives, so a Maestro that restarted learns the stop.
#ifndef KIWI_MAESTRO_REFRESH_MS
#define KIWI_MAESTRO_REFRESH_MS 100
#endif

// PING))) trigger pulse: 2 us minimum, 5 us typical (Parallax #28015 datasheet). The paper's
// "5 ms square wave" is a unit slip: a 5 ms high level would overlap the echo (docs/hardware.md).
#ifndef KIWI_SONAR_TRIGGER_US
#define KIWI_SONAR_TRIGGER_US 5
#endif

// Spacing between pings of different sensors, so one sensor does not hear another's echo
// (~29-33 ms is the usual spacing for PING))) arrays, hardware.md).
#ifndef KIWI_SONAR_SPACING_MS
#define KIWI_SONAR_SPACING_MS 30
#endif

// Echo pulse of 18.5 ms means no target (PING))) datasheet: echo 115 us min, 18.5 ms max).
#ifndef KIWI_SONAR_NO_ECHO_US
#define KIWI_SONAR_NO_ECHO_US 18500UL
#endif

// Echo holdoff after the trigger (datasheet: 750 us); a rise not seen by this time plus
// margin means the sensor is absent or broken, reported as no echo.
#ifndef KIWI_SONAR_HOLDOFF_US
#define KIWI_SONAR_HOLDOFF_US 750UL
#endif
#ifndef KIWI_SONAR_RISE_TIMEOUT_US
#define KIWI_SONAR_RISE_TIMEOUT_US 2000UL
#endif

// Air temperature for the speed of sound c = 331.5 + 0.6 T m/s (PING))) datasheet).
#ifndef KIWI_SONAR_TEMPERATURE_C
#define KIWI_SONAR_TEMPERATURE_C 20
#endif

// Working range of the PING))): 2 cm to 3 m (datasheet; paper section II "2cm to 300cm").
#define KIWI_SONAR_MIN_CM 2
#define KIWI_SONAR_MAX_CM 300

// Sensor and wheel layout reported by IDENTIFY (paper section VI: sonars at 0, 60, ..., 300
// degrees; section III: M1 at 30, M2 at 270, M3 at 150 degrees).
#define KIWI_SONAR_COUNT 6
#define KIWI_SONAR_ANGLES_DEG {0, 60, 120, 180, 240, 300}
#define KIWI_WHEEL_COUNT 3
#define KIWI_WHEEL_ANGLES_DEG {30, 270, 150}

// Wheel velocity estimate window (samples of KIWI_VELOCITY_SAMPLE_MS each).
#define KIWI_VELOCITY_SAMPLE_MS 10
#define KIWI_VELOCITY_WINDOW 8

// Hardware watchdog: resets a hung MCU. The main loop never blocks for more than ~1 ms, so
// 120 ms is generous and still stops the Maestro's latched pulses quickly after a hang.
#define KIWI_HW_WATCHDOG_MS 120
