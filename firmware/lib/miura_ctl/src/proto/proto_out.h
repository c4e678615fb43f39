// What a handler receives (typed, validated arguments) and what it writes its results to. The
// same handler serves JSON lines and CAN frames: only the ProtoOut behind it differs.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "proto_gen.h"

namespace miura {

constexpr uint8_t PROTO_NO_LIMIT = 0xFF;
constexpr uint8_t PROTO_NO_SERVO = 0xFF;

// One argument after validation: int_, mm (Q16.16), deg (Q3.28 rad), bool_ (0/1), enum_ (index)
// in v[0]; deg2 in v[0] and v[1].
struct ProtoVal {
    bool present;
    int32_t v[2];
};

struct ProtoArgs {
    uint8_t n;
    ProtoVal val[PROTO_MAX_ARGS];

    bool has(uint8_t i) const { return i < n && val[i].present; }
    int32_t get(uint8_t i, int32_t dflt = 0) const { return has(i) ? val[i].v[0] : dflt; }
    int32_t get2(uint8_t i) const { return has(i) ? val[i].v[1] : 0; }
};

// Short human-readable error text, built without printf.
struct ProtoMsg {
    char text[96];
    uint8_t len;

    void clear() { len = 0; text[0] = '\0'; }
    ProtoMsg& add(const char* s);
    ProtoMsg& add(RomStr s);
    ProtoMsg& add_int(int64_t v);
    ProtoMsg& add_dec(const ProtoDec& d);
};

class ProtoOut {
public:
    virtual void put_int(RomStr key, int64_t v) = 0;
    virtual void put_mm(RomStr key, int32_t q16) = 0;
    virtual void put_deg(RomStr key, int32_t qang) = 0;
    virtual void put_deg2(RomStr key, int32_t a, int32_t b) = 0;
    virtual void put_bool(RomStr key, bool v) = 0;
    // names: a MIURA_ROM table (the generated proto_enum_* and argument value lists).
    virtual void put_enum(RomStr key, const RomStr* names, uint8_t count, uint8_t v) = 0;
    virtual void put_str(RomStr key, const char* v) = 0;
    virtual void list_begin(RomStr key, uint8_t count) = 0;
    virtual void item_begin() = 0;
    virtual void item_end() = 0;
    virtual void list_end() = 0;

    // Records why a request failed and returns e, so that handlers can `return out.fail(...)`.
    ProtoErr fail(ProtoErr e, const char* msg, const char* detail = nullptr) {
        this->msg.clear();
        this->msg.add(msg);
        if (detail != nullptr) this->msg.add(detail);
        return e;
    }
    // The same with the message in MIURA_ROM (MIURA_STR("...")): the long texts stay in flash.
    ProtoErr fail(ProtoErr e, RomStr msg) {
        this->msg.clear();
        this->msg.add(msg);
        return e;
    }
    ProtoErr fail(ProtoErr e, RomStr msg, const char* detail) {
        this->msg.clear();
        this->msg.add(msg);
        if (detail != nullptr) this->msg.add(detail);
        return e;
    }
    ProtoErr fail(ProtoErr e, RomStr msg, RomStr detail) {
        this->msg.clear();
        this->msg.add(msg).add(detail);
        return e;
    }

    ProtoMsg msg;
    uint8_t limit;  // unreachable: index into proto_limit_names; PROTO_NO_LIMIT otherwise
    uint8_t servo;  // not_ready / fault of one servo: its bus id; PROTO_NO_SERVO otherwise

protected:
    ProtoOut() : limit(PROTO_NO_LIMIT), servo(PROTO_NO_SERVO) { msg.clear(); }
    ~ProtoOut() = default;
};

}  // namespace miura
