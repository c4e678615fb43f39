#include "tendon.h"

namespace miura {

namespace {

bool cal_ok(const ServoCal& c) {
    return (c.sign == 1 || c.sign == -1) && c.q_min < c.q_max && c.q0 >= c.q_min && c.q0 <= c.q_max;
}

// q = q0 + sign * dq in 64 bits, so that no travel wraps into the servo's range.
MIURA_FX_CALL TendonStatus servo_out(const ServoCal& cal, int64_t dq, qang_t* q) {
    const int64_t v = static_cast<int64_t>(cal.q0) + (cal.sign < 0 ? -dq : dq);
    if (v < cal.q_min) return TendonStatus::servo_below_min;
    if (v > cal.q_max) return TendonStatus::servo_above_max;
    *q = static_cast<qang_t>(v);
    return TendonStatus::ok;
}

// sign * (q - q0) of a servo reading inside the servo's own range; |result| < 2^32.
MIURA_FX_CALL TendonStatus servo_in(const ServoCal& cal, qang_t q, int64_t* dq) {
    if (!cal_ok(cal)) return TendonStatus::servo_cal;
    if (q < cal.q_min) return TendonStatus::servo_below_min;
    if (q > cal.q_max) return TendonStatus::servo_above_max;
    const int64_t d = static_cast<int64_t>(q) - cal.q0;
    *dq = cal.sign < 0 ? -d : d;
    return TendonStatus::ok;
}

// Folding angle of one side from S in Q1.30 (64-bit, unchecked), with the range check. Called, not
// inlined, on AVR (MIURA_FX_CALL): the finger pose had a copy of its 64-bit compares per side.
MIURA_FX_CALL TendonStatus side_beta(const Design& d, int64_t s, TendonStatus below, TendonStatus above, qang_t* beta) {
    if (s < 0) return below;
    if (s > Q30_ONE) return above;
    qang_t b = design_beta_of_half_sine(static_cast<q30_t>(s));
    const int c = design_clamp_beta(d, &b);
    if (c != 0) return c < 0 ? below : above;
    *beta = b;
    return TendonStatus::ok;
}

// Largest |theta| in direction dir (+1/-1) with a valid finger pose: bisection, 32 steps.
// Unsigned 32 bits: 0 <= ok < bad <= 2^30, so ok + bad does not wrap.
qang_t bend_limit(const Design& d, const TendonRig& rig, Routing routing, int dir) {
    uint32_t ok = 0, bad = 4 * static_cast<uint32_t>(QANG_ONE);  // 4 rad: past any design's Theta_max
    for (int k = 0; k < 32 && bad - ok > 1; ++k) {
        const uint32_t mid = (ok + bad) / 2;
        const qang_t theta = static_cast<qang_t>(mid);
        if (tendon_finger_pose(d, rig, routing, dir < 0 ? -theta : theta, nullptr, nullptr) == TendonStatus::ok)
            ok = mid;
        else
            bad = mid;
    }
    const qang_t lim = static_cast<qang_t>(ok);
    return dir < 0 ? -lim : lim;
}

// The pose of theta is valid and each side's (clamped) folding angle keeps margin from both
// limits, so that it was not clamped and lies at least margin + tol inside the checked band.
bool pose_clear(const Design& d, const TendonRig& rig, Routing routing, qang_t theta) {
    qang_t b[2] = {0, 0};
    if (tendon_finger_pose(d, rig, routing, theta, &b[0], &b[1]) != TendonStatus::ok) return false;
    for (const qang_t v : b)
        if (v < d.p.beta_min + kBendMarginQang || v > d.p.beta_max - kBendMarginQang) return false;
    return true;
}

}  // namespace

FingerBends tendon_finger_bends(const Design& d, const TendonRig& rig, Routing routing) {
    FingerBends b{0, 0, 1, 0};
    if (tendon_finger_pose(d, rig, routing, 0, nullptr, nullptr) != TendonStatus::ok) return b;
    b.hi = bend_limit(d, rig, routing, +1);
    b.lo = routing == Routing::single ? 0 : bend_limit(d, rig, routing, -1);
    if (static_cast<int64_t>(b.hi) - b.lo > 2 * kBendGuardQang && pose_clear(d, rig, routing, b.lo + kBendGuardQang) &&
        pose_clear(d, rig, routing, b.hi - kBendGuardQang)) {
        b.in_lo = b.lo + kBendGuardQang;
        b.in_hi = b.hi - kBendGuardQang;
    }
    return b;
}

TendonError tendon_init(const Design& d, q16_t r_p, qang_t beta_rest, TendonRig* out) {
    if (r_p < DESIGN_MIN_SIZE || r_p > DESIGN_MAX_SIZE) return TendonError::r_p;
    if (beta_rest < d.p.beta_min || beta_rest > d.p.beta_max) return TendonError::beta_rest;
    TendonRig rig{};
    rig.r_p = r_p;
    rig.beta_rest = beta_rest;
    rig.l0 = design_side_length(d, beta_rest);
    rig.s0 = design_half_sine(beta_rest);
    const uint64_t rp = static_cast<uint64_t>(r_p);
    const uint64_t rd = static_cast<uint64_t>(d.r_d);
    const bool ok = fx_make_scale(static_cast<uint64_t>(1) << 28, rp, 0, &rig.rad_per_mm) &&
                    fx_make_scale(rp, static_cast<uint64_t>(1) << 28, 0, &rig.mm_per_rad) &&
                    fx_make_scale(rd, rp, 0, &rig.rd_per_rp) && fx_make_scale(rp, rd, 0, &rig.rp_per_rd);
    if (!ok) return TendonError::r_p;
    *out = rig;
    return TendonError::ok;
}

TendonStatus tendon_servo_for_beta(const Design& d, const TendonRig& rig, const ServoCal& cal, qang_t beta,
                                   qang_t* q) {
    if (!cal_ok(cal)) return TendonStatus::servo_cal;
    const int c = design_clamp_beta(d, &beta);
    if (c != 0) return c < 0 ? TendonStatus::beta_below_min : TendonStatus::beta_above_max;
    const int64_t dl = static_cast<int64_t>(rig.l0) - design_side_length(d, beta);
    return servo_out(cal, fx_scale64(dl, rig.rad_per_mm), q);
}

TendonStatus tendon_beta_for_servo(const Design& d, const TendonRig& rig, const ServoCal& cal, qang_t q,
                                   qang_t* beta) {
    int64_t dq;
    const TendonStatus st = servo_in(cal, q, &dq);
    if (st != TendonStatus::ok) return st;
    const int64_t len = rig.l0 - fx_scale64(dq, rig.mm_per_rad);
    if (len < 0) return TendonStatus::beta_below_min;
    if (len > d.two_mh + 1) return TendonStatus::beta_above_max;
    const int64_t s = fx_scale64(len, d.inv_two_mh);
    return side_beta(d, s > Q30_ONE ? Q30_ONE : s, TendonStatus::beta_below_min, TendonStatus::beta_above_max,
                     beta);
}

TendonStatus tendon_finger_pose(const Design& d, const TendonRig& rig, Routing routing, qang_t theta,
                                qang_t* beta1, qang_t* beta2) {
    // r_d Theta / 2mh: the change of S on each side of an antagonistic pair.
    const int64_t ds = fx_scale64(theta, d.rd_over_two_mh);
    int64_t s1 = rig.s0 - ds;
    int64_t s2 = rig.s0 + ds;
    if (routing == Routing::single) {
        if (theta < 0) return TendonStatus::slack;
        s1 = rig.s0 - 2 * ds;  // only side 1 moves, so it moves twice as far for the same Theta
        s2 = rig.s0;
    }
    qang_t b1 = 0;
    qang_t b2 = 0;
    TendonStatus st = side_beta(d, s1, TendonStatus::beta1_below_min, TendonStatus::beta1_above_max, &b1);
    if (st != TendonStatus::ok) return st;
    st = side_beta(d, s2, TendonStatus::beta2_below_min, TendonStatus::beta2_above_max, &b2);
    if (st != TendonStatus::ok) return st;
    if (beta1) *beta1 = b1;
    if (beta2) *beta2 = b2;
    return TendonStatus::ok;
}

TendonStatus tendon_finger_servo_for_bend(const Design& d, const TendonRig& rig, const ServoCal& cal,
                                          Routing routing, qang_t theta, qang_t* q, const FingerBends* bends) {
    if (!cal_ok(cal)) return TendonStatus::servo_cal;
    if (bends == nullptr || theta < bends->in_lo || theta > bends->in_hi) {
        const TendonStatus st = tendon_finger_pose(d, rig, routing, theta, nullptr, nullptr);
        if (st != TendonStatus::ok) return st;
    }
    const int64_t dq = fx_scale64(theta, rig.rd_per_rp);  // r_d Theta / r_p
    return servo_out(cal, routing == Routing::single ? 2 * dq : dq, q);
}

TendonStatus tendon_finger_bend_for_servo(const Design& d, const TendonRig& rig, const ServoCal& cal,
                                          Routing routing, qang_t q, qang_t* theta, qang_t* beta1, qang_t* beta2) {
    int64_t dq;
    TendonStatus st = servo_in(cal, q, &dq);
    if (st != TendonStatus::ok) return st;
    if (routing == Routing::single && dq < 0) return TendonStatus::slack;
    int64_t th = fx_scale64(dq, rig.rp_per_rd);  // r_p dq / r_d
    if (routing == Routing::single) th = fx_rshift_round_sym(th, 1);
    const qang_t t = fx_sat32(th);  // a saturated bend fails the pose check below
    st = tendon_finger_pose(d, rig, routing, t, beta1, beta2);
    if (st != TendonStatus::ok) return st;
    *theta = t;
    return TendonStatus::ok;
}

TendonStatus tendon_check_servo_range(const Design& d, const TendonRig& rig, const ServoCal& cal, ServoRole role) {
    if (!cal_ok(cal)) return TendonStatus::servo_cal;
    const int64_t l_min = design_side_length(d, d.p.beta_min);
    const int64_t l_max = design_side_length(d, d.p.beta_max);
    // Travel of the tendon (Q16.16) away from rest in each direction: shortening and lengthening.
    int64_t shorten = rig.l0 - l_min;
    int64_t lengthen = l_max - rig.l0;
    if (role == ServoRole::finger_antagonistic) {
        // Both sides move by the same amount: the side with the smaller margin bounds the bend.
        shorten = shorten < lengthen ? shorten : lengthen;
        lengthen = shorten;
    } else if (role == ServoRole::finger_single) {
        lengthen = 0;  // the pulled side only ever shortens
    }
    qang_t q;
    TendonStatus st = servo_out(cal, fx_scale64(shorten, rig.rad_per_mm), &q);
    if (st != TendonStatus::ok) return st;
    return servo_out(cal, -fx_scale64(lengthen, rig.rad_per_mm), &q);
}

}  // namespace miura
