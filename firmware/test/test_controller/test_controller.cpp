// The controller facade on a simulated bus: start-up and persistence, moves that reach their
// targets within the limits, the bus schedule, failing requests that change nothing.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>
#include <string.h>

#include "../fakes/rig.h"
#include "kinematics.h"

using namespace miura;
using fakes::deg;
using fakes::Rig;
using fakes::SimServoBus;
using fakes::to_deg;

TEST_CASE("controller: blank storage starts on the defaults and says so") {
    Rig r;
    const Status s = r.st();
    CHECK(s.config_defaulted);
    CHECK(s.state == State::disabled);
    CHECK(s.nseg == 3);
    CHECK(s.nservo == 3);
    CHECK(r.ctl.config().kind == RigKind::gripper);
}

TEST_CASE("controller: saved configuration survives a restart; a corrupt one falls back") {
    fakes::MemStorage keep;
    {
        Rig r;
        Config c = r.ctl.config();
        c.loop_hz = 200;
        c.vel_max = deg(45);
        REQUIRE(r.ctl.config_set(c) == Err::ok);
        REQUIRE(r.ctl.config_save() == Err::ok);
        CHECK_FALSE(r.st().config_defaulted);
        keep = r.storage;
    }
    {
        fakes::FakeClock clock;
        SimServoBus bus(&clock, SimServoBus::Kind::zp);
        fakes::EventLog ev;
        Controller ctl;
        REQUIRE(ctl.begin(clock, bus, keep, ev));
        Status s{};
        ctl.status(&s);
        CHECK_FALSE(s.config_defaulted);
        CHECK(ctl.config().loop_hz == 200);
        CHECK(ctl.config().vel_max == deg(45));
    }
    {
        fakes::MemStorage bad = keep;
        bad.mem[20] ^= 0x01;  // corrupt one bit: the CRC catches it
        fakes::FakeClock clock;
        SimServoBus bus(&clock, SimServoBus::Kind::zp);
        fakes::EventLog ev;
        Controller ctl;
        REQUIRE(ctl.begin(clock, bus, bad, ev));
        Status s{};
        ctl.status(&s);
        CHECK(s.config_defaulted);
        CHECK(ctl.config().loop_hz == 100);  // the default, not the stored 200
    }
}

TEST_CASE("controller: config_set refuses an invalid configuration and changes nothing") {
    Rig r;
    const Config before = r.ctl.config();
    Config c = before;
    c.loop_hz = 20;
    CHECK(r.ctl.config_set(c) == Err::bad_arg);
    CHECK(r.ctl.config().loop_hz == before.loop_hz);
    // While enabled, the rig's structure (here a servo id) cannot change under the motors.
    REQUIRE(r.enable() == Err::ok);
    c = before;
    c.servo[0].id = 9;
    CHECK(r.ctl.config_set(c) == Err::busy);
    CHECK(r.ctl.config().servo[0].id == before.servo[0].id);
    // Tunables can.
    c = before;
    c.watchdog_ms = 500;
    CHECK(r.ctl.config_set(c) == Err::ok);
    CHECK(r.ctl.config().watchdog_ms == 500);
}

TEST_CASE("controller: config_save is refused while enabled, and writes nothing") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    const size_t writes = r.storage.writes;
    CHECK(r.ctl.config_save() == Err::busy);
    CHECK(r.storage.writes == writes);
    CHECK(r.st().config_defaulted);
    REQUIRE(r.ctl.disable() == Err::ok);
    CHECK(r.ctl.config_save() == Err::ok);
    CHECK_FALSE(r.st().config_defaulted);
}

TEST_CASE("controller: config_load of a corrupt image applies the defaults and says so") {
    Rig r;
    Config c = r.ctl.config();
    c.stall_ms = 777;
    REQUIRE(r.ctl.config_set(c) == Err::ok);
    REQUIRE(r.ctl.config_save() == Err::ok);
    r.storage.mem[30] ^= 0x40;
    CHECK(r.ctl.config_load() == Err::ok);
    CHECK(r.st().config_defaulted);
    CHECK(r.ctl.config().stall_ms == 1500);
    r.storage.fail_reads = true;
    c.stall_ms = 888;
    REQUIRE(r.ctl.config_set(c) == Err::ok);
    CHECK(r.ctl.config_load() == Err::storage);
    CHECK(r.ctl.config().stall_ms == 888);  // a failed request changes nothing
}

