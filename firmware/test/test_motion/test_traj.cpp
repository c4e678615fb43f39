// The interpolator: velocity and acceleration limits hold at every tick, moves land exactly
// on target without overshoot, too-short durations are stretched, long ones are honoured.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>
#include <stdint.h>

#include "fixed.h"
#include "motion/traj.h"

using namespace miura;

namespace {

constexpr double kQ = 268435456.0;
qang_t deg(double d) { return static_cast<qang_t>(lround(d * M_PI / 180 * kQ)); }

struct Run {
    int ticks = 0;
    double max_v = 0;       // rad/s seen
    double max_a = 0;       // rad/s^2 seen
    bool overshoot = false;
    bool landed = false;
};

// Steps until done (or a bound), measuring speed and acceleration from the setpoints alone.
Run run(Traj& t, uint32_t dt_us, int max_ticks, const qang_t start[2], double v0[2]) {
    Run r;
    double prev[2] = {t.setpoint(0) / kQ, t.setpoint(1) / kQ};
    double pv[2] = {v0[0], v0[1]};
    const double dt = dt_us * 1e-6;
    for (; r.ticks < max_ticks && !t.done(); ++r.ticks) {
        t.step(dt_us);
        for (int i = 0; i < 2; ++i) {
            const double p = t.setpoint(i) / kQ;
            const double v = (p - prev[i]) / dt;
            const double a = (v - pv[i]) / dt;
            r.max_v = fmax(r.max_v, fabs(v));
            r.max_a = fmax(r.max_a, fabs(a));
            const double lo = fmin(start[i], t.target(i)) / kQ, hi = fmax(start[i], t.target(i)) / kQ;
            if (p < lo - 1e-7 || p > hi + 1e-7) r.overshoot = true;
            prev[i] = p;
            pv[i] = v;
        }
    }
    r.landed = t.done() && t.setpoint(0) == t.target(0) && t.setpoint(1) == t.target(1);
    return r;
}

}  // namespace

TEST_CASE("fx_udiv64 is C's 64-bit division for every divisor and quotient width") {
    int bad = 0, n = 0;
    auto check = [&](uint64_t a, uint64_t d) {
        ++n;
        if (fx_udiv64(a, d) != a / d) ++bad;
    };
    // Divisors of every width with their neighbours, and numerators at the quotient's digit and
    // word boundaries, the remainder at both ends, the largest of all.
    for (int w = 0; w < 34; ++w) {  // and two beyond 32 bits
        const uint64_t p = 1ull << w;
        for (const uint64_t d : {p, p + 1, p - 1 + (p == 1 ? 1 : 0), 2 * p - 1, p + p / 2, 3 * p / 2 + 1}) {
            if (d == 0) continue;
            for (const uint64_t q : {uint64_t{0}, uint64_t{1}, uint64_t{0xFFFF}, uint64_t{0x10000},
                                     uint64_t{0xFFFFFFFF}, uint64_t{0x100000000}, uint64_t{0x1FFFF0000},
                                     uint64_t{0xFFFFFFFFFF}, ~uint64_t{0} / d}) {
                for (const uint64_t r : {uint64_t{0}, uint64_t{1}, d / 2, d - 1}) {
                    const uint64_t a = q * d + r;
                    if (q <= ~0ull / d && a >= q * d) check(a, d);
                }
            }
            check(~0ull, d);
        }
    }
    uint64_t x = 0x2545F4914F6CDD1Dull;
    auto next = [&x]() {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        return x;
    };
    for (int k = 0; k < 400000; ++k) {
        const uint64_t a = next() >> (k % 64);
        const uint64_t d = next() >> (k % 3 == 0 ? (k / 64) % 64 : 32 + (k / 64) % 32);  // a third wider
        if (d != 0) check(a, d);
    }
    CHECK(n > 390000);
    CHECK(bad == 0);
}

