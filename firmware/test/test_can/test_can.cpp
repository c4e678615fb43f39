// The CAN mapping served by the same dispatcher: the golden frames of protocol/vectors/can.json,
// then what needs state (multi-frame status, config key/value all-or-nothing, the link's queue).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <stdio.h>
#include <stdlib.h>

#include <deque>
#include <string>
#include <vector>

#include "../support/proto_rig.h"
#include "can/can_map.h"
#include "can_vectors_gen.h"

using namespace miura;

namespace {

CanFrame frame(const std::string& text) {
    CanFrame f{};
    const size_t colon = text.find(':');
    f.id = static_cast<uint32_t>(strtoul(text.substr(0, colon).c_str(), nullptr, 16));
    std::string hex;
    for (char c : text.substr(colon + 1))
        if (c != ' ') hex.push_back(c);
    f.len = static_cast<uint8_t>(hex.size() / 2);
    for (size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<uint8_t>(strtoul(hex.substr(2 * i, 2).c_str(), nullptr, 16));
    return f;
}

std::string text(const CanFrame& f) {
    static const char* hx = "0123456789ABCDEF";
    std::string s;
    s += hx[(f.id >> 8) & 15];
    s += hx[(f.id >> 4) & 15];
    s += hx[f.id & 15];
    s += ':';
    for (uint8_t i = 0; i < f.len; ++i) {
        s += hx[f.data[i] >> 4];
        s += hx[f.data[i] & 15];
    }
    return s;
}

std::vector<std::string> ask(testrig::ProtoRig& rig, const std::string& req, uint8_t node = 1) {
    CanFrame out[CAN_MAX_FRAMES];
    const size_t n = can_handle_frame(rig.proto, node, frame(req), out, CAN_MAX_FRAMES, rig.clock.now_ms());
    std::vector<std::string> r;
    for (size_t i = 0; i < n; ++i) r.push_back(text(out[i]));
    return r;
}

std::vector<uint8_t> body(const std::vector<std::string>& frames) {
    std::vector<uint8_t> b;
    for (size_t i = 0; i < frames.size(); ++i) {
        const CanFrame f = frame(frames[i]);
        CHECK((f.data[0] & 0x7F) == i);
        CHECK(((f.data[0] & 0x80) != 0) == (i + 1 == frames.size()));
        for (uint8_t k = 1; k < f.len; ++k) b.push_back(f.data[k]);
    }
    return b;
}

int64_t le(const std::vector<uint8_t>& b, size_t at, int n, bool sign) {
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(b.at(at + i)) << (8 * i);
    if (sign && (v >> (8 * n - 1))) v |= ~0ULL << (8 * n);
    return static_cast<int64_t>(v);
}

class QueuePort final : public CanPort {
public:
    std::deque<CanFrame> rx;
    std::vector<CanFrame> tx;
    size_t accept = 1000;  // frames send() takes before reporting a full mailbox
    bool send(const CanFrame& f) override {
        if (accept == 0) return false;
        --accept;
        tx.push_back(f);
        return true;
    }
    bool recv(CanFrame* f) override {
        if (rx.empty()) return false;
        *f = rx.front();
        rx.pop_front();
        return true;
    }
};

}  // namespace

TEST_CASE("golden CAN frames") {
    testrig::ProtoRig rig("gripper");
    REQUIRE(rig.began);
    for (const CanVector& v : kCanVectors) {
        CAPTURE(v.name);
        std::vector<std::string> want;
        for (const char* r : v.reply)
            if (r != nullptr) want.push_back(text(frame(r)));
        const std::vector<std::string> got = ask(rig, v.request);
        std::string g, w;
        for (const auto& x : got) g += x + " ";
        for (const auto& x : want) w += x + " ";
        if (v.i24_tol == 0) {
            CHECK_MESSAGE(got == want, "got [" << g << "] want [" << w << "]");
            continue;
        }
        REQUIRE(got.size() == want.size());
        for (size_t i = 0; i < got.size(); ++i) CHECK(frame(got[i]).id == frame(want[i]).id);
        const std::vector<uint8_t> gb = body(got), wb = body(want);
        REQUIRE(gb.size() == wb.size());
        REQUIRE((gb.size() - 1) % 3 == 0);
        CHECK(gb[0] == wb[0]);
        for (size_t k = 1; k < gb.size(); k += 3)
            CHECK_MESSAGE(llabs(le(gb, k, 3, true) - le(wb, k, 3, true)) <= v.i24_tol, "got [" << g << "] want [" << w << "]");
    }
}

TEST_CASE("status is a multi-frame reply laid out by the generated table") {
    testrig::ProtoRig rig("gripper");
    const std::vector<uint8_t> b = body(ask(rig, "0C1:"));
    // status, state, fault, phase, enabled, config_defaulted, uptime u32, overruns u32,
    // bus_stale u32, bus_junk u32, evt_dropped u32,
    // segs: count + 3 x (2 x i24 beta, 2 x i24 target, i24 x, i24 y, contact, moving),
    // servos: count + 3 x (id, i24 pos, i16 load, fault, online, err)
    REQUIRE(b.size() == 1 + 5 + 8 + 12 + 1 + 3 * 20 + 1 + 3 * 9);
    CHECK(b[0] == 0);
    CHECK(b[1] == static_cast<uint8_t>(State::disabled));
    CHECK(b[5] == 1);  // config_defaulted
    CHECK(le(b, 22, 4, false) == 0);  // evt_dropped
    CHECK(b[26] == 3);
    const int64_t beta = le(b, 27, 3, true);  // rest pose: 60 deg = 1098066 in 2^-20 rad
    CHECK(llabs(beta - 1098066) < 2000);
    const size_t servos = 27 + 3 * 20;
    CHECK(b[servos] == 3);
    CHECK(b[servos + 1] == 1);  // first servo's bus id
}

TEST_CASE("config key/value: a set is validated and all or nothing") {
    testrig::ProtoRig rig("gripper");
    CHECK(ask(rig, "131:1D00F4010000") == std::vector<std::string>{"531:8000"});  // watchdog_ms = 500
    CHECK(ask(rig, "121:1D00") == std::vector<std::string>{"521:80001D00F4010000"});
    CHECK(rig.ctl.config().watchdog_ms == 500);
    // loop_hz = 5 is inside its type's range but refused by config_validate: nothing changes.
    const uint16_t hz = rig.ctl.config().loop_hz;
    CHECK(ask(rig, "131:1500050000 00") == std::vector<std::string>{"531:800415"});
    CHECK(rig.ctl.config().loop_hz == hz);
    // sign = 2 is outside [-1, 1]: refused before the controller sees it.
    CHECK(ask(rig, "131:4300 02000000") == std::vector<std::string>{"531:8004" + std::string("25")});
    // A servo field of a servo the rig does not have.
    CHECK(ask(rig, "121:4405") == std::vector<std::string>{"521:800400"});
}

TEST_CASE("the link answers in order and pushes back on a full mailbox") {
    testrig::ProtoRig rig("gripper");
    QueuePort port;
    CanLink link;
    link.begin(rig.proto, port, 1);
    port.rx.push_back(frame("0C1:"));  // status: 115 bytes = 17 frames
    port.rx.push_back(frame("011:"));  // hello
    port.accept = 5;
    for (int i = 0; i < 4; ++i) link.poll(rig.clock.now_ms());
    CHECK(port.tx.size() == 5);
    port.accept = 1000;
    for (int i = 0; i < 8; ++i) link.poll(rig.clock.now_ms());
    REQUIRE(port.tx.size() == 18);
    CHECK((port.tx[16].data[0] & 0x80) != 0);
    char hello[32];
    snprintf(hello, sizeof hello, "411:800001%02X03000101", PROTO_MINOR);  // ok, proto 1, minor, 3 segs, 256, gripper
    CHECK(text(port.tx[17]) == hello);
    // Events share the queue.
    Event e{};
    e.kind = EventKind::grasp_phase;
    e.phase = GraspPhase::acquire;
    link.emit(e);
    link.poll(rig.clock.now_ms());
    CHECK(text(port.tx.back()) == "701:8002");
    CHECK(link.dropped() == 0);
}

TEST_CASE("every recognised CAN request feeds the watchdog, config_get and a refused config_set too") {
    testrig::ProtoRig rig("gripper");
    REQUIRE(rig.send("{\"cmd\":\"enable\"}") == "{\"ok\":true}\n");
    const uint32_t wd = rig.ctl.config().watchdog_ms;
    const char* const feeds[] = {
        "121:1D00",            // config_get watchdog_ms
        "131:FE00F4010000",    // config_set of no such key
        "131:4409F4010000",    // config_set of a servo the rig does not have
        "131:4300 02000000",   // config_set out of range (sign = 2)
        "081:00000000007800FF" // move on a gripper: bad_arg
    };
    for (const char* f : feeds) {
        CAPTURE(f);
        rig.run_ms(wd * 3 / 4);
        CHECK(!ask(rig, f).empty());
        rig.run_ms(wd * 3 / 4);
        miura::Status s;
        rig.ctl.status(&s);
        CHECK(s.fault == FaultReason::none);
        CHECK(ask(rig, "0D1:").size() == 1);  // heartbeat
    }
    rig.run_ms(wd + 100);
    miura::Status s;
    rig.ctl.status(&s);
    CHECK(s.fault == FaultReason::watchdog);
}

TEST_CASE("the CAN link never drops a reply: events fill at most the room a reply leaves, and are counted") {
    testrig::ProtoRig rig("gripper");
    QueuePort port;
    CanLink link;
    link.begin(rig.proto, port, 1);
    port.accept = 0;  // a stuck mailbox: nothing leaves
    Event e{};
    e.kind = EventKind::grasp_phase;
    e.phase = GraspPhase::acquire;
    for (int i = 0; i < 200; ++i) link.emit(e);
    CHECK(link.dropped() > 0);
    // A request still gets its whole reply queued, the longest one included.
    port.rx.push_back(frame("0C1:"));
    link.poll(rig.clock.now_ms());
    CHECK(port.rx.empty());
    port.accept = 1000;
    for (int i = 0; i < 4; ++i) link.poll(rig.clock.now_ms());
    CHECK(link.lost_replies() == 0);
    size_t status_frames = 0;
    bool last = false;
    for (const CanFrame& f : port.tx)
        if ((f.id >> 4) == 0x4C) {
            ++status_frames;
            last = (f.data[0] & 0x80) != 0;
        }
    CHECK(status_frames == 17);
    CHECK(last);
    CHECK(link.dropped() >= 200 - CAN_MAX_FRAMES);
}

TEST_CASE("events the CAN link drops are counted in status, and the replies still come") {
    fakes::FakeClock clock;
    clock.us = 1000000;
    fakes::SimServoBus bus(&clock, fakes::SimServoBus::Kind::zp);
    fakes::MemStorage storage;
    Controller ctl;
    CanLink link;
    Proto proto;
    QueuePort port;
    REQUIRE(ctl.begin(clock, bus, storage, link));
    proto_init(proto, ctl, "test-fw", "test-build");
    link.begin(proto, port, 1);
    Config c = ctl.config();
    c.telemetry_ms = 20;  // 16 frames every 20 ms: more than a stuck mailbox holds
    REQUIRE(ctl.config_set(c) == Err::ok);
    port.accept = 0;
    for (int i = 0; i < 800; ++i) {
        clock.us += 500;
        ctl.tick(clock.now_ms());
        link.poll(clock.now_ms());
    }
    CHECK(link.dropped() > 0);
    Status s{};
    ctl.status(&s);
    CHECK(s.evt_dropped == link.dropped());
    port.rx.push_back(frame("011:"));  // hello, with the queue full of telemetry
    port.accept = 1000;
    for (int i = 0; i < 20; ++i) link.poll(clock.now_ms());
    bool hello = false;
    for (const CanFrame& f : port.tx) hello = hello || (f.id >> 4) == 0x41;
    CHECK(hello);
    CHECK(link.lost_replies() == 0);
}
