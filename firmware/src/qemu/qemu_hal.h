// The HAL (lib/miura_hal) on the emulated MPS2 AN385: the SysTick millisecond clock and UART0 as
// the command link. The servo bus (UART1 to a host-side servo simulator) and storage come with
// the controller's composition root.
#pragma once

#include "cmsdk_uart.h"
#include "hal.h"
#include "systick.h"

namespace qemu {

// Needs systick_start_ms(); the cycle-counter mode gives no time base.
class SysTickClock final : public miura::Clock {
public:
    uint32_t now_ms() override { return systick_ms(); }
    uint32_t now_us() override { return systick_us(); }
};

class Uart0Stream final : public miura::ByteStream {
public:
    size_t read(uint8_t* buf, size_t max) override { return uart0_read(buf, max); }
    size_t write(const uint8_t* buf, size_t len) override {
        uart0_write(buf, len);  // polls TX-full: QEMU drains at once, a real UART at baud rate
        return len;
    }
    size_t available() override { return uart0_available(); }
};

}  // namespace qemu