TEST_CASE("controller: a finger bends to its target within the limits; feedback estimate follows") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    CHECK(r.state() == State::idle);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(1, deg(40), -1, &planned) == Err::ok);
    CHECK(planned > 0);
    r.run_ms(20);
    CHECK(r.state() == State::moving);
    r.run_ms(static_cast<uint32_t>(planned) + 500);
    const Status s = r.st();
    CHECK(s.state == State::idle);
    CHECK_FALSE(s.seg[1].moving);
    CHECK(r.events.count(EventKind::motion_done) == 1);
    // Theta of the estimate is the commanded bend (servo quantisation: ZP 1 us = 0.135 deg).
    qang_t theta = 0;
    kin_fk(r.ctl.design(), s.seg[1].beta[0], s.seg[1].beta[1], nullptr, nullptr, &theta, nullptr);
    CHECK(fabs(to_deg(theta) - 40) < 0.5);
    // Servo angle q - q0 = Theta r_d / r_p (antagonistic routing).
    const double expect = 40 * fakes::q_rad(r.ctl.design().r_d) / fakes::q_rad(r.ctl.config().pulley_r);
    CHECK(fabs(r.bus.servo[2].q * 180 / M_PI - expect) < 0.3);
    // The other fingers did not move.
    CHECK(fabs(r.bus.servo[1].q) < 1e-3);
    CHECK(fabs(r.bus.servo[3].q) < 1e-3);
    CHECK(r.bus.bad_frames == 0);
}

TEST_CASE("controller: a too-short duration is stretched and reported; a long one is honoured") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(60), 10, &planned) == Err::ok);
    CHECK(planned > 10);
    int32_t fastest = planned;
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    REQUIRE(r.ctl.bend(0, deg(0), 5000, &planned) == Err::ok);
    CHECK(planned == 5000);
    CHECK(fastest < 5000);
    uint32_t t0 = r.clock.now_ms();
    REQUIRE(r.run_until([&] { return !r.st().seg[0].moving; }, 8000));
    CHECK(fabs(double(r.clock.now_ms() - t0) - 5000) < 50);
}

TEST_CASE("controller: velocity and acceleration limits hold at every loop tick") {
    Rig r(RigKind::continuum);
    REQUIRE(r.enable() == Err::ok);
    const Config& c = r.ctl.config();
    const double vmax = fakes::q_rad(c.vel_max), amax = fakes::q_rad(c.acc_max);
    int32_t planned = 0;
    REQUIRE(r.ctl.move_beta(0, deg(20), deg(110), -1, &planned) == Err::ok);
    const uint32_t period_us = 1000000 / c.loop_hz;
    const double dt = period_us * 1e-6;
    Status s = r.st();
    double prev[2] = {fakes::q_rad(s.seg[0].setpoint[0]), fakes::q_rad(s.seg[0].setpoint[1])};
    double pv[2] = {0, 0};
    double seen_v = 0, seen_a = 0;
    bool replanned = false;
    for (int k = 0; k < (planned + 3000) / 10; ++k) {
        r.run_ms(period_us / 1000, period_us);  // exactly one loop step per sample
        s = r.st();
        for (int i = 0; i < 2; ++i) {
            const double p = fakes::q_rad(s.seg[0].setpoint[i]);
            const double v = (p - prev[i]) / dt, a = (v - pv[i]) / dt;
            seen_v = fmax(seen_v, fabs(v));
            seen_a = fmax(seen_a, fabs(a));
            prev[i] = p;
            pv[i] = v;
        }
        if (k == 60 && !replanned) {
            // A new target mid-motion: starts from the current setpoint, limits still hold.
            replanned = true;
            REQUIRE(r.ctl.move_beta(0, deg(100), deg(40), 100, &planned) == Err::ok);
            CHECK(planned > 100);
        }
    }
    CHECK(seen_v > 0.9 * vmax);  // the move did reach the limit...
    CHECK(seen_v <= vmax * 1.001);  // ...and never passed it
    CHECK(seen_a <= amax * 1.001 + 1e-3);
    s = r.st();
    CHECK(s.state == State::idle);
    CHECK(fabs(to_deg(s.seg[0].beta[0]) - 100) < 0.5);
    CHECK(fabs(to_deg(s.seg[0].beta[1]) - 40) < 0.5);
}

