// The status fields, written once for both the status reply and the telemetry event.
#pragma once

#include "controller.h"
#include "proto.h"
#include "proto_out.h"

namespace miura {

// seg must name a segment of the configured rig (the spec's 0..7 only bounds the type);
// otherwise false with out.msg set.
bool proto_seg_ok(ProtoCtx& ctx, int32_t seg, ProtoOut& out);

// Fails with unreachable, naming the limit st crosses (st != ok) in "limit" and in the text.
ProtoErr proto_unreachable(ProtoOut& out, IkStatus st, RomStr what);

void proto_put_status(ProtoOut& out, const Status& s);

// Writes a raw value in the form of its argument spec (int, mm, deg, bool, enum).
void proto_put_typed(ProtoOut& out, RomStr key, const ProtoArgSpec& spec, int32_t raw);

}  // namespace miura
