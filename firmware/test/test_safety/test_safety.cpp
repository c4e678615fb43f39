// Safety: no motion before enable, stop, disable, the watchdog, and every servo fault
// (no reply, garbled, stalled, out of range) with its way out through clear.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>

#include "../fakes/rig.h"
#include "safety/safety.h"

using namespace miura;
using fakes::deg;
using fakes::Rig;
using fakes::SimServoBus;
using fakes::to_deg;

namespace {
int fault_events(const Rig& r, FaultReason why) {
    int n = 0;
    for (const auto& e : r.events.ev) n += (e.kind == EventKind::fault && e.fault == why);
    return n;
}
}  // namespace

TEST_CASE("safety unit: latch, clear and watchdog") {
    Safety s;
    s.reset();
    CHECK(s.motion_allowed() == Err::disabled);
    CHECK_FALSE(s.watchdog(5000, 1000));  // not armed while disabled
    s.enable(1000);
    CHECK(s.motion_allowed() == Err::ok);
    CHECK_FALSE(s.watchdog(2000, 1000));  // exactly at the limit: not yet
    CHECK(s.watchdog(2001, 1000));
    CHECK(s.fault() == FaultReason::watchdog);
    CHECK_FALSE(s.watchdog(9000, 1000));  // trips once
    CHECK_FALSE(s.trip(FaultReason::servo_stalled));  // the first reason is kept
    CHECK(s.fault() == FaultReason::watchdog);
    CHECK(s.motion_allowed() == Err::fault);
    s.feed(9500);  // feeding does not clear a fault
    CHECK(s.faulted());
    s.clear(9500);
    CHECK(s.motion_allowed() == Err::ok);
    CHECK_FALSE(s.watchdog(10400, 1000));
    CHECK_FALSE(s.watchdog(60000, 0));  // 0 = off
    // Across the wrap of the ms counter.
    s.feed(0xFFFFFF00u);
    CHECK_FALSE(s.watchdog(0x00000100u, 1000));
    CHECK(s.watchdog(0x00000400u, 1000));
}

TEST_CASE("safety: no motion before enable, and a refused request changes nothing") {
    Rig r;
    r.run_ms(300);
    int32_t planned = -7;
    const Status before = r.st();
    CHECK(r.ctl.bend(0, deg(30), -1, &planned) == Err::disabled);
    CHECK(planned == -7);
    GraspParams gp{};
    grasp_params_default(&gp);
    CHECK(r.ctl.grasp(GraspAction::close, gp) == Err::disabled);
    r.run_ms(500);
    const Status after = r.st();
    CHECK(after.state == State::disabled);
    CHECK(after.phase == GraspPhase::none);
    CHECK(after.seg[0].target[0] == before.seg[0].target[0]);
    for (auto& kv : r.bus.servo) {
        CHECK_FALSE(kv.second.torque);
        CHECK(kv.second.moves == 0);  // nothing was ever written to a servo
    }
}

TEST_CASE("safety: enable turns torque on, disable releases it") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    r.run_ms(100);
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);
    REQUIRE(r.ctl.disable() == Err::ok);
    r.run_ms(100);
    for (auto& kv : r.bus.servo) CHECK_FALSE(kv.second.torque);
    CHECK(r.state() == State::disabled);
}

TEST_CASE("safety: enable needs every servo answering") {
    Rig r;
    r.bus.servo[2].mute = true;
    r.run_ms(500);
    CHECK(r.ctl.enable() == Err::fault);
    CHECK(r.st().servo[1].fault == static_cast<uint8_t>(ServoFault::no_reply));
    CHECK_FALSE(r.st().servo[1].online);
    CHECK(r.state() == State::disabled);
    // Answering again while disabled: healthy again, enable works.
    r.bus.servo[2].mute = false;
    r.run_ms(500);
    CHECK(r.st().servo[1].fault == static_cast<uint8_t>(ServoFault::none));
    CHECK(r.ctl.enable() == Err::ok);
}

TEST_CASE("safety: stop holds the current setpoint at once, torque on") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(80), -1, &planned) == Err::ok);
    r.run_ms(planned / 2);
    REQUIRE(r.ctl.stop() == Err::ok);
    Status s = r.st();
    CHECK(s.seg[0].target[0] == s.seg[0].setpoint[0]);
    CHECK(s.seg[0].target[1] == s.seg[0].setpoint[1]);
    const qang_t held = s.seg[0].setpoint[0];
    r.run_ms(1000);
    s = r.st();
    CHECK(s.seg[0].setpoint[0] == held);
    CHECK(s.state == State::idle);
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);
    // And the servo really stopped there (it lags the setpoint by a tick or so).
    const double q_before = r.bus.servo[1].q;
    r.run_ms(500);
    CHECK(fabs(r.bus.servo[1].q - q_before) < 1e-3);
}

