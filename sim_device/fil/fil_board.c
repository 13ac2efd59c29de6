// The simulated board: ATmega2560 at 16 MHz, both UARTs bridged, the main-loop meter.
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <avr_uart.h>
#include <avr_watchdog.h>
#include <sim_elf.h>
#include <sim_gdb.h>
#include <sim_io.h>

#include "fil.h"

#define FIL_MCU "atmega2560"
#define FIL_F_CPU 16000000UL
#define MINI_SSC_HEADER 0xFF

fil_t *fil_instance;

// simavr's default logger prints some levels on stdout, which carries the protocol here. Before
// the chip exists (reading the ELF) only errors are worth printing.
static void log_to_stderr(avr_t *avr, const int level, const char *format, va_list ap) {
  if (level > (avr ? avr->log : LOG_ERROR)) return;
  vfprintf(stderr, format, ap);
}

void fil_emit(fil_t *f, uint8_t kind, uint8_t a, uint8_t b, uint32_t value, uint64_t cycle) {
  if (f->out_len == f->out_cap) {
    f->out_cap = f->out_cap ? 2 * f->out_cap : 256;
    f->out = realloc(f->out, f->out_cap * sizeof *f->out);
    if (!f->out) {
      fprintf(stderr, "kiwi_fil: out of memory\n");
      exit(1);
    }
  }
  fil_record_t *r = &f->out[f->out_len++];
  r->kind = kind;
  r->a = a;
  r->b = b;
  r->c = 0;
  r->value = value;
  r->cycle = cycle;
}

int fil_flush(fil_t *f) {
  const uint8_t *p = (const uint8_t *)f->out;
  size_t left = f->out_len * sizeof *f->out;
  while (left) {
    ssize_t n = write(f->proto_out, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return -1;
    p += n;
    left -= (size_t)n;
  }
  f->out_len = 0;
  return 0;
}

// ---- Bluetooth UART ----------------------------------------------------------------------

static void on_link_tx(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  fil_t *f = param;
  fil_emit(f, FIL_REP_UART, (uint8_t)value, 0, 0, f->avr->cycle);
}

static void on_link_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)value;
  fil_t *f = param;
  f->rx_xon = 1;
  f->next_event = 0;  // queued bytes may be due: look at once
}

static void on_link_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  fil_t *f = param;
  if (value) f->rx_xon = 0;
}

int fil_queue_input(fil_t *f, uint64_t cycle, const uint8_t *data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (f->rx_len == FIL_RX_QUEUE) {
      fil_emit(f, FIL_REP_WARN, FIL_WARN_RX_OVERRUN, 0, (uint32_t)(n - i), f->avr->cycle);
      return -1;
    }
    fil_rx_byte_t *slot = &f->rx[(f->rx_head + f->rx_len++) % FIL_RX_QUEUE];
    slot->cycle = cycle;
    slot->byte = data[i];
  }
  f->next_event = 0;
  return 0;
}

// simavr's UART paces what it is given at the baud rate (one RXC per byte time), so every due
// byte is handed over at once while the UART's 64-byte FIFO has room.
void fil_feed_input(fil_t *f) {
  while (f->rx_xon && f->rx_len && f->rx[f->rx_head].cycle <= f->avr->cycle) {
    const uint8_t byte = f->rx[f->rx_head].byte;
    f->rx_head = (f->rx_head + 1) % FIL_RX_QUEUE;
    --f->rx_len;
    avr_raise_irq(f->link_rx, byte);  // may raise XOFF, which stops this loop
  }
}

uint64_t fil_next_input(const fil_t *f) {
  if (!f->rx_xon || !f->rx_len) return FIL_NEVER;
  return f->rx[f->rx_head].cycle;
}

// ---- Maestro UART: Mini SSC packets 0xFF, channel, target ----------------------------------