TEST_CASE("controller: move_xy reaches an IK target; unreachable targets change nothing") {
    Rig r(RigKind::continuum);
    REQUIRE(r.enable() == Err::ok);
    const Design& d = r.ctl.design();
    // A target from FK of a known pose.
    q16_t x = 0, y = 0;
    kin_fk(d, deg(30), deg(90), &x, &y, nullptr, nullptr);
    int32_t planned = 0;
    IkStatus why = IkStatus::ok;
    REQUIRE(r.ctl.move_xy(0, x, y, -1, &planned, &why) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 500);
    Status s = r.st();
    CHECK(fabs(to_deg(s.seg[0].beta[0]) - 30) < 0.5);
    CHECK(fabs(to_deg(s.seg[0].beta[1]) - 90) < 0.5);
    CHECK(fabs((s.seg[0].x - x) / 65536.0) < 1.5);
    CHECK(fabs((s.seg[0].y - y) / 65536.0) < 1.5);

    const qang_t t0 = s.seg[0].target[0], t1 = s.seg[0].target[1];
    const uint32_t moves = r.bus.move_frames;
    CHECK(r.ctl.move_xy(0, 0, 0, -1, &planned, &why) == Err::unreachable);
    CHECK(why == IkStatus::origin);
    CHECK(r.ctl.move_xy(0, 0, 400 << 16, -1, &planned, &why) == Err::unreachable);
    CHECK(r.ctl.move_beta(0, deg(2), deg(60), -1, &planned) == Err::unreachable);
    CHECK(r.ctl.move_beta(1, deg(60), deg(60), -1, &planned) == Err::bad_arg);  // no seg 1
    CHECK(r.ctl.move_beta(0, deg(60), deg(60), -2, &planned) == Err::bad_arg);
    CHECK(r.ctl.bend(0, deg(10), -1, &planned) == Err::bad_arg);  // bend is for fingers
    s = r.st();
    CHECK(s.seg[0].target[0] == t0);
    CHECK(s.seg[0].target[1] == t1);
    CHECK(s.state == State::idle);
    r.run_ms(200);
    CHECK(r.bus.move_frames - moves <= 40);  // only the holding setpoint is refreshed
}

TEST_CASE("controller: no servo target outside its configured range is ever written") {
    // A range just wide enough for the folding range: side 1 at beta_min needs
    // q = (L(60) - L(5)) / r_p = (120 - 10.47) / 48 rad = 130.7 deg.
    Rig r(RigKind::continuum, SimServoBus::Kind::zp, [](Config& c) { c.servo[0].q_max = deg(131); });
    CHECK_FALSE(r.st().config_defaulted);
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    const double pairs[][2] = {{5, 120}, {120, 5}, {5, 5}, {120, 120}, {60, 60}};
    for (const auto& p : pairs) {
        REQUIRE(r.ctl.move_beta(0, deg(p[0]), deg(p[1]), -1, &planned) == Err::ok);
        r.run_ms(static_cast<uint32_t>(planned) + 200);
    }
    const Config& c = r.ctl.config();
    CHECK(r.bus.goal_max <= fakes::q_rad(c.servo[0].q_max) + 1e-3);
    CHECK(r.bus.goal_min >= fakes::q_rad(c.servo[1].q_min) - 1e-3);
    CHECK(r.bus.goal_max > fakes::q_rad(deg(125)));  // the extreme was actually visited
    CHECK(r.state() == State::idle);
    // A servo range that cannot cover the travel is refused as a configuration.
    Config bad = c;
    bad.servo[0].q_max = deg(120);
    REQUIRE(r.ctl.disable() == Err::ok);
    CHECK(r.ctl.config_set(bad) == Err::bad_arg);
}

