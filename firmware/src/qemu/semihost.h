// Semihosting calls into QEMU (started with -semihosting-config enable=on,target=native): the
// only way a bare-metal image can end the emulator with an exit status, or reach a host file.
#pragma once

#include <stdint.h>

namespace qemu {

// One call: op in r0, its parameter block in r1; QEMU's answer in r0.
inline int32_t semihost_call(uint32_t op, const volatile uint32_t* params) {
    register uint32_t r0 __asm__("r0") = op;
    register const volatile uint32_t* r1 __asm__("r1") = params;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return static_cast<int32_t>(r0);
}

// The file operations of the ARM semihosting specification (SYS_OPEN modes: 1 "rb", 5 "wb").
enum : uint32_t { kSysOpen = 0x01, kSysClose = 0x02, kSysWrite = 0x05, kSysRead = 0x06 };
enum : uint32_t { kOpenReadBinary = 1, kOpenWriteBinary = 5 };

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
