# Embedding example: build the generated filter as a static library and a 200 Hz loop program.
# Plain make and a C99 compiler; no Python, no CMake. Run from this folder: make && make run
CC       ?= gcc
GEN      ?= ../../generated
PREFIX   ?= slipguard_
# -ffp-contract=off: no fused multiply-add, so the results match the Python extension bit for
# bit (it is built with the same flags); drop it on an ECU if you accept last-bit differences.
CFLAGS   ?= -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -pedantic
BUILD    ?= build

all: $(BUILD)/lib$(PREFIX)filter.a $(BUILD)/ecu_loop $(BUILD)/ecu_loop_fa

$(BUILD)/lib$(PREFIX)filter.a: $(GEN)/$(PREFIX)filter.c $(GEN)/$(PREFIX)filter.h
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -I$(GEN) -c $(GEN)/$(PREFIX)filter.c -o $(BUILD)/$(PREFIX)filter.o
	ar rcs $@ $(BUILD)/$(PREFIX)filter.o

$(BUILD)/ecu_loop: ecu_loop.c $(BUILD)/lib$(PREFIX)filter.a
	$(CC) $(CFLAGS) -I$(GEN) ecu_loop.c -L$(BUILD) -l$(PREFIX)filter -lm -o $@

run: all
	$(BUILD)/ecu_loop drive.csv $(BUILD)/commands.csv

# the friction-aware filter (its estimator and the scheduled filter it calls) in the same loop
FA_SRCS  := $(GEN)/$(PREFIX)fa_filter.c $(GEN)/$(PREFIX)est_filter.c $(GEN)/$(PREFIX)sched_filter.c
$(BUILD)/ecu_loop_fa: ecu_loop.c $(FA_SRCS)
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -DECU_FRICTION_AWARE -I$(GEN) ecu_loop.c $(FA_SRCS) -lm -o $@

run-fa: $(BUILD)/ecu_loop_fa
	$(BUILD)/ecu_loop_fa drive.csv $(BUILD)/commands-fa.csv

clean:
	rm -rf $(BUILD)

# ---- 32-bit ARM: make cross (bare-metal objects, sizes, stack), make qemu (run under emulation)
# Debian packages: gcc-arm-none-eabi libnewlib-arm-none-eabi (cross), gcc-arm-linux-gnueabihf
# qemu-user (qemu); the top-level `make cross` installs them. Checks and tables: armcheck.py
# (Python 3, standard library only).
STRICT   := -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wdouble-promotion \
            -ffp-contract=off -O2
# every committed build: the default vehicle file's (the look-ahead method), the one-step filter's
# (slipguard_bounded_*), the paper's, the published cars' (vehicles/cars/: bmw320i_*, escort_*)
DOUBLES  := slipguard_filter slipguard_sched_filter slipguard_est_filter slipguard_fa_filter \
            slipguard_bounded_filter slipguard_bounded_sched_filter slipguard_bounded_est_filter \
            slipguard_bounded_fa_filter slipguard_paper_filter \
            bmw320i_filter bmw320i_sched_filter bmw320i_est_filter bmw320i_fa_filter \
            escort_filter escort_sched_filter escort_est_filter escort_fa_filter
FLOATS   := slipguard_f32_filter slipguard_f32_est_filter slipguard_bounded_f32_filter \
            slipguard_bounded_f32_est_filter
XCC      ?= arm-none-eabi-gcc
LCC      ?= arm-linux-gnueabihf-gcc
QEMU     ?= qemu-arm
PYTHON3  ?= python3
XBUILD   ?= $(BUILD)/arm
# target name = -mcpu/-mfpu; each builds the listed filters (hard float, the FPU's own ABI)
empty    :=
plus     = $(subst $(empty) $(empty),+,$(strip $(1)))
CROSS_TARGETS := cortex-m7/fpv5-d16:$(call plus,$(DOUBLES)) \
                 cortex-m7/fpv5-sp-d16:$(call plus,$(FLOATS)) \
                 cortex-r5/vfpv3-d16:$(call plus,$(DOUBLES) $(FLOATS)) \
                 cortex-r52/fp-armv8:$(call plus,$(DOUBLES) $(FLOATS))