TEST_CASE("traj: minimum durations match the trapezoid and triangle formulas") {
    const TrajLimits lim{deg(60), deg(120)};  // 60 deg/s, 120 deg/s^2
    // 90 deg: 90/60 + 60/120 = 2.0 s
    CHECK(llabs(traj_min_us(deg(90), lim) - 2000000) < 50);
    // 20 deg < v^2/a = 30 deg: triangle 2*sqrt(20/120) = 0.8165 s
    CHECK(llabs(traj_min_us(deg(20), lim) - 816497) < 50);
    CHECK(traj_min_us(0, lim) == 0);
    CHECK(traj_min_us(-deg(90), lim) == traj_min_us(deg(90), lim));
}

TEST_CASE("traj: limits hold at every tick, for many moves and loop rates") {
    uint32_t seed = 12345;
    auto rnd = [&seed](double lo, double hi) {
        seed = seed * 1664525u + 1013904223u;
        return lo + (hi - lo) * (seed >> 8) / double(1 << 24);
    };
    const int rates[] = {50, 100, 200, 333, 500};
    for (int k = 0; k < 60; ++k) {
        const int hz = rates[k % 5];
        const uint32_t dt_us = 1000000 / hz;
        const double vdeg = rnd(10, 300), adeg = rnd(20, 400);
        const TrajLimits lim{deg(vdeg), deg(adeg)};
        Traj t;
        const qang_t start[2] = {deg(rnd(5, 120)), deg(rnd(5, 120))};
        t.reset(start);
        const qang_t target[2] = {deg(rnd(5, 120)), deg(rnd(5, 120))};
        const int32_t ms = (k % 3 == 0) ? -1 : static_cast<int32_t>(rnd(0, 3000));
        const int32_t planned = t.plan(target, ms, lim);
        CAPTURE(k);
        CAPTURE(hz);
        CAPTURE(vdeg);
        CAPTURE(adeg);
        CAPTURE(planned);
        double v0[2] = {0, 0};
        const Run r = run(t, dt_us, 100000, start, v0);
        CHECK(r.landed);
        CHECK_FALSE(r.overshoot);
        // Setpoints are whole qang, with the travel below one carried to the next tick: speed
        // measured from them resolves 1 qang per tick, acceleration 2 qang per tick squared.
        const double dt = dt_us * 1e-6;
        CHECK(r.max_v <= vdeg * M_PI / 180 * 1.0001 + 1.0 / kQ / dt + 1e-6);
        CHECK(r.max_a <= adeg * M_PI / 180 * 1.0001 + 2.0 / kQ / (dt * dt) + 1e-6);
        CHECK(planned >= ms);
        // Arrives when planned, to within two ticks.
        CHECK(r.ticks * dt_us / 1000.0 <= planned + 2 * dt_us / 1000.0 + 1);
        CHECK(r.ticks * dt_us / 1000.0 >= planned - 2 * dt_us / 1000.0 - 1);
    }
}

TEST_CASE("traj: a too-short duration is stretched, a long one honoured") {
    const TrajLimits lim{deg(60), deg(120)};
    Traj t;
    const qang_t start[2] = {deg(10), deg(10)};
    t.reset(start);
    const qang_t target[2] = {deg(100), deg(40)};
    CHECK(t.plan(target, 100, lim) == 2000);  // 90 deg needs 2 s
    t.reset(start);
    CHECK(t.plan(target, 5000, lim) == 5000);
    double v0[2] = {0, 0};
    const Run r = run(t, 10000, 100000, start, v0);
    CHECK(r.landed);
    CHECK(abs(r.ticks - 500) <= 2);
    // Both axes arrive together: the faster one was slowed, not the other way round.
    CHECK(r.max_v < deg(60) / kQ);
}

