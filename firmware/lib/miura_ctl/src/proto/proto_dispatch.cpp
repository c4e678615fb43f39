#include "proto_dispatch.h"

#include "proto_num.h"
#include "proto_write.h"

namespace miura {

namespace {

const char kNoUnit[] MIURA_ROM = "";
const char kMm[] MIURA_ROM = " mm";
const char kDeg[] MIURA_ROM = " deg";
const RomStr kUnit[] MIURA_ROM = {{kNoUnit}, {kMm}, {kDeg}, {kDeg}, {kNoUnit}, {kNoUnit}, {kNoUnit}, {kNoUnit}};

bool name_is_safe(const ProtoJson& j, int k) {
    const ProtoTok& t = j.tok[k];
    if (t.end - t.start > 32 || t.end == t.start) return false;
    for (int i = t.start; i < t.end; ++i) {
        const char c = j.src[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
    }
    return true;
}

void add_token(ProtoMsg& m, const ProtoJson& j, int k) {
    char tmp[40];
    const ProtoTok& t = j.tok[k];
    int n = 0;
    for (int i = t.start; i < t.end && n < 32; ++i) tmp[n++] = j.src[i];
    tmp[n] = '\0';
    m.add(tmp);
}

ProtoErr range_error(const ProtoArgSpec& a, ProtoOut& out) {
    out.msg.clear();
    out.msg.add(a.name).add(MIURA_STR(": outside ["));
    const ProtoLimits lim = proto_arg_limits(a);
    if (a.type == ProtoType::mm || a.type == ProtoType::deg || a.type == ProtoType::deg2)
        out.msg.add_dec(lim.min).add(MIURA_STR(", ")).add_dec(lim.max);
    else
        out.msg.add_int(lim.raw_min).add(MIURA_STR(", ")).add_int(lim.raw_max);
    out.msg.add(MIURA_STR("]"));
    out.msg.add(rom_get(kUnit[static_cast<int>(a.type)]));
    return ProtoErr::bad_arg;
}

ProtoErr type_error(const ProtoArgSpec& a, RomStr what, ProtoOut& out) {
    out.msg.clear();
    out.msg.add(a.name).add(MIURA_STR(": ")).add(what);
    return ProtoErr::bad_arg;
}

// A real value: JSON number -> exact range check -> fixed point.
ProtoErr parse_real(const ProtoJson& j, int v, const ProtoArgSpec& a, int32_t* raw, ProtoOut& out) {
    if (!proto_json_is_number(j, v)) return type_error(a, MIURA_STR("expected a number"), out);
    ProtoNum num;
    if (!proto_num_scan(j.src + j.tok[v].start, static_cast<size_t>(j.tok[v].end - j.tok[v].start), &num))
        return type_error(a, MIURA_STR("expected a number"), out);
    const ProtoLimits lim = proto_arg_limits(a);
    if (proto_num_cmp(num, lim.min) < 0 || proto_num_cmp(num, lim.max) > 0) return range_error(a, out);
    *raw = proto_num_to_fixed(num, a.type == ProtoType::mm ? ProtoUnit::mm : ProtoUnit::deg);
    return ProtoErr::ok;
}

// In its own frame (MIURA_OWN_FRAME): inlined, its ProtoNum joined the caller's frame, past the
// argument spec and the 63 bytes avr-gcc reaches without moving its frame pointer.
MIURA_OWN_FRAME ProtoErr parse_value(const ProtoJson& j, int v, const ProtoArgSpec& a, ProtoVal* val, ProtoOut& out) {
    const ProtoTok& t = j.tok[v];
    switch (a.type) {
    case ProtoType::int_: {
        if (!proto_json_is_number(j, v)) return type_error(a, MIURA_STR("expected an integer"), out);
        ProtoNum num;
        int64_t i = 0;
        if (!proto_num_scan(j.src + t.start, static_cast<size_t>(t.end - t.start), &num) || !num.integer)
            return type_error(a, MIURA_STR("must be an integer literal"), out);
        const ProtoLimits lim = proto_arg_limits(a);
        if (!proto_num_to_int(num, &i) || i < lim.raw_min || i > lim.raw_max) return range_error(a, out);
        val->v[0] = static_cast<int32_t>(i);
        return ProtoErr::ok;
    }
    case ProtoType::mm:
    case ProtoType::deg:
        return parse_real(j, v, a, &val->v[0], out);
    case ProtoType::deg2: {
        if (t.type != ProtoJsonType::array || t.size != 2) return type_error(a, MIURA_STR("expected [beta1, beta2]"), out);
        int e = v + 1;
        for (int k = 0; k < 2; ++k) {
            if (j.tok[e].type != ProtoJsonType::primitive) return type_error(a, MIURA_STR("expected [beta1, beta2]"), out);
            const ProtoErr r = parse_real(j, e, a, &val->v[k], out);
            if (r != ProtoErr::ok) return r;
            e = proto_json_skip(j, e);
        }
        return ProtoErr::ok;
    }
    case ProtoType::bool_:
        if (proto_json_is_true(j, v)) {
            val->v[0] = 1;
        } else if (proto_json_is_false(j, v)) {
            val->v[0] = 0;
        } else {
            return type_error(a, MIURA_STR("expected true or false"), out);
        }
        return ProtoErr::ok;
    case ProtoType::enum_:
        if (t.type == ProtoJsonType::string) {
            for (uint8_t k = 0; k < a.nvalues; ++k) {
                if (proto_json_eq(j, v, rom_get(a.values[k]))) {
                    val->v[0] = k;
                    return ProtoErr::ok;
                }
            }
        }
        out.msg.clear();
        out.msg.add(a.name).add(MIURA_STR(": expected one of "));
        for (uint8_t k = 0; k < a.nvalues; ++k) out.msg.add(k ? MIURA_STR(", ") : MIURA_STR("")).add(rom_get(a.values[k]));
        return ProtoErr::bad_arg;
    case ProtoType::str_:
    case ProtoType::list_:
        break;  // never an argument type
    }
    return ProtoErr::bad_arg;
}

}  // namespace

bool proto_find_cmd(const char* s, size_t n, ProtoCmd* out) {
    for (uint8_t c = 0; c < PROTO_CMD_COUNT; ++c) {
        if (rom_eq(rom_get(proto_cmd_specs[c].name), s, n)) {
            *out = static_cast<ProtoCmd>(c);
            return true;
        }
    }
    return false;
}

ProtoErr proto_args_from_json(const ProtoJson& j, const ProtoCmdSpec& spec, ProtoArgs* args, ProtoOut& out) {
    args->n = spec.nargs;
    for (uint8_t a = 0; a < spec.nargs; ++a) args->val[a].present = false;
    int k = 1;
    for (int f = 0; f < j.tok[0].size && k < j.ntok; ++f) {
        const int v = k + 1;
        const int next = proto_json_skip(j, v);
        if (proto_json_eq(j, k, MIURA_STR("id")) || proto_json_eq(j, k, MIURA_STR("cmd"))) {
            k = next;
            continue;
        }
        uint8_t a = 0;
        while (a < spec.nargs && !proto_json_eq(j, k, rom_get(spec.args[a].name))) ++a;
        if (a == spec.nargs) {
            out.msg.clear();
            out.msg.add(MIURA_STR("unknown field"));
            if (name_is_safe(j, k)) add_token(out.msg.add(MIURA_STR(" '")), j, k), out.msg.add(MIURA_STR("'"));
            return ProtoErr::bad_arg;
        }
        const ProtoArgSpec as = rom_get(spec.args[a]);
        if (args->val[a].present) return out.fail(ProtoErr::bad_arg, MIURA_STR("duplicated field "), as.name);
        ProtoVal val = {true, {0, 0}};
        const ProtoErr r = parse_value(j, v, as, &val, out);
        if (r != ProtoErr::ok) return r;
        args->val[a] = val;
        k = next;
    }
    for (uint8_t a = 0; a < spec.nargs; ++a) {
        const ProtoArgSpec as = rom_get(spec.args[a]);
        if (!as.optional && !args->val[a].present) return out.fail(ProtoErr::bad_arg, MIURA_STR("missing field "), as.name);
    }
    return ProtoErr::ok;
}

ProtoErr proto_check_raw(const ProtoArgSpec& a, const int32_t* v, ProtoOut& out) {
    const int n = a.type == ProtoType::deg2 ? 2 : 1;
    const ProtoLimits lim = proto_arg_limits(a);
    for (int k = 0; k < n; ++k)
        if (v[k] < lim.raw_min || v[k] > lim.raw_max) return range_error(a, out);
    return ProtoErr::ok;
}

void proto_recognised(ProtoCtx& ctx, uint32_t now_ms) {
    ctx.now_ms = now_ms;
    if (ctx.ctl != nullptr) ctx.ctl->feed_watchdog(now_ms);
}

ProtoErr proto_dispatch(ProtoCtx& ctx, ProtoCmd cmd, const ProtoArgs& args, ProtoOut& out) {
    return rom_get(proto_handlers[static_cast<uint8_t>(cmd)])(ctx, args, out);
}

ProtoErr proto_from_err(Err e, ProtoOut& out) {
    const bool keep = out.msg.len != 0;
    switch (e) {
    case Err::ok: return ProtoErr::ok;
    case Err::bad_arg: return keep ? ProtoErr::bad_arg : out.fail(ProtoErr::bad_arg, MIURA_STR("refused by the controller"));
    case Err::unreachable: return keep ? ProtoErr::unreachable : out.fail(ProtoErr::unreachable, MIURA_STR("target not reachable"));
    case Err::disabled: return keep ? ProtoErr::disabled : out.fail(ProtoErr::disabled, MIURA_STR("controller disabled: send enable"));
    case Err::busy: return keep ? ProtoErr::busy : out.fail(ProtoErr::busy, MIURA_STR("busy"));
    case Err::fault: return keep ? ProtoErr::fault : out.fail(ProtoErr::fault, MIURA_STR("in fault state: send clear"));
    case Err::storage: return keep ? ProtoErr::storage : out.fail(ProtoErr::storage, MIURA_STR("storage failed"));
    case Err::not_ready: return keep ? ProtoErr::not_ready : out.fail(ProtoErr::not_ready, MIURA_STR("not ready: retry shortly"));
    }
    return out.fail(ProtoErr::internal, MIURA_STR("unknown controller result"));
}

// ------------------------------------------------------------------ one line, one reply

namespace {

bool blank(const char* s, size_t n) {
    for (size_t i = 0; i < n; ++i)
        if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r') return false;
    return true;
}

// The request id: -1 when absent, -2 when present but invalid (then the reply carries none).
static_assert(PROTO_ID_MAX <= INT32_MAX, "an id is an int32_t");
MIURA_OWN_FRAME int32_t find_id(const ProtoJson& j, int* cmd_tok, bool* dup_cmd) {
    int32_t id = -1;
    bool seen = false;
    *cmd_tok = -1;
    *dup_cmd = false;
    int k = 1;
    for (int f = 0; f < j.tok[0].size && k < j.ntok; ++f) {
        const int v = k + 1;
        if (proto_json_eq(j, k, MIURA_STR("id"))) {
            ProtoNum num;
            int64_t i = 0;
            const ProtoTok& t = j.tok[v];
            const bool good = !seen && proto_json_is_number(j, v) &&
                              proto_num_scan(j.src + t.start, static_cast<size_t>(t.end - t.start), &num) &&
                              proto_num_to_int(num, &i) && i >= 0 && i <= PROTO_ID_MAX;
            id = (good && id != -2) ? static_cast<int32_t>(i) : -2;
            seen = true;
        } else if (proto_json_eq(j, k, MIURA_STR("cmd"))) {
            if (*cmd_tok >= 0) *dup_cmd = true;
            *cmd_tok = v;
        }
        k = proto_json_skip(j, v);
    }
    return id;
}

}  // namespace

void proto_init(Proto& p, Controller& ctl, const char* fw, const char* build, ResetCause reset) {
    p.ctx.ctl = &ctl;
    p.ctx.fw = fw;
    p.ctx.build = build;
    p.ctx.now_ms = 0;
    p.ctx.reset = reset;
}

namespace {

// What the checks make of a line: its id, command and arguments, or the error reply's length.
// One pointer for the callers to pass: as four, they put read_request's arguments on the stack.
struct Request {
    int32_t id;
    ProtoCmd cmd;
    size_t n;
    ProtoArgs args;
};

bool refused(Request* r, size_t reply_len) {
    r->n = reply_len;
    return false;
}

// A line up to its dispatch: parsed, its id, command and arguments checked. Returns true with
// r's id, cmd and args filled, or false with the error reply's length in r->n. Out of
// line on purpose: the token array is dead once the arguments are read, so the handlers' stack
// (on an AVR config_load's chain through settings and design_init is the deepest) starts
// above this frame, not beneath it.
// The checks after the parse, apart from the frame that holds the token array (avr-gcc reaches
// slots past 63 bytes by moving its frame pointer: MIURA_OWN_FRAME).
MIURA_OWN_FRAME bool check_request(Proto& p, const ProtoJson& j, uint32_t now_ms, ProtoJsonOut& out, Request* r);

__attribute__((noinline)) bool read_request(Proto& p, const char* line, size_t len, uint32_t now_ms,
                                            ProtoJsonOut& out, Request* r) {
    r->id = -1;
    ProtoJson j;
    const ProtoJsonStatus st = proto_json_parse(&j, line, len);
    // Within max_line a well-formed line never needs more than PROTO_MAX_TOKENS, so where the
    // board holds that many, running out means malformed text (unclosed brackets take a byte
    // each): parse_error. A board that holds fewer (the Mega) cannot tell, and says why.
    if (st == ProtoJsonStatus::too_many_tokens && MIURA_PROTO_TOKENS < PROTO_MAX_TOKENS)
        return refused(r, out.error_line(-1, ProtoErr::bad_arg, MIURA_STR("too many JSON values in one request")));
    if (st != ProtoJsonStatus::ok)
        return refused(r, out.error_line(-1, ProtoErr::parse_error, MIURA_STR("not one well-formed JSON object")));
    return check_request(p, j, now_ms, out, r);
}

bool check_request(Proto& p, const ProtoJson& j, uint32_t now_ms, ProtoJsonOut& out, Request* r) {
    int cmd_tok = -1;
    bool dup_cmd = false;
    const int32_t id = find_id(j, &cmd_tok, &dup_cmd);
    r->id = id;
    if (id == -2) return refused(r, out.error_line(-1, ProtoErr::bad_arg, MIURA_STR("id must be an integer 0..2147483647")));
    if (cmd_tok < 0) return refused(r, out.error_line(id, ProtoErr::bad_arg, MIURA_STR("missing field cmd")));
    if (dup_cmd) return refused(r, out.error_line(id, ProtoErr::bad_arg, MIURA_STR("duplicated field cmd")));
    if (j.tok[cmd_tok].type != ProtoJsonType::string)
        return refused(r, out.error_line(id, ProtoErr::bad_arg, MIURA_STR("cmd must be a string")));
    const ProtoTok& ct = j.tok[cmd_tok];
    if (!proto_find_cmd(j.src + ct.start, static_cast<size_t>(ct.end - ct.start), &r->cmd))
        return refused(r, out.error_line(id, ProtoErr::unknown_cmd, MIURA_STR("no such command")));
    proto_recognised(p.ctx, now_ms);
    const ProtoCmdSpec spec = rom_get(proto_cmd_specs[static_cast<uint8_t>(r->cmd)]);
    const ProtoErr e = proto_args_from_json(j, spec, &r->args, out);
    if (e != ProtoErr::ok) return refused(r, out.error_line(id, e, out.msg.text));
    return true;
}

// The command run and its reply written, apart from the frame that holds the arguments and the
// reply writer (MIURA_OWN_FRAME).
MIURA_OWN_FRAME size_t answer(Proto& p, const Request& r, ProtoJsonOut& out);

}  // namespace

size_t proto_handle_line(Proto& p, const char* line, size_t len, char* reply, size_t cap, uint32_t now_ms) {
    if (len > 0 && line[len - 1] == '\r') --len;
    if (blank(line, len)) return 0;
    ProtoJsonOut out(reply, cap);
    if (len >= PROTO_MAX_LINE) return out.error_line(-1, ProtoErr::line_too_long, MIURA_STR("line longer than max_line"));
    Request r;
    r.n = 0;
    if (!read_request(p, line, len, now_ms, out, &r)) return r.n;
    return answer(p, r, out);
}

namespace {

size_t answer(Proto& p, const Request& r, ProtoJsonOut& out) {
    out.begin_reply(r.id);
    const ProtoErr e = proto_dispatch(p.ctx, r.cmd, r.args, out);
    if (e != ProtoErr::ok) {
        // out.msg is not the reply buffer that error_line rewrites: no copy needed.
        if (out.msg.len == 0) out.msg.add(rom_get(proto_err_names[static_cast<uint8_t>(e)]));
        return out.error_line(r.id, e, out.msg.text, out.limit, out.servo);
    }
    const size_t n = out.finish();
    if (n == 0) return out.error_line(r.id, ProtoErr::internal, MIURA_STR("reply too long"));
    return n;
}

}  // namespace

}  // namespace miura