static void on_maestro_tx(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  fil_t *f = param;
  const uint8_t byte = (uint8_t)value;
  if (byte == MINI_SSC_HEADER) {
    if (f->ssc_state != 0) fil_emit(f, FIL_REP_WARN, FIL_WARN_MINI_SSC_FRAMING, 0, byte, f->avr->cycle);
    f->ssc_state = 1;
  } else if (f->ssc_state == 1) {
    f->ssc_channel = byte;
    f->ssc_state = 2;
  } else if (f->ssc_state == 2) {
    fil_emit(f, FIL_REP_MAESTRO, f->ssc_channel, byte, 0, f->avr->cycle);
    f->ssc_state = 0;
  } else {
    fil_emit(f, FIL_REP_WARN, FIL_WARN_MINI_SSC_FRAMING, 0, byte, f->avr->cycle);
  }
}

// ---- Main-loop meter -----------------------------------------------------------------------
// loop() ends with wdt_reset(), one WDR instruction per pass; the Arduino core's main() calls
// loop() and serialEventRun() forever. The time between two WDRs executed inside main()
// (setup() and loop() are inlined there) is one whole pass, ISRs included. simavr executes WDR
// as an ioctl to the watchdog module, so wrapping that module's ioctl sees every one, with the
// PC still at the instruction.

static int watchdog_ioctl_hook(struct avr_io_t *io, uint32_t ctl, void *param) {
  fil_t *f = fil_instance;
  if (ctl == AVR_IOCTL_WATCHDOG_RESET) {
    const uint32_t pc = f->avr->pc;
    if (pc >= f->loop_lo && pc < f->loop_hi) {
      const uint64_t now = f->avr->cycle;
      if (f->seen_wdr && now - f->last_wdr > f->longest_pass) {
        f->longest_pass = now - f->last_wdr;
        f->longest_pass_end = now;
      }
      f->seen_wdr = 1;
      f->last_wdr = now;
      ++f->passes;
    }
  }
  return f->watchdog_ioctl(io, ctl, param);
}

static int hook_watchdog(fil_t *f) {
  for (avr_io_t *io = f->avr->io_port; io; io = io->next) {
    if (io->kind && strcmp(io->kind, "watchdog") == 0 && io->ioctl) {
      f->watchdog_ioctl = io->ioctl;
      io->ioctl = watchdog_ioctl_hook;
      return 0;
    }
  }
  fprintf(stderr, "kiwi_fil: simavr has no watchdog module for %s\n", FIL_MCU);
  return -1;
}

// ---- UART byte time ------------------------------------------------------------------------
// simavr 1.6 counts a parity bit in every character (avr_uart.c: 1 + data + 1 + stop bits), so
// an 8N1 byte takes 11 bit times instead of 10: at 9600 baud the uplink would carry 873 bytes/s
// instead of 960, less than the 933 bytes/s of the 15 ms telemetry. The byte time is recomputed
// here from UBRR, U2X, UCSZ, USBS and UPM (datasheet 22.10) after simavr's own baud-rate write
// handler, and again at every run in case UCSRnC changed afterwards (the Arduino core writes
// it after UBRR).

#define UCSRC_UPM1 5  // parity enabled when set (UPMn1:0 = 2 even, 3 odd)

typedef struct {
  avr_uart_t *uart;
  avr_io_write_t write;
  void *param;
} uart_hook_t;

static uart_hook_t uart_hooks[2];

static void fix_uart_timing(avr_t *avr, avr_uart_t *p) {
  static const int data_bits[8] = {5, 6, 7, 8, 8, 8, 8, 9};
  const uint32_t ubrr = avr_regbit_get(avr, p->ubrrl) | ((uint32_t)avr_regbit_get(avr, p->ubrrh) << 8);
  const uint32_t cycles_per_bit = (ubrr + 1) * (avr_regbit_get(avr, p->u2x) ? 8 : 16);
  const int bits = 1 + data_bits[avr_regbit_get(avr, p->ucsz) | (avr_regbit_get(avr, p->ucsz2) << 2)] +
                   ((avr->data[p->r_ucsrc] >> UCSRC_UPM1) & 1) + 1 + avr_regbit_get(avr, p->usbs);
  p->cycles_per_byte = cycles_per_bit * (uint32_t)bits;
}

static void ubrr_write_hook(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param) {
  uart_hook_t *h = param;
  h->write(avr, addr, v, h->param);
  fix_uart_timing(avr, h->uart);
}