TEST_CASE("controller: bus schedule - grouped writes, reads spread over ticks at the bus' pace") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    for (auto& kv : r.bus.servo) kv.second.reads = 0;
    const int frames0 = r.bus.move_frames;
    int32_t planned = 0;
    for (uint8_t j = 0; j < 3; ++j) REQUIRE(r.ctl.bend(j, deg(50), 2000, &planned) == Err::ok);
    r.run_ms(1000);
    int reads = 0;
    for (auto& kv : r.bus.servo) reads += kv.second.reads;
    // ZP at 115200: a read holds the bus ~1.5 ms + the servo's 6 ms turn-around; a move
    // 4 ms and then the 20 ms gap, paid once per round of three reads: ~47 ms a round, so
    // ~60 reads/s and ~20 moves/s, and every servo gets its share.
    MESSAGE("ZP feedback reads/s with the gap: " << reads << ", moves/s: " << r.bus.servo[1].moves);
    CHECK(reads >= 50);
    CHECK(reads <= 120);
    for (auto& kv : r.bus.servo) CHECK(kv.second.reads >= reads / 3 - 2);
    for (auto& kv : r.bus.servo) CHECK(kv.second.missed == 0);  // never inside a dead window
    // Every servo's target went out in the same frames: each frame carries all three.
    const int per_servo = r.bus.servo[1].moves;
    CHECK(per_servo >= 15);
    CHECK(r.bus.servo[2].moves == per_servo);
    CHECK(r.bus.servo[3].moves == per_servo);
    CHECK(r.bus.move_frames - frames0 >= 3 * per_servo - 3);  // sim counts a servo per entry
    CHECK(r.bus.bad_frames == 0);
}

TEST_CASE("controller: without the ZP gap, reads after moves fall into the servo's dead window") {
    // The same rig with bus_gap_us = 0: the read right after a move is never answered, and
    // the controller latches servo_no_reply within a fraction of a second of moving.
    Rig r(RigKind::gripper, SimServoBus::Kind::zp, [](Config& c) { c.bus_gap_us = 0; });
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(50), 2000, &planned) == Err::ok);
    r.run_ms(300);
    CHECK(r.state() == State::fault);
    CHECK(r.st().fault == FaultReason::servo_no_reply);
    int missed = 0;
    for (auto& kv : r.bus.servo) missed += kv.second.missed;
    CHECK(missed > 0);
    // With the default gap the same move runs through.
    Rig g;
    REQUIRE(g.enable() == Err::ok);
    REQUIRE(g.ctl.bend(0, deg(50), 2000, &planned) == Err::ok);
    g.run_ms(2500);
    CHECK(g.state() == State::idle);
    CHECK(g.st().fault == FaultReason::none);
}

TEST_CASE("controller: the loop runs at its configured rate and counts overruns") {
    Rig r(RigKind::gripper, SimServoBus::Kind::zp, [](Config& c) { c.loop_hz = 250; });
    REQUIRE(r.enable() == Err::ok);
    const uint32_t o0 = r.st().loop_overruns;
    r.run_ms(1000, 250);
    CHECK(r.st().loop_overruns == o0);
    // A caller that stalls 50 ms: one late tick, counted, not a burst of catch-up steps.
    r.clock.us += 50000;
    r.ctl.feed_watchdog(r.clock.now_ms());
    r.ctl.tick(r.clock.now_ms());
    CHECK(r.st().loop_overruns == o0 + 1);
}

