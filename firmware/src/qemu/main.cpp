// Composition root of the qemu_m3 image (MPS2 AN385, Cortex-M3 in qemu-system-arm).
// For now it proves the harness: start-up, UART0 both ways (interrupt-driven receive), SysTick in
// both modes and the semihosting exit that ends QEMU with main's status. It echoes each received
// line and ends on "exit" or after kIdleMs without input. The controller (lib/miura_ctl) is wired
// here once its servo bus has a QEMU-side peer (UART1 to a host servo simulator).
#include <stdint.h>

#include "cmsdk_uart.h"
#include "qemu_hal.h"
#include "systick.h"

namespace {

constexpr uint32_t kIdleMs = 3000;
constexpr size_t kLineMax = 256;

void say(miura::ByteStream& link, const char* text) {
    size_t n = 0;
    while (n < kLineMax && text[n] != '\0') ++n;
    link.write(reinterpret_cast<const uint8_t*>(text), n);
}

}  // namespace

int main() {
    qemu::uart0_init(115200u);
    qemu::Uart0Stream link;
    say(link, "miura qemu_m3: harness up\r\n");

    // A countdown of known length; with -icount the tick count is the same in every run.
    qemu::systick_start_cycles();
    const uint32_t t0 = qemu::systick_now();
    for (volatile uint32_t i = 1000u; i != 0u; i = i - 1u) {
    }
    const uint32_t ticks = qemu::systick_elapsed(t0, qemu::systick_now());
    say(link, "systick ticks for 1000 loop iterations: ");
    qemu::uart0_write_u32(ticks);
    say(link, "\r\n");

    qemu::systick_start_ms();
    qemu::SysTickClock clock;
    uint8_t line[kLineMax];
    size_t len = 0;
    uint32_t last_input = clock.now_ms();
    while (clock.now_ms() - last_input < kIdleMs) {
        uint8_t byte;
        if (link.read(&byte, 1) == 0u) {
            qemu::uart0_wait_rx();  // the 1 ms tick wakes it too, so the idle timeout runs
            continue;
        }
        last_input = clock.now_ms();
        if (byte == '\r') continue;
        if (byte != '\n') {
            if (len < kLineMax) line[len++] = byte;
            continue;
        }
        if (len == 4 && line[0] == 'e' && line[1] == 'x' && line[2] == 'i' && line[3] == 't') {
            say(link, "bye\r\n");
            return 0;
        }
        say(link, "echo: ");
        link.write(line, len);
        say(link, "\r\n");
        len = 0;
    }
    say(link, "idle, stopping\r\n");
    return qemu::uart0_dropped() == 0u ? 0 : 1;
}