static avr_uart_t *find_uart(avr_t *avr, char name) {
  for (avr_io_t *io = avr->io_port; io; io = io->next)
    if (io->kind && strcmp(io->kind, "uart") == 0 && ((avr_uart_t *)io)->name == name) return (avr_uart_t *)io;
  return NULL;
}

static int hook_uart_timing(fil_t *f, int slot, char name) {
  avr_t *avr = f->avr;
  avr_uart_t *p = find_uart(avr, name);
  if (!p) {
    fprintf(stderr, "kiwi_fil: simavr has no UART%c\n", name);
    return -1;
  }
  uart_hook_t *h = &uart_hooks[slot];
  const avr_io_addr_t io = AVR_DATA_TO_IO(p->ubrrl.reg);
  h->uart = p;
  h->write = avr->io[io].w.c;
  h->param = avr->io[io].w.param;
  if (!h->write) {
    fprintf(stderr, "kiwi_fil: simavr's UART%c has no baud-rate handler\n", name);
    return -1;
  }
  avr->io[io].w.c = ubrr_write_hook;
  avr->io[io].w.param = h;
  f->uarts[slot] = p;
  return 0;
}

void fil_fix_uart_timing(fil_t *f) {
  for (int i = 0; i < 2; ++i) fix_uart_timing(f->avr, f->uarts[i]);
}

// ---- Bring-up ------------------------------------------------------------------------------

static void bridge_uart(avr_t *avr, char name) {
  // No console echo, and no usleep() when the firmware polls UCSRnA: both would distort time.
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS(name), &flags);
  flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS(name), &flags);
}

int fil_board_open(fil_t *f, const char *elf_path, int gdb_port, uint32_t loop_lo, uint32_t loop_hi) {
  avr_global_logger_set(log_to_stderr);
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (elf_read_firmware(elf_path, &fw) != 0) {
    fprintf(stderr, "kiwi_fil: cannot read the ELF image %s\n", elf_path);
    return -1;
  }
  // The image carries no .mmcu section: name the chip and clock here.
  snprintf(fw.mmcu, sizeof fw.mmcu, "%s", FIL_MCU);
  fw.frequency = FIL_F_CPU;
  avr_t *avr = avr_make_mcu_by_name(fw.mmcu);
  if (!avr) {
    fprintf(stderr, "kiwi_fil: simavr does not know %s\n", FIL_MCU);
    return -1;
  }
  avr_init(avr);
  avr->log = LOG_ERROR;
  avr_load_firmware(avr, &fw);
  avr->frequency = FIL_F_CPU;
  f->avr = avr;
  fil_instance = f;
  f->loop_lo = loop_lo;
  f->loop_hi = loop_hi;
  f->trigger_pending = -1;
  f->echo_sensor = -1;

  for (char name = '0'; name <= '3'; ++name) bridge_uart(avr, name);
  f->link_rx = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('3'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('3'), UART_IRQ_OUTPUT), on_link_tx, f);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('3'), UART_IRQ_OUT_XON), on_link_xon, f);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('3'), UART_IRQ_OUT_XOFF), on_link_xoff, f);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('2'), UART_IRQ_OUTPUT), on_maestro_tx, f);
  if (hook_watchdog(f) != 0 || hook_uart_timing(f, 0, '2') != 0 || hook_uart_timing(f, 1, '3') != 0) return -1;
  if (fil_pins_attach(f) != 0) return -1;

  if (gdb_port > 0) {
    // As simavr's own run_avr does: wait, stopped, for gdb's "continue".
    avr->gdb_port = gdb_port;
    avr->state = cpu_Stopped;
    if (avr_gdb_init(avr) != 0) {
      fprintf(stderr, "kiwi_fil: cannot start the gdb server on port %d\n", gdb_port);
      return -1;
    }
    fprintf(stderr, "kiwi_fil: waiting for gdb on port %d (avr-gdb -ex 'target remote :%d' %s)\n", gdb_port,
            gdb_port, elf_path);
  }
  return 0;
}
