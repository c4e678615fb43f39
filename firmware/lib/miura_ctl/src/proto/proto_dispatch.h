// Request dispatch: validates a request against its generated spec (proto_gen.h) and calls the
// command's handler. Each handler is declared beside its code with PROTO_DECL_COMMAND (Klipper's
// DECL_COMMAND idea); the generated table proto_handlers[] refers to those definitions, so a
// command without a handler does not link and a handler for an unknown command does not compile.
#pragma once

#include "controller.h"
#include "proto.h"
#include "proto_json.h"
#include "proto_out.h"

namespace miura {

#define PROTO_DECL_COMMAND(name, fn)                                                           \
    static_assert(static_cast<int>(ProtoCmd::name) < PROTO_CMD_COUNT, "command " #name);       \
    ProtoErr proto_handle_##name(ProtoCtx& ctx, const ProtoArgs& args, ProtoOut& out) {         \
        return fn(ctx, args, out);                                                             \
    }

// The command named by s[0..n), or false.
bool proto_find_cmd(const char* s, size_t n, ProtoCmd* out);

// Fills args from the request object's fields other than id and cmd. On failure, out.msg says
// which field and why, and the result is bad_arg.
ProtoErr proto_args_from_json(const ProtoJson& j, const ProtoCmdSpec& spec, ProtoArgs* args, ProtoOut& out);

// Checks a raw (already fixed-point) value against the spec's limits: the CAN path's range check.
ProtoErr proto_check_raw(const ProtoArgSpec& a, const int32_t* v, ProtoOut& out);

// A request's command has been recognised (JSON name or CAN type): the one place where the
// watchdog is fed, for both links, whatever becomes of the request; sets ctx.now_ms.
void proto_recognised(ProtoCtx& ctx, uint32_t now_ms);

// Runs the handler: where validated arguments meet the controller.
ProtoErr proto_dispatch(ProtoCtx& ctx, ProtoCmd cmd, const ProtoArgs& args, ProtoOut& out);

// config_set's work on already validated arguments (JSON and CAN share it).
ProtoErr proto_config_apply(ProtoCtx& ctx, const ProtoArgs& args, ProtoOut& out);

// Controller result -> protocol error code, with a default message when the handler gave none.
ProtoErr proto_from_err(Err e, ProtoOut& out);

}  // namespace miura
