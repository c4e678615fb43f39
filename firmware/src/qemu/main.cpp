// Composition root of the qemu_m3 image (MPS2 AN385, Cortex-M3 in qemu-system-arm).
// For now it proves the harness: start-up, UART0 output, SysTick and the semihosting exit that
// ends QEMU with main's status. The controller (lib/miura_ctl) is wired here once its servo bus
// has a QEMU-side peer (UART1 to a host servo simulator).
#include <stdint.h>

#include "cmsdk_uart.h"
#include "qemu_hal.h"
#include "systick.h"

int main() {
    qemu::uart0_init(115200u);
    qemu::systick_start_cycles();
    qemu::Uart0Stream link;
    static const char kBanner[] = "miura qemu_m3: harness up\r\n";
    link.write(reinterpret_cast<const uint8_t*>(kBanner), sizeof kBanner - 1u);

    // A countdown of known length; with -icount the tick count is the same in every run.
    const uint32_t t0 = qemu::systick_now();
    for (volatile uint32_t i = 1000u; i != 0u; i = i - 1u) {
    }
    const uint32_t ticks = qemu::systick_elapsed(t0, qemu::systick_now());
    qemu::uart0_write("systick ticks for 1000 loop iterations: ");
    qemu::uart0_write_u32(ticks);
    qemu::uart0_write("\r\n");
    return ticks != 0u ? 0 : 1;
}
