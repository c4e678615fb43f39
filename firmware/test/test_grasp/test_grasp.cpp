// The grasp cycle with simulated fingers: phases and their events, passive adaptation (a
// finger blocked early stops while the others go on), preload at contact, the stall timeout,
// release and open, both routings, both kinds of contact sensing.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>

#include <vector>

#include "../fakes/rig.h"
#include "grasp/grasp.h"
#include "proto/proto.h"
#include <string>
#include "motion/seg_map.h"

using namespace miura;
using fakes::deg;
using fakes::Rig;
using fakes::SimServoBus;
using fakes::to_deg;

namespace {

double theta_deg(Rig& r, int j) {
    const Status s = r.st();
    return to_deg(segmap_theta(r.ctl.design(), s.seg[j].beta[0], s.seg[j].beta[1]));
}
double target_theta_deg(Rig& r, int j) {
    const Status s = r.st();
    return to_deg(segmap_theta(r.ctl.design(), s.seg[j].target[0], s.seg[j].target[1]));
}
// Servo angle (rad) of finger bend theta (deg) with antagonistic routing: Theta r_d / r_p.
double servo_of_theta(const Rig& r, double theta) {
    return theta * M_PI / 180 * fakes::q_rad(r.ctl.design().r_d) / fakes::q_rad(r.ctl.config().pulley_r);
}
void block(Rig& r, int id, double at_theta_deg) {
    auto& s = r.bus.servo[id];
    s.has_block = true;
    s.block_q = servo_of_theta(r, at_theta_deg);
    s.block_dir = +1;
}
GraspParams params() {
    GraspParams p{};
    grasp_params_default(&p);
    return p;
}

// Milliseconds from the first event of phase `from` to the first of phase `to` after it.
struct PhaseClock {
    Rig& r;
    explicit PhaseClock(Rig& rig) : r(rig) {}
    uint32_t at(GraspPhase ph) {
        REQUIRE(r.run_until([&] { return r.st().phase == ph; }, 120000, 500));
        return r.clock.now_ms();
    }
};

// Largest folding-angle change (rad, as qang) of a finger between two bends.
int64_t sweep_qang(const Rig& r, qang_t from_theta, qang_t to_theta) {
    TendonRig rig{};
    REQUIRE(segmap_rig(r.ctl.config(), r.ctl.design(), &rig));
    qang_t a1 = 0, a2 = 0, b1 = 0, b2 = 0;
    REQUIRE(segmap_finger_betas(r.ctl.config(), r.ctl.design(), rig, from_theta, &a1, &a2) == TendonStatus::ok);
    REQUIRE(segmap_finger_betas(r.ctl.config(), r.ctl.design(), rig, to_theta, &b1, &b2) == TendonStatus::ok);
    const int64_t d1 = llabs(static_cast<int64_t>(b1) - a1), d2 = llabs(static_cast<int64_t>(b2) - a2);
    return d1 > d2 ? d1 : d2;
}

qang_t finger_limit(const Rig& r) {
    TendonRig rig{};
    REQUIRE(segmap_rig(r.ctl.config(), r.ctl.design(), &rig));
    qang_t lo = 0, hi = 0;
    segmap_finger_theta_range(r.ctl.config(), r.ctl.design(), rig, &lo, &hi);
    return hi;
}

// One closing sweep with nothing to meet: how long acquire took (ms) and the fastest
// folding-angle rate (deg/s) any finger's setpoint moved at meanwhile.
struct Sweep {
    double ms;
    double peak_deg_s;
};
Sweep acquire_sweep(Rig& r, const GraspParams& p) {
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::acquire; }, 20000));
    const uint32_t t0 = r.clock.now_ms();
    double peak = 0;
    Status prev = r.st();
    uint32_t tprev = t0;
    while (r.st().phase == GraspPhase::acquire) {
        r.run_ms(20);
        const Status now = r.st();
        const uint32_t t = r.clock.now_ms();
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 2; ++k) {
                const double rate = fabs(to_deg(now.seg[j].setpoint[k] - prev.seg[j].setpoint[k])) * 1000.0 / (t - tprev);
                peak = rate > peak ? rate : peak;
            }
        prev = now;
        tprev = t;
        REQUIRE(t - t0 < 120000);
    }
    return Sweep{static_cast<double>(r.clock.now_ms() - t0), peak};
}

}  // namespace

