// Configuration and housekeeping: config_get/set/save/load, watchdog, telemetry, calibrate, scan.
// config_set edits a copy and hands the controller the whole result: all or nothing.
#include "config.h"
#include "controller.h"
#include "proto_dispatch.h"
#include "proto_status.h"

namespace miura {

namespace {

// Configuration field f's description: its config_set argument (a RAM copy of the MIURA_ROM entry).
ProtoArgSpec field_spec(uint8_t f) { return rom_get(proto_args_config_set[proto_config_arg(f)]); }

ProtoErr apply(ProtoCtx& ctx, const Config& c, ProtoOut& out) {
    char bad[CONFIG_FIELD_NAME_MAX] = "?";
    if (!config_validate(c, bad, sizeof bad)) return out.fail(ProtoErr::bad_arg, MIURA_STR("invalid configuration: "), bad);
    return proto_from_err(ctx.ctl->config_set(c), out);
}

}  // namespace

static ProtoErr cmd_config_get(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    const Config& c = ctx.ctl->config();
    for (uint8_t f = 0; f < PROTO_CONFIG_COUNT; ++f) {
        if (rom_get(proto_config_fields[f]).servo) continue;
        const ProtoArgSpec a = field_spec(f);
        proto_put_typed(out, a.name, a, proto_config_read(c, f, 0));
    }
    const uint8_t n = c.nservo <= MIURA_MAX_SERVO ? c.nservo : MIURA_MAX_SERVO;
    out.list_begin(MIURA_STR("servos"), n);
    for (uint8_t s = 0; s < n; ++s) {
        out.item_begin();
        for (uint8_t f = 0; f < PROTO_CONFIG_COUNT; ++f) {
            if (!rom_get(proto_config_fields[f]).servo) continue;
            const ProtoArgSpec a = field_spec(f);
            proto_put_typed(out, a.name, a, proto_config_read(c, f, s));
        }
        out.item_end();
    }
    out.list_end();
    return ProtoErr::ok;
}
PROTO_DECL_COMMAND(config_get, cmd_config_get)

// Also the CAN key/value path: applies the fields present in a (config_set's argument layout).
namespace {

// The request's fields written into c, apart from the frame that holds the Config
// (MIURA_OWN_FRAME, fixed.h). ok, or the error already in out.
MIURA_OWN_FRAME ProtoErr write_fields(const ProtoArgs& a, Config& c, ProtoOut& out) {
    namespace A = proto_arg::config_set;
    int changed = 0;
    for (uint8_t f = 0; f < PROTO_CONFIG_COUNT; ++f) {
        const uint8_t arg = proto_config_arg(f);
        if (!a.has(arg)) continue;
        const bool servo = rom_get(proto_config_fields[f]).servo;
        if (servo && !a.has(A::servo)) return out.fail(ProtoErr::bad_arg, MIURA_STR("servo (its index) is needed to set "), field_spec(f).name);
        proto_config_write(c, f, servo ? static_cast<uint8_t>(a.get(A::servo)) : 0, a.get(arg));
        ++changed;
    }
    if (changed == 0) return out.fail(ProtoErr::bad_arg, MIURA_STR("nothing to set"));
    return ProtoErr::ok;
}

}  // namespace

ProtoErr proto_config_apply(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    Config c = ctx.ctl->config();
    const ProtoErr r = write_fields(a, c, out);
    return r != ProtoErr::ok ? r : apply(ctx, c, out);
}

static ProtoErr cmd_config_set(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    return proto_config_apply(ctx, a, out);
}
PROTO_DECL_COMMAND(config_set, cmd_config_set)

static ProtoErr cmd_config_save(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->config_save(), out);
}
PROTO_DECL_COMMAND(config_save, cmd_config_save)

static ProtoErr cmd_config_load(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    return proto_from_err(ctx.ctl->config_load(), out);
}
PROTO_DECL_COMMAND(config_load, cmd_config_load)

// watchdog and telemetry: an optional new period in ms for one Config field, then the field.
static ProtoErr period_setting(ProtoCtx& ctx, const ProtoArgs& a, uint8_t arg, uint16_t Config::*field,
                               ProtoOut& out) {
    if (a.has(arg)) {
        Config c = ctx.ctl->config();
        c.*field = static_cast<uint16_t>(a.get(arg));
        const ProtoErr r = apply(ctx, c, out);
        if (r != ProtoErr::ok) return r;
    }
    out.put_int(MIURA_STR("ms"), ctx.ctl->config().*field);
    return ProtoErr::ok;
}

static ProtoErr cmd_watchdog(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    return period_setting(ctx, a, proto_arg::watchdog::ms, &Config::watchdog_ms, out);
}
PROTO_DECL_COMMAND(watchdog, cmd_watchdog)

static ProtoErr cmd_telemetry(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    return period_setting(ctx, a, proto_arg::telemetry::ms, &Config::telemetry_ms, out);
}
PROTO_DECL_COMMAND(telemetry, cmd_telemetry)

static ProtoErr cmd_calibrate(ProtoCtx& ctx, const ProtoArgs& a, ProtoOut& out) {
    namespace A = proto_arg::calibrate;
    if (a.has(A::seg) && !proto_seg_ok(ctx, a.get(A::seg), out)) return ProtoErr::bad_arg;
    return proto_from_err(ctx.ctl->calibrate(a.has(A::seg) ? a.get(A::seg) : -1), out);
}
PROTO_DECL_COMMAND(calibrate, cmd_calibrate)

static ProtoErr cmd_scan(ProtoCtx& ctx, const ProtoArgs&, ProtoOut& out) {
    const Err e = ctx.ctl->scan_start();
    if (e == Err::busy && ctx.ctl->enabled())
        return out.fail(ProtoErr::busy, MIURA_STR("scan only with torque off: send disable first"));
    return proto_from_err(e, out);
}
PROTO_DECL_COMMAND(scan, cmd_scan)

}  // namespace miura