TEST_CASE("controller: STS bus - sync write, position and load feedback") {
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    CHECK_FALSE(r.st().config_defaulted);
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(2, deg(30), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    const Status s = r.st();
    CHECK(s.state == State::idle);
    CHECK(s.servo[2].online);
    CHECK(s.servo[2].load == 50);  // the sim's idle load, 5 %
    qang_t theta = 0;
    kin_fk(r.ctl.design(), s.seg[2].beta[0], s.seg[2].beta[1], nullptr, nullptr, &theta, nullptr);
    CHECK(fabs(to_deg(theta) - 30) < 0.3);
    CHECK(r.bus.bad_frames == 0);
}

TEST_CASE("controller: SCS bus (big-endian) works the same") {
    Rig r(RigKind::gripper, SimServoBus::Kind::scs, [](Config& c) {
        for (int i = 0; i < 3; ++i) {
            c.servo[i].q_min = deg(-149);
            c.servo[i].q_max = deg(149);
        }
    });
    CHECK_FALSE(r.st().config_defaulted);
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(0, deg(-30), -1, &planned) == Err::ok);
    r.run_ms(static_cast<uint32_t>(planned) + 300);
    const Status s = r.st();
    qang_t theta = 0;
    kin_fk(r.ctl.design(), s.seg[0].beta[0], s.seg[0].beta[1], nullptr, nullptr, &theta, nullptr);
    CHECK(fabs(to_deg(theta) + 30) < 0.5);
    CHECK(r.bus.bad_frames == 0);
}

TEST_CASE("controller: scan reports every servo as an event, without blocking") {
    Rig r;
    REQUIRE(r.ctl.scan_start() == Err::ok);
    CHECK(r.ctl.scan_start() == Err::busy);
    r.run_ms(4000);
    CHECK(r.events.count(EventKind::scan_result) == 3);
    REQUIRE(r.events.count(EventKind::scan_done) == 1);
    for (const auto& e : r.events.ev)
        if (e.kind == EventKind::scan_done) CHECK(e.value == 3);
}

TEST_CASE("controller: calibrate takes the current pose as the rest pose") {
    Rig r;
    r.bus.servo[1].q = 0.2;  // finger 0's servo stands 11.5 deg off
    r.run_ms(300);
    REQUIRE(r.ctl.calibrate(0) == Err::ok);
    CHECK(fabs(fakes::q_rad(r.ctl.config().servo[0].q0) - 0.2) < 0.005);
    CHECK(r.ctl.config().servo[1].q0 == 0);
    REQUIRE(r.events.count(EventKind::calibrated) == 1);
    CHECK(r.ctl.calibrate(5) == Err::bad_arg);
    const Status s = r.st();
    CHECK(fabs(to_deg(s.seg[0].beta[0]) - 60) < 0.3);  // now at rest
}

namespace {
// Counts clock reads per tick: a tick that waited for the bus would have to read the clock
// in a loop (the fake clock never advances by itself, so it would also never return).
class CountingClock final : public Clock {
public:
    explicit CountingClock(fakes::FakeClock& c) : c_(c) {}
    uint32_t now_ms() override { return c_.now_ms(); }
    uint32_t now_us() override {
        ++reads;
        return c_.now_us();
    }
    int reads = 0;

private:
    fakes::FakeClock& c_;
};

class StatusProbe final : public EventSink {
public:
    void emit(const Event& e) override {
        if (e.kind != EventKind::telemetry) return;
        ++telemetry;
        if (e.status != nullptr && e.status->nseg == 3) ++with_status;
    }
    int telemetry = 0, with_status = 0;
};
}  // namespace

TEST_CASE("controller: a tick never waits for the bus, even when every servo is silent") {
    fakes::FakeClock base;
    base.us = 5000000;
    CountingClock clock(base);
    SimServoBus bus(&base, SimServoBus::Kind::zp);  // no servos at all: every read times out
    fakes::MemStorage st;
    fakes::EventLog ev;
    Controller ctl;
    REQUIRE(ctl.begin(clock, bus, st, ev));
    int max_reads = 0;
    for (int k = 0; k < 20000; ++k) {
        base.us += 100;
        clock.reads = 0;
        ctl.tick(base.now_ms());
        max_reads = clock.reads > max_reads ? clock.reads : max_reads;
    }
    CHECK(max_reads <= 1);
    Status s{};
    ctl.status(&s);
    for (int i = 0; i < 3; ++i) CHECK(s.servo[i].fault == static_cast<uint8_t>(ServoFault::no_reply));
    CHECK(s.state == State::disabled);  // faults refuse enable; they do not move anything
    CHECK(ctl.enable() == Err::fault);
}

