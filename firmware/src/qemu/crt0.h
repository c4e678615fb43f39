// The C runtime start shared by the emulated Cortex-M images (M3 of the MPS2 AN385, M0 of the
// micro:bit): copy .data, zero .bss, run the static constructors, call main and stop QEMU with its
// status. The images link with -nostartfiles so that the layout is their linker script's.
#pragma once

#include <stdint.h>

#include "semihost.h"

extern "C" {
extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_top[];
typedef void (*InitFn)();
extern InitFn __init_array_start[], __init_array_end[];

int main();
}

namespace qemu {

// Bounded by the linker's section symbols; nothing else runs before this.
[[noreturn]] inline void crt0_start() {
    uint32_t* src = __data_load;
    for (uint32_t* dst = __data_start; dst < __data_end;) {
        *dst++ = *src++;
    }
    for (uint32_t* dst = __bss_start; dst < __bss_end;) {
        *dst++ = 0u;
    }
    for (InitFn* fn = __init_array_start; fn < __init_array_end; ++fn) {
        (*fn)();
    }
    semihost_exit(main());
}

}  // namespace qemu
