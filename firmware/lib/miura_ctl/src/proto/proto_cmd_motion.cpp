// Handlers that move or change power: enable, disable, stop, clear, move, beta, bend, grasp.
// Every check that can refuse happens before the controller call, and the controller itself
// changes nothing when it refuses.
#include "controller.h"
#include "kinematics.h"
#include "proto_dispatch.h"
#include "proto_status.h"

namespace miura {

static_assert(PROTO_ENUM_GRASP_ACTION_COUNT == static_cast<int>(GraspAction::release) + 1, "GraspAction names");

// The kinematics accepted the target; the servo configuration refused it.
static const char* const kServoRange = "target needs a servo angle outside its range";

static ProtoErr cmd_enable(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->enable(), out);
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
    if (e == Err::unreachable && why != IkStatus::ok) return proto_unreachable(out, why, "unreachable");
    if (e == Err::unreachable) return out.fail(ProtoErr::unreachable, kServoRange);
    if (e != Err::ok) return proto_from_err(e, out);
    out.put_int("ms", planned);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(move, cmd_move)

static ProtoErr cmd_beta(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::beta;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    const qang_t b1 = a.get(A::beta), b2 = a.get2(A::beta);
    const IkStatus st = kin_check_beta(ctx.ctl->design(), b1, b2);
    if (st != IkStatus::ok) return proto_unreachable(out, st, "outside the folding range");
    int32_t planned = 0;
    const Err e = ctx.ctl->move_beta(static_cast<uint8_t>(a.get(A::seg)), b1, b2, a.get(A::ms, -1), &planned);
    if (e == Err::unreachable) return out.fail(ProtoErr::unreachable, kServoRange);
    if (e != Err::ok) return proto_from_err(e, out);
    out.put_int("ms", planned);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(beta, cmd_beta)

static ProtoErr cmd_bend(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::bend;
    if (!proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    int32_t planned = 0;
    const Err e = ctx.ctl->bend(static_cast<uint8_t>(a.get(A::seg)), a.get(A::theta), a.get(A::ms, -1), &planned);
    if (e == Err::unreachable) return out.fail(ProtoErr::unreachable, "theta outside the finger's bending range or its servo's range");
    if (e == Err::bad_arg && out.msg.len == 0) return out.fail(ProtoErr::bad_arg, "bend needs a one-servo finger");
    if (e != Err::ok) return proto_from_err(e, out);
    out.put_int("ms", planned);
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(bend, cmd_bend)

static ProtoErr cmd_grasp(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::grasp;
    GraspParams p;
    grasp_params_default(&p);
    if (a.has(A::ms)) p.cycle_ms = a.get(A::ms);
    if (a.has(A::preload)) p.preload = a.get(A::preload);
    if (a.has(A::open)) p.open_theta = a.get(A::open);
    if (a.has(A::close)) p.close_theta = a.get(A::close);
    if (a.has(A::fingers)) p.fingers = static_cast<uint8_t>(a.get(A::fingers));
    const Err e = ctx.ctl->grasp(static_cast<GraspAction>(a.get(A::action)), p);
    if (e == Err::bad_arg && out.msg.len == 0) return out.fail(ProtoErr::bad_arg, "grasp needs a gripper rig");
    return proto_from_err(e, out);
}
PROTO_DECL_COMMAND(grasp, cmd_grasp)

}  // namespace miura
