/* simavr's .mmcu section of tools/bench/ik_avr_run.cpp (a C-only header): the core and clock. */
#include <avr/io.h>

#include "avr_mcu_section.h"

AVR_MCU(16000000, "atmega2560");
