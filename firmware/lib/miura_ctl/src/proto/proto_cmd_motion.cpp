// Handlers that move or change power: enable, disable, stop, clear, move, beta, bend, grasp.
// Every check that can refuse happens before the controller call, and the controller itself
// changes nothing when it refuses.
#include "controller.h"
#include "kinematics.h"
#include "proto_dispatch.h"
#include "proto_num.h"
#include "proto_status.h"

namespace miura {

static_assert(PROTO_ENUM_GRASP_ACTION_COUNT == static_cast<int>(GraspAction::release) + 1, "GraspAction names");

// The kinematics accepted the target; the servo configuration refused it.
static const char kServoRange[] MIURA_ROM = "target needs a servo angle outside its range";

// The common reply of a planned motion: `unreachable` for a refused target, the controller's
// other refusals as they are, else the planned duration.
static ProtoErr motion_reply(Err e, int32_t planned, RomStr unreachable, ProtoOut& out) {
    if (e == Err::unreachable) return out.fail(ProtoErr::unreachable, unreachable);
    if (e != Err::ok) return proto_from_err(e, out);
    out.put_int(MIURA_STR("ms"), planned);
    return ProtoErr::ok;
}

static const char kWrongMode[] MIURA_ROM =
    "a servo is not in the mode the driver is written for (ZP PMOD 1, Feetech register 33 = 0): status names it";

// A refusal names the servo to blame: not_ready (it has not answered yet: retry shortly) or
// fault (it is faulted: send clear once the cause is gone).
// The fault code status reports for the servo with bus id `id` (0 when none), apart from
// cmd_enable: the Status in its frame put the handler's own slots past avr-gcc's 63-byte reach.
MIURA_OWN_FRAME static uint8_t reported_fault(Controller& ctl, uint8_t id) {
    Status s;
    ctl.status(&s);
    uint8_t f = 0;
    for (uint8_t i = 0; i < s.nservo && i < MIURA_MAX_SERVO; ++i)
        if (s.servo[i].id == id) f = s.servo[i].fault;
    return f;
}

static ProtoErr cmd_enable(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    uint8_t blame = PROTO_NO_SERVO;
    const Err e = ctx.ctl->enable(&blame);
    if (blame != PROTO_NO_SERVO && (e == Err::not_ready || e == Err::fault)) {
        out.servo = blame;
        out.msg.clear();
        out.msg.add(MIURA_STR("servo ")).add_int(blame);
        if (e == Err::not_ready) {
            out.msg.add(MIURA_STR(" has not answered yet: retry shortly"));
            return ProtoErr::not_ready;
        }
        const uint8_t f = reported_fault(*ctx.ctl, blame);
        if (f == static_cast<uint8_t>(ServoFault::mode)) {
            out.msg.add(MIURA_STR(": ")).add(RomStr{kWrongMode});
            return ProtoErr::fault;
        }
        out.msg.add(MIURA_STR(" is faulted (")).add(rom_get(proto_enum_status_servos_fault[f < PROTO_ENUM_STATUS_SERVOS_FAULT_COUNT ? f : 0]));
        out.msg.add(MIURA_STR("): send clear once the cause is gone"));
        return ProtoErr::fault;
    }
    if (e == Err::fault && !ctx.ctl->faulted())
        return out.fail(ProtoErr::fault, MIURA_STR("servo feedback gives no pose in the folding range: check the calibration"));
    return proto_from_err(e, out);
}
PROTO_DECL_COMMAND(enable, cmd_enable)

static ProtoErr cmd_disable(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->disable(), out);
}
PROTO_DECL_COMMAND(disable, cmd_disable)

static ProtoErr cmd_stop(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->stop(), out);
}
PROTO_DECL_COMMAND(stop, cmd_stop)

static ProtoErr cmd_clear(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->clear(), out);
}
PROTO_DECL_COMMAND(clear, cmd_clear)

static ProtoErr cmd_move(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::move;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    int32_t planned = 0;
    IkStatus why = IkStatus::ok;
    const Err e = ctx.ctl->move_xy(static_cast<uint8_t>(a.get(A::seg)), a.get(A::x), a.get(A::y),
                                   a.get(A::ms, -1), &planned, &why);
    if (e == Err::unreachable && why != IkStatus::ok) return proto_unreachable(out, why, MIURA_STR("unreachable"));
    return motion_reply(e, planned, RomStr{kServoRange}, out);
}
PROTO_DECL_COMMAND(move, cmd_move)