TEST_CASE("traj: a new move mid-motion starts from the current setpoint within limits") {
    const TrajLimits lim{deg(90), deg(180)};
    Traj t;
    const qang_t start[2] = {deg(20), deg(20)};
    t.reset(start);
    const qang_t a[2] = {deg(110), deg(110)};
    t.plan(a, -1, lim);
    for (int i = 0; i < 40; ++i) t.step(10000);  // at speed now
    const qang_t mid[2] = {t.setpoint(0), t.setpoint(1)};
    CHECK(mid[0] > start[0]);
    double v0[2] = {t.velocity(0) / kQ, t.velocity(1) / kQ};
    CHECK(v0[0] > 0.5);
    const qang_t back[2] = {deg(30), deg(60)};  // reverse
    t.plan(back, -1, lim);
    CHECK(t.setpoint(0) == mid[0]);  // planning does not move the setpoint
    const qang_t lo[2] = {deg(20), deg(20)}, hi[2] = {deg(110), deg(110)};
    (void)lo;
    (void)hi;
    // Overshoot past the old direction is expected (it has to brake), the limits are not.
    Run r;
    double prev[2] = {mid[0] / kQ, mid[1] / kQ};
    double pv[2] = {v0[0], v0[1]};
    int n = 0;
    for (; n < 100000 && !t.done(); ++n) {
        t.step(10000);
        for (int i = 0; i < 2; ++i) {
            const double p = t.setpoint(i) / kQ, v = (p - prev[i]) / 0.01, acc = (v - pv[i]) / 0.01;
            r.max_v = fmax(r.max_v, fabs(v));
            r.max_a = fmax(r.max_a, fabs(acc));
            prev[i] = p;
            pv[i] = v;
        }
    }
    CHECK(t.done());
    CHECK(t.setpoint(0) == back[0]);
    CHECK(t.setpoint(1) == back[1]);
    CHECK(r.max_v <= 90 * M_PI / 180 * 1.0001);
    CHECK(r.max_a <= 180 * M_PI / 180 * 1.0001 + 1e-3);
}

TEST_CASE("traj: hold stops at once at the current setpoint") {
    const TrajLimits lim{deg(60), deg(120)};
    Traj t;
    const qang_t start[2] = {deg(10), deg(10)};
    t.reset(start);
    const qang_t target[2] = {deg(100), deg(100)};
    t.plan(target, -1, lim);
    for (int i = 0; i < 50; ++i) t.step(10000);
    const qang_t here = t.setpoint(0);
    t.hold();
    CHECK(t.done());
    for (int i = 0; i < 10; ++i) t.step(10000);
    CHECK(t.setpoint(0) == here);
    CHECK(t.target(0) == here);
}

TEST_CASE("traj: an axis a few qang from its target lands, however slow its planned speed") {
    // After enable the setpoint is the servo estimate, a few qang off a round target: planned
    // beside a longer move on the other axis, its cruise speed is under one qang a tick.
    const TrajLimits lim{deg(60), deg(120)};
    for (int off : {1, 2, 14, 90}) {
        const qang_t start[2] = {deg(60) - off, deg(60) - off};
        Traj t;
        t.reset(start);
        const qang_t target[2] = {deg(60), deg(61)};
        CHECK(t.plan(target, -1, lim) > 0);
        double v0[2] = {0, 0};
        const Run r = run(t, 10000, 1000, start, v0);
        CHECK_MESSAGE(r.landed, "offset ", off, " qang did not land");
        CHECK(!r.overshoot);
        CHECK(r.ticks < 30);
    }
}

