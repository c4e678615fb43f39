#include "systick.h"

namespace qemu {
namespace {

struct SysTickRegs {
    volatile uint32_t ctrl;
    volatile uint32_t load;
    volatile uint32_t val;
    volatile uint32_t calib;
};

SysTickRegs* const kSysTick = reinterpret_cast<SysTickRegs*>(0xE000E010u);
constexpr uint32_t kEnable = 1u << 0;
constexpr uint32_t kTickInt = 1u << 1;
constexpr uint32_t kProcessorClock = 1u << 2;
constexpr uint32_t kTicksPerMs = kCoreClockHz / 1000u;

volatile uint32_t g_ms = 0;
uint32_t g_last_us = 0;

// VAL reloads a moment before the tick interrupt is taken: read in between, with g_ms still at
// the last millisecond, the time would step back by up to 1 ms, and a caller's unsigned
// "now - then" would read ~71 minutes (a servo query timing out at once). The fallback below
// can lie behind an earlier reading too. So the clock holds still instead of going back (for
// the few microseconds until the interrupt runs); reading the pending bit (ICSR) instead costs
// two more register reads per call, which QEMU makes expensive. Only the main loop reads the
// clock, so no lock is needed.
uint32_t monotonic(uint32_t us) {
    if (static_cast<int32_t>(us - g_last_us) > 0) g_last_us = us;
    return g_last_us;
}

}  // namespace

void systick_start_cycles() {
    kSysTick->ctrl = 0;
    kSysTick->load = kSysTickMask;
    kSysTick->val = 0;  // any write clears the counter, which then reloads
    kSysTick->ctrl = kEnable | kProcessorClock;
}

void systick_start_ms() {
    kSysTick->ctrl = 0;
    g_ms = 0;
    g_last_us = 0;
    kSysTick->load = kTicksPerMs - 1u;
    kSysTick->val = 0;
    kSysTick->ctrl = kEnable | kTickInt | kProcessorClock;
}

uint32_t systick_now() { return kSysTick->val; }

uint32_t systick_ms() { return g_ms; }

uint32_t systick_us() {
    // Re-read when the tick interrupt lands between the two reads, so ms and VAL agree.
    for (int tries = 0; tries < 4; ++tries) {
        const uint32_t ms = g_ms;
        const uint32_t val = kSysTick->val;
        if (ms == g_ms) {
            return monotonic(ms * 1000u + (kTicksPerMs - 1u - val) / (kTicksPerMs / 1000u));
        }
    }
    return monotonic(g_ms * 1000u);
}

uint32_t systick_ticks() {
    for (int tries = 0; tries < 4; ++tries) {
        const uint32_t ms = g_ms;
        const uint32_t val = kSysTick->val;
        if (ms == g_ms) return ms * kTicksPerMs + (kTicksPerMs - 1u - val);
    }
    return g_ms * kTicksPerMs;
}

}  // namespace qemu

extern "C" void SysTick_Handler() { qemu::g_ms = qemu::g_ms + 1u; }