TEST_CASE("controller: telemetry events carry a status snapshot at the configured period") {
    fakes::FakeClock clock;
    clock.us = 1000000;
    SimServoBus bus(&clock, SimServoBus::Kind::zp);
    for (int id = 1; id <= 3; ++id) bus.servo[id] = fakes::SimServo{};
    fakes::MemStorage st;
    StatusProbe probe;
    Controller ctl;
    REQUIRE(ctl.begin(clock, bus, st, probe));
    Config c = ctl.config();
    c.telemetry_ms = 100;
    REQUIRE(ctl.config_set(c) == Err::ok);
    for (int k = 0; k < 2000; ++k) {
        clock.us += 500;
        ctl.tick(clock.now_ms());
    }
    CHECK(probe.telemetry >= 9);
    CHECK(probe.telemetry <= 11);
    CHECK(probe.with_status == probe.telemetry);
    c.telemetry_ms = 0;
    REQUIRE(ctl.config_set(c) == Err::ok);
    const int n = probe.telemetry;
    for (int k = 0; k < 2000; ++k) {
        clock.us += 500;
        ctl.tick(clock.now_ms());
    }
    CHECK(probe.telemetry == n);
}

// ---------------------------------------------------------------- refusals that name their reason

TEST_CASE("controller: enable before a servo has answered is not_ready, naming it; a faulted one is fault") {
    Rig r;
    uint8_t blame = 0;
    // Right after begin no read has completed yet: nothing is faulted, the servos are not ready.
    CHECK(r.ctl.enable(&blame) == Err::not_ready);
    CHECK(blame == r.ctl.config().servo[0].id);
    CHECK(r.st().fault == FaultReason::none);
    CHECK_FALSE(r.st().enabled);
    r.run_ms(300);
    CHECK(r.ctl.enable(&blame) == Err::ok);
    CHECK(blame == 0xFF);
    Rig m;
    m.bus.servo[2].mute = true;
    m.run_ms(300);
    CHECK(m.ctl.enable(&blame) == Err::fault);
    CHECK(blame == 2);
    CHECK(m.st().servo[1].fault == static_cast<uint8_t>(ServoFault::no_reply));
    CHECK_FALSE(m.st().enabled);
}

TEST_CASE("controller: scan is refused while enabled: its pings would starve the position reads") {
    Rig r;
    REQUIRE(r.enable() == Err::ok);
    CHECK(r.ctl.scan_start() == Err::busy);
    r.run_ms(500);
    CHECK(r.events.count(EventKind::scan_result) == 0);
    // Feedback keeps coming while torque is on.
    const uint32_t reads = r.bus.servo[1].reads;
    r.run_ms(200);
    CHECK(r.bus.servo[1].reads > reads);
    REQUIRE(r.ctl.disable() == Err::ok);
    CHECK(r.ctl.scan_start() == Err::ok);
}

TEST_CASE("controller: reply_timeout_us and retries set on a running bus come into force when it next goes idle") {
    Rig r;
    r.run_ms(300);
    Config c = r.ctl.config();
    c.reply_timeout_us = static_cast<uint16_t>(c.reply_timeout_us + 1234);
    c.retries = static_cast<uint8_t>(c.retries == 0 ? 2 : c.retries - 1);
    // Whenever the request lands, the bus is in the middle of a transaction almost always.
    int busy_sets = 0;
    for (int k = 0; k < 20; ++k) {
        r.run_ms(3, 250);
        Config d = r.ctl.config();
        d.reply_timeout_us = static_cast<uint16_t>(c.reply_timeout_us + k);
        d.retries = c.retries;
        REQUIRE(r.ctl.config_set(d) == Err::ok);
        r.run_ms(30, 250);  // a ZP read takes ~8 ms: the bus has been idle since
        const ServoBusConfig& in_force = r.ctl.bus_settings();
        CHECK(in_force.reply_timeout_us == d.reply_timeout_us);
        CHECK(in_force.retries == d.retries);
        ++busy_sets;
    }
    CHECK(busy_sets == 20);
}