namespace {

// The interpolator's step written with plain 64-bit divisions: Traj divides less (cached
// per-tick constants, a reciprocal for 10^6, products in place of quotients where they are
// exact) and must give the same setpoints and velocities bit for bit.
struct RefAxis {
    int64_t p, v, vcap, rem;
    int64_t target;
};

int64_t ref_stop_speed(int64_t e, int64_t A, uint32_t dt_us, int64_t vcap) {
    if (A <= 0) return vcap;
    const int64_t e_dt = e * 1000000 / dt_us;
    const uint64_t h = static_cast<uint64_t>(A / 2);
    const int64_t a = A * 1000000 / dt_us;
    const uint64_t vv = 2ull * static_cast<uint64_t>(a) * static_cast<uint64_t>(e) + h * h;
    const double root = floor(sqrt(static_cast<double>(vv)));
    uint64_t r = static_cast<uint64_t>(root);
    while (r * r > vv) --r;
    while ((r + 1) * (r + 1) <= vv) ++r;
    int64_t n = (static_cast<int64_t>(r) - static_cast<int64_t>(h)) / A - 1;
    if (n < 0) n = 0;
    for (int k = 0; k < 4; ++k, ++n) {
        const int64_t v = (e_dt + A * n * (n + 1) / 2) / (n + 1);
        if (v < (n + 1) * A) return v < vcap ? v : vcap;
    }
    return vcap;
}

void ref_step(RefAxis& x, int64_t acc, uint32_t dt_us) {
    const int64_t A = acc * dt_us / 1000000;
    const int64_t e = x.target - x.p;
    if (e == 0 && x.v == 0) return;
    const int64_t s = e >= 0 ? 1 : -1;
    const int64_t ae = e < 0 ? -e : e;
    const uint64_t vc = static_cast<uint64_t>(x.vcap);
    const bool far = static_cast<uint64_t>(ae) > vc * vc / static_cast<uint64_t>(acc) + vc;
    const int64_t v_stop = far ? x.vcap : ref_stop_speed(ae, A, dt_us, x.vcap);
    const int64_t vp = x.v * s;
    const int64_t v = v_stop < vp - A ? vp - A : (v_stop > vp + A ? vp + A : v_stop);
    const int64_t travel = v * static_cast<int64_t>(dt_us) + x.rem;
    const int64_t dp = travel / 1000000;
    if (dp >= ae || (ae <= 1 && v <= A)) {
        x.p = x.target;
        x.v = 0;
        x.rem = 0;
        return;
    }
    x.rem = travel - dp * 1000000;
    x.p += dp * s;
    x.v = v * s;
}

}  // namespace

TEST_CASE("traj: every tick equals the plain-division formulas, re-plans mid-motion included") {
    uint32_t seed = 777;
    auto rnd = [&seed](double lo, double hi) {
        seed = seed * 1664525u + 1013904223u;
        return lo + (hi - lo) * (seed >> 8) / double(1 << 24);
    };
    const uint32_t dts[] = {20000, 10000, 5000, 3003, 2000, 7001};  // some do not divide 10^6
    long ticks = 0, bad = 0;
    for (int k = 0; k < 120; ++k) {
        const uint32_t dt_us = dts[k % 6];
        Traj t;
        const qang_t start[2] = {deg(rnd(5, 120)), deg(rnd(5, 120))};
        t.reset(start);
        RefAxis ref[2];
        for (int i = 0; i < 2; ++i) ref[i] = RefAxis{start[i], 0, 0, 0, start[i]};
        for (int leg = 0; leg < 3; ++leg) {
            const TrajLimits lim{deg(rnd(1, 300)), deg(rnd(5, 400))};
            const qang_t target[2] = {deg(rnd(5, 120)), deg(rnd(5, 120))};
            const int32_t ms = (k + leg) % 3 == 0 ? -1 : static_cast<int32_t>(rnd(0, 4000));
            t.plan(target, ms, lim);
            for (int i = 0; i < 2; ++i) {
                // The plan itself is shared code: take its caps, check the steps.
                ref[i].target = target[i];
                ref[i].vcap = 0;
            }
            // Recover the caps the plan chose from one probe copy: traj_cruise_for is public.
            const int64_t d0 = target[0] - ref[0].p, d1 = target[1] - ref[1].p;
            int64_t t_us = traj_min_us(d0, lim);
            if (traj_min_us(d1, lim) > t_us) t_us = traj_min_us(d1, lim);
            if (ms >= 0 && static_cast<int64_t>(ms) * 1000 > t_us) t_us = static_cast<int64_t>(ms) * 1000;
            ref[0].vcap = traj_cruise_for(d0, t_us, lim);
            ref[1].vcap = traj_cruise_for(d1, t_us, lim);
            // A leg runs to the end, or is cut short by the next plan (mid-motion).
            const int steps = leg < 2 ? static_cast<int>(rnd(1, 400)) : 200000;
            for (int n = 0; n < steps && !t.done(); ++n, ++ticks) {
                t.step(dt_us);
                for (int i = 0; i < 2; ++i) {
                    ref_step(ref[i], lim.acc, dt_us);
                    bad += t.setpoint(i) != ref[i].p || t.velocity(i) != ref[i].v;
                }
            }
        }
        CAPTURE(k);
        CHECK(t.done());
    }
    CHECK(ticks > 20000);
    CHECK(bad == 0);
}