TEST_CASE("grasp: with nothing to hold every finger closes to its limit") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    r.run_ms(50);
    CHECK(r.state() == State::grasping);
    CHECK(r.ctl.grasp(GraspAction::close, params()) == Err::busy);
    int32_t planned = 0;
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::busy);  // the cycle owns the fingers
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    const Status s = r.st();
    CHECK(s.state == State::idle);
    CHECK(s.phase == GraspPhase::hold);
    for (int j = 0; j < 3; ++j) CHECK_FALSE(s.seg[j].contact);
    const std::vector<GraspPhase> want = {GraspPhase::pregrasp, GraspPhase::acquire, GraspPhase::secure,
                                          GraspPhase::hold};
    CHECK(r.events.phases() == want);
    qang_t lo = 0, hi = 0;
    TendonRig rig{};
    REQUIRE(segmap_rig(r.ctl.config(), r.ctl.design(), &rig));
    segmap_finger_theta_range(r.ctl.config(), r.ctl.design(), rig, &lo, &hi);
    // Default design: side 2 reaches beta_max first, S2 = 0.5 + r_d Theta / 2mh = sin 60 deg.
    CHECK(fabs(to_deg(hi) - 118.43) < 0.05);
    for (int j = 0; j < 3; ++j) CHECK(fabs(theta_deg(r, j) - to_deg(hi)) < 0.5);
}

TEST_CASE("grasp: passive adaptation - a finger blocked early stops, the others go on") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    block(r, 1, 30);  // finger 0 meets the object at a 30 deg bend
    block(r, 2, 70);  // finger 1 at 70 deg
    // finger 2 meets nothing
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    // Run to finger 0's contact.
    REQUIRE(r.run_until([&] { return r.st().seg[0].contact; }, 15000));
    CHECK(r.state() == State::grasping);
    const double f1_at_contact = theta_deg(r, 1), f2_at_contact = theta_deg(r, 2);
    CHECK(f1_at_contact < 40);
    r.run_ms(1000);
    // Finger 0 holds near the object; the others kept closing.
    CHECK(theta_deg(r, 0) < 31);
    CHECK(theta_deg(r, 1) > f1_at_contact + 5);
    CHECK(theta_deg(r, 2) > f2_at_contact + 5);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    const Status s = r.st();
    CHECK(s.state == State::idle);
    CHECK(s.phase == GraspPhase::hold);
    CHECK(s.seg[0].contact);
    CHECK(s.seg[1].contact);
    CHECK_FALSE(s.seg[2].contact);
    // Each finger in contact holds its contact pose plus the preload; the free one its limit.
    const double preload = to_deg(r.ctl.config().preload);
    CHECK(fabs(target_theta_deg(r, 0) - (30 + preload)) < 1.0);
    CHECK(fabs(target_theta_deg(r, 1) - (70 + preload)) < 1.0);
    CHECK(theta_deg(r, 0) < theta_deg(r, 1));
    CHECK(theta_deg(r, 1) < theta_deg(r, 2));
    CHECK(r.events.count(EventKind::contact) >= 2);
    // Holding quietly: no stall, no fault.
    r.run_ms(5000);
    CHECK(r.state() == State::idle);
}

