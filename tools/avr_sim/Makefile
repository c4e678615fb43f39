# The simulated Mega 2560 board (avr_sim.c) on Debian's simavr (libsimavr-dev).
#   make -C tools/avr_sim OUT=DIR    builds DIR/miura_avr_sim (default: build/avr_sim)
OUT ?= ../../build/avr_sim
CFLAGS ?= -O2 -g
CFLAGS += -std=gnu11 -Wall -Wextra -Werror $(shell pkg-config --cflags simavr 2>/dev/null)
LDLIBS = -lsimavr -lpthread -lutil

$(OUT)/miura_avr_sim: avr_sim.c Makefile
	@mkdir -p $(OUT)
	$(CC) $(CFLAGS) -o $@ avr_sim.c $(LDLIBS)
