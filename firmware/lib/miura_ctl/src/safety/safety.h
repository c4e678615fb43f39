// Enable, fault latch and watchdog (protocol-core.md): nothing moves before enable; a fault
// is latched with its first reason and refuses motion until clear; the watchdog is armed
// while enabled and not faulted, fed by every well-formed request, and trips into the fault
// state with reason watchdog. Torque stays on through a fault: only disable releases it.
#pragma once

#include <stdint.h>

#include "ctl_types.h"

namespace miura {

class Safety {
public:
    void reset();

    void enable(uint32_t now_ms);
    void disable();
    // Latches reason (the first one wins until clear). True when this call tripped it.
    bool trip(FaultReason reason);
    void clear(uint32_t now_ms);
    void feed(uint32_t now_ms);
    // Whether the watchdog has run out (armed: enabled, not faulted, ms != 0).
    bool watchdog_due(uint32_t now_ms, uint16_t ms) const;
    // True once, when the watchdog runs out now (and latches the fault). ms = 0: off.
    bool watchdog(uint32_t now_ms, uint16_t ms);

    // ok, fault or disabled: whether motion may be commanded.
    Err motion_allowed() const;

    bool enabled() const { return enabled_; }
    bool faulted() const { return fault_ != FaultReason::none; }
    FaultReason fault() const { return fault_; }

private:
    bool enabled_ = false;
    FaultReason fault_ = FaultReason::none;
    uint32_t fed_ms_ = 0;
};

}  // namespace miura
