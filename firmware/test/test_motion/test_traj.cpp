// The interpolator: velocity and acceleration limits hold at every tick, moves land exactly
// on target without overshoot, too-short durations are stretched, long ones are honoured.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>
#include <stdint.h>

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
    for (; r.ticks < max_ticks && !t.traj_done(); ++r.ticks) {
        t.traj_step(dt_us);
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
    r.landed = t.traj_done() && t.setpoint(0) == t.target(0) && t.setpoint(1) == t.target(1);
    return r;
}

}  // namespace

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
        t.traj_reset(start);
        const qang_t target[2] = {deg(rnd(5, 120)), deg(rnd(5, 120))};
        const int32_t ms = (k % 3 == 0) ? -1 : static_cast<int32_t>(rnd(0, 3000));
        const int32_t planned = t.traj_plan(target, ms, lim);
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
    t.traj_reset(start);
    const qang_t target[2] = {deg(100), deg(40)};
    CHECK(t.traj_plan(target, 100, lim) == 2000);  // 90 deg needs 2 s
    t.traj_reset(start);
    CHECK(t.traj_plan(target, 5000, lim) == 5000);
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
    t.traj_reset(start);
    const qang_t a[2] = {deg(110), deg(110)};
    t.traj_plan(a, -1, lim);
    for (int i = 0; i < 40; ++i) t.traj_step(10000);  // at speed now
    const qang_t mid[2] = {t.setpoint(0), t.setpoint(1)};
    CHECK(mid[0] > start[0]);
    double v0[2] = {t.velocity(0) / kQ, t.velocity(1) / kQ};
    CHECK(v0[0] > 0.5);
    const qang_t back[2] = {deg(30), deg(60)};  // reverse
    t.traj_plan(back, -1, lim);
    CHECK(t.setpoint(0) == mid[0]);  // planning does not move the setpoint
    const qang_t lo[2] = {deg(20), deg(20)}, hi[2] = {deg(110), deg(110)};
    (void)lo;
    (void)hi;
    // Overshoot past the old direction is expected (it has to brake), the limits are not.
    Run r;
    double prev[2] = {mid[0] / kQ, mid[1] / kQ};
    double pv[2] = {v0[0], v0[1]};
    int n = 0;
    for (; n < 100000 && !t.traj_done(); ++n) {
        t.traj_step(10000);
        for (int i = 0; i < 2; ++i) {
            const double p = t.setpoint(i) / kQ, v = (p - prev[i]) / 0.01, acc = (v - pv[i]) / 0.01;
            r.max_v = fmax(r.max_v, fabs(v));
            r.max_a = fmax(r.max_a, fabs(acc));
            prev[i] = p;
            pv[i] = v;
        }
    }
    CHECK(t.traj_done());
    CHECK(t.setpoint(0) == back[0]);
    CHECK(t.setpoint(1) == back[1]);
    CHECK(r.max_v <= 90 * M_PI / 180 * 1.0001);
    CHECK(r.max_a <= 180 * M_PI / 180 * 1.0001 + 1e-3);
}

TEST_CASE("traj: hold stops at once at the current setpoint") {
    const TrajLimits lim{deg(60), deg(120)};
    Traj t;
    const qang_t start[2] = {deg(10), deg(10)};
    t.traj_reset(start);
    const qang_t target[2] = {deg(100), deg(100)};
    t.traj_plan(target, -1, lim);
    for (int i = 0; i < 50; ++i) t.traj_step(10000);
    const qang_t here = t.setpoint(0);
    t.traj_hold();
    CHECK(t.traj_done());
    for (int i = 0; i < 10; ++i) t.traj_step(10000);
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
        t.traj_reset(start);
        const qang_t target[2] = {deg(60), deg(61)};
        CHECK(t.traj_plan(target, -1, lim) > 0);
        double v0[2] = {0, 0};
        const Run r = run(t, 10000, 1000, start, v0);
        CHECK_MESSAGE(r.landed, "offset ", off, " qang did not land");
        CHECK(!r.overshoot);
        CHECK(r.ticks < 30);
    }
}