TEST_CASE("grasp: the cycle time is configurable") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    GraspParams p = params();
    p.cycle_ms = 4000;
    const uint32_t t0 = r.clock.now_ms();
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    const uint32_t fast = r.clock.now_ms() - t0;
    CHECK(fast <= 4000);
    REQUIRE(r.ctl.grasp(GraspAction::open, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::open; }, 15000));
    p.cycle_ms = 10000;
    const uint32_t t1 = r.clock.now_ms();
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 20000));
    const uint32_t slow = r.clock.now_ms() - t1;
    CHECK(slow > fast + 2000);
    CHECK(slow <= 10000);
}

TEST_CASE("grasp: open returns to the open pose, release backs off from the object") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    block(r, 1, 40);
    block(r, 2, 40);
    block(r, 3, 40);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    REQUIRE(r.st().seg[2].contact);
    r.events.ev.clear();
    REQUIRE(r.ctl.grasp(GraspAction::release, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::none; }, 15000));
    CHECK(r.st().fault == FaultReason::none);  // a finger standing while its goal comes back is no jam
    for (int j = 0; j < 3; ++j) {
        CHECK(theta_deg(r, j) < 40 - 5);
        CHECK_FALSE(r.st().seg[j].contact);
    }
    CHECK(r.events.phases() == std::vector<GraspPhase>{GraspPhase::release, GraspPhase::none});
    // Nothing is held now: release again is refused, open is fine.
    CHECK(r.ctl.grasp(GraspAction::release, params()) == Err::bad_arg);
    r.events.ev.clear();
    REQUIRE(r.ctl.grasp(GraspAction::open, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::open; }, 15000));
    for (int j = 0; j < 3; ++j) CHECK(fabs(theta_deg(r, j)) < 0.5);
    CHECK(r.events.phases() == std::vector<GraspPhase>{GraspPhase::release, GraspPhase::open});
    CHECK(r.state() == State::idle);
}

TEST_CASE("grasp: STS senses contact by load; a stall past stall_ms loses the preload, then faults") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    block(r, 1, 35);
    block(r, 2, 35);
    block(r, 3, 35);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    Status s = r.st();
    CHECK(s.seg[0].contact);
    CHECK(theta_deg(r, 0) < 36);
    // The preload pushes into the object: load beyond the threshold (a stiff object).
    const double preload = to_deg(r.ctl.config().preload);
    CHECK(fabs(target_theta_deg(r, 0) - (35 + preload)) < 1.0);
    r.run_ms(r.ctl.config().stall_ms + 500);
    // Relieved: holds at the contact pose, no longer stalled, no fault.
    CHECK(fabs(target_theta_deg(r, 0) - 35) < 1.0);
    CHECK(r.state() == State::idle);
    CHECK(r.st().seg[0].contact);
    // A jammed servo that stays at full load after that is a stall fault.
    r.bus.servo[2].stuck_load = true;
    r.run_ms(2 * r.ctl.config().stall_ms + 500);
    s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_stalled);
    CHECK(s.servo[1].fault == static_cast<uint8_t>(ServoFault::stalled));
    CHECK(s.phase == GraspPhase::none);
    CHECK(r.events.phases().back() == GraspPhase::none);  // a stall in hold ends the cycle: an event
}

TEST_CASE("grasp: single-tendon routing - slack poses refused, the cycle still works") {
    Rig r(RigKind::gripper, SimServoBus::Kind::zp, [](Config& c) { c.routing = Routing::single; });
    CHECK_FALSE(r.st().config_defaulted);
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    CHECK(r.ctl.bend(0, deg(-10), -1, &planned) == Err::unreachable);  // the tendon would push
    REQUIRE(r.ctl.bend(0, deg(30), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    CHECK(fabs(theta_deg(r, 0) - 30) < 0.5);
    CHECK(fabs(to_deg(r.st().seg[0].beta[1]) - 60) < 0.01);  // side 2 stays at rest
    GraspParams p = params();
    p.open_theta = deg(-5);
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::unreachable);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 15000));
    CHECK(r.st().phase == GraspPhase::hold);
}

