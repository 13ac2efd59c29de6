// The robot's wired sensors on the simulated pins: PING))) sonars on port B, encoders on port K.
#include <stdio.h>
#include <string.h>

#include <avr_ioport.h>

#include "fil.h"

// Edges of one encoder closer than this may merge inside the firmware's pin-change ISR (which
// reads the port once per call) and decode as an illegal transition.
#define MIN_EDGE_SPACING_CYCLES 160  // 10 us at 16 MHz

// Gray order of (B << 1 | A) for counts 0, 1, 2, 3: A leads B when counting up
// (firmware/src/quadrature.cpp).
static const uint8_t kGray[4] = {0, 1, 3, 2};

// ---- Sonars -------------------------------------------------------------------------------
// The firmware's trigger (avr_hal.cpp): PORTB |= bit (the pull-up lifts the line), DDRB |= bit,
// ~5 us, PORTB &= ~bit (driven low), DDRB &= ~bit (released). The pulse is timed from the rise
// to the driven fall; the run then pauses so that Python can ray-cast from the pose of that
// instant, and the echo it answers is driven on the released pin as an external input.

static void on_ddr_b(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  ((fil_t *)param)->ddr_b = (uint8_t)value;
}

static void on_sonar_pin(struct avr_irq_t *irq, uint32_t value, void *param) {
  fil_t *f = fil_instance;
  const int s = (int)(intptr_t)param;
  (void)irq;
  if (f->driving) return;  // our own echo edge
  const uint64_t now = f->avr->cycle;
  if (value) {
    if (f->echo_state != ECHO_IDLE)
      fil_emit(f, FIL_REP_WARN, FIL_WARN_TRIGGER_DURING_ECHO, 0, (uint32_t)s, now);
    f->trigger_rise[s] = now;
    f->trigger_high[s] = 1;
    return;
  }
  if (!f->trigger_high[s]) return;
  f->trigger_high[s] = 0;
  if (!(f->ddr_b & (1u << s))) {
    fil_emit(f, FIL_REP_WARN, FIL_WARN_NOT_A_TRIGGER, 0, (uint32_t)s, now);
    return;
  }
  fil_emit(f, FIL_REP_TRIGGER, (uint8_t)s, 0, (uint32_t)(now - f->trigger_rise[s]), f->trigger_rise[s]);
  f->trigger_pending = s;
  f->trigger_end = now;
  f->pause = 1;
}

static void drive_sonar(fil_t *f, int s, int level) {
  f->driving = 1;
  avr_raise_irq(f->sonar_irq[s], (uint32_t)level);
  f->driving = 0;
}

void fil_echo_answer(fil_t *f, uint32_t holdoff, uint32_t width) {
  if (f->trigger_pending < 0) {
    fil_emit(f, FIL_REP_WARN, FIL_WARN_ECHO_UNASKED, 0, 0, f->avr->cycle);
    return;
  }
  f->echo_sensor = f->trigger_pending;
  f->echo_rise = f->trigger_end + holdoff;
  f->echo_fall = f->echo_rise + width;
  f->echo_state = ECHO_WAIT_RISE;
  f->trigger_pending = -1;
  f->pause = 0;
  f->next_event = 0;
}

void fil_echo_service(fil_t *f) {
  const uint64_t now = f->avr->cycle;
  if (f->echo_state == ECHO_WAIT_RISE && now >= f->echo_rise) {
    if (f->ddr_b & (1u << f->echo_sensor))  // the PING))) would be driving against the MCU
      fil_emit(f, FIL_REP_WARN, FIL_WARN_PIN_NOT_RELEASED, 0, (uint32_t)f->echo_sensor, now);
    drive_sonar(f, f->echo_sensor, 1);
    f->echo_state = ECHO_HIGH;
  }
  if (f->echo_state == ECHO_HIGH && now >= f->echo_fall) {
    drive_sonar(f, f->echo_sensor, 0);
    f->echo_state = ECHO_IDLE;
  }
}

uint64_t fil_echo_next(const fil_t *f) {
  if (f->echo_state == ECHO_WAIT_RISE) return f->echo_rise;
  if (f->echo_state == ECHO_HIGH) return f->echo_fall;
  return FIL_NEVER;
}

// ---- Encoders -----------------------------------------------------------------------------
// The levels are also set as the port's "external" state: otherwise simavr would let the
// firmware's pull-ups (PORTK |= 0x3F) override the encoder outputs.

static void set_encoder_levels(fil_t *f, uint8_t levels) {
  const uint8_t changed = (uint8_t)(levels ^ f->enc_levels);
  f->enc_levels = levels;
  avr_ioport_external_t ext = {.name = 'K', .mask = (1u << (2 * FIL_WHEELS)) - 1, .value = levels};
  avr_ioctl(f->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL('K'), &ext);
  for (int pin = 0; pin < 2 * FIL_WHEELS; ++pin)
    if (changed & (1u << pin)) avr_raise_irq(f->enc_irq[pin], (levels >> pin) & 1u);
}

