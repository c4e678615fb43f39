#include "proto_num.h"

#include <string.h>

#include "fixed.h"

namespace miura {

namespace {

constexpr int kMaxDigits = 19;  // 10^19 - 1 < 2^64
constexpr int32_t kExpSat = 100000;

// Unsigned 128-bit integer in eight 16-bit limbs: 8- and 32-bit targets have no __int128, and a
// correctly rounded decimal -> Q3.28 conversion needs ~124 bits. 16-bit limbs keep every step in
// 32 bits (a limb product plus two limbs is below 2^32; a remainder below 10 joined to a limb
// below 2^20), where 32-bit limbs needed 64-bit products and divisions (libgcc calls on AVR).
struct U128 {
    uint16_t w[8];  // little-endian limbs
};

// The bytes themselves, not a >> 16 i: on AVR each of those shifts is a libgcc call.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "limbs_of reads a uint64_t's bytes in order");
void limbs_of(uint64_t a, uint16_t* x) {
    memcpy(x, &a, sizeof a);
}

U128 u128_mul(uint64_t a, uint64_t b) {
    uint16_t x[4], y[4];
    limbs_of(a, x);
    limbs_of(b, y);
    U128 r = {{0, 0, 0, 0, 0, 0, 0, 0}};
    for (int i = 0; i < 4; ++i) {
        uint32_t carry = 0;
        for (int j = 0; j < 4; ++j) {
            const uint32_t t = static_cast<uint32_t>(x[i]) * y[j] + r.w[i + j] + carry;
            r.w[i + j] = static_cast<uint16_t>(t);
            carry = t >> 16;
        }
        r.w[i + 4] = static_cast<uint16_t>(carry);
    }
    return r;
}

void u128_div10(U128* v) {
    uint32_t rem = 0;
    for (int i = 7; i >= 0; --i) {
        const uint32_t cur = (rem << 16) | v->w[i];
        v->w[i] = static_cast<uint16_t>(cur / 10);
        rem = cur % 10;
    }
}

bool u128_is_zero(const U128& v) {
    uint16_t any = 0;
    for (const uint16_t w : v.w) any |= w;
    return any == 0;
}

// In 32 bits: a sum that overflows lies beyond either bound, on b's side.
int32_t exp_add(int32_t a, int32_t b) {
    int32_t s;
    if (__builtin_add_overflow(a, b, &s)) return b > 0 ? kExpSat : -kExpSat;
    if (s > kExpSat) return kExpSat;
    if (s < -kExpSat) return -kExpSat;
    return s;
}

// Magnitude comparison of am * 10^ae (+ sticky) with a limit's bm * 10^be, bm <= 2^15 (ProtoDec):
// the side with the larger exponent is scaled by ten until it passes the other or the exponents
// meet. Each loop ends within 20 steps: a value that grows tenfold passes any other within them.
// Scaling a up would spread its sticky excess over many units of b's exponent, but a sticky a has
// 19 digits, more than any scaled bm: it is larger at the first step.
int cmp_abs(uint64_t am, int32_t ae, bool asticky, uint32_t bm, int32_t be) {
    if (am == 0) return bm != 0 ? -1 : (asticky ? 1 : 0);  // sticky only exists with a non-zero mantissa
    if (bm == 0) return 1;
    uint64_t bn = bm;
    if (ae >= be) {
        if (am > bm) return 1;
        // am <= bm <= 2^15 from here, and it grows only while it stays at most bm: 32 bits do.
        uint32_t a = static_cast<uint32_t>(am);
        for (int32_t d = ae - be; d > 0 && a <= bm; --d) a *= 10;
        am = a;
    } else {
        for (int32_t d = be - ae; d > 0; --d) {
            // bn > am is at least am + 1, beyond anything the sticky digits add to am.
            if (bn > am || bn > UINT64_MAX / 10) return -1;
            bn *= 10;
        }
    }
    if (am != bn) return am > bn ? 1 : -1;
    return asticky ? 1 : 0;
}

}  // namespace

bool proto_num_scan(const char* s, size_t n, ProtoNum* out) {
    size_t i = 0;
    ProtoNum r = {false, false, true, 0, 0};
    if (i < n && s[i] == '-') {
        r.neg = true;
        ++i;
    }
    if (i >= n || s[i] < '0' || s[i] > '9') return false;
    int kept = 0;
    // A digit within the first 19 significant ones (or a leading zero) joins the mantissa, and
    // in the fraction lowers the exponent; one beyond them raises it unless in the fraction.
    auto take = [&](char c, bool fraction) {
        const int d = c - '0';
        const bool counted = kept < kMaxDigits;
        if (!counted) {
            if (d != 0) r.sticky = true;
        } else if (kept != 0 || d != 0) {  // leading zeros carry no significance
            r.mant = r.mant * 10 + static_cast<uint64_t>(d);
            ++kept;
        }
        r.exp = exp_add(r.exp, (counted ? 0 : 1) - (fraction ? 1 : 0));
    };
    if (s[i] == '0') {
        ++i;
        if (i < n && s[i] >= '0' && s[i] <= '9') return false;  // leading zero
    } else {
        for (; i < n && s[i] >= '0' && s[i] <= '9'; ++i) take(s[i], false);
    }
    if (i < n && s[i] == '.') {
        r.integer = false;
        ++i;
        if (i >= n || s[i] < '0' || s[i] > '9') return false;
        for (; i < n && s[i] >= '0' && s[i] <= '9'; ++i) take(s[i], true);
    }
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        r.integer = false;
        ++i;
        bool eneg = false;
        if (i < n && (s[i] == '+' || s[i] == '-')) {
            eneg = s[i] == '-';
            ++i;
        }
        if (i >= n || s[i] < '0' || s[i] > '9') return false;
        int32_t e = 0;
        for (; i < n && s[i] >= '0' && s[i] <= '9'; ++i) {
            e = e * 10 + (s[i] - '0');
            if (e > kExpSat) e = kExpSat;
        }
        r.exp = exp_add(r.exp, eneg ? -e : e);
    }
    if (i != n) return false;
    if (r.mant == 0) {
        r.exp = 0;  // every zero is the same zero (-0 included)
        r.neg = false;
    }
    *out = r;
    return true;
}