TEST_CASE("grasp: refused where it makes no sense, changing nothing") {
    Rig c(RigKind::continuum);
    REQUIRE(c.enable() == Err::ok);
    CHECK(c.ctl.grasp(GraspAction::close, params()) == Err::bad_arg);
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    GraspParams p = params();
    p.fingers = 8;  // no finger 3
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p = params();
    p.close_theta = deg(170);
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::unreachable);
    CHECK(r.st().phase == GraspPhase::none);
    CHECK(r.events.phases().empty());
}

TEST_CASE("grasp: stop and disable abort the cycle") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    r.run_ms(3000);
    REQUIRE(r.state() == State::grasping);
    REQUIRE(r.ctl.stop() == Err::ok);
    CHECK(r.st().phase == GraspPhase::none);
    CHECK(r.state() == State::idle);
    CHECK(r.events.phases().back() == GraspPhase::none);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    r.run_ms(3000);
    REQUIRE(r.ctl.disable() == Err::ok);
    CHECK(r.st().phase == GraspPhase::none);
    CHECK(r.state() == State::disabled);
}

TEST_CASE("grasp unit: only the fingers in the mask take part") {
    Grasp g;
    GraspParams p = params();
    p.cycle_ms = 1000;
    p.preload = deg(2);
    p.close_theta = deg(90);
    p.fingers = 0b101;
    GraspLimits lim{deg(-100), deg(100), 500};
    REQUIRE(g.start(GraspAction::close, p, 3, lim, 0) == Err::ok);
    GraspFinger io[3] = {{false, true, 0}, {false, true, 0}, {false, true, 0}};
    GraspCmd cmd[3];
    bool changed = false;
    uint8_t stalled = 0;
    g.step(0, io, cmd, &changed, &stalled);
    CHECK(changed);
    CHECK(g.phase() == GraspPhase::pregrasp);
    CHECK(cmd[0].move);
    CHECK_FALSE(cmd[1].move);
    CHECK(cmd[2].move);
    g.step(10, io, cmd, &changed, &stalled);
    CHECK(g.phase() == GraspPhase::acquire);
    CHECK(cmd[0].theta == deg(90));
    CHECK(cmd[0].ms == 500);  // 50 % of the cycle
    CHECK_FALSE(cmd[1].move);
}

TEST_CASE("grasp: a watchdog fault mid-cycle ends the cycle with a phase event, holding") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    r.run_ms(2500);
    REQUIRE(r.state() == State::grasping);
    r.feed = false;
    r.run_ms(1200);
    const Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::watchdog);
    CHECK(s.phase == GraspPhase::none);
    CHECK(r.events.phases().back() == GraspPhase::none);
    for (int j = 0; j < 3; ++j) CHECK(s.seg[j].setpoint[0] == s.seg[j].target[0]);
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);
}

// ---------------------------------------------------------------- per-grasp speed and threshold

TEST_CASE("grasp: a given closing speed sets the sweep's pace; half the speed takes twice as long") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    const Config before = r.ctl.config();
    const int64_t d = sweep_qang(r, 0, finger_limit(r));
    REQUIRE(d > deg(20));
    double took[2] = {0, 0};
    const double speeds[2] = {40, 20};
    for (int i = 0; i < 2; ++i) {
        GraspParams p = params();
        p.speed = deg(speeds[i]);
        const Sweep sw = acquire_sweep(r, p);
        took[i] = sw.ms;
        // Trapezoid at that speed: d / v + v / a (the ramps), give or take the loop's ticks.
        const double want = to_deg(static_cast<qang_t>(d)) / speeds[i] + speeds[i] / to_deg(before.acc_max);
        CHECK(fabs(sw.ms / 1000.0 - want) < 0.05 * want + 0.05);
        CHECK(sw.peak_deg_s <= speeds[i] * 1.02 + 0.5);   // never faster than asked
        CHECK(sw.peak_deg_s >= speeds[i] * 0.95);         // and it does cruise at it
        REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 20000));
        REQUIRE(r.ctl.grasp(GraspAction::open, params()) == Err::ok);
        REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::open; }, 20000));
    }
    // Proportional: the sweep is long against the ramps, so half the speed is about twice the time.
    CHECK(took[1] / took[0] > 1.7);
    CHECK(took[1] / took[0] < 2.0);
    // For that cycle only: the configuration is untouched and the next close paces by ms again,
    // its sweep taking its 50 % share of the cycle (grasp_ms 10 s: 5 s).
    CHECK(r.ctl.config().vel_max == before.vel_max);
    CHECK(r.ctl.config().grasp_ms == before.grasp_ms);
    const Sweep dflt = acquire_sweep(r, params());
    CHECK(fabs(dflt.ms - before.grasp_ms * Grasp::kAcquirePct / 100.0) < 100);
}

