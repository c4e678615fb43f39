#include "div64.h"

namespace miura {

namespace {

#if !defined(__AVR__)
// (hi * 2^32 + lo) / d for hi < d, so that the quotient fits 32 bits: long division in two
// 16-bit digits by the divisor normalised to its top bit (Knuth's algorithm D with a two-digit
// divisor, where the estimate's test on both digits is exact: no add-back step).
uint32_t narrow(uint32_t hi, uint32_t lo, uint32_t d) {
    const int s = __builtin_clz(d);
    d <<= s;
    const uint32_t dh = d >> 16, dl = d & 0xFFFFu;
    uint32_t rem = s == 0 ? hi : (hi << s) | (lo >> (32 - s));  // < d
    const uint32_t low = lo << s;
    uint32_t q = 0;
    for (int k = 1; k >= 0; --k) {
        const uint32_t digit = (low >> (16 * k)) & 0xFFFFu;
        uint32_t qd = rem / dh;
        uint32_t rh = rem - qd * dh;
        // The estimate is at most two above the digit.
        for (int n = 0; n < 2 && rh <= 0xFFFFu && (qd > 0xFFFFu || qd * dl > ((rh << 16) | digit)); ++n) {
            --qd;
            rh += dh;
        }
        rem = (rem << 16) + digit - qd * d;  // the true remainder, below d: exact modulo 2^32
        q = (q << 16) | qd;
    }
    return q;
}
#endif

}  // namespace

uint64_t udiv64(uint64_t a, uint64_t d) {
#if defined(__AVR__)
    return a / d;
#else
    if ((d >> 32) != 0) return a / d;
    const uint32_t d32 = static_cast<uint32_t>(d);
    const uint32_t hi = static_cast<uint32_t>(a >> 32), lo = static_cast<uint32_t>(a);
    if (hi == 0) return lo / d32;
    const uint32_t qh = hi / d32;
    return (static_cast<uint64_t>(qh) << 32) | narrow(hi - qh * d32, lo, d32);
#endif
}

int32_t div_round(int64_t num, uint32_t den) {
    const uint64_t mag = num < 0 ? 0u - static_cast<uint64_t>(num) : static_cast<uint64_t>(num);
    const uint32_t q = static_cast<uint32_t>(udiv64(mag + den / 2, den));  // as the cast to 32 bits
    return static_cast<int32_t>(num < 0 ? 0u - q : q);
}

}  // namespace miura