static ProtoErr cmd_beta(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::beta;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    const qang_t b1 = a.get(A::beta), b2 = a.get2(A::beta);
    const IkStatus st = kin_check_beta(ctx.ctl->design(), b1, b2);
    if (st != IkStatus::ok) return proto_unreachable(out, st, MIURA_STR("outside the folding range"));
    int32_t planned = 0;
    const Err e = ctx.ctl->move_beta(static_cast<uint8_t>(a.get(A::seg)), b1, b2, a.get(A::ms, -1), &planned);
    return motion_reply(e, planned, RomStr{kServoRange}, out);
}
PROTO_DECL_COMMAND(beta, cmd_beta)

static ProtoErr cmd_bend(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::bend;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    int32_t planned = 0;
    const Err e = ctx.ctl->bend(static_cast<uint8_t>(a.get(A::seg)), a.get(A::theta), a.get(A::ms, -1), &planned);
    if (e == Err::bad_arg && out.msg.len == 0) return out.fail(ProtoErr::bad_arg, MIURA_STR("bend needs a one-servo finger"));
    return motion_reply(e, planned, MIURA_STR("theta outside the finger's bending range or its servo's range"), out);
}
PROTO_DECL_COMMAND(bend, cmd_bend)

// The per-cycle overrides of grasp close (speed, contact threshold): each for close only,
// the speed within the configured velocity limit, the threshold of this bus's kind of sensing.
static bool grasp_overrides_ok(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::grasp;
    const Config& c = ctx.ctl->config();
    const bool close = static_cast<GraspAction>(a.get(A::action)) == GraspAction::close;
    const RomStr which = a.has(A::speed) ? MIURA_STR("speed") : a.has(A::contact_err) ? MIURA_STR("contact_err")
                       : a.has(A::contact_load) ? MIURA_STR("contact_load") : RomStr{nullptr};
    if (which.p != nullptr && !close) {
        out.fail(ProtoErr::bad_arg, which, MIURA_STR(": for grasp close only"));
        return false;
    }
    if (a.has(A::speed) && a.get(A::speed) > c.vel_max) {
        char num[32];
        const size_t n = proto_fmt_micro(num, sizeof num, proto_fixed_to_micro(c.vel_max, ProtoUnit::deg));
        num[n] = '\0';
        out.fail(ProtoErr::bad_arg, MIURA_STR("speed: above the velocity limit vel_max = "));
        out.msg.add(num).add(MIURA_STR(" deg/s"));
        return false;
    }
    const bool by_load = c.bus != BusKind::zp;
    if (a.has(A::contact_err) && by_load) {
        out.fail(ProtoErr::bad_arg, MIURA_STR("contact_err: for ZP servos; this bus senses load (give contact_load)"));
        return false;
    }
    if (a.has(A::contact_load) && !by_load) {
        out.fail(ProtoErr::bad_arg, MIURA_STR("contact_load: for STS/SCS servos; this bus senses position error (give contact_err)"));
        return false;
    }
    return true;
}

static ProtoErr cmd_grasp(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::grasp;
    if (!grasp_overrides_ok(ctx, a, out)) return ProtoErr::bad_arg;
    GraspParams p;
    grasp_params_default(&p);
    if (a.has(A::ms)) p.cycle_ms = a.get(A::ms);
    if (a.has(A::preload)) p.preload = a.get(A::preload);
    if (a.has(A::open)) p.open_theta = a.get(A::open);
    if (a.has(A::close)) p.close_theta = a.get(A::close);
    if (a.has(A::fingers)) p.fingers = static_cast<uint8_t>(a.get(A::fingers));
    if (a.has(A::speed)) p.speed = a.get(A::speed);
    if (a.has(A::contact_err)) p.contact_err = a.get(A::contact_err);
    if (a.has(A::contact_load)) p.contact_load = static_cast<int16_t>(a.get(A::contact_load));
    const Err e = ctx.ctl->grasp(static_cast<GraspAction>(a.get(A::action)), p);
    if (e == Err::bad_arg && out.msg.len == 0) return out.fail(ProtoErr::bad_arg, MIURA_STR("grasp needs a gripper rig"));
    return proto_from_err(e, out);
}
PROTO_DECL_COMMAND(grasp, cmd_grasp)

}  // namespace miura