TEST_CASE("safety: watchdog trips into fault while enabled, only clear leaves it") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(80), 4000, &planned) == Err::ok);
    r.feed = false;  // the client goes silent
    r.run_ms(900);
    CHECK(r.state() == State::moving);
    r.run_ms(200);
    Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::watchdog);
    CHECK(fault_events(r, FaultReason::watchdog) == 1);
    CHECK(s.seg[0].target[0] == s.seg[0].setpoint[0]);  // motion stopped
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);  // holding, torque on
    // A request arrives: it feeds the watchdog but the fault stays and motion is refused.
    r.ctl.feed_watchdog(r.clock.now_ms());
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::fault);
    CHECK(r.ctl.enable() == Err::fault);
    r.feed = true;
    r.run_ms(100);
    CHECK(r.state() == State::fault);
    REQUIRE(r.ctl.clear() == Err::ok);
    CHECK(r.state() == State::idle);
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::ok);
    r.run_ms(3000);
    CHECK(r.state() == State::idle);
}

TEST_CASE("safety: watchdog off (0) and disabled never trip") {
    Rig r;
    Config c = r.ctl.config();
    c.watchdog_ms = 0;
    REQUIRE(r.ctl.config_set(c) == Err::ok);
    REQUIRE(r.enable() == Err::ok);
    r.feed = false;
    r.run_ms(5000);
    CHECK(r.state() == State::idle);
    Rig d;
    d.feed = false;
    d.run_ms(5000);
    CHECK(d.state() == State::disabled);
}

TEST_CASE("safety: a servo that stops answering is a no_reply fault") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[3].mute = true;
    r.run_ms(1000);
    Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_no_reply);
    CHECK(s.servo[2].fault == static_cast<uint8_t>(ServoFault::no_reply));
    CHECK(s.servo[0].fault == static_cast<uint8_t>(ServoFault::none));
    REQUIRE(fault_events(r, FaultReason::servo_no_reply) == 1);
    for (const auto& e : r.events.ev)
        if (e.kind == EventKind::fault) CHECK(e.servo_id == 3);
    for (auto& kv : r.bus.servo) CHECK(kv.second.torque);
    int32_t planned = 0;
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::fault);
    // Clear while the cause persists: the fault comes straight back.
    REQUIRE(r.ctl.clear() == Err::ok);
    r.run_ms(1000);
    CHECK(r.state() == State::fault);
    // Cause gone, clear: back to idle and motion works.
    r.bus.servo[3].mute = false;
    REQUIRE(r.ctl.clear() == Err::ok);
    r.run_ms(1000);
    CHECK(r.state() == State::idle);
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::ok);
}

TEST_CASE("safety: garbled replies are a garbled fault") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[1].garble = true;
    r.run_ms(1000);
    const Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_garbled);
    CHECK(s.servo[0].fault == static_cast<uint8_t>(ServoFault::garbled));
}

TEST_CASE("safety: a single lost reply is retried, not a fault") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    // Mute for a moment shorter than one read's retries.
    r.bus.servo[2].mute = true;
    r.run_ms(8);
    r.bus.servo[2].mute = false;
    r.run_ms(1000);
    CHECK(r.state() == State::idle);
}

TEST_CASE("safety: a servo blocked outside a grasp is a stall as soon as its setpoint runs on without it") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    fakes::SimServo& sv = r.bus.servo[1];
    sv.has_block = true;
    sv.block_q = 0.2;  // 11.5 deg of servo angle, then it cannot turn further
    sv.block_dir = +1;
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(90), -1, &planned) == Err::ok);
    REQUIRE(r.run_until([&] { return sv.q >= sv.block_q - 1e-9; }, static_cast<uint32_t>(planned)));
    const uint64_t blocked_us = r.clock.us;
    REQUIRE(r.run_until([&] { return r.state() == State::fault; }, static_cast<uint32_t>(planned)));
    // The setpoint needs 2 degrees on it, then two ZP reads (~40 ms apart) show it stands: far
    // inside stall_ms (1.5 s), which used to be the only way out.
    CHECK(r.clock.us - blocked_us < 150000);
    const Status s = r.st();
    CHECK(s.fault == FaultReason::servo_stalled);
    CHECK(s.servo[0].fault == static_cast<uint8_t>(ServoFault::stalled));
}

