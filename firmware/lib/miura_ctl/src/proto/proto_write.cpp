#include "proto_write.h"

#include "proto_num.h"

namespace miura {

ProtoMsg& ProtoMsg::add(const char* s) {
    for (size_t i = 0; s[i] != '\0' && len + 1u < sizeof text; ++i) text[len++] = s[i];
    text[len] = '\0';
    return *this;
}

ProtoMsg& ProtoMsg::add(RomStr s) {
    for (size_t i = 0; len + 1u < sizeof text; ++i) {
        const char c = rom_char(s, i);
        if (c == '\0') break;
        text[len++] = c;
    }
    text[len] = '\0';
    return *this;
}

ProtoMsg& ProtoMsg::add_int(int64_t v) {
    char tmp[24];
    const size_t n = proto_fmt_int(tmp, sizeof tmp - 1, v);
    tmp[n] = '\0';
    return add(tmp);
}

ProtoMsg& ProtoMsg::add_dec(const ProtoDec& d) {
    if (d.exp >= 0) {
        add_int(d.mant);
        for (int i = 0; i < d.exp && i < 20; ++i) add(MIURA_STR("0"));
        return *this;
    }
    // Limits have at most 6 decimals in commands.toml: print them through micro units.
    int64_t micro = d.mant;
    for (int e = d.exp; e < -6; ++e) micro /= 10;
    for (int e = d.exp; e > -6 && e < 0; --e) micro *= 10;
    char tmp[28];
    const size_t n = proto_fmt_micro(tmp, sizeof tmp - 1, micro);
    tmp[n] = '\0';
    return add(tmp);
}

ProtoJsonOut::ProtoJsonOut(char* buf, size_t cap) : buf_(buf), cap_(cap), len_(0), overflow_(false), depth_(0) {
    for (bool& f : first_) f = true;
}

void ProtoJsonOut::ch(char c) {
    // Two bytes stay free for the closing brace and the newline.
    if (len_ + 2 >= cap_) {
        overflow_ = true;
        return;
    }
    buf_[len_++] = c;
}

void ProtoJsonOut::raw(const char* s) {
    for (size_t i = 0; s[i] != '\0'; ++i) ch(s[i]);
}

void ProtoJsonOut::raw(RomStr s) {
    for (size_t i = 0; rom_char(s, i) != '\0'; ++i) ch(rom_char(s, i));
}

void ProtoJsonOut::quoted(const char* s) { quoted_from(s, false); }
void ProtoJsonOut::quoted(RomStr s) { quoted_from(s.p, true); }

// Not a table: a const table would sit in an AVR's RAM.
static char hex_digit(unsigned v) { return static_cast<char>(v < 10 ? '0' + v : 'a' + (v - 10)); }

void ProtoJsonOut::quoted_from(const char* s, bool rom) {
    ch('"');
    for (size_t i = 0; i < 512; ++i) {
        const unsigned char c = static_cast<unsigned char>(rom ? rom_char(RomStr{s}, i) : s[i]);
        if (c == '\0') break;
        if (c == '"' || c == '\\') {
            ch('\\');
            ch(static_cast<char>(c));
        } else if (c < 0x20 || c >= 0x7F) {  // keep the line ASCII
            raw(MIURA_STR("\\u00"));
            ch(hex_digit(c >> 4));
            ch(hex_digit(c & 15));
        } else {
            ch(static_cast<char>(c));
        }
    }
    ch('"');
}

void ProtoJsonOut::key(RomStr k) {
    if (!first_[depth_]) ch(',');
    first_[depth_] = false;
    if (k.p != nullptr) {
        quoted(k);
        ch(':');
    }
}

void ProtoJsonOut::micro(int64_t v) {
    char tmp[28];
    const size_t n = proto_fmt_micro(tmp, sizeof tmp - 1, v);
    tmp[n] = '\0';
    raw(tmp);
}

void ProtoJsonOut::begin_reply(int32_t id) {
    len_ = 0;
    overflow_ = false;
    depth_ = 0;
    first_[0] = true;
    ch('{');
    if (id >= 0) put_int(MIURA_STR("id"), id);
    key(MIURA_STR("ok"));
    raw(MIURA_STR("true"));
}

void ProtoJsonOut::begin_event(RomStr name) {
    len_ = 0;
    overflow_ = false;
    depth_ = 0;
    first_[0] = true;
    ch('{');
    key(MIURA_STR("evt"));
    quoted(name);
}

size_t ProtoJsonOut::error_line(int32_t id, ProtoErr e, const char* text, uint8_t limit, uint8_t servo) {
    return error_from(id, e, text != nullptr ? text : "", false, limit, servo);
}

size_t ProtoJsonOut::error_line(int32_t id, ProtoErr e, RomStr text, uint8_t limit, uint8_t servo) {
    return error_from(id, e, text.p, true, limit, servo);
}

size_t ProtoJsonOut::error_from(int32_t id, ProtoErr e, const char* text, bool rom, uint8_t limit,
                                uint8_t servo) {
    len_ = 0;
    overflow_ = false;
    depth_ = 0;
    first_[0] = true;
    ch('{');
    if (id >= 0) put_int(MIURA_STR("id"), id);
    key(MIURA_STR("ok"));
    raw(MIURA_STR("false"));
    key(MIURA_STR("error"));
    const uint8_t code = static_cast<uint8_t>(e);
    quoted(rom_get(proto_err_names[code <= PROTO_ERR_MAX ? code : static_cast<uint8_t>(ProtoErr::internal)]));
    if (e == ProtoErr::unreachable && limit < PROTO_LIMIT_COUNT) {
        key(MIURA_STR("limit"));
        quoted(rom_get(proto_limit_names[limit]));
    }
    if ((e == ProtoErr::not_ready || e == ProtoErr::fault) && servo != PROTO_NO_SERVO) put_int(MIURA_STR("servo"), servo);
    key(MIURA_STR("msg"));
    quoted_from(text, rom);
    return finish();
}

size_t ProtoJsonOut::finish() {
    if (overflow_ || depth_ != 0 || len_ + 2 > cap_) {
        overflow_ = true;
        return 0;
    }
    buf_[len_++] = '}';
    buf_[len_++] = '\n';
    return len_;
}

void ProtoJsonOut::put_int(RomStr k, int64_t v) {
    key(k);
    char tmp[24];
    const size_t n = proto_fmt_int(tmp, sizeof tmp - 1, v);
    tmp[n] = '\0';
    raw(tmp);
}

void ProtoJsonOut::put_mm(RomStr k, int32_t q16) {
    key(k);
    micro(proto_fixed_to_micro(q16, ProtoUnit::mm));
}

void ProtoJsonOut::put_deg(RomStr k, int32_t qang) {
    key(k);
    micro(proto_fixed_to_micro(qang, ProtoUnit::deg));
}

void ProtoJsonOut::put_deg2(RomStr k, int32_t a, int32_t b) {
    key(k);
    ch('[');
    micro(proto_fixed_to_micro(a, ProtoUnit::deg));
    ch(',');
    micro(proto_fixed_to_micro(b, ProtoUnit::deg));
    ch(']');
}

void ProtoJsonOut::put_bool(RomStr k, bool v) {
    key(k);
    raw(v ? MIURA_STR("true") : MIURA_STR("false"));
}

void ProtoJsonOut::put_enum(RomStr k, const RomStr* names, uint8_t count, uint8_t v) {
    key(k);
    if (v < count) {
        quoted(rom_get(names[v]));
    } else {
        quoted(MIURA_STR("unknown"));
    }
}

void ProtoJsonOut::put_str(RomStr k, const char* v) {
    key(k);
    quoted(v != nullptr ? v : "");
}

void ProtoJsonOut::nest_open(RomStr k, char c) {
    key(k);
    ch(c);
    if (depth_ + 1 < static_cast<int>(sizeof first_)) {
        first_[++depth_] = true;
    } else {
        overflow_ = true;
    }
}

void ProtoJsonOut::nest_close(char c) {
    ch(c);
    if (depth_ > 0) --depth_;
}

void ProtoJsonOut::list_begin(RomStr k, uint8_t) { nest_open(k, '['); }
void ProtoJsonOut::item_begin() { nest_open(RomStr{nullptr}, '{'); }
void ProtoJsonOut::item_end() { nest_close('}'); }
void ProtoJsonOut::list_end() { nest_close(']'); }

}  // namespace miura