TEST_CASE("grasp: ms is the whole cycle, and a given speed replaces only the sweep's share") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    GraspParams p = params();
    p.cycle_ms = 8000;
    p.speed = r.ctl.config().vel_max;  // the fastest allowed
    const uint32_t t0 = r.clock.now_ms();
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::acquire; }, 20000));
    const uint32_t pregrasp = r.clock.now_ms() - t0;
    // Pregrasp still takes its 20 % share of ms (the fingers are there already: 0 distance).
    CHECK(pregrasp <= 8000 * Grasp::kPregraspPct / 100 + 50);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::secure; }, 20000));
    const uint32_t sweep = r.clock.now_ms() - t0 - pregrasp;
    const double want = to_deg(static_cast<qang_t>(sweep_qang(r, 0, finger_limit(r)))) / 60.0 + 60.0 / 180.0;
    CHECK(fabs(sweep / 1000.0 - want) < 0.05 * want + 0.05);
    CHECK(sweep < 8000 * Grasp::kAcquirePct / 100);  // not its 4 s share
}

namespace {
// Closes on an object that finger 0 meets at 40 deg of bend, at a fixed speed; returns the ms
// from the start of acquire until finger 0 reports contact, and the bend it stopped at.
struct Touch {
    double ms;
    double theta_deg;
    double overshoot_deg;  // how far the setpoint had gone past the object when contact was seen
};
Touch touch(Rig& r, const GraspParams& p) {
    REQUIRE(r.enable() == Err::ok);
    block(r, 1, 40);
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::acquire; }, 20000, 250));
    const uint32_t t0 = r.clock.now_ms();
    double set_theta = 0;
    REQUIRE(r.run_until(
        [&] {
            const Status s = r.st();
            set_theta = to_deg(segmap_theta(r.ctl.design(), s.seg[0].setpoint[0], s.seg[0].setpoint[1]));
            return s.seg[0].contact;
        },
        20000, 250));
    Touch t{static_cast<double>(r.clock.now_ms() - t0), 0, set_theta - 40};
    REQUIRE(r.run_until([&] { return r.state() != State::grasping; }, 30000));
    t.theta_deg = target_theta_deg(r, 0) - to_deg(r.ctl.config().preload);
    return t;
}
}  // namespace