int proto_num_cmp(const ProtoNum& a, const ProtoDec& b) {
    const bool aneg = a.neg && (a.mant != 0 || a.sticky);
    const bool bneg = b.mant < 0;
    const uint32_t bm = bneg ? static_cast<uint32_t>(-static_cast<int32_t>(b.mant)) : static_cast<uint32_t>(b.mant);
    if (aneg != bneg) {
        const bool bzero = bm == 0;
        const bool azero = a.mant == 0 && !a.sticky;
        if (azero && bzero) return 0;
        return aneg ? -1 : 1;
    }
    const int m = cmp_abs(a.mant, a.exp, a.sticky, bm, b.exp);
    return aneg ? -m : m;
}

bool proto_num_to_int(const ProtoNum& a, int64_t* out) {
    if (!a.integer || a.sticky || a.exp != 0) return false;  // exp != 0: more than 19 digits
    if (a.mant > static_cast<uint64_t>(INT64_MAX)) return false;
    const int64_t v = static_cast<int64_t>(a.mant);
    *out = a.neg ? -v : v;
    return true;
}

int32_t proto_num_to_fixed(const ProtoNum& a, ProtoUnit unit) {
    // value * scale = mant * 10^exp * K / 2^32 with K = 2^48 (mm) or round(pi/180 * 2^60) (deg).
    const uint64_t K = unit == ProtoUnit::mm ? (static_cast<uint64_t>(1) << 48) : 20122276272436452ULL;
    uint64_t mant = a.mant;
    int32_t exp = a.exp;
    if (a.sticky && mant <= (UINT64_MAX - 1) / 10) {
        mant = mant * 10 + 1;  // stands for the dropped digits: breaks ties the right way
        exp = exp_add(exp, -1);
    }
    if (mant == 0) return 0;
    const uint32_t sat = static_cast<uint32_t>(INT32_MAX) + 1;
    // Positive exponents only remain for numbers like 2e3: scale the mantissa up, saturating.
    for (; exp > 0; --exp) {
        if (mant > UINT64_MAX / 10 / 16) return a.neg ? INT32_MIN : INT32_MAX;
        mant *= 10;
    }
    U128 v = u128_mul(mant, K);
    // 10^39 exceeds 2^128 > v, so any larger divisor leaves zero.
    const int32_t divs = -exp > 39 ? 39 : -exp;
    for (int32_t i = 0; i < divs && !u128_is_zero(v); ++i) u128_div10(&v);
    // Round the Q.32 quotient: floor((v + 2^31) / 2^32), i.e. bits 32..63 plus bit 31, saturated
    // when anything is left above bit 63 or the sum carries into it. Flooring at each /10 is exact.
    const uint32_t up = v.w[1] >> 15;
    const uint32_t mid = v.w[2] | (static_cast<uint32_t>(v.w[3]) << 16);
    const uint16_t hi = v.w[4] | v.w[5] | v.w[6] | v.w[7];
    if (hi != 0 || (mid == UINT32_MAX && up != 0)) return a.neg ? INT32_MIN : INT32_MAX;
    const uint32_t q = mid + up;
    if (q >= sat) return a.neg ? INT32_MIN : INT32_MAX;
    const int32_t r = static_cast<int32_t>(q);
    return a.neg ? -r : r;
}

