# kiwi: `make demo` and `make test` on a fresh Debian machine; both install what they need.
# Firmware sources and flags come from platformio.ini (tools/pio_env.py), never from here.

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
BUILD := build
PIO_ENV = $(PYTHON) tools/pio_env.py

ARDUINO_AVR := /usr/share/arduino/hardware/arduino/avr
ARDUINO_CORE := $(ARDUINO_AVR)/cores/arduino
ARDUINO_VARIANT := $(ARDUINO_AVR)/variants/mega
# Debian's arduino-core-avr 1.8.7, as the Arduino IDE defines it.
ARDUINO_VERSION := 10807
DEBIAN_PACKAGES := gcc-avr avr-libc binutils-avr arduino-core-avr simavr libsimavr-dev libelf-dev pkg-config gdb-avr doctest-dev gcc g++ make chromium clang-14 libclang-rt-14-dev

# The build id IDENTIFY reports (tools/build_id.py, shared with PlatformIO's hook). The stamp
# changes with it, so that a new commit rebuilds the images that carry it.
BUILD_ID := $(shell $(PYTHON) tools/build_id.py)
BUILD_ID_STAMP := $(BUILD)/build-id
$(shell mkdir -p $(BUILD) && (echo $(BUILD_ID) | cmp -s - $(BUILD_ID_STAMP) || echo $(BUILD_ID) > $(BUILD_ID_STAMP)))

.PHONY: all deps venv firmware firmware-test fil fuzz-build fuzz fuzz-test test pytest demo bench bench-fil clean

all: firmware

# Debian packages: installed when missing and we are root; otherwise name what is missing.
deps:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages: $$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; \
	  else \
	    echo "missing Debian packages (run as root or: sudo apt-get install $$missing)"; exit 1; \
	  fi; \
	fi

venv: $(VENV)/.installed
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -e '.[test,firmware]'
	touch $@

# ---- AVR firmware: one image per environment of platformio.ini -------------------------------

# $(call avr_image,ENV) defines the rules that build build/ENV/firmware.{elf,hex}.
define avr_image
$(1)_DIR := $(BUILD)/$(1)
$(1)_MCU := $$(shell $(PIO_ENV) $(1) board_build.mcu)
$(1)_FCPU := $$(shell $(PIO_ENV) $(1) board_build.f_cpu)
$(1)_FLAGS := $$(shell $(PIO_ENV) $(1) build_flags)
$(1)_SRCS := $$(shell $(PIO_ENV) $(1) --list)
$(1)_BOARD := -mmcu=$$($(1)_MCU) -DF_CPU=$$($(1)_FCPU) -DARDUINO=$(ARDUINO_VERSION) -DARDUINO_AVR_MEGA2560 -DARDUINO_ARCH_AVR
$(1)_COMMON := $$($(1)_BOARD) -Os -ffunction-sections -fdata-sections -flto -I$(ARDUINO_CORE) -I$(ARDUINO_VARIANT)
$(1)_CXX := $$($(1)_COMMON) -fno-exceptions -fno-threadsafe-statics -DDECIMAL_DIG=__DECIMAL_DIG__
$(1)_OBJS := $$(patsubst %,$$($(1)_DIR)/%.o,$$($(1)_SRCS))

