#include "fixmath.h"

#include "fixmath_poly.h"
#include "miura_rom.h"

namespace miura {

#if defined(__AVR__)
int32_t poly::horner_rom(const int64_t* c, int n, int32_t t) {
    int32_t acc = static_cast<int32_t>(rom_get(c[n - 1]) >> 30);
    for (int k = n - 2; k >= 0; --k) acc = fx_narrow_shift(rom_get(c[k]) + static_cast<int64_t>(acc) * t, 30);
    return acc;
}
#endif

namespace {

// 1/sqrt(M) over each sixteenth [i/16, (i+1)/16) of M (entries 4..15: M >= 1/4), Q2.30, chosen as
// 2 / (sqrt(lo) + sqrt(hi)) so the seed is within 5.6%; three Newton steps then reach 2e-9.
constexpr uint32_t kRsqrtSeed[16] MIURA_ROM = {0,          0,          0,          0,
                                     2027808486, 1833279004, 1685874034, 1569173291,
                                     1473799776, 1393954487, 1325831753, 1266816279,
                                     1215043330, 1169142594, 1128081402, 1091064748};

constexpr uint32_t kQ30One = static_cast<uint32_t>(1) << 30;  // not 1u: 16-bit unsigned on AVR

}  // namespace

uint32_t fx_sqrt_u64(uint64_t v) {
    if (v == 0) {
        return 0;
    }
    // Normalise by an even shift so that M = m32 / 2^32 lies in [1/4, 1): sqrt(v) = sqrt(M) 2^32 >> lz/2.
    const int lz = __builtin_clzll(v) & ~1;
    const uint32_t m32 = static_cast<uint32_t>((v << lz) >> 32);
    uint32_t y = rom_get(kRsqrtSeed[m32 >> 28]);  // ~1/sqrt(M), Q2.30
    for (int i = 0; i < 3; ++i) {
        // y <- y (3 - M y^2) / 2
        const uint32_t my = static_cast<uint32_t>((static_cast<uint64_t>(m32) * y) >> 32);
        const uint32_t myy = static_cast<uint32_t>((static_cast<uint64_t>(my) * y) >> 30);
        y = static_cast<uint32_t>((static_cast<uint64_t>(y) * (3u * kQ30One - myy)) >> 31);
    }
    // sqrt(M) = M / sqrt(M) in Q0.32; within a few units of the truth, fixed exactly below.
    const uint64_t root32 = (static_cast<uint64_t>(m32) * y) >> 30;
    uint64_t r = root32 >> (lz / 2);
    if (r > 0xFFFFFFFFu) {
        r = 0xFFFFFFFFu;
    }
    // The truncations above leave r within +-4 of floor(sqrt(v)); six steps each way is ample.
    for (int i = 0; i < 6 && r * r > v; ++i) {
        --r;
    }
    for (int i = 0; i < 6 && r < 0xFFFFFFFFu && (r + 1) * (r + 1) <= v; ++i) {
        ++r;
    }
    return static_cast<uint32_t>(r);
}

uint32_t fx_hypot(int32_t x, int32_t y) {
    const int64_t xx = static_cast<int64_t>(x) * x;
    const int64_t yy = static_cast<int64_t>(y) * y;
    const uint64_t v = static_cast<uint64_t>(xx) + static_cast<uint64_t>(yy);  // <= 2^63
    const uint32_t r = fx_sqrt_u64(v);
    // (r + 1/2)^2 = r^2 + r + 1/4: round up when v exceeds r^2 + r.
    const uint64_t r64 = r;
    return v - r64 * r64 > r64 ? r + 1 : r;
}

bool fx_hypot_shifted(int32_t x, int32_t y, int k, uint32_t* out) {
    if (k < 0 || k > 15) return false;
    const uint64_t v = static_cast<uint64_t>(static_cast<int64_t>(x) * x) +
                       static_cast<uint64_t>(static_cast<int64_t>(y) * y);
    // sqrt(v) 2^k >= 2^31 exactly when v >= 2^(62 - 2k); below that, v << 2k cannot overflow.
    if ((v >> (62 - 2 * k)) != 0) return false;
    const uint64_t w = v << (2 * k);
    const uint64_t r = fx_sqrt_u64(w);
    const uint64_t rr = w - r * r > r ? r + 1 : r;
    if (rr > INT32_MAX) return false;
    *out = static_cast<uint32_t>(rr);
    return true;
}

namespace {

// 1/sqrt(M) on each sixteenth [i/16, (i+1)/16) of M in [1/4, 1) (entries i = 4..15), as the line
// y = A_i - B_i (16 M - i): B_i is the drop 1/sqrt(lo) - 1/sqrt(hi) across the segment and A_i is
// 1/sqrt(lo) less half the chord's largest gap above the convex curve, so the seed is within
// 0.25 %; two Newton steps then reach 1.3e-10. Q2.30.
constexpr uint32_t kRsqrtLineA[12] MIURA_ROM = {2142744096, 1917908552, 1751533982, 1622032869,
                                                1517541484, 1430930195, 1357623213, 1294531690,
                                                1239485295, 1190908574, 1147626556, 1108742738};
constexpr uint32_t kRsqrtLineB[12] MIURA_ROM = {226715881, 167354711, 130068006, 104844801,
                                                86844485,  73467852,  63206549,  55131102,
                                                48640661,  43331307,  38922506,  35213963};

// sqrt(x / 2) in Q1.30 for x in Q1.30, 0 < x < 2^31, within 2 LSB: the half-angle root of fx_asin,
// without fx_sqrt_u64's exact 64-bit correction (half the instructions).
uint32_t root_of_half(uint32_t x) {
    // x 2^29 = M 2^(61 - lz) with M = (x << lz) / 2^32 in [1/4, 1) and lz odd, so the root is
    // sqrt(M) 2^((61 - lz) / 2) exactly.
    const int lz = (fx_clz32(x) - 1) | 1;
    const uint32_t m = x << lz;
    const uint32_t i = (m >> 28) - 4;
    const uint32_t pos = m << 4;  // position within the segment, Q0.32
    uint32_t y = rom_get(kRsqrtLineA[i]) -
                 static_cast<uint32_t>((static_cast<uint64_t>(rom_get(kRsqrtLineB[i])) * pos) >> 32);
    for (int k = 0; k < 2; ++k) {
        // y <- y (3 - M y^2) / 2
        const uint32_t my = static_cast<uint32_t>((static_cast<uint64_t>(m) * y) >> 32);
        const uint32_t myy = static_cast<uint32_t>((static_cast<uint64_t>(my) * y) >> 30);
        y = static_cast<uint32_t>((static_cast<uint64_t>(y) * (3u * kQ30One - myy)) >> 31);
    }
    const uint32_t root = static_cast<uint32_t>((static_cast<uint64_t>(m) * y) >> 32);  // sqrt(M), Q2.30
    const int sh = (lz - 1) / 2;
    return sh == 0 ? root : (root + (static_cast<uint32_t>(1) << (sh - 1))) >> sh;
}

// atan(num / den) for 0 <= num <= den, den > 0, with the pieces fx_arc reuses: r = num / den and
// t = r^2 (Q2.30), p = atan(r) / r (Q2.30), a = atan(r) (Q2.30, two bits beyond qang_t).
struct AtanParts {
    int32_t t;
    int32_t p;
    uint32_t a;
};

AtanParts atan_of_ratio(uint32_t num, uint32_t den) {
    const int sh = fx_clz32(den);
    den <<= sh;  // D = den / 2^32 in [1/2, 1)
    num <<= sh;  // num <= den
    // 1/D in Q2.30: a 16-bit quotient (hardware UDIV), then one Newton step to 30 bits.
    uint32_t rec = (0xFFFFFFFFu / (den >> 16)) << 14;
    const uint32_t drec = static_cast<uint32_t>((static_cast<uint64_t>(den) * rec) >> 32);
    rec = static_cast<uint32_t>((static_cast<uint64_t>(rec) * (2u * kQ30One - drec)) >> 30);
    uint32_t r = static_cast<uint32_t>((static_cast<uint64_t>(num) * rec) >> 32);  // Q2.30 in [0, 1]
    if (r > kQ30One) {
        r = kQ30One;
    }
    AtanParts out;
    out.t = fx_narrow_shift(static_cast<int64_t>(static_cast<uint64_t>(r) * r), 30);
    out.p = poly::horner(poly::kAtanW, out.t);
    // r * p is Q4.60; >> 30 gives Q2.30 (atan(r) <= pi/4).
    out.a = static_cast<uint32_t>((static_cast<uint64_t>(r) * static_cast<uint32_t>(out.p) + (kQ30One >> 1)) >> 30);
    return out;
}

uint32_t magnitude(int32_t v) {
    return v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
}

constexpr uint32_t kQ30HalfPi = 1686629713u;  // round(pi/2 * 2^30)
constexpr uint32_t kQ30Pi = 3373259426u;      // round(pi * 2^30)

// |atan2(y, x)| in Q2.30 (unsigned: up to pi) given a = atan(min / max) of the magnitudes.
uint32_t atan2_magnitude(uint32_t a, bool steep, int32_t x) {
    if (steep) {
        a = kQ30HalfPi - a;
    }
    return x < 0 ? kQ30Pi - a : a;
}

// The signed Q3.28 angle of a magnitude from atan2_magnitude.
qang_t signed_angle(uint32_t mag30, int32_t y) {
    const qang_t a = static_cast<qang_t>((mag30 + 2u) >> 2);
    return y < 0 ? -a : a;
}

}  // namespace

qang_t fx_atan2(int32_t y, int32_t x) {
    const uint32_t ax = magnitude(x);
    const uint32_t ay = magnitude(y);
    if (ax == 0 && ay == 0) {
        return 0;
    }
    const bool steep = ay > ax;
    return signed_angle(atan2_magnitude(atan_of_ratio(steep ? ax : ay, steep ? ay : ax).a, steep, x), y);
}

FxArc fx_arc(int32_t x, int32_t y) {
    const uint32_t ax = magnitude(x);
    const uint32_t ay = magnitude(y);
    FxArc out{0, 0, 0};
    if (ax == 0 && ay == 0) {
        return out;
    }
    // Here the angle is measured from +y: atan2(x, y), so "steep" is |x| > |y|.
    const bool steep = ax > ay;
    out.den = steep ? ax : ay;
    const AtanParts at = atan_of_ratio(steep ? ay : ax, out.den);
    const uint32_t mag = atan2_magnitude(at.a, steep, y);  // |u|, Q2.30
    out.u = signed_angle(mag, x);
    const uint32_t one_plus_t = kQ30One + static_cast<uint32_t>(at.t);  // Q2.30, in [1, 2]
    if (steep) {
        // (1 + t) |u|: Q2.30 times Q2.30, >> 31 gives Q3.29 (below 2 pi).
        out.f = static_cast<uint32_t>((static_cast<uint64_t>(one_plus_t) * mag + kQ30One) >> 31);
    } else if (y > 0) {
        // (1 + t) atan(r)/r: the same formats.
        out.f = static_cast<uint32_t>((static_cast<uint64_t>(one_plus_t) * static_cast<uint32_t>(at.p) + kQ30One) >> 31);
    }
    return out;
}

namespace {

// |a| reduced to r = |a| - k pi/2 in Q2.30 (|r| <= pi/4, rounded) and t = r^2, the polynomials'
// argument. On |a|, so that sin is exactly odd and cos exactly even (mirror symmetry of the FK).
struct Reduced {
    int64_t k;  // quadrant
    int32_t r;
    int32_t t;
};

Reduced reduce(qang_t a_in) {
    const int64_t a = a_in < 0 ? -static_cast<int64_t>(a_in) : a_in;
    Reduced out;
    // Quadrant k = round(a / (pi/2)) via 2/pi in Q0.32; remainder in Q.60 so that k * pi/2 is exact.
    out.k = fx_rshift_round(a * 2734261102LL, 60);
    // a 2^32 reaches 2^63 for a = 2^31; the difference is small, so form it modulo 2^64.
    const int64_t r60 = static_cast<int64_t>((static_cast<uint64_t>(a) << 32) -
                                             static_cast<uint64_t>(out.k) * static_cast<uint64_t>(QANG60_HALF_PI));
    out.r = fx_narrow_shift(r60 + (static_cast<int64_t>(1) << 29), 30);  // Q2.30, rounded
    out.t = fx_narrow_shift(static_cast<int64_t>(out.r) * out.r, 30);
    return out;
}

// sin of a_in, and its cos when c is not null, from the polynomials the quadrant needs: one for
// the sine alone (the servo loop's half-angle sines, every finger every tick), both for the pair.
// One body for both, so that fx_sin is fx_sincos' sine bit for bit.
__attribute__((noinline)) q30_t sin_cos(qang_t a_in, q30_t* c) {
    const Reduced x = reduce(a_in);
    const bool odd = (x.k & 1) != 0;
    const int32_t sr = c != nullptr || !odd
                           ? static_cast<int32_t>(fx_rshift_round(static_cast<int64_t>(x.r) * poly::horner(poly::kSinW, x.t), 30))
                           : 0;
    const int32_t cr = c != nullptr || odd ? poly::horner(poly::kCosW, x.t) : 0;
    q30_t sv;
    switch (static_cast<int>(x.k & 3)) {
        case 0: sv = sr;  if (c) *c = cr;  break;
        case 1: sv = cr;  if (c) *c = -sr; break;
        case 2: sv = -sr; if (c) *c = -cr; break;
        default: sv = -cr; if (c) *c = sr; break;
    }
    return a_in < 0 ? -sv : sv;
}

}  // namespace

void fx_sincos(qang_t a_in, q30_t* s, q30_t* c) { *s = sin_cos(a_in, c); }

q30_t fx_sin(qang_t a) { return sin_cos(a, nullptr); }

q30_t fx_cos(qang_t a) {
    q30_t s;
    q30_t c;
    fx_sincos(a, &s, &c);
    return c;
}

qang_t fx_asin(q30_t s) {
    const uint32_t a = s < 0 ? 0u - static_cast<uint32_t>(s) : static_cast<uint32_t>(s);
    qang_t r;
    if (a >= kQ30One) {
        r = QANG_HALF_PI;
    } else if (a <= kQ30One / 2) {
        const int32_t t = fx_narrow_shift(static_cast<int64_t>(static_cast<uint64_t>(a) * a), 30);
        r = static_cast<qang_t>(fx_rshift_round(static_cast<int64_t>(a) * poly::horner(poly::kAsinW, t), 32));
    } else {
        // asin(a) = pi/2 - 2 asin(w), w = sqrt((1 - a)/2) <= 1/2: keeps the polynomial off the
        // square-root singularity at 1. w^2 = (1 - a)/2 is exact; only the root rounds.
        const uint32_t one_minus = kQ30One - a;
        const int32_t w = static_cast<int32_t>(root_of_half(one_minus));
        const int32_t t = static_cast<int32_t>(one_minus >> 1);
        const int64_t aw = static_cast<int64_t>(w) * poly::horner(poly::kAsinW, t);  // Q4.60
        r = QANG_HALF_PI - static_cast<qang_t>(fx_rshift_round(aw, 31));
    }
    return s < 0 ? -r : r;
}

namespace {
// u^2 / 4 in Q2.30 for |u| <= FX_ARC_U_MAX (u saturated), the argument of both arc polynomials.
int32_t arc_t(qang_t u) {
    if (u > FX_ARC_U_MAX) {
        u = FX_ARC_U_MAX;
    } else if (u < -FX_ARC_U_MAX) {
        u = -FX_ARC_U_MAX;
    }
    return fx_narrow_shift(static_cast<int64_t>(u) * u + (static_cast<int64_t>(1) << 27), 28);  // rounded
}
}  // namespace

int32_t fx_u_over_sin_u(qang_t u) {
    return poly::horner(poly::kUOverSinUW, arc_t(u));
}

q30_t fx_sinc(qang_t u) {
    return poly::horner(poly::kSincW, arc_t(u));
}

}  // namespace miura
