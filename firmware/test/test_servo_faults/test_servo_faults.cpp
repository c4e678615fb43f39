// Servos that do not do what they are told: not following their goals (ignoring them, at
// half speed, stopping halfway), reporting their own error bits, or sitting in the wrong mode.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>

#include "../fakes/rig.h"
#include "servo/servo_status.h"

using namespace miura;
using fakes::deg;
using fakes::Rig;
using fakes::SimServoBus;

namespace {

const Event* fault_event(const Rig& r) {
    for (const auto& e : r.events.ev)
        if (e.kind == EventKind::fault) return &e;
    return nullptr;
}

// An STS gripper, a bend of finger 0 to 90 degrees as fast as the limits allow, run for ms.
void bend_finger0(Rig& r, uint32_t ms) {
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(90), -1, &planned) == Err::ok);
    r.run_ms(ms);
}

void check_not_following(Rig& r, uint8_t id) {
    const Status s = r.st();
    CHECK(s.state == State::fault);
    CHECK(s.fault == FaultReason::servo_not_following);
    CHECK(s.servo[id - 1].fault == static_cast<uint8_t>(ServoFault::not_following));
    const Event* e = fault_event(r);
    REQUIRE(e != nullptr);
    CHECK(e->servo_id == id);
    CHECK(fabs(static_cast<double>(e->error)) > static_cast<double>(deg(2)));  // the error, in the event
    // The others are held; no motion until clear.
    int32_t planned = 0;
    CHECK(r.ctl.bend(1, deg(30), -1, &planned) == Err::fault);
    CHECK_FALSE(s.seg[1].moving);
    REQUIRE(r.ctl.clear() == Err::ok);
    CHECK(r.state() == State::idle);
}

}  // namespace

TEST_CASE("servo faults: an STS servo that ignores its goals is not following") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[1].ignore_goals = true;
    // Seen by progress: standing while the setpoint runs 2 degrees on, no load; not after follow_ms.
    bend_finger0(r, 150);
    check_not_following(r, 1);
}

TEST_CASE("servo faults: an STS servo at a tenth of the speed falls behind, one at half keeps up") {
    // The fake's servos turn 6 rad/s; the bend asks far less, so half speed still follows.
    Rig half(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(half.enable() == Err::ok);
    half.bus.servo[1].speed_scale = 0.5;
    bend_finger0(half, 4000);
    CHECK(half.st().fault == FaultReason::none);
    // With the bus' servos slowed to what the bend needs, half of it is not enough.
    Rig slow(RigKind::gripper, SimServoBus::Kind::sts);
    slow.bus.speed = 1.2;
    REQUIRE(slow.enable() == Err::ok);
    slow.bus.servo[1].speed_scale = 0.5;
    bend_finger0(slow, 4000);
    check_not_following(slow, 1);
}

TEST_CASE("servo faults: an STS servo that stops halfway is not following") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    fakes::SimServo& s = r.bus.servo[1];
    // Where a clean run ends, halfway from the start.
    Rig ref(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(ref.enable() == Err::ok);
    bend_finger0(ref, 4000);
    REQUIRE(ref.st().fault == FaultReason::none);
    s.has_stop = true;
    s.stop_q = (s.q + ref.bus.servo[1].q) / 2;
    bend_finger0(r, 4000);
    CHECK(fabs(r.bus.servo[1].q - s.stop_q) < 1e-6);
    check_not_following(r, 1);
}

TEST_CASE("servo faults: on ZP a servo that ignores its goals is stalled (its contact sense is the same error)") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[1].ignore_goals = true;
    bend_finger0(r, r.ctl.config().stall_ms + 2500);
    const Status s = r.st();
    CHECK(s.fault == FaultReason::servo_stalled);
    const Event* e = fault_event(r);
    REQUIRE(e != nullptr);
    CHECK(e->servo_id == 1);
    CHECK(fabs(static_cast<double>(e->error)) > static_cast<double>(r.ctl.config().contact_err));
}