int64_t proto_fixed_to_micro(int32_t raw, ProtoUnit unit) {
    const bool neg = raw < 0;
    const uint64_t m = neg ? static_cast<uint64_t>(-static_cast<int64_t>(raw)) : static_cast<uint64_t>(raw);
    uint64_t r;
    if (unit == ProtoUnit::mm) {
        r = (m * 1000000ULL + 32768ULL) >> 16;
    } else {
        // micro-degrees = raw * (180e6/pi) / 2^28, the constant split as 57295779 + 8608093 / 2^24.
        const uint64_t n = m * 57295779ULL + ((m * 8608093ULL + (1ULL << 23)) >> 24);
        r = (n + (1ULL << 27)) >> 28;
    }
    return neg ? -static_cast<int64_t>(r) : static_cast<int64_t>(r);
}

size_t proto_fmt_int(char* buf, size_t cap, int64_t v) {
    char tmp[21];
    size_t n = 0;
    const bool neg = v < 0;
    uint64_t m = neg ? static_cast<uint64_t>(-(v + 1)) + 1 : static_cast<uint64_t>(v);
    do {
        tmp[n++] = static_cast<char>('0' + m % 10);
        m /= 10;
    } while (m != 0);
    const size_t len = n + (neg ? 1 : 0);
    if (len > cap) return 0;
    size_t o = 0;
    if (neg) buf[o++] = '-';
    while (n > 0) buf[o++] = tmp[--n];
    return len;
}

size_t proto_fmt_micro(char* buf, size_t cap, int64_t micro) {
    char tmp[26];
    const bool neg = micro < 0;
    uint64_t m = neg ? static_cast<uint64_t>(-(micro + 1)) + 1 : static_cast<uint64_t>(micro);
    const uint64_t ip = m / 1000000ULL;
    uint32_t frac = static_cast<uint32_t>(m % 1000000ULL);
    size_t o = 0;
    if (neg && m != 0) tmp[o++] = '-';
    o += proto_fmt_int(tmp + o, sizeof tmp - o, static_cast<int64_t>(ip));
    if (frac != 0) {
        int nd = 6;
        while (frac % 10 == 0) {
            frac /= 10;
            --nd;
        }
        tmp[o++] = '.';
        for (int i = nd - 1; i >= 0; --i) {
            tmp[o + static_cast<size_t>(i)] = static_cast<char>('0' + frac % 10);
            frac /= 10;
        }
        o += static_cast<size_t>(nd);
    }
    if (o > cap) return 0;
    for (size_t i = 0; i < o; ++i) buf[i] = tmp[i];
    return o;
}

}  // namespace miura
