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
#include "motion/seg_map.h"

using namespace miura;
using fakes::deg;
using fakes::Rig;
using fakes::SimServoBus;
using fakes::to_deg;

namespace {

double theta_deg(const Rig& r, int j) {
    const Status s = r.st();
    return to_deg(segmap_theta(r.ctl.design(), s.seg[j].beta[0], s.seg[j].beta[1]));
}
double target_theta_deg(const Rig& r, int j) {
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
    REQUIRE(g.grasp_start(GraspAction::close, p, 3, lim, 0) == Err::ok);
    GraspFinger io[3] = {{false, true, 0}, {false, true, 0}, {false, true, 0}};
    GraspCmd cmd[3];
    bool changed = false;
    uint8_t stalled = 0;
    g.grasp_step(0, io, cmd, &changed, &stalled);
    CHECK(changed);
    CHECK(g.phase() == GraspPhase::pregrasp);
    CHECK(cmd[0].move);
    CHECK_FALSE(cmd[1].move);
    CHECK(cmd[2].move);
    g.grasp_step(10, io, cmd, &changed, &stalled);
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
