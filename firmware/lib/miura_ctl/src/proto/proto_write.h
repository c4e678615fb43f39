// Reply and event lines: JSON written straight into a caller's buffer, numbers through
// proto_num (no floating-point printf). Overflow is sticky: the caller checks ok() and answers
// `internal` instead of sending a truncated line.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "proto_out.h"

namespace miura {

class ProtoJsonOut final : public ProtoOut {
public:
    ProtoJsonOut(char* buf, size_t cap);

    // {"id":N,"ok":true   (id < 0: no id)
    void begin_reply(int32_t id);
    // {"evt":"name"
    void begin_event(RomStr name);
    // {"id":N,"ok":false,"error":"code","msg":"text"}\n in one go, replacing what was written.
    // limit: for unreachable, the index of the limit crossed (PROTO_NO_LIMIT: none).
    size_t error_line(int32_t id, ProtoErr e, const char* text, uint8_t limit = PROTO_NO_LIMIT,
                      uint8_t servo = PROTO_NO_SERVO);
    size_t error_line(int32_t id, ProtoErr e, RomStr text, uint8_t limit = PROTO_NO_LIMIT,
                      uint8_t servo = PROTO_NO_SERVO);
    // Closes the object and adds the newline; returns the line length, 0 on overflow.
    size_t finish();
    bool ok() const { return !overflow_; }

    void put_int(RomStr key, int64_t v) override;
    void put_mm(RomStr key, int32_t q16) override;
    void put_deg(RomStr key, int32_t qang) override;
    void put_deg2(RomStr key, int32_t a, int32_t b) override;
    void put_bool(RomStr key, bool v) override;
    void put_enum(RomStr key, const RomStr* names, uint8_t count, uint8_t v) override;
    void put_str(RomStr key, const char* v) override;
    void list_begin(RomStr key, uint8_t count) override;
    void item_begin() override;
    void item_end() override;
    void list_end() override;

private:
    void raw(const char* s);
    void raw(RomStr s);
    void ch(char c);
    void key(RomStr k);  // separator, then "k": (k.p null inside a list)
    void nest_open(RomStr k, char c);  // key, bracket, one nesting level deeper
    void nest_close(char c);
    void quoted(const char* s);
    void quoted(RomStr s);
    void quoted_from(const char* s, bool rom);  // rom: s is a MIURA_ROM address
    size_t error_from(int32_t id, ProtoErr e, const char* text, bool rom, uint8_t limit, uint8_t servo);
    void micro(int64_t v);

    char* buf_;
    size_t cap_;
    size_t len_;
    bool overflow_;
    bool first_[4];  // per nesting level: nothing written yet
    uint8_t depth_;
};

}  // namespace miura