TEST_CASE("servo faults: Feetech status bits latch a fault, are reported, and the servo is driven no more") {
    const uint8_t bits[] = {kStatusVoltage, kStatusEncoder, kStatusOverheat, kStatusOvercurrent, kStatusOverload};
    for (uint8_t b : bits) {
        CAPTURE(static_cast<int>(b));
        Rig r(RigKind::gripper, SimServoBus::Kind::sts);
        REQUIRE(r.enable() == Err::ok);
        int32_t planned = 0;
        REQUIRE(r.ctl.bend(0, deg(60), 3000, &planned) == Err::ok);
        r.run_ms(500);
        r.bus.servo[2].status = b;
        r.run_ms(100);
        const Status s = r.st();
        CHECK(s.fault == FaultReason::servo_status);
        CHECK(s.servo[1].fault == static_cast<uint8_t>(ServoFault::status));
        CHECK(s.servo[1].err == b);
        const int moves = r.bus.servo[2].moves, others = r.bus.servo[1].moves;
        r.run_ms(1000);
        CHECK(r.bus.servo[2].moves == moves);  // no setpoint since
        CHECK(r.bus.servo[1].moves > others);  // the others are held by their setpoints
    }
    // Bit 4 is not one of the documented faults.
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    r.bus.servo[2].status = 0x10;
    r.run_ms(200);
    CHECK(r.st().fault == FaultReason::none);
}

TEST_CASE("servo faults: enable refuses a servo in another mode; set right, it is accepted") {
    Rig r;
    r.bus.servo[2].mode = 3;  // 180 degrees: the angles would be off by 1.5x
    CHECK(r.enable() == Err::fault);
    Status s = r.st();
    CHECK(s.servo[1].fault == static_cast<uint8_t>(ServoFault::mode));
    CHECK_FALSE(s.enabled);
    r.bus.servo[2].mode = 1;  // set with the vendor's tool while disabled
    // The modes are asked again every second, one servo at a time.
    CHECK(r.run_until([&] { return r.st().servo[1].fault == static_cast<uint8_t>(ServoFault::none); }, 4000));
    CHECK(r.ctl.enable() == Err::ok);
    // Feetech: register 33 must say 0 (position servo).
    Rig f(RigKind::gripper, SimServoBus::Kind::sts);
    f.bus.servo[1].mode = 1;
    CHECK(f.enable() == Err::fault);
    CHECK(f.st().servo[0].fault == static_cast<uint8_t>(ServoFault::mode));
}

TEST_CASE("servo faults: a ZP scan reports each servo's version banner and mode") {
    Rig r;
    REQUIRE(r.ctl.scan_start() == Err::ok);
    CHECK(r.run_until([&] { return r.events.count(EventKind::scan_done) == 1; }, 10000));
    int found = 0;
    for (size_t i = 0; i < r.events.ev.size(); ++i) {
        const Event& e = r.events.ev[i];
        if (e.kind != EventKind::scan_result) continue;
        ++found;
        CHECK(e.mode == 1);
        // 34 characters, longer than the old 24-character reply limit, and CR LF after it.
        CHECK(r.events.texts[i] == "@ ZL-ZServo_AD_CBM V2.1.16STG");
    }
    CHECK(found == 3);
}

TEST_CASE("servo faults: SCS servos have no mode register to ask; they enable and scan without one") {
    Rig r(RigKind::gripper, SimServoBus::Kind::scs);
    r.bus.servo[1].mode = 7;  // whatever register 33 holds on an SCS, it is never read
    REQUIRE(r.enable() == Err::ok);
    REQUIRE(r.ctl.disable() == Err::ok);
    REQUIRE(r.ctl.scan_start() == Err::ok);
    CHECK(r.run_until([&] { return r.events.count(EventKind::scan_done) == 1; }, 10000));
    int found = 0;
    for (size_t i = 0; i < r.events.ev.size(); ++i) {
        const Event& e = r.events.ev[i];
        if (e.kind != EventKind::scan_result) continue;
        ++found;
        CHECK(e.mode == kModeUnknown);
        CHECK(r.events.texts[i] == "3.6");
    }
    CHECK(found == 3);
}
