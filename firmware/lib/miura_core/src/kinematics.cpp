#include "kinematics.h"

#include "fixmath.h"
#include "miura_rom.h"

namespace miura {

RomStr ik_status_text(IkStatus s) {
    switch (s) {
        case IkStatus::ok: return MIURA_STR("ok");
        case IkStatus::origin: return MIURA_STR("target is the base origin");
        case IkStatus::behind_base: return MIURA_STR("target is straight behind the base");
        case IkStatus::theta_max: return MIURA_STR("bending angle beyond Theta_max");
        case IkStatus::s1_below_0: return MIURA_STR("side 1 would need a negative length");
        case IkStatus::s1_above_1: return MIURA_STR("side 1 longer than fully unfolded");
        case IkStatus::s2_below_0: return MIURA_STR("side 2 would need a negative length");
        case IkStatus::s2_above_1: return MIURA_STR("side 2 longer than fully unfolded");
        case IkStatus::beta1_below_min: return MIURA_STR("beta1 below beta_min");
        case IkStatus::beta1_above_max: return MIURA_STR("beta1 above beta_max");
        case IkStatus::beta2_below_min: return MIURA_STR("beta2 below beta_min");
        case IkStatus::beta2_above_max: return MIURA_STR("beta2 above beta_max");
    }
    return MIURA_STR("unknown ik status");
}

namespace {

IkStatus check_one(const Design& d, qang_t* beta, IkStatus below, IkStatus above) {
    const int c = design_clamp_beta(d, beta);
    return c < 0 ? below : (c > 0 ? above : IkStatus::ok);
}

qang_t saturate(qang_t v, qang_t lo, qang_t hi) {
    return v < lo ? lo : (v > hi ? hi : v);
}

}  // namespace

IkStatus kin_check_beta(const Design& d, qang_t beta1, qang_t beta2) {
    IkStatus st = check_one(d, &beta1, IkStatus::beta1_below_min, IkStatus::beta1_above_max);
    if (st != IkStatus::ok) return st;
    return check_one(d, &beta2, IkStatus::beta2_below_min, IkStatus::beta2_above_max);
}

IkStatus kin_ik(const Design& d, q16_t x, q16_t y, qang_t* beta1, qang_t* beta2) {
    if (x == 0 && y == 0) return IkStatus::origin;
    if (x == 0 && y < 0) return IkStatus::behind_base;
    // u = Theta / 2 = atan2(x, y), and the arc length s = den f of the same polynomial (fx_arc).
    // The bound comes first: f is only defined below |u| = 3 pi / 4, far beyond any theta_lim.
    const FxArc arc = fx_arc(x, y);
    const qang_t theta = 2 * arc.u;  // |u| <= pi: fits
    if (theta > d.theta_lim || theta < -d.theta_lim) return IkStatus::theta_max;

    // Lengths from here on are Q16.(16+k), k = d.len_shift, so that 2mh is about 2^30. A length
    // beyond 2^31 exceeds 2mh + r_d |Theta| (r_d Theta_lim <= m h): both sides are too long, and
    // side 1 is the first limit crossed. s >= c >= den, so den_n >= 2^31 is such a length.
    if ((arc.den >> (31 - d.len_shift)) != 0) return IkStatus::s1_above_1;
    const uint32_t den_n = arc.den << d.len_shift;
    // s = den_n f: Q16.(16+k) times Q3.29.
    const uint64_t s = (static_cast<uint64_t>(den_n) * arc.f + (static_cast<uint64_t>(1) << 28)) >> 29;
    if (s > INT32_MAX) return IkStatus::s1_above_1;

    // S_i = s / 2mh -+ r_d Theta / 2mh in Q1.30. The difference term is at most 1/2 in size, so
    // a mean beyond 1.4999 puts side 1 beyond 1 + tol, and below it every sum fits in 32 bits. The
    // difference comes straight from Theta so that x > 0 gives S2 >= S1, mirror-symmetric in x.
    const uint32_t s_mid = static_cast<uint32_t>((static_cast<uint64_t>(s) * static_cast<uint32_t>(d.inv_two_mh_n) +
                                                  (static_cast<uint64_t>(1) << 29)) >> 30);
    constexpr uint32_t kMidMax = 0x5FFF0000u;  // 1.4999 in Q1.30
    if (s_mid > kMidMax) return IkStatus::s1_above_1;
    const uint32_t th_abs = theta < 0 ? 0u - static_cast<uint32_t>(theta) : static_cast<uint32_t>(theta);
    const DifScale& k = d.ik_dif;
    const uint32_t dif_abs = static_cast<uint32_t>(
        (static_cast<uint64_t>(th_abs << k.pre) * k.mant + k.bias) >> 32) >> k.shift;
    const int32_t s_dif = theta < 0 ? -static_cast<int32_t>(dif_abs) : static_cast<int32_t>(dif_abs);
    int32_t s1 = static_cast<int32_t>(s_mid) - s_dif;
    int32_t s2 = static_cast<int32_t>(s_mid) + s_dif;
    if (s1 < -KIN_S_TOL) return IkStatus::s1_below_0;
    if (s1 > Q30_ONE + KIN_S_TOL) return IkStatus::s1_above_1;
    if (s2 < -KIN_S_TOL) return IkStatus::s2_below_0;
    if (s2 > Q30_ONE + KIN_S_TOL) return IkStatus::s2_above_1;
    s1 = s1 < 0 ? 0 : (s1 > Q30_ONE ? Q30_ONE : s1);
    s2 = s2 < 0 ? 0 : (s2 > Q30_ONE ? Q30_ONE : s2);

    qang_t b1 = design_beta_of_half_sine(s1);
    qang_t b2 = design_beta_of_half_sine(s2);
    IkStatus st = check_one(d, &b1, IkStatus::beta1_below_min, IkStatus::beta1_above_max);
    if (st != IkStatus::ok) return st;
    st = check_one(d, &b2, IkStatus::beta2_below_min, IkStatus::beta2_above_max);
    if (st != IkStatus::ok) return st;
    *beta1 = b1;
    *beta2 = b2;
    return IkStatus::ok;
}

namespace {

// S1, S2 of a pair of folding angles, saturated onto the folding range (kin_fk's contract).
void half_sines(const Design& d, qang_t beta1, qang_t beta2, q30_t* s1, q30_t* s2) {
    *s1 = design_half_sine(saturate(beta1, d.p.beta_min, d.p.beta_max));
    *s2 = design_half_sine(saturate(beta2, d.p.beta_min, d.p.beta_max));
}

// Theta = m h (S2 - S1) / r_d, odd in (S2 - S1).
qang_t theta_of(const Design& d, q30_t s1, q30_t s2) {
    return fx_scale(static_cast<int64_t>(s2) - s1, d.theta_per_ds);
}

}  // namespace

qang_t kin_theta(const Design& d, qang_t beta1, qang_t beta2) {
    q30_t s1, s2;
    half_sines(d, beta1, beta2, &s1, &s2);
    return theta_of(d, s1, s2);
}

void kin_fk(const Design& d, qang_t beta1, qang_t beta2, q16_t* x, q16_t* y, qang_t* theta, q16_t* s) {
    q30_t s1, s2;
    half_sines(d, beta1, beta2, &s1, &s2);
    // s = m h (S1 + S2).
    const q16_t arc = fx_scale(static_cast<int64_t>(s1) + s2, d.mh_per_s);
    const qang_t th = theta_of(d, s1, s2);
    // With u = Theta/2: x = s (1 - cos Theta)/Theta = s sinc(u) sin(u), y = s sin(Theta)/Theta =
    // s sinc(u) cos(u); s sinc(u) is the chord, finite and smooth through Theta = 0.
    const qang_t u = static_cast<qang_t>(fx_rshift_round_sym(th, 1));
    q30_t su;
    q30_t cu;
    fx_sincos(u, &su, &cu);
    const int64_t chord = fx_rshift_round(static_cast<int64_t>(arc) * fx_sinc(u), 30);  // Q16.16
    if (x) *x = fx_sat32(fx_rshift_round_sym(chord * su, 30));
    if (y) *y = fx_sat32(fx_rshift_round(chord * cu, 30));
    if (theta) *theta = th;
    if (s) *s = arc;
}

}  // namespace miura
