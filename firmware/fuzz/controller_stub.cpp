// controller_stub.h: Controller's public methods for the fast fuzz targets.
#include "controller_stub.h"

#include <stdio.h>
#include <stdlib.h>

#include "config.h"
#include "design.h"
#include "proto/proto_gen.h"

namespace stubctl {
namespace {

struct Script {
    const uint8_t* p = nullptr;
    size_t n = 0;
    size_t i = 0;
    uint8_t next() {
        if (n == 0) return 0;
        const uint8_t b = p[i];
        i = (i + 1) % n;
        return b;
    }
};

Script script;
Counts tally;

// A script byte below 160 accepts; the rest name one refusal each.
miura::Err verdict() {
    const uint8_t b = script.next();
    if (b < 160) return miura::Err::ok;
    return static_cast<miura::Err>(1 + b % 7);  // bad_arg .. not_ready
}

miura::Err change() {
    const miura::Err e = verdict();
    if (e == miura::Err::ok) ++tally.accepted;
    else ++tally.refused;
    return e;
}

[[noreturn]] void bad(const char* what) {
    fprintf(stderr, "INVARIANT: the command layer handed the controller %s\n", what);
    abort();
}

int32_t scripted32() {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v = v << 8 | script.next();
    return static_cast<int32_t>(v);
}

}  // namespace

void reset(miura::Controller& ctl, miura::RigKind kind, const uint8_t* p, size_t n) {
    // The defaults of each kind, validated and set once: design_init per input would cost more
    // than the command layer's whole work on it.
    static miura::Controller defaults[2];
    static bool ready[2] = {false, false};
    const int k = kind == miura::RigKind::continuum ? 1 : 0;
    script = Script{};  // accepts everything
    if (!ready[k]) {
        miura::Config c{};
        miura::config_defaults(&c, kind);
        if (defaults[k].config_set(c) != miura::Err::ok) abort();
        ready[k] = true;
    }
    ctl = defaults[k];
    script = Script{p, n, 0};
    tally = Counts{};
}

Counts counts() { return tally; }

}  // namespace stubctl

namespace miura {

using stubctl::bad;
using stubctl::change;

Controller::Controller() : ft_(feetech_format_sts()) {}

bool Controller::begin(Clock&, HalfDuplex&, Storage&, EventSink&) { return true; }
void Controller::tick(uint32_t) {}
void Controller::feed_watchdog(uint32_t) {}

Err Controller::enable(uint8_t* blame) {
    const Err e = change();
    // A refusal may blame a servo (bus ids 1..3 of the default rig) or none.
    if (blame != nullptr) *blame = (e == Err::fault || e == Err::not_ready) ? static_cast<uint8_t>(1 + static_cast<uint32_t>(stubctl::scripted32()) % 3) : 0xFF;
    return e;
}
Err Controller::disable() { return change(); }
Err Controller::stop() { return change(); }
Err Controller::clear() { return change(); }

static void check_motion(const Config& c, uint8_t seg, int32_t ms) {
    if (seg >= c.nseg) bad("a segment out of range");
    if (ms < -1 || ms > PROTO_MS_MAX) bad("a duration out of range");
}

static Err planned(Err e, int32_t ms, int32_t* planned_ms) {
    if (e == Err::ok) *planned_ms = ms < 0 ? 1000 : ms;
    return e;
}

Err Controller::move_xy(uint8_t seg, q16_t, q16_t, int32_t ms, int32_t* planned_ms, IkStatus* why) {
    check_motion(cfg_, seg, ms);
    const Err e = change();
    // ok here: the kinematics accepted the target, a servo's range refused it.
    if (e == Err::unreachable) *why = static_cast<IkStatus>(static_cast<uint32_t>(stubctl::scripted32()) % IK_STATUS_COUNT);
    return planned(e, ms, planned_ms);
}

Err Controller::move_beta(uint8_t seg, qang_t, qang_t, int32_t ms, int32_t* planned_ms) {
    check_motion(cfg_, seg, ms);
    return planned(change(), ms, planned_ms);
}

Err Controller::bend(uint8_t seg, qang_t, int32_t ms, int32_t* planned_ms) {
    check_motion(cfg_, seg, ms);
    return planned(change(), ms, planned_ms);
}

Err Controller::grasp(GraspAction action, const GraspParams& p) {
    if (static_cast<uint8_t>(action) > static_cast<uint8_t>(GraspAction::release)) bad("an unknown grasp action");
    if (p.cycle_ms < -1) bad("a negative grasp duration");
    return change();
}

Err Controller::calibrate(int seg) {
    if (seg < -1 || seg >= cfg_.nseg) bad("a calibration segment out of range");
    return change();
}

Err Controller::scan_start() { return change(); }

void Controller::status(Status* s) {
    *s = Status{};
    s->state = static_cast<State>(stubctl::scripted32() % 5u);
    s->fault = static_cast<FaultReason>(stubctl::scripted32() % 8u);
    s->phase = static_cast<GraspPhase>(stubctl::scripted32() % 7u);
    s->nseg = cfg_.nseg;
    s->nservo = cfg_.nservo;
    s->enabled = (stubctl::scripted32() & 1) != 0;
    s->uptime_ms = static_cast<uint32_t>(stubctl::scripted32());
    s->loop_overruns = static_cast<uint32_t>(stubctl::scripted32());
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        SegStatus& g = s->seg[j];
        g.beta[0] = stubctl::scripted32();
        g.beta[1] = stubctl::scripted32();
        g.target[0] = g.setpoint[0] = g.beta[0];
        g.target[1] = g.setpoint[1] = g.beta[1];
        g.x = stubctl::scripted32();
        g.y = stubctl::scripted32();
        g.contact = (g.x & 1) != 0;
        g.moving = (g.y & 1) != 0;
    }
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        ServoStatus& v = s->servo[i];
        v.id = cfg_.servo[i].id;
        v.position = stubctl::scripted32();
        v.setpoint = stubctl::scripted32();
        v.load = static_cast<int16_t>(stubctl::scripted32());
        v.fault = static_cast<uint8_t>(stubctl::scripted32() % 5u);
        v.online = (v.load & 1) != 0;
        v.misses = static_cast<uint16_t>(stubctl::scripted32());
    }
}

const Config& Controller::config() const { return cfg_; }
const Design& Controller::design() const { return design_; }

Err Controller::config_set(const Config& c) {
    char field[CONFIG_FIELD_NAME_MAX];
    if (!config_validate(c, field, sizeof field)) bad("an invalid configuration");
    Design d{};
    if (design_init(c.design, &d) != DesignError::ok) return Err::bad_arg;
    const Err e = change();
    if (e != Err::ok) return e;
    cfg_ = c;
    design_ = d;
    return Err::ok;
}

Err Controller::config_save() { return change(); }
Err Controller::config_load() { return change(); }

}  // namespace miura
