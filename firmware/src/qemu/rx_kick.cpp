#include "rx_kick.h"

#include <stdint.h>

namespace qemu {
namespace {

struct TimerRegs {
    volatile uint32_t ctrl;
    volatile uint32_t value;
    volatile uint32_t reload;
    volatile uint32_t intstatus;
};

TimerRegs* const kTimer0 = reinterpret_cast<TimerRegs*>(0x40000000u);
constexpr uint32_t kEnable = 1u << 0;
// Counts of the 25 MHz APB clock until the timer fires: 1 us, sooner than any other deadline.
constexpr uint32_t kKickCounts = 25u;

}  // namespace

void rx_kick() {
    // VALUE first, then EN: a one-shot timer that is enabled with a count of 0 stops with a
    // warning on QEMU's stderr instead of firing. Once expired it stays enabled, so the VALUE
    // write alone re-arms it; writing CTRL again is harmless and keeps the sequence one.
    kTimer0->value = kKickCounts;
    kTimer0->ctrl = kEnable;
}

}  // namespace qemu