static uint32_t edges_to_make(const fil_t *f, int w) {
  const int64_t d = (int64_t)f->enc_to[w] - f->enc_from[w];
  return (uint32_t)(d < 0 ? -d : d);
}

static uint32_t edges_made(const fil_t *f, int w) {
  const int64_t d = (int64_t)f->enc_count[w] - f->enc_from[w];
  return (uint32_t)(d < 0 ? -d : d);
}

static uint64_t edge_cycle(const fil_t *f, int w) {
  const uint32_t n = edges_to_make(f, w), k = edges_made(f, w);
  if (k >= n) return FIL_NEVER;
  return f->run_from + (f->run_to - f->run_from) * (k + 1) / n;
}

void fil_encoders_plan(fil_t *f, uint64_t from, uint64_t to, const int32_t counts[FIL_WHEELS]) {
  if (to < from) to = from;  // a run to a cycle already passed (the last instruction overshot it)
  f->run_from = from;
  f->run_to = to;
  for (int w = 0; w < FIL_WHEELS; ++w) {
    f->enc_from[w] = f->enc_count[w];
    f->enc_to[w] = counts[w];
    const uint32_t n = edges_to_make(f, w);
    if (n && (to - from) / n < MIN_EDGE_SPACING_CYCLES)
      fil_emit(f, FIL_REP_WARN, FIL_WARN_EDGES_TOO_DENSE, (uint8_t)w, (uint32_t)((to - from) / n), from);
  }
  f->next_event = 0;
}

void fil_encoders_service(fil_t *f) {
  const uint64_t now = f->avr->cycle;
  for (int w = 0; w < FIL_WHEELS; ++w) {
    while (edge_cycle(f, w) <= now) {
      f->enc_count[w] += f->enc_to[w] > f->enc_from[w] ? 1 : -1;
      const uint8_t state = kGray[f->enc_count[w] & 3];
      uint8_t levels = (uint8_t)(f->enc_levels & ~(3u << (2 * w)));
      levels |= (uint8_t)(state << (2 * w));
      set_encoder_levels(f, levels);
    }
  }
}

uint64_t fil_encoders_next(const fil_t *f) {
  uint64_t next = FIL_NEVER;
  for (int w = 0; w < FIL_WHEELS; ++w) {
    const uint64_t c = edge_cycle(f, w);
    if (c < next) next = c;
  }
  return next;
}

static avr_ioport_t *find_port(avr_t *avr, char name) {
  for (avr_io_t *io = avr->io_port; io; io = io->next)
    if (io->kind && strcmp(io->kind, "port") == 0 && ((avr_ioport_t *)io)->name == name) return (avr_ioport_t *)io;
  return NULL;
}

// simavr 1.6 declares the pin-change interrupt of port B only (cores/sim_mega2560.c): port K's
// PCINT16-23 would never fire. Declare it here as the datasheet has it: PCMSK2 (0x6D) masks
// the pins, PCICR bit PCIE2 enables vector PCINT2 (11), PCIFR bit PCIF2 flags it; PCICR and
// PCIFR are the registers port B's own declaration uses.
static int declare_port_k_pcint(avr_t *avr) {
  avr_ioport_t *b = find_port(avr, 'B'), *k = find_port(avr, 'K');
  if (!b || !k || b->pcint.vector != 9) {
    fprintf(stderr, "kiwi_fil: unexpected simavr port layout; cannot add port K's pin-change interrupt\n");
    return -1;
  }
  if (k->pcint.vector) return 0;  // a simavr that declares it itself
  k->pcint.vector = 11;
  k->pcint.enable = b->pcint.enable;
  k->pcint.enable.bit = 2;
  k->pcint.raised = b->pcint.raised;
  k->pcint.raised.bit = 2;
  k->r_pcint = 0x6D;
  avr_register_vector(avr, &k->pcint);
  return 0;
}

int fil_pins_attach(fil_t *f) {
  avr_t *avr = f->avr;
  if (declare_port_k_pcint(avr) != 0) return -1;
  for (int s = 0; s < FIL_SONARS; ++s) {
    f->sonar_irq[s] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), s);
    avr_irq_register_notify(f->sonar_irq[s], on_sonar_pin, (void *)(intptr_t)s);
  }
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_DIRECTION_ALL), on_ddr_b, f);
  for (int pin = 0; pin < 2 * FIL_WHEELS; ++pin) f->enc_irq[pin] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('K'), pin);
  // Count 0 is both channels low: drive that before the firmware seeds its decoders from PINK.
  f->enc_levels = 0xFF;
  set_encoder_levels(f, kGray[0]);
  return 0;
}