TEST_CASE("controller: every motion command checks arguments, then reachability, then state") {
    Rig c(RigKind::continuum);
    c.run_ms(300);
    int32_t planned = 0;
    // Disabled: an unreachable target is unreachable, whichever command asks.
    CHECK(c.ctl.move_xy(0, 0, 1 << 16, -1, &planned, nullptr) == Err::unreachable);
    CHECK(c.ctl.move_beta(0, deg(10), deg(175), -1, &planned) == Err::unreachable);
    CHECK(c.ctl.move_beta(0, deg(60), deg(60), -1, &planned) == Err::disabled);
    CHECK(c.ctl.move_beta(1, deg(60), deg(60), -1, &planned) == Err::bad_arg);
    CHECK(c.ctl.bend(0, deg(10), -1, &planned) == Err::bad_arg);
    Rig g;
    g.run_ms(300);
    CHECK(g.ctl.bend(0, deg(170), -1, &planned) == Err::unreachable);
    CHECK(g.ctl.bend(0, deg(10), -1, &planned) == Err::disabled);
    GraspParams p{};
    grasp_params_default(&p);
    p.close_theta = deg(170);
    CHECK(g.ctl.grasp(GraspAction::close, p) == Err::unreachable);
    grasp_params_default(&p);
    CHECK(g.ctl.grasp(GraspAction::close, p) == Err::disabled);
}

TEST_CASE("controller: status reports the servo bus' stale replies") {
    Rig r;
    r.run_ms(300);
    CHECK(r.st().bus_stale == 0);
    // Replies later than the reply timeout land in the next query's window, from another servo.
    r.bus.reply_delay_us = 20000;
    r.run_ms(300);
    CHECK(r.st().bus_stale > 0);
}

namespace {
class CountingSink final : public miura::EventSink {
public:
    void emit(const Event&) override { ++n; }
    uint32_t dropped() const override { return n / 2; }
    uint32_t n = 0;
};
}  // namespace

TEST_CASE("controller: status reports the events its sink had to drop") {
    fakes::FakeClock clock;
    clock.us = 1000000;
    fakes::SimServoBus bus(&clock, fakes::SimServoBus::Kind::zp);
    fakes::MemStorage storage;
    CountingSink sink;
    Controller ctl;
    REQUIRE(ctl.begin(clock, bus, storage, sink));
    Config c = ctl.config();
    c.telemetry_ms = 20;
    REQUIRE(ctl.config_set(c) == Err::ok);
    for (int i = 0; i < 400; ++i) {
        clock.us += 500;
        ctl.tick(clock.now_ms());
    }
    Status s{};
    ctl.status(&s);
    CHECK(sink.n >= 10);
    CHECK(s.evt_dropped == sink.dropped());
}

TEST_CASE("controller: a loop held up steps its trajectories by the time that passed, so a move keeps its pace") {
    // Ticks 25 ms apart against the default 10 ms period (a pass slower than the period, as on a
    // Mega 2560, or a wide reply leaving its UART): every tick is late, and counted.
    Rig r(RigKind::gripper, SimServoBus::Kind::sts);
    REQUIRE(r.enable() == Err::ok);
    int32_t planned = 0;
    REQUIRE(r.ctl.bend(2, deg(30), 1000, &planned) == Err::ok);
    const uint32_t o0 = r.st().loop_overruns;
    // Stepped one period a tick, the move would take 2.5 times as long.
    CHECK(r.run_until([&] { return r.state() == State::idle; }, static_cast<uint32_t>(planned) + 100, 25000));
    CHECK(r.st().loop_overruns > o0 + 20);
    CHECK(r.st().fault == FaultReason::none);
}
