#include "design.h"

#include "fixmath.h"
#include "model_constants_gen.h"

namespace miura {

q30_t design_half_sine(qang_t beta) {
    return fx_sin(beta / 2);
}

q16_t design_side_length(const Design& d, qang_t beta) {
    return fx_scale(2 * static_cast<int64_t>(design_half_sine(beta)), d.mh_per_s);
}

namespace {

bool length_ok(q16_t v) {
    return v > 0 && v <= DESIGN_MAX_LENGTH;
}

// m h (S_hi - S_lo) / r_d in Q3.28, through the same scale as the FK's Theta.
__attribute__((noinline)) qang_t bend_range(const Scale& theta_per_ds, qang_t beta_lo, qang_t beta_hi) {
    const q30_t s_lo = beta_lo <= 0 ? 0 : design_half_sine(beta_lo);
    const q30_t s_hi = beta_hi >= QANG_PI ? Q30_ONE : design_half_sine(beta_hi);
    return fx_scale(static_cast<int64_t>(s_hi) - s_lo, theta_per_ds);
}

// v / (2 sin) to 2^-32 mm, for v in Q.46 (a Q16.16 length times a Q1.30 factor) and sin in Q1.30;
// two 64-bit divisions so that nothing overflows (configuration time only: out of line, for the
// AVR, where each inlined copy of a 64-bit division and shift is over 100 bytes).
__attribute__((noinline)) int64_t over_two_sin_q32(int64_t v_q46, q30_t sin_half) {
    const int64_t den = 2 * static_cast<int64_t>(sin_half);
    const int64_t q = v_q46 / den;
    const int64_t r = v_q46 % den;
    return (q << 16) + ((r << 16) + den / 2) / den;
}

__attribute__((noinline)) q16_t q32_to_q16(int64_t v) {
    return fx_sat32(fx_rshift_round(v, 16));
}

// DifScale of v = s.mant 2^-s.shift for |Theta| <= lim. Since lim v <= 2^29 (1 + tiny) (the sides
// differ by at most 1 over the folding range, so the term is at most 1/2), lim << pre >= 2^30
// gives v 2^-pre < 1: shift is never negative, and a tiny v only drops to a smaller mant.
bool make_dif_scale(Scale s, qang_t lim, DifScale* out) {
    if (lim <= 0) return false;
    int pre = 0;
    // In 32 bits: lim << pre < 2^31 before each test, so lim << (pre + 1) < 2^32.
    while ((static_cast<uint32_t>(lim) << (pre + 1)) < (static_cast<uint32_t>(1) << 31)) {
        ++pre;  // at most 30
    }
    uint32_t mant = static_cast<uint32_t>(s.mant) << 1;
    int shift = s.shift + 1 + pre - 32;
    if (shift < 0) return false;
    if (shift > 31) {
        mant = shift - 31 >= 32 ? 0 : mant >> (shift - 31);
        shift = 31;
    }
    out->mant = mant;
    out->pre = pre;
    out->shift = shift;
    out->bias = static_cast<uint64_t>(1) << (31 + shift);
    return true;
}

DesignError derive(const DesignParams& p, q16_t e_out, q16_t e_in, Design* dp);

}  // namespace

DesignError design_init(const DesignParams& p, Design* out) {
    if (p.n < 3 || p.n > DESIGN_MAX_N) return DesignError::n;
    if (p.m < 1 || p.m > DESIGN_MAX_M) return DesignError::m;
    if (!length_ok(p.a0)) return DesignError::a0;
    if (!length_ok(p.b0)) return DesignError::b0;
    if (!length_ok(p.a1)) return DesignError::a1;
    if (!length_ok(p.b1)) return DesignError::b1;
    const int32_t rect = (p.a0 + p.b0) - (p.a1 + p.b1);  // each sum <= 4096 mm: no overflow
    if (rect > DESIGN_RECT_TOL || rect < -DESIGN_RECT_TOL) return DesignError::rectangle;
    const q16_t e_out = p.a0 - p.b0;
    const q16_t e_in = p.a1 - p.b1;
    if (e_in <= 0) return DesignError::e_in;
    if (e_out <= e_in) return DesignError::e_out_le_e_in;
    if (p.beta_min < 0 || p.beta_min > QANG_PI) return DesignError::beta_min;
    if (p.beta_max < 0 || p.beta_max > QANG_PI) return DesignError::beta_max;
    if (p.beta_min >= p.beta_max) return DesignError::beta_range;

    Design d{};
    const DesignError e = derive(p, e_out, e_in, &d);
    if (e == DesignError::ok) *out = d;
    return e;
}

namespace {

// The derived quantities of a validated parameter set. Apart from design_init, whose frame holds
// the whole Design: avr-gcc reaches stack slots past 63 bytes only by moving its frame pointer
// (4-8 bytes of code per byte accessed), and every 64-bit temporary here would sit past it.
MIURA_OWN_FRAME DesignError derive(const DesignParams& p, q16_t e_out, q16_t e_in, Design* dp) {
    Design& d = *dp;
    d.p = p;
    d.e_out = e_out;
    d.e_in = e_in;
    const qang_t half = static_cast<qang_t>((QANG_PI + p.n / 2) / p.n);  // theta0 / 2 = pi / n
    d.theta0 = 2 * half;
    d.alpha = QANG_HALF_PI - half;
    q30_t sin_h;
    q30_t cos_h;
    fx_sincos(half, &sin_h, &cos_h);
    // h = (e_out - e_in) / (2 tan(pi/n)) = (e_out - e_in) cos / (2 sin); lengths here are Q.32.
    const int64_t h32 = over_two_sin_q32(static_cast<int64_t>(e_out - e_in) * cos_h, sin_h);
    const int64_t rd32 = over_two_sin_q32(static_cast<int64_t>(e_out) << 30, sin_h);
    const int64_t r1_32 = over_two_sin_q32(static_cast<int64_t>(e_in) << 30, sin_h);
    const int64_t mh32 = p.m * h32;  // <= 1000 * 2^43: no overflow
    constexpr int64_t kMin32 = static_cast<int64_t>(DESIGN_MIN_SIZE) << 16;
    constexpr int64_t kMax32 = static_cast<int64_t>(DESIGN_MAX_SIZE) << 16;
    if (2 * mh32 < kMin32 || 2 * mh32 > kMax32) return DesignError::size;
    if (rd32 < kMin32 || rd32 > kMax32) return DesignError::radius;
    d.h = q32_to_q16(h32);
    d.r_d = q32_to_q16(rd32);
    d.r1 = q32_to_q16(r1_32);
    d.mh = q32_to_q16(mh32);
    d.two_mh = q32_to_q16(2 * mh32);

    d.len_shift = 0;
    // 2mh in Q16.16 is at most DESIGN_MAX_SIZE = 2^28, and shifted it stays at most 2^31 until
    // the loop ends: 32-bit steps.
    const uint32_t two_mh16 = static_cast<uint32_t>(2 * mh32 >> 16);
    while ((two_mh16 << (d.len_shift + 1)) <= (static_cast<uint32_t>(1) << 30)) {
        ++d.len_shift;  // at most 14: 2mh >= 1 mm
    }
    // Sizes are bounded, so every scale lies well inside fx_make_scale's range.
    const uint64_t two_mh32 = static_cast<uint64_t>(2 * mh32);
    // 2mh_n is in (2^29, 2^30], so its reciprocal in Q1.30 is in [2^30, 2^31): a fixed shift of 30
    // in the IK instead of a variable 64-bit shift.
    Scale inv_n{};
    const bool scales_ok =
        fx_make_scale(static_cast<uint64_t>(1) << (46 - d.len_shift), two_mh32, 0, &inv_n) && inv_n.shift == 30 &&
        fx_make_scale(static_cast<uint64_t>(1) << 46, two_mh32, 0, &d.inv_two_mh) &&
        fx_make_scale(static_cast<uint64_t>(rd32), two_mh32, 2, &d.rd_over_two_mh) &&
        fx_make_scale(static_cast<uint64_t>(mh32), static_cast<uint64_t>(rd32), -2, &d.theta_per_ds) &&
        fx_make_scale(static_cast<uint64_t>(mh32), static_cast<uint64_t>(1) << 46, 0, &d.mh_per_s);
    if (!scales_ok) return DesignError::size;
    d.inv_two_mh_n = inv_n.mant;

    d.beta_lo = p.beta_min - MIURA_BOUNDARY_TOL_QANG;
    d.beta_hi = p.beta_max + MIURA_BOUNDARY_TOL_QANG;
    d.theta_max = bend_range(d.theta_per_ds, p.beta_min, p.beta_max);
    d.theta_lim = bend_range(d.theta_per_ds, d.beta_lo, d.beta_hi);
    if (d.theta_lim > DESIGN_THETA_MAX_LIMIT) return DesignError::theta_max;
    if (!make_dif_scale(d.rd_over_two_mh, d.theta_lim, &d.ik_dif)) return DesignError::size;
    return DesignError::ok;
}

}  // namespace

RomStr design_error_param(DesignError e) {
    switch (e) {
        case DesignError::ok: return MIURA_STR("");
        case DesignError::n: return MIURA_STR("n");
        case DesignError::m: return MIURA_STR("m");
        case DesignError::a0: return MIURA_STR("a0");
        case DesignError::b0: return MIURA_STR("b0");
        case DesignError::a1: return MIURA_STR("a1");
        case DesignError::b1: return MIURA_STR("b1");
        case DesignError::rectangle: return MIURA_STR("a1");
        case DesignError::e_in: return MIURA_STR("a1");
        case DesignError::e_out_le_e_in: return MIURA_STR("a0");
        case DesignError::beta_min: return MIURA_STR("beta_min");
        case DesignError::beta_max: return MIURA_STR("beta_max");
        case DesignError::beta_range: return MIURA_STR("beta_min");
        case DesignError::size: return MIURA_STR("m");
        case DesignError::radius: return MIURA_STR("a0");
        case DesignError::theta_max: return MIURA_STR("beta_max");
    }
    return MIURA_STR("?");
}

DesignParams design_default_params() {
    DesignParams p{};
    p.n = MIURA_DEFAULT_N;
    p.m = MIURA_DEFAULT_M;
    p.a0 = MIURA_DEFAULT_A0_Q16;
    p.b0 = MIURA_DEFAULT_B0_Q16;
    p.a1 = MIURA_DEFAULT_A1_Q16;
    p.b1 = MIURA_DEFAULT_B1_Q16;
    p.beta_min = MIURA_DEFAULT_BETA_MIN_QANG;
    p.beta_max = MIURA_DEFAULT_BETA_MAX_QANG;
    return p;
}

}  // namespace miura
