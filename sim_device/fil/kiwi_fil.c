// kiwi_fil: runs the kiwi AVR image under simavr in lockstep with sim_device/fil_device.py.
//
// usage: kiwi_fil [--gdb PORT] [--loop-range LO:HI] firmware.elf
// Commands arrive on stdin and reports leave on stdout (fil_wire.h); simavr's own messages and
// the harness's go to stderr. --loop-range is the address range of main() (where loop() is
// inlined): only WDRs inside it end a main-loop pass. Without it every WDR does.
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fil.h"

static int read_exact(void *buf, size_t n) {
  uint8_t *p = buf;
  while (n) {
    ssize_t got = read(STDIN_FILENO, p, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return -1;
    p += got;
    n -= (size_t)got;
  }
  return 0;
}

static void service_events(fil_t *f) {
  fil_feed_input(f);
  fil_encoders_service(f);
  fil_echo_service(f);
  uint64_t next = fil_next_input(f);
  const uint64_t enc = fil_encoders_next(f), echo = fil_echo_next(f);
  if (enc < next) next = enc;
  if (echo < next) next = echo;
  f->next_event = next;
}

// One instruction per avr_run(); harness events are applied between instructions, so their
// timing is exact to within one instruction (1-5 cycles).
static int run_until(fil_t *f, uint64_t until) {
  avr_t *avr = f->avr;
  fil_fix_uart_timing(f);
  for (;;) {
    if (avr->cycle >= f->next_event) service_events(f);
    if (f->pause) return FIL_DONE_PAUSED;
    if (avr->cycle >= until) return FIL_DONE_REACHED;
    const int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed || (state == cpu_Stopped && !avr->gdb)) return FIL_DONE_STOPPED;
  }
}

static int reply(fil_t *f, int reason) {
  if (f->longest_pass) {
    fil_emit(f, FIL_REP_LOOP, 0, 0, (uint32_t)f->longest_pass, f->longest_pass_end);
    f->longest_pass = 0;
  }
  fil_emit(f, FIL_REP_DONE, (uint8_t)reason, 0, f->passes, f->avr->cycle);
  return fil_flush(f);
}

static int serve(fil_t *f) {
  for (;;) {
    uint8_t op;
    if (read_exact(&op, 1) != 0) return 0;  // Python went away: nothing left to do
    if (op == FIL_CMD_INPUT) {
      uint8_t n, data[255];
      uint64_t at;
      if (read_exact(&n, 1) || read_exact(&at, sizeof at) || read_exact(data, n)) return -1;
      fil_queue_input(f, at, data, n);
    } else if (op == FIL_CMD_RUN) {
      uint64_t until;
      int32_t counts[FIL_WHEELS];
      if (read_exact(&until, sizeof until) || read_exact(counts, sizeof counts)) return -1;
      if (f->trigger_pending >= 0) {
        fprintf(stderr, "kiwi_fil: 'R' while a trigger waits for its echo\n");
        return -1;
      }
      fil_encoders_plan(f, f->avr->cycle, until, counts);
      if (reply(f, run_until(f, until))) return -1;
    } else if (op == FIL_CMD_ECHO) {
      uint32_t holdoff, width;
      if (read_exact(&holdoff, sizeof holdoff) || read_exact(&width, sizeof width)) return -1;
      fil_echo_answer(f, holdoff, width);
      if (reply(f, run_until(f, f->run_to))) return -1;
    } else if (op == FIL_CMD_QUIT) {
      return 0;
    } else {
      fprintf(stderr, "kiwi_fil: unknown command 0x%02x\n", op);
      return -1;
    }
  }
}

static void usage(void) { fprintf(stderr, "usage: kiwi_fil [--gdb PORT] [--loop-range LO:HI] firmware.elf\n"); }

int main(int argc, char **argv) {
  const char *elf = NULL;
  int gdb_port = 0;
  uint32_t loop_lo = 0, loop_hi = UINT32_MAX;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--gdb") == 0 && i + 1 < argc) {
      gdb_port = atoi(argv[++i]);
    } else if (strcmp(argv[i], "--loop-range") == 0 && i + 1 < argc) {
      char *end;
      loop_lo = (uint32_t)strtoul(argv[++i], &end, 0);
      if (*end != ':') {
        usage();
        return 2;
      }
      loop_hi = (uint32_t)strtoul(end + 1, NULL, 0);
    } else if (argv[i][0] == '-') {
      usage();
      return 2;
    } else {
      elf = argv[i];
    }
  }
  if (!elf) {
    usage();
    return 2;
  }
  // stdout carries the protocol: keep it apart, and send anything else printed to stderr.
  fil_t *f = calloc(1, sizeof *f);
  f->proto_out = dup(STDOUT_FILENO);
  dup2(STDERR_FILENO, STDOUT_FILENO);
  if (fil_board_open(f, elf, gdb_port, loop_lo, loop_hi) != 0) return 1;
  fil_emit(f, FIL_REP_HELLO, FIL_WIRE_VERSION, 0, f->avr->frequency, 0);
  if (fil_flush(f) != 0) return 1;
  const int rc = serve(f);
  avr_terminate(f->avr);
  return rc == 0 ? 0 : 1;
}
