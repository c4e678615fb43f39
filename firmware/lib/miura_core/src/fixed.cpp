#include "fixed.h"

namespace miura {

bool fx_make_scale(uint64_t num, uint64_t den, int pow2, Scale* out) {
    if (num == 0 || den == 0 || den >= (static_cast<uint64_t>(1) << 62) || pow2 < -62 || pow2 > 62) {
        return false;
    }
    constexpr uint64_t lo = static_cast<uint64_t>(1) << 30;
    constexpr uint64_t hi = static_cast<uint64_t>(1) << 31;
    uint64_t mant = num / den;
    uint64_t rem = num % den;
    if (mant >= hi) {
        return false;  // would need a left shift; no scale of the firmware is that large
    }
    // Long division, one quotient bit per step, until the mantissa has 31 significant bits.
    // At most 30 + 62 steps: num >= 1 and den < 2^62.
    int frac = 0;
    while (mant < lo && frac < 94) {
        rem <<= 1;
        mant <<= 1;
        if (rem >= den) {
            rem -= den;
            mant |= 1;
        }
        ++frac;
    }
    if ((rem << 1) >= den) {
        ++mant;
        if (mant == hi) {
            mant >>= 1;
            --frac;
        }
    }
    const int shift = frac - pow2;
    if (shift < 0 || shift > 62) {
        return false;
    }
    out->mant = static_cast<int32_t>(mant);
    out->shift = shift;
    return true;
}

}  // namespace miura