TEST_CASE("safety: a finger jammed on its way to the open pose is a stall, not contact") {
    Rig r;  // ZP gripper: position is all its servos tell
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    for (uint8_t j = 0; j < 3; ++j) REQUIRE(r.ctl.bend(j, deg(70), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    REQUIRE(r.state() == State::idle);
    r.bus.servo[1].ignore_goals = true;  // jammed where it is
    GraspParams gp{};
    grasp_params_default(&gp);
    REQUIRE(r.ctl.grasp(GraspAction::close, gp) == Err::ok);
    // The pregrasp opens the fingers: nothing there for a finger to meet, so standing is a jam.
    // (Closing, it would be contact, and the cycle's stall_ms twice over would judge it.)
    REQUIRE(r.run_until([&] { return r.state() == State::fault; }, 1000));
    const Status s = r.st();
    CHECK(s.fault == FaultReason::servo_stalled);
    CHECK(s.servo[0].fault == static_cast<uint8_t>(ServoFault::stalled));
    const auto ph = r.events.phases();
    REQUIRE(ph.size() >= 2);
    CHECK(ph.front() == GraspPhase::pregrasp);
    CHECK(ph.back() == GraspPhase::none);
}

TEST_CASE("safety: a static load outside a grasp (setpoint standing) is a stall after stall_ms") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(60), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    REQUIRE(r.state() == State::idle);
    // Something pushes the finger 10 degrees back and holds it there; the setpoint stands.
    fakes::SimServo& sv = r.bus.servo[1];
    sv.has_block = true;
    sv.block_q = sv.q - 10 * M_PI / 180;
    sv.block_dir = +1;
    r.run_ms(300);
    Status s = r.st();
    CHECK(s.seg[0].contact);  // contact seen by position error (ZP has no load feedback)
    CHECK(s.state != State::fault);  // not yet: within stall_ms
    r.run_ms(r.ctl.config().stall_ms + 200);
    s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_stalled);
    CHECK(s.servo[0].fault == static_cast<uint8_t>(ServoFault::stalled));
    CHECK(r.events.count(EventKind::contact) >= 1);
}

TEST_CASE("safety: with torque on, the first failed read of a servo is its fault") {
    Rig r;  // ZP: a read and its retry take ~22 ms, and a servo's next read is ~40 ms on
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(80), 3000, &planned) == Err::ok);
    r.run_ms(500);
    r.bus.servo[3].mute = true;
    const uint64_t t0 = r.clock.us;
    REQUIRE(r.run_until([&] { return r.state() == State::fault; }, 1000));
    const Status s = r.st();
    CHECK(s.fault == FaultReason::servo_no_reply);
    CHECK(s.servo[2].misses == 1);  // one failed read (after its retry), not two
    CHECK(r.clock.us - t0 < 70000);
    // On STS (1 Mbit/s) the same is within 3 servo ticks (30 ms at 100 Hz).
    Rig f(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(f.enable() == Err::ok);
    REQUIRE(f.ctl.bend(0, deg(80), 3000, &planned) == Err::ok);
    f.run_ms(500);
    f.bus.servo[2].mute = true;
    const uint64_t t1 = f.clock.us;
    REQUIRE(f.run_until([&] { return f.state() == State::fault; }, 1000));
    CHECK(f.clock.us - t1 <= 3u * 1000000u / f.ctl.config().loop_hz);
}

TEST_CASE("safety: a faulted servo gets no setpoints until clear, the others hold theirs") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(80), 3000, &planned) == Err::ok);
    r.run_ms(500);
    r.bus.servo[2].mute = true;
    REQUIRE(r.run_until([&] { return r.state() == State::fault; }, 1000));
    // It answers again (a servo back from a reboot, torque off): the hold must not drive it.
    r.bus.servo[2].mute = false;
    r.bus.servo[2].torque = false;
    r.run_ms(20);
    const int moves = r.bus.servo[2].moves;
    const double goal2 = r.bus.servo[2].goal, goal1 = r.bus.servo[1].goal;
    r.run_ms(1000);  // four hold refreshes of the others
    CHECK(r.bus.servo[2].moves == moves);
    CHECK(r.bus.servo[2].goal == goal2);
    CHECK_FALSE(r.bus.servo[2].torque);
    CHECK(r.bus.servo[1].goal == goal1);
    CHECK(r.bus.servo[1].moves > 0);
    REQUIRE(r.ctl.clear() == Err::ok);
    r.run_ms(500);
    CHECK(r.bus.servo[2].moves > moves);  // driven again after clear
}

TEST_CASE("safety: feedback outside the servo's range is an out_of_range fault") {
    // A servo range narrower than the bus family's (a bigger pulley needs less turning).
    Rig r(RigKind::gripper, SimServoBus::Kind::zp, [](Config& c) {
        c.pulley_r = 60 << 16;
        for (int i = 0; i < 3; ++i) {
            c.servo[i].q_min = deg(-110);
            c.servo[i].q_max = deg(110);
        }
    });
    CHECK_FALSE(r.st().config_defaulted);
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[2].force_q = 120 * M_PI / 180;  // beyond the configured 110 deg + margin
    r.run_ms(500);
    const Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_out_of_range);
    CHECK(s.servo[1].fault == static_cast<uint8_t>(ServoFault::out_of_range));
}

TEST_CASE("safety: disable from a fault releases torque; the fault stays latched") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    r.feed = false;
    r.run_ms(1500);
    REQUIRE(r.state() == State::fault);
    REQUIRE(r.ctl.disable() == Err::ok);
    r.run_ms(100);
    for (auto& kv : r.bus.servo) CHECK_FALSE(kv.second.torque);
    CHECK(r.state() == State::fault);
    CHECK(r.ctl.enable() == Err::fault);
    REQUIRE(r.ctl.clear() == Err::ok);
    CHECK(r.state() == State::disabled);
    r.feed = true;
    CHECK(r.enable() == Err::ok);
}