$$($(1)_DIR)/firmware/%.cpp.o: firmware/%.cpp $$(wildcard firmware/include/*.h firmware/src/avr/*.h) platformio.ini $(BUILD_ID_STAMP)
	@mkdir -p $$(@D)
	@echo "  AVR $$<"
	@avr-g++ $$($(1)_CXX) $$($(1)_FLAGS) -DKIWI_BUILD_ID=$(BUILD_ID)UL -Ifirmware/include -c $$< -o $$@

$$($(1)_DIR)/core.a: platformio.ini
	@mkdir -p $$($(1)_DIR)/core
	@for f in $(ARDUINO_CORE)/*.c; do avr-gcc $$($(1)_COMMON) -std=gnu11 -c $$$$f -o $$($(1)_DIR)/core/$$$$(basename $$$$f).o || exit 1; done
	@for f in $(ARDUINO_CORE)/*.cpp; do avr-g++ $$($(1)_CXX) -std=gnu++11 -c $$$$f -o $$($(1)_DIR)/core/$$$$(basename $$$$f).o || exit 1; done
	@for f in $(ARDUINO_CORE)/*.S; do avr-gcc $$($(1)_BOARD) -x assembler-with-cpp -flto -c $$$$f -o $$($(1)_DIR)/core/$$$$(basename $$$$f).o || exit 1; done
	@rm -f $$@ && avr-gcc-ar rcs $$@ $$($(1)_DIR)/core/*.o

$$($(1)_DIR)/firmware.elf: $$($(1)_OBJS) $$($(1)_DIR)/core.a
	@echo "  LINK $$@"
	@avr-gcc $$($(1)_BOARD) -Os -flto -fuse-linker-plugin -Wl,--gc-sections -o $$@ $$($(1)_OBJS) $$($(1)_DIR)/core.a -lm

$$($(1)_DIR)/firmware.hex: $$($(1)_DIR)/firmware.elf
	@avr-objcopy -O ihex -R .eeprom $$< $$@
endef

AVR_ENVS := megaatmega2560 megaatmega2560_115200 megaatmega2560_raw megaatmega2560_raw_confirm
$(foreach env,$(AVR_ENVS),$(eval $(call avr_image,$(env))))

firmware: deps $(foreach env,$(AVR_ENVS),$(BUILD)/$(env)/firmware.hex)
	@for env in $(AVR_ENVS); do \
	  echo "== $$env: $(BUILD)/$$env/firmware.hex"; \
	  avr-size -C --mcu=atmega2560 $(BUILD)/$$env/firmware.elf | grep -E 'Program|Data'; \
	done

# ---- Native unit tests of the portable core (the [env:native] of platformio.ini) -------------

NATIVE_FLAGS := $(shell $(PIO_ENV) native build_flags)
NATIVE_SRCS := $(shell $(PIO_ENV) native --list)
NATIVE_TEST_DIR := $(shell $(PIO_ENV) platformio test_dir)
NATIVE_TESTS := $(wildcard $(NATIVE_TEST_DIR)/test_core/*.cpp)
NATIVE_BIN := $(BUILD)/native/test_core
# The native tests also run under the address and undefined-behaviour sanitizers.
SANITIZE := -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all

$(NATIVE_BIN): $(NATIVE_SRCS) $(NATIVE_TESTS) $(wildcard firmware/include/*.h $(NATIVE_TEST_DIR)/test_core/*.h) platformio.ini
	@mkdir -p $(@D)
	g++ $(NATIVE_FLAGS) $(SANITIZE) -Ifirmware/include -I/usr/include/doctest $(NATIVE_SRCS) $(NATIVE_TESTS) -o $@

firmware-test: deps $(NATIVE_BIN)
	$(NATIVE_BIN)

# ---- Firmware in the loop: the AVR image under simavr (docs/firmware-in-the-loop.md) ---------

FIL_BIN := $(BUILD)/fil/kiwi_fil
FIL_SRCS := $(wildcard sim_device/fil/*.c)

$(FIL_BIN): $(FIL_SRCS) $(wildcard sim_device/fil/*.h)
	@mkdir -p $(@D)
	gcc -std=gnu11 -O2 -Wall -Wextra $$(pkg-config --cflags simavr) $(FIL_SRCS) -o $@ $$(pkg-config --libs simavr) -lelf -lutil

fil: deps $(FIL_BIN)

# ---- PlatformIO: `pio run` of every AVR env and `pio test -e native`, offline -----------------
# tools/pio_offline.py makes a PlatformIO core of local packages (Debian's toolchain, the platform
# sources) in build/pio-core and runs pio against it; a network attempt fails the run.
# tests/test_platformio_build.py then compares these images with the Makefile's (docs/firmware.md).

# The platform sources (platform-atmelavr v5.2.0, platform-native v1.2.1) live outside the tree.
# Beside the checkout where there is a copy, else the trimmed copy in the tree (tools/pio-platforms/README.md).
PIO_PLATFORMS ?= $(firstword $(patsubst %/platform-atmelavr,%,$(wildcard $(CURDIR)/../shared/platformio/platform-atmelavr)) tools/pio-platforms)
PIO_OFFLINE := $(VPY) tools/pio_offline.py --core $(BUILD)/pio-core --platforms $(PIO_PLATFORMS)

.PHONY: pio-test pio-clean

pio-test: deps venv
	$(PIO_OFFLINE) run $(foreach env,$(AVR_ENVS),-e $(env))
	$(PIO_OFFLINE) test -e native

# PlatformIO's build output; the offline core is in build/ and goes with it.
clean: pio-clean
pio-clean:
	rm -rf .pio
# ---- Fuzzing: libFuzzer on the portable core, the codec against the C++ parser (docs/fuzzing.md) --

# Debian's clang-14 (libclang-rt-14-dev has libFuzzer); one target per tests/fuzz/fuzz_*.cpp, each
# built from the [env:native] sources and flags, as the native tests are.
FUZZ_CXX := clang++-14
FUZZ_SRC_DIR := tests/fuzz
FUZZ_DIR := $(BUILD)/fuzz
FUZZ_TARGETS := $(patsubst $(FUZZ_SRC_DIR)/fuzz_%.cpp,%,$(wildcard $(FUZZ_SRC_DIR)/fuzz_*.cpp))
FUZZ_BINS := $(patsubst %,$(FUZZ_DIR)/fuzz_%,$(FUZZ_TARGETS))
FUZZ_FLAGS := -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_HEADERS := $(wildcard firmware/include/*.h $(FUZZ_SRC_DIR)/*.h $(NATIVE_TEST_DIR)/test_core/*.h)
# The firmware's parser as a shared library for the Python differential check (tests/codec_shim.py).
FUZZ_SHIM := $(FUZZ_DIR)/libkiwi_parser.so
# Seconds per target: make fuzz is the long run (make fuzz FUZZ_S=300), make test a short one.
FUZZ_S ?= 60
FUZZ_TEST_S ?= 10
# More options of tools/fuzz_run.py, e.g. FUZZ_ARGS=--fresh (corpora from the seeds alone).
FUZZ_ARGS ?=

$(FUZZ_DIR)/fuzz_%: $(FUZZ_SRC_DIR)/fuzz_%.cpp $(NATIVE_SRCS) $(FUZZ_HEADERS) platformio.ini
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(NATIVE_FLAGS) $(FUZZ_FLAGS) -Ifirmware/include -I$(NATIVE_TEST_DIR)/test_core -I$(FUZZ_SRC_DIR) $(NATIVE_SRCS) $< -o $@

$(FUZZ_SHIM): $(FUZZ_SRC_DIR)/parser_shim.cpp $(NATIVE_SRCS) $(wildcard firmware/include/*.h) platformio.ini
	@mkdir -p $(@D)
	g++ $(NATIVE_FLAGS) -O2 -shared -fPIC -Ifirmware/include $(NATIVE_SRCS) $< -o $@

fuzz-build: deps venv $(FUZZ_BINS) $(FUZZ_SHIM)
	@$(VPY) tools/fuzz_seeds.py $(FUZZ_DIR)

fuzz: fuzz-build
	$(VPY) tools/fuzz_run.py --seconds $(FUZZ_S) $(FUZZ_ARGS)

# Replays tests/fuzz/regressions/, then fuzzes each target briefly; a finding fails the test.
fuzz-test: fuzz-build
	$(VPY) tools/fuzz_run.py --seconds $(FUZZ_TEST_S) $(FUZZ_ARGS)

# ---- Everything ------------------------------------------------------------------------------

pytest: venv
	$(VPY) -m pytest -q tests

# The mutation check (tools/mutate.py, docs/testing.md): make test runs the quick few, make mutate all.
.PHONY: mutate mutate-quick
mutate: deps venv
	$(VPY) tools/mutate.py
mutate-quick: deps venv
	$(VPY) tools/mutate.py --quick

test: firmware-test firmware fil pio-test fuzz-test pytest mutate-quick

# The paper's two-obstacle experiment (Fig. 8) on the emulated robot, nominal and disturbed.
demo: firmware venv
	$(VPY) tools/protocol_budget.py
	$(VPY) -m host.cli demo --out out/demo
	$(VPY) -m host.cli demo --disturbed --out out/demo-disturbed
	$(VPY) -m host.cli demo --disturbed --room --out out/demo-room
	$(VPY) -m host.cli demo --disturbance combined+40% --room --out out/demo-room-strong
	@echo "to draw a track and watch the robot live: $(VENV)/bin/kiwi ui   (the web page, docs/ui.md)"

bench: venv
	$(VPY) tools/bench.py
	$(VPY) tools/bench_control.py
	$(VPY) tools/bench_planning.py

bench-fil: firmware fil venv
	$(VPY) tools/bench_fil.py

clean:
	rm -rf $(BUILD)
