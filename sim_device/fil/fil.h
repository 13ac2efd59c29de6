// State of the firmware-in-the-loop harness: the simulated Mega 2560 and what surrounds it.
#pragma once
#include <stdint.h>

#include <sim_avr.h>

#include "fil_wire.h"

#define FIL_SONARS 6
#define FIL_WHEELS 3
#define FIL_RX_QUEUE 4096  // downlink bytes waiting for their arrival cycle or for XON
#define FIL_NEVER UINT64_MAX

typedef struct {
  uint64_t cycle;
  uint8_t byte;
} fil_rx_byte_t;

typedef enum { ECHO_IDLE, ECHO_WAIT_RISE, ECHO_HIGH } fil_echo_state_t;

typedef struct fil_t {
  avr_t *avr;
  int proto_out;  // the protocol's stdout, kept apart from anything simavr prints

  // Reports of the current command, written in one go when it is answered.
  fil_record_t *out;
  size_t out_len, out_cap;

  // Bluetooth UART (USART3): bytes held until their cycle, fed only while the UART says XON.
  avr_irq_t *link_rx;
  fil_rx_byte_t rx[FIL_RX_QUEUE];
  size_t rx_head, rx_len;
  int rx_xon;

  // Maestro UART (USART2): the Mini SSC decoder.
  int ssc_state;  // 0 = want 0xFF, 1 = want channel, 2 = want target
  uint8_t ssc_channel;

  // Encoders: port K levels and the edges still to make in the current run.
  avr_irq_t *enc_irq[2 * FIL_WHEELS];
  uint8_t enc_levels;
  int32_t enc_count[FIL_WHEELS];
  int32_t enc_from[FIL_WHEELS], enc_to[FIL_WHEELS];
  uint64_t run_from, run_to;

  // Sonars: port B pins, the MCU's trigger pulses and the echo being played back.
  avr_irq_t *sonar_irq[FIL_SONARS];
  uint8_t ddr_b;
  int driving;  // set while the harness itself raises a sonar pin (its own notify is not a trigger)
  uint64_t trigger_rise[FIL_SONARS];
  int trigger_high[FIL_SONARS];
  int trigger_pending;  // sensor whose trigger paused the run, or -1
  uint64_t trigger_end;
  fil_echo_state_t echo_state;
  int echo_sensor;
  uint64_t echo_rise, echo_fall;

  // Main-loop meter: WDR instructions inside [loop_lo, loop_hi) end a pass of loop().
  uint32_t loop_lo, loop_hi;
  uint64_t last_wdr;
  int seen_wdr;
  uint32_t passes;
  uint64_t longest_pass, longest_pass_end;
  int (*watchdog_ioctl)(struct avr_io_t *io, uint32_t ctl, void *param);
  struct avr_uart_t *uarts[2];  // Maestro (USART2) and Bluetooth (USART3), whose byte time is fixed

  // Run control.
  uint64_t next_event;  // earliest cycle at which fil_service_events has work
  int pause;            // set by a trigger: the run loop returns at once
} fil_t;

extern fil_t *fil_instance;  // simavr's watchdog ioctl hook has no parameter of its own

// fil_board.c
int fil_board_open(fil_t *f, const char *elf_path, int gdb_port, uint32_t loop_lo, uint32_t loop_hi);
void fil_emit(fil_t *f, uint8_t kind, uint8_t a, uint8_t b, uint32_t value, uint64_t cycle);
int fil_flush(fil_t *f);
int fil_queue_input(fil_t *f, uint64_t cycle, const uint8_t *data, size_t n);
void fil_feed_input(fil_t *f);
uint64_t fil_next_input(const fil_t *f);
void fil_fix_uart_timing(fil_t *f);

// fil_pins.c
int fil_pins_attach(fil_t *f);
void fil_encoders_plan(fil_t *f, uint64_t from, uint64_t to, const int32_t counts[FIL_WHEELS]);
void fil_encoders_service(fil_t *f);
uint64_t fil_encoders_next(const fil_t *f);
void fil_echo_answer(fil_t *f, uint32_t holdoff, uint32_t width);
void fil_echo_service(fil_t *f);
uint64_t fil_echo_next(const fil_t *f);
