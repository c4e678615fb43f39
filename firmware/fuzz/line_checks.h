// The reply checks every line fuzz target shares (fuzz_line: a whole controller; fuzz_line_fast:
// the command layer on a controller stub), and how a target hands bytes to the line assembler:
//   - exactly one reply per non-empty line (too-long lines included), none for blank ones;
//   - every reply is one valid JSON object on one line, no longer than PROTO_MAX_REPLY, with
//     ok true or ok false plus a known error code and a msg;
//   - an independent strict parser (test/support/json_flat.h) and the firmware agree: text it
//     refuses is parse_error (or line_too_long), and a valid integer id is echoed exactly.
// Any violation aborts, which libFuzzer reports as a finding.
#pragma once

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <string>
#include <vector>

#include "../test/support/json_flat.h"
#include "proto/proto.h"

namespace fuzzcheck {

[[noreturn]] inline void fail(const char* what, const std::string& line, const std::string& reply) {
    fprintf(stderr, "INVARIANT: %s\n  line:  %.300s\n  reply: %.300s\n", what, line.c_str(), reply.c_str());
    abort();
}

inline bool blank(const std::string& s) {
    for (char c : s)
        if (c != ' ' && c != '\t' && c != '\r') return false;
    return true;
}

inline bool known_error(const std::string& e) {
    for (int i = 1; i <= PROTO_ERR_MAX; ++i)
        if (e == miura::rom_get(miura::proto_err_names[i]).p) return true;  // a RomStr: plain memory on the host
    return false;
}

inline void check_reply(const std::string& line, const std::string& reply, bool too_long) {
    if (reply.empty() || reply.back() != '\n' || reply.find('\n') != reply.size() - 1)
        fail("reply is not exactly one line", line, reply);
    if (reply.size() > PROTO_MAX_REPLY) fail("reply longer than max_reply", line, reply);
    testjson::Flat r;
    if (!testjson::parse(reply.substr(0, reply.size() - 1), &r)) fail("reply is not valid JSON", line, reply);
    if (!r.count("ok") || r["ok"].kind != testjson::Scalar::boolean) fail("reply without ok", line, reply);
    const bool ok = r["ok"].text == "true";
    if (!ok && (!r.count("error") || !known_error(r["error"].text) || !r.count("msg")))
        fail("failure without a known error and msg", line, reply);
    if (too_long) {
        if (ok || r["error"].text != "line_too_long") fail("long line not answered line_too_long", line, reply);
        return;
    }
    testjson::Flat q;
    testjson::Reader reader(line, true);
    const bool valid = reader.parse(&q);
    // A duplicated key is bad_arg, unless the cmd it comes with names no command (checked first).
    if (valid && reader.saw_dup() && (ok || (r["error"].text != "bad_arg" && r["error"].text != "unknown_cmd")))
        fail("a duplicated key was not bad_arg", line, reply);
    if (!valid && (ok || (r["error"].text != "parse_error")))
        fail("text that is not one JSON object was not a parse_error", line, reply);
    if (valid && !ok && r["error"].text == "parse_error") fail("valid JSON object called parse_error", line, reply);
    if (reader.saw_dup()) return;  // which of two ids counts is not defined; bad_arg was checked
    const bool id_ok = valid && q.count("id") && q["id"].kind == testjson::Scalar::number &&
                       q["id"].text.find_first_of(".eE") == std::string::npos && q["id"].num >= 0 &&
                       q["id"].num <= 2147483647.0;  // -0 is an integer literal equal to 0
    if (r.count("id")) {
        if (!id_ok || r["id"].num != q["id"].num) fail("reply id differs from the request's", line, reply);
    } else if (id_ok && !(r.count("error") && r["error"].text == "bad_arg")) {
        fail("valid id not echoed", line, reply);
    }
}


// Collects the lines a ProtoStream sends.
class Lines final : public miura::ProtoSink {
public:
    std::vector<std::string> lines;
    void write(const char* line, size_t len) override { lines.emplace_back(line, len); }
};

// Feeds data byte by byte through the line assembler of `stream` (whose sink is `out`),
// splitting lines independently of it (max_line counts every byte up to and including the
// newline), and checks each reply. `after(line, reply)` runs once per answered line, after the
// checks (the target's own invariants, time passing); `now_ms()` is the request time.
template <class After, class Now>
void feed_lines(miura::ProtoStream& stream, Lines& out, const uint8_t* data, size_t size, Now now_ms,
                After after) {
    std::string cur;
    for (size_t i = 0; i < size; ++i) {
        out.lines.clear();
        miura::proto_stream_feed(stream, data + i, 1, now_ms());
        if (data[i] != '\n') {
            cur.push_back(static_cast<char>(data[i]));
            if (!out.lines.empty()) fail("reply before the newline", cur, out.lines[0]);
            continue;
        }
        const bool too_long = cur.size() + 1 > PROTO_MAX_LINE;
        std::string line = cur;
        cur.clear();
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (!too_long && blank(line)) {
            if (!out.lines.empty()) fail("blank line answered", line, out.lines[0]);
            continue;
        }
        if (out.lines.size() != 1) fail("not exactly one reply", line, std::to_string(out.lines.size()) + " replies");
        const std::string reply = out.lines[0];
        check_reply(line, reply, too_long);
        after(line, reply);
    }
}

}  // namespace fuzzcheck
