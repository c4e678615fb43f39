// Start-up code for the Cortex-M3 of the MPS2 AN385: vector table, reset handler (copy .data,
// zero .bss, run static constructors, call main) and fault handlers that report and stop QEMU.
// No crt0 from newlib: the images link with -nostartfiles so that the layout is this file's.
#include <stdint.h>

#include "cmsdk_uart.h"
#include "crt0.h"
#include "semihost.h"

extern "C" {
void Reset_Handler();
void Default_Handler();
void HardFault_Handler();
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void UART0RX_IRQHandler() __attribute__((weak, alias("Default_Handler")));
void UART1RX_IRQHandler() __attribute__((weak, alias("Default_Handler")));
}

namespace {

using Vector = void (*)();

constexpr int kExternalIrqs = 32;  // AN385 uses IRQ 0..31

struct VectorTable {
    uint32_t* stack_top;
    Vector core[15];
    Vector irq[kExternalIrqs];
};

[[noreturn]] void fault_stop(const char* what) {
    qemu::uart0_write("\r\n*** ");
    qemu::uart0_write(what);
    qemu::uart0_write(" ***\r\n");
    qemu::semihost_exit(3);
}

}  // namespace

extern "C" void Default_Handler() { fault_stop("unexpected interrupt"); }
extern "C" void HardFault_Handler() { fault_stop("hard fault"); }

__attribute__((section(".isr_vector"), used)) const VectorTable g_vectors = {
    __stack_top,
    {
        Reset_Handler,      // reset
        NMI_Handler,        // NMI (the watchdog's first expiry, cmsdk_wdog.cpp)
        HardFault_Handler,  // hard fault
        HardFault_Handler,  // memory management
        HardFault_Handler,  // bus fault
        HardFault_Handler,  // usage fault
        nullptr, nullptr, nullptr, nullptr,
        Default_Handler,  // SVCall
        Default_Handler,  // debug monitor
        nullptr,
        Default_Handler,  // PendSV
        SysTick_Handler,
    },
    {
        UART0RX_IRQHandler,  // IRQ 0: UART0 receive
        Default_Handler,     // IRQ 1: UART0 transmit (not enabled)
        UART1RX_IRQHandler,  // IRQ 2: UART1 receive
    },
};

extern "C" void Reset_Handler() { qemu::crt0_start(); }