# the 32-bit ARM Linux build run under qemu-arm: Debian armhf's baseline (ARMv7-A, Thumb-2)
# with the Cortex-R5's FPU, static so that qemu-arm needs no sysroot
LFLAGS   := -march=armv7-a -mfpu=vfpv3-d16 -mfloat-abi=hard -static
FILTER_SRCS := $(foreach f,$(DOUBLES) $(FLOATS),$(GEN)/$(f).c)
GOLDEN_C := ../../tests/c/golden.c

cross:
	@command -v $(XCC) >/dev/null || { echo "cross: $(XCC) not found (Debian gcc-arm-none-eabi" \
	  "libnewlib-arm-none-eabi; the top-level make cross installs it)"; exit 1; }
	@set -e; for t in $(CROSS_TARGETS); do \
	  cpu=$${t%%/*}; rest=$${t#*/}; fpu=$${rest%%:*}; filters=$$(echo $${rest#*:} | tr + ' '); \
	  d=$(XBUILD)/$$cpu-$$fpu; mkdir -p $$d; \
	  for f in $$filters; do \
	    $(XCC) $(STRICT) -mcpu=$$cpu -mfpu=$$fpu -mfloat-abi=hard -fstack-usage -fcallgraph-info=su \
	      -I$(GEN) -c $(GEN)/$$f.c -o $$d/$$f.o; \
	  done; \
	done
	@$(PYTHON3) armcheck.py sizes --tools $(XCC:%gcc=%) $(XBUILD)/cortex-*

qemu: qemu-tool $(BUILD)/ecu_loop $(BUILD)/vectors $(XBUILD)/linux/ecu_loop $(XBUILD)/linux/vectors
	@$(PYTHON3) armcheck.py qemu --qemu $(QEMU) --host $(BUILD) --arm $(XBUILD)/linux \
	  --drive drive.csv --golden ../../tests/golden

$(BUILD)/vectors: vectors.c $(FILTER_SRCS) $(wildcard $(GOLDEN_C))
	mkdir -p $(BUILD)
	$(CC) $(STRICT) -I$(GEN) vectors.c $(FILTER_SRCS) -lm -o $@
	@if [ -f $(GOLDEN_C) ]; then $(CC) $(STRICT) -I$(GEN) $(GOLDEN_C) $(FILTER_SRCS) \
	  $(GEN)/slipguard_plant.c $(GEN)/slipguard_two_track.c -lm -o $(BUILD)/golden; fi

$(XBUILD)/linux/vectors: vectors.c $(FILTER_SRCS) $(wildcard $(GOLDEN_C))
	@command -v $(LCC) >/dev/null || { echo "qemu: $(LCC) not found (Debian" \
	  "gcc-arm-linux-gnueabihf; the top-level make cross installs it)"; exit 1; }
	mkdir -p $(XBUILD)/linux
	$(LCC) $(STRICT) $(LFLAGS) -I$(GEN) vectors.c $(FILTER_SRCS) -lm -o $@
	@if [ -f $(GOLDEN_C) ]; then $(LCC) $(STRICT) $(LFLAGS) -I$(GEN) $(GOLDEN_C) \
	  $(FILTER_SRCS) $(GEN)/slipguard_plant.c $(GEN)/slipguard_two_track.c -lm \
	  -o $(XBUILD)/linux/golden; fi

qemu-tool:
	@command -v $(QEMU) >/dev/null || { echo "qemu: $(QEMU) not found (Debian qemu-user; the" \
	  "top-level make cross installs it)"; exit 1; }

# the loop program with the host build's flags, on the ARM
$(XBUILD)/linux/ecu_loop: ecu_loop.c $(GEN)/$(PREFIX)filter.c $(GEN)/$(PREFIX)filter.h
	@command -v $(LCC) >/dev/null || { echo "qemu: $(LCC) not found"; exit 1; }
	mkdir -p $(XBUILD)/linux
	$(LCC) $(CFLAGS) $(LFLAGS) -I$(GEN) ecu_loop.c $(GEN)/$(PREFIX)filter.c -lm -o $@

.PHONY: all run run-fa clean cross qemu qemu-tool
