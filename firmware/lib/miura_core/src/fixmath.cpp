#include "fixmath.h"

#include "fixmath_poly.h"
#include "miura_rom.h"

namespace miura {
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

qang_t fx_atan2(int32_t y, int32_t x) {
    const uint32_t ax = x < 0 ? 0u - static_cast<uint32_t>(x) : static_cast<uint32_t>(x);
    const uint32_t ay = y < 0 ? 0u - static_cast<uint32_t>(y) : static_cast<uint32_t>(y);
    if (ax == 0 && ay == 0) {
        return 0;
    }
    const bool steep = ay > ax;
    uint32_t num = steep ? ax : ay;
    uint32_t den = steep ? ay : ax;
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
    const int32_t t = fx_narrow_shift(static_cast<int64_t>(static_cast<uint64_t>(r) * r), 30);
    const int32_t p = poly::horner(poly::kAtanW, t);
    // r * p is Q4.60; >> 32 gives Q3.28.
    qang_t a = static_cast<qang_t>(fx_rshift_round(static_cast<int64_t>(r) * p, 32));
    if (steep) {
        a = QANG_HALF_PI - a;
    }
    if (x < 0) {
        a = QANG_PI - a;
    }
    return y < 0 ? -a : a;
}

void fx_sincos(qang_t a_in, q30_t* s, q30_t* c) {
    // Reduced on |a| so that sin is exactly odd and cos exactly even (mirror symmetry of the FK).
    const bool neg = a_in < 0;
    const int64_t a = neg ? -static_cast<int64_t>(a_in) : a_in;
    // Quadrant k = round(a / (pi/2)) via 2/pi in Q0.32; remainder in Q.60 so that k * pi/2 is exact.
    const int64_t k = fx_rshift_round(a * 2734261102LL, 60);
    // a 2^32 reaches 2^63 for a = 2^31; the difference is small, so form it modulo 2^64.
    const int64_t r60 = static_cast<int64_t>((static_cast<uint64_t>(a) << 32) -
                                             static_cast<uint64_t>(k) * static_cast<uint64_t>(QANG60_HALF_PI));
    const int32_t r = fx_narrow_shift(r60 + (static_cast<int64_t>(1) << 29), 30);  // Q2.30, |r| <= pi/4, rounded
    const int32_t t = fx_narrow_shift(static_cast<int64_t>(r) * r, 30);
    const int32_t sr = static_cast<int32_t>(fx_rshift_round(static_cast<int64_t>(r) * poly::horner(poly::kSinW, t), 30));
    const int32_t cr = poly::horner(poly::kCosW, t);
    q30_t sv;
    switch (static_cast<int>(k & 3)) {
        case 0: sv = sr;  *c = cr;  break;
        case 1: sv = cr;  *c = -sr; break;
        case 2: sv = -sr; *c = -cr; break;
        default: sv = -cr; *c = sr; break;
    }
    *s = neg ? -sv : sv;
}

q30_t fx_sin(qang_t a) {
    q30_t s;
    q30_t c;
    fx_sincos(a, &s, &c);
    return s;
}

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
        // square-root singularity at 1. w^2 is formed exactly from 1 - a before the root.
        const uint32_t one_minus = kQ30One - a;
        const int32_t w = static_cast<int32_t>(fx_sqrt_u64(static_cast<uint64_t>(one_minus) << 29));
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
