#include "safety.h"

namespace miura {

void Safety::reset() {
    enabled_ = false;
    fault_ = FaultReason::none;
    fed_ms_ = 0;
}

void Safety::enable(uint32_t now_ms) {
    enabled_ = true;
    fed_ms_ = now_ms;
}

void Safety::disable() { enabled_ = false; }

bool Safety::trip(FaultReason reason) {
    if (fault_ != FaultReason::none || reason == FaultReason::none) return false;
    fault_ = reason;
    return true;
}

void Safety::clear(uint32_t now_ms) {
    fault_ = FaultReason::none;
    fed_ms_ = now_ms;
}

void Safety::feed(uint32_t now_ms) { fed_ms_ = now_ms; }

bool Safety::watchdog_due(uint32_t now_ms, uint16_t ms) const {
    if (ms == 0 || !enabled_ || fault_ != FaultReason::none) return false;
    // Unsigned difference: correct across the 49-day wrap of the ms counter.
    return now_ms - fed_ms_ > ms;
}

bool Safety::watchdog(uint32_t now_ms, uint16_t ms) {
    return watchdog_due(now_ms, ms) && trip(FaultReason::watchdog);
}

Err Safety::motion_allowed() const {
    if (fault_ != FaultReason::none) return Err::fault;
    if (!enabled_) return Err::disabled;
    return Err::ok;
}

}  // namespace miura
