// Handlers that only read: hello, ik, fk, status, heartbeat.
#include <stddef.h>
#include <string.h>

#include "controller.h"
#include "kinematics.h"
#include "proto_dispatch.h"
#include "proto_status.h"

namespace miura {

static_assert(PROTO_ENUM_STATUS_STATE_COUNT == static_cast<int>(State::disabled) + 1, "State names");
static_assert(PROTO_ENUM_STATUS_FAULT_COUNT == static_cast<int>(FaultReason::servo_mode) + 1, "FaultReason names");
static_assert(PROTO_ENUM_STATUS_PHASE_COUNT == static_cast<int>(GraspPhase::open) + 1, "GraspPhase names");
static_assert(PROTO_ENUM_STATUS_SERVOS_FAULT_COUNT == static_cast<int>(ServoFault::mode) + 1, "ServoFault names");
static_assert(PROTO_ENUM_HELLO_KIND_COUNT == static_cast<int>(RigKind::gripper) + 1, "RigKind names");
static_assert(PROTO_ENUM_HELLO_RESET_COUNT == static_cast<int>(ResetCause::brownout) + 1, "ResetCause names");

bool proto_seg_ok(ProtoCtx& ctx, int32_t seg, ProtoOut& out) {
    const uint8_t n = ctx.ctl->config().nseg;
    if (seg >= 0 && seg < n) return true;
    out.msg.clear();
    out.msg.add(MIURA_STR("seg: no such segment (segments = ")).add_int(n).add(")");
    return false;
}

static_assert(PROTO_LIMIT_COUNT == static_cast<int>(IkStatus::beta2_above_max), "IkStatus = limit index + 1");

ProtoErr proto_unreachable(ProtoOut& out, IkStatus st, RomStr what) {
    const uint8_t i = static_cast<uint8_t>(static_cast<uint8_t>(st) - 1);
    out.limit = i < PROTO_LIMIT_COUNT ? i : PROTO_NO_LIMIT;
    out.msg.clear();
    out.msg.add(what);
    if (out.limit != PROTO_NO_LIMIT) out.msg.add(MIURA_STR(" (")).add(rom_get(proto_limit_names[out.limit])).add(MIURA_STR(")"));
    out.msg.add(MIURA_STR(": ")).add(ik_status_text(st));
    return ProtoErr::unreachable;
}

static ProtoErr cmd_hello(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    const Config& c = ctx.ctl->config();
    out.put_int(MIURA_STR("proto"), PROTO_MAJOR);
    out.put_int(MIURA_STR("minor"), PROTO_MINOR);
    out.put_int(MIURA_STR("segments"), c.nseg);
    out.put_int(MIURA_STR("max_line"), PROTO_MAX_LINE);
    out.put_enum(MIURA_STR("kind"), proto_enum_hello_kind, PROTO_ENUM_HELLO_KIND_COUNT, static_cast<uint8_t>(c.kind));
    out.put_str(MIURA_STR("fw"), ctx.fw);
    out.put_str(MIURA_STR("build"), ctx.build);
    out.put_int(MIURA_STR("window"), MIURA_PROTO_WINDOW);
    out.put_enum(MIURA_STR("reset"), proto_enum_hello_reset, PROTO_ENUM_HELLO_RESET_COUNT, static_cast<uint8_t>(ctx.reset));
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(hello, cmd_hello)

static ProtoErr cmd_ik(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::ik;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    qang_t b1 = 0, b2 = 0;
    const IkStatus st = kin_ik(ctx.ctl->design(), a.get(A::x), a.get(A::y), &b1, &b2);
    if (st != IkStatus::ok) return proto_unreachable(out, st, MIURA_STR("unreachable"));
    out.put_deg2(MIURA_STR("beta"), b1, b2);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(ik, cmd_ik)

static ProtoErr cmd_fk(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::fk;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    const Design& d = ctx.ctl->design();
    const qang_t b1 = a.get(A::beta), b2 = a.get2(A::beta);
    const IkStatus st = kin_check_beta(d, b1, b2);
    if (st != IkStatus::ok) return proto_unreachable(out, st, MIURA_STR("outside the folding range"));
    q16_t x = 0, y = 0, s = 0;
    qang_t theta = 0;
    kin_fk(d, b1, b2, &x, &y, &theta, &s);
    out.put_mm(MIURA_STR("x"), x);
    out.put_mm(MIURA_STR("y"), y);
    out.put_deg(MIURA_STR("theta"), theta);
    out.put_mm(MIURA_STR("s"), s);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(fk, cmd_fk)

static ProtoErr cmd_status(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    Status s;
    ctx.ctl->status(&s);
    proto_put_status(out, s);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(status, cmd_status)

static ProtoErr cmd_heartbeat(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    Status s;
    ctx.ctl->status(&s);
    out.put_int(MIURA_STR("uptime_ms"), s.uptime_ms);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(heartbeat, cmd_heartbeat)

namespace {

// The status reply as tables of (key, how, where) that one loop writes: a call per field cost
// 20-40 bytes of code each on the AVR (a virtual call with its key and value marshalled).
enum class StatusPut : uint8_t { enum_, bool_, u32, u8, i16, mm, deg, deg2 };

struct StatusField {
    RomStr key;
    StatusPut how;
    uint16_t off;            // of the value in its struct
    const RomStr* names;     // enum_: the generated names, count of them
    uint8_t count;
};

MIURA_ROM_NAME(kState, "state");
MIURA_ROM_NAME(kFault, "fault");
MIURA_ROM_NAME(kPhase, "phase");
MIURA_ROM_NAME(kEnabled, "enabled");
MIURA_ROM_NAME(kDefaulted, "config_defaulted");
MIURA_ROM_NAME(kUptime, "uptime_ms");
MIURA_ROM_NAME(kOverruns, "overruns");
MIURA_ROM_NAME(kStale, "bus_stale");
MIURA_ROM_NAME(kJunk, "bus_junk");
MIURA_ROM_NAME(kDropped, "evt_dropped");
MIURA_ROM_NAME(kBeta, "beta");
MIURA_ROM_NAME(kTarget, "target");
MIURA_ROM_NAME(kX, "x");
MIURA_ROM_NAME(kY, "y");
MIURA_ROM_NAME(kContact, "contact");
MIURA_ROM_NAME(kMoving, "moving");
MIURA_ROM_NAME(kId, "id");
MIURA_ROM_NAME(kPos, "pos");
MIURA_ROM_NAME(kLoad, "load");
MIURA_ROM_NAME(kOnline, "online");
MIURA_ROM_NAME(kErr, "err");

static_assert(sizeof(State) == 1 && sizeof(FaultReason) == 1 && sizeof(GraspPhase) == 1, "enum_ reads one byte");

const StatusField kHead[] MIURA_ROM = {
    {{kState}, StatusPut::enum_, offsetof(Status, state), proto_enum_status_state, PROTO_ENUM_STATUS_STATE_COUNT},
    {{kFault}, StatusPut::enum_, offsetof(Status, fault), proto_enum_status_fault, PROTO_ENUM_STATUS_FAULT_COUNT},
    {{kPhase}, StatusPut::enum_, offsetof(Status, phase), proto_enum_status_phase, PROTO_ENUM_STATUS_PHASE_COUNT},
    {{kEnabled}, StatusPut::bool_, offsetof(Status, enabled), nullptr, 0},
    {{kDefaulted}, StatusPut::bool_, offsetof(Status, config_defaulted), nullptr, 0},
    {{kUptime}, StatusPut::u32, offsetof(Status, uptime_ms), nullptr, 0},
    {{kOverruns}, StatusPut::u32, offsetof(Status, loop_overruns), nullptr, 0},
    {{kStale}, StatusPut::u32, offsetof(Status, bus_stale), nullptr, 0},
    {{kJunk}, StatusPut::u32, offsetof(Status, bus_junk), nullptr, 0},
    {{kDropped}, StatusPut::u32, offsetof(Status, evt_dropped), nullptr, 0},
};
const StatusField kSeg[] MIURA_ROM = {
    {{kBeta}, StatusPut::deg2, offsetof(SegStatus, beta), nullptr, 0},
    {{kTarget}, StatusPut::deg2, offsetof(SegStatus, target), nullptr, 0},
    {{kX}, StatusPut::mm, offsetof(SegStatus, x), nullptr, 0},
    {{kY}, StatusPut::mm, offsetof(SegStatus, y), nullptr, 0},
    {{kContact}, StatusPut::bool_, offsetof(SegStatus, contact), nullptr, 0},
    {{kMoving}, StatusPut::bool_, offsetof(SegStatus, moving), nullptr, 0},
};
const StatusField kServo[] MIURA_ROM = {
    {{kId}, StatusPut::u8, offsetof(ServoStatus, id), nullptr, 0},
    {{kPos}, StatusPut::deg, offsetof(ServoStatus, position), nullptr, 0},
    {{kLoad}, StatusPut::i16, offsetof(ServoStatus, load), nullptr, 0},
    {{kFault}, StatusPut::enum_, offsetof(ServoStatus, fault), proto_enum_status_servos_fault,
     PROTO_ENUM_STATUS_SERVOS_FAULT_COUNT},
    {{kOnline}, StatusPut::bool_, offsetof(ServoStatus, online), nullptr, 0},
    {{kErr}, StatusPut::u8, offsetof(ServoStatus, err), nullptr, 0},
};

int32_t i32_at(const uint8_t* p) {
    int32_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

void put_fields(ProtoOut& out, const void* base, const StatusField* table, size_t n) {
    for (size_t k = 0; k < n; ++k) {
        const StatusField f = rom_get(table[k]);
        const uint8_t* p = static_cast<const uint8_t*>(base) + f.off;
        switch (f.how) {
        case StatusPut::enum_: out.put_enum(f.key, f.names, f.count, *p); break;
        case StatusPut::bool_: {
            bool b;
            memcpy(&b, p, 1);
            out.put_bool(f.key, b);
            break;
        }
        case StatusPut::u32: out.put_int(f.key, static_cast<uint32_t>(i32_at(p))); break;
        case StatusPut::u8: out.put_int(f.key, *p); break;
        case StatusPut::i16: {
            int16_t v;
            memcpy(&v, p, sizeof v);
            out.put_int(f.key, v);
            break;
        }
        case StatusPut::mm: out.put_mm(f.key, i32_at(p)); break;
        case StatusPut::deg: out.put_deg(f.key, i32_at(p)); break;
        case StatusPut::deg2: out.put_deg2(f.key, i32_at(p), i32_at(p + 4)); break;
        }
    }
}

}  // namespace

void proto_put_status(ProtoOut& out, const Status& s) {
    put_fields(out, &s, kHead, sizeof kHead / sizeof kHead[0]);
    const uint8_t nseg = s.nseg <= MIURA_MAX_SEG ? s.nseg : MIURA_MAX_SEG;
    out.list_begin(MIURA_STR("segs"), nseg);
    for (uint8_t i = 0; i < nseg; ++i) {
        out.item_begin();
        put_fields(out, &s.seg[i], kSeg, sizeof kSeg / sizeof kSeg[0]);
        out.item_end();
    }
    out.list_end();
    const uint8_t nservo = s.nservo <= MIURA_MAX_SERVO ? s.nservo : MIURA_MAX_SERVO;
    out.list_begin(MIURA_STR("servos"), nservo);
    for (uint8_t i = 0; i < nservo; ++i) {
        out.item_begin();
        put_fields(out, &s.servo[i], kServo, sizeof kServo / sizeof kServo[0]);
        out.item_end();
    }
    out.list_end();
}

void proto_put_typed(ProtoOut& out, RomStr key, const ProtoArgSpec& spec, int32_t raw) {
    switch (spec.type) {
    case ProtoType::int_: out.put_int(key, raw); break;
    case ProtoType::mm: out.put_mm(key, raw); break;
    case ProtoType::deg:
    case ProtoType::deg2: out.put_deg(key, raw); break;
    case ProtoType::bool_: out.put_bool(key, raw != 0); break;
    case ProtoType::enum_: out.put_enum(key, spec.values, spec.nvalues, static_cast<uint8_t>(raw)); break;
    case ProtoType::str_:
    case ProtoType::list_: break;  // never an argument type
    }
}

}  // namespace miura
