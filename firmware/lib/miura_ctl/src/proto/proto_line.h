// Line assembly in a fixed buffer: a line longer than PROTO_MAX_LINE bytes (newline included)
// is dropped up to its newline and reported once, so the link goes on.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "proto_gen.h"

namespace miura {

struct ProtoLine {
    char buf[PROTO_MAX_LINE];
    size_t len;
    bool discarding;
    bool handed_out;  // buf holds the line returned by the last put
};

enum class ProtoLineEvent : uint8_t { none, line, too_long };

void proto_line_reset(ProtoLine& l);

// Takes one byte. On `line`, l.buf[0..l.len) holds the line without "\n" (a '\r' before it is
// stripped); it stays valid until the next call.
ProtoLineEvent proto_line_put(ProtoLine& l, uint8_t c);

}  // namespace miura