TEST_CASE("grasp: ZP - a tighter contact_err sees the object sooner, a looser one later") {
    GraspParams p = params();
    p.speed = deg(20);
    Rig tight_rig, loose_rig, cfg_rig;
    p.contact_err = deg(3);
    const Touch tight = touch(tight_rig, p);
    p.contact_err = deg(16);
    const Touch loose = touch(loose_rig, p);
    p.contact_err = -1;  // the configuration's 8 deg
    const Touch dflt = touch(cfg_rig, p);
    CAPTURE(tight.ms);
    CAPTURE(dflt.ms);
    CAPTURE(loose.ms);
    // The position error grows as the setpoint runs on past the blocked servo: the threshold is
    // crossed sooner the smaller it is, and the setpoint has overshot the object less.
    CHECK(tight.ms < dflt.ms);
    CHECK(dflt.ms < loose.ms);
    CHECK(tight.overshoot_deg < dflt.overshoot_deg);
    CHECK(dflt.overshoot_deg < loose.overshoot_deg);
    // Every finger still stops at the object: the contact pose comes from feedback.
    for (const Touch* t : {&tight, &dflt, &loose}) CHECK(fabs(t->theta_deg - 40) < 1.5);
    // The error is servo angle; the overshoot in bend scales with it (r_d / r_p servo degrees per
    // bend degree), so the looser threshold lets the setpoint run (16 - 3) deg of servo further.
    const double servo_per_bend = servo_of_theta(tight_rig, 1.0) * 180 / M_PI;
    CHECK(fabs((loose.overshoot_deg - tight.overshoot_deg) * servo_per_bend - 13) < 3);
    // The override was for that cycle: the configuration kept its threshold.
    CHECK(tight_rig.ctl.config().contact_err == cfg_rig.ctl.config().contact_err);
}

TEST_CASE("grasp: STS - a lower contact_load sees the object sooner, a higher one later") {
    GraspParams p = params();
    p.speed = deg(10);
    double ms[3] = {0, 0, 0};
    const int16_t loads[3] = {150, -1, 850};  // -1: the configuration's 500
    for (int i = 0; i < 3; ++i) {
        Rig r(RigKind::gripper, SimServoBus::Kind::sts);
        p.contact_load = loads[i];
        const Touch t = touch(r, p);
        CHECK(fabs(t.theta_deg - 40) < 1.5);
        ms[i] = t.ms;
        CHECK(r.ctl.config().contact_load == 500);
    }
    CAPTURE(ms[0]);
    CAPTURE(ms[1]);
    CAPTURE(ms[2]);
    // The load rises with how far the goal is past the object: a lower threshold trips earlier.
    CHECK(ms[0] < ms[1]);
    CHECK(ms[1] < ms[2]);
}

TEST_CASE("grasp: a threshold override ends with its cycle") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    GraspParams p = params();
    p.contact_err = deg(0.5);  // below the tracking error of a moving ZP servo: contact at once
    p.speed = deg(40);
    REQUIRE(r.ctl.grasp(GraspAction::close, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().seg[0].contact; }, 20000));
    CHECK(theta_deg(r, 0) < 30);  // a false contact, as physics says for so tight a threshold
    REQUIRE(r.ctl.stop() == Err::ok);
    // The cycle is over: a plain bend at the same speed uses the configuration's 8 deg again.
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(0), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    REQUIRE(r.ctl.bend(0, deg(60), -1, &planned) == Err::ok);
    bool seen = false;
    for (uint32_t t = 0; t < static_cast<uint32_t>(planned) + 300; t += 10) {
        r.run_ms(10);
        seen = seen || r.st().seg[0].contact;
    }
    CHECK_FALSE(seen);
    CHECK(fabs(theta_deg(r, 0) - 60) < 0.5);
}

