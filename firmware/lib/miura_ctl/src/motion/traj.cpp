#include "traj.h"

#include "fixed.h"
#include "fixmath.h"

namespace miura {

namespace {

constexpr int64_t kUsPerS = 1000000;

int64_t iabs(int64_t v) { return v < 0 ? -v : v; }

int64_t clamp(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

// a / b for a >= 0, b > 0 (fx_udiv64: a 64-bit divide only when b needs more than 32 bits).
int64_t div_nonneg(int64_t a, int64_t b) {
    return static_cast<int64_t>(fx_udiv64(static_cast<uint64_t>(a), static_cast<uint64_t>(b)));
}

}  // namespace

int64_t traj_min_us(int64_t dist, const TrajLimits& lim) {
    const int64_t d = iabs(dist);
    if (d == 0) return 0;
    const int64_t v = lim.vel, a = lim.acc;
    // Triangle when the cruise speed is never reached: d < v^2 / a.
    if (static_cast<uint64_t>(d) * static_cast<uint64_t>(a) <
        static_cast<uint64_t>(v) * static_cast<uint64_t>(v)) {
        // 2 * sqrt(d / a) seconds, in us: sqrt(d * 1e12 / a) taken as sqrt((d * 1e9 / a) * 1e3).
        const uint64_t x = static_cast<uint64_t>(div_nonneg(d * 1000000000, a));
        return 2 * static_cast<int64_t>(fx_sqrt_u64(x * 1000ull));
    }
    return div_nonneg(d * kUsPerS, v) + div_nonneg(v * kUsPerS, a);
}

int64_t traj_cruise_for(int64_t dist, int64_t t_us, const TrajLimits& lim) {
    const int64_t d = iabs(dist);
    if (d == 0 || t_us <= 0) return lim.vel;
    // v = 2d / (T + sqrt(T^2 - 4d/a)), the smaller root of v^2 - aTv + ad = 0, in the form
    // that neither cancels nor overflows.
    const int64_t four_d_over_a_us2 = div_nonneg(4 * d * kUsPerS, lim.acc) * kUsPerS;
    const int64_t disc = t_us * t_us - four_d_over_a_us2;
    const int64_t root = disc > 0 ? static_cast<int64_t>(fx_sqrt_u64(static_cast<uint64_t>(disc))) : 0;
    const int64_t v = div_nonneg(2 * d * kUsPerS, t_us + root) + 1;
    return clamp(v, 1, lim.vel);
}

void Traj::reset(const qang_t p[TRAJ_AXES]) {
    for (int i = 0; i < TRAJ_AXES; ++i) {
        p_[i] = p[i];
        v_[i] = 0;
        vcap_[i] = 0;
        rem_[i] = 0;
        target_[i] = p[i];
    }
    void_ahead();
}

int32_t Traj::plan(const qang_t target[TRAJ_AXES], int32_t ms, const TrajLimits& lim) {
    int64_t t_us = 0;
    for (int i = 0; i < TRAJ_AXES; ++i) {
        const int64_t t = traj_min_us(target[i] - p_[i], lim);
        if (t > t_us) t_us = t;
    }
    if (ms >= 0 && static_cast<int64_t>(ms) * 1000 > t_us) t_us = static_cast<int64_t>(ms) * 1000;
    if (t_us > static_cast<int64_t>(TRAJ_MAX_MS) * 1000) t_us = static_cast<int64_t>(TRAJ_MAX_MS) * 1000;
    for (int i = 0; i < TRAJ_AXES; ++i) {
        target_[i] = target[i];
        vcap_[i] = traj_cruise_for(target[i] - p_[i], t_us, lim);
    }
    acc_ = lim.acc;
    step_dt_ = 0;  // step()'s constants are of the old acc
    void_ahead();
    return static_cast<int32_t>(div_nonneg(t_us + 500, 1000));
}

// Fastest speed (qang/s) at which this tick may move so that the distance left, e - v*dt,
// can still be braked away with velocity steps of A = a*dt per tick: the braking after this
// tick covers D(v) = dt * sum_k max(v - k*A, 0), so v solves v*dt + D(v) = e. With
// v = (n + f)*A that is v = (e/dt + A*n*(n+1)/2) / (n + 1) for the n that puts v in
// [n*A, (n+1)*A). Landing on the target then never needs a velocity step larger than A.
// per_dt = 10^6 / dt when that is exact (then x 10^6 / dt is a product), else 0.
MIURA_OWN_FRAME static int64_t traj_stop_speed(int64_t e, int64_t A, int64_t per_dt, uint32_t dt_us, int64_t vcap) {
    if (A <= 0) return vcap;
    const int64_t e_dt = per_dt != 0 ? e * per_dt : div_nonneg(e * kUsPerS, dt_us);  // e/dt, qang/s
    // Continuous estimate of n, then a bounded search around it.
    const uint64_t h = static_cast<uint64_t>(A / 2);
    const int64_t a = per_dt != 0 ? A * per_dt : div_nonneg(A * kUsPerS, dt_us);  // A/dt, qang/s^2
    const uint64_t vv = 2ull * static_cast<uint64_t>(a) * static_cast<uint64_t>(e) + h * h;
    int64_t n = div_nonneg(static_cast<int64_t>(fx_sqrt_u64(vv)) - static_cast<int64_t>(h), A) - 1;
    if (n < 0) n = 0;
    // v = floor(X / (n + 1)) < (n + 1) A exactly when X < (n + 1)^2 A: the search multiplies, and
    // only the n found divides.
    for (int k = 0; k < 4; ++k, ++n) {
        const int64_t x = e_dt + A * n * (n + 1) / 2;
        if (static_cast<uint64_t>(x) < static_cast<uint64_t>((n + 1) * A) * static_cast<uint64_t>(n + 1)) {
            const int64_t v = div_nonneg(x, n + 1);
            return v < vcap ? v : vcap;
        }
    }
    return vcap;
}

void Traj::constants(uint32_t dt_us) {
    if (dt_us != step_dt_) {  // a late tick, or a new plan (plan() forgets them); else as last time
        step_dt_ = dt_us;
        step_a_ = fx_div_million(acc_ * dt_us);
        step_per_dt_ = 1000000u % dt_us == 0 ? 1000000u / dt_us : 0;  // 32-bit divides
    }
}

void Traj::advance(int i, uint32_t dt_us, Axis* out) const {
    const int64_t A = step_a_;  // velocity change allowed this tick
    const int64_t e = target_[i] - p_[i];
    if (e == 0 && v_[i] == 0) {
        *out = Axis{p_[i], v_[i], rem_[i]};
        return;
    }
    const int64_t s = e >= 0 ? 1 : -1;
    const int64_t ae = iabs(e);
    // Beyond the braking distance at the cap, ae > vc^2 / acc + vc, the curve is not needed
    // (and would overflow). Tested as vc^2 < (ae - vc) acc: floor(x / a) < k iff x < k a.
    const uint64_t vc = static_cast<uint64_t>(vcap_[i]);
    const bool far = static_cast<uint64_t>(ae) > vc &&
                     vc * vc < (static_cast<uint64_t>(ae) - vc) * static_cast<uint64_t>(acc_);
    const int64_t v_stop = far ? vcap_[i] : traj_stop_speed(ae, A, step_per_dt_, dt_us, vcap_[i]);
    const int64_t vp = v_[i] * s;  // along the direction to the target
    const int64_t v = clamp(v_stop, vp - A, vp + A);
    // The travel below one qang is carried to the next tick: truncated, a speed under one
    // qang a tick (a few qang to go over a long duration) would never move the setpoint.
    const int64_t travel = v * static_cast<int64_t>(dt_us) + rem_[i];
    const int64_t dp = fx_div_million(travel);
    if (dp >= ae || (ae <= 1 && v <= A)) {
        *out = Axis{target_[i], 0, 0};
        return;
    }
    *out = Axis{p_[i] + dp * s, v * s, travel - dp * kUsPerS};
}

void Traj::step(uint32_t dt_us) {
    if (dt_us == 0) return;
#if MIURA_TRAJ_AHEAD
    if (!prepared(dt_us)) prepare(dt_us);
    void_ahead();
    for (int i = 0; i < TRAJ_AXES; ++i) {
        p_[i] = ahead_[i].p;
        v_[i] = ahead_[i].v;
        rem_[i] = ahead_[i].rem;
    }
#else
    constants(dt_us);
    for (int i = 0; i < TRAJ_AXES; ++i) {
        Axis a;
        advance(i, dt_us, &a);
        p_[i] = a.p;
        v_[i] = a.v;
        rem_[i] = a.rem;
    }
#endif
}

void Traj::prepare(uint32_t dt_us, int axes) {
#if MIURA_TRAJ_AHEAD
    if (dt_us == 0) return;
    if (ahead_dt_ != dt_us) ahead_n_ = 0;  // none yet, or for another dt
    constants(dt_us);
    for (; ahead_n_ < TRAJ_AXES && axes > 0; ++ahead_n_, --axes) advance(ahead_n_, dt_us, &ahead_[ahead_n_]);
    ahead_dt_ = dt_us;
#else
    (void)dt_us;
    (void)axes;
#endif
}

void Traj::hold() {
    for (int i = 0; i < TRAJ_AXES; ++i) {
        target_[i] = static_cast<qang_t>(p_[i]);
        v_[i] = 0;
        rem_[i] = 0;
    }
    void_ahead();
}

bool Traj::done() const {
    for (int i = 0; i < TRAJ_AXES; ++i)
        if (p_[i] != target_[i] || v_[i] != 0) return false;
    return true;
}

}  // namespace miura
