// Start-up code for the Cortex-M0 of the micro:bit (nRF51822) in QEMU: vector table, reset handler
// (copy .data, zero .bss, run static constructors, call main) and a fault handler that stops QEMU
// with status 3. Only the IK bench runs here, so no interrupt is used.
#include <stdint.h>

#include "semihost.h"

extern "C" {
extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_top[];
typedef void (*InitFn)();
extern InitFn __init_array_start[], __init_array_end[];

int main();
void Reset_Handler();
void Fault_Handler();
}

namespace {

using Vector = void (*)();

struct VectorTable {
    uint32_t* stack_top;
    Vector core[15];
};

}  // namespace

extern "C" void Fault_Handler() { qemu::semihost_exit(3); }

__attribute__((section(".isr_vector"), used)) const VectorTable g_vectors = {
    __stack_top,
    {
        Reset_Handler,  // reset
        Fault_Handler,  // NMI
        Fault_Handler,  // hard fault
        nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr,
        Fault_Handler,  // SVCall
        nullptr, nullptr,
        Fault_Handler,  // PendSV
        Fault_Handler,  // SysTick (never enabled with its interrupt here)
    },
};

extern "C" void Reset_Handler() {
    // Bounded by the linker's section symbols; nothing else runs before this.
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
    qemu::semihost_exit(main());
}