TEST_CASE("grasp: speed and threshold overrides refused where they do not apply, changing nothing") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    const qang_t vmax = r.ctl.config().vel_max;
    GraspParams p = params();
    p.speed = vmax + 1;  // above the velocity limit: refused, not clamped
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p.speed = 0;
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p.speed = -5;
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p = params();
    p.contact_load = 300;  // a ZP bus has no load feedback
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p = params();
    p.contact_err = 0;
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p.contact_err = deg(181);
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p = params();
    p.speed = deg(20);  // close only
    CHECK(r.ctl.grasp(GraspAction::open, p) == Err::bad_arg);
    CHECK(r.st().phase == GraspPhase::none);
    CHECK(r.events.phases().empty());
    // At the limit itself it is accepted.
    p = params();
    p.speed = vmax;
    CHECK(r.ctl.grasp(GraspAction::close, p) == Err::ok);

    Rig s(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(s.enable() == Err::ok);
    p = params();
    p.contact_err = deg(3);  // an STS bus senses load
    CHECK(s.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p = params();
    p.contact_load = 1001;
    CHECK(s.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    p.contact_load = 0;
    CHECK(s.ctl.grasp(GraspAction::close, p) == Err::bad_arg);
    CHECK(s.st().phase == GraspPhase::none);
    p.contact_load = 1000;
    CHECK(s.ctl.grasp(GraspAction::close, p) == Err::ok);
}

TEST_CASE("grasp unit: a given speed plans the closing sweep at that speed, not by the cycle") {
    Grasp g;
    GraspParams p = params();
    p.cycle_ms = 1000;
    p.preload = deg(2);
    p.close_theta = deg(90);
    p.speed = deg(25);
    GraspLimits lim{deg(-100), deg(100), 500};
    REQUIRE(g.start(GraspAction::close, p, 3, lim, 0) == Err::ok);
    GraspFinger io[3] = {{false, true, 0}, {false, true, 0}, {false, true, 0}};
    GraspCmd cmd[3];
    bool changed = false;
    uint8_t stalled = 0;
    g.step(0, io, cmd, &changed, &stalled);
    CHECK(cmd[0].ms == 200);  // pregrasp: still its share of the cycle
    CHECK(cmd[0].vel == 0);
    g.step(10, io, cmd, &changed, &stalled);
    REQUIRE(g.phase() == GraspPhase::acquire);
    CHECK(cmd[0].theta == deg(90));
    CHECK(cmd[0].ms == -1);
    CHECK(cmd[0].vel == deg(25));
    p.speed = 0;
    Grasp h;
    CHECK(h.start(GraspAction::close, p, 3, lim, 0) == Err::bad_arg);
}

// ---------------------------------------------------------------- what a stopped cycle holds

namespace {
// An STS gripper closing on an object (every finger blocked at 35 deg), until phase `until`.
void grip(Rig& r, GraspPhase until) {
    REQUIRE(r.enable() == Err::ok);
    block(r, 1, 35);
    block(r, 2, 35);
    block(r, 3, 35);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == until; }, 15000));
    REQUIRE(r.st().seg[0].contact);
}
}  // namespace

TEST_CASE("grasp: stop while securing holds the grip where it is, and the grip is no stall") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    grip(r, GraspPhase::secure);
    r.run_ms(500);  // half way into the preload
    const double preload = to_deg(r.ctl.config().preload);
    REQUIRE(r.ctl.stop() == Err::ok);
    CHECK(r.events.phases().back() == GraspPhase::none);
    const double held = target_theta_deg(r, 0);
    CHECK(held > 35);
    CHECK(held <= 35 + preload + 0.5);
    r.run_ms(3 * r.ctl.config().stall_ms + 500);
    const Status s = r.st();
    CHECK(s.state == State::idle);
    CHECK(s.fault == FaultReason::none);
    for (int i = 0; i < 3; ++i) CHECK(s.servo[i].fault == static_cast<uint8_t>(ServoFault::none));
    CHECK(fabs(target_theta_deg(r, 0) - held) < 0.01);  // still gripping, pressing into the object
    // The next motion ends that: a finger pushed against something is a stall again.
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(45), -1, &planned) == Err::ok);
    r.run_ms(planned + 2 * r.ctl.config().stall_ms + 500);
    CHECK(r.st().fault == FaultReason::servo_stalled);
}

