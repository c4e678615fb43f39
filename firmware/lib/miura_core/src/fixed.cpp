#include "fixed.h"

namespace miura {

bool fx_make_scale(uint64_t num, uint64_t den, int pow2, Scale* out) {
    if (num == 0 || den == 0 || den >= (static_cast<uint64_t>(1) << 62) || pow2 < -62 || pow2 > 62) {
        return false;
    }
    constexpr uint32_t lo = static_cast<uint32_t>(1) << 30;
    constexpr uint32_t hi = static_cast<uint32_t>(1) << 31;
    const uint64_t whole = num / den;
    uint64_t rem = num % den;
    if (whole >= hi) {
        return false;  // would need a left shift; no scale of the firmware is that large
    }
    // Below 2^31 from here on: 32-bit steps, not 64-bit ones (libgcc calls on AVR).
    uint32_t mant = static_cast<uint32_t>(whole);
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

// |v| / 10^6 = (|v| >> 6) / 15625, and for n < 2^58 floor(n / 15625) = floor(n m / 2^72) with
// m = ceil(2^72 / 15625), because m 15625 - 2^72 < 2^14 (Granlund and Montgomery 1994, theorem
// 4.2 with N = 58, l = 14).
int64_t fx_div_million(int64_t v) {
    constexpr uint64_t m = 302231454903657294ull;  // ceil(2^72 / 15625)
    const uint64_t n = (v < 0 ? 0u - static_cast<uint64_t>(v) : static_cast<uint64_t>(v)) >> 6;
    // The high 64 bits of n m, from 32-bit halves (32 x 32 -> 64 multiplies only).
    const uint64_t nl = static_cast<uint32_t>(n), nh = n >> 32;
    const uint64_t ml = static_cast<uint32_t>(m), mh = m >> 32;
    const uint64_t ll = nl * ml, lh = nl * mh, hl = nh * ml, hh = nh * mh;
    const uint64_t mid = (ll >> 32) + static_cast<uint32_t>(lh) + static_cast<uint32_t>(hl);
    const uint64_t hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
    const uint64_t q = hi >> 8;
    return v < 0 ? -static_cast<int64_t>(q) : static_cast<int64_t>(q);
}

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

uint64_t fx_udiv64(uint64_t a, uint64_t b) {
#if defined(__AVR__)
    return a / b;  // no hardware divide to build on: libgcc's division is the shortest code
#else
    if ((b >> 32) != 0) return a / b;
    const uint32_t d32 = static_cast<uint32_t>(b);
    const uint32_t hi = static_cast<uint32_t>(a >> 32), lo = static_cast<uint32_t>(a);
    if (hi == 0) return lo / d32;
    const uint32_t qh = hi / d32;
    return (static_cast<uint64_t>(qh) << 32) | narrow(hi - qh * d32, lo, d32);
#endif
}

int32_t fx_div_round(int64_t num, uint32_t den) {
    const uint64_t mag = num < 0 ? 0u - static_cast<uint64_t>(num) : static_cast<uint64_t>(num);
    const uint32_t q = static_cast<uint32_t>(fx_udiv64(mag + den / 2, den));  // as the cast to 32 bits
    return static_cast<int32_t>(num < 0 ? 0u - q : q);
}

}  // namespace miura
