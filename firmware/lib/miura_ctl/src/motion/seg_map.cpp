#include "seg_map.h"

#include "fixmath.h"

namespace miura {

// NOTE: the tendon formulas below are a stand-in until miura_core/tendon.h exists; they are
// to be replaced by calls into it (one formula, one place). Only design.h's side length
// L = 2 m h sin(beta/2) and kinematics' Theta are used, never restated.

namespace {

// (a Q16.16 length) / (a Q16.16 length) as Q3.28 radians, saturated.
qang_t len_ratio_q(int64_t num_q16, q16_t den_q16) {
    if (den_q16 <= 0) return 0;
    return fx_sat32((num_q16 * QANG_ONE) / den_q16);
}

// angle (Q3.28) * length (Q16.16) -> length Q16.16
int64_t ang_times_len(qang_t a, q16_t l) { return fx_rshift_round(static_cast<int64_t>(a) * l, QANG_FRAC); }

// Folding angle of a side with length L, false when L is outside [0, 2mh].
bool beta_of_length(const Design& d, int64_t L, qang_t* beta) {
    if (L < 0 || L > d.two_mh) return false;
    const q30_t s = fx_sat32((L << Q30_FRAC) / d.two_mh);
    *beta = 2 * fx_asin(s);
    return true;
}

const ServoConfig* servo_of(const Config& c, uint8_t seg, uint8_t side, uint8_t* idx) {
    for (uint8_t i = 0; i < c.nservo; ++i)
        if (c.servo[i].seg == seg && c.servo[i].side == side) {
            *idx = i;
            return &c.servo[i];
        }
    return nullptr;
}

}  // namespace

qang_t segmap_theta(const Design& d, qang_t b1, qang_t b2) {
    qang_t theta = 0;
    kin_fk(d, b1, b2, nullptr, nullptr, &theta, nullptr);
    return theta;
}

bool segmap_servo_q(const Config& c, const Design& d, const ServoConfig& s, qang_t b1, qang_t b2, qang_t* q) {
    const int64_t L0 = design_side_length(d, c.beta_rest);
    int64_t dq = 0;
    if (c.kind == RigKind::continuum) {
        if (s.side != 1 && s.side != 2) return false;
        const int64_t L = design_side_length(d, s.side == 1 ? b1 : b2);
        dq = len_ratio_q(L0 - L, c.pulley_r);  // winding shortens the tendon
    } else if (c.routing == Routing::antagonistic) {
        // One pulley winds side 1 as it unwinds side 2: q - q0 = (L2 - L1) / (2 r_p).
        const int64_t L1 = design_side_length(d, b1), L2 = design_side_length(d, b2);
        dq = len_ratio_q(L2 - L1, 2 * c.pulley_r);
    } else {
        // Only side 1 is pulled; past the rest pose its tendon is slack and the servo stays at q0.
        const qang_t b = b1 > c.beta_rest ? c.beta_rest : b1;
        dq = len_ratio_q(L0 - design_side_length(d, b), c.pulley_r);
    }
    *q = fx_sat32(static_cast<int64_t>(s.q0) + s.sign * dq);
    return true;
}

bool segmap_estimate(const Config& c, const Design& d, uint8_t seg, const qang_t* q, qang_t* b1, qang_t* b2) {
    const int64_t L0 = design_side_length(d, c.beta_rest);
    uint8_t i = 0;
    if (c.kind == RigKind::continuum) {
        const ServoConfig* s1 = servo_of(c, seg, 1, &i);
        if (s1 == nullptr) return false;
        const qang_t q1 = q[i];
        const ServoConfig* s2 = servo_of(c, seg, 2, &i);
        if (s2 == nullptr) return false;
        const qang_t q2 = q[i];
        const int64_t L1 = L0 - ang_times_len(s1->sign * (q1 - s1->q0), c.pulley_r);
        const int64_t L2 = L0 - ang_times_len(s2->sign * (q2 - s2->q0), c.pulley_r);
        return beta_of_length(d, L1, b1) && beta_of_length(d, L2, b2);
    }
    const ServoConfig* s = servo_of(c, seg, 0, &i);
    if (s == nullptr) return false;
    const qang_t dq = s->sign * (q[i] - s->q0);
    if (c.routing == Routing::antagonistic) {
        // L2 - L1 = 2 r_p dq, L1 + L2 = 2 L0
        const int64_t half = ang_times_len(dq, c.pulley_r);
        return beta_of_length(d, L0 - half, b1) && beta_of_length(d, L0 + half, b2);
    }
    *b2 = c.beta_rest;
    return beta_of_length(d, L0 - ang_times_len(dq, c.pulley_r), b1);
}

IkStatus segmap_finger_betas(const Config& c, const Design& d, qang_t theta, qang_t* b1, qang_t* b2) {
    const int64_t L0 = design_side_length(d, c.beta_rest);
    // Theta = (L2 - L1) / (2 r_d)
    const int64_t dL = 2 * ang_times_len(theta, d.r_d);
    int64_t L1 = 0, L2 = 0;
    if (c.routing == Routing::antagonistic) {
        L1 = L0 - dL / 2;
        L2 = L0 + dL / 2;
    } else {
        if (theta < 0) return IkStatus::theta_max;  // the single tendon would have to push
        L1 = L0 - dL;
        L2 = L0;
    }
    if (L1 < 0) return IkStatus::s1_below_0;
    if (L1 > d.two_mh) return IkStatus::s1_above_1;
    if (L2 < 0) return IkStatus::s2_below_0;
    if (L2 > d.two_mh) return IkStatus::s2_above_1;
    qang_t x1 = 0, x2 = 0;
    beta_of_length(d, L1, &x1);
    if (c.routing == Routing::single) x2 = c.beta_rest;
    else beta_of_length(d, L2, &x2);
    const IkStatus st = kin_check_beta(d, x1, x2);
    if (st != IkStatus::ok) return st;
    *b1 = x1;
    *b2 = x2;
    return IkStatus::ok;
}

void segmap_finger_theta_range(const Config& c, const Design& d, qang_t* lo, qang_t* hi) {
    const int64_t Lr = design_side_length(d, c.beta_rest);
    const int64_t Lmin = design_side_length(d, d.p.beta_min), Lmax = design_side_length(d, d.p.beta_max);
    // One micro-radian inside, so that the ends pass the folding-range check after rounding.
    constexpr qang_t kIn = 268;
    if (c.routing == Routing::antagonistic) {
        const int64_t room = (Lmax - Lr) < (Lr - Lmin) ? (Lmax - Lr) : (Lr - Lmin);
        const qang_t t = len_ratio_q(room, d.r_d) - kIn;  // dL/2 = r_d Theta
        *lo = -t;
        *hi = t;
    } else {
        *lo = 0;
        *hi = len_ratio_q(Lr - Lmin, 2 * d.r_d) - kIn;
    }
}

bool segmap_servo_travel(const Config& c, const Design& d, const ServoConfig& s, qang_t* need_lo, qang_t* need_hi) {
    qang_t qa = 0, qb = 0;
    if (c.kind == RigKind::continuum) {
        if (!segmap_servo_q(c, d, s, d.p.beta_min, d.p.beta_min, &qa)) return false;
        if (!segmap_servo_q(c, d, s, d.p.beta_max, d.p.beta_max, &qb)) return false;
    } else {
        qang_t lo = 0, hi = 0, b1 = 0, b2 = 0;
        segmap_finger_theta_range(c, d, &lo, &hi);
        if (segmap_finger_betas(c, d, lo, &b1, &b2) != IkStatus::ok || !segmap_servo_q(c, d, s, b1, b2, &qa))
            return false;
        if (segmap_finger_betas(c, d, hi, &b1, &b2) != IkStatus::ok || !segmap_servo_q(c, d, s, b1, b2, &qb))
            return false;
    }
    *need_lo = qa < qb ? qa : qb;
    *need_hi = qa < qb ? qb : qa;
    return true;
}

}  // namespace miura
