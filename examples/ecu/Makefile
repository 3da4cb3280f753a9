# Embedding example: build the generated filter as a static library and a 200 Hz loop program.
# Plain make and a C99 compiler; no Python, no CMake. Run from this folder: make && make run
CC       ?= gcc
GEN      ?= ../../generated
PREFIX   ?= slipguard_
# -ffp-contract=off: no fused multiply-add, so the results match the Python extension bit for
# bit (it is built with the same flags); drop it on an ECU if you accept last-bit differences.
CFLAGS   ?= -std=c99 -O2 -ffp-contract=off -Wall -Wextra -Werror -pedantic
BUILD    ?= build

all: $(BUILD)/lib$(PREFIX)filter.a $(BUILD)/ecu_loop

$(BUILD)/lib$(PREFIX)filter.a: $(GEN)/$(PREFIX)filter.c $(GEN)/$(PREFIX)filter.h
	mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -I$(GEN) -c $(GEN)/$(PREFIX)filter.c -o $(BUILD)/$(PREFIX)filter.o
	ar rcs $@ $(BUILD)/$(PREFIX)filter.o

$(BUILD)/ecu_loop: ecu_loop.c $(BUILD)/lib$(PREFIX)filter.a
	$(CC) $(CFLAGS) -I$(GEN) ecu_loop.c -L$(BUILD) -l$(PREFIX)filter -lm -o $@

run: all
	$(BUILD)/ecu_loop drive.csv $(BUILD)/commands.csv

clean:
	rm -rf $(BUILD)

.PHONY: all run clean
