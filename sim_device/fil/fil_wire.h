// Lockstep messages between kiwi_fil and sim_device/fil_device.py (little-endian, packed).
#pragma once
#include <stdint.h>

// Bumped whenever a layout below changes; fil_device.py refuses a harness of another version.
#define FIL_WIRE_VERSION 1

// Commands, Python -> harness on stdin. One opcode byte, then fixed fields:
//   'I' u8 n, u64 at_cycle, n bytes   downlink bytes reaching the MCU's RX3 pin at at_cycle
//   'R' u64 until_cycle, i32 count[3] run the AVR to until_cycle; each encoder's edges move it
//                                     from its current count to count[i], spread evenly
//   'E' u32 holdoff, u32 width        the echo (cycles) answering the trigger the run paused at;
//                                     the paused run then continues
//   'Q'                               quit
enum {
  FIL_CMD_INPUT = 'I',
  FIL_CMD_RUN = 'R',
  FIL_CMD_ECHO = 'E',
  FIL_CMD_QUIT = 'Q',
};

// Reports, harness -> Python on stdout: 16-byte records; every command but 'I' and 'Q' is
// answered by a batch of records that ends with one DONE.
typedef struct __attribute__((packed)) {
  uint8_t kind;
  uint8_t a, b, c;
  uint32_t value;
  uint64_t cycle;
} fil_record_t;

enum {
  FIL_REP_HELLO = 'H',    // a = FIL_WIRE_VERSION, value = CPU clock (Hz); sent once at start
  FIL_REP_UART = 'U',     // a = byte the firmware wrote to UDR3 at cycle (its start bit)
  FIL_REP_MAESTRO = 'M',  // a = channel, b = target: a whole Mini SSC packet, cycle = its last
                          // byte written to UDR2
  FIL_REP_TRIGGER = 'T',  // a = sensor 0-5, value = trigger pulse width (cycles), cycle = its
                          // rising edge; the run pauses (DONE reason PAUSED) until 'E'
  FIL_REP_LOOP = 'L',     // value = the longest main-loop pass that ended in this run
                          // (cycles), cycle = when it ended
  FIL_REP_WARN = 'W',     // a = FIL_WARN_*, value = detail, cycle = when
  FIL_REP_DONE = 'D',     // a = FIL_DONE_*, value = main-loop passes so far (wraps),
                          // cycle = the AVR's cycle now
};

enum {
  FIL_DONE_REACHED = 0,  // until_cycle reached
  FIL_DONE_PAUSED = 1,   // stopped at a sonar trigger: answer with 'E'
  FIL_DONE_STOPPED = 2,  // the AVR stopped (crashed, or sleeping with interrupts off)
};

enum {
  FIL_WARN_TRIGGER_DURING_ECHO = 1,  // value = sensor: a trigger while an echo was still high
  FIL_WARN_NOT_A_TRIGGER = 2,        // value = sensor: the pin went high and low undriven
  FIL_WARN_RX_OVERRUN = 3,           // value = bytes still queued when the input queue filled
  FIL_WARN_EDGES_TOO_DENSE = 4,      // value = cycles between two edges of one encoder (< 160)
  FIL_WARN_MINI_SSC_FRAMING = 5,     // value = byte: a Maestro byte out of Mini SSC order
  FIL_WARN_ECHO_UNASKED = 6,         // an 'E' with no trigger pending (ignored)
  FIL_WARN_PIN_NOT_RELEASED = 7,     // value = sensor: still an output when its echo begins
};
