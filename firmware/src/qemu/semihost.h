// Semihosting calls into QEMU (started with -semihosting-config enable=on,target=native): the
// only way a bare-metal image can end the emulator with an exit status.
#pragma once

#include <stdint.h>

namespace qemu {

[[noreturn]] inline void semihost_exit(int status) {
    // SYS_EXIT_EXTENDED (0x20) carries the status; plain SYS_EXIT on 32-bit ARM cannot.
    static volatile uint32_t block[2];
    block[0] = 0x20026u;  // ADP_Stopped_ApplicationExit
    block[1] = static_cast<uint32_t>(status);
    register uint32_t r0 __asm__("r0") = 0x20u;
    register volatile uint32_t* r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xab" : : "r"(r0), "r"(r1) : "memory");
    for (;;) {
        __asm__ volatile("wfi");
    }
}

}  // namespace qemu
