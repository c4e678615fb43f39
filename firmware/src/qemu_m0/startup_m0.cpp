// Start-up code for the Cortex-M0 of the micro:bit (nRF51822) in QEMU: vector table, reset handler
// (copy .data, zero .bss, run static constructors, call main) and a fault handler that stops QEMU
// with status 3. Only the IK bench runs here, so no interrupt is used.
#include <stdint.h>

#include "crt0.h"
#include "semihost.h"

extern "C" {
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

extern "C" void Reset_Handler() { qemu::crt0_start(); }