TEST_CASE("grasp: a watchdog trip while holding keeps the grip, no servo stalls, and the event says how to avoid it") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    grip(r, GraspPhase::hold);
    const double preload = to_deg(r.ctl.config().preload);
    r.feed = false;
    r.run_ms(3 * r.ctl.config().stall_ms + 1500);
    const Status s = r.st();
    CHECK(s.fault == FaultReason::watchdog);
    for (int i = 0; i < 3; ++i) CHECK(s.servo[i].fault == static_cast<uint8_t>(ServoFault::none));
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);
    CHECK(fabs(target_theta_deg(r, 0) - (35 + preload)) < 1.0);  // the grip at its preload
    CHECK(r.events.phases().back() == GraspPhase::none);
    Event trip{};
    for (const auto& e : r.events.ev)
        if (e.kind == EventKind::fault) trip = e;
    REQUIRE(trip.kind == EventKind::fault);
    ProtoEventWriter w;
    char line[PROTO_MAX_REPLY];
    const size_t n = w.format(trip, line, sizeof line);
    const std::string text(line, n);
    CHECK(text.find("\"reason\":\"watchdog\"") != std::string::npos);
    CHECK(text.find("heartbeat") != std::string::npos);
    CHECK(text.find("\"hint\":") != std::string::npos);
}

TEST_CASE("grasp: a motion that ends a held or open cycle is a cycle end with its phase event") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::hold; }, 20000));
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(10), -1, &planned) == Err::ok);
    CHECK(r.st().phase == GraspPhase::none);
    CHECK(r.events.phases().back() == GraspPhase::none);
    GraspParams p = params();
    REQUIRE(r.run_until([&] { return r.state() == State::idle; }, 10000));
    REQUIRE(r.ctl.grasp(GraspAction::open, p) == Err::ok);
    REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::open; }, 20000));
    const size_t before = r.events.phases().size();
    REQUIRE(r.ctl.bend(1, deg(5), -1, &planned) == Err::ok);
    REQUIRE(r.events.phases().size() == before + 1);
    CHECK(r.events.phases().back() == GraspPhase::none);
}

// A phase change re-plans every finger; a pass makes one of those plans (its cost is the servo
// loop's): the step that decided them the lowest finger's, each following pass the next one, and
// a step plans whatever is still due before it moves anything (a board ticked once per period).
TEST_CASE("grasp: a phase change's plans are made one per pass, the rest before the next step") {
    for (const uint32_t pass_us : {500u, 10000u}) {
        CAPTURE(pass_us);
        Rig r;
        REQUIRE(r.enable() == Err::ok);
        for (uint8_t j = 0; j < 3; ++j) REQUIRE(r.ctl.bend(j, deg(15), -1, nullptr) == Err::ok);
        REQUIRE(r.run_until([&] { return r.state() == State::idle; }, 10000));
        const Status before = r.st();
        REQUIRE(r.ctl.grasp(GraspAction::close, params()) == Err::ok);
        auto planned = [&](int j) { return r.st().seg[j].target[0] != before.seg[j].target[0]; };
        int passes = 0;
        while (r.events.phases().empty()) {  // the first step of the cycle enters pregrasp
            r.clock.advance_us(pass_us);
            r.ctl.tick(r.clock.now_ms());
            REQUIRE(++passes < 100);
        }
        // The pass that entered pregrasp planned finger 0 only.
        REQUIRE(r.events.phases() == std::vector<GraspPhase>{GraspPhase::pregrasp});
        CHECK(planned(0));
        CHECK_FALSE(planned(1));
        CHECK_FALSE(planned(2));
        const Status at_change = r.st();
        r.clock.advance_us(pass_us);
        r.ctl.tick(r.clock.now_ms());
        CHECK(planned(1));
        if (pass_us == 500u) {
            // A pass without a step: one plan, and nothing has moved yet.
            CHECK_FALSE(planned(2));
            CHECK(r.st().seg[1].setpoint[0] == at_change.seg[1].setpoint[0]);
            r.clock.advance_us(pass_us);
            r.ctl.tick(r.clock.now_ms());
        }
        CHECK(planned(2));
        // Each finger's plan is the one the phase asked for: all three reach the open pose.
        REQUIRE(r.run_until([&] { return r.st().phase == GraspPhase::acquire; }, 10000, pass_us));
        const Status s = r.st();
        CHECK(s.seg[1].target[0] != before.seg[1].target[0]);
        CHECK(r.events.phases().size() >= 2);
    }
}
